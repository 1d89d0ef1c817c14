/* c-minimal, the smallest physrc model in C99: dy/dt = gain (u - y), solved exactly over each step.
 * Passes `physrc check`; tests/c-plugin/lowpass.c adds logging, integers, snapshots. Build (docs/plugins.md):
 *   cc -std=c99 -shared -fPIC -I interfaces/include -o libc_minimal.so examples/c-plugin/minimal.c -lm */
#include "physrc.h"
#include <math.h>
#include <stdlib.h>

typedef physrc_instance_t inst; typedef physrc_status_t status;
enum { GAIN, U, Y, COUNT }; /* the value references */
enum { INSTANTIATED, INITIALIZATION, STEP, TERMINATED };
static const double start[COUNT] = {1.0, 0.0, 0.0};
#define VAR(name, vr, causality, unit, text) \
    {sizeof(physrc_variable_t), name, vr, PHYSRC_TYPE_F64, causality, 1, &start[vr], NULL, unit, text}
static const physrc_variable_t variables[COUNT] = {
    VAR("gain", GAIN, PHYSRC_CAUSALITY_PARAMETER, "1/s", "rate at which y follows u, > 0"),
    VAR("u", U, PHYSRC_CAUSALITY_INPUT, "", "the input, held over each step"),
    VAR("y", Y, PHYSRC_CAUSALITY_OUTPUT, "", "the filtered input"),
};
static const physrc_descriptor_t descriptor = {
    sizeof(physrc_descriptor_t), "c-minimal", "Minimal C low-pass", "0.1.0", "dy/dt = gain (u - y)",
    PHYSRC_ROLE_MODEL, PHYSRC_CAP_DETERMINISTIC, COUNT, variables, 0, NULL};

struct physrc_instance { int state; double v[COUNT]; const char *error; };
static status ok(inst *s) { s->error = ""; return PHYSRC_OK; }
static status fail(inst *s, const char *why) { if (s != NULL) s->error = why; return PHYSRC_ERROR; }
static status check(inst *s, const uint32_t *vrs, size_t n, const void *x, size_t nx, uint32_t limit) {
    if (s == NULL || n != nx || (n > 0 && (vrs == NULL || x == NULL))) return fail(s, "NULL or wrong count");
    for (size_t i = 0; i < n; i++) if (vrs[i] >= limit) return fail(s, "unknown value reference");
    return ok(s);
}
static status reset(inst *s) {
    if (s != NULL) for (int i = 0; i < COUNT; i++) s->v[i] = start[i];
    return s == NULL ? PHYSRC_ERROR : (s->state = INSTANTIATED, ok(s));
}
static inst *instantiate(const physrc_component_t *c, const physrc_host_t *h, const char *name) {
    inst *s = calloc(1, sizeof *s);
    return reset(s) == PHYSRC_OK ? s : NULL;
}
static void free_instance(inst *s) { free(s); }
static status set_f64(inst *s, const uint32_t *vrs, size_t n, const double *x, size_t nx) {
    if (check(s, vrs, n, x, nx, COUNT) != PHYSRC_OK) return PHYSRC_ERROR;
    for (size_t i = 0; i < n; i++) /* check all before setting any */
        if (vrs[i] == Y || s->state == TERMINATED || (vrs[i] == GAIN && s->state == STEP) || !isfinite(x[i]))
            return fail(s, "this variable cannot be set now, or the value is not finite");
    for (size_t i = 0; i < n; i++) s->v[vrs[i]] = x[i];
    return PHYSRC_OK;
}
static status get_f64(inst *s, const uint32_t *vrs, size_t n, double *x, size_t nx) {
    if (check(s, vrs, n, x, nx, COUNT) != PHYSRC_OK) return PHYSRC_ERROR;
    for (size_t i = 0; i < n; i++) x[i] = s->v[vrs[i]];
    return PHYSRC_OK;
}
/* c-minimal has no integer variables: every value reference of a get_i64 or set_i64 is unknown. */
static status set_i64(inst *s, const uint32_t *vrs, size_t n, const int64_t *x, size_t nx) {
    return check(s, vrs, n, x, nx, 0); }
static status get_i64(inst *s, const uint32_t *vrs, size_t n, int64_t *x, size_t nx) {
    return check(s, vrs, n, x, nx, 0); }
static status move(inst *s, int from, int to) { /* `from`: a bit per state the call is legal in */
    if (s == NULL || !(from >> s->state & 1)) return fail(s, "illegal in this state");
    if (to == STEP && !(s->v[GAIN] > 0.0)) return fail(s, "parameter 'gain' must be > 0");
    return s->state = to, ok(s);
}
static status enter(inst *s, double t) { return move(s, 1 << INSTANTIATED, INITIALIZATION); }
static status leave(inst *s) { return move(s, 1 << INITIALIZATION, STEP); }
static status terminate(inst *s) { return move(s, 1 << INITIALIZATION | 1 << STEP, TERMINATED); }
static status do_step(inst *s, double t, double h) {
    if (s == NULL || s->state != STEP || !isfinite(t) || !isfinite(h) || !(h > 0.0))
        return fail(s, "do_step needs state STEP, a finite t and a finite h > 0");
    s->v[Y] += (1.0 - exp(-s->v[GAIN] * h)) * (s->v[U] - s->v[Y]);
    return ok(s);
}
static const char *last_error(inst *s) { return s->error; }

static const physrc_component_t table = {sizeof(physrc_component_t), &descriptor, instantiate, free_instance,
    set_f64, get_f64, set_i64, get_i64, enter, leave, do_step, terminate, reset, NULL, NULL, NULL, last_error};
static uint32_t count(void) { return 1; }
static const physrc_component_t *component(uint32_t i) { return i == 0 ? &table : NULL; }
static const physrc_entry_t entry = {
    sizeof(physrc_entry_t), {PHYSRC_ABI_MAJOR, PHYSRC_ABI_MINOR, PHYSRC_ABI_PATCH}, count, component};
PHYSRC_EXPORT const physrc_entry_t *physrc_get_entry(void) { return &entry; }
