//! The snapshot's value layout is a compatibility surface (exported FMU
//! states and restored runs carry it): the vectors below were written by
//! `Arm::state_vec` before the layout became the typed `Snapshot`, for arms
//! stepped as `stepped` steps them, and the arm of today must write them bit
//! for bit and read them back to the same state.

use physrc_arm::integrator::HoldStage;
use physrc_arm::snapshot::Snapshot;
use physrc_arm::{Arm, ArmParams, Model};

/// One section, 10 steps of 12.5 ms at one pressure and 2 at another: the
/// lift of the second jump is active, the hold pending.
const LIFT_ACTIVE: [f64; 27] = [
    0.036022712232960996,
    0.013984397554110722,
    0.016269938591391468,
    -0.3910891463950802,
    0.4297004381966061,
    -0.23335654850383333,
    0.15,
    0.009249017760490018,
    20.106192982974676,
    60.318578948924035,
    0.0,
    0.025,
    1.0,
    0.04433667004204445,
    0.00591157369759896,
    0.02237947213093274,
    -60.31857894892403,
    50.2654824574367,
    -40.21238596594935,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
];

/// The same arm 120 steps later: no lift, the hold done.
const HOLD_DONE: [f64; 27] = [
    0.013241833185860639,
    0.03819576521478034,
    0.0007648671713412466,
    -6.578013490353207e-12,
    -5.1104535419274046e-12,
    -6.250866703208068e-12,
    1.6499999999999961,
    0.05,
    20.106192982974676,
    60.318578948924035,
    0.0,
    1.5249999999999968,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    2.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
];

/// Two sections, 82 steps of 12.5 ms at one pressure: the hold lift is
/// active.
const HOLD_ACTIVE: [f64; 48] = [
    0.04607198646253712,
    0.012297684939195596,
    0.026772385592050918,
    -7.581598880588734e-5,
    0.0009016469587472506,
    -0.0008089131994739455,
    -0.005760430667319074,
    0.005516538404487241,
    0.0006835516593820247,
    -9.709944964062152e-5,
    0.0010811676977609168,
    -0.0009807998107664753,
    1.0249999999999984,
    0.03945408878577897,
    80.4247719318987,
    10.053096491487338,
    40.21238596594935,
    0.0,
    0.0,
    0.0,
    1.0249999999999975,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    1.0,
    1.0124999999999975,
    0.04614270450798716,
    0.012230079070116114,
    0.02676406140063228,
    -7.457854688631303e-5,
    0.0008884997189226657,
    -0.0007968872462430469,
    -0.005535020847048866,
    0.005281260255264058,
    0.0006457112114156421,
    -0.00010076063937723915,
    0.0010181497346119005,
    -0.0009399434198690696,
];

fn arm(sections: usize) -> Arm {
    let params = ArmParams {
        sections,
        ..ArmParams::default()
    };
    Arm::new(params, Model::Integral).unwrap()
}

/// Steps `arm` at 12.5 ms: `first` steps at the first pressure, then
/// `second` at another, on section 1 only.
fn stepped(arm: &mut Arm, first: usize, second: usize) {
    let mut p = vec![0.0; arm.dof()];
    p[..3].copy_from_slice(&[500e3, 150e3, 300e3]);
    for _ in 0..first {
        arm.step(&p, 0.0125).unwrap();
    }
    p[..3].copy_from_slice(&[200e3, 400e3, 100e3]);
    for _ in 0..second {
        arm.step(&p, 0.0125).unwrap();
    }
}

/// The recorded vector is what the arm writes, decodes to the arm's own
/// snapshot, encodes back to itself, and restores an arm that then writes
/// it again and steps on exactly as the original.
fn check(arm: &mut Arm, recorded: &[f64]) {
    assert_eq!(arm.state_vec(), recorded);
    let decoded = Snapshot::decode(arm.dof(), recorded).unwrap();
    assert_eq!(decoded, arm.snapshot());
    assert_eq!(decoded.to_values(), recorded);
    let mut restored = self::arm(arm.params().sections);
    restored.set_state(recorded).unwrap();
    assert_eq!(restored.snapshot(), decoded);
    let p = vec![250e3; arm.dof()];
    for _ in 0..8 {
        arm.step(&p, 0.0125).unwrap();
        restored.step(&p, 0.0125).unwrap();
    }
    assert_eq!(restored.state_vec(), arm.state_vec());
}

#[test]
fn a_stepped_arm_writes_and_reads_the_recorded_vectors() {
    let mut a = arm(1);
    stepped(&mut a, 10, 2);
    assert!(a.snapshot().lift.is_some());
    assert_eq!(a.snapshot().hold, HoldStage::Pending);
    check(&mut a.clone(), &LIFT_ACTIVE);
    stepped(&mut a, 0, 120);
    assert_eq!(a.snapshot().hold, HoldStage::Done);
    check(&mut a, &HOLD_DONE);
    let mut b = arm(2);
    stepped(&mut b, 82, 0);
    assert!(matches!(b.snapshot().hold, HoldStage::Active { .. }));
    check(&mut b, &HOLD_ACTIVE);
}

/// A flag whose value is no code of the layout is refused with the value's
/// position, whatever the other values say, and leaves the arm alone.
#[test]
fn a_flag_that_is_neither_code_is_refused() {
    let mut a = arm(1);
    let before = a.state_vec();
    for (index, value, message) in [
        (12, 0.999, "lift flag (state value 12) must be 0 or 1"),
        (12, 2.0, "lift flag (state value 12) must be 0 or 1"),
        (
            19,
            1.5,
            "hold lift stage (state value 19) must be 0, 1 or 2",
        ),
        (
            19,
            -2.0,
            "hold lift stage (state value 19) must be 0, 1 or 2",
        ),
    ] {
        let mut bad = LIFT_ACTIVE;
        bad[index] = value;
        let e = a.set_state(&bad).unwrap_err();
        assert!(e.to_string().contains(message), "{e}");
        assert_eq!(a.state_vec(), before);
    }
}
