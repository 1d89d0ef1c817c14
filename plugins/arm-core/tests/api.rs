//! The API contract the plugin wrappers rely on: validation messages, input
//! checks, state round trip, reset, divergence as an error.

// Numeric checks read best with explicit indices.
#![allow(clippy::needless_range_loop)]

use physrc_arm::{Arm, ArmError, ArmParams, Model};

#[test]
fn invalid_parameters_name_the_field() {
    let cases: Vec<(ArmParams, &str)> = vec![
        (
            ArmParams {
                sections: 0,
                ..Default::default()
            },
            "sections",
        ),
        (
            ArmParams {
                sections: 9,
                ..Default::default()
            },
            "sections",
        ),
        (
            ArmParams {
                mass: -1.0,
                ..Default::default()
            },
            "mass",
        ),
        (
            ArmParams {
                damping: f64::NAN,
                ..Default::default()
            },
            "damping",
        ),
        (
            ArmParams {
                p_max: 50e3,
                ..Default::default()
            },
            "p_max",
        ),
        (
            ArmParams {
                quad_order: 0,
                ..Default::default()
            },
            "quad_order",
        ),
        (
            ArmParams {
                tolerance: 0.0,
                ..Default::default()
            },
            "tolerance",
        ),
        (
            ArmParams {
                l_min: 0.01,
                ..Default::default()
            },
            "l_min/l_max",
        ),
    ];
    for (p, field) in cases {
        match Arm::new(p, Model::Integral) {
            Err(ArmError::InvalidParam { field: f, reason }) => {
                assert_eq!(f, field);
                assert!(!reason.is_empty());
            }
            other => panic!("expected InvalidParam for {field}, got {:?}", other.err()),
        }
    }
    for n in 1..=4 {
        let arm = Arm::new(
            ArmParams {
                sections: n,
                ..Default::default()
            },
            Model::Integral,
        )
        .unwrap();
        assert_eq!(arm.tips().len(), 3 * n);
    }
}

#[test]
fn bad_inputs_are_errors_and_leave_the_state_alone() {
    let mut arm = Arm::new(ArmParams::default(), Model::Cog).unwrap();
    let before = arm.state_vec();
    assert!(matches!(
        arm.step(&[0.0; 8], 0.01),
        Err(ArmError::InvalidInput(_))
    ));
    assert!(matches!(
        arm.step(&[f64::NAN; 9], 0.01),
        Err(ArmError::InvalidInput(_))
    ));
    assert!(matches!(
        arm.step(&[0.0; 9], 0.0),
        Err(ArmError::InvalidInput(_))
    ));
    assert!(matches!(
        arm.step(&[0.0; 9], f64::INFINITY),
        Err(ArmError::InvalidInput(_))
    ));
    assert!(arm.set_state(&[0.0; 3]).is_err());
    assert_eq!(arm.state_vec(), before);
}

#[test]
fn state_round_trip_continues_bit_identically_and_reset_restores_rest() {
    let mut arm = Arm::new(ArmParams::default(), Model::Integral).unwrap();
    let rest = arm.state_vec();
    let p = [500e3, 150e3, 300e3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    for _ in 0..20 {
        arm.step(&p, 0.0125).unwrap();
    }
    let snap = arm.state_vec();
    assert_eq!(snap.len(), arm.state_len());
    assert!((snap[18] - 0.25).abs() < 1e-12, "time is part of the state");
    let mut a = arm.clone();
    let mut b = Arm::new(ArmParams::default(), Model::Integral).unwrap();
    b.set_state(&snap).unwrap();
    // Same input as before the snapshot first (the held force is in the state),
    // then a new one.
    let p2 = [200e3, 400e3, 100e3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    for k in 0..20 {
        let p2 = if k < 3 { p } else { p2 };
        a.step(&p2, 0.0125).unwrap();
        b.step(&p2, 0.0125).unwrap();
    }
    assert_eq!(a.state_vec(), b.state_vec());
    assert_eq!(a.tips(), b.tips());
    arm.reset();
    assert_eq!(arm.state_vec(), rest);
    // The rest pose is an equilibrium: nothing moves without input.
    arm.step(&[0.0; 9], 1.0).unwrap();
    let moved = arm
        .q()
        .iter()
        .zip(&rest)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(moved < 1e-12, "{moved}");
}

#[test]
fn divergence_is_an_error_not_a_panic() {
    // An absurd tolerance lets the controller take steps far beyond stability.
    let p = ArmParams {
        tolerance: 1e9,
        max_step: 10.0,
        damping: 0.0,
        ..ArmParams::default()
    };
    let mut arm = Arm::new(p, Model::Integral).unwrap();
    let before = arm.state_vec();
    let mut result = Ok(());
    for k in 0..200 {
        let pr = if k % 2 == 0 {
            [700e3, 100e3, 100e3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        } else {
            [100e3, 700e3, 100e3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        };
        result = arm.step(&pr, 5.0);
        if result.is_err() {
            break;
        }
    }
    match result {
        Err(ArmError::Diverged { time, reason }) => {
            assert!(time.is_finite() && !reason.is_empty());
            assert!(
                arm.state_vec().iter().all(|x| x.is_finite()),
                "last good state is kept"
            );
        }
        other => panic!(
            "expected divergence, got {other:?} (state {:?} -> {:?})",
            before,
            arm.state_vec()
        ),
    }
}

/// A snapshot refused for one of its last fields (a negative held force, a
/// negative time since the last input change, a lift flag neither 0 nor 1,
/// a lift origin far outside the PMA range) leaves the arm exactly as it
/// was: everything is validated before anything is committed. (The arm once
/// copied q and q̇ before checking the forces.)
#[test]
fn a_refused_snapshot_changes_nothing() {
    let mut moved = Arm::new(ArmParams::default(), Model::Integral).unwrap();
    let p = [500e3, 150e3, 300e3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    for _ in 0..20 {
        moved.step(&p, 0.0125).unwrap();
    }
    let good = moved.state_vec();
    // [q (9), q̇ (9), t, h, F (9), time since F changed, lift flag, lift q₀ (9),
    // lift ΔF (9), hold stage, hold s₀, hold q₀ (9), hold q̇₀ (9)]
    for (changes, message) in [
        (&[(28, -1.0)][..], "held PMA force"),
        (&[(29, -1.0)], "time since the last input change"),
        (&[(30, 0.5)], "lift flag"),
        (&[(30, 1.0), (31, 1.0)], "lift origin"),
        (&[(49, 3.0)], "hold lift stage"),
        (&[(49, 1.0), (50, 1e3)], "hold lift start"),
        (&[(49, 1.0), (51, 1.0)], "hold lift origin"),
    ] {
        let mut bad = good.clone();
        for &(index, value) in changes {
            bad[index] = value;
        }
        let mut arm = Arm::new(ArmParams::default(), Model::Integral).unwrap();
        let before = arm.state_vec();
        assert_ne!(before[..9], bad[..9], "the bad snapshot has other q");
        let e = arm.set_state(&bad).unwrap_err();
        assert!(e.to_string().contains(message), "{e}");
        assert_eq!(arm.state_vec(), before);
        assert_eq!(
            arm.tips(),
            Arm::new(ArmParams::default(), Model::Integral)
                .unwrap()
                .tips()
        );
    }
}

/// The default method switches from W6S4OS to ROS34PW2 a fixed time after an
/// input change, and until then steps the difference from the linear
/// response to the change, so that time and the response are part of the
/// state: a snapshot taken inside the window continues bit-identically
/// across the switch.
#[test]
fn restore_inside_the_method_window_is_exact() {
    let mut arm = Arm::new(ArmParams::default(), Model::Integral).unwrap();
    let p = [500e3, 150e3, 300e3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    for _ in 0..10 {
        arm.step(&p, 0.0125).unwrap();
    }
    let p2 = [200e3, 400e3, 100e3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    arm.step(&p2, 0.0125).unwrap();
    arm.step(&p2, 0.0125).unwrap();
    let snap = arm.state_vec();
    let since = snap[29];
    assert!(
        since > 0.0 && since < physrc_arm::integrator::HYBRID_WINDOW,
        "snapshot inside the window: {since}"
    );
    assert_eq!(snap[30], 1.0, "the linear response is in use");
    let mut b = Arm::new(ArmParams::default(), Model::Integral).unwrap();
    b.set_state(&snap).unwrap();
    // The same snapshot with the window restarted, or without the response:
    // both step differently.
    let mut restarted = snap.clone();
    restarted[29] = 0.0;
    let mut c = Arm::new(ArmParams::default(), Model::Integral).unwrap();
    c.set_state(&restarted).unwrap();
    let mut unlifted = snap.clone();
    unlifted[30..].fill(0.0);
    let mut d = Arm::new(ArmParams::default(), Model::Integral).unwrap();
    d.set_state(&unlifted).unwrap();
    for _ in 0..10 {
        arm.step(&p2, 0.0125).unwrap();
        b.step(&p2, 0.0125).unwrap();
        c.step(&p2, 0.0125).unwrap();
        d.step(&p2, 0.0125).unwrap();
    }
    assert_eq!(arm.state_vec(), b.state_vec());
    assert_eq!(arm.tips(), b.tips());
    assert_ne!(arm.q(), c.q(), "the time since the input change matters");
    assert_ne!(arm.q(), d.q(), "the linear response matters");
}

/// In a long hold the default method follows the slow modes' response
/// about the static pose, built once from the state some time into the
/// hold: where it was built is part of the state, and a snapshot taken
/// while it is followed continues bit-identically.
#[test]
fn restore_while_the_hold_lift_is_followed_is_exact() {
    let mut arm = Arm::new(ArmParams::default(), Model::Integral).unwrap();
    let p = [500e3, 150e3, 300e3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    for _ in 0..12 {
        arm.step(&p, 0.1).unwrap();
    }
    let snap = arm.state_vec();
    let (since, stage, start) = (snap[29], snap[49], snap[50]);
    assert!(
        since > physrc_arm::integrator::HOLD_START && stage == 1.0 && start < since,
        "the hold lift is followed: {since} {stage} {start}"
    );
    let mut b = Arm::new(ArmParams::default(), Model::Integral).unwrap();
    b.set_state(&snap).unwrap();
    // The same snapshot with the hold lift to be built afresh (at this
    // state, not where it was built): it steps differently.
    let mut pending = snap.clone();
    pending[49..].fill(0.0);
    let mut c = Arm::new(ArmParams::default(), Model::Integral).unwrap();
    c.set_state(&pending).unwrap();
    let p2 = [200e3, 400e3, 100e3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    for k in 0..15 {
        let p = if k < 10 { p } else { p2 };
        arm.step(&p, 0.1).unwrap();
        b.step(&p, 0.1).unwrap();
        c.step(&p, 0.1).unwrap();
    }
    assert_eq!(arm.state_vec(), b.state_vec());
    assert_eq!(arm.tips(), b.tips());
    assert_ne!(arm.q(), c.q(), "where the hold lift was built matters");
}

/// Kinetic and potential energy with the dynamics evaluated afresh at the
/// arm's state (the springs' and walls' part depends on q alone).
fn fresh_energies(arm: &Arm) -> (f64, f64) {
    let (q, qd) = (arm.q(), arm.qdot());
    let d = arm.dynamics();
    let k = arm.params().stiffness;
    let springs: f64 = q.iter().map(|&l| 0.5 * k * l * l).sum::<f64>() + arm.wall_energy();
    (d.kinetic_energy(q, qd), d.terms(q, qd).v_gravity + springs)
}

#[test]
fn energies_follow_every_change_of_the_state() {
    // The energy outputs read terms kept from the last change of the state
    // (and the next step starts from them): they must never be stale.
    for model in [Model::Integral, Model::Cog] {
        let mut arm = Arm::new(ArmParams::for_model(model), model).unwrap();
        assert_eq!(arm.energies(), fresh_energies(&arm), "{model:?} at rest");
        let mut saved = None;
        for k in 0..12 {
            let p: Vec<f64> = (0..9)
                .map(|i| 1e5 + 4e4 * ((k * 9 + i) % 7) as f64)
                .collect();
            arm.step(&p, 0.05).unwrap();
            assert_eq!(
                arm.energies(),
                fresh_energies(&arm),
                "{model:?} after step {k}"
            );
            if k == 4 {
                saved = Some(arm.state_vec());
            }
        }
        arm.set_state(saved.as_ref().unwrap()).unwrap();
        assert_eq!(
            arm.energies(),
            fresh_energies(&arm),
            "{model:?} after a restore"
        );
        let (q, qd) = (arm.q().to_vec(), vec![0.1; 9]);
        arm.set_q_qdot(&q, &qd).unwrap();
        assert_eq!(
            arm.energies(),
            fresh_energies(&arm),
            "{model:?} after set_q_qdot"
        );
        arm.reset();
        assert_eq!(
            arm.energies(),
            fresh_energies(&arm),
            "{model:?} after reset"
        );
    }
}
