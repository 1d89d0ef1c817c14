//! Integrator accuracy on the paper input against a much finer reference,
//! for a range of tolerances (error vs cost).
//!
//! `cargo run --release -p physrc-arm --example accuracy [seconds] [tau] [cc|cog] [seed]`

// Numeric checks read best with explicit indices.
#![allow(clippy::needless_range_loop)]

use physrc_arm::drive::run_paper_input;
use physrc_arm::{Arm, ArmParams, Model};
use std::time::Instant;

/// Worst over the readout nodes of rms(x − x_ref) / std(x_ref), with the
/// node's index, its std (m), and the pooled ratio over all nodes.
fn worst_node(x: &[f64], r: &[f64], nodes: usize) -> (f64, usize, f64, f64) {
    let k = x.len() / nodes;
    let (mut worst, mut at, mut sd) = (0.0f64, 0, 0.0);
    let (mut num_all, mut den_all) = (0.0, 0.0);
    for j in 0..nodes {
        let mean: f64 = (0..k).map(|t| r[t * nodes + j]).sum::<f64>() / k as f64;
        let num: f64 = (0..k)
            .map(|t| (x[t * nodes + j] - r[t * nodes + j]).powi(2))
            .sum();
        let den: f64 = (0..k).map(|t| (r[t * nodes + j] - mean).powi(2)).sum();
        if (num / den).sqrt() > worst {
            worst = (num / den).sqrt();
            at = j;
            sd = (den / k as f64).sqrt();
        }
        num_all += num;
        den_all += den;
    }
    (worst, at, sd, (num_all / den_all).sqrt())
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let sim: f64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(100.0);
    let tau: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(0.125);
    let model = if args.get(3).map(|s| s == "cog").unwrap_or(false) {
        Model::Cog
    } else {
        Model::Integral
    };
    let seed: u64 = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(7);
    let steps = (sim / tau).round() as usize;
    let run = |tol: f64| {
        let mut arm = Arm::new(
            ArmParams {
                tolerance: tol,
                ..ArmParams::default()
            },
            model,
        )
        .expect("valid");
        let t0 = Instant::now();
        let x =
            run_paper_input(&mut arm, 6.0, tau, steps, 10, seed, Arm::tips).expect("no divergence");
        (x, arm.stats(), t0.elapsed().as_secs_f64())
    };
    let (reference, rs, _) = run(1e-9);
    println!(
        "{model:?}, tau = {tau}, {sim} s; reference tolerance 1e-9: {} steps",
        rs.accepted
    );
    for tol in [1e-3, 3e-4, 1e-4, 3e-5, 1e-5] {
        let (x, st, wall) = run(tol);
        let (w, at, sd, pooled) = worst_node(&x, &reference, 90);
        println!(
            "tolerance {tol:.0e}: worst-node error {w:.3e} (node {at}: tip {} coord {}, std {:.1} mm), pooled {pooled:.3e}, {:.0} steps/s (+{:.0} rejected), {:.0}x real time",
            (at % 9) / 3 + 1,
            ["x", "y", "z"][at % 3],
            sd * 1e3,
            st.accepted as f64 / sim,
            st.rejected as f64 / sim,
            sim / wall
        );
    }
}
