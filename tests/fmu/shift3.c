/*
 * A hand-written FMI 3.0 co-simulation FMU for the tests: a shift register
 * of LENGTH cells. Each step shifts x down by one and stores gain * u in
 * x[0], so x holds the last LENGTH inputs and its linear memory capacity is
 * exactly LENGTH. Only the functions physrc's importer calls are defined.
 *
 * Variables (value references): 0 time, 1 gain (parameter), 2 u (input),
 * 3 x (output array of LENGTH), 4 steps (Int64 output).
 *
 * Build variants for the broken-FMU tests: -DOMIT_DOSTEP leaves out
 * fmi3DoStep; -DFAIL_INSTANTIATE makes instantiation fail. -DEND_AFTER=N
 * makes step N ask to end the simulation (terminateSimulation = true).
 */
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#define LENGTH 20
#define EXPORT __attribute__((visibility("default")))

typedef void (*log_fn)(void *env, int status, const char *category, const char *message);

typedef struct {
    double time, gain, u, x[LENGTH];
    int64_t steps;
    void *env;
    log_fn log;
} shift_t;

static void reset(shift_t *s) {
    s->time = 0.0;
    s->gain = 1.0;
    s->u = 0.0;
    memset(s->x, 0, sizeof s->x);
    s->steps = 0;
}

EXPORT void *fmi3InstantiateCoSimulation(const char *name, const char *token, const char *resources,
                                         bool visible, bool logging, bool event_mode,
                                         bool early_return, const uint32_t *required,
                                         size_t n_required, void *env, log_fn log,
                                         void *intermediate) {
    shift_t *s;
    (void)name, (void)resources, (void)visible, (void)logging, (void)event_mode;
    (void)early_return, (void)required, (void)n_required, (void)intermediate;
#ifdef FAIL_INSTANTIATE
    (void)s, (void)token;
    if (log) log(env, 3, "logStatusError", "this build refuses to instantiate");
    return NULL;
#else
    if (!token || strcmp(token, "{shift3-test-token}") != 0) {
        if (log) log(env, 3, "logStatusError", "wrong instantiation token");
        return NULL;
    }
    s = calloc(1, sizeof *s);
    if (!s) return NULL;
    reset(s);
    s->env = env;
    s->log = log;
    return s;
#endif
}

EXPORT void fmi3FreeInstance(void *instance) { free(instance); }

EXPORT int fmi3EnterInitializationMode(void *instance, bool tol_defined, double tol,
                                       double start, bool stop_defined, double stop) {
    (void)tol_defined, (void)tol, (void)stop_defined, (void)stop;
    ((shift_t *)instance)->time = start;
    return 0;
}

EXPORT int fmi3ExitInitializationMode(void *instance) {
    (void)instance;
    return 0;
}

#ifndef OMIT_DOSTEP
EXPORT int fmi3DoStep(void *instance, double t, double h, bool no_set_prior, bool *event,
                      bool *terminate, bool *early, double *last) {
    shift_t *s = instance;
    (void)no_set_prior;
    memmove(s->x + 1, s->x, (LENGTH - 1) * sizeof s->x[0]);
    s->x[0] = s->gain * s->u;
    s->steps += 1;
    s->time = t + h;
    *event = false;
    *terminate = false;
#ifdef END_AFTER
    *terminate = s->steps >= END_AFTER;
#endif
    *early = false;
    *last = s->time;
    return 0;
}
#endif

EXPORT int fmi3Terminate(void *instance) {
    (void)instance;
    return 0;
}

EXPORT int fmi3Reset(void *instance) {
    reset(instance);
    return 0;
}

/* Value access by reference; x counts LENGTH values. */
EXPORT int fmi3GetFloat64(void *instance, const uint32_t *vrs, size_t nvr, double *values,
                          size_t nvalues) {
    shift_t *s = instance;
    size_t i, k = 0;
    for (i = 0; i < nvr; i++) {
        switch (vrs[i]) {
        case 0: if (k >= nvalues) return 3; values[k++] = s->time; break;
        case 1: if (k >= nvalues) return 3; values[k++] = s->gain; break;
        case 2: if (k >= nvalues) return 3; values[k++] = s->u; break;
        case 3:
            if (k + LENGTH > nvalues) return 3;
            memcpy(values + k, s->x, sizeof s->x);
            k += LENGTH;
            break;
        default:
            if (s->log) s->log(s->env, 3, "logStatusError", "unknown Float64 value reference");
            return 3;
        }
    }
    return k == nvalues ? 0 : 3;
}

EXPORT int fmi3SetFloat64(void *instance, const uint32_t *vrs, size_t nvr, const double *values,
                          size_t nvalues) {
    shift_t *s = instance;
    size_t i;
    if (nvalues != nvr) return 3;
    for (i = 0; i < nvr; i++) {
        if (vrs[i] == 1) s->gain = values[i];
        else if (vrs[i] == 2) s->u = values[i];
        else return 3;
    }
    return 0;
}

EXPORT int fmi3GetInt64(void *instance, const uint32_t *vrs, size_t nvr, int64_t *values,
                        size_t nvalues) {
    shift_t *s = instance;
    size_t i;
    if (nvalues != nvr) return 3;
    for (i = 0; i < nvr; i++) {
        if (vrs[i] != 4) return 3;
        values[i] = s->steps;
    }
    return 0;
}

EXPORT int fmi3SetInt64(void *instance, const uint32_t *vrs, size_t nvr, const int64_t *values,
                        size_t nvalues) {
    (void)instance, (void)vrs, (void)values;
    return nvr == 0 && nvalues == 0 ? 0 : 3;
}
