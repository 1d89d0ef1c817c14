//! What a long hold looks like to the integrator: per twentieth of each hold,
//! the accepted and rejected steps, the evaluations, the largest |q̇| and how
//! far q is from the static pose under the held pressures. It shows why the
//! steps of a long hold stay at the cap: the arm never settles (see
//! docs/arm-profile.md, "Why a long hold does not settle").
//!
//! `cargo run --release -p physrc-arm --example holdtrace [tau] [holds]`
//! (defaults 4 s and 4 holds; `SEED` the input stream, default 7, amplitude 6).
//! The first table in that section was taken without the hold lift, with a
//! scheme since removed (docs/arm-profile.md, "The integrator as it stands").

use physrc_arm::drive::PaperInput;
use physrc_arm::statics::static_equilibrium;
use physrc_arm::{Arm, ArmParams, Model};

fn main() {
    let arg = |i: usize, default: f64| {
        std::env::args()
            .nth(i)
            .map(|s| s.parse().expect("tau and holds are numbers"))
            .unwrap_or(default)
    };
    let tau = arg(1, 4.0);
    let holds = arg(2, 4.0) as usize;
    let seed = std::env::var("SEED").map_or(7, |s| s.parse().expect("SEED is an integer"));
    let model = Model::Integral;
    let params = ArmParams::for_model(model);
    let mut arm = Arm::new(params, model).expect("valid");
    let mut input = PaperInput::new(6.0, seed, arm.params().p_deadzone);
    let mut p = vec![0.0; arm.dof()];
    println!("hold  t (s)  steps  rejected  evals  max|q̇| (m/s)  max|q − q_static| (m)");
    for hold in 0..holds {
        input.next(&mut p);
        let rest = static_equilibrium(arm.params(), &p, arm.q()).expect("a static pose");
        for j in 0..20 {
            let before = arm.stats();
            arm.step(&p, tau / 20.0).expect("no divergence");
            let after = arm.stats();
            let vmax = arm.qdot().iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let off = arm
                .q()
                .iter()
                .zip(&rest)
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
            println!(
                "{hold:4}  {:5.2}  {:5}  {:8}  {:5}  {vmax:12.2e}  {off:20.2e}",
                (j + 1) as f64 * tau / 20.0,
                after.accepted - before.accepted,
                after.rejected - before.rejected,
                after.evals - before.evals
            );
        }
    }
}
