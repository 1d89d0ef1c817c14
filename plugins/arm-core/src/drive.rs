//! Input drivers shared by tests, benchmarks and figures: the paper's random
//! input and a pressure step response, seeded through `physrc-prng`.

use crate::arm::Arm;
use crate::error::ArmError;
use crate::params::{ArmParams, Model};

/// The seeded generator of the drivers: physrc's one splitmix64.
pub use physrc_prng::SplitMix64;

/// The paper's drive (Torres et al. 2018 §III): the three base-section PMAs
/// get p_j = p_dz + w_j · u_k · 100 kPa with w_j ~ U(0, A) per run and
/// u_k ~ U[0, 1] held for τ; all other PMAs stay at 0 (gauge).
#[derive(Clone, Debug)]
pub struct PaperInput {
    /// Input weights w_j of the three base PMAs.
    pub weights: [f64; 3],
    rng: SplitMix64,
    p_deadzone: f64,
}

impl PaperInput {
    /// Draws the weights for amplitude A from `seed`.
    pub fn new(amplitude: f64, seed: u64, p_deadzone: f64) -> Self {
        let mut rng = SplitMix64::new(seed);
        let weights = [(); 3].map(|_| amplitude * rng.next_f64());
        Self {
            weights,
            rng,
            p_deadzone,
        }
    }

    /// Draws the next u_k and writes the pressures for it (`out` has 3N entries).
    pub fn next(&mut self, out: &mut [f64]) -> f64 {
        let u = self.rng.next_f64();
        out.fill(0.0);
        for j in 0..3 {
            out[j] = self.p_deadzone + self.weights[j] * u * 100e3;
        }
        u
    }
}

/// Runs `steps` input timesteps of length τ on `arm` and returns the readout
/// nodes: the 3N values `read` gives (`Arm::tips`, the tip coordinates, or
/// `Arm::q`, the PMA lengths) sampled at kτ + jτ/`samples`, j = 1..samples,
/// flattened per timestep (steps × samples × 3N values).
pub fn run_paper_input(
    arm: &mut Arm,
    amplitude: f64,
    tau: f64,
    steps: usize,
    samples: usize,
    seed: u64,
    read: impl Fn(&Arm) -> &[f64],
) -> Result<Vec<f64>, ArmError> {
    let n = arm.dof();
    let mut input = PaperInput::new(amplitude, seed, arm.params().p_deadzone);
    let mut p = vec![0.0; n];
    let mut out = Vec::with_capacity(steps * samples * n);
    let h = tau / samples as f64;
    for _ in 0..steps {
        input.next(&mut p);
        for _ in 0..samples {
            arm.step(&p, h)?;
            out.extend_from_slice(read(arm));
        }
    }
    Ok(out)
}

/// Tip trajectories of a pressure step from the hanging rest pose.
#[derive(Clone, Debug)]
pub struct Trajectory {
    /// Sample times (s), starting at 0.
    pub times: Vec<f64>,
    /// Tip positions at each time, 3N values per sample.
    pub tips: Vec<Vec<f64>>,
}

/// Applies constant `pressures` (Pa, 3N) from t = 0 and samples the tips every
/// `dt` seconds up to `duration`.
pub fn step_response(
    params: ArmParams,
    model: Model,
    pressures: &[f64],
    duration: f64,
    dt: f64,
) -> Result<Trajectory, ArmError> {
    if !(dt > 0.0 && duration >= 0.0 && dt.is_finite() && duration.is_finite()) {
        return Err(ArmError::InvalidInput(format!(
            "need dt > 0 and duration >= 0, got {dt}, {duration}"
        )));
    }
    let mut arm = Arm::new(params, model)?;
    let steps = (duration / dt).round() as usize;
    let mut traj = Trajectory {
        times: vec![0.0],
        tips: vec![arm.tips().to_vec()],
    };
    for k in 1..=steps {
        arm.step(pressures, dt)?;
        traj.times.push(k as f64 * dt);
        traj.tips.push(arm.tips().to_vec());
    }
    Ok(traj)
}
