//! Reading recordings (CSV, `.npy`, `.npz`; docs/recordings.md): a file's
//! named columns, the selection of a trial's input and node columns from
//! them, and the NumPy array format the dumps are written in too. Only
//! formats live here, below the experiment, so `[input] file` can replay a
//! column; running a `[data]` scenario is `run::recorded`.

pub mod npy;
pub mod table;

pub use table::{DataError, Recording, Selection, Table};
