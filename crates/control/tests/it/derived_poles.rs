//! Controller poles for any arm: the arm's own setting (the paper arm's robot file) and the
//! rule that derives a pair per joint from the linear model and the voltage budget.

use ftarm_control::{
    Arm, DesignOptions, IntegralChoice, IntegralSource, PoleRule, PoleSource, design, eigenvalues,
    operating_point,
};
use ftarm_kinematics::{Robot, RobotFile};
use nalgebra::Complex;

fn sirts_file() -> RobotFile {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/sirts.json"
    ))
    .unwrap();
    serde_json::from_str(&text).unwrap()
}

/// The paper's arm without its own servo poles: the design must derive them.
fn untuned_arm() -> Arm {
    let mut f = sirts_file();
    for j in &mut f.joints {
        j.servo_poles_rad_s = None;
    }
    Arm::new(Robot::new(f).unwrap()).unwrap()
}

#[test]
fn the_paper_arm_uses_its_own_poles() {
    let arm = Arm::new(Robot::new(sirts_file()).unwrap()).unwrap();
    let op = operating_point::from_joints(&arm, &ftarm_paper::q_e()).unwrap();
    let d = design(&arm, &op, &DesignOptions::default()).unwrap();
    assert_eq!(d.controller_pole_source, Some(PoleSource::Robot));
    assert_eq!(d.controller.requested, ftarm_paper::controller_poles());
}

/// The derived poles keep a design step within the voltage budget, with plain state feedback
/// and with the default integral action (whose proportional gain, from the pole triple, is the
/// one budgeted: module docs of `design`).
#[test]
fn derived_poles_keep_a_design_step_within_the_voltage_budget() {
    for choice in [IntegralChoice::Off, IntegralChoice::Auto] {
        let with_integral = choice == IntegralChoice::Auto;
        let arm = untuned_arm();
        let op = operating_point::from_joints(&arm, &ftarm_paper::q_e()).unwrap();
        let opts = DesignOptions {
            integral: choice,
            ..DesignOptions::default()
        };
        let d = design(&arm, &op, &opts).unwrap();
        assert_eq!(d.controller_pole_source, Some(PoleSource::Derived));
        assert_eq!(
            d.integral_source,
            with_integral.then_some(IntegralSource::Default)
        );
        let n = arm.dof();
        let rule = PoleRule::default();
        let per_joint = if with_integral { 3 } else { 2 };
        let p = &d.controller.requested;
        assert_eq!(p.len(), per_joint * n);
        let w_max = rule.max_pole_period / opts.dt;
        let kp = d.k().columns(0, n).into_owned();
        let mut bound_reached = 0;
        for i in 0..n {
            let (a, b) = (p[per_joint * i], p[per_joint * i + 1]);
            assert!(a.im == 0.0 && b.im == 0.0 && a.re < 0.0);
            assert!((b.re / a.re - rule.ratio).abs() < 1e-12, "pair {a} {b}");
            assert!(-b.re <= w_max * (1.0 + 1e-12) && -a.re >= rule.min_pole * (1.0 - 1e-12));
            // An error of one design step on joint i alone: v = −K_p[:, i]·Δ within every
            // budget.
            let worst = (0..n)
                .map(|k| {
                    let budget = op.v_limit[k] - op.v_e[k].abs();
                    (kp[(k, i)] * rule.design_step).abs() / budget
                })
                .fold(0.0, f64::max);
            assert!(
                worst <= 1.0 + 1e-9,
                "joint {}: {worst} of the budget",
                i + 1
            );
            if -b.re < w_max * (1.0 - 1e-9) && worst > 0.5 {
                bound_reached += 1;
            }
            eprintln!(
                "integral {with_integral}, joint {}: ({:.2}, {:.2}) uses {:.2} of the budget",
                i + 1,
                a.re,
                b.re,
                worst
            );
        }
        // The rule is not needlessly soft: the joints below the cap use a good part of it.
        assert!(bound_reached >= 1);
        // And the linear closed loop (augmented with the integrators where there are) has
        // exactly those poles.
        let (a, b) = if with_integral {
            let mut aa = nalgebra::DMatrix::zeros(3 * n, 3 * n);
            aa.view_mut((0, 0), (2 * n, 2 * n)).copy_from(&d.lin.A);
            aa.view_mut((2 * n, 0), (n, 2 * n)).copy_from(&d.lin.C);
            let mut ba = nalgebra::DMatrix::zeros(3 * n, n);
            ba.view_mut((0, 0), (2 * n, n)).copy_from(&d.lin.B);
            (aa, ba)
        } else {
            (d.lin.A.clone(), d.lin.B.clone())
        };
        let cl = eigenvalues(&(&a - &b * &d.controller.k)).unwrap();
        let mut got: Vec<f64> = cl.iter().map(|z: &Complex<f64>| z.re).collect();
        let mut want: Vec<f64> = p.iter().map(|z| z.re).collect();
        got.sort_by(f64::total_cmp);
        want.sort_by(f64::total_cmp);
        for (g, w) in got.iter().zip(&want) {
            assert!((g - w).abs() < 1e-6 * w.abs(), "{got:?} vs {want:?}");
        }
    }
}

#[test]
fn a_larger_budget_or_a_smaller_step_gives_stiffer_poles() {
    let arm = untuned_arm();
    let op = operating_point::from_joints(&arm, &ftarm_paper::q_e()).unwrap();
    let base = design(&arm, &op, &DesignOptions::default()).unwrap();
    let mut opts = DesignOptions::default();
    opts.pole_rule.design_step *= 2.0;
    let soft = design(&arm, &op, &opts).unwrap();
    for (s, b) in soft
        .controller
        .requested
        .iter()
        .zip(&base.controller.requested)
    {
        assert!(s.re >= b.re - 1e-12, "{s} should not be stiffer than {b}");
    }
    assert!(
        soft.controller
            .requested
            .iter()
            .zip(&base.controller.requested)
            .any(|(s, b)| s.re > b.re + 1e-6)
    );
}

#[test]
fn bad_rules_are_refused_by_name() {
    let arm = untuned_arm();
    let op = operating_point::from_joints(&arm, &ftarm_paper::q_e()).unwrap();
    for (f, v) in [("design_step", 0.0), ("ratio", 0.5), ("min_pole", f64::NAN)] {
        let mut opts = DesignOptions::default();
        match f {
            "design_step" => opts.pole_rule.design_step = v,
            "ratio" => opts.pole_rule.ratio = v,
            _ => opts.pole_rule.min_pole = v,
        }
        let e = design(&arm, &op, &opts).unwrap_err().to_string();
        assert!(e.contains(f), "{e}");
    }
}

#[test]
fn integral_poles_default_to_each_joints_scale() {
    let arm = untuned_arm();
    let op = operating_point::from_joints(&arm, &ftarm_paper::q_e()).unwrap();
    let opts = DesignOptions {
        integral: ftarm_control::IntegralChoice::On(ftarm_control::IntegralOptions::default()),
        ..DesignOptions::default()
    };
    let d = design(&arm, &op, &opts).unwrap();
    let int = d.integral.as_ref().unwrap();
    assert_eq!(int.poles.len(), arm.dof());
    for (i, pi) in int.poles.iter().enumerate() {
        // The canonical integral placement lists each joint's triple (p1, p2, p_i).
        let r = &d.controller.requested;
        let slow = r[3 * i].norm().min(r[3 * i + 1].norm());
        assert!((pi.re + (0.5 * slow).min(3.0)).abs() < 1e-12);
    }
}

/// The real arms with assumed motors (fixtures/robots/*_assumed_motors.json): an operating point
/// from a tool pose by the numeric IK, and a design from derived poles, on 6 and 7 joints.
#[test]
fn real_arms_get_an_operating_point_from_a_pose_and_a_derived_design() {
    for (file, q_ref) in [
        (
            "ur5_assumed_motors.json",
            vec![0.3, -1.2, 1.4, -1.6, -1.5, 0.2],
        ),
        (
            "panda_assumed_motors.json",
            vec![0.2, -0.4, 0.1, -2.0, 0.1, 1.6, 0.7],
        ),
        (
            "xarm7_assumed_motors.json",
            vec![0.1, -0.3, 0.2, 1.0, 0.1, 1.2, 0.3],
        ),
    ] {
        let path = format!(
            "{}/../../fixtures/robots/{file}",
            env!("CARGO_MANIFEST_DIR")
        );
        let arm = Arm::from_file(&path).unwrap();
        let chain = arm.robot().chain();
        let target = chain.forward(&q_ref).unwrap();
        let seed = vec![0.0; arm.dof()];
        let op = operating_point::from_pose(&arm, &target, &seed, &Default::default()).unwrap();
        let reached = chain.forward(op.q_e.as_slice()).unwrap();
        let dp = (reached.translation.vector - target.translation.vector).norm();
        let dr = reached.rotation.angle_to(&target.rotation);
        assert!(dp < 1e-6 && dr < 1e-6, "{file}: {dp} m, {dr} rad");
        assert!(matches!(op.source, operating_point::Source::Pose { .. }));
        let d = design(&arm, &op, &DesignOptions::default()).unwrap();
        assert_eq!(
            d.controller_pole_source,
            Some(PoleSource::Derived),
            "{file}"
        );
        // Outside the integral band the loop is the PD part: stable on its own.
        let cl = eigenvalues(&(&d.lin.A - &d.lin.B * d.k())).unwrap();
        assert!(cl.iter().all(|z| z.re < 0.0), "{file}: unstable {cl:?}");
        // The default design adds integral action on derived poles: each joint's triple is
        // its pair and the integral pole.
        assert_eq!(d.integral_source, Some(IntegralSource::Default), "{file}");
        let triples = &d.controller.requested;
        assert_eq!(triples.len(), 3 * arm.dof());
        // The observer is 4× faster than the controller's pairs, for any arm.
        for (j, o) in d.observer_poles.chunks(2).enumerate() {
            for (k, p) in o.iter().enumerate() {
                assert!((p - triples[3 * j + k] * 4.0).norm() < 1e-9);
            }
        }
    }
}
