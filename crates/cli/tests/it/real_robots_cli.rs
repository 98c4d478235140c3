//! The real robots on the command line: URDF trees with --tip/--base, dynamics without motor
//! data, and the one-line errors of a bad chain selection.

use crate::common;
use common::*;

fn reference() -> serde_json::Value {
    let text = std::fs::read_to_string(fixture("reference/real_robots.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

fn close(what: &str, a: &[f64], b: &[f64]) {
    assert_eq!(a.len(), b.len(), "{what}");
    let scale = b.iter().fold(1.0_f64, |s, x| s.max(x.abs()));
    let err = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(
        err <= 1e-9 * scale,
        "{what}: off by {err:e}\n ours {a:?}\n  ref {b:?}"
    );
}

fn flat(m: &serde_json::Value) -> Vec<f64> {
    m.as_array().unwrap().iter().flat_map(floats).collect()
}

/// `dynamics --states` and `fk` on each URDF (no motor data): H, C·θ̇, g, τ (RNEA, θ̈ given) and
/// the rigid forward dynamics agree with Pinocchio to 1e-9; the actuated θ̈ is left out with a
/// note; the import's note goes to stderr, stdout stays one JSON line.
#[test]
fn urdf_dynamics_and_fk_agree_with_pinocchio() {
    let r = reference();
    let dir = scratch("states");
    for (key, rr) in r["robots"].as_object().unwrap() {
        let urdf = fixture(&format!("robots/{}", rr["urdf"].as_str().unwrap()));
        let tip = rr["tip"].as_str().unwrap();
        let states: Vec<serde_json::Value> = rr["states"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| {
                serde_json::json!({"q": s["q"], "qd": s["qd"], "qdd": s["qdd"], "tau": s["tau_fd"]})
            })
            .collect();
        let file = dir.join(format!("{key}.json"));
        std::fs::write(&file, serde_json::to_string(&states).unwrap()).unwrap();
        let out = ftarm(&[
            "dynamics",
            "--robot",
            &urdf,
            "--tip",
            tip,
            "--states",
            file.to_str().unwrap(),
            "--json",
        ]);
        let got = json_of(&out);
        let err = stderr(&out);
        assert!(
            err.starts_with("note: URDF chain ") && err.contains(&format!("→ {tip}")),
            "{err}"
        );
        for (k, (g, s)) in got
            .as_array()
            .unwrap()
            .iter()
            .zip(rr["states"].as_array().unwrap())
            .enumerate()
        {
            let w = |t: &str| format!("{key} state {k}: {t}");
            close(&w("H"), &flat(&g["H"]), &flat(&s["H"]));
            close(&w("C"), &flat(&g["C"]), &flat(&s["C"]));
            close(&w("Cqd"), &floats(&g["Cqd"]), &floats(&s["Cqd"]));
            close(&w("g"), &floats(&g["g"]), &floats(&s["g"]));
            close(&w("tau"), &floats(&g["tau"]), &floats(&s["tau"]));
            close(
                &w("qdd_rigid"),
                &floats(&g["qdd_rigid"]),
                &floats(&s["qdd_fd"]),
            );
            assert!(
                g.get("qdd").is_none(),
                "{key}: no actuated qdd without actuators"
            );
            assert!(
                g["note"].as_str().unwrap().contains("has no actuator"),
                "{key}"
            );
            // Forward kinematics of the same state.
            let q: Vec<String> = floats(&s["q"]).iter().map(|x| format!("{x:e}")).collect();
            let fk = json_of(&ftarm(&[
                "fk",
                "--robot",
                &urdf,
                "--tip",
                tip,
                "--q",
                &q.join(","),
                "--json",
            ]));
            close(&w("X_0E"), &flat(&fk["pose"]), &flat(&s["X_0E"]));
        }
    }
}

/// The UR5 through its robot file over the URDF (tip tool0 given there) is the same robot.
#[test]
fn robot_file_over_the_urdf_sets_the_tip() {
    let q = "0.1,-0.4,0.7,0.2,-1.1,0.5";
    let a = json_of(&ftarm(&[
        "fk",
        "--robot",
        &fixture("robots/ur5.json"),
        "--q",
        q,
        "--json",
    ]));
    let b = json_of(&ftarm(&[
        "fk",
        "--robot",
        &fixture("robots/ur5_robot.urdf"),
        "--tip",
        "tool0",
        "--q",
        q,
        "--json",
    ]));
    assert_eq!(a["pose"], b["pose"]);
}

#[test]
fn ambiguous_tip_lists_the_candidates() {
    let o = ftarm(&[
        "fk",
        "--robot",
        &fixture("robots/ur5_robot.urdf"),
        "--q",
        "0,0,0,0,0,0",
    ]);
    assert_one_line_error(&o, &["error:", "several tips", "ee_link, tool0", "--tip"]);
}

#[test]
fn tip_that_is_not_a_link_is_one_line() {
    let o = ftarm(&[
        "dynamics",
        "--robot",
        &fixture("robots/panda.urdf"),
        "--tip",
        "panda_hand_tpc",
        "--q",
        "0",
    ]);
    assert_one_line_error(
        &o,
        &[
            "error:",
            "tip 'panda_hand_tpc' is not a link",
            "panda_hand_tcp",
        ],
    );
}

#[test]
fn tip_not_below_the_base_is_one_line() {
    let o = ftarm(&[
        "fk",
        "--robot",
        &fixture("robots/ur5_robot.urdf"),
        "--base",
        "wrist_1_link",
        "--tip",
        "upper_arm_link",
        "--q",
        "0",
    ]);
    assert_one_line_error(
        &o,
        &[
            "error:",
            "'upper_arm_link' is not below the base link 'wrist_1_link'",
        ],
    );
}

#[test]
fn cycle_is_one_line() {
    let dir = scratch("cycle");
    let path = dir.join("loop.urdf");
    // a → b → c, and c → b again: link b has two parents, a closed loop.
    std::fs::write(
        &path,
        r#"<robot name="loop"><link name="a"/><link name="b"/><link name="c"/>
        <joint name="ab" type="revolute"><parent link="a"/><child link="b"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
        <joint name="bc" type="revolute"><parent link="b"/><child link="c"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
        <joint name="cb" type="revolute"><parent link="c"/><child link="b"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
        </robot>"#,
    )
    .unwrap();
    let o = ftarm(&["dynamics", "--robot", path.to_str().unwrap(), "--q", "0,0"]);
    assert_one_line_error(&o, &["error:", "cycle", "'b'"]);
}

/// --tip on a robot file that lists its joints has no tree to choose from.
#[test]
fn tip_on_a_joint_list_robot_file_is_refused() {
    let o = ftarm(&[
        "fk",
        "--robot",
        &fixture("sirts.json"),
        "--tip",
        "tool",
        "--q",
        "0,0,0,0,0",
    ]);
    assert_one_line_error(&o, &["error:", "field 'tip'", "lists its joints"]);
}

/// --v on a robot without actuators names the first joint without one.
#[test]
fn voltages_for_a_robot_without_actuators_name_the_joint() {
    let o = ftarm(&[
        "dynamics",
        "--robot",
        &fixture("robots/ur10.json"),
        "--q",
        "0,0,0,0,0,0",
        "--v",
        "1,1,1,1,1,1",
    ]);
    assert_one_line_error(
        &o,
        &["error:", "joint 1 ('shoulder_pan_joint') has no actuator"],
    );
}
