//! Where a simulated second goes: per hold time τ, the integrator's accepted
//! and rejected steps, evaluations of M/C/G and factorizations per simulated
//! second, steps per input interval, and the worst-node error against a
//! reference at 10⁴× tighter tolerance (the metric of `tests/accuracy.rs`).
//! Counts do not depend on the machine's load; the real-time factor does.
//!
//! `cargo run --release -p physrc-arm --example profile [seconds] [cc|cog] [tau…]`;
//! `TOL` and `MAXSTEP` in the environment override the default tolerance and
//! step cap (for trying settings; the first-tenth column uses the defaults),
//! `LMIN` moves the compression wall (l_min, m), `DAMPING` sets d, `AMP` the
//! input amplitude (default 6), `NODES=q` reads the PMA lengths instead of the tips, `SEED` the input stream's seed (default 7).
//! (`METHOD` and `REFMETHOD`, which chose among the integrator's earlier
//! schemes, went with them; docs/arm-profile.md, "The integrator as it stands".)
//! The results and what they mean are in docs/arm-profile.md.

use physrc_arm::accuracy::worst_node_error;
use physrc_arm::drive::{run_paper_input, PaperInput};
use physrc_arm::{Arm, ArmParams, Model};
use std::time::Instant;

/// Accepted steps spent in the first readout interval after each input jump,
/// per jump (the boundary layer and the fast transient).
fn first_interval_steps(model: Model, tau: f64, steps: usize, seed: u64) -> f64 {
    let mut arm = Arm::new(ArmParams::for_model(model), model).expect("valid");
    let mut input = PaperInput::new(6.0, seed, arm.params().p_deadzone);
    let mut p = vec![0.0; arm.dof()];
    let mut first = 0;
    for _ in 0..steps {
        input.next(&mut p);
        for j in 0..10 {
            let before = arm.stats().accepted;
            arm.step(&p, tau / 10.0).expect("no divergence");
            if j == 0 {
                first += arm.stats().accepted - before;
            }
        }
    }
    first as f64 / steps as f64
}

/// The paper input at `AMP` (default 6) read through `NODES` (`tips`, the
/// default, or `q`, the PMA lengths), 10 samples per τ.
fn run(arm: &mut Arm, tau: f64, steps: usize, seed: u64) -> Vec<f64> {
    let amplitude = std::env::var("AMP")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(6.0);
    let q_nodes = std::env::var("NODES").is_ok_and(|s| s == "q");
    let read: fn(&Arm) -> &[f64] = if q_nodes { Arm::q } else { Arm::tips };
    run_paper_input(arm, amplitude, tau, steps, 10, seed, read).expect("no divergence")
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let sim: f64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(100.0);
    let model = match args.get(2).map(String::as_str) {
        Some("cog") => Model::Cog,
        _ => Model::Integral,
    };
    let mut taus: Vec<f64> = args.iter().skip(3).filter_map(|s| s.parse().ok()).collect();
    if taus.is_empty() {
        taus = vec![0.125, 0.25, 0.5, 1.0, 2.0, 3.0, 4.0];
    }
    let seed: u64 = std::env::var("SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(7);
    println!(
        "{model:?}, paper input (AMP, NODES and DAMPING in the environment; seed {seed}), 10 samples per tau, {sim} s simulated per tau"
    );
    println!("tau      steps/s  rejected/s  evals/s  factor./s  steps/interval  (in 1st tenth)  worst-node err  x real time");
    for tau in taus {
        let mut params = ArmParams::for_model(model);
        if let Some(t) = std::env::var("TOL").ok().and_then(|s| s.parse().ok()) {
            params.tolerance = t;
        }
        if let Some(t) = std::env::var("LMIN").ok().and_then(|s| s.parse().ok()) {
            params.l_min = t;
        }
        if let Some(d) = std::env::var("DAMPING").ok().and_then(|s| s.parse().ok()) {
            params.damping = d;
        }
        if let Some(t) = std::env::var("MAXSTEP").ok().and_then(|s| s.parse().ok()) {
            params.max_step = t;
        }
        let fine = ArmParams {
            tolerance: params.tolerance * 1e-4,
            ..params.clone()
        };
        let steps = (sim / tau).round() as usize;
        let mut arm = Arm::new(params, model).expect("valid");
        let t0 = Instant::now();
        let x = run(&mut arm, tau, steps, seed);
        let wall = t0.elapsed().as_secs_f64();
        let mut reference = Arm::new(fine, model).expect("valid");
        let r = run(&mut reference, tau, steps, seed);
        let s = arm.stats();
        let per = |c: u64| c as f64 / sim;
        println!(
            "{tau:<6} {:>9.0} {:>11.1} {:>8.0} {:>10.0} {:>15.1} {:>15.1} {:>15.3e} {:>12.0}",
            per(s.accepted),
            per(s.rejected),
            per(s.evals),
            per(s.factorizations),
            s.accepted as f64 / steps as f64,
            first_interval_steps(model, tau, steps, seed),
            worst_node_error(&x, &r, 90),
            sim / wall
        );
    }
}
