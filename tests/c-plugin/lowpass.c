/*
 * c-lowpass: a physrc plugin written in plain C99 against physrc.h, to show
 * (and test) that the ABI needs no Rust. It is a bank of two first-order
 * low-pass filters, tau dy/dt = gain u - y, discretized exactly over each
 * step (u held constant): y += (1 - exp(-h / tau)) (gain u - y).
 *
 * Everything the header demands is done by hand here: the lifecycle state
 * machine, argument checks, finite inputs, h > 0, state snapshots, reasons
 * for every non-OK status through the log callback and last_error.
 *
 * Build: cc -std=c99 -Wall -Wextra -Werror -pedantic -shared -fPIC
 *           -I interfaces/include lowpass.c -o libc_lowpass.so -lm
 *
 * The FIXTURE_* macros at the top let tests/fixtures/c/ build broken
 * variants of this plugin, each with exactly one defect; unset, they
 * change nothing.
 */
#include "physrc.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- Fault injection for tests/fixtures (no effect unless defined) ---- */
#ifndef FIXTURE_ID
#define FIXTURE_ID "c-lowpass"
#endif
#ifndef FIXTURE_ABI_MAJOR
#define FIXTURE_ABI_MAJOR PHYSRC_ABI_MAJOR
#endif
#ifndef FIXTURE_AFTER_STEP
#define FIXTURE_AFTER_STEP(inst) ((void)(inst))
#endif
#ifndef FIXTURE_ON_TERMINATE
#define FIXTURE_ON_TERMINATE(inst) ((void)(inst))
#endif
/* FIXTURE_STEP_IN_ANY_STATE: skip do_step's state check. */
/* FIXTURE_DIMENSION: one ABI 1.1 dimension entry the plugin does not honour. */

/* ---- Variables ---------------------------------------------------------- */

#define CHANNELS 2

enum { VR_TAU = 0, VR_GAIN = 1, VR_U = 2, VR_Y = 3, VR_STEPS = 4, VR_ALPHA = 5 };

static const double tau_start[1] = {0.1};
static const double gain_start[1] = {1.0};
static const double zeros[CHANNELS] = {0.0, 0.0};
static const int64_t steps_start[1] = {0};

static const physrc_variable_t variables[] = {
    {sizeof(physrc_variable_t), "tau", VR_TAU, PHYSRC_TYPE_F64, PHYSRC_CAUSALITY_PARAMETER, 1,
     tau_start, NULL, "s", "time constant of both filters, > 0"},
    {sizeof(physrc_variable_t), "gain", VR_GAIN, PHYSRC_TYPE_F64, PHYSRC_CAUSALITY_PARAMETER, 1,
     gain_start, NULL, "", "static gain of both filters"},
    {sizeof(physrc_variable_t), "u", VR_U, PHYSRC_TYPE_F64, PHYSRC_CAUSALITY_INPUT, CHANNELS,
     zeros, NULL, "", "filter inputs, held over each step"},
    {sizeof(physrc_variable_t), "y", VR_Y, PHYSRC_TYPE_F64, PHYSRC_CAUSALITY_OUTPUT, CHANNELS,
     zeros, NULL, "", "filter outputs"},
    {sizeof(physrc_variable_t), "steps", VR_STEPS, PHYSRC_TYPE_I64, PHYSRC_CAUSALITY_OUTPUT, 1,
     NULL, steps_start, "", "steps taken since exit_initialization"},
    {sizeof(physrc_variable_t), "alpha", VR_ALPHA, PHYSRC_TYPE_F64, PHYSRC_CAUSALITY_LOCAL, 1,
     zeros, NULL, "", "1 - exp(-h/tau) of the last step"},
};

#define VARIABLE_COUNT (sizeof variables / sizeof variables[0])

#if PHYSRC_ABI_MINOR >= 1
#ifdef FIXTURE_DIMENSION
static const physrc_dimension_t dimensions[] = {FIXTURE_DIMENSION};
#define DIMENSION_COUNT 1u
#define DIMENSION_TABLE dimensions
#else
#define DIMENSION_COUNT 0u
#define DIMENSION_TABLE NULL
#endif
#endif

static const physrc_descriptor_t descriptor = {
    sizeof(physrc_descriptor_t),
    FIXTURE_ID,
    "Low-pass filter bank (C)",
    "1.0.0",
    "Two first-order low-pass filters, exactly discretized; a reference plugin written in C99.",
    PHYSRC_ROLE_MODEL,
    PHYSRC_CAP_STATE | PHYSRC_CAP_DETERMINISTIC,
    (uint32_t)VARIABLE_COUNT,
    variables,
#if PHYSRC_ABI_MINOR >= 1
    /* ABI 1.1: no array here follows a structural parameter (unless a fixture
     * claims one). The same source also builds against the 1.0 header, whose
     * descriptor ends above. */
    DIMENSION_COUNT,
    DIMENSION_TABLE,
#endif
};

/* ---- Instances ---------------------------------------------------------- */

typedef enum { INSTANTIATED, INITIALIZATION, STEP, TERMINATED } phase_t;

static const char *phase_name(phase_t p) {
    switch (p) {
    case INSTANTIATED: return "INSTANTIATED";
    case INITIALIZATION: return "INITIALIZATION";
    case STEP: return "STEP";
    default: return "TERMINATED";
    }
}

struct physrc_instance {
    physrc_host_t host; /* log == NULL if the host gave none */
    phase_t phase;
    double tau, gain, u[CHANNELS], y[CHANNELS], alpha;
    int64_t steps;
    char error[256];
};

/* A snapshot: everything dynamic, plus the parameters to refuse a foreign one. */
#define SNAPSHOT_MAGIC 0x4c505331u /* "LPS1" */
typedef struct {
    uint32_t magic;
    uint32_t size;
    double tau, gain, u[CHANNELS], y[CHANNELS], alpha;
    int64_t steps;
} snapshot_t;

static void set_start_values(physrc_instance_t *inst) {
    inst->phase = INSTANTIATED;
    inst->tau = tau_start[0];
    inst->gain = gain_start[0];
    memcpy(inst->u, zeros, sizeof inst->u);
    memcpy(inst->y, zeros, sizeof inst->y);
    inst->alpha = 0.0;
    inst->steps = 0;
}

/* Record the reason for a non-OK status and pass it to the host's log. */
static physrc_status_t fail(physrc_instance_t *inst, physrc_status_t status, const char *format, ...) {
    va_list args;
    va_start(args, format);
    vsnprintf(inst->error, sizeof inst->error, format, args);
    va_end(args);
    if (inst->host.log != NULL) {
        inst->host.log(inst->host.host_data, status, FIXTURE_ID, inst->error);
    }
    return status;
}

static physrc_status_t ok(physrc_instance_t *inst) {
    inst->error[0] = '\0';
    return PHYSRC_OK;
}

static physrc_instance_t *instantiate(const physrc_component_t *component, const physrc_host_t *host,
                                      const char *instance_name) {
    physrc_instance_t *inst = calloc(1, sizeof *inst);
    (void)component;
    (void)instance_name; /* not kept: messages carry the component id */
    if (inst == NULL) {
        return NULL;
    }
    /* An older, smaller host struct may lack `log`: then log nothing. */
    if (host != NULL && host->struct_size >= sizeof(physrc_host_t)) {
        inst->host = *host;
    }
    set_start_values(inst);
    return inst;
}

static void free_instance(physrc_instance_t *inst) { free(inst); }

/* Where an f64 variable lives in the instance, or NULL if `vr` is no f64 variable. */
static double *f64_slot(physrc_instance_t *inst, uint32_t vr, size_t *length) {
    *length = 1;
    switch (vr) {
    case VR_TAU: return &inst->tau;
    case VR_GAIN: return &inst->gain;
    case VR_U: *length = CHANNELS; return inst->u;
    case VR_Y: *length = CHANNELS; return inst->y;
    case VR_ALPHA: return &inst->alpha;
    default: return NULL;
    }
}

static const physrc_variable_t *variable(uint32_t vr) {
    size_t i;
    for (i = 0; i < VARIABLE_COUNT; i++) {
        if (variables[i].value_ref == vr) {
            return &variables[i];
        }
    }
    return NULL;
}

/*
 * Check a get/set request: array pointers, known references of type `type`,
 * causality legal in this phase when setting, total length == nvalues.
 */
static physrc_status_t check_request(physrc_instance_t *inst, const uint32_t *vrs, size_t nvr,
                                     const void *values, size_t nvalues, int32_t type, int setting) {
    size_t i, total = 0;
    if (nvr > 0 && vrs == NULL) {
        return fail(inst, PHYSRC_ERROR, "vrs is NULL but nvr is %lu", (unsigned long)nvr);
    }
    if (nvalues > 0 && values == NULL) {
        return fail(inst, PHYSRC_ERROR, "values is NULL but nvalues is %lu", (unsigned long)nvalues);
    }
    for (i = 0; i < nvr; i++) {
        const physrc_variable_t *v = variable(vrs[i]);
        if (v == NULL) {
            return fail(inst, PHYSRC_ERROR, "unknown value reference %u", (unsigned)vrs[i]);
        }
        if (v->type != type) {
            return fail(inst, PHYSRC_ERROR, "variable '%s' is %s, not %s", v->name,
                        v->type == PHYSRC_TYPE_F64 ? "f64" : "i64", type == PHYSRC_TYPE_F64 ? "f64" : "i64");
        }
        if (setting) {
            int legal = 0;
            if (v->causality == PHYSRC_CAUSALITY_PARAMETER) {
                legal = inst->phase == INSTANTIATED || inst->phase == INITIALIZATION;
            } else if (v->causality == PHYSRC_CAUSALITY_INPUT) {
                legal = inst->phase != TERMINATED;
            } else {
                return fail(inst, PHYSRC_ERROR, "variable '%s' is an %s and cannot be set", v->name,
                            v->causality == PHYSRC_CAUSALITY_OUTPUT ? "output" : "local");
            }
            if (!legal) {
                return fail(inst, PHYSRC_ERROR, "variable '%s' cannot be set in state %s", v->name,
                            phase_name(inst->phase));
            }
        }
        total += v->length;
    }
    if (total != nvalues) {
        return fail(inst, PHYSRC_ERROR, "the value references need %lu values, got %lu",
                    (unsigned long)total, (unsigned long)nvalues);
    }
    return PHYSRC_OK;
}

static physrc_status_t set_f64(physrc_instance_t *inst, const uint32_t *vrs, size_t nvr,
                               const double *values, size_t nvalues) {
    size_t i, at = 0, length;
    physrc_status_t status;
    if (inst == NULL) {
        return PHYSRC_ERROR;
    }
    status = check_request(inst, vrs, nvr, values, nvalues, PHYSRC_TYPE_F64, 1);
    if (status != PHYSRC_OK) {
        return status;
    }
    for (i = 0; i < nvr; i++) { /* all or nothing: check every value before writing */
        size_t k;
        f64_slot(inst, vrs[i], &length);
        for (k = 0; k < length; k++) {
            if (!isfinite(values[at + k])) {
                return fail(inst, PHYSRC_ERROR, "variable '%s' element %lu must be finite",
                            variable(vrs[i])->name, (unsigned long)k);
            }
        }
        at += length;
    }
    at = 0;
    for (i = 0; i < nvr; i++) {
        double *slot = f64_slot(inst, vrs[i], &length);
        memcpy(slot, values + at, length * sizeof *slot);
        at += length;
    }
    return ok(inst);
}

static physrc_status_t get_f64(physrc_instance_t *inst, const uint32_t *vrs, size_t nvr, double *values,
                               size_t nvalues) {
    size_t i, at = 0, length;
    physrc_status_t status;
    if (inst == NULL) {
        return PHYSRC_ERROR;
    }
    status = check_request(inst, vrs, nvr, values, nvalues, PHYSRC_TYPE_F64, 0);
    if (status != PHYSRC_OK) {
        return status;
    }
    for (i = 0; i < nvr; i++) {
        const double *slot = f64_slot(inst, vrs[i], &length);
        memcpy(values + at, slot, length * sizeof *slot);
        at += length;
    }
    return ok(inst);
}

static physrc_status_t set_i64(physrc_instance_t *inst, const uint32_t *vrs, size_t nvr,
                               const int64_t *values, size_t nvalues) {
    if (inst == NULL) {
        return PHYSRC_ERROR;
    }
    /* The only i64 variable is an output, so only an empty request gets past this. */
    if (check_request(inst, vrs, nvr, values, nvalues, PHYSRC_TYPE_I64, 1) != PHYSRC_OK) {
        return PHYSRC_ERROR;
    }
    return ok(inst);
}

static physrc_status_t get_i64(physrc_instance_t *inst, const uint32_t *vrs, size_t nvr, int64_t *values,
                               size_t nvalues) {
    size_t i;
    physrc_status_t status;
    if (inst == NULL) {
        return PHYSRC_ERROR;
    }
    status = check_request(inst, vrs, nvr, values, nvalues, PHYSRC_TYPE_I64, 0);
    if (status != PHYSRC_OK) {
        return status;
    }
    for (i = 0; i < nvr; i++) {
        values[i] = inst->steps; /* the one i64 variable, length 1 */
    }
    return ok(inst);
}

static physrc_status_t enter_initialization(physrc_instance_t *inst, double start_time) {
    if (inst == NULL) {
        return PHYSRC_ERROR;
    }
    if (inst->phase != INSTANTIATED) {
        return fail(inst, PHYSRC_ERROR, "enter_initialization is not allowed in state %s",
                    phase_name(inst->phase));
    }
    if (!isfinite(start_time)) {
        return fail(inst, PHYSRC_ERROR, "start_time must be finite");
    }
    inst->phase = INITIALIZATION;
    return ok(inst);
}

static physrc_status_t exit_initialization(physrc_instance_t *inst) {
    if (inst == NULL) {
        return PHYSRC_ERROR;
    }
    if (inst->phase != INITIALIZATION) {
        return fail(inst, PHYSRC_ERROR, "exit_initialization is not allowed in state %s",
                    phase_name(inst->phase));
    }
    if (!(inst->tau > 0.0)) {
        return fail(inst, PHYSRC_ERROR, "parameter 'tau' must be > 0, got %g", inst->tau);
    }
    inst->phase = STEP;
    return ok(inst);
}

static physrc_status_t do_step(physrc_instance_t *inst, double t, double h) {
    int i;
    if (inst == NULL) {
        return PHYSRC_ERROR;
    }
#ifndef FIXTURE_STEP_IN_ANY_STATE
    if (inst->phase != STEP) {
        return fail(inst, PHYSRC_ERROR, "do_step is not allowed in state %s", phase_name(inst->phase));
    }
#endif
    if (!(isfinite(h) && h > 0.0)) {
        return fail(inst, PHYSRC_ERROR, "step size h must be finite and > 0, got %g", h);
    }
    if (!isfinite(t)) {
        return fail(inst, PHYSRC_ERROR, "time t must be finite");
    }
    inst->alpha = -expm1(-h / inst->tau);
    for (i = 0; i < CHANNELS; i++) {
        inst->y[i] += inst->alpha * (inst->gain * inst->u[i] - inst->y[i]);
    }
    inst->steps += 1;
    FIXTURE_AFTER_STEP(inst);
    return ok(inst);
}

static physrc_status_t terminate(physrc_instance_t *inst) {
    if (inst == NULL) {
        return PHYSRC_ERROR;
    }
    FIXTURE_ON_TERMINATE(inst);
    if (inst->phase != INITIALIZATION && inst->phase != STEP) {
        return fail(inst, PHYSRC_ERROR, "terminate is not allowed in state %s", phase_name(inst->phase));
    }
    inst->phase = TERMINATED;
    return ok(inst);
}

static physrc_status_t reset(physrc_instance_t *inst) {
    if (inst == NULL) {
        return PHYSRC_ERROR;
    }
    set_start_values(inst);
    return ok(inst);
}

static physrc_status_t state_size(physrc_instance_t *inst, size_t *size) {
    if (inst == NULL) {
        return PHYSRC_ERROR;
    }
    if (size == NULL) {
        return fail(inst, PHYSRC_ERROR, "size is NULL");
    }
    if (inst->phase != STEP) {
        return fail(inst, PHYSRC_ERROR, "state snapshots are only available in state STEP, not %s",
                    phase_name(inst->phase));
    }
    *size = sizeof(snapshot_t);
    return ok(inst);
}

static physrc_status_t get_state(physrc_instance_t *inst, uint8_t *buffer, size_t size) {
    snapshot_t s;
    if (inst == NULL) {
        return PHYSRC_ERROR;
    }
    if (inst->phase != STEP) {
        return fail(inst, PHYSRC_ERROR, "get_state is only allowed in state STEP, not %s",
                    phase_name(inst->phase));
    }
    if (buffer == NULL || size != sizeof s) {
        return fail(inst, PHYSRC_ERROR, "get_state needs a buffer of %lu bytes", (unsigned long)sizeof s);
    }
    memset(&s, 0, sizeof s); /* padding too, so equal states give equal bytes */
    s.magic = SNAPSHOT_MAGIC;
    s.size = (uint32_t)sizeof s;
    s.tau = inst->tau;
    s.gain = inst->gain;
    memcpy(s.u, inst->u, sizeof s.u);
    memcpy(s.y, inst->y, sizeof s.y);
    s.alpha = inst->alpha;
    s.steps = inst->steps;
    memcpy(buffer, &s, sizeof s);
    return ok(inst);
}

static physrc_status_t set_state(physrc_instance_t *inst, const uint8_t *buffer, size_t size) {
    snapshot_t s;
    if (inst == NULL) {
        return PHYSRC_ERROR;
    }
    if (inst->phase != STEP) {
        return fail(inst, PHYSRC_ERROR, "set_state is only allowed in state STEP, not %s",
                    phase_name(inst->phase));
    }
    if (buffer == NULL || size != sizeof s) {
        return fail(inst, PHYSRC_ERROR, "a snapshot has %lu bytes, got %lu", (unsigned long)sizeof s,
                    (unsigned long)size);
    }
    memcpy(&s, buffer, sizeof s);
    if (s.magic != SNAPSHOT_MAGIC || s.size != sizeof s) {
        return fail(inst, PHYSRC_ERROR, "the buffer is not a snapshot of this component");
    }
    if (s.tau != inst->tau || s.gain != inst->gain) {
        return fail(inst, PHYSRC_ERROR, "the snapshot was taken with other parameters");
    }
    memcpy(inst->u, s.u, sizeof s.u);
    memcpy(inst->y, s.y, sizeof s.y);
    inst->alpha = s.alpha;
    inst->steps = s.steps;
    return ok(inst);
}

static const char *last_error(physrc_instance_t *inst) { return inst == NULL ? "" : inst->error; }

/* ---- Component, factory, entry ------------------------------------------ */

static const physrc_component_t component_table = {
    sizeof(physrc_component_t),
    &descriptor,
    instantiate,
    free_instance,
    set_f64,
    get_f64,
    set_i64,
    get_i64,
    enter_initialization,
    exit_initialization,
    do_step,
    terminate,
    reset,
    state_size,
    get_state,
    set_state,
    last_error,
#if PHYSRC_ABI_MINOR >= 2
    NULL, /* terminate_requested: the filter never ends a run itself */
#endif
};

static uint32_t component_count(void) { return 1; }

static const physrc_component_t *component(uint32_t index) {
    return index == 0 ? &component_table : NULL;
}

static const physrc_entry_t entry = {
    sizeof(physrc_entry_t),
    {FIXTURE_ABI_MAJOR, PHYSRC_ABI_MINOR, PHYSRC_ABI_PATCH},
    component_count,
    component,
};

PHYSRC_EXPORT const physrc_entry_t *physrc_get_entry(void) { return &entry; }
