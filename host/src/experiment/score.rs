//! Fit the readout on the training phase and score it on the eval phase,
//! beside the mean-only and input-only ("no body") baselines.

use super::plan::{Plan, TaskPlan};
use super::record::{CapacityResult, TargetResult};
use super::simulate::TrialData;
use crate::metrics::TargetScore;
use crate::readout::{fit_input_only, input_features, MeanOnly, Ridge, RidgeError, RidgeOptions};
use nalgebra::DMatrix;

/// The scored trial: named targets and capacity grids.
pub struct Scores {
    pub targets: Vec<TargetResult>,
    pub capacities: Vec<CapacityResult>,
    /// Readout outputs over the eval phase (rows × targets), kept for figures.
    pub eval_outputs: DMatrix<f64>,
    /// The fitted readout, kept so a trial can save it (`[dump] readouts`).
    pub readout: Ridge,
}

fn score_all(target: &DMatrix<f64>, output: &DMatrix<f64>) -> Vec<TargetScore> {
    (0..target.ncols())
        .map(|c| TargetScore::new(target.column(c).as_slice(), output.column(c).as_slice()))
        .collect()
}

/// χ²₁ quantile at 1 − 10⁻⁴. Out of sample, a target unrelated to the
/// nodes has eval-phase MF ≈ χ²₁ / T_eval, so summing raw MF over hundreds
/// of (degree, delay) targets adds ~0.2 of pure estimation noise to the
/// capacities. As in the information-processing-capacity literature, MF
/// values below this significance threshold count as zero in C_n; raw sums
/// are kept beside them.
pub const MF_SIGNIFICANCE_CHI2: f64 = 15.137;

/// The MF below which a capacity term is not significant, for `eval` steps.
pub fn mf_threshold(eval: usize) -> f64 {
    MF_SIGNIFICANCE_CHI2 / eval as f64
}

pub fn score(plan: &Plan, data: &TrialData) -> Result<Scores, RidgeError> {
    score_tasks(&plan.spec.phases, &plan.readout, &plan.tasks, data)
}

/// [`score`] from the parts of a plan it reads, for recordings, which have
/// tasks and phases but no simulated body.
pub fn score_tasks(
    p: &crate::scenario::Phases,
    readout_options: &RidgeOptions,
    tasks: &[TaskPlan],
    data: &TrialData,
) -> Result<Scores, RidgeError> {
    let (train0, eval0, end) = (p.washout, p.washout + p.train, p.total());
    let x_train = data.nodes.rows(train0, p.train).into_owned();
    let y_train = data.targets.rows(train0, p.train).into_owned();
    let x_eval = data.nodes.rows(eval0, p.eval).into_owned();
    let y_eval = data.targets.rows(eval0, p.eval).into_owned();

    let ridge = Ridge::fit_with(&x_train, &y_train, readout_options)?;
    let output = ridge.predict(&x_eval)?;
    let readout = score_all(&y_eval, &output);

    let mean_only = MeanOnly::fit(&y_train)?;
    let mean_scores = score_all(&y_eval, &mean_only.predict(p.eval));

    let input_ridge = fit_input_only(&data.u[train0..eval0], &y_train, readout_options)?;
    let input_out = input_ridge.predict(&input_features(&data.u[eval0..end]))?;
    let input_scores = score_all(&y_eval, &input_out);

    let mut targets = Vec::new();
    let mut capacities = Vec::new();
    let mut col = 0;
    for task in tasks {
        let width = task.names.len();
        let range = col..col + width;
        match task.capacity {
            None => {
                for (c, name) in range.zip(&task.names) {
                    targets.push(TargetResult {
                        name: name.clone(),
                        task: task.label.clone(),
                        lambda: ridge.lambdas()[c],
                        readout: readout[c],
                        mean_only: mean_scores[c],
                        input_only: input_scores[c],
                    });
                }
            }
            Some(grid) => {
                let mf = |scores: &[TargetScore]| -> Vec<Vec<f64>> {
                    (0..grid.degrees)
                        .map(|n| {
                            (0..grid.delays)
                                .map(|d| scores[col + n * grid.delays + d].mf)
                                .collect()
                        })
                        .collect()
                };
                let threshold = mf_threshold(p.eval);
                let sum = |m: &[Vec<f64>]| {
                    m.iter()
                        .map(|row| {
                            row.iter()
                                .filter(|&&v| v >= threshold)
                                .fold(0.0, |a, v| a + v)
                        })
                        .collect::<Vec<f64>>()
                };
                let raw_sum = |m: &[Vec<f64>]| {
                    m.iter()
                        .map(|row| row.iter().fold(0.0, |a, v| a + v))
                        .collect::<Vec<f64>>()
                };
                let readout_mf = mf(&readout);
                let input_mf = mf(&input_scores);
                let lambdas = &ridge.lambdas()[range.clone()];
                capacities.push(CapacityResult {
                    task: task.label.clone(),
                    degrees: grid.degrees,
                    delays: grid.delays,
                    capacity: sum(&readout_mf),
                    capacity_raw: raw_sum(&readout_mf),
                    mf_threshold: threshold,
                    input_only_capacity: sum(&input_mf),
                    mean_only_capacity: sum(&mf(&mean_scores)),
                    mf: readout_mf,
                    lambda_min: lambdas.iter().cloned().fold(f64::INFINITY, f64::min),
                    lambda_max: lambdas.iter().cloned().fold(0.0, f64::max),
                });
            }
        }
        col += width;
    }
    Ok(Scores {
        targets,
        capacities,
        eval_outputs: output,
        readout: ridge,
    })
}
