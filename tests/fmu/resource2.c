/*
 * A test FMU (FMI 2.0 co-simulation) that reads a file from its resources
 * folder at instantiation, found through fmuResourceLocation (a file://
 * URI): `y` (Integer output) is the file's first byte, upper-cased when the
 * Boolean parameter `upper` is true; `found` (an Enumeration output) says
 * whether the file was there (1) or not (2). No inputs.
 *
 * Value references: Real 0 time; Integer 0 y, 1 found; Boolean 0 upper.
 */
#include <ctype.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define EXPORT __attribute__((visibility("default")))

typedef void (*logger_fn)(void *env, const char *name, int status, const char *category,
                          const char *message, ...);
typedef struct {
    logger_fn logger;
    void *allocate, *free, *step_finished;
    void *env;
} callbacks_t;

typedef struct {
    double time;
    int first, found, upper;
    logger_fn logger;
    void *env;
} resource_t;

static int hex(char c) {
    return isdigit((unsigned char)c) ? c - '0' : (tolower((unsigned char)c) - 'a' + 10) & 15;
}

/* The first byte of <location>/y.txt, or -1. */
static int first_byte(const char *location) {
    char path[4096];
    size_t n = 0;
    FILE *f;
    int c;
    if (strncmp(location, "file://", 7) != 0) return -1;
    for (location += 7; *location && n + 8 < sizeof path; location++) {
        if (*location == '%' && location[1] && location[2]) {
            path[n++] = (char)(hex(location[1]) * 16 + hex(location[2]));
            location += 2;
        } else {
            path[n++] = *location;
        }
    }
    if (n > 0 && path[n - 1] != '/') path[n++] = '/';
    strcpy(path + n, "y.txt");
    f = fopen(path, "rb");
    if (!f) return -1;
    c = fgetc(f);
    fclose(f);
    return c == EOF ? -1 : c;
}

EXPORT void *fmi2Instantiate(const char *name, int type, const char *guid, const char *location,
                             const callbacks_t *callbacks, int visible, int logging) {
    resource_t *s;
    (void)name, (void)visible, (void)logging;
    if (type != 1 || !guid || strcmp(guid, "{resource2-test-guid}") != 0 || !location) return NULL;
    s = calloc(1, sizeof *s);
    if (!s) return NULL;
    s->first = first_byte(location);
    s->found = s->first >= 0 ? 1 : 2;
    s->logger = callbacks ? callbacks->logger : NULL;
    s->env = callbacks ? callbacks->env : NULL;
    return s;
}

EXPORT void fmi2FreeInstance(void *c) { free(c); }

static int fail(resource_t *s, const char *message) {
    if (s->logger) s->logger(s->env, "resource2", 3, "logStatusError", message);
    return 3;
}

EXPORT int fmi2SetupExperiment(void *c, int tol_defined, double tol, double t0, int stop_defined,
                               double stop) {
    (void)tol_defined, (void)tol, (void)stop_defined, (void)stop;
    ((resource_t *)c)->time = t0;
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
    (void)no_set_prior;
    ((resource_t *)c)->time = t + h;
    return 0;
}

EXPORT int fmi2Terminate(void *c) {
    (void)c;
    return 0;
}

EXPORT int fmi2Reset(void *c) {
    resource_t *s = c;
    s->time = 0.0;
    s->upper = 0;
    return 0;
}

EXPORT int fmi2GetReal(void *c, const unsigned *vrs, size_t nvr, double *values) {
    size_t i;
    for (i = 0; i < nvr; i++) {
        if (vrs[i] != 0) return fail(c, "unknown Real value reference");
        values[i] = ((resource_t *)c)->time;
    }
    return 0;
}

EXPORT int fmi2SetReal(void *c, const unsigned *vrs, size_t nvr, const double *values) {
    (void)vrs, (void)values;
    return nvr == 0 ? 0 : fail(c, "no Real can be set");
}

EXPORT int fmi2GetInteger(void *c, const unsigned *vrs, size_t nvr, int *values) {
    resource_t *s = c;
    size_t i;
    for (i = 0; i < nvr; i++) {
        if (vrs[i] == 0) values[i] = s->upper && s->first >= 0 ? toupper(s->first) : s->first;
        else if (vrs[i] == 1) values[i] = s->found;
        else return fail(s, "unknown Integer value reference");
    }
    return 0;
}

EXPORT int fmi2SetInteger(void *c, const unsigned *vrs, size_t nvr, const int *values) {
    (void)vrs, (void)values;
    return nvr == 0 ? 0 : fail(c, "y and found are outputs");
}

EXPORT int fmi2GetBoolean(void *c, const unsigned *vrs, size_t nvr, int *values) {
    size_t i;
    for (i = 0; i < nvr; i++) {
        if (vrs[i] != 0) return fail(c, "unknown Boolean value reference");
        values[i] = ((resource_t *)c)->upper;
    }
    return 0;
}

EXPORT int fmi2SetBoolean(void *c, const unsigned *vrs, size_t nvr, const int *values) {
    size_t i;
    for (i = 0; i < nvr; i++) {
        if (vrs[i] != 0) return fail(c, "unknown Boolean value reference");
        ((resource_t *)c)->upper = values[i] != 0;
    }
    return 0;
}
