//! A benchmark of the analysis on a paper-sized trial (91 columns: 90
//! nodes and a constant; T = 4500 rows; degree ≤ 5), reporting basis
//! functions evaluated per second. `physrc bench --capacity` runs it.

use super::{analyse, IpcSpec};
use nalgebra::DMatrix;
use physrc_prng::Xoshiro256StarStar;
use std::time::Instant;

/// One measurement.
pub struct Measurement {
    pub functions: usize,
    pub significant: usize,
    pub rank: usize,
    pub total: f64,
    pub seconds: f64,
}

/// Nodes with the arm's kind of structure: 90 smooth nonlinear functions of
/// an exponentially fading input history (so the search has memory and
/// nonlinearity to find), plus a constant column.
pub fn paper_sized_trial(seed: u64) -> (Vec<f64>, DMatrix<f64>) {
    let steps = 5000;
    let mut rng = Xoshiro256StarStar::seed_from_u64(seed);
    let u: Vec<f64> = (0..steps).map(|_| rng.next_f64()).collect();
    let decays: Vec<f64> = (0..90).map(|i| -0.5 + 1.4 * i as f64 / 90.0).collect();
    let gains: Vec<f64> = (0..90).map(|_| rng.uniform(0.5, 3.0)).collect();
    let mut state = vec![0.0; 90];
    let mut x = DMatrix::zeros(steps, 91);
    for k in 0..steps {
        for i in 0..90 {
            state[i] = decays[i] * state[i] + (2.0 * u[k] - 1.0);
            x[(k, i)] = (gains[i] * state[i] / 3.0).tanh();
        }
        x[(k, 90)] = 1.0;
    }
    (u, x)
}

/// Run the analysis `repeats` times on the paper-sized trial.
pub fn measure(spec: &IpcSpec, repeats: usize) -> Vec<Measurement> {
    let (u, x) = paper_sized_trial(1);
    (0..repeats)
        .map(|_| {
            let started = Instant::now();
            let ipc = analyse(spec, &u, &x, 500);
            Measurement {
                functions: ipc.functions_evaluated,
                significant: ipc.significant,
                rank: ipc.rank,
                total: ipc.total,
                seconds: started.elapsed().as_secs_f64(),
            }
        })
        .collect()
}

/// The `physrc bench --capacity` report: one line per threshold rule.
pub fn report(repeats: usize) -> Vec<String> {
    let mut lines = vec![format!(
        "capacity analysis, paper-sized trial (91 node columns, T = 4500 rows, degree ≤ 5), one core, best of {repeats}:"
    )];
    for rule in [
        super::Threshold::Robust,
        super::Threshold::Chi2,
        super::Threshold::Surrogate,
    ] {
        let spec = IpcSpec {
            threshold: rule,
            ..IpcSpec::default()
        };
        let runs = measure(&spec, repeats.max(1));
        let best = runs
            .iter()
            .min_by(|a, b| a.seconds.total_cmp(&b.seconds))
            .expect("at least one run");
        lines.push(format!(
            "  {:<9}  {:>6} functions in {:.3} s: {:>8.0} functions/s   (rank {}, {} significant, C_tot {:.2})",
            rule.name(),
            best.functions,
            best.seconds,
            best.functions as f64 / best.seconds,
            best.rank,
            best.significant,
            best.total
        ));
    }
    lines
}
