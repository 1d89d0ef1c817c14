//! The arm's snapshot as typed fields, and the one place that knows where
//! each field lies in the flat f64 vector a plugin saves and how its flags
//! and counters are written as numbers. The vector is a compatibility
//! surface (exported FMU states and restored runs carry it), so its layout
//! is written down once, here, and checked against recorded vectors in
//! `tests/snapshot.rs`.
//!
//! For d = 3N joint variables the vector holds 7d + 6 values: q (d), q̇ (d),
//! t, the integrator's next step size, the forces held over the last step
//! (d), the time since they last changed, the lift flag, the lift's q₀ (d)
//! and ΔF (d), the hold stage, the hold lift's s₀, q₀ (d) and q̇₀ (d). What a
//! flag leaves without meaning (an absent lift's origin, a pending or done
//! hold's origin) is written as zeros and ignored when read.

use std::ops::Range;

use crate::error::ArmError;
use crate::integrator::{HoldStage, Stats};
use crate::linalg::Vect;
use crate::params::MAX_DOF;

/// The lift flag: whether the steps follow the linear response to the last
/// input jump.
const LIFT_NONE: f64 = 0.0;
const LIFT_ACTIVE: f64 = 1.0;
/// The hold stage, in the order a hold goes through them.
const HOLD_PENDING: f64 = 0.0;
const HOLD_ACTIVE: f64 = 1.0;
const HOLD_DONE: f64 = 2.0;

/// Where the linear response to the last input jump was built: all that is
/// needed to rebuild it bit for bit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LiftOrigin {
    /// q at the jump.
    pub q0: Vect,
    /// The force change of the jump.
    pub df: Vect,
}

/// Everything that continues a run bit-identically (elements of the arrays
/// beyond `dof` are zero).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Snapshot {
    /// Joint variables d = 3N: the length of every array below.
    pub dof: usize,
    pub q: Vect,
    pub qdot: Vect,
    /// Simulated time (s).
    pub time: f64,
    /// The step size the integrator tries next (s).
    pub next_step: f64,
    /// The PMA forces held over the last step: the next step restarts small
    /// only if its forces differ.
    pub force: Vect,
    /// Time since the forces last changed (s): it selects the integrator's
    /// method.
    pub since_jump: f64,
    pub lift: Option<LiftOrigin>,
    pub hold: HoldStage,
}

/// The positions of a snapshot's fields in the vector for `d` joint
/// variables.
struct Positions {
    d: usize,
}

impl Positions {
    fn block(&self, k: usize, extra: usize) -> Range<usize> {
        k * self.d + extra..(k + 1) * self.d + extra
    }
    fn q(&self) -> Range<usize> {
        self.block(0, 0)
    }
    fn qdot(&self) -> Range<usize> {
        self.block(1, 0)
    }
    fn time(&self) -> usize {
        2 * self.d
    }
    fn next_step(&self) -> usize {
        2 * self.d + 1
    }
    fn force(&self) -> Range<usize> {
        self.block(2, 2)
    }
    fn since_jump(&self) -> usize {
        3 * self.d + 2
    }
    fn lift_flag(&self) -> usize {
        3 * self.d + 3
    }
    fn lift_q0(&self) -> Range<usize> {
        self.block(3, 4)
    }
    fn lift_df(&self) -> Range<usize> {
        self.block(4, 4)
    }
    fn hold_stage(&self) -> usize {
        5 * self.d + 4
    }
    fn hold_s0(&self) -> usize {
        5 * self.d + 5
    }
    fn hold_q0(&self) -> Range<usize> {
        self.block(5, 6)
    }
    fn hold_v0(&self) -> Range<usize> {
        self.block(6, 6)
    }
    fn len(&self) -> usize {
        7 * self.d + 6
    }
}

/// The first `values.len()` elements of a zeroed array.
fn array(values: &[f64]) -> Vect {
    let mut a = [0.0; MAX_DOF];
    a[..values.len()].copy_from_slice(values);
    a
}

impl Snapshot {
    /// Length of the vector for `dof` joint variables.
    pub fn len(dof: usize) -> usize {
        Positions { d: dof }.len()
    }

    /// Writes the snapshot into `out` (length [`Self::len`]).
    pub fn encode(&self, out: &mut [f64]) -> Result<(), ArmError> {
        let d = self.dof;
        let at = Positions { d };
        if out.len() != at.len() {
            return Err(ArmError::InvalidInput(format!(
                "state buffer needs {} values, got {}",
                at.len(),
                out.len()
            )));
        }
        out.fill(0.0);
        out[at.q()].copy_from_slice(&self.q[..d]);
        out[at.qdot()].copy_from_slice(&self.qdot[..d]);
        out[at.time()] = self.time;
        out[at.next_step()] = self.next_step;
        out[at.force()].copy_from_slice(&self.force[..d]);
        out[at.since_jump()] = self.since_jump;
        match &self.lift {
            None => out[at.lift_flag()] = LIFT_NONE,
            Some(lift) => {
                out[at.lift_flag()] = LIFT_ACTIVE;
                out[at.lift_q0()].copy_from_slice(&lift.q0[..d]);
                out[at.lift_df()].copy_from_slice(&lift.df[..d]);
            }
        }
        match &self.hold {
            HoldStage::Pending => out[at.hold_stage()] = HOLD_PENDING,
            HoldStage::Active { s0, q0, v0 } => {
                out[at.hold_stage()] = HOLD_ACTIVE;
                out[at.hold_s0()] = *s0;
                out[at.hold_q0()].copy_from_slice(&q0[..d]);
                out[at.hold_v0()].copy_from_slice(&v0[..d]);
            }
            HoldStage::Done => out[at.hold_stage()] = HOLD_DONE,
        }
        Ok(())
    }

    /// The snapshot as a new vector.
    pub fn to_values(&self) -> Vec<f64> {
        let mut v = vec![0.0; Self::len(self.dof)];
        self.encode(&mut v)
            .expect("the vector has the snapshot's length");
        v
    }

    /// Reads a vector written by [`Self::encode`] for `dof` joint variables.
    /// Refuses, naming the value and the reason, what no arm writes: a wrong
    /// length, a non-finite value, a flag outside its codes, a step size,
    /// force or time out of its range. The PMA ranges depend on the arm's
    /// parameters, so [`crate::Arm::set_state`] checks those.
    pub fn decode(dof: usize, s: &[f64]) -> Result<Snapshot, ArmError> {
        let at = Positions { d: dof };
        let invalid = |msg: String| Err(ArmError::InvalidInput(msg));
        if s.len() != at.len() {
            return invalid(format!("state needs {} values, got {}", at.len(), s.len()));
        }
        if let Some(i) = s.iter().position(|x| !x.is_finite()) {
            return invalid(format!("state value {i} is not finite ({})", s[i]));
        }
        let next_step = s[at.next_step()];
        if next_step <= 0.0 {
            return invalid(format!("next step size must be > 0, got {next_step}"));
        }
        let force = &s[at.force()];
        if let Some(i) = force.iter().position(|&f| f < 0.0) {
            return invalid(format!("held PMA force {i} must be >= 0, got {}", force[i]));
        }
        let since_jump = s[at.since_jump()];
        if since_jump < 0.0 {
            return invalid(format!(
                "time since the last input change must be >= 0, got {since_jump}"
            ));
        }
        let flag = s[at.lift_flag()];
        let lift = if flag == LIFT_NONE {
            None
        } else if flag == LIFT_ACTIVE {
            Some(LiftOrigin {
                q0: array(&s[at.lift_q0()]),
                df: array(&s[at.lift_df()]),
            })
        } else {
            return invalid(format!(
                "lift flag (state value {}) must be 0 or 1, got {flag}",
                at.lift_flag()
            ));
        };
        let stage = s[at.hold_stage()];
        let hold = if stage == HOLD_PENDING {
            HoldStage::Pending
        } else if stage == HOLD_DONE {
            HoldStage::Done
        } else if stage == HOLD_ACTIVE {
            let s0 = s[at.hold_s0()];
            // The hold lift is built during the hold, so after its jump.
            if !(0.0..=since_jump).contains(&s0) {
                return invalid(format!(
                    "hold lift start (state value {}) must lie in [0, {since_jump}] (the time \
                     since the last input change), got {s0}",
                    at.hold_s0()
                ));
            }
            HoldStage::Active {
                s0,
                q0: array(&s[at.hold_q0()]),
                v0: array(&s[at.hold_v0()]),
            }
        } else {
            return invalid(format!(
                "hold lift stage (state value {}) must be 0, 1 or 2, got {stage}",
                at.hold_stage()
            ));
        };
        Ok(Snapshot {
            dof,
            q: array(&s[at.q()]),
            qdot: array(&s[at.qdot()]),
            time: s[at.time()],
            next_step,
            force: array(force),
            since_jump,
            lift,
            hold,
        })
    }
}

/// The step counters a plugin saves after the snapshot (they are not part
/// of the arm's state, but its diagnostic outputs should survive a
/// restore): `steps`, then `rhs_evals`, each a whole number in an f64
/// (exact up to 2⁵³).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Counters {
    /// Accepted internal steps.
    pub steps: u64,
    /// Evaluations of M, C q̇ and G.
    pub rhs_evals: u64,
}

impl Counters {
    /// Values the counters take in the vector.
    pub const LEN: usize = 2;

    /// The counters kept of the integrator's statistics.
    pub fn of(stats: Stats) -> Counters {
        Counters {
            steps: stats.accepted,
            rhs_evals: stats.evals,
        }
    }

    /// The statistics restored from the counters (the others start at 0).
    pub fn stats(&self) -> Stats {
        Stats {
            accepted: self.steps,
            evals: self.rhs_evals,
            ..Stats::default()
        }
    }

    pub fn encode(&self) -> [f64; Self::LEN] {
        [self.steps as f64, self.rhs_evals as f64]
    }

    /// Reads the counters from `values` (length [`Self::LEN`]), which start
    /// at element `first` of the whole state (for the error messages).
    pub fn decode(values: &[f64], first: usize) -> Result<Counters, String> {
        if values.len() != Self::LEN {
            return Err(format!(
                "the step counters need {} values, got {}",
                Self::LEN,
                values.len()
            ));
        }
        let count = |i: usize, name: &str| {
            let v = values[i];
            if v.is_finite() && v >= 0.0 && v.fract() == 0.0 {
                Ok(v as u64)
            } else {
                Err(format!(
                    "state value {}: counter '{name}' must be a whole number >= 0, got {v}",
                    first + i
                ))
            }
        };
        Ok(Counters {
            steps: count(0, "steps")?,
            rhs_evals: count(1, "rhs_evals")?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A one-section snapshot (d = 3) with its flags at `lift` and `hold` and
    /// every other value distinct, so a misplaced field shows.
    fn values(lift: f64, hold: f64) -> Vec<f64> {
        let mut v: Vec<f64> = (0..Snapshot::len(3)).map(|i| 0.01 * i as f64).collect();
        v[11] = 0.5; // since the jump: the hold's s₀ = 0.25 lies before it
        v[12] = lift;
        v[19] = hold;
        v[20] = 0.25;
        v
    }

    #[test]
    fn flags_decode_to_their_meaning_and_back() {
        let v = values(1.0, 1.0);
        let s = Snapshot::decode(3, &v).unwrap();
        assert_eq!((s.time, s.next_step, s.since_jump), (v[6], v[7], 0.5));
        assert_eq!(
            (&s.q[..3], &s.qdot[..3], &s.force[..3]),
            (&v[0..3], &v[3..6], &v[8..11])
        );
        let lift = s.lift.expect("flag 1 is an active lift");
        assert_eq!((&lift.q0[..3], &lift.df[..3]), (&v[13..16], &v[16..19]));
        match s.hold {
            HoldStage::Active { s0, q0, v0 } => {
                assert_eq!((s0, &q0[..3], &v0[..3]), (0.25, &v[21..24], &v[24..27]));
            }
            other => panic!("stage 1 is an active hold lift, got {other:?}"),
        }
        assert_eq!(s.to_values(), v);
        let s = Snapshot::decode(3, &values(0.0, 2.0)).unwrap();
        assert_eq!((s.lift, s.hold), (None, HoldStage::Done));
        let s = Snapshot::decode(3, &values(0.0, 0.0)).unwrap();
        assert_eq!(s.hold, HoldStage::Pending);
        // What the flags leave without meaning is written as zeros.
        let written = s.to_values();
        assert!(written[13..19]
            .iter()
            .chain(&written[20..])
            .all(|&x| x == 0.0));
    }

    #[test]
    fn a_flag_outside_its_codes_is_refused_not_taken_as_set() {
        for lift in [0.5, 2.0, -1.0, 1.0 + f64::EPSILON] {
            let e = Snapshot::decode(3, &values(lift, 0.0)).unwrap_err();
            assert!(
                e.to_string().contains(&format!(
                    "lift flag (state value 12) must be 0 or 1, got {lift}"
                )),
                "{e}"
            );
        }
        for hold in [0.5, 3.0, -1.0] {
            let e = Snapshot::decode(3, &values(0.0, hold)).unwrap_err();
            assert!(
                e.to_string().contains(&format!(
                    "hold lift stage (state value 19) must be 0, 1 or 2, got {hold}"
                )),
                "{e}"
            );
        }
        let mut late = values(0.0, 1.0);
        late[20] = 0.75;
        let e = Snapshot::decode(3, &late).unwrap_err();
        assert!(
            e.to_string().contains("hold lift start (state value 20)"),
            "{e}"
        );
    }

    #[test]
    fn counters_are_whole_numbers_and_round_trip() {
        let c = Counters {
            steps: 173,
            rhs_evals: 786,
        };
        assert_eq!(c.encode(), [173.0, 786.0]);
        assert_eq!(Counters::decode(&c.encode(), 27), Ok(c));
        let e = Counters::decode(&[1.5, 2.0], 27).unwrap_err();
        assert!(e.contains("state value 27: counter 'steps'"), "{e}");
        let e = Counters::decode(&[1.0, -2.0], 27).unwrap_err();
        assert!(e.contains("state value 28: counter 'rhs_evals'"), "{e}");
        assert!(Counters::decode(&[1.0], 27).is_err());
    }
}
