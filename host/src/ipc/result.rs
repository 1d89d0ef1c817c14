//! What the analysis reports for one trial (the `ipc` field of the trial
//! record; docs/user-guide.md, "Trial records", documents it). Non-finite numbers are
//! written as JSON `null` and read back as NaN, as in the rest of the record.

use super::basis::Factor;
use crate::metrics::lenient;
use serde::{Deserialize, Serialize};

/// The information processing capacity of one trial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Ipc {
    /// The significance rule: "robust", "chi2" or "surrogate".
    pub threshold: String,
    #[serde(deserialize_with = "lenient::number")]
    pub p_value: f64,
    /// Rows the capacities are computed on (train + eval).
    pub rows: usize,
    /// Node columns read.
    pub nodes: usize,
    /// Numerical rank r of the centred node matrix: the number of
    /// directions whose eigenvalue of the nodes' correlation matrix is at
    /// least `rank_floor`; the bound on C_tot.
    pub rank: usize,
    /// Whether r is well defined: no eigenvalue within a factor of 10 of
    /// the floor (records before this field: true).
    #[serde(default = "yes")]
    pub rank_well_defined: bool,
    /// The noise floor the rank was cut at (NaN in records before it).
    #[serde(default = "nan", deserialize_with = "lenient::number")]
    pub rank_floor: f64,
    /// The smallest kept and the largest dropped eigenvalue, NaN where
    /// there is none (empty in records before this field).
    #[serde(default, deserialize_with = "lenient::numbers")]
    pub rank_cut: Vec<f64>,
    /// C_tot: Σ over significant terms of the bias-adjusted capacity.
    #[serde(deserialize_with = "lenient::number")]
    pub total: f64,
    /// C_tot / r; NaN (`null`) where r is not well defined.
    #[serde(deserialize_with = "lenient::number")]
    pub ratio: f64,
    /// The stated estimation noise of C_tot (two standard deviations plus
    /// the expected false positives); C_tot ≤ r + noise must hold.
    #[serde(deserialize_with = "lenient::number")]
    pub noise: f64,
    /// Σ of the plain in-sample Ĉ over every evaluated term.
    #[serde(deserialize_with = "lenient::number")]
    pub total_raw: f64,
    /// C_tot split by total degree (index n − 1).
    #[serde(deserialize_with = "lenient::numbers")]
    pub by_degree: Vec<f64>,
    /// Σ of the plain Ĉ per degree, every evaluated term.
    #[serde(deserialize_with = "lenient::numbers")]
    pub by_degree_raw: Vec<f64>,
    /// C_tot split by memory depth, the largest delay of a term (index d).
    #[serde(deserialize_with = "lenient::numbers")]
    pub by_depth: Vec<f64>,
    /// The part of C_tot in single-delay terms P̃_n(s_{k−d}), the kind the
    /// `legendre` task measures.
    #[serde(deserialize_with = "lenient::number")]
    pub single_delay: f64,
    /// Bias-adjusted capacity of every evaluated single-delay term,
    /// `[degree − 1][delay]`, significant or not.
    #[serde(deserialize_with = "lenient::matrix")]
    pub single: Vec<Vec<f64>>,
    /// Basis functions evaluated by the search.
    pub functions_evaluated: usize,
    /// Of them, significant.
    pub significant: usize,
    /// Largest delay the search reached, per degree.
    pub depth_reached: Vec<usize>,
    /// The per-degree threshold on Ĉ ("surrogate" only).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    #[serde(default, deserialize_with = "lenient::numbers")]
    pub surrogate_thresholds: Vec<f64>,
    /// The strongest significant terms, strongest first.
    pub strongest: Vec<StrongTerm>,
}

fn yes() -> bool {
    true
}

fn nan() -> f64 {
    f64::NAN
}

/// One basis function and its capacity.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StrongTerm {
    /// e.g. `P1(k-0)·P1(k-1)`.
    pub label: String,
    pub factors: Vec<Factor>,
    pub degree: usize,
    /// Bias-adjusted capacity (what C_tot sums).
    #[serde(deserialize_with = "lenient::number")]
    pub capacity: f64,
    /// Plain in-sample Ĉ.
    #[serde(deserialize_with = "lenient::number")]
    pub raw: f64,
}
