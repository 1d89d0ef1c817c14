use physrc_arm::accuracy::worst_node_error;
use physrc_arm::drive::run_paper_input;
use physrc_arm::integrator::Method;
use physrc_arm::{Arm, ArmParams, Model};
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let tau: f64 = a[1].parse().unwrap();
    let seed: u64 = a[2].parse().unwrap();
    let steps = (100.0 / tau) as usize;
    let run = |tol: f64, m: Method, lmin: f64| {
        let p = ArmParams {
            tolerance: tol,
            method: m,
            l_min: lmin,
            ..ArmParams::default()
        };
        let mut x = Arm::new(p, Model::Integral).unwrap();
        run_paper_input(&mut x, 6.0, tau, steps, 10, seed).unwrap()
    };
    for lmin in [-0.01, -0.05] {
        let r5 = run(1e-8, Method::Ros34pw2, lmin);
        let r4 = run(1e-7, Method::Hybrid, lmin);
        println!(
            "lmin {lmin}: ref 1e-7 hybrid vs 1e-8 ros34: {:.3e}",
            worst_node_error(&r4, &r5, 90)
        );
        for tol in [1e-3, 3e-4, 1e-4, 3e-5] {
            for m in [Method::Hybrid, Method::Ros34pw2] {
                let x = run(tol, m, lmin);
                println!("  tol {tol:e} {m:?}: {:.3e}", worst_node_error(&x, &r5, 90));
            }
        }
    }
}
