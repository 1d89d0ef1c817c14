//! Which readout nodes carry the worst-node error: per readout sample of an
//! input interval (rows) and tip coordinate (columns: x, y, z of the tips
//! of sections 1, 2, 3), rms(x − x_ref)/std(x_ref) on the paper input, the
//! metric of `tests/accuracy.rs` split by node.
//!
//! `cargo run --release -p physrc-arm --example node_errors -- [tau] [seconds] [seed]`
//! (defaults 4, 200, 3); `TOL` and `MAXSTEP` override the tolerance and the
//! step cap. Results in docs/arm-profile.md.

use physrc_arm::accuracy::node_errors;
use physrc_arm::drive::run_paper_input;
use physrc_arm::{Arm, ArmParams, Model};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let arg = |i: usize, default: f64| args.get(i).and_then(|s| s.parse().ok()).unwrap_or(default);
    let (tau, sim, seed) = (arg(1, 4.0), arg(2, 200.0), arg(3, 3.0) as u64);
    let model = Model::Integral;
    let mut params = ArmParams::for_model(model);
    if let Some(t) = std::env::var("TOL").ok().and_then(|s| s.parse().ok()) {
        params.tolerance = t;
    }
    if let Some(t) = std::env::var("MAXSTEP").ok().and_then(|s| s.parse().ok()) {
        params.max_step = t;
    }
    let fine = ArmParams {
        tolerance: params.tolerance * 1e-4,
        ..params.clone()
    };
    let steps = (sim / tau).round() as usize;
    let samples = 10;
    let mut arm = Arm::new(params, model).expect("valid");
    let x = run_paper_input(&mut arm, 6.0, tau, steps, samples, seed, Arm::tips)
        .expect("no divergence");
    let mut reference = Arm::new(fine, model).expect("valid");
    let r = run_paper_input(&mut reference, 6.0, tau, steps, samples, seed, Arm::tips)
        .expect("no divergence");
    let coords = arm.dof();
    let errors = node_errors(&x, &r, coords * samples);
    println!(
        "cc-arm, paper input A = 6 (seed {seed}), tau = {tau} s, {sim} s simulated, {:.0} evaluations/s",
        arm.stats().evals as f64 / sim
    );
    println!("sample (t after the jump)  tip x, y, z of each section …  worst");
    for (s, row) in errors.chunks(coords).enumerate() {
        let t = (s + 1) as f64 * tau / samples as f64;
        let cells: String = row.iter().map(|e| format!(" {e:.1e}")).collect();
        let worst = row.iter().copied().fold(0.0, f64::max);
        println!("{:>2} ({t:>6.3} s)  {cells}  {worst:.2e}", s + 1);
    }
}
