//! `cargo xtask bench`: per-call medians for a robot file, as one JSON object, and the one-line
//! error contract. The figures themselves are timings and are not checked (no timed tests);
//! only that each is a positive finite number of nanoseconds.

mod common;
use common::*;

#[test]
fn bench_reports_every_hot_path_of_an_actuated_arm() {
    let o = xtask(&["bench", "--robot", &fixture("sirts.json"), "--json"]);
    let v = json_of(&o);
    assert_eq!(v["dof"], 5);
    assert_eq!(v["path"], "fixed-5");
    assert_eq!(v["forward_algorithm"], "crba"); // below ftarm_dynamics::ABA_MIN_DOF
    assert!(v["profile"] == "release" || v["profile"] == "debug", "{v}");
    for key in [
        "state_derivative_ns",
        "forward_dynamics_ns",
        "aba_ns",
        "rnea_ns",
        "crba_ns",
        "closed_loop_tick_ns",
        "monitored_tick_ns",
    ] {
        let ns = v[key]
            .as_f64()
            .unwrap_or_else(|| panic!("{key} missing: {v}"));
        assert!(ns.is_finite() && ns > 0.0, "{key} = {ns}");
    }
    assert!(v.get("notes").is_none(), "{v}");
}

#[test]
fn bench_of_a_missing_robot_is_one_line() {
    let o = xtask(&["bench", "--robot", "no/such/robot.json"]);
    assert_one_line_error(&o, &["no/such/robot.json"]);
}

#[test]
fn bench_of_a_urdf_without_motor_data_gives_the_rigid_paths_and_says_why_not_the_rest() {
    let o = xtask(&[
        "bench",
        "--robot",
        &fixture("robots/ur5_robot.urdf"),
        "--tip",
        "tool0",
        "--json",
    ]);
    let v = json_of(&o);
    assert_eq!(v["dof"], 6);
    assert_eq!(v["path"], "fixed-6"); // the Const<6> instance of the generic recursions
    for key in ["forward_dynamics_ns", "aba_ns", "rnea_ns", "crba_ns"] {
        let ns = v[key]
            .as_f64()
            .unwrap_or_else(|| panic!("{key} missing: {v}"));
        assert!(ns.is_finite() && ns > 0.0, "{key} = {ns}");
    }
    assert!(v.get("state_derivative_ns").is_none(), "{v}");
    assert!(v.get("closed_loop_tick_ns").is_none(), "{v}");
    assert!(v.get("monitored_tick_ns").is_none(), "{v}");
    let notes = v["notes"].to_string();
    assert!(notes.contains("actuator"), "{notes}");
}
