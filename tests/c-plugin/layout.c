/*
 * Prints the size of every struct of physrc.h and the offset of every
 * field, one "struct field value" line each ("struct sizeof value" for the
 * size), for tests/c_abi.rs to compare with the Rust mirror physrc_abi::ffi.
 */
#include "physrc.h"

#include <stdio.h>

#define SIZE(T) printf("%s sizeof %lu\n", #T, (unsigned long)sizeof(T))
#define CONSTANT(C) printf("constants %s %lu\n", #C, (unsigned long)(C))
#define FIELD(T, f) printf("%s %s %lu\n", #T, #f, (unsigned long)offsetof(T, f))

int main(void) {
    SIZE(physrc_status_t);

    SIZE(physrc_version_t);
    FIELD(physrc_version_t, major);
    FIELD(physrc_version_t, minor);
    FIELD(physrc_version_t, patch);

    SIZE(physrc_host_t);
    FIELD(physrc_host_t, struct_size);
    FIELD(physrc_host_t, host_data);
    FIELD(physrc_host_t, log);

    SIZE(physrc_variable_t);
    FIELD(physrc_variable_t, struct_size);
    FIELD(physrc_variable_t, name);
    FIELD(physrc_variable_t, value_ref);
    FIELD(physrc_variable_t, type);
    FIELD(physrc_variable_t, causality);
    FIELD(physrc_variable_t, length);
    FIELD(physrc_variable_t, start_f64);
    FIELD(physrc_variable_t, start_i64);
    FIELD(physrc_variable_t, unit);
    FIELD(physrc_variable_t, description);

    SIZE(physrc_descriptor_t);
    FIELD(physrc_descriptor_t, struct_size);
    FIELD(physrc_descriptor_t, id);
    FIELD(physrc_descriptor_t, name);
    FIELD(physrc_descriptor_t, version);
    FIELD(physrc_descriptor_t, description);
    FIELD(physrc_descriptor_t, role);
    FIELD(physrc_descriptor_t, capabilities);
    FIELD(physrc_descriptor_t, variable_count);
    FIELD(physrc_descriptor_t, variables);
    FIELD(physrc_descriptor_t, dimension_count);
    FIELD(physrc_descriptor_t, dimensions);

    SIZE(physrc_dimension_t);
    FIELD(physrc_dimension_t, value_ref);
    FIELD(physrc_dimension_t, length_ref);
    FIELD(physrc_dimension_t, factor);
    FIELD(physrc_dimension_t, reserved);
    FIELD(physrc_dimension_t, min);
    FIELD(physrc_dimension_t, max);

    SIZE(physrc_component_t);
    FIELD(physrc_component_t, struct_size);
    FIELD(physrc_component_t, descriptor);
    FIELD(physrc_component_t, instantiate);
    FIELD(physrc_component_t, free_instance);
    FIELD(physrc_component_t, set_f64);
    FIELD(physrc_component_t, get_f64);
    FIELD(physrc_component_t, set_i64);
    FIELD(physrc_component_t, get_i64);
    FIELD(physrc_component_t, enter_initialization);
    FIELD(physrc_component_t, exit_initialization);
    FIELD(physrc_component_t, do_step);
    FIELD(physrc_component_t, terminate);
    FIELD(physrc_component_t, reset);
    FIELD(physrc_component_t, state_size);
    FIELD(physrc_component_t, get_state);
    FIELD(physrc_component_t, set_state);
    FIELD(physrc_component_t, last_error);
    FIELD(physrc_component_t, terminate_requested);

    SIZE(physrc_entry_t);
    FIELD(physrc_entry_t, struct_size);
    FIELD(physrc_entry_t, abi_version);
    FIELD(physrc_entry_t, component_count);
    FIELD(physrc_entry_t, component);

    CONSTANT(PHYSRC_ABI_MAJOR);
    CONSTANT(PHYSRC_ABI_MINOR);
    CONSTANT(PHYSRC_ABI_PATCH);
    CONSTANT(PHYSRC_OK);
    CONSTANT(PHYSRC_WARNING);
    CONSTANT(PHYSRC_DISCARD);
    CONSTANT(PHYSRC_ERROR);
    CONSTANT(PHYSRC_FATAL);
    CONSTANT(PHYSRC_ROLE_MODEL);
    CONSTANT(PHYSRC_ROLE_INPUT);
    CONSTANT(PHYSRC_ROLE_TASK);
    CONSTANT(PHYSRC_TYPE_F64);
    CONSTANT(PHYSRC_TYPE_I64);
    CONSTANT(PHYSRC_CAUSALITY_PARAMETER);
    CONSTANT(PHYSRC_CAUSALITY_INPUT);
    CONSTANT(PHYSRC_CAUSALITY_OUTPUT);
    CONSTANT(PHYSRC_CAUSALITY_LOCAL);
    CONSTANT(PHYSRC_CAP_STATE);
    CONSTANT(PHYSRC_CAP_DETERMINISTIC);
    printf("constants PHYSRC_ENTRY_SYMBOL %s\n", PHYSRC_ENTRY_SYMBOL);
    return 0;
}
