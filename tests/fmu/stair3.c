/*
 * A test FMU (FMI 3.0 co-simulation) that behaves like a counter with a
 * planned end: `counter` (Int32 output) starts at 1 and counts up once per
 * simulated second; when it reaches 10 (at t = 9) the FMU asks to end the
 * simulation (terminateSimulation = true, lastSuccessfulTime = 9). It has
 * no inputs and no parameters. Only the functions physrc's importer calls
 * for these variables are defined.
 *
 * Variables (value references): 0 time (independent), 1 counter.
 */
#include <math.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#define EXPORT __attribute__((visibility("default")))
#define LAST 10

typedef void (*log_fn)(void *env, int status, const char *category, const char *message);

typedef struct {
    double time, next_event;
    int32_t counter;
    bool ended;
    void *env;
    log_fn log;
} stair_t;

static void start(stair_t *s) {
    s->time = 0.0;
    s->next_event = 1.0;
    s->counter = 1;
    s->ended = false;
}

static int fail(stair_t *s, const char *message) {
    if (s->log) s->log(s->env, 3, "logStatusError", message);
    return 3;
}

EXPORT void *fmi3InstantiateCoSimulation(const char *name, const char *token, const char *resources,
                                         bool visible, bool logging, bool event_mode,
                                         bool early_return, const uint32_t *required,
                                         size_t n_required, void *env, log_fn log,
                                         void *intermediate) {
    stair_t *s;
    (void)name, (void)resources, (void)visible, (void)logging, (void)event_mode;
    (void)early_return, (void)required, (void)n_required, (void)intermediate;
    if (!token || strcmp(token, "{stair3-test-token}") != 0) {
        if (log) log(env, 3, "logStatusError", "wrong instantiation token");
        return NULL;
    }
    s = calloc(1, sizeof *s);
    if (!s) return NULL;
    start(s);
    s->env = env;
    s->log = log;
    return s;
}

EXPORT void fmi3FreeInstance(void *instance) { free(instance); }

EXPORT int fmi3EnterInitializationMode(void *instance, bool tol_defined, double tol,
                                       double t0, bool stop_defined, double stop) {
    (void)tol_defined, (void)tol, (void)stop_defined, (void)stop;
    ((stair_t *)instance)->time = t0;
    return 0;
}

EXPORT int fmi3ExitInitializationMode(void *instance) {
    (void)instance;
    return 0;
}

EXPORT int fmi3DoStep(void *instance, double t, double h, bool no_set_prior, bool *event,
                      bool *terminate, bool *early, double *last) {
    stair_t *s = instance;
    double end = t + h;
    (void)no_set_prior;
    if (s->ended) return fail(s, "the simulation has ended (counter reached its last value)");
    if (fabs(t - s->time) > 1e-9 * fmax(1.0, fabs(t)))
        return fail(s, "currentCommunicationPoint is not the time the FMU reached");
    *event = false;
    *early = false;
    *terminate = false;
    /* Events at whole seconds; one within rounding of the step's end counts. */
    while (s->next_event <= end + 1e-9 * fmax(1.0, end)) {
        s->counter += 1;
        s->time = s->next_event;
        s->next_event += 1.0;
        if (s->counter >= LAST) {
            s->ended = true;
            *terminate = true;
            *last = s->time;
            return 0;
        }
    }
    s->time = end;
    *last = end;
    return 0;
}

EXPORT int fmi3Terminate(void *instance) {
    (void)instance;
    return 0;
}

EXPORT int fmi3Reset(void *instance) {
    start(instance);
    return 0;
}

EXPORT int fmi3GetFloat64(void *instance, const uint32_t *vrs, size_t nvr, double *values,
                          size_t nvalues) {
    stair_t *s = instance;
    size_t i;
    if (nvr != nvalues) return fail(s, "one value per Float64 reference");
    for (i = 0; i < nvr; i++) {
        if (vrs[i] != 0) return fail(s, "unknown Float64 value reference");
        values[i] = s->time;
    }
    return 0;
}

EXPORT int fmi3SetFloat64(void *instance, const uint32_t *vrs, size_t nvr, const double *values,
                          size_t nvalues) {
    (void)vrs, (void)values;
    return nvr == 0 && nvalues == 0 ? 0 : fail(instance, "no Float64 can be set");
}

EXPORT int fmi3GetInt32(void *instance, const uint32_t *vrs, size_t nvr, int32_t *values,
                        size_t nvalues) {
    stair_t *s = instance;
    size_t i;
    if (nvr != nvalues) return fail(s, "one value per Int32 reference");
    for (i = 0; i < nvr; i++) {
        if (vrs[i] != 1) return fail(s, "unknown Int32 value reference");
        values[i] = s->counter;
    }
    return 0;
}

EXPORT int fmi3SetInt32(void *instance, const uint32_t *vrs, size_t nvr, const int32_t *values,
                        size_t nvalues) {
    (void)vrs, (void)values;
    return nvr == 0 && nvalues == 0 ? 0 : fail(instance, "counter is an output");
}
