//! The `dynamics` command line, end to end: the JSON terms at one state and at a file of
//! states, checked against physics (H symmetric, g at rest, eq. 1 balance) and against each
//! other; bad input gives one line on stderr and exit code 2.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .nth(2)
        .unwrap()
        .to_path_buf()
}

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ftarm"))
        .args(args)
        .current_dir(repo())
        .output()
        .unwrap()
}

fn json(out: &Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("one JSON value on stdout")
}

fn vec_of(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn mat_of(v: &serde_json::Value) -> Vec<Vec<f64>> {
    v.as_array().unwrap().iter().map(vec_of).collect()
}

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("dyn_cli");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn one_state_terms_are_consistent() {
    let out = run(&[
        "dynamics",
        "--robot",
        "fixtures/sirts.json",
        "--q",
        "0.3,-0.2,0.9,0.1,-0.4",
        "--qd",
        "0.5,-0.7,0.2,1.1,-0.3",
        "--v",
        "1,-2,0.5,0,3",
        "--json",
    ]);
    let j = json(&out);
    let h = mat_of(&j["H"]);
    let c = mat_of(&j["C"]);
    let cqd = vec_of(&j["Cqd"]);
    let g = vec_of(&j["g"]);
    let qdd = vec_of(&j["qdd"]);
    assert_eq!(
        (h.len(), h[0].len(), c.len(), cqd.len(), g.len(), qdd.len()),
        (5, 5, 5, 5, 5, 5)
    );
    // H symmetric with a positive diagonal.
    for i in 0..5 {
        assert!(h[i][i] > 0.0);
        for k in 0..5 {
            assert!((h[i][k] - h[k][i]).abs() < 1e-12);
        }
    }
    // C·qd printed equals the matrix C times qd.
    let qd = [0.5, -0.7, 0.2, 1.1, -0.3];
    for i in 0..5 {
        let s: f64 = (0..5).map(|k| c[i][k] * qd[k]).sum();
        assert!((s - cqd[i]).abs() < 1e-9, "row {i}: {s} vs {}", cqd[i]);
    }
    // Eq. 1: N Kc K v = (Ia N² + H) qdd + (N² Fv) qd + C qd + N Fs sgn(qd) + g, with the
    // reference robot's figures (shared/design/robot.md).
    let n = [120.0, 120.0, 120.0, 80.0, 60.0];
    let ia = [2e-5, 2e-5, 1.5e-5, 5e-6, 5e-6];
    let fv = [2e-4, 2e-4, 2e-4, 1e-4, 1e-4];
    let fs = [2e-3, 2e-3, 2e-3, 1e-3, 1e-3];
    let kc = [0.07, 0.07, 0.07, 0.035, 0.035];
    let v = [1.0, -2.0, 0.5, 0.0, 3.0];
    for i in 0..5 {
        let hq: f64 = (0..5).map(|k| h[i][k] * qdd[k]).sum();
        let lhs = n[i] * kc[i] * v[i];
        let rhs = ia[i] * n[i] * n[i] * qdd[i]
            + hq
            + n[i] * n[i] * fv[i] * qd[i]
            + cqd[i]
            + n[i] * fs[i] * f64::signum(qd[i])
            + g[i];
        assert!(
            (lhs - rhs).abs() < 1e-9 * (1.0 + lhs.abs()),
            "joint {}: {lhs} vs {rhs}",
            i + 1
        );
    }
}

#[test]
fn degrees_and_defaults() {
    // At rest at θ = 0 (degrees given): C = 0, C·qd = 0, g2 = 29.27 N·m (the reach's moment),
    // and sgn(0) = 0, so qdd = −M⁻¹ g with no Coulomb term.
    let j = json(&run(&[
        "dynamics",
        "--robot",
        "fixtures/sirts.json",
        "--q",
        "0,0,0,0,0",
        "--deg",
        "--json",
    ]));
    let g = vec_of(&j["g"]);
    assert!((g[1] - 29.2732).abs() < 1e-3, "{g:?}");
    assert!(mat_of(&j["C"]).iter().flatten().all(|x| *x == 0.0));
    assert!(vec_of(&j["Cqd"]).iter().all(|x| *x == 0.0));
    assert!(vec_of(&j["qdd"])[1] < 0.0);
    assert!(vec_of(&j["qdd"])[0].abs() < 1e-12);
    let deg = json(&run(&[
        "dynamics",
        "--robot",
        "fixtures/sirts.json",
        "--q",
        "60,-4,45,-31,0",
        "--deg",
        "--json",
    ]));
    let rad: Vec<String> = [60.0f64, -4.0, 45.0, -31.0, 0.0]
        .iter()
        .map(|d| d.to_radians().to_string())
        .collect();
    let rad = json(&run(&[
        "dynamics",
        "--robot",
        "fixtures/sirts.json",
        "--q",
        &rad.join(","),
        "--json",
    ]));
    let (a, b) = (vec_of(&deg["g"]), vec_of(&rad["g"]));
    assert!(a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 1e-12));
}

#[test]
fn states_file_gives_the_same_terms_in_order() {
    let path = scratch("states.json");
    std::fs::write(
        &path,
        r#"[{"q":[0.3,-0.2,0.9,0.1,-0.4],"qd":[0.5,-0.7,0.2,1.1,-0.3],"v":[1,-2,0.5,0,3]},
            {"q":[0,0,0,0,0],"qd":[0,0,0,0,0],"v":[0,0,0,0,0]}]"#,
    )
    .unwrap();
    let arr = json(&run(&[
        "dynamics",
        "--robot",
        "fixtures/sirts.json",
        "--states",
        path.to_str().unwrap(),
        "--json",
    ]));
    let arr = arr.as_array().unwrap();
    assert_eq!(arr.len(), 2);
    let one = json(&run(&[
        "dynamics",
        "--robot",
        "fixtures/sirts.json",
        "--q",
        "0.3,-0.2,0.9,0.1,-0.4",
        "--qd",
        "0.5,-0.7,0.2,1.1,-0.3",
        "--v",
        "1,-2,0.5,0,3",
        "--json",
    ]));
    assert_eq!(arr[0], one);
    assert!((vec_of(&arr[1]["g"])[1] - 29.2732).abs() < 1e-3);
}

#[test]
fn bad_input_exits_2_with_one_line() {
    let bad_states = scratch("bad_states.json");
    std::fs::write(
        &bad_states,
        r#"[{"q":[0,0,0,0,0]},{"q":[0,0,0],"qd":[0,0,0,0,0]}]"#,
    )
    .unwrap();
    let unknown = scratch("unknown_field.json");
    std::fs::write(&unknown, r#"[{"q":[0,0,0,0,0],"jerk":[0,0,0,0,0]}]"#).unwrap();
    for (args, needle) in [
        (
            vec![
                "dynamics",
                "--robot",
                "fixtures/sirts.json",
                "--q",
                "0,0,0",
                "--json",
            ],
            "expected 5",
        ),
        (
            vec![
                "dynamics",
                "--robot",
                "fixtures/sirts.json",
                "--q",
                "0,0,x,0,0",
            ],
            "not a number",
        ),
        (
            vec![
                "dynamics",
                "--robot",
                "fixtures/sirts.json",
                "--q",
                "0,0,0,0,0",
                "--v",
                "1,1,inf,1,1",
            ],
            "not finite",
        ),
        (vec!["dynamics", "--robot", "fixtures/sirts.json"], "--q"),
        (
            vec!["dynamics", "--robot", "no/such.json", "--q", "0,0,0,0,0"],
            "no/such.json",
        ),
        (
            vec![
                "dynamics",
                "--robot",
                "fixtures/sirts.json",
                "--states",
                bad_states.to_str().unwrap(),
            ],
            "state 2",
        ),
        (
            vec![
                "dynamics",
                "--robot",
                "fixtures/sirts.json",
                "--states",
                unknown.to_str().unwrap(),
            ],
            "jerk",
        ),
    ] {
        let out = run(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(out.stdout.is_empty());
    }
}
