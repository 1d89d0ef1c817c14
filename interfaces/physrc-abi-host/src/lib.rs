//! physrc-abi-host: the caller's side of the physrc plugin ABI, for every
//! program that loads plugins (the host, and the FMU adapter that loads the
//! plugin packed in an FMU). [`load`] opens a library and checks it as
//! `physrc.h` says (entry symbol, version, struct sizes, required
//! functions), [`descriptor`] copies its descriptors into owned types, and
//! [`Calls`] are the typed calls on one instance. The rules both sides
//! share (lifecycle, length rule, statuses) are in `physrc-abi`.

mod calls;
pub mod descriptor;
mod load;

pub use calls::{instantiate, Calls};
pub use descriptor::{
    parse_address, read_descriptor, ComponentDesc, Dimension, LengthFrom, Start, VarDesc,
};
pub use load::{explain_load_error, load, LoadError, Loaded, Table};
