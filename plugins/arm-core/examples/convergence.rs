//! Convergence of the worst-node error with the tolerance on one input
//! stream, against a reference two orders tighter than any tolerance tried
//! (itself checked against a run at 10× its tolerance), with the compression
//! wall where it is and moved out of reach. This is how the one stream over
//! 10⁻³ (τ = 0.5 s, seed 7) was traced; see docs/arm-profile.md (that trace
//! also compared schemes since removed, "The integrator as it stands").
//!
//! `cargo run --release -p physrc-arm --example convergence -- [tau] [seed]`
//! (default 0.5 s and 7; 100 simulated s, the paper input at A = 6).

use physrc_arm::accuracy::worst_node_error;
use physrc_arm::drive::run_paper_input;
use physrc_arm::{Arm, ArmParams, Model};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let tau: f64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(0.5);
    let seed: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(7);
    let steps = (100.0 / tau).round() as usize;
    let run = |tolerance: f64, l_min: f64| {
        let params = ArmParams {
            tolerance,
            l_min,
            ..ArmParams::default()
        };
        let mut arm = Arm::new(params, Model::Integral).expect("valid parameters");
        run_paper_input(&mut arm, 6.0, tau, steps, 10, seed, Arm::tips).expect("no divergence")
    };
    println!("tau = {tau} s, seed {seed}, 100 s: worst-node error against a reference at 1e-8");
    for (wall, l_min) in [
        ("wall at l_min = -0.01 m", -0.01),
        ("wall moved to -0.05 m", -0.05),
    ] {
        let reference = run(1e-8, l_min);
        let check = run(1e-7, l_min);
        println!(
            "{wall}: 1e-7 against the reference {:.3e}",
            worst_node_error(&check, &reference, 90)
        );
        for tolerance in [1e-3, 3e-4, 1e-4, 3e-5] {
            let x = run(tolerance, l_min);
            println!(
                "  tolerance {tolerance:e}: {:.3e}",
                worst_node_error(&x, &reference, 90)
            );
        }
    }
}
