/*
 * A hand-written FMI 2.0 co-simulation FMU for the tests: a shift register
 * of LENGTH cells (x[0] = gain * the latest input), so its linear memory
 * capacity is exactly LENGTH. FMI 2.0 has no arrays: the cells are the
 * scalars x[0] ... x[LENGTH-1]. Only the functions physrc's importer calls
 * are defined.
 *
 * Value references: 0 gain (parameter), 1 u (input), 2 .. LENGTH+1 the
 * cells, LENGTH+2 steps (Integer output).
 */
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

#define LENGTH 12
#define EXPORT __attribute__((visibility("default")))

typedef void (*logger_t)(void *env, const char *name, int status, const char *category,
                         const char *message, ...);
typedef struct {
    logger_t logger;
    void *(*allocate)(size_t, size_t);
    void (*free)(void *);
    void (*step_finished)(void *, int);
    void *env;
} callbacks_t;

typedef struct {
    double gain, u, x[LENGTH];
    int steps;
} shift_t;

static void reset(shift_t *s) {
    memset(s, 0, sizeof *s);
    s->gain = 1.0;
}

EXPORT void *fmi2Instantiate(const char *name, int type, const char *guid, const char *location,
                             const callbacks_t *callbacks, int visible, int logging) {
    shift_t *s;
    (void)location, (void)visible, (void)logging;
    if (type != 1 || !guid || strcmp(guid, "{shift2-test-guid}") != 0) {
        if (callbacks && callbacks->logger)
            callbacks->logger(callbacks->env, name, 3, "logStatusError", "wrong type or guid");
        return NULL;
    }
    s = calloc(1, sizeof *s);
    if (s) reset(s);
    return s;
}

EXPORT void fmi2FreeInstance(void *c) { free(c); }

EXPORT int fmi2SetupExperiment(void *c, int tol_defined, double tol, double start,
                               int stop_defined, double stop) {
    (void)c, (void)tol_defined, (void)tol, (void)start, (void)stop_defined, (void)stop;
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

EXPORT int fmi2DoStep(void *c, double t, double h, int new_step) {
    shift_t *s = c;
    (void)t, (void)h, (void)new_step;
    memmove(s->x + 1, s->x, (LENGTH - 1) * sizeof s->x[0]);
    s->x[0] = s->gain * s->u;
    s->steps += 1;
    return 0;
}

EXPORT int fmi2Terminate(void *c) {
    (void)c;
    return 0;
}

EXPORT int fmi2Reset(void *c) {
    reset(c);
    return 0;
}

EXPORT int fmi2GetReal(void *c, const unsigned *vrs, size_t n, double *values) {
    shift_t *s = c;
    size_t i;
    for (i = 0; i < n; i++) {
        if (vrs[i] == 0) values[i] = s->gain;
        else if (vrs[i] == 1) values[i] = s->u;
        else if (vrs[i] >= 2 && vrs[i] < 2 + LENGTH) values[i] = s->x[vrs[i] - 2];
        else return 3;
    }
    return 0;
}

EXPORT int fmi2SetReal(void *c, const unsigned *vrs, size_t n, const double *values) {
    shift_t *s = c;
    size_t i;
    for (i = 0; i < n; i++) {
        if (vrs[i] == 0) s->gain = values[i];
        else if (vrs[i] == 1) s->u = values[i];
        else return 3;
    }
    return 0;
}

EXPORT int fmi2GetInteger(void *c, const unsigned *vrs, size_t n, int *values) {
    shift_t *s = c;
    size_t i;
    for (i = 0; i < n; i++) {
        if (vrs[i] != LENGTH + 2) return 3;
        values[i] = s->steps;
    }
    return 0;
}

EXPORT int fmi2SetInteger(void *c, const unsigned *vrs, size_t n, const int *values) {
    (void)c, (void)vrs, (void)values;
    return n == 0 ? 0 : 3;
}
