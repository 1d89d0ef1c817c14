//! The scenario's `[capacity]` section: which basis functions the analysis
//! searches and how it decides that a capacity is significant. docs/method.md,
//! "Information processing capacity", mirrors these docs.

use serde::{Deserialize, Serialize};

/// `[capacity]`: present means the analysis runs for every trial.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct IpcSpec {
    /// Largest total degree n = Σ n_d searched.
    #[serde(default = "default_degree")]
    pub max_degree: usize,
    /// Largest delay searched, per degree (degree 1 first); the last value
    /// holds for the degrees beyond the list. Default [100, 40, 20, 12, 10],
    /// cut to the washout (delays cannot reach before the run).
    #[serde(default)]
    pub windows: Option<Vec<usize>>,
    /// The window of a degree stops growing after this many consecutive
    /// largest delays without a significant term.
    #[serde(default = "default_patience")]
    pub patience: usize,
    /// How a capacity is declared significant: "robust" (default),
    /// "chi2" (Dambre et al.) or "surrogate" (Kubota et al.).
    #[serde(default)]
    pub threshold: Threshold,
    /// False-positive rate per term of the "chi2" and "robust" tests.
    #[serde(default = "default_p")]
    pub p_value: f64,
    /// Shuffled-input surrogates per degree ("surrogate").
    #[serde(default = "default_surrogates")]
    pub surrogates: usize,
    /// The surrogate threshold is this factor times the largest surrogate capacity.
    #[serde(default = "default_factor")]
    pub surrogate_factor: f64,
    /// How many of the strongest terms each record lists.
    #[serde(default = "default_strongest")]
    pub strongest: usize,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Threshold {
    /// T·C against the χ²_r quantile: exact for targets independent of the nodes.
    Chi2,
    /// The largest capacity of targets built on a shuffled input, times a factor.
    Surrogate,
    /// The plain χ²_r test and two tests of the capacity's own statistic
    /// |Qᵀz̃|² against its heteroscedasticity-robust null spread
    /// V = Σ_t z̃_t² q_t q_tᵀ must all reject: one with V's mean tr V in
    /// place of |z̃|²·r/T, one against V's Satterthwaite-matched scaled χ²
    /// (a score-type test of zero capacity, not a Wald test: β̂ is not
    /// weighted by V⁻¹). Honest for targets that are only uncorrelated with
    /// the nodes; `significance.rs` says why V uses z̃ itself.
    #[default]
    Robust,
}

impl Threshold {
    pub fn name(self) -> &'static str {
        match self {
            Threshold::Chi2 => "chi2",
            Threshold::Surrogate => "surrogate",
            Threshold::Robust => "robust",
        }
    }
}

fn default_degree() -> usize {
    5
}
/// The default delay windows per degree.
pub const DEFAULT_WINDOWS: [usize; 5] = [100, 40, 20, 12, 10];
fn default_patience() -> usize {
    5
}
fn default_p() -> f64 {
    1e-4
}
fn default_surrogates() -> usize {
    200
}
fn default_factor() -> f64 {
    1.2
}
fn default_strongest() -> usize {
    20
}

/// Largest degree accepted (Legendre products beyond it are numerically
/// meaningless at run lengths the host allows).
pub const MAX_DEGREE: usize = 12;
/// Largest number of basis functions one trial may search (cost guard).
pub const MAX_FUNCTIONS: f64 = 2.0e6;

impl IpcSpec {
    /// The delay window of degree `n` (1-based).
    pub fn window(&self, n: usize) -> usize {
        let windows = self.windows.as_deref().unwrap_or(&DEFAULT_WINDOWS);
        windows[(n - 1).min(windows.len() - 1)]
    }

    /// Range checks; `Err((key below "capacity", reason))`. `washout` is the
    /// number of steps before the first analysed row, which bounds the delays.
    pub fn validate(&self, washout: usize) -> Result<(), (String, String)> {
        let bad = |key: &str, reason: String| Err((key.to_string(), reason));
        if !(1..=MAX_DEGREE).contains(&self.max_degree) {
            return bad(
                "max_degree",
                format!("must be in 1..={MAX_DEGREE}, got {}", self.max_degree),
            );
        }
        let given = self.windows.as_deref().unwrap_or(&[]);
        if self.windows.is_some() && given.is_empty() {
            return bad("windows", "list at least one delay window".into());
        }
        if let Some((i, w)) = given.iter().enumerate().find(|(_, &w)| w > washout) {
            return bad(
                &format!("windows.{i}"),
                format!(
                    "a delay window of {w} steps reaches before the run: the washout has only {washout} steps"
                ),
            );
        }
        let total: f64 = (1..=self.max_degree)
            .map(|n| super::basis::count_up_to(n, self.window(n).min(washout)))
            .sum();
        if total > MAX_FUNCTIONS {
            return bad(
                "windows",
                format!(
                    "these windows hold {total:.3e} basis functions up to degree {}; at most {MAX_FUNCTIONS:.0e}: use smaller windows for the high degrees",
                    self.max_degree
                ),
            );
        }
        if self.patience == 0 {
            return bad("patience", "must be at least 1".into());
        }
        if !(self.p_value > 0.0 && self.p_value < 1.0) {
            return bad(
                "p_value",
                format!("must be in (0, 1), got {}", self.p_value),
            );
        }
        if self.threshold == Threshold::Surrogate && !(1..=100_000).contains(&self.surrogates) {
            return bad(
                "surrogates",
                format!("must be in 1..=100000, got {}", self.surrogates),
            );
        }
        if !(self.surrogate_factor.is_finite() && self.surrogate_factor >= 1.0) {
            return bad(
                "surrogate_factor",
                format!("must be a number >= 1, got {}", self.surrogate_factor),
            );
        }
        if self.strongest > 10_000 {
            return bad(
                "strongest",
                format!("at most 10000, got {}", self.strongest),
            );
        }
        Ok(())
    }
}

impl Default for IpcSpec {
    fn default() -> IpcSpec {
        IpcSpec {
            max_degree: default_degree(),
            windows: None,
            patience: default_patience(),
            threshold: Threshold::default(),
            p_value: default_p(),
            surrogates: default_surrogates(),
            surrogate_factor: default_factor(),
            strongest: default_strongest(),
        }
    }
}
