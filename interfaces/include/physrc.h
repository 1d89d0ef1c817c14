/*
 * physrc.h — the physrc plugin ABI, version 1.2.
 *
 * This header is the authoritative definition of the contract between the
 * physrc host and a plugin library (arm models, input generators, reservoir
 * tasks). It is plain C99. The Rust crate `physrc-abi` mirrors it.
 *
 * Shape
 * -----
 * A plugin is a shared library exporting exactly one symbol,
 * `physrc_get_entry`, which returns a pointer to a static, immutable
 * `physrc_entry_t`. The entry carries the ABI version and a factory that
 * lists the library's components. Each component is described by a static
 * `physrc_descriptor_t` (id, role, variable table) and provides a table of
 * function pointers that operate on opaque instances.
 *
 * Versioning
 * ----------
 * Every struct starts with `struct_size`. New fields are only ever appended
 * at the end; a minor version bump may append fields, a major bump may
 * change anything. The host rejects a library whose `abi_version.major`
 * differs from its own and any struct whose `struct_size` is smaller than
 * its 1.0 size; a field appended by a later minor version is read only when
 * `struct_size` covers it, and is taken as absent otherwise. Structs kept in
 * arrays (physrc_variable_t, physrc_dimension_t) never grow within a major
 * version, since the array stride must not change.
 *
 * ABI 1.1 added array lengths that follow a structural parameter (see
 * "Structural parameters and array lengths" below): two fields at the end
 * of physrc_descriptor_t and the physrc_dimension_t table. A 1.0 library
 * (whose descriptor ends before them) loads unchanged: all its lengths are
 * fixed.
 *
 * ABI 1.2 appended one optional function to physrc_component_t,
 * `terminate_requested`: a do_step that returned DISCARD because the
 * component's model asks to end the simulation (not because the step
 * failed) says so there. A 1.0/1.1 table (whose struct_size ends before it)
 * loads unchanged: its DISCARDs are failed steps.
 *
 * Lifecycle (close to FMI 3.0 co-simulation, without events)
 * ----------------------------------------------------------
 *
 *     instantiate ──► INSTANTIATED ──enter_initialization──► INITIALIZATION
 *                         ▲                                     │
 *                       reset (from any state but FREED)   exit_initialization
 *                         │                                     ▼
 *                     TERMINATED ◄──────terminate────────── STEP
 *                                                          (set inputs,
 *                                                           do_step,
 *                                                           get outputs)*
 *     free_instance: from any state.
 *
 * Which variables may be set in which state:
 *   structural parameters (ABI 1.1): INSTANTIATED
 *   parameters: INSTANTIATED, INITIALIZATION
 *   inputs:     INSTANTIATED, INITIALIZATION, STEP
 *   outputs, locals: never (ERROR)
 * Any variable may be read in any state except FREED; outputs read before
 * `exit_initialization` hold their start values.
 * Any other call order (for example `do_step` before `exit_initialization`,
 * setting a parameter in STEP) returns PHYSRC_ERROR and leaves the instance
 * unchanged.
 *
 * Status semantics (as FMI 3.0)
 * ------------------------------
 *   OK       the call did what was asked.
 *   WARNING  it did, but something deserves the user's attention (logged).
 *   DISCARD  do_step could not complete this step; outputs are not valid
 *            for it; the host may retry with a smaller h or after set_state.
 *   ERROR    the call failed and had no effect on the instance; the instance
 *            may still be used (for example after reset).
 *   FATAL    the instance is unusable (for example a caught panic); the only
 *            legal call left is free_instance.
 * The reason for every non-OK status is reported through the host's log
 * callback and kept as the instance's last error string.
 *
 * Threading
 * ---------
 * Functions reached through `physrc_get_entry` and the factory may be called
 * from any thread at any time. Calls on one instance are serialized by the
 * host (never two at once), but successive calls may come from different
 * threads. Different instances may be used on different threads at the same
 * time, so a plugin keeps no mutable global state.
 *
 * Memory
 * ------
 * Whoever allocates frees. Everything reachable from the entry and the
 * descriptors is owned by the plugin and lives as long as the library is
 * loaded. Strings passed by the host are valid only during the call; the
 * plugin copies what it keeps. Strings returned by the plugin
 * (`last_error`) stay valid until the next call on the same instance.
 * No language runtime types (Rust, C++) cross this boundary.
 *
 * Floating point
 * --------------
 * A call must leave the floating-point control state (rounding mode,
 * exception masks, flush-to-zero) as it found it.
 */
#ifndef PHYSRC_H
#define PHYSRC_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#if defined(_WIN32)
#define PHYSRC_EXPORT __declspec(dllexport)
#else
#define PHYSRC_EXPORT __attribute__((visibility("default")))
#endif

/* ABI version implemented by this header. */
#define PHYSRC_ABI_MAJOR 1
#define PHYSRC_ABI_MINOR 2
#define PHYSRC_ABI_PATCH 0

/* Name of the one symbol a plugin library exports. */
#define PHYSRC_ENTRY_SYMBOL "physrc_get_entry"

/* ---- Status codes ------------------------------------------------------ */

typedef int32_t physrc_status_t;
#define PHYSRC_OK 0
#define PHYSRC_WARNING 1
#define PHYSRC_DISCARD 2
#define PHYSRC_ERROR 3
#define PHYSRC_FATAL 4

/* ---- Enumerations (all int32_t on the wire) ---------------------------- */

/* What a component is for. The host decides where in a trial it goes. */
#define PHYSRC_ROLE_MODEL 0 /* a body: inputs are actuation, outputs are sensed motion */
#define PHYSRC_ROLE_INPUT 1 /* an input generator: output `u` per step */
#define PHYSRC_ROLE_TASK 2  /* a task: input `u`, outputs are targets */

#define PHYSRC_TYPE_F64 0 /* double */
#define PHYSRC_TYPE_I64 1 /* int64_t */

#define PHYSRC_CAUSALITY_PARAMETER 0 /* set before initialization ends, fixed afterwards */
#define PHYSRC_CAUSALITY_INPUT 1     /* set by the host before each step */
#define PHYSRC_CAUSALITY_OUTPUT 2    /* computed by the component, read by the host */
#define PHYSRC_CAUSALITY_LOCAL 3     /* internal, readable for diagnostics only */

/* Capability bits in physrc_descriptor_t.capabilities. */
#define PHYSRC_CAP_STATE ((uint64_t)1 << 0) /* state_size/get_state/set_state are provided */
#define PHYSRC_CAP_DETERMINISTIC \
    ((uint64_t)1 << 1) /* same parameters and inputs give bit-identical outputs */

/* ---- Version ----------------------------------------------------------- */

typedef struct physrc_version {
    uint32_t major;
    uint32_t minor;
    uint32_t patch;
} physrc_version_t;

/* ---- Host callbacks ---------------------------------------------------- */

/*
 * Passed to instantiate; the plugin copies the struct and keeps `host_data`
 * verbatim. `log` may be NULL. `log` may be called from inside any instance
 * call, on the calling thread; `category` and `message` are valid only
 * during the call. `status` is the status the current call will return (or
 * PHYSRC_OK for informational messages).
 */
typedef struct physrc_host {
    uint32_t struct_size;
    void *host_data;
    void (*log)(void *host_data, physrc_status_t status, const char *category,
                const char *message);
} physrc_host_t;

/* ---- Variables --------------------------------------------------------- */

/*
 * One entry of a component's variable table. Scalars have length 1; arrays
 * have length > 1 (or a length given by a structural parameter, see the
 * dimension table below, which may resolve to 1) and are addressed as one value reference whose values are
 * passed contiguously. Value references are unique within a component;
 * names are unique within a component.
 * Exactly one of `start_f64` / `start_i64` is non-NULL, matching `type`, and
 * points to `length` values. All pointers are plugin-owned and static.
 */
typedef struct physrc_variable {
    uint32_t struct_size;
    const char *name;        /* e.g. "pressure"; elements are "pressure[0]" in host UIs */
    uint32_t value_ref;      /* the handle used in get/set calls */
    int32_t type;            /* PHYSRC_TYPE_* */
    int32_t causality;       /* PHYSRC_CAUSALITY_* */
    uint32_t length;         /* >= 1; for a sized array, at the parameter's start value */
    const double *start_f64; /* start values when type == F64 */
    const int64_t *start_i64; /* start values when type == I64 */
    const char *unit;        /* SI unit, "" if dimensionless */
    const char *description; /* one sentence */
} physrc_variable_t;

/* ---- Structural parameters and array lengths (ABI 1.1) ---------------- */

/*
 * The length of an array variable may follow an integer parameter of the
 * same component, as an FMI 3.0 <Dimension valueReference=...> does: a
 * 3-section arm has 9 pressures, a 4-section arm 12. Each entry of the
 * descriptor's dimension table says which array, which parameter, and how
 * many elements one unit of the parameter gives:
 *
 *     resolved length of `value_ref` = factor * (value of `length_ref`)
 *
 * Rules (the host and `physrc check` rely on every one):
 *   - `length_ref` names a scalar I64 variable of causality PARAMETER: a
 *     structural parameter. Its legal values are `min`..=`max` (min >= 1);
 *     every entry naming the same parameter states the same range.
 *   - A structural parameter may be set only in INSTANTIATED. A value
 *     outside `min`..=`max` returns ERROR and changes nothing. So the
 *     resolved lengths are known once parameters are set, before
 *     enter_initialization, and fixed from then on until reset.
 *   - Setting a structural parameter to a new value resizes every array it
 *     sizes and puts those arrays back at their start values (other
 *     variables keep theirs).
 *     A call may not set a structural parameter together with an array it
 *     sizes (ERROR, nothing set).
 *   - The variable table describes the component at the parameter's start
 *     value: `length` == factor * start value. Start values repeat with
 *     period `factor`: element i of a resized array starts at
 *     start[i % factor], so the start array itself has that period.
 *   - get/set count an array at its resolved length; a count made for any
 *     other length returns ERROR.
 *   - reset restores the start value of every structural parameter, and with
 *     it every start length.
 *   - An array has at most one entry; arrays without one have a fixed length.
 * The table is plugin-owned and static like the rest of the descriptor. The
 * struct never grows within major version 1: a later minor version that
 * needs more appends a new table to the descriptor instead.
 */
typedef struct physrc_dimension {
    uint32_t value_ref;  /* the array variable whose length this gives */
    uint32_t length_ref; /* the structural parameter (scalar I64 PARAMETER) */
    uint32_t factor;     /* elements per unit of the parameter, >= 1 */
    uint32_t reserved;   /* 0 */
    int64_t min;         /* smallest legal parameter value, >= 1 */
    int64_t max;         /* largest legal parameter value, >= min */
} physrc_dimension_t;

/* ---- Descriptors ------------------------------------------------------- */

typedef struct physrc_descriptor {
    uint32_t struct_size;
    const char *id;          /* stable, unique machine name: "cc-arm" ([a-z0-9-]+) */
    const char *name;        /* human name */
    const char *version;     /* component version, "1.2.0" */
    const char *description; /* one paragraph */
    int32_t role;            /* PHYSRC_ROLE_* */
    uint64_t capabilities;   /* PHYSRC_CAP_* bits */
    uint32_t variable_count;
    const physrc_variable_t *variables;
    /* ABI 1.1 (present when struct_size covers them; a 1.0 descriptor ends
     * above). The dimension table; 0 and NULL when every length is fixed. */
    uint32_t dimension_count;
    const physrc_dimension_t *dimensions;
} physrc_descriptor_t;

/* ---- Components and instances ------------------------------------------ */

typedef struct physrc_instance physrc_instance_t; /* opaque, plugin-owned */
typedef struct physrc_component physrc_component_t;

/*
 * A component's function table. All functions except `instantiate` take an
 * instance created by this component's `instantiate`. Unless stated,
 * functions return PHYSRC_ERROR for a NULL instance and never cause
 * undefined behaviour on bad arguments they can detect (NULL arrays, wrong
 * counts, unknown value references).
 */
struct physrc_component {
    uint32_t struct_size;
    const physrc_descriptor_t *descriptor;

    /*
     * Create an instance in state INSTANTIATED with every variable at its
     * start value. `host` and `instance_name` are copied. Returns NULL on
     * failure (after logging through `host->log` when possible).
     * Thread: any. Ownership: the host frees the result with free_instance.
     */
    physrc_instance_t *(*instantiate)(const physrc_component_t *component,
                                      const physrc_host_t *host, const char *instance_name);

    /* Release an instance; legal in every state; NULL is a no-op. */
    void (*free_instance)(physrc_instance_t *instance);

    /*
     * Set `nvr` variables of type F64. `values` holds the concatenated
     * values of all named variables, so `nvalues` must equal the sum of
     * their (resolved) lengths. Inputs must be finite. On any error nothing is set.
     * Legal states: see the table at the top of this file.
     */
    physrc_status_t (*set_f64)(physrc_instance_t *instance, const uint32_t *vrs, size_t nvr,
                               const double *values, size_t nvalues);
    /* Read `nvr` F64 variables into `values` (sum of lengths == nvalues). */
    physrc_status_t (*get_f64)(physrc_instance_t *instance, const uint32_t *vrs, size_t nvr,
                               double *values, size_t nvalues);
    /* As set_f64/get_f64 for I64 variables. */
    physrc_status_t (*set_i64)(physrc_instance_t *instance, const uint32_t *vrs, size_t nvr,
                               const int64_t *values, size_t nvalues);
    physrc_status_t (*get_i64)(physrc_instance_t *instance, const uint32_t *vrs, size_t nvr,
                               int64_t *values, size_t nvalues);

    /* INSTANTIATED -> INITIALIZATION. `start_time` is the time of the first step. */
    physrc_status_t (*enter_initialization)(physrc_instance_t *instance, double start_time);

    /*
     * INITIALIZATION -> STEP. Parameters are validated here; a bad value
     * returns ERROR (naming the variable) and the instance stays in
     * INITIALIZATION. Outputs hold their values at start_time afterwards.
     */
    physrc_status_t (*exit_initialization)(physrc_instance_t *instance);

    /*
     * Advance from time `t` to `t + h` (STEP only), using the inputs set so
     * far, held constant over the step. `h` must be finite and > 0.
     * Returns DISCARD if the step could not be completed (the model
     * diverged, a solver failed); the reason is logged.
     */
    physrc_status_t (*do_step)(physrc_instance_t *instance, double t, double h);

    /* STEP or INITIALIZATION -> TERMINATED. Outputs stay readable. */
    physrc_status_t (*terminate)(physrc_instance_t *instance);

    /* Any state -> INSTANTIATED, every variable back at its start value. */
    physrc_status_t (*reset)(physrc_instance_t *instance);

    /*
     * Optional (NULL unless PHYSRC_CAP_STATE): opaque state snapshots, legal
     * in STEP. `state_size` writes the byte count needed; `get_state` fills
     * exactly that many bytes; `set_state` restores a snapshot taken from an
     * instance of the same component with the same parameters.
     */
    physrc_status_t (*state_size)(physrc_instance_t *instance, size_t *size);
    physrc_status_t (*get_state)(physrc_instance_t *instance, uint8_t *buffer, size_t size);
    physrc_status_t (*set_state)(physrc_instance_t *instance, const uint8_t *buffer, size_t size);

    /*
     * The reason for the last non-OK status on this instance, or "" if none.
     * Never NULL for a non-NULL instance. Valid until the next call on it.
     */
    const char *(*last_error)(physrc_instance_t *instance);

    /*
     * ABI 1.2, optional (NULL if the component never ends a run itself).
     * Asked in STEP after do_step returned DISCARD: writes 1 to *requested
     * if the component stopped because its model asks to end the
     * simulation, with *time the time its outputs now hold (t + h when the
     * step completed); writes 0 if the step failed. A request is the run's
     * normal end: the host reads the outputs at *time and calls terminate.
     */
    physrc_status_t (*terminate_requested)(physrc_instance_t *instance, int32_t *requested,
                                           double *time);
};

/* ---- Entry ------------------------------------------------------------- */

typedef struct physrc_entry {
    uint32_t struct_size;
    physrc_version_t abi_version; /* PHYSRC_ABI_MAJOR/MINOR/PATCH the plugin was built against */
    /* Number of components in this library. Thread: any. */
    uint32_t (*component_count)(void);
    /* Component `index` (0-based), or NULL if out of range. Thread: any. */
    const physrc_component_t *(*component)(uint32_t index);
} physrc_entry_t;

/*
 * The one exported symbol. Returns a pointer to a static entry that lives as
 * long as the library is loaded. Thread: any; may be called many times.
 */
PHYSRC_EXPORT const physrc_entry_t *physrc_get_entry(void);

#ifdef __cplusplus
}
#endif

#endif /* PHYSRC_H */
