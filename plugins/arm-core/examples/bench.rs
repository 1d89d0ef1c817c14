//! Real-time factor of the arm models on the paper's random input.
//!
//! `cargo run --release -p physrc-arm --example bench [simulated_seconds]`
//! (single thread). Prints simulated seconds per wall-clock second.

// Numeric checks read best with explicit indices.
#![allow(clippy::needless_range_loop)]

use physrc_arm::drive::run_paper_input;
use physrc_arm::{Arm, ArmParams, Model};
use std::time::Instant;

fn main() {
    let sim_seconds: f64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(400.0);
    println!("paper random input, A = 6, outputs every tau/10, {sim_seconds} s simulated per case");
    for model in [Model::Integral, Model::Cog] {
        for tau in [0.125, 1.0] {
            let mut arm =
                Arm::new(ArmParams::for_model(model), model).expect("default parameters are valid");
            let steps = (sim_seconds / tau).round() as usize;
            let t0 = Instant::now();
            let nodes = run_paper_input(&mut arm, 6.0, tau, steps, 10, 42, Arm::tips)
                .expect("run does not diverge");
            let wall = t0.elapsed().as_secs_f64();
            let checksum: f64 = nodes.iter().sum();
            println!(
                "{model:?} tau = {tau:5.3} s: {:8.0}x real time ({:.3} ms wall per simulated s, {:.0} steps/s; checksum {checksum:.6e})",
                steps as f64 * tau / wall,
                1e3 * wall / (steps as f64 * tau),
                arm.stats().accepted as f64 / (steps as f64 * tau),
            );
        }
    }
}
