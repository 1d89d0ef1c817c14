/*
 * The FMI 2.0 counterpart of stair3.c: `counter` (Integer output) starts
 * at 1 and counts up once per simulated second; the step that reaches 10
 * (at t = 9) returns fmi2Discard, and fmi2GetBooleanStatus(fmi2Terminated)
 * then says the FMU asks to end the simulation, with fmi2LastSuccessfulTime
 * 9. Only the functions physrc's importer calls are defined.
 *
 * Variables (value references): Real 0 time (independent), Integer 0 counter.
 */
#include <math.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

#define EXPORT __attribute__((visibility("default")))
#define LAST 10

typedef void (*logger_fn)(void *env, const char *name, int status, const char *category,
                          const char *message, ...);
typedef struct {
    logger_fn logger;
    void *allocate, *free, *step_finished;
    void *env;
} callbacks_t;

typedef struct {
    double time, next_event;
    int counter, terminated;
    logger_fn logger;
    void *env;
} stair_t;

static void start(stair_t *s) {
    s->time = 0.0;
    s->next_event = 1.0;
    s->counter = 1;
    s->terminated = 0;
}

static int fail(stair_t *s, const char *message) {
    if (s->logger) s->logger(s->env, "stair2", 3, "logStatusError", message);
    return 3;
}

EXPORT void *fmi2Instantiate(const char *name, int type, const char *guid, const char *location,
                             const callbacks_t *callbacks, int visible, int logging) {
    stair_t *s;
    (void)name, (void)location, (void)visible, (void)logging;
    if (type != 1 || !guid || strcmp(guid, "{stair2-test-guid}") != 0) return NULL;
    s = calloc(1, sizeof *s);
    if (!s) return NULL;
    start(s);
    s->logger = callbacks ? callbacks->logger : NULL;
    s->env = callbacks ? callbacks->env : NULL;
    return s;
}

EXPORT void fmi2FreeInstance(void *c) { free(c); }

EXPORT int fmi2SetupExperiment(void *c, int tol_defined, double tol, double t0, int stop_defined,
                               double stop) {
    (void)tol_defined, (void)tol, (void)stop_defined, (void)stop;
    ((stair_t *)c)->time = t0;
    return 0;
}

EXPORT int fmi2EnterInitializationMode(void *c) {
    (void)c;
    return 0;
}

EXPORT int fmi2ExitInitializationMode(void *c) {
    (void)c;
    return 0;
}

EXPORT int fmi2DoStep(void *c, double t, double h, int no_set_prior) {
    stair_t *s = c;
    double end = t + h;
    (void)no_set_prior;
    if (s->terminated) return fail(s, "the simulation has ended (counter reached its last value)");
    if (fabs(t - s->time) > 1e-9 * fmax(1.0, fabs(t)))
        return fail(s, "currentCommunicationPoint is not the time the FMU reached");
    while (s->next_event <= end + 1e-9 * fmax(1.0, end)) {
        s->counter += 1;
        s->time = s->next_event;
        s->next_event += 1.0;
        if (s->counter >= LAST) {
            s->terminated = 1;
            return 2; /* fmi2Discard: see fmi2GetBooleanStatus */
        }
    }
    s->time = end;
    return 0;
}

EXPORT int fmi2GetBooleanStatus(void *c, int kind, int *value) {
    if (kind != 3) return 2; /* only fmi2Terminated is known */
    *value = ((stair_t *)c)->terminated;
    return 0;
}

EXPORT int fmi2GetRealStatus(void *c, int kind, double *value) {
    if (kind != 2) return 2; /* only fmi2LastSuccessfulTime is known */
    *value = ((stair_t *)c)->time;
    return 0;
}

EXPORT int fmi2Terminate(void *c) {
    (void)c;
    return 0;
}

EXPORT int fmi2Reset(void *c) {
    start(c);
    return 0;
}

EXPORT int fmi2GetReal(void *c, const unsigned *vrs, size_t nvr, double *values) {
    size_t i;
    for (i = 0; i < nvr; i++) {
        if (vrs[i] != 0) return fail(c, "unknown Real value reference");
        values[i] = ((stair_t *)c)->time;
    }
    return 0;
}

EXPORT int fmi2SetReal(void *c, const unsigned *vrs, size_t nvr, const double *values) {
    (void)vrs, (void)values;
    return nvr == 0 ? 0 : fail(c, "no Real can be set");
}

EXPORT int fmi2GetInteger(void *c, const unsigned *vrs, size_t nvr, int *values) {
    size_t i;
    for (i = 0; i < nvr; i++) {
        if (vrs[i] != 0) return fail(c, "unknown Integer value reference");
        values[i] = ((stair_t *)c)->counter;
    }
    return 0;
}

EXPORT int fmi2SetInteger(void *c, const unsigned *vrs, size_t nvr, const int *values) {
    (void)vrs, (void)values;
    return nvr == 0 ? 0 : fail(c, "counter is an output");
}
