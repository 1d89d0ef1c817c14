//! Micro-benchmark of one dynamics evaluation (M, C q̇, G).
//!
//! `cargo run --release -p physrc-arm --example evalbench [cog]`; the
//! environment variable `QO` sets the Gauss points per section (default 5),
//! which splits the cost into its per-point and per-section parts. On a
//! shared machine read the process's user time (`/usr/bin/time -f %U`),
//! not the printed wall time.

use physrc_arm::dynamics::{Dynamics, Terms};
use physrc_arm::{ArmParams, Model};
use std::time::Instant;
fn main() {
    let model = if std::env::args().nth(1).as_deref() == Some("cog") {
        Model::Cog
    } else {
        Model::Integral
    };
    let qo: usize = std::env::var("QO")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(5);
    let d = Dynamics::new(
        &ArmParams {
            quad_order: qo,
            ..ArmParams::default()
        },
        model,
    );
    let mut t = Terms::default();
    let mut q = [
        0.01, 0.03, -0.005, 0.002, 0.004, -0.001, 0.0, 0.003, 0.001, 0., 0., 0.,
    ];
    let qd = [
        0.1, -0.2, 0.3, 0.1, 0.0, -0.1, 0.05, 0.02, -0.03, 0., 0., 0.,
    ];
    let n = 1_000_000;
    let t0 = Instant::now();
    let mut acc = 0.0;
    for k in 0..n {
        q[0] = 0.01 + 1e-9 * (k % 7) as f64;
        d.eval(&q, &qd, &mut t);
        acc += t.mass[0][0] + t.coriolis[3];
    }
    println!(
        "{model:?}: {:.3} us per eval ({acc:.3})",
        t0.elapsed().as_secs_f64() * 1e6 / n as f64
    );
}
