/*
 * A test FMU (FMI 3.0 co-simulation) with variables of many types, like a
 * feedthrough: Float64, Boolean, Int8, Int16, Int32, UInt32, UInt64 and an
 * enumeration as parameters, inputs and outputs, plus a String output
 * physrc does not map. Its outputs have no start values: they are
 * calculated from the parameters and inputs whenever read, so they change
 * during initialization. Its model description has no `version`.
 *
 * Value references: 0 time, 1 k, 2 u, 3 y = k*u, 4 flag, 5 flag_out = !flag,
 * 6 n, 7 count = n + steps, 8 small, 9 small_out = 2*small, 10 big,
 * 11 big_out = big + 1, 12 mode, 13 mode_out = mode, 14 label.
 */
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#define EXPORT __attribute__((visibility("default")))

typedef void (*log_fn)(void *env, int status, const char *category, const char *message);

typedef struct {
    double time, k, u;
    bool flag;
    int32_t n, steps;
    int8_t small;
    uint64_t big;
    int64_t mode;
    void *env;
    log_fn log;
} types_t;

static void start(types_t *s) {
    s->time = 0.0;
    s->k = 2.0;
    s->u = 1.0;
    s->flag = false;
    s->n = 5;
    s->steps = 0;
    s->small = -3;
    s->big = 7;
    s->mode = 2;
}

static int fail(types_t *s, const char *message) {
    if (s->log) s->log(s->env, 3, "logStatusError", message);
    return 3;
}

EXPORT void *fmi3InstantiateCoSimulation(const char *name, const char *token, const char *resources,
                                         bool visible, bool logging, bool event_mode,
                                         bool early_return, const uint32_t *required,
                                         size_t n_required, void *env, log_fn log,
                                         void *intermediate) {
    types_t *s;
    (void)name, (void)resources, (void)visible, (void)logging, (void)event_mode;
    (void)early_return, (void)required, (void)n_required, (void)intermediate;
    if (!token || strcmp(token, "{types3-test-token}") != 0) {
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
    ((types_t *)instance)->time = t0;
    return 0;
}

EXPORT int fmi3ExitInitializationMode(void *instance) {
    (void)instance;
    return 0;
}

EXPORT int fmi3DoStep(void *instance, double t, double h, bool no_set_prior, bool *event,
                      bool *terminate, bool *early, double *last) {
    types_t *s = instance;
    (void)no_set_prior;
    s->steps += 1;
    s->time = t + h;
    *event = false;
    *terminate = false;
    *early = false;
    *last = s->time;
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

/* One get and one set per type; every variable is a scalar. `GET` lists
 * the readable references of the type, `SET` the settable ones. */
#define ACCESS(T, NAME, GET, SET)                                                            \
    EXPORT int fmi3Get##NAME(void *instance, const uint32_t *vrs, size_t nvr, T *values,      \
                             size_t nvalues) {                                               \
        types_t *s = instance;                                                               \
        size_t i;                                                                            \
        if (nvr != nvalues) return fail(s, "one value per " #NAME " reference");             \
        for (i = 0; i < nvr; i++) {                                                          \
            switch (vrs[i]) {                                                                \
                GET                                                                          \
            default: return fail(s, "unknown " #NAME " value reference");                    \
            }                                                                                \
        }                                                                                    \
        return 0;                                                                            \
    }                                                                                        \
    EXPORT int fmi3Set##NAME(void *instance, const uint32_t *vrs, size_t nvr, const T *values, \
                             size_t nvalues) {                                               \
        types_t *s = instance;                                                               \
        size_t i;                                                                            \
        (void)values;                                                                        \
        if (nvr != nvalues) return fail(s, "one value per " #NAME " reference");             \
        for (i = 0; i < nvr; i++) {                                                          \
            switch (vrs[i]) {                                                                \
                SET                                                                          \
            default: return fail(s, "this " #NAME " cannot be set");                         \
            }                                                                                \
        }                                                                                    \
        return 0;                                                                            \
    }

ACCESS(double, Float64,
       case 0: values[i] = s->time; break;
       case 1: values[i] = s->k; break;
       case 2: values[i] = s->u; break;
       case 3: values[i] = s->k * s->u; break;,
       case 1: s->k = values[i]; break;
       case 2: s->u = values[i]; break;)
ACCESS(bool, Boolean,
       case 4: values[i] = s->flag; break;
       case 5: values[i] = !s->flag; break;,
       case 4: s->flag = values[i]; break;)
ACCESS(int32_t, Int32,
       case 6: values[i] = s->n; break;
       case 7: values[i] = s->n + s->steps; break;,
       case 6: s->n = values[i]; break;)
ACCESS(int8_t, Int8,
       case 8: values[i] = s->small; break;,
       case 8: s->small = values[i]; break;)
ACCESS(int16_t, Int16,
       case 9: values[i] = (int16_t)(2 * s->small); break;,
)
ACCESS(uint64_t, UInt64,
       case 10: values[i] = s->big; break;,
       case 10: s->big = values[i]; break;)
ACCESS(uint32_t, UInt32,
       case 11: values[i] = (uint32_t)(s->big + 1); break;,
)
ACCESS(int64_t, Int64,
       case 12: values[i] = s->mode; break;
       case 13: values[i] = s->mode; break;,
       case 12:
           if (values[i] < 1 || values[i] > 2) return fail(s, "mode must be off (1) or on (2)");
           s->mode = values[i];
           break;)
