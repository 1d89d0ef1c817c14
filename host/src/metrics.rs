//! Eval-phase scores of a readout, per target: the paper's NMSE, a
//! variance-normalized NMSE, the memory function MF, and the capacity
//! C_n = Σ_d MF_{n,d}.
//!
//! Naming: `target` is the task's true value and `output` the readout's
//! prediction. The paper writes ŷ for the target and y for the system
//! output (the reverse of the usual convention), so its
//! NMSE = Σ(ŷ−y)²/Σŷ² is Σ(output−target)²/Σtarget² here.

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// All scores of one target over the eval phase.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TargetScore {
    /// See [`nmse_paper`].
    pub nmse_paper: f64,
    /// See [`nmse_var`].
    pub nmse_var: f64,
    /// See [`memory_function`].
    pub mf: f64,
}

impl TargetScore {
    /// Scores `output` against `target` (same length, at least one step).
    ///
    /// # Panics
    /// If the lengths differ or are zero.
    pub fn new(target: &[f64], output: &[f64]) -> Self {
        Self {
            nmse_paper: nmse_paper(target, output),
            nmse_var: nmse_var(target, output),
            mf: memory_function(target, output),
        }
    }
}

/// The paper's NMSE: Σ(output − target)² / Σ target².
///
/// It is tiny even for a useless readout when the target has a large mean
/// (NARMA), so always report it next to the baselines. Infinite or NaN if
/// the target is all zeros.
///
/// # Panics
/// If the lengths differ or are zero.
pub fn nmse_paper(target: &[f64], output: &[f64]) -> f64 {
    check_lengths(target, output);
    squared_error(target, output) / target.iter().map(|t| t * t).sum::<f64>()
}

/// NMSE normalized by the target's variance:
/// Σ(output − target)² / Σ(target − mean target)².
///
/// Predicting the eval-phase mean scores exactly 1. Infinite or NaN if the
/// target is constant.
///
/// # Panics
/// If the lengths differ or are zero.
pub fn nmse_var(target: &[f64], output: &[f64]) -> f64 {
    check_lengths(target, output);
    squared_error(target, output) / centered_sum_of_squares(target)
}

/// The memory function MF = cov²(target, output) / (var target · var output),
/// the squared correlation: 1 for any affine image of the target, ≈ 0 for an
/// unrelated output, and 0 if either sequence is constant.
///
/// # Panics
/// If the lengths differ or are zero.
pub fn memory_function(target: &[f64], output: &[f64]) -> f64 {
    check_lengths(target, output);
    let (target_mean, output_mean) = (exact_mean(target), exact_mean(output));
    let (mut cross, mut target_ss, mut output_ss) = (0.0, 0.0, 0.0);
    for (&t, &o) in target.iter().zip(output) {
        let (dt, d_o) = (t - target_mean, o - output_mean);
        cross += dt * d_o;
        target_ss += dt * dt;
        output_ss += d_o * d_o;
    }
    if target_ss == 0.0 || output_ss == 0.0 {
        return 0.0;
    }
    cross * cross / (target_ss * output_ss)
}

/// Scores column p of `outputs` against column p of `targets` (rows =
/// eval timesteps), for every column.
///
/// # Panics
/// If the shapes differ or there are no rows.
pub fn score_columns(targets: &DMatrix<f64>, outputs: &DMatrix<f64>) -> Vec<TargetScore> {
    assert_eq!(
        targets.shape(),
        outputs.shape(),
        "targets and outputs differ in shape"
    );
    targets
        .column_iter()
        .zip(outputs.column_iter())
        .map(|(t, o)| TargetScore::new(t.as_slice(), o.as_slice()))
        .collect()
}

/// The capacity C_n of each degree n: the sum of MF over all delays, with
/// `mf_by_degree_delay[(n, d)]` the MF of the degree-n target at delay d
/// (rows = degrees, columns = delays; the paper's delays are d = 0..=50).
pub fn capacity_per_degree(mf_by_degree_delay: &DMatrix<f64>) -> Vec<f64> {
    mf_by_degree_delay.row_iter().map(|row| row.sum()).collect()
}

fn check_lengths(target: &[f64], output: &[f64]) {
    assert_eq!(
        target.len(),
        output.len(),
        "target and output differ in length"
    );
    assert!(!target.is_empty(), "cannot score an empty sequence");
}

fn squared_error(target: &[f64], output: &[f64]) -> f64 {
    target
        .iter()
        .zip(output)
        .map(|(t, o)| (o - t) * (o - t))
        .sum()
}

/// The arithmetic mean, NaN of nothing: the one every score, console line
/// and report table averages with.
pub fn mean(values: &[f64]) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    values.iter().sum::<f64>() / values.len() as f64
}

/// [`mean`], but exact for a constant sequence, so its deviations are
/// exactly zero and it is recognized as having no variance.
fn exact_mean(values: &[f64]) -> f64 {
    let first = values[0];
    if values.iter().all(|&v| v == first) {
        first
    } else {
        mean(values)
    }
}

fn centered_sum_of_squares(values: &[f64]) -> f64 {
    let m = exact_mean(values);
    values.iter().map(|v| (v - m) * (v - m)).sum()
}

/// Deserializers that read `null` (how JSON writers spell NaN and ±inf) as NaN;
/// the trial record and the capacity analysis's `ipc` result use them.
pub(crate) mod lenient {
    use super::TargetScore;
    use serde::{Deserialize, Deserializer};

    fn nan(x: Option<f64>) -> f64 {
        x.unwrap_or(f64::NAN)
    }

    pub fn number<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Option::<f64>::deserialize(d).map(nan)
    }

    pub fn numbers<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
        Ok(Vec::<Option<f64>>::deserialize(d)?
            .into_iter()
            .map(nan)
            .collect())
    }

    pub fn matrix<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Vec<f64>>, D::Error> {
        Ok(Vec::<Vec<Option<f64>>>::deserialize(d)?
            .into_iter()
            .map(|row| row.into_iter().map(nan).collect())
            .collect())
    }

    pub fn score<'de, D: Deserializer<'de>>(d: D) -> Result<TargetScore, D::Error> {
        #[derive(Deserialize)]
        struct Score {
            nmse_paper: Option<f64>,
            nmse_var: Option<f64>,
            mf: Option<f64>,
        }
        let s = Score::deserialize(d)?;
        Ok(TargetScore {
            nmse_paper: nan(s.nmse_paper),
            nmse_var: nan(s.nmse_var),
            mf: nan(s.mf),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::readout::test_rng::TestRng;
    use crate::readout::MeanOnly;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * b.abs().max(1.0)
    }

    #[test]
    fn hand_computed_example() {
        // errors 0.5, 0, −0.5, 1 → SSE 1.5; Σt² = 30; Σ(t − 2.5)² = 5;
        // Σ(t − 2.5)(o − 2.75) = 5.5; Σ(o − 2.75)² = 7.25.
        let target = [1.0, 2.0, 3.0, 4.0];
        let output = [1.5, 2.0, 2.5, 5.0];
        let score = TargetScore::new(&target, &output);
        assert!(close(score.nmse_paper, 1.5 / 30.0));
        assert!(close(score.nmse_var, 1.5 / 5.0));
        assert!(close(score.mf, 5.5 * 5.5 / (5.0 * 7.25)));
    }

    #[test]
    fn perfect_prediction_has_unit_mf_and_zero_error() {
        let target = [0.3, -1.0, 2.5, 0.7, 0.0];
        let score = TargetScore::new(&target, &target);
        assert_eq!(score.mf, 1.0);
        assert_eq!(score.nmse_paper, 0.0);
        assert_eq!(score.nmse_var, 0.0);
    }

    #[test]
    fn mf_ignores_output_offset_and_scale_but_nmse_does_not() {
        let target = [0.3, -1.0, 2.5, 0.7, 0.0];
        let output: Vec<f64> = target.iter().map(|t| 3.0 * t + 1.0).collect();
        let score = TargetScore::new(&target, &output);
        assert!(close(score.mf, 1.0));
        assert!(score.nmse_var > 1.0);
    }

    #[test]
    fn mf_of_independent_noise_is_near_zero() {
        let mut rng = TestRng::new(11);
        let target: Vec<f64> = (0..10_000).map(|_| rng.uniform()).collect();
        let output: Vec<f64> = (0..10_000).map(|_| rng.normal()).collect();
        // Expected ≈ 1/n = 1e-4 for independent sequences.
        assert!(memory_function(&target, &output) < 1e-3);
    }

    #[test]
    fn constant_sequences_have_zero_mf() {
        let varying = [1.0, 2.0, 4.0];
        let constant = [0.1 + 0.2; 3]; // averaging it would not be exact
        assert_eq!(memory_function(&varying, &constant), 0.0);
        assert_eq!(memory_function(&constant, &varying), 0.0);
    }

    #[test]
    fn mean_only_baseline_matches_hand_values() {
        // Training mean 2; eval target 1, 2, 3, 6 (eval mean 3).
        let baseline = MeanOnly::fit(&DMatrix::from_column_slice(2, 1, &[1.0, 3.0])).unwrap();
        let target = [1.0, 2.0, 3.0, 6.0];
        let output = baseline.predict(target.len());
        let score = TargetScore::new(&target, output.as_slice());
        // SSE = 1 + 0 + 1 + 16 = 18; Σt² = 50; Σ(t − 3)² = 14.
        assert!(close(score.nmse_paper, 18.0 / 50.0));
        // 1 + n(train mean − eval mean)²/Σ(t − 3)²: above 1 because the means differ.
        assert!(close(score.nmse_var, 18.0 / 14.0));
        assert_eq!(score.mf, 0.0);
    }

    #[test]
    fn score_columns_scores_each_column() {
        let targets = DMatrix::from_column_slice(3, 2, &[1.0, 2.0, 3.0, 0.0, 1.0, 0.0]);
        let outputs = DMatrix::from_column_slice(3, 2, &[1.0, 2.0, 3.0, 1.0, 1.0, 1.0]);
        let scores = score_columns(&targets, &outputs);
        assert_eq!(
            scores[0],
            TargetScore::new(&[1.0, 2.0, 3.0], &[1.0, 2.0, 3.0])
        );
        assert!(close(scores[1].nmse_paper, 2.0));
        assert_eq!(scores[1].mf, 0.0);
    }

    #[test]
    fn capacity_sums_mf_over_delays_per_degree() {
        let mf = DMatrix::from_row_slice(2, 3, &[1.0, 0.5, 0.25, 0.1, 0.0, 0.0]);
        assert_eq!(capacity_per_degree(&mf), vec![1.75, 0.1]);
    }

    #[test]
    fn target_score_round_trips_through_json() {
        let score = TargetScore {
            nmse_paper: 0.01,
            nmse_var: 0.5,
            mf: 0.75,
        };
        let json = serde_json::to_string(&score).unwrap();
        assert_eq!(serde_json::from_str::<TargetScore>(&json).unwrap(), score);
    }
}
