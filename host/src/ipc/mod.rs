//! Information processing capacity (Dambre et al. 2012) of a trial, from
//! the input stream the host already knows: for every product of
//! normalized Legendre polynomials of delayed inputs, the fraction of its
//! variance the best linear readout of the nodes explains. The node matrix
//! is orthonormalized once ([`nodes`]), basis functions are enumerated by
//! degree and depth ([`basis`]) and searched ([`search`]), and each
//! capacity counts only if it is significant ([`significance`]). docs/method.md,
//! "Information processing capacity", says which data it uses, its
//! bias and its noise.

pub mod basis;
pub mod bench;
pub mod chi2;
pub mod legendre;
pub mod nodes;
pub mod result;
pub mod search;
pub mod significance;
pub mod spec;
#[cfg(test)]
mod tests;

pub use result::{Ipc, StrongTerm};
pub use search::{analyse, analyse_with_floor};
pub use spec::{IpcSpec, Threshold};
