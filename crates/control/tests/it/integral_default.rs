//! The default integral action ([`IntegralChoice::Auto`]): on where the controller poles are
//! derived (real arms without their own servo tuning), off where the options or the robot file
//! give them (the paper arm), and what it buys: a real arm at rest within a few hundredths of a
//! degree of its operating point, where plain state feedback leaves it in the Coulomb dead band.

use ftarm_control::{
    Arm, DesignOptions, IntegralChoice, IntegralOptions, IntegralSource, Method, PoleSource,
    ScenarioOptions, Target, design, operating_point, operating_point_scenario,
};
use nalgebra::Complex;

fn fixture(rel: &str) -> String {
    format!("{}/../../fixtures/{rel}", env!("CARGO_MANIFEST_DIR"))
}

fn paper_arm() -> Arm {
    Arm::from_file(fixture("sirts.json")).unwrap()
}

fn panda() -> Arm {
    Arm::from_file(fixture("robots/panda_assumed_motors.json")).unwrap()
}

/// The Panda's operating point of fixtures/scenarios/accommodation-panda.json [rad].
fn panda_q_e() -> Vec<f64> {
    [20.0, -30.0, 15.0, -120.0, 10.0, 100.0, 40.0]
        .map(f64::to_radians)
        .to_vec()
}

#[test]
fn the_paper_arm_keeps_plain_state_feedback_by_default() {
    let arm = paper_arm();
    let op = operating_point::from_joints(&arm, &ftarm_paper::q_e()).unwrap();
    let auto = design(&arm, &op, &DesignOptions::default()).unwrap();
    let off = design(
        &arm,
        &op,
        &DesignOptions {
            integral: IntegralChoice::Off,
            ..DesignOptions::default()
        },
    )
    .unwrap();
    assert_eq!(auto.controller_pole_source, Some(PoleSource::Robot));
    assert_eq!(auto.integral, None);
    assert_eq!(auto.integral_source, None);
    assert_eq!(auto.k_i(), None);
    // The same design, bit for bit: every 5R number stays.
    assert_eq!(auto, off);
    assert_eq!(auto.controller.requested, ftarm_paper::controller_poles());
}

#[test]
fn the_choice_follows_where_the_poles_come_from() {
    let arm = panda();
    let op = operating_point::from_joints(&arm, &panda_q_e()).unwrap();
    let n = arm.dof();
    let run = |o: DesignOptions| design(&arm, &op, &o).unwrap();
    // Derived poles: integral action by default.
    let d = run(DesignOptions::default());
    assert_eq!(d.controller_pole_source, Some(PoleSource::Derived));
    assert_eq!(d.integral_source, Some(IntegralSource::Default));
    assert_eq!(d.k_i().unwrap().shape(), (n, n));
    // Poles given by the options: plain state feedback unless asked.
    let given: Vec<Complex<f64>> = (0..n)
        .flat_map(|_| [Complex::new(-8.0, 0.0), Complex::new(-10.0, 0.0)])
        .collect();
    let d = run(DesignOptions {
        controller_poles: given.clone(),
        ..DesignOptions::default()
    });
    assert_eq!(d.integral_source, None);
    let d = run(DesignOptions {
        controller_poles: given,
        integral: IntegralChoice::On(IntegralOptions::default()),
        ..DesignOptions::default()
    });
    assert_eq!(d.integral_source, Some(IntegralSource::Given));
    // Switched off on derived poles.
    let d = run(DesignOptions {
        integral: IntegralChoice::Off,
        ..DesignOptions::default()
    });
    assert_eq!((d.integral_source, d.k_i()), (None, None));
    // LQR places no poles of ours: no default integral action.
    let d = run(DesignOptions {
        method: Method::Lqr,
        lqr: Some(ftarm_control::LqrWeights::diagonal(&vec![1.0; 2 * n], &vec![1.0; n]).unwrap()),
        ..DesignOptions::default()
    });
    assert_eq!((d.controller_pole_source, d.integral_source), (None, None));
}

#[test]
fn the_default_band_covers_the_dead_band_it_removes() {
    // Conditional integration only acts inside the band: it must reach as far out as static
    // friction can hold the arm under the PD part of the loop.
    let arm = panda();
    let op = operating_point::from_joints(&arm, &panda_q_e()).unwrap();
    let d = design(&arm, &op, &DesignOptions::default()).unwrap();
    let dead = d
        .coulomb_dead_band(arm.model().coulomb_joint().as_slice())
        .unwrap();
    let band = d.integral.as_ref().unwrap().band;
    let widest = dead.iter().copied().fold(0.0, f64::max);
    assert!(widest > IntegralOptions::default().band, "{dead:?}");
    assert!(band >= widest && band <= 1.2 * widest, "{band} vs {dead:?}");
}

/// A real arm with the default design settles within 0.05° of its operating point, with the
/// joint limits respected; with plain state feedback the same arm stays out by more.
#[test]
fn a_real_arm_settles_at_its_operating_point() {
    let arm = panda();
    let q_e = panda_q_e();
    let limits: Vec<_> = arm
        .robot()
        .chain()
        .joints()
        .iter()
        .map(|j| j.limits)
        .collect();
    let run = |integral: IntegralChoice| {
        let mut opts = ScenarioOptions::new(
            [0.0, -45.0, 0.0, -135.0, 0.0, 90.0, 45.0]
                .map(f64::to_radians)
                .to_vec(),
            Target::Joints(q_e.clone()),
        );
        opts.duration = 3.0;
        opts.design.integral = integral;
        operating_point_scenario(&arm, &opts).unwrap()
    };
    let with = run(IntegralChoice::Auto);
    assert_eq!(with.design.integral_source, Some(IntegralSource::Default));
    for q in &with.series.q {
        for (j, (v, l)) in q.iter().zip(&limits).enumerate() {
            assert!(*v >= l.min && *v <= l.max, "joint {} at {v} rad", j + 1);
        }
    }
    let last = with.series.q.last().unwrap();
    let worst = last
        .iter()
        .zip(&q_e)
        .map(|(q, e)| (q - e).abs().to_degrees())
        .fold(0.0, f64::max);
    assert!(worst < 0.05, "{worst}° from the operating point");
    let without = run(IntegralChoice::Off);
    let last = without.series.q.last().unwrap();
    let worst_plain = last
        .iter()
        .zip(&q_e)
        .map(|(q, e)| (q - e).abs().to_degrees())
        .fold(0.0, f64::max);
    assert!(worst_plain > 0.2, "plain state feedback: {worst_plain}°");
}
