//! physrc-fmu: the FMI bridge. One generic adapter library that serves as
//! the binary of every FMU `physrc fmu export` writes. It exports the FMI 3.0
//! (`fmi3*`) and FMI 2.0 (`fmi2*`) co-simulation functions; at
//! instantiation it reads `resources/physrc-fmu.txt` ([`config`]), loads the
//! component's physrc plugin library from `resources/` ([`plugin`]) and maps
//! every FMI call onto the physrc C ABI ([`adapter`]). Nothing is compiled
//! per model.
//!
//! Every call is checked against the standard's call sequence of its
//! version ([`sequence`]); FMU states serialize to a checked format
//! ([`state`]).
//!
//! Value references: FMI 3.0 keeps the physrc ones (arrays are one
//! variable) and adds `time` after the largest; FMI 2.0 numbers the scalars
//! `name[i]` of the variable table in order from 0 (the host's
//! `fmi::describe` writes the same numbering).

mod adapter;
mod config;
mod fmi2;
mod fmi3;
mod plugin;
mod sequence;
mod state;
