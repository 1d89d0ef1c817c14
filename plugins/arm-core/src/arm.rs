//! The simulated arm: state, communication step with internal substeps,
//! outputs and energies. This is the API the plugin wrappers use.

use crate::dynamics::{Dynamics, Terms};
use crate::error::ArmError;
use crate::forces::{actuation_force, Springs};
use crate::integrator::{HoldStage, Integrator, Stats};
use crate::lift::Lift;
use crate::linalg::{Mat, Vect};
use crate::params::{ArmParams, Model, MAX_DOF};
use crate::snapshot::{LiftOrigin, Snapshot};
use crate::stepper::StepFailure;
use crate::system::SecondOrderSystem;

/// How far outside [l_min, l_max] a PMA may be pushed before the run is
/// declared diverged (m). The walls stop it within ~1 mm at full force.
const DIVERGENCE_MARGIN: f64 = 0.05;

/// One arm instance (no heap allocation after construction).
#[derive(Clone)]
pub struct Arm {
    params: ArmParams,
    dynamics: Dynamics,
    springs: Springs,
    integrator: Integrator,
    terms: Terms,
    /// M, C q̇, G and V_g at the current (q, q̇), kept up to date by every
    /// change of the state: the energy outputs read them, and the first
    /// stage of the next step starts from them, so one evaluation serves both.
    here: Terms,
    q: Vect,
    qd: Vect,
    t: f64,
    force: Vect,
    tips: Vect,
}

/// The arm's ODE with the actuation force held over a step.
struct ArmSystem<'a> {
    n: usize,
    dynamics: &'a Dynamics,
    springs: &'a Springs,
    damping: f64,
    force: &'a Vect,
    terms: &'a mut Terms,
    /// The state the step starts from and its terms (the first stage's
    /// evaluation, already done).
    start: (&'a Vect, &'a Vect, &'a Terms),
    /// Total mass of the arm (normalizes the integrator's error norm).
    mass_total: f64,
}

impl SecondOrderSystem for ArmSystem<'_> {
    fn dim(&self) -> usize {
        self.n
    }

    #[inline]
    fn eval(&mut self, q: &Vect, v: &Vect, mass: &mut Mat, rhs: &mut Vect) {
        let (q0, v0, here) = self.start;
        let t: &Terms = if q[..self.n] == q0[..self.n] && v[..self.n] == v0[..self.n] {
            *mass = here.mass;
            here
        } else {
            let t = &mut *self.terms;
            self.dynamics.eval_into(
                q,
                v,
                mass,
                &mut t.coriolis,
                &mut t.gravity,
                &mut t.v_gravity,
            );
            t
        };
        for i in 0..self.n {
            rhs[i] = self.force[i]
                - t.coriolis[i]
                - t.gravity[i]
                - self.damping * v[i]
                - self.springs.force(q[i]).0;
        }
    }

    fn damping(&self, out: &mut Vect) {
        out[..self.n].fill(self.damping);
    }

    fn stiffness(&self, q: &Vect, out: &mut Vect) {
        for i in 0..self.n {
            out[i] = self.springs.force(q[i]).1;
        }
    }

    fn reference_mass(&self) -> f64 {
        self.mass_total
    }
}

impl Arm {
    /// A new arm at rest in its hanging equilibrium with all pressures in the
    /// dead zone. Fails with the offending field if `params` is invalid.
    pub fn new(params: ArmParams, model: Model) -> Result<Self, ArmError> {
        params.validate()?;
        let dynamics = Dynamics::new(&params, model);
        let springs = Springs::new(&params);
        let mut arm = Self {
            dynamics,
            springs,
            integrator: Integrator::new(params.tolerance, params.max_step),
            terms: Terms::default(),
            here: Terms::default(),
            q: [0.0; MAX_DOF],
            qd: [0.0; MAX_DOF],
            t: 0.0,
            force: [0.0; MAX_DOF],
            tips: [0.0; MAX_DOF],
            params,
        };
        arm.reset();
        Ok(arm)
    }

    /// Back to the initial state: t = 0, at rest, straight and hanging. Each
    /// section's PMAs then carry the weight below the section's middle:
    /// l_ij = m g (N − i + ½) / (3k) for section i = 1..N (exact static
    /// equilibrium of the straight pose, which lies inside the walls).
    pub fn reset(&mut self) {
        let p = &self.params;
        let n = p.sections;
        self.q = [0.0; MAX_DOF];
        self.qd = [0.0; MAX_DOF];
        for i in 0..n {
            let carried = p.mass * p.gravity * ((n - i) as f64 - 0.5);
            let l = carried / (3.0 * p.stiffness);
            self.q[3 * i..3 * i + 3].fill(l);
        }
        self.t = 0.0;
        self.force = [0.0; MAX_DOF];
        self.integrator.reset();
        self.after_state_change();
    }

    /// The parameters this arm was built with.
    pub fn params(&self) -> &ArmParams {
        &self.params
    }

    /// The mass model.
    pub fn model(&self) -> Model {
        self.dynamics.model()
    }

    /// The dynamics (for validation: M, C q̇, G at any state).
    pub fn dynamics(&self) -> &Dynamics {
        &self.dynamics
    }

    /// Number of joint variables = number of pressure inputs (3N).
    pub fn dof(&self) -> usize {
        self.params.dof()
    }

    /// Length of the flat state vector, 7·3N + 6 values (the layout is
    /// [`Snapshot`]'s). Restoring it continues a run bit-identically.
    pub fn state_len(&self) -> usize {
        Snapshot::len(self.dof())
    }

    /// Accepted and rejected internal steps since construction or reset.
    pub fn stats(&self) -> Stats {
        self.integrator.stats
    }

    /// Restores the step counters (they are not part of [`Self::state`]: a
    /// plugin keeps them beside it so its diagnostic outputs survive a restore).
    pub fn set_stats(&mut self, stats: Stats) {
        self.integrator.stats = stats;
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.t
    }

    /// PMA length changes q (m), 3N values, section-major.
    pub fn q(&self) -> &[f64] {
        &self.q[..self.dof()]
    }

    /// PMA length rates q̇ (m/s).
    pub fn qdot(&self) -> &[f64] {
        &self.qd[..self.dof()]
    }

    /// Tip positions of all sections in the base frame (m), [x1, y1, z1, x2, ...].
    pub fn tips(&self) -> &[f64] {
        &self.tips[..self.dof()]
    }

    /// Kinetic energy ½ q̇ᵀ M q̇ (J).
    pub fn kinetic_energy(&self) -> f64 {
        self.energies().0
    }

    /// Potential energy V_g + V_e + wall energy (J); V_g = −Σ m g·p̄ is 0 at
    /// the base.
    pub fn potential_energy(&self) -> f64 {
        self.energies().1
    }

    /// Kinetic and potential energy from the terms kept at the current state
    /// (no evaluation; what the plugin writes after every communication step).
    pub fn energies(&self) -> (f64, f64) {
        let t = &self.here;
        let elastic: f64 = self.q().iter().map(|&l| self.springs.energy(l)).sum();
        (t.kinetic_energy(self.qdot()), t.v_gravity + elastic)
    }

    /// Wall part of the potential energy (J): nonzero only outside [l_min, l_max].
    pub fn wall_energy(&self) -> f64 {
        self.q().iter().map(|&l| self.springs.wall_energy(l)).sum()
    }

    /// Everything that continues this run bit-identically.
    pub fn snapshot(&self) -> Snapshot {
        let n = self.dof();
        let part = |v: &Vect| {
            let mut a = [0.0; MAX_DOF];
            a[..n].copy_from_slice(&v[..n]);
            a
        };
        Snapshot {
            dof: n,
            q: part(&self.q),
            qdot: part(&self.qd),
            time: self.t,
            next_step: self.integrator.next_step(),
            force: part(&self.force),
            since_jump: self.integrator.since_jump(),
            lift: self.integrator.lift().map(|lift| {
                let (q0, df) = lift.origin();
                LiftOrigin {
                    q0: part(q0),
                    df: part(df),
                }
            }),
            hold: match self.integrator.hold_stage() {
                HoldStage::Active { s0, q0, v0 } => HoldStage::Active {
                    s0,
                    q0: part(&q0),
                    v0: part(&v0),
                },
                other => other,
            },
        }
    }

    /// Writes the state ([`Snapshot::encode`]) into `out` (length
    /// [`Self::state_len`]).
    pub fn state(&self, out: &mut [f64]) -> Result<(), ArmError> {
        self.snapshot().encode(out)
    }

    /// The state as a new vector (convenience).
    pub fn state_vec(&self) -> Vec<f64> {
        self.snapshot().to_values()
    }

    /// Restores a state written by [`Self::state`].
    pub fn set_state(&mut self, s: &[f64]) -> Result<(), ArmError> {
        let snapshot = Snapshot::decode(self.dof(), s)?;
        self.restore(&snapshot)
    }

    /// Restores a decoded snapshot after checking what depends on this
    /// arm's parameters: the PMA ranges of q and of the lifts' origins.
    fn restore(&mut self, s: &Snapshot) -> Result<(), ArmError> {
        let n = self.dof();
        self.check_range(&s.q[..n])
            .map_err(ArmError::InvalidInput)?;
        let lift = match &s.lift {
            None => None,
            Some(origin) => {
                self.check_range(&origin.q0[..n])
                    .map_err(|e| ArmError::InvalidInput(format!("lift origin: {e}")))?;
                Some(self.lift_at(&origin.q0[..n], &origin.df[..n]))
            }
        };
        if let HoldStage::Active { q0, .. } = &s.hold {
            self.check_range(&q0[..n])
                .map_err(|e| ArmError::InvalidInput(format!("hold lift origin: {e}")))?;
        }
        // Everything is valid: only now commit, so a refused snapshot leaves
        // the arm as it was (the header's promise for an ERROR).
        self.q[..n].copy_from_slice(&s.q[..n]);
        self.qd[..n].copy_from_slice(&s.qdot[..n]);
        self.t = s.time;
        self.integrator.set_next_step(s.next_step);
        self.force[..n].copy_from_slice(&s.force[..n]);
        self.integrator.set_since_jump(s.since_jump);
        self.integrator.set_lift(lift);
        self.integrator.set_hold_stage(s.hold);
        self.after_state_change();
        Ok(())
    }

    /// The linear response to the force change `df` at `q0`, as the
    /// integrator builds it at a jump (M depends on q alone).
    fn lift_at(&self, q0: &[f64], df: &[f64]) -> Lift {
        let n = self.dof();
        let mut terms = Terms::default();
        self.dynamics.eval(q0, &[0.0; MAX_DOF][..n], &mut terms);
        let (mut q, mut f) = ([0.0; MAX_DOF], [0.0; MAX_DOF]);
        q[..n].copy_from_slice(q0);
        f[..n].copy_from_slice(df);
        Lift::new(
            &terms.mass,
            n,
            self.params.damping,
            self.params.stiffness,
            &q,
            &f,
        )
    }

    /// Sets q and q̇ directly (t unchanged); for tests and initial conditions.
    pub fn set_q_qdot(&mut self, q: &[f64], qd: &[f64]) -> Result<(), ArmError> {
        let n = self.dof();
        if q.len() != n || qd.len() != n {
            return Err(ArmError::InvalidInput(format!(
                "q and q̇ need {n} values each"
            )));
        }
        if let Some(i) = q.iter().chain(qd).position(|x| !x.is_finite()) {
            return Err(ArmError::InvalidInput(format!(
                "{} {} is not finite",
                if i < n { "q" } else { "q̇" },
                i % n
            )));
        }
        let mut s = self.snapshot();
        s.q[..n].copy_from_slice(q);
        s.qdot[..n].copy_from_slice(qd);
        self.restore(&s)
    }

    /// PMA forces F (N) for the given gauge pressures (Pa), 3N each.
    pub fn actuation(&self, pressures: &[f64], out: &mut [f64]) {
        for (f, &p) in out.iter_mut().zip(pressures) {
            *f = actuation_force(&self.params, p);
        }
    }

    /// Advances the state by the communication step `h` (s) with the 3N gauge
    /// pressures (Pa) held constant, in ceil(h / max_step) equal substeps.
    pub fn step(&mut self, pressures: &[f64], h: f64) -> Result<(), ArmError> {
        let n = self.dof();
        if pressures.len() != n {
            return Err(ArmError::InvalidInput(format!(
                "expected {n} pressures, got {}",
                pressures.len()
            )));
        }
        if let Some(i) = pressures.iter().position(|p| !p.is_finite()) {
            return Err(ArmError::InvalidInput(format!(
                "pressure {i} is not finite ({})",
                pressures[i]
            )));
        }
        if !(h.is_finite() && h > 0.0) {
            return Err(ArmError::InvalidInput(format!(
                "step size must be finite and > 0, got {h}"
            )));
        }
        let mut changed = false;
        let mut df = [0.0; MAX_DOF];
        for i in 0..n {
            let f = actuation_force(&self.params, pressures[i]);
            changed |= f != self.force[i];
            df[i] = f - self.force[i];
            self.force[i] = f;
        }
        let mut sys = ArmSystem {
            n,
            dynamics: &self.dynamics,
            springs: &self.springs,
            damping: self.params.damping,
            force: &self.force,
            terms: &mut self.terms,
            start: (&self.q, &self.qd, &self.here),
            mass_total: self.params.mass * n as f64 / 3.0,
        };
        let t0 = self.t;
        let (mut q, mut qd) = (self.q, self.qd);
        let result = self
            .integrator
            .advance(&mut sys, &mut q, &mut qd, h, changed.then_some(&df));
        if let Err((failure, reached)) = result {
            let reason = match failure {
                StepFailure::NonFinite => "state became non-finite",
                StepFailure::NotPositiveDefinite => {
                    "mass or iteration matrix not positive definite"
                }
                StepFailure::StepTooSmall => "step size fell below 1e-9 s",
            };
            return Err(ArmError::Diverged {
                time: t0 + reached,
                reason: reason.into(),
            });
        }
        if let Err(reason) = self.check_range(&q[..n]) {
            return Err(ArmError::Diverged {
                time: t0 + h,
                reason,
            });
        }
        self.q = q;
        self.qd = qd;
        self.t = t0 + h;
        self.after_state_change();
        Ok(())
    }

    /// Rejects PMA lengths far beyond the walls (or anywhere near folding a section to zero length).
    fn check_range(&self, q: &[f64]) -> Result<(), String> {
        let p = &self.params;
        let lo = (p.l_min - DIVERGENCE_MARGIN).max(-0.9 * p.length);
        let hi = p.l_max + DIVERGENCE_MARGIN;
        match q.iter().position(|&l| !(lo..=hi).contains(&l)) {
            Some(i) => Err(format!(
                "PMA {i} length change {} m is outside [{lo}, {hi}] m",
                q[i]
            )),
            None => Ok(()),
        }
    }

    /// Tips and the kept terms at the current state: every change of the
    /// state ends here.
    fn after_state_change(&mut self) {
        let n = self.dof();
        self.dynamics
            .tip_positions(&self.q[..n], &mut self.tips[..n]);
        self.dynamics
            .eval(&self.q[..n], &self.qd[..n], &mut self.here);
    }
}
