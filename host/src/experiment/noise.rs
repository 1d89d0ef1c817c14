//! Sensor noise on the readout's nodes: physical reservoirs are read
//! through noisy sensors, and noise of standard deviation δ (relative to a
//! node's spread) is what sets how fine a node detail a readout may use
//! (the readout's noise floor, `readout::ridge`). Added to every node
//! sample of the trial, before any phase is split off, so the dump shows
//! what the readout saw.

use nalgebra::DMatrix;
use physrc_prng::Xoshiro256StarStar;

/// The noise of one scenario point, resolved against its node variables.
#[derive(Debug, Clone, PartialEq)]
pub enum NodeNoise {
    /// Standard deviation per node variable, in the node's units.
    Absolute { std: Vec<f64>, seed: u64 },
    /// Fraction of each node column's standard deviation over the trial.
    Relative { fraction: f64, seed: u64 },
}

/// Adds the noise to `nodes` (rows = steps, columns = samples × node
/// variables, sample-major, as `simulate` lays them out). The stream is
/// drawn from the trial seed and the noise seed alone, row by row, so it
/// does not depend on thread count or on any other random draw.
pub fn add(nodes: &mut DMatrix<f64>, noise: &NodeNoise, per_sample: usize, trial_seed: u64) {
    let seed = match noise {
        NodeNoise::Absolute { seed, .. } | NodeNoise::Relative { seed, .. } => *seed,
    };
    let std: Vec<f64> = match noise {
        NodeNoise::Absolute { std, .. } => {
            (0..nodes.ncols()).map(|c| std[c % per_sample]).collect()
        }
        NodeNoise::Relative { fraction, .. } => nodes
            .column_iter()
            .map(|column| {
                let n = column.len() as f64;
                let mean = column.sum() / n;
                let var = column.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n;
                fraction * var.sqrt()
            })
            .collect(),
    };
    // A different stream from the trial's own (weights, input seed).
    let mut rng = Xoshiro256StarStar::seed_from_u64(
        physrc_prng::mix(trial_seed ^ 0x6e6f_6973_6500_0000) ^ seed,
    );
    for k in 0..nodes.nrows() {
        for (c, &s) in std.iter().enumerate() {
            nodes[(k, c)] += s * standard_normal(&mut rng);
        }
    }
}

/// One standard normal draw (Box–Muller, one of the pair kept: simple and
/// deterministic, and the cost is nothing beside a simulation).
fn standard_normal(rng: &mut Xoshiro256StarStar) -> f64 {
    let u1 = 1.0 - rng.uniform(0.0, 1.0); // in (0, 1]: ln is finite
    let u2 = rng.uniform(0.0, 1.0);
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_has_the_declared_spread_per_node_and_is_seeded() {
        let rows = 20000;
        let mut a = DMatrix::zeros(rows, 4); // 2 samples × 2 nodes
        let noise = NodeNoise::Absolute {
            std: vec![0.5, 2.0],
            seed: 3,
        };
        add(&mut a, &noise, 2, 11);
        for (c, want) in [0.5, 2.0, 0.5, 2.0].iter().enumerate() {
            let col = a.column(c);
            let mean = col.sum() / rows as f64;
            let sd = (col.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / rows as f64).sqrt();
            // 4 standard errors of a sample sd (σ/√(2n)) and of a mean (σ/√n).
            assert!(
                (sd - want).abs() < 4.0 * want / (2.0 * rows as f64).sqrt(),
                "{c}: {sd}"
            );
            assert!(
                mean.abs() < 4.0 * want / (rows as f64).sqrt(),
                "{c}: {mean}"
            );
        }
        let mut b = DMatrix::zeros(rows, 4);
        add(&mut b, &noise, 2, 11);
        assert_eq!(a, b);
        let mut c = DMatrix::zeros(rows, 4);
        add(&mut c, &noise, 2, 12);
        assert_ne!(a, c);
    }

    #[test]
    fn relative_noise_scales_with_each_column() {
        let rows = 20000;
        let mut a = DMatrix::from_fn(rows, 2, |k, c| {
            let x = (k as f64 * 0.37).sin();
            if c == 0 {
                x
            } else {
                1000.0 * x
            }
        });
        let clean = a.clone();
        add(
            &mut a,
            &NodeNoise::Relative {
                fraction: 0.01,
                seed: 0,
            },
            2,
            5,
        );
        let spread = |m: &DMatrix<f64>, c: usize| {
            let col = m.column(c);
            let mean = col.sum() / rows as f64;
            (col.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / rows as f64).sqrt()
        };
        let d = &a - &clean;
        for c in 0..2 {
            let ratio = spread(&d, c) / spread(&clean, c);
            assert!((ratio - 0.01).abs() < 0.0005, "{c}: {ratio}");
        }
    }
}
