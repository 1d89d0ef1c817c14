//! Adaptive time integration of M(q) q̈ = g(q, q̇) for the arm.
//!
//! Each input jump sends the light, overdamped directions of M through a
//! boundary layer (|λ| up to ~2·10⁴ s⁻¹) and then excites the 5–21 Hz
//! modes; a long hold carries only the slow pendulum pair. So each phase
//! gets its own scheme, all linearly implicit W-methods ([`crate::stepper`]),
//! which stay L-stable and keep their order with the diagonal stiff part
//! as the Jacobian:
//!
//! - **The window after a jump** ([`HYBRID_WINDOW`]): W6S4OS, stepping the
//!   difference from the exact response of the stiff linear part to the
//!   jump ([`crate::lift`]) while no PMA is in a wall, so a formula, not
//!   the steps, carries the boundary layer.
//! - **The rest of the hold**: ROS34PW2, whose estimate keeps track of the
//!   error accumulated over a long hold at the step cap; W6S4OS's does not.
//! - **From [`HOLD_START`]**: ROS34PW2 stepping the difference from the slow
//!   modes' closed-form response about the static pose ([`crate::hold`]),
//!   so the steps follow only what that linear model misses.
//!
//! The step size follows the embedded estimate in the mass-matrix metric
//! ([`crate::stepper::Workspace::error_norm`]), h ← h·clamp(0.9·err^(−1/k),
//! 0.2, 4) up to `max_step`, and steps end exactly on communication points.
//! Dropping a lift is exact: the state kept between steps is always the
//! system's own. The phase depends on the time since the last jump, so that
//! time, the lift's origin and the hold lift's stage are restorable state;
//! results do not depend on wall-clock time or thread count.
//!
//! Why each constant has its value, and the schemes measured and dropped:
//! docs/arm-profile.md ("The integrator as it stands").

use crate::hold::HoldLift;
use crate::lift::{Lift, LiftPath, PATH_POINTS};
use crate::linalg::{Vect, ZERO_MAT};
use crate::params::MAX_DOF;
use crate::stepper::{StepFailure, Workspace};
use crate::system::SecondOrderSystem;
use crate::tableau::RosenbrockW;

/// First step after a jump when there is no lift (a PMA was in a wall): the
/// step itself must resolve the boundary layer.
pub const JUMP_STEP_W6S4OS: f64 = 1e-4;
/// First step after a jump with the lift: the lift carries the boundary
/// layer; what limits the step is the Coriolis force of the light
/// directions' fast velocity change, which the linear lift leaves out.
pub const JUMP_STEP_LIFTED: f64 = 4e-3;
/// Below this step the controller gives up (s).
const MIN_STEP: f64 = 1e-9;

/// Counters of the adaptive driver.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Accepted steps.
    pub accepted: u64,
    /// Rejected steps.
    pub rejected: u64,
    /// Evaluations of M, C q̇ and G, one per stage, accepted or not, except
    /// a retry's first stage, which is kept from the rejected try. (The arm
    /// serves a communication step's first stage from the terms it keeps at
    /// its state and evaluates once at the step's end instead, so through
    /// the arm this is also the number of evaluations done.)
    pub evals: u64,
    /// Cholesky factorizations (of M at a stage or of the iteration matrix).
    pub factorizations: u64,
}

/// Time after an input change that W6S4OS steps (s): the overdamped
/// transient it is for has decayed by then.
pub const HYBRID_WINDOW: f64 = 0.05;
/// Tolerance of the W6S4OS steps relative to the driver's: its embedded
/// estimate is of higher order and larger scale than ROS34PW2's, so the
/// same number would over-resolve.
pub const HYBRID_TOL_FACTOR: f64 = 5.0;
/// Step controller exponent of the W6S4OS steps, lower than the h⁴ their
/// estimate scales with: while the steps grow after a jump the transient
/// decays, so the estimate stays flat from step to step instead of growing
/// like h⁴, and k = 4 grew the step too slowly.
pub const HYBRID_WINDOW_EXPONENT: f64 = 2.0;
/// Growth exponent that decides whether the step after the first accepted
/// step following a jump may take the rest of the readout interval at once.
/// That first step's estimate is dominated by the onset of the response the
/// lift leaves out, which does not recur, so it overstates the next step's.
pub const FIRST_STEP_EXPONENT: f64 = 0.5;
/// Factor on the step when ROS34PW2 takes over at the window's end: W6S4OS's
/// last step is too long for ROS34PW2's estimate and would be rejected.
pub const HYBRID_HANDOVER_FACTOR: f64 = 0.35;
/// Tolerance of the steps that follow the hold lift relative to the
/// driver's: the difference they integrate is small, so the steps grow, and
/// at the full tolerance the error grew with them.
pub const HOLD_TOL_FACTOR: f64 = 0.2;
/// Time after a jump from which the hold lift is followed (s). Building it
/// costs 2(n + 1) evaluations and a few Newton corrections, which a hold must
/// win back; from 1 s, holds of τ ≤ 1 s never build it.
pub const HOLD_START: f64 = 1.0;
/// Step cap while the hold lift is followed, relative to `max_step`: set by
/// what the readout sees at small amplitudes, not by the worst-node error.
pub const HOLD_STEP_FACTOR: f64 = 5.0 / 3.0;

/// Where the hold lift stands in the current hold (restorable state).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum HoldStage {
    /// Not built yet in this hold.
    Pending,
    /// Built from the state at `s0` (time since the jump), q0, v0.
    Active { s0: f64, q0: Vect, v0: Vect },
    /// Dropped (wall contact) or not found; none until the next jump.
    Done,
}

/// x^(1/k): the controller's exponents by their own roots (a general power
/// was ~0.6 % of the arm's time at τ = 0.125 s).
#[inline]
fn root(x: f64, k: f64) -> f64 {
    if k == 2.0 {
        x.sqrt()
    } else if k == 3.0 {
        x.cbrt()
    } else {
        x.powf(1.0 / k)
    }
}

/// Adaptive step-size driver around [`RosenbrockW`].
#[derive(Clone)]
pub struct Integrator {
    ros34pw2: RosenbrockW,
    w6s4os: RosenbrockW,
    /// Time since the last input change (s); part of the restorable state.
    since_jump: f64,
    tolerance: f64,
    max_step: f64,
    h: f64,
    ws: Workspace,
    /// The linear response to the last jump, while it is used.
    lift: Option<Lift>,
    path: LiftPath,
    /// The slow modes' response through the hold, and where it stands.
    hold: Option<HoldLift>,
    hold_stage: HoldStage,
    /// Step counters since construction or [`Self::reset`].
    pub stats: Stats,
}

impl Integrator {
    /// Driver with the given error tolerance and step cap.
    pub fn new(tolerance: f64, max_step: f64) -> Self {
        Self {
            ros34pw2: RosenbrockW::ros34pw2(),
            w6s4os: RosenbrockW::w6s4os(),
            since_jump: 0.0,
            tolerance,
            max_step,
            h: JUMP_STEP_LIFTED,
            ws: Workspace::default(),
            lift: None,
            path: LiftPath::default(),
            hold: None,
            hold_stage: HoldStage::Pending,
            stats: Stats::default(),
        }
    }

    /// Step size the next step will try (s).
    pub fn next_step(&self) -> f64 {
        self.h
    }

    /// Sets the step size the next step will try (checkpoint restore).
    pub fn set_next_step(&mut self, h: f64) {
        self.h = h;
    }

    /// Time since the last input change (s), as far as the driver has seen.
    pub fn since_jump(&self) -> f64 {
        self.since_jump
    }

    /// Sets the time since the last input change (checkpoint restore).
    pub fn set_since_jump(&mut self, t: f64) {
        self.since_jump = t;
    }

    /// The linear response the steps follow, if any (part of the restorable state).
    pub fn lift(&self) -> Option<&Lift> {
        self.lift.as_ref()
    }

    /// Sets the linear response the steps follow (checkpoint restore).
    pub fn set_lift(&mut self, lift: Option<Lift>) {
        self.lift = lift;
    }

    /// Where the hold lift stands (part of the restorable state).
    pub fn hold_stage(&self) -> HoldStage {
        self.hold_stage
    }

    /// Sets where the hold lift stands (checkpoint restore); an active one
    /// is rebuilt from its origin at the next step, bit for bit.
    pub fn set_hold_stage(&mut self, stage: HoldStage) {
        self.hold_stage = stage;
        self.hold = None;
    }

    /// Whether the next step uses W6S4OS (else ROS34PW2), its tolerance and
    /// the step controller's exponent k (h ← h·0.9·err^(−1/k)). A flag, not a
    /// reference, so the step can borrow the tableau and the workspace side
    /// by side without copying the tableau every step.
    fn pick(&self) -> (bool, f64, f64) {
        if self.since_jump < HYBRID_WINDOW {
            (
                true,
                self.tolerance * HYBRID_TOL_FACTOR,
                HYBRID_WINDOW_EXPONENT,
            )
        } else {
            let factor = if self.hold.is_some() {
                HOLD_TOL_FACTOR
            } else {
                1.0
            };
            (
                false,
                self.tolerance * factor,
                self.ros34pw2.est_order as f64,
            )
        }
    }

    /// Forgets the step size history (the next step starts as after an
    /// input change).
    pub fn reset(&mut self) {
        self.h = JUMP_STEP_LIFTED;
        self.since_jump = 0.0;
        self.lift = None;
        self.hold = None;
        self.hold_stage = HoldStage::Pending;
        self.stats = Stats::default();
        self.ws.evals = 0;
        self.ws.factorizations = 0;
    }

    /// Builds, rebuilds (after a restore) or drops the hold lift before a
    /// step: built once per hold when the window after the jump has ended
    /// and no PMA is in a wall, dropped for the rest of the hold when one
    /// meets a wall (the linearization holds off the walls only).
    fn update_hold<S: SecondOrderSystem>(&mut self, sys: &mut S, n: usize, q: &Vect, v: &Vect) {
        if self.lift.is_some() || self.since_jump < HOLD_START {
            return;
        }
        let mut k = [0.0; MAX_DOF];
        sys.stiffness(q, &mut k);
        let off_walls = k[..n].iter().all(|&x| x == k[0]);
        match self.hold_stage {
            HoldStage::Done => {}
            _ if !off_walls => {
                self.hold = None;
                self.hold_stage = HoldStage::Done;
            }
            HoldStage::Pending => {
                self.hold = HoldLift::new(sys, n, self.since_jump, q, v, &mut self.stats.evals);
                self.hold_stage = match &self.hold {
                    Some(_) => HoldStage::Active {
                        s0: self.since_jump,
                        q0: *q,
                        v0: *v,
                    },
                    None => HoldStage::Done,
                };
            }
            HoldStage::Active { s0, q0, v0 } => {
                if self.hold.is_none() {
                    self.hold = HoldLift::new(sys, n, s0, &q0, &v0, &mut self.stats.evals);
                    if self.hold.is_none() {
                        self.hold_stage = HoldStage::Done;
                    }
                }
            }
        }
    }

    /// Advances (q, v) by `duration`. `jump` is the change of the forcing at
    /// the start of this interval, if it changed (the step restarts small). On error
    /// (q, v) hold the last accepted state and the time reached is returned.
    pub fn advance<S: SecondOrderSystem>(
        &mut self,
        sys: &mut S,
        q: &mut Vect,
        v: &mut Vect,
        duration: f64,
        jump: Option<&Vect>,
    ) -> Result<(), (StepFailure, f64)> {
        let n = sys.dim();
        self.ws.forget_first_stage();
        if let Some(df) = jump {
            self.h = self.h.min(JUMP_STEP_LIFTED);
            self.since_jump = 0.0;
            self.lift = None;
            self.hold = None;
            self.hold_stage = HoldStage::Pending;
            let (mut d, mut k) = ([0.0; MAX_DOF], [0.0; MAX_DOF]);
            sys.damping(&mut d);
            sys.stiffness(q, &mut k);
            if d[..n].iter().all(|&x| x == d[0]) && k[..n].iter().all(|&x| x == k[0]) {
                let (mut mass, mut g) = (ZERO_MAT, [0.0; MAX_DOF]);
                sys.eval(q, v, &mut mass, &mut g);
                self.lift = Some(Lift::new(&mass, n, d[0], k[0], q, df));
            } else {
                // A PMA in a wall: no lift, so the step must resolve the
                // boundary layer itself.
                self.h = self.h.min(JUMP_STEP_W6S4OS);
            }
        }
        let mut done = 0.0;
        let (mut q1, mut v1) = ([0.0; MAX_DOF], [0.0; MAX_DOF]);
        while done < duration {
            if let Some(l) = &self.lift {
                // The lift ends with the window, or when a PMA meets a wall
                // (the response assumes k·I; measured: with it kept through
                // wall contact, τ = 0.5 s seed 7 went from 2.7 to 5.3·10⁻³).
                // Either is exact: the state is always the system's own.
                let mut k = [0.0; MAX_DOF];
                sys.stiffness(q, &mut k);
                if self.since_jump >= HYBRID_WINDOW || k[..n].iter().any(|&x| x != l.stiffness()) {
                    self.lift = None;
                }
            }
            self.update_hold(sys, n, q, v);
            let rem = duration - done;
            let cap = if self.hold.is_some() {
                self.max_step * HOLD_STEP_FACTOR
            } else {
                self.max_step
            };
            let h_want = self.h.min(cap);
            // Equal steps to the end of the interval; the tolerance avoids a sliver step.
            let steps_left = (rem / h_want * (1.0 - 1e-12)).ceil().max(1.0);
            let h = rem / steps_left;
            let (w6, tolerance, exponent) = self.pick();
            let tableau = if w6 { &self.w6s4os } else { &self.ros34pw2 };
            // One inlined copy of the step per arm size (1–4 sections).
            let ws = &mut self.ws;
            let mut theta = [1.0; PATH_POINTS];
            theta[..tableau.stages].copy_from_slice(&tableau.theta[..tableau.stages]);
            let lift = match (&mut self.lift, &mut self.hold) {
                (Some(l), _) => {
                    l.path(
                        self.since_jump,
                        h,
                        &theta[..=tableau.stages],
                        &mut self.path,
                    );
                    Some(&self.path)
                }
                (None, Some(hl)) => {
                    hl.path(
                        self.since_jump,
                        h,
                        &theta[..=tableau.stages],
                        &mut self.path,
                    );
                    Some(&self.path)
                }
                (None, None) => None,
            };
            let result = match n {
                9 => tableau.step::<9, S>(sys, q, v, h, ws, &mut q1, &mut v1, lift),
                6 => tableau.step::<6, S>(sys, q, v, h, ws, &mut q1, &mut v1, lift),
                3 => tableau.step::<3, S>(sys, q, v, h, ws, &mut q1, &mut v1, lift),
                12 => tableau.step::<12, S>(sys, q, v, h, ws, &mut q1, &mut v1, lift),
                _ => tableau.step::<0, S>(sys, q, v, h, ws, &mut q1, &mut v1, lift),
            };
            self.stats.evals += std::mem::take(&mut self.ws.evals);
            self.stats.factorizations += std::mem::take(&mut self.ws.factorizations);
            match result {
                Ok(()) => {}
                Err(StepFailure::NonFinite) | Err(StepFailure::NotPositiveDefinite)
                    if h > 1e3 * MIN_STEP =>
                {
                    // A too-long step can leave the physical range: retry shorter.
                    self.stats.rejected += 1;
                    self.h = h * 0.2;
                    continue;
                }
                Err(e) => return Err((e, done)),
            }
            let err = self.ws.error_norm(sys.reference_mass(), n, tolerance);
            // The first step after a jump carries the onset of what the lift
            // leaves (the arm moves at the jump, the lift starts from rest),
            // which does not recur: if growing with FIRST_STEP_EXPONENT would
            // reach the next readout point, the next step goes there.
            let first = self.since_jump == 0.0 && self.lift.is_some() && err <= 1.0;
            let to_sample = first
                && steps_left > 1.0
                && (0.9 * root(err, FIRST_STEP_EXPONENT).recip()).min(4.0) * h >= rem - h;
            let fac = if err > 0.0 {
                (0.9 * root(err, exponent).recip()).clamp(0.2, 4.0)
            } else {
                4.0
            };
            if err <= 1.0 {
                *q = q1;
                *v = v1;
                done = if steps_left == 1.0 {
                    duration
                } else {
                    done + h
                };
                self.stats.accepted += 1;
                self.since_jump += h;
                // Do not let the forced shortening at the interval end shrink the history.
                self.h = (h * fac).max(if fac >= 1.0 { self.h } else { 0.0 });
                if to_sample {
                    self.h = self.h.max(rem - h);
                }
                if w6 && !self.pick().0 {
                    // ROS34PW2 takes over: W6S4OS's step is too long for it.
                    self.h *= HYBRID_HANDOVER_FACTOR;
                }
            } else {
                self.stats.rejected += 1;
                self.h = h * fac;
            }
            if self.h < MIN_STEP {
                return Err((StepFailure::StepTooSmall, done));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::Mat;

    /// Two coupled nonlinear oscillators with configuration-dependent mass; the
    /// "stiff part" given to the method is deliberately wrong (W-method
    /// property: order 3 for any A, in the non-stiff regime — with hλ ≫ 1 the
    /// order reduces, which is why the arm uses step-size control).
    struct Toy {
        k_guess: f64,
    }

    impl SecondOrderSystem for Toy {
        fn dim(&self) -> usize {
            2
        }
        fn eval(&mut self, q: &Vect, v: &Vect, m: &mut Mat, g: &mut Vect) {
            m[0][0] = 1.0 + 0.5 * q[1] * q[1];
            m[0][1] = 0.02 * q[0];
            m[1][0] = m[0][1];
            m[1][1] = 0.5;
            g[0] = -q[0] - 0.5 * q[0].powi(3) - 0.1 * v[0] + 0.3 * v[1] * v[1];
            g[1] = -40.0 * q[1] - 5.0 * v[1] + 0.2 * q[0];
        }
        fn damping(&self, out: &mut Vect) {
            out[0] = 0.1;
            out[1] = 5.0;
        }
        fn stiffness(&self, _q: &Vect, out: &mut Vect) {
            out[0] = self.k_guess;
            out[1] = 40.0 * self.k_guess;
        }
    }

    fn run(h: f64, k_guess: f64) -> f64 {
        run_with(RosenbrockW::ros34pw2(), h, k_guess)
    }

    fn run_with(rw: RosenbrockW, h: f64, k_guess: f64) -> f64 {
        let mut sys = Toy { k_guess };
        let mut ws = Workspace::default();
        let mut q = [0.0; MAX_DOF];
        let mut v = [0.0; MAX_DOF];
        q[0] = 1.0;
        q[1] = 0.1;
        let (mut q1, mut v1) = (q, v);
        for _ in 0..(2.0 / h).round() as usize {
            rw.step::<0, _>(&mut sys, &q, &v, h, &mut ws, &mut q1, &mut v1, None)
                .unwrap();
            q = q1;
            v = v1;
        }
        q[0]
    }

    #[test]
    fn ros34pw2_is_third_order_even_with_a_wrong_jacobian() {
        for &k_guess in &[1.0, 3.0, 0.0] {
            let reference = run(1e-4, k_guess);
            let e1 = (run(0.02, k_guess) - reference).abs();
            let e2 = (run(0.01, k_guess) - reference).abs();
            let order = (e1 / e2).log2();
            assert!(
                order > 2.6 && order < 3.6,
                "k_guess {k_guess}: errors {e1:e} {e2:e}, order {order}"
            );
        }
    }

    #[test]
    fn w6s4os_is_fourth_order_even_with_a_wrong_jacobian() {
        for &k_guess in &[1.0, 3.0, 0.0] {
            let rw = RosenbrockW::w6s4os();
            let reference = run_with(rw, 1e-4, k_guess);
            let e1 = (run_with(rw, 0.04, k_guess) - reference).abs();
            let e2 = (run_with(rw, 0.02, k_guess) - reference).abs();
            let order = (e1 / e2).log2();
            assert!(
                order > 3.6 && order < 4.6,
                "k_guess {k_guess}: errors {e1:e} {e2:e}, order {order}"
            );
        }
    }

    /// Size of the error estimate of one step of length h from a fixed state.
    fn estimate(rw: &RosenbrockW, h: f64, k_guess: f64) -> f64 {
        let mut sys = Toy { k_guess };
        let mut ws = Workspace::default();
        let mut q = [0.0; MAX_DOF];
        q[0] = 1.0;
        q[1] = 0.1;
        let v = [0.0; MAX_DOF];
        let (mut q1, mut v1) = (q, v);
        rw.step::<0, _>(&mut sys, &q, &v, h, &mut ws, &mut q1, &mut v1, None)
            .unwrap();
        (0..2)
            .map(|k| ws.err_q[k].powi(2) + ws.err_v[k].powi(2))
            .sum::<f64>()
            .sqrt()
    }

    #[test]
    fn error_estimates_scale_with_the_controller_power() {
        // The embedded solutions are W-methods of orders 2 and 3: the local
        // error estimate falls as h³ and h⁴ for any Jacobian approximation,
        // the powers the step controller assumes (`est_order`).
        for rw in [RosenbrockW::ros34pw2(), RosenbrockW::w6s4os()] {
            for &k_guess in &[1.0, 0.0] {
                let (e1, e2) = (estimate(&rw, 0.02, k_guess), estimate(&rw, 0.01, k_guess));
                let power = (e1 / e2).log2();
                assert!(
                    (power - rw.est_order as f64).abs() < 0.4,
                    "{} stages, k_guess {k_guess}: {e1:e} {e2:e}, power {power}",
                    rw.stages
                );
            }
        }
    }

    #[test]
    fn adaptive_driver_meets_tolerance_on_toy() {
        let mut sys = Toy { k_guess: 1.0 };
        let mut q = [0.0; MAX_DOF];
        let mut v = [0.0; MAX_DOF];
        q[0] = 1.0;
        q[1] = 0.1;
        let mut int = Integrator::new(1e-4, 0.1);
        for _ in 0..20 {
            int.advance(&mut sys, &mut q, &mut v, 0.1, None).unwrap();
        }
        let reference = run(1e-4, 1.0);
        assert!((q[0] - reference).abs() < 1e-4, "{} vs {reference}", q[0]);
        assert!(int.stats.accepted > 10);
    }

    #[test]
    fn a_retry_reuses_the_first_stage_and_steps_as_a_fresh_workspace_would() {
        let mut sys = Toy { k_guess: 1.0 };
        let mut q = [0.0; MAX_DOF];
        q[0] = 1.0;
        q[1] = 0.1;
        let v = [0.2; MAX_DOF];
        let rw = RosenbrockW::ros34pw2();
        let (mut qa, mut va, mut qb, mut vb) = (
            [0.0; MAX_DOF],
            [0.0; MAX_DOF],
            [0.0; MAX_DOF],
            [0.0; MAX_DOF],
        );
        // A long try (as if rejected), then the retry from the same state.
        let mut kept = Workspace::default();
        rw.step::<0, _>(&mut sys, &q, &v, 0.2, &mut kept, &mut qa, &mut va, None)
            .unwrap();
        kept.evals = 0;
        rw.step::<0, _>(&mut sys, &q, &v, 0.05, &mut kept, &mut qa, &mut va, None)
            .unwrap();
        assert_eq!(
            kept.evals,
            rw.stages as u64 - 1,
            "the retry evaluated its first stage again"
        );
        let mut fresh = Workspace::default();
        rw.step::<0, _>(&mut sys, &q, &v, 0.05, &mut fresh, &mut qb, &mut vb, None)
            .unwrap();
        assert_eq!((qa, va), (qb, vb));
        assert_eq!((kept.err_q, kept.err_v), (fresh.err_q, fresh.err_v));
        assert_eq!(
            kept.error_norm(1.0, 2, 1e-3).to_bits(),
            fresh.error_norm(1.0, 2, 1e-3).to_bits()
        );
    }

    #[test]
    fn a_new_forcing_is_evaluated_even_from_the_state_a_step_started_at() {
        // At rest under no force the state does not move at all, so the next
        // interval's first step starts where the last one's did: the kept
        // first stage belongs to the old forcing and must not be used.
        let (mut q, mut v) = ([0.0; MAX_DOF], [0.0; MAX_DOF]);
        let mut int = Integrator::new(1e-4, 0.01);
        int.advance(&mut Overdamped { force: 0.0 }, &mut q, &mut v, 0.02, None)
            .unwrap();
        assert_eq!((q, v), ([0.0; MAX_DOF], [0.0; MAX_DOF]));
        let mut fresh = Integrator::new(1e-4, 0.01);
        fresh.set_next_step(int.next_step());
        fresh.set_since_jump(int.since_jump());
        let (mut qf, mut vf) = (q, v);
        int.advance(&mut Overdamped { force: 1.0 }, &mut q, &mut v, 0.02, None)
            .unwrap();
        fresh
            .advance(&mut Overdamped { force: 1.0 }, &mut qf, &mut vf, 0.02, None)
            .unwrap();
        assert!(q[0] != 0.0);
        assert_eq!((q, v), (qf, vf));
    }

    /// M q̈ = F − d q̇ − k q with a constant, coupled M whose two modes
    /// (5 g and 50 g) are overdamped: the part of the arm the lift is for.
    struct Overdamped {
        force: f64,
    }

    /// The modal masses of [`Overdamped`] and its modes' rotation (rad).
    const MODAL_MASS: [f64; 2] = [0.005, 0.05];
    const ROTATION: f64 = 0.6;

    /// The mode shapes of [`Overdamped`]: M = Σ m_i φ_i φ_iᵀ.
    fn modes() -> [[f64; 2]; 2] {
        let (c, s) = (ROTATION.cos(), ROTATION.sin());
        [[c, s], [-s, c]]
    }

    impl SecondOrderSystem for Overdamped {
        fn dim(&self) -> usize {
            2
        }
        fn eval(&mut self, q: &Vect, v: &Vect, m: &mut Mat, g: &mut Vect) {
            // Φ diag(0.005, 0.05) Φᵀ with Φ a rotation by 0.6 rad.
            let (c, s) = (ROTATION.cos(), ROTATION.sin());
            let [m1, m2] = MODAL_MASS;
            m[0][0] = m1 * c * c + m2 * s * s;
            m[0][1] = (m1 - m2) * c * s;
            m[1][0] = m[0][1];
            m[1][1] = m1 * s * s + m2 * c * c;
            for i in 0..2 {
                g[i] = [self.force, -0.5 * self.force][i] - 100.0 * v[i] - 1550.0 * q[i];
            }
        }
        fn damping(&self, out: &mut Vect) {
            out[..2].fill(100.0);
        }
        fn stiffness(&self, _q: &Vect, out: &mut Vect) {
            out[..2].fill(1550.0);
        }
    }

    /// The exact motion of [`Overdamped`] from rest at time t, mode by mode:
    /// m η̈ + d η̇ + k η = p gives η = p/k (1 + (r_s e^{r_f t} − r_f e^{r_s t})
    /// / (r_f − r_s)) with the roots r_f < r_s < 0 (r_s from the product of
    /// the roots, free of cancellation).
    fn overdamped_exact(force: f64, t: f64) -> Vect {
        let (d, k) = (100.0, 1550.0);
        let f = [force, -0.5 * force];
        let mut q = [0.0; MAX_DOF];
        for (phi, m) in modes().iter().zip(MODAL_MASS) {
            let p = phi[0] * f[0] + phi[1] * f[1];
            let root = (d * d - 4.0 * m * k).sqrt();
            let r_f = (-d - root) / (2.0 * m);
            let r_s = k / (m * r_f);
            let eta = p / k * (1.0 + (r_s * (r_f * t).exp() - r_f * (r_s * t).exp()) / (r_f - r_s));
            for i in 0..2 {
                q[i] += eta * phi[i];
            }
        }
        q
    }

    /// From rest, a force jump on a linear overdamped system is all linear
    /// response: with the jump announced, the driver follows it to round-off
    /// in a few long steps; the same driver not told of the jump (so without
    /// the lift) needs many more and is still off.
    #[test]
    fn the_lift_makes_a_linear_jump_exact() {
        let force = 20.0;
        let mut df = [0.0; MAX_DOF];
        df[0] = force;
        df[1] = -0.5 * force;
        let run = |jump: Option<&Vect>| {
            let mut sys = Overdamped { force };
            let (mut q, mut v) = ([0.0; MAX_DOF], [0.0; MAX_DOF]);
            let mut int = Integrator::new(1e-3, 0.03);
            int.advance(&mut sys, &mut q, &mut v, 0.02, jump).unwrap();
            (q, int.stats)
        };
        let exact = overdamped_exact(force, 0.02);
        let (lifted, lifted_stats) = run(Some(&df));
        let (unlifted, unlifted_stats) = run(None);
        let off = |q: Vect| (0..2).map(|i| (q[i] - exact[i]).abs()).fold(0.0, f64::max);
        assert!(
            exact[0].abs() > 1e-3,
            "the jump moves the system: {exact:?}"
        );
        assert!(off(lifted) < 1e-11, "lifted: {:e} off", off(lifted));
        assert!(
            off(unlifted) > 100.0 * off(lifted),
            "without the lift {:e}, lifted {:e}",
            off(unlifted),
            off(lifted)
        );
        assert!(
            lifted_stats.accepted <= 4 && unlifted_stats.accepted > 2 * lifted_stats.accepted,
            "steps: lifted {}, without the lift {}",
            lifted_stats.accepted,
            unlifted_stats.accepted
        );
    }

    /// A lightly damped linear swing, M = I, D = 0.5·I, K = [[30, 10], [10,
    /// 30]]: its modes decouple, so the hold lift is its exact free motion.
    /// With `walled`, the stiff part it reports has unequal diagonal, as
    /// with a PMA in a wall, so the driver builds neither lift.
    struct Swing {
        walled: bool,
    }

    /// The swing's forcing, held after the jump from rest.
    const SWING_FORCE: [f64; 2] = [2.0, -1.0];

    impl SecondOrderSystem for Swing {
        fn dim(&self) -> usize {
            2
        }
        fn eval(&mut self, q: &Vect, v: &Vect, m: &mut Mat, g: &mut Vect) {
            m[0][0] = 1.0;
            m[0][1] = 0.0;
            m[1][0] = 0.0;
            m[1][1] = 1.0;
            g[0] = SWING_FORCE[0] - 0.5 * v[0] - 30.0 * q[0] - 10.0 * q[1];
            g[1] = SWING_FORCE[1] - 0.5 * v[1] - 10.0 * q[0] - 30.0 * q[1];
        }
        fn damping(&self, out: &mut Vect) {
            out[..2].fill(0.5);
        }
        fn stiffness(&self, _q: &Vect, out: &mut Vect) {
            out[0] = 30.0;
            out[1] = if self.walled { 31.0 } else { 30.0 };
        }
    }

    /// The swing's exact motion over t from (q0, v0), forcing held: per mode
    /// (1, ±1)/√2 with ω² = 30 ± 10, x = η − η* decays as
    /// e^{−t/4} (x₀ cos ω_d t + (ẋ₀ + x₀/4)/ω_d sin ω_d t).
    fn swing_exact(q0: &Vect, v0: &Vect, t: f64) -> Vect {
        let r = std::f64::consts::FRAC_1_SQRT_2;
        let mut q = [0.0; MAX_DOF];
        for (phi, w2) in [([r, r], 40.0), ([r, -r], 20.0)] {
            let along = |x: &Vect| phi[0] * x[0] + phi[1] * x[1];
            let rest = (phi[0] * SWING_FORCE[0] + phi[1] * SWING_FORCE[1]) / w2;
            let (x0, v) = (along(q0) - rest, along(v0));
            let wd = (w2 - 1.0f64 / 16.0).sqrt();
            let x = (-t / 4.0).exp() * (x0 * (wd * t).cos() + (v + x0 / 4.0) / wd * (wd * t).sin());
            for i in 0..2 {
                q[i] += (rest + x) * phi[i];
            }
        }
        q
    }

    /// After [`HOLD_START`] the steps follow the swing's exact free motion:
    /// the difference they integrate is round-off, so they run at the hold's
    /// step cap and add no error of their own; without the lift the same
    /// hold takes the ordinary cap and adds error at every step.
    #[test]
    fn the_hold_lift_follows_a_slow_swing() {
        let mut df = [0.0; MAX_DOF];
        df[..2].copy_from_slice(&SWING_FORCE);
        // States at the ends of 40 intervals of 0.1 s, the first with the jump.
        let run = |walled: bool| {
            let mut sys = Swing { walled };
            let (mut q, mut v) = ([0.0; MAX_DOF], [0.0; MAX_DOF]);
            let mut int = Integrator::new(1e-3, 0.03);
            let mut at = Vec::new();
            for k in 0..40 {
                let jump = (k == 0).then_some(&df);
                int.advance(&mut sys, &mut q, &mut v, 0.1, jump).unwrap();
                at.push((q, v, int.stats, int.hold_stage()));
            }
            at
        };
        let lifted = run(false);
        let unlifted = run(true);
        // 1.0 s is the end of interval 9: the lift starts with interval 10.
        assert_eq!(lifted[9].3, HoldStage::Pending);
        assert!(matches!(lifted[10].3, HoldStage::Active { .. }));
        assert_eq!(unlifted[10].3, HoldStage::Done);
        // The error each run adds over the last 3 s: against the exact motion
        // from its own state at 1 s.
        let added = |r: &[(Vect, Vect, Stats, HoldStage)]| {
            let exact = swing_exact(&r[9].0, &r[9].1, 3.0);
            (0..2)
                .map(|i| (r[39].0[i] - exact[i]).abs())
                .fold(0.0, f64::max)
        };
        let (by_lifted, by_unlifted) = (added(&lifted), added(&unlifted));
        assert!(
            by_lifted < 1e-9 && by_unlifted > 1e-6,
            "error added after 1 s: lifted {by_lifted:e}, without {by_unlifted:e}"
        );
        let steps = |r: &[(Vect, Vect, Stats, HoldStage)]| r[39].2.accepted - r[9].2.accepted;
        // At the hold's cap: 3 s in steps of 0.03 s × HOLD_STEP_FACTOR, and
        // one more where the build's interval ends.
        let at_cap = (3.0 / (0.03 * HOLD_STEP_FACTOR)).round() as u64 + 1;
        assert!(
            steps(&lifted) <= at_cap && steps(&unlifted) >= 100,
            "steps over 3 s: lifted {}, without {}",
            steps(&lifted),
            steps(&unlifted)
        );
    }
}
