//! The generated arm tree against closed forms: the duplex of Dugan & Trivedi, and an n-joint
//! arm with a system-wide mode, R(t) = e^(−λs·t)·[pⁿ + n·c·pⁿ⁻¹(1 − p)], p = e^(−λt).

use ftarm_fta::arm::{Arm, ArmMode};

fn mode(id: &str, rate: f64, per_joint: bool, coverage: f64) -> ArmMode {
    ArmMode {
        id: id.into(),
        rate,
        per_joint,
        coverage,
    }
}

fn arm(joints: usize, modes: Vec<ArmMode>) -> Arm {
    Arm {
        name: "test arm".into(),
        joints,
        modes,
    }
}

#[test]
fn duplex_matches_dugan_and_trivedi() {
    let l = 2e-4;
    for c in [0.0, 0.5, 0.9, 0.99, 1.0] {
        let r = arm(2, vec![mode("m", l, true, c)])
            .reliability(&[100.0, 3000.0, 20000.0])
            .unwrap();
        for &(t, without, with) in &r.curve {
            let p = (-l * t).exp();
            let want = p * p + 2.0 * c * p * (1.0 - p);
            assert!(
                (with - want).abs() < 1e-12,
                "c = {c}, t = {t}: {with} vs {want}"
            );
            assert!((without - p * p).abs() < 1e-12);
        }
        let mttf = 1.0 / (2.0 * l) + c / l;
        assert!(
            (r.mttf_with - mttf).abs() < 1e-7 * mttf,
            "{} vs {mttf}",
            r.mttf_with
        );
    }
}

#[test]
fn n_joints_with_a_system_mode_match_the_closed_form() {
    let (ls, l, c) = (3e-6, 1e-5, 0.97);
    for n in [1usize, 3, 5, 7] {
        let r = arm(
            n,
            vec![mode("computer", ls, false, 0.5), mode("motor", l, true, c)],
        )
        .reliability(&[0.0, 1000.0, 8760.0, 50000.0])
        .unwrap();
        let nf = n as f64;
        // A one-joint arm has no joint to spare: any loss is the task's.
        let c_eff = if n == 1 { 0.0 } else { c };
        for &(t, without, with) in &r.curve {
            let p = (-l * t).exp();
            let s = (-ls * t).exp();
            let want = s * (p.powi(n as i32) + nf * c_eff * p.powi(n as i32 - 1) * (1.0 - p));
            assert!(
                (with - want).abs() < 1e-12,
                "n = {n}, t = {t}: {with} vs {want}"
            );
            assert!((without - s * p.powi(n as i32)).abs() < 1e-12);
        }
        let a = 1.0 / (ls + nf * l);
        let b = if n == 1 {
            0.0
        } else {
            1.0 / (ls + (nf - 1.0) * l)
        };
        let mttf = a + nf * c_eff * (b - a);
        assert!(
            (r.mttf_with - mttf).abs() < 1e-7 * mttf,
            "n = {n}: {} vs {mttf}",
            r.mttf_with
        );
        assert!((r.mttf_without - a).abs() < 1e-7 * a);
    }
}

#[test]
fn the_tree_has_one_event_per_mode_and_joint() {
    let a = arm(
        5,
        vec![
            mode("psu", 1e-6, false, 0.0),
            mode("motor-loss", 1e-6, true, 0.9),
            mode("encoder-offset", 2e-6, true, 0.8),
        ],
    );
    let (tree, coverage) = a.fault_tree().unwrap();
    assert_eq!(tree.basic_events.len(), 1 + 2 * 5);
    assert_eq!(coverage.len(), tree.basic_events.len());
    assert!(tree.basic_event("joint3/encoder-offset").is_some());
    assert_eq!(coverage[tree.basic_event("psu").unwrap()], 0.0);
    assert_eq!(
        coverage[tree.basic_event("joint5/motor-loss").unwrap()],
        0.9
    );
    // With perfect coverage the top needs two joints: P(top) is second order in λt.
    let r = a.reliability(&[1.0]).unwrap();
    let (_, without, with) = r.curve[0];
    assert!(1.0 - with < 1.0 - without);
}

#[test]
fn bad_arms_are_refused_naming_the_mode() {
    let e = arm(5, vec![mode("motor", -1.0, true, 0.5)])
        .fault_tree()
        .unwrap_err();
    assert!(e.to_string().contains("motor"), "{e}");
    let e = arm(5, vec![mode("motor", 1e-6, true, 1.5)])
        .fault_tree()
        .unwrap_err();
    assert!(
        e.to_string().contains("motor") && e.to_string().contains("coverage"),
        "{e}"
    );
    assert!(
        arm(0, vec![mode("motor", 1e-6, true, 0.5)])
            .fault_tree()
            .is_err()
    );
    assert!(
        arm(3, vec![mode("psu", 1e-6, false, 0.0)])
            .fault_tree()
            .is_err()
    );
}
