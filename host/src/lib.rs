//! physrc: the co-simulation host. It loads plugins through the C ABI in
//! `interfaces/`, drives them through a trial's phases, fits the linear
//! readout and scores it. It knows nothing of arm physics.

pub mod capacity;
pub mod check;
pub mod cli;
pub mod experiment;
pub mod fmi;
pub mod metrics;
pub mod plugin;
pub mod readout;
pub mod report;
pub mod run;
pub mod scenario;
pub mod signals;
