//! Integrator accuracy at the default settings on the paper's input, against
//! a reference run with a 10⁴× tighter tolerance (≈ 20× more steps).
//!
//! Metric, per readout node (9 tip coordinates × 10 samples per τ = 90 nodes):
//! RMS over the run of (x − x_ref) divided by the standard deviation of x_ref
//! (its RMS deviation from its own mean, so the large mean of z does not hide
//! errors). The worst of the 90 nodes is asserted.

use physrc_arm::accuracy::worst_node_error;
use physrc_arm::drive::run_paper_input;
use physrc_arm::{Arm, ArmParams, Model};

fn compare(model: Model, params: ArmParams, tau: f64, seconds: f64, seed: u64) -> (f64, u64, u64) {
    let steps = (seconds / tau).round() as usize;
    let fine = ArmParams {
        tolerance: params.tolerance * 1e-4,
        ..params.clone()
    };
    let mut a = Arm::new(params, model).unwrap();
    let mut b = Arm::new(fine, model).unwrap();
    let x = run_paper_input(&mut a, 6.0, tau, steps, 10, seed, Arm::tips).unwrap();
    let r = run_paper_input(&mut b, 6.0, tau, steps, 10, seed, Arm::tips).unwrap();
    (
        worst_node_error(&x, &r, 90),
        a.stats().accepted,
        b.stats().accepted,
    )
}

#[test]
fn default_settings_are_accurate_on_the_paper_input() {
    let (err, steps, ref_steps) = compare(Model::Integral, ArmParams::default(), 0.125, 100.0, 7);
    println!("integral, A = 6, tau = 0.125, 100 s: worst-node relative RMS error {err:.3e} ({steps} vs {ref_steps} steps)");
    assert!(
        ref_steps > 10 * steps,
        "reference must be at least 10x finer"
    );
    assert!(err < 1e-3, "{err}");
}

#[test]
fn default_settings_are_accurate_for_slow_input_and_cog_model() {
    let (err, steps, ref_steps) = compare(Model::Integral, ArmParams::default(), 1.0, 100.0, 8);
    println!("integral, tau = 1, 100 s: worst-node error {err:.3e} ({steps} vs {ref_steps} steps)");
    assert!(err < 1e-3, "{err}");
    let (err, steps, ref_steps) =
        compare(Model::Cog, ArmParams::for_model(Model::Cog), 0.125, 50.0, 9);
    println!("cog, tau = 0.125, 50 s: worst-node error {err:.3e} ({steps} vs {ref_steps} steps)");
    assert!(err < 1e-3, "{err}");
}

#[test]
fn low_damping_runs_stay_stable() {
    // d = 10 (a tenth of the default): lively, wall contacts; a fixed 12.5 ms
    // step diverges here, the adaptive one must not.
    for model in [Model::Integral, Model::Cog] {
        let p = ArmParams {
            damping: 10.0,
            ..ArmParams::default()
        };
        let mut arm = Arm::new(p, model).unwrap();
        let x = run_paper_input(&mut arm, 6.0, 0.125, 160, 10, 3, Arm::tips).unwrap();
        assert!(x.iter().all(|v| v.is_finite()));
    }
}
