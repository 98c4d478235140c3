//! `cargo xtask fk | ik | workspace | urdf`: the built binary on the reference robot, its JSON
//! checked numerically (and FK of the printed IK solutions checked by running `fk` again), and
//! bad input giving one line on stderr with exit code 2.

use crate::common;
use common::*;

#[test]
fn fk_prints_the_operating_point() {
    // robot.md: FK(60°, −4°, 45°, −31°, 0°) → P = (0.30030, 0.52014, 0.79965) m.
    let robot = fixture("sirts.json");
    let v = json_of(&ftarm(&[
        "fk",
        "--robot",
        &robot,
        "--q",
        "60,-4,45,-31,0",
        "--deg",
        "--json",
        "--frames",
    ]));
    let p = floats(&v["position"]);
    for (got, want) in p.iter().zip([0.30030, 0.52014, 0.79965]) {
        assert!((got - want).abs() < 5e-6, "{p:?}");
    }
    // The pose is [R p; 0 0 0 1] with R orthonormal and its last column P.
    let pose: Vec<Vec<f64>> = v["pose"].as_array().unwrap().iter().map(floats).collect();
    assert_eq!(pose.len(), 4);
    for i in 0..3 {
        assert_eq!(pose[i][3], p[i]);
        let row = &pose[i][..3];
        assert!((row.iter().map(|x| x * x).sum::<f64>() - 1.0).abs() < 1e-12);
    }
    assert_eq!(floats(&v["pose"][3]), vec![0.0, 0.0, 0.0, 1.0]);
    assert_eq!(v["frames"].as_array().unwrap().len(), 5);
    assert_eq!(v["unit"], "deg");
    assert_eq!(v["within_limits"], true);
}

#[test]
fn ik_returns_theta_e_and_fk_of_every_solution_is_the_target() {
    let robot = fixture("sirts.json");
    let target = [0.3003, 0.5201, 0.7997];
    let v = json_of(&ftarm(&[
        "ik",
        "--robot",
        &robot,
        "--position",
        "0.3003,0.5201,0.7997",
        "--pitch",
        "10",
        "--yaw",
        "0",
        "--deg",
        "--json",
    ]));
    assert_eq!(v["unit"], "deg");
    let sols = v["solutions"].as_array().unwrap();
    assert_eq!(sols.len(), 4);
    // The printed position is rounded to 0.1 mm, so θe comes back to within ~0.01°.
    let paper = &sols[v["paper_choice"].as_u64().unwrap() as usize];
    let q = floats(&paper["q"]);
    for (got, want) in q.iter().zip([60.0, -4.0, 45.0, -31.0, 0.0]) {
        assert!((got - want).abs() < 0.02, "{q:?}");
    }
    assert_eq!(paper["within_limits"], true);
    for s in sols {
        // FK of each printed solution (run through `fk`) is the target position.
        let q: Vec<String> = floats(&s["q"]).iter().map(|x| x.to_string()).collect();
        let fk = json_of(&ftarm(&[
            "fk",
            "--robot",
            &robot,
            "--q",
            &q.join(","),
            "--deg",
            "--json",
        ]));
        let p = floats(&fk["position"]);
        for (got, want) in p.iter().zip(target) {
            assert!((got - want).abs() < 1e-9, "{p:?} for {q:?}");
        }
        assert_eq!(fk["within_limits"], s["within_limits"]);
    }
}

#[test]
fn ik_paper_choice_only_and_from_urdf() {
    let v = json_of(&ftarm(&[
        "ik",
        "--robot",
        &fixture("sirts.urdf"),
        "--position",
        "0.3003,0.5201,0.7997",
        "--pitch",
        "10",
        "--deg",
        "--json",
        "--paper",
    ]));
    let sols = v["solutions"].as_array().unwrap();
    assert_eq!(sols.len(), 1);
    assert!((floats(&sols[0]["q"])[2] - 45.0).abs() < 0.02);
}

/// `ik --lock`: the paper's §5.1 case (joint 3 locked at 0°, target = the operating point)
/// under each priority. FK of the printed angles (by `fk`, an independent path) must give the
/// printed position, the lock must hold, limits must not be violated, and `pose` — which the
/// locked arm cannot reach exactly — must be a one-line error, not a result.
#[test]
fn ik_with_a_locked_joint_under_each_priority() {
    let robot = fixture("sirts.json");
    let target = "0.3003,0.52014,0.79965";
    let run = |priority: &str| {
        ftarm(&[
            "ik",
            "--robot",
            &robot,
            "--position",
            target,
            "--pitch",
            "10",
            "--yaw",
            "0",
            "--deg",
            "--lock",
            "3=0",
            "--priority",
            priority,
            "--json",
        ])
    };
    let limits = [
        (0.0, 180.0),
        (-15.0, 80.0),
        (-105.0, 105.0),
        (-35.0, 195.0),
        (-360.0, 360.0),
    ];
    // Position first cannot meet the position either: joint 4 stops on its −35° limit, 5 mm
    // short, and the answer must say so ("none" met) rather than claim the position.
    for (priority, met) in [("orientation", "orientation"), ("position", "none")] {
        let v = json_of(&run(priority));
        assert_eq!(v["met"], met, "{v}");
        assert_eq!(v["lock"]["joint"], 3);
        let q = floats(&v["q"]);
        assert_eq!(q[2], 0.0, "the locked joint stays at its angle");
        for (j, (lo, hi)) in limits.iter().enumerate() {
            assert!(
                q[j] >= lo - 1e-9 && q[j] <= hi + 1e-9,
                "joint {} at {}",
                j + 1,
                q[j]
            );
        }
        let qs: Vec<String> = q.iter().map(|x| format!("{x}")).collect();
        let fk = json_of(&ftarm(&[
            "fk",
            "--robot",
            &robot,
            "--q",
            &qs.join(","),
            "--deg",
            "--json",
        ]));
        let p = floats(&fk["position"]);
        let printed = floats(&v["position"]);
        let goal = [0.3003, 0.52014, 0.79965];
        let err = (0..3).map(|i| (p[i] - goal[i]).powi(2)).sum::<f64>().sqrt();
        assert!(
            (err - v["position_error"].as_f64().unwrap()).abs() < 1e-6,
            "{err} vs {v}"
        );
        for i in 0..3 {
            assert!((p[i] - printed[i]).abs() < 1e-9);
        }
        match priority {
            // §5.1: (60, 18, 0, −8, 0)° with the pitch and yaw held, the position ~5 cm off.
            "orientation" => {
                assert!(
                    (q[1] - 18.4).abs() < 0.2 && (q[3] + 8.4).abs() < 0.2,
                    "{q:?}"
                );
                assert!(v["orientation_error"].as_f64().unwrap() < 1e-6);
                assert!(err > 0.04 && err < 0.06, "{err}");
            }
            // Position first: joint 4 ends on its −35° limit, which must be reported.
            _ => {
                let active = v["active_limits"].as_array().unwrap();
                assert!(active.iter().any(|a| a["joint"] == 4), "{v}");
                assert!(err > 0.001 && err < 0.01, "{err}");
                assert_eq!(v["position_met"], false);
            }
        }
    }
    assert_one_line_error(&run("pose"), &["locked-joint IK"]);
}

#[test]
fn workspace_writes_points_and_summary() {
    let dir = scratch("ws");
    let out = dir.display().to_string();
    let o = ftarm(&[
        "workspace",
        "--robot",
        &fixture("sirts.json"),
        "--lock",
        "3=0",
        "--deg",
        "--samples",
        "3000",
        "--seed",
        "5",
        "--out",
        &out,
        "--json",
    ]);
    let v = json_of(&o);
    let kept = v["kept_fraction"].as_f64().unwrap();
    assert!(kept > 0.0 && kept < 1.0, "{kept}");
    assert_eq!(v["lock"]["joint"], 3);
    let points = std::fs::read_to_string(dir.join("points.csv")).unwrap();
    assert_eq!(points.lines().count(), 3001);
    assert_eq!(points.lines().next(), Some("x_m,y_m,z_m"));
    assert!(dir.join("points_full.csv").exists());
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary, v);
    // The same seed gives the same points.
    let again = scratch("ws2");
    let a2 = again.display().to_string();
    json_of(&ftarm(&[
        "workspace",
        "--robot",
        &fixture("sirts.json"),
        "--lock",
        "3=0",
        "--deg",
        "--samples",
        "3000",
        "--seed",
        "5",
        "--out",
        &a2,
        "--json",
    ]));
    assert_eq!(
        points,
        std::fs::read_to_string(again.join("points.csv")).unwrap()
    );
}

#[test]
fn urdf_converts_both_ways() {
    let o = ftarm(&["urdf", "--robot", &fixture("sirts.json")]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let urdf = String::from_utf8(o.stdout).unwrap();
    assert_eq!(
        urdf,
        std::fs::read_to_string(fixture("sirts.urdf")).unwrap()
    );
    let o = ftarm(&["urdf", "--robot", &fixture("sirts.urdf")]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let r = ftarm_kinematics::Robot::from_json_str(&String::from_utf8(o.stdout).unwrap()).unwrap();
    assert_eq!(r.dof(), 5);
}

#[test]
fn bad_input_is_one_line_and_exit_2() {
    let robot = fixture("sirts.json");
    let dir = scratch("bad");
    let malformed = dir.join("malformed.json");
    std::fs::write(&malformed, "{\"name\": \"x\", ").unwrap();
    let malformed = malformed.display().to_string();
    let out = dir.display().to_string();
    let cases: Vec<(Vec<&str>, Vec<&str>)> = vec![
        (
            vec![
                "fk",
                "--robot",
                "/nonexistent/robot.json",
                "--q",
                "0,0,0,0,0",
            ],
            vec!["/nonexistent/robot.json"],
        ),
        (
            vec!["fk", "--robot", &malformed, "--q", "0,0,0,0,0"],
            vec!["malformed"],
        ),
        (
            vec!["fk", "--robot", &robot, "--q", "1,2,3"],
            vec!["expected 5", "got 3"],
        ),
        (
            vec!["fk", "--robot", &robot, "--q", "1,2,NaN,4,5"],
            vec!["NaN"],
        ),
        (
            vec![
                "ik",
                "--robot",
                &robot,
                "--position",
                "2,0,0",
                "--pitch",
                "10",
                "--deg",
            ],
            vec!["unreachable"],
        ),
        (
            vec![
                "ik",
                "--robot",
                &robot,
                "--position",
                "0.3,0.5",
                "--pitch",
                "10",
            ],
            vec!["3 values"],
        ),
        (
            vec![
                "workspace",
                "--robot",
                &robot,
                "--lock",
                "9=0",
                "--samples",
                "10",
                "--out",
                &out,
            ],
            vec!["joint 9"],
        ),
        (
            vec![
                "workspace",
                "--robot",
                &robot,
                "--lock",
                "2=90",
                "--deg",
                "--samples",
                "10",
                "--out",
                &out,
            ],
            vec!["joint 2"],
        ),
    ];
    for (args, needles) in cases {
        assert_one_line_error(&ftarm(&args), &needles);
    }
}
