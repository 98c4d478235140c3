//! `cargo xtask linearise | place`: the built binary on the reference robot. The printed
//! matrices are checked against each other (eig(A − B·K) and eig(A − L·C) from the printed A, B,
//! C, K, L equal the requested poles; identities between the blocks of A and B), and bad input
//! gives one line on stderr with exit code 2.

use nalgebra::{Complex, DMatrix};

mod common;
use common::*;

fn matrix(v: &serde_json::Value) -> DMatrix<f64> {
    let rows: Vec<Vec<f64>> = v.as_array().expect("rows").iter().map(floats).collect();
    let (r, c) = (rows.len(), rows[0].len());
    assert!(rows.iter().all(|row| row.len() == c), "ragged matrix");
    DMatrix::from_fn(r, c, |i, j| rows[i][j])
}

fn poles(v: &serde_json::Value) -> Vec<Complex<f64>> {
    v.as_array()
        .expect("pole list")
        .iter()
        .map(|p| {
            let p = floats(p);
            assert_eq!(p.len(), 2, "[re, im] pairs");
            Complex::new(p[0], p[1])
        })
        .collect()
}

/// Every requested pole λ is an eigenvalue of `m`: σ_min(m − λI) is negligible (an independent
/// test), and the sorted eigenvalues equal the sorted requested poles within 1e-6 relative.
fn assert_eigenvalues(m: &DMatrix<f64>, want: &[Complex<f64>]) {
    let n = m.nrows();
    assert_eq!(want.len(), n);
    let scale = m.norm();
    for l in want {
        let shifted = DMatrix::from_fn(n, n, |i, j| {
            Complex::new(m[(i, j)], 0.0) - if i == j { *l } else { Complex::new(0.0, 0.0) }
        });
        let s = shifted.singular_values().min();
        assert!(s <= 1e-9 * scale, "{l} is not an eigenvalue: σ_min = {s:e}");
    }
    let key =
        |a: &Complex<f64>, b: &Complex<f64>| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im));
    let mut got = ftarm_control::eigenvalues(m).unwrap();
    got.sort_by(key);
    let mut w = want.to_vec();
    w.sort_by(key);
    for (g, w) in got.iter().zip(&w) {
        assert!(
            (g - w).norm() <= 1e-6 * w.norm(),
            "eigenvalue {g} vs requested {w}"
        );
    }
}

fn paper_q_e() -> Vec<f64> {
    [60.0_f64, -4.0, 45.0, -31.0, 0.0]
        .iter()
        .map(|d| d.to_radians())
        .collect()
}

/// Without `--q`, only the paper's own arm falls back on its θe: the same arm read from a copy
/// of its file does, a 5-joint arm with one link changed is refused, naming `--q`.
#[test]
fn the_default_operating_point_is_the_paper_arms_only() {
    let text = std::fs::read_to_string(fixture("sirts.json")).unwrap();
    let dir = scratch("paper_arm_default");
    let copy = dir.join("copy.json");
    std::fs::write(&copy, &text).unwrap();
    let j = json_of(&ftarm(&[
        "linearise",
        "--robot",
        copy.to_str().unwrap(),
        "--json",
    ]));
    for (q, want) in floats(&j["q_e"]).iter().zip(paper_q_e()) {
        assert!((q - want).abs() < 1e-12);
    }
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["name"] = "not-the-paper-arm".into();
    let other = dir.join("other.json");
    std::fs::write(&other, serde_json::to_string(&v).unwrap()).unwrap();
    let o = ftarm(&["linearise", "--robot", other.to_str().unwrap(), "--json"]);
    assert_one_line_error(&o, &["--q"]);
}

#[test]
fn linearise_prints_the_model_of_eq_6() {
    let robot = fixture("sirts.json");
    let j = json_of(&ftarm(&["linearise", "--robot", &robot, "--json"]));
    for (q, want) in floats(&j["q_e"]).iter().zip(paper_q_e()) {
        assert!((q - want).abs() < 1e-12);
    }
    let (a, b, c) = (matrix(&j["A"]), matrix(&j["B"]), matrix(&j["C"]));
    assert_eq!(
        (a.shape(), b.shape(), c.shape()),
        ((10, 10), (10, 5), (5, 10))
    );
    // A = [[0, I], [·, ·]], B = [[0], [·]], C = [I, 0].
    assert_eq!(a.view((0, 0), (5, 5)).amax(), 0.0);
    assert_eq!(a.view((0, 5), (5, 5)), DMatrix::<f64>::identity(5, 5));
    assert_eq!(b.rows(0, 5).amax(), 0.0);
    let mut c_want = DMatrix::zeros(5, 10);
    c_want.view_mut((0, 0), (5, 5)).fill_with_identity();
    assert_eq!(c, c_want);
    // A22 = −M⁻¹·N²Fv and B2 = M⁻¹·N·Kc·K share M⁻¹: A22 = −B2·diag(N²Fv / (N·Kc·K)), with the
    // robot file's N, Fv, Kc, K (robot.md).
    let (n_, fv, kc) = (
        [120.0, 120.0, 120.0, 80.0, 60.0],
        [2e-4, 2e-4, 2e-4, 1e-4, 1e-4],
        [0.07, 0.07, 0.07, 0.035, 0.035],
    );
    let ratio = DMatrix::from_diagonal(&nalgebra::DVector::from_fn(5, |i, _| {
        n_[i] * n_[i] * fv[i] / (n_[i] * kc[i])
    }));
    let a22 = a.view((5, 5), (5, 5)).into_owned();
    let b2 = b.rows(5, 5).into_owned();
    assert!((&a22 + &b2 * ratio).amax() < 1e-10 * a22.amax());
    // v_e holds joint 2 against gravity; joint 1 (vertical axis) needs nothing.
    let ve = floats(&j["v_e"]);
    assert!(ve[0].abs() < 1e-9 && ve[1] > 1.0 && ve[1] < 10.0);
    assert_eq!(j["controllable_rank"], 10);
    assert_eq!(j["observable_rank"], 10);
}

#[test]
fn linearise_at_other_points() {
    let robot = fixture("sirts.json");
    let j = json_of(&ftarm(&[
        "linearise",
        "--robot",
        &robot,
        "--q",
        "30,10,20,-10,5",
        "--deg",
        "--json",
    ]));
    for (q, want) in floats(&j["q_e"]).iter().zip([30.0, 10.0, 20.0, -10.0, 5.0]) {
        assert!((q - f64::to_radians(want)).abs() < 1e-12);
    }
    // Non-equilibrium: the drift's position part is θ̇0.
    let j = json_of(&ftarm(&[
        "linearise",
        "--robot",
        &robot,
        "--qd",
        "0.1,-0.2,0.3,0,0",
        "--v",
        "0,3,1,0,0",
        "--json",
    ]));
    assert_eq!(j["equilibrium"], false);
    let drift = floats(&j["drift"]);
    for (d, w) in drift.iter().zip([0.1, -0.2, 0.3, 0.0, 0.0]) {
        assert!((d - w).abs() < 1e-15);
    }
    assert!(drift[5..].iter().any(|v| v.abs() > 1e-3));
    // A Cartesian target: the paper's, through the IK.
    let j = json_of(&ftarm(&[
        "linearise",
        "--robot",
        &robot,
        "--position",
        "0.3,0.519615,0.8",
        "--pitch",
        "10",
        "--deg",
        "--json",
    ]));
    let q = floats(&j["q_e"]);
    assert!((q[0].to_degrees() - 60.0).abs() < 1e-3 && (q[1].to_degrees() + 4.0).abs() < 0.5);
}

#[test]
fn place_default_poles_on_the_printed_model() {
    // v = v_e − K·(x − x_e): eig(A − B·K) = the documented defaults (docs/control.md);
    // eig(A − L·C) = 4× them.
    let robot = fixture("sirts.json");
    let lin = json_of(&ftarm(&["linearise", "--robot", &robot, "--json"]));
    let (a, b, c) = (matrix(&lin["A"]), matrix(&lin["B"]), matrix(&lin["C"]));
    let defaults: Vec<Complex<f64>> = [
        -7.0, -9.0, -14.0, -16.0, -13.0, -15.0, -30.0, -40.0, -30.0, -40.0,
    ]
    .iter()
    .map(|r| Complex::new(*r, 0.0))
    .collect();
    let four: Vec<Complex<f64>> = defaults.iter().map(|p| p * 4.0).collect();
    let mut ks = Vec::new();
    for method in ["canonical", "robust"] {
        let j = json_of(&ftarm(&[
            "place", "--robot", &robot, "--method", method, "--json",
        ]));
        assert_eq!(j["method"], method);
        let (k, l) = (matrix(&j["K"]), matrix(&j["L"]));
        assert_eq!((k.shape(), l.shape()), ((5, 10), (10, 5)));
        assert_eigenvalues(&(&a - &b * &k), &defaults);
        assert_eigenvalues(&(&a - &l * &c), &four);
        // The reported poles are those eigenvalues.
        assert_eigenvalues(&(&a - &b * &k), &poles(&j["achieved_poles"]));
        assert_eigenvalues(&(&a - &l * &c), &poles(&j["observer_poles"]));
        ks.push(k);
    }
    // Same poles, different gains: the canonical K decouples the joints, the robust one does not.
    assert!((&ks[0] - &ks[1]).norm() > 1e-3 * ks[0].norm());
}

#[test]
fn place_poles_from_a_file() {
    let robot = fixture("sirts.json");
    let dir = scratch("poles");
    let file = dir.join("poles.json");
    // Joint by joint: a conjugate pair for joints 1–2, real pairs for the rest; observer given.
    let ctrl = [
        [-8.0, 3.0],
        [-8.0, -3.0],
        [-12.0, 2.0],
        [-12.0, -2.0],
        [-11.0, 0.0],
        [-15.0, 0.0],
        [-25.0, 0.0],
        [-35.0, 0.0],
        [-31.0, 0.0],
        [-41.0, 0.0],
    ];
    let obs: Vec<[f64; 2]> = ctrl.iter().map(|[r, i]| [5.0 * r, 5.0 * i]).collect();
    std::fs::write(
        &file,
        serde_json::json!({"controller": ctrl, "observer": obs}).to_string(),
    )
    .unwrap();
    let lin = json_of(&ftarm(&["linearise", "--robot", &robot, "--json"]));
    let (a, b, c) = (matrix(&lin["A"]), matrix(&lin["B"]), matrix(&lin["C"]));
    let f = file.display().to_string();
    for method in ["canonical", "robust"] {
        let j = json_of(&ftarm(&[
            "place", "--robot", &robot, "--poles", &f, "--method", method, "--json",
        ]));
        let want: Vec<Complex<f64>> = ctrl.iter().map(|&[r, i]| Complex::new(r, i)).collect();
        let want_obs: Vec<Complex<f64>> = obs.iter().map(|&[r, i]| Complex::new(r, i)).collect();
        assert_eigenvalues(&(&a - &b * matrix(&j["K"])), &want);
        assert_eigenvalues(&(&a - matrix(&j["L"]) * &c), &want_obs);
    }
}

#[test]
fn bad_input_is_one_line_and_exit_code_2() {
    let robot = fixture("sirts.json");
    let dir = scratch("bad");
    let write = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p.display().to_string()
    };
    assert_one_line_error(
        &ftarm(&["place", "--robot", &robot, "--method", "magic", "--json"]),
        &["method", "magic"],
    );
    let short = write("short.json", r#"{"controller": [[-1, 0], [-2, 0]]}"#);
    assert_one_line_error(
        &ftarm(&["place", "--robot", &robot, "--poles", &short, "--json"]),
        &["10 poles"],
    );
    let garbage = write("garbage.json", "{not json");
    assert_one_line_error(
        &ftarm(&["place", "--robot", &robot, "--poles", &garbage, "--json"]),
        &["poles file"],
    );
    let unknown = write("unknown.json", r#"{"controler": []}"#);
    assert_one_line_error(
        &ftarm(&["place", "--robot", &robot, "--poles", &unknown, "--json"]),
        &["unknown field"],
    );
    let unpaired = write(
        "unpaired.json",
        r#"{"controller": [[-7, 1], [-9, 0], [-12, 0], [-14, 0], [-12, 0], [-14, 0], [-30, 0], [-40, 0], [-30, 0], [-41, 0]]}"#,
    );
    assert_one_line_error(
        &ftarm(&["place", "--robot", &robot, "--poles", &unpaired, "--json"]),
        &["conjugate"],
    );
    let repeated = write(
        "repeated.json",
        r#"{"controller": [[-10, 0], [-10, 0], [-10, 0], [-10, 0], [-10, 0], [-10, 0], [-30, 0], [-40, 0], [-31, 0], [-41, 0]]}"#,
    );
    assert_one_line_error(
        &ftarm(&[
            "place", "--robot", &robot, "--poles", &repeated, "--method", "robust", "--json",
        ]),
        &["6 times", "rank(B) = 5"],
    );
    assert_one_line_error(
        &ftarm(&["linearise", "--robot", &robot, "--q", "1,2,3,4", "--json"]),
        &["5"],
    );
    assert_one_line_error(
        &ftarm(&[
            "linearise",
            "--robot",
            &robot,
            "--q",
            "0,85,0,0,0",
            "--deg",
            "--json",
        ]),
        &["joint 2"],
    );
    assert_one_line_error(
        &ftarm(&["linearise", "--robot", "/nonexistent/robot.json", "--json"]),
        &["robot file"],
    );
    assert_one_line_error(
        &ftarm(&[
            "linearise",
            "--robot",
            &robot,
            "--position",
            "3,0,0.8",
            "--pitch",
            "0",
            "--json",
        ]),
        &["operating point"],
    );
}

/// `--q-diag`/`--r-diag` and `--w-diag`/`--v-diag` lists for the 5-joint arm.
const Q: &str = "3282.8,3282.8,3282.8,3282.8,3282.8,1,1,1,1,1";
const R: &str = "0.01,0.01,0.01,0.01,0.01";
const W: &str = "0,0,0,0,0,1,1,1,1,1";
const V: &str = "1e-6,1e-6,1e-6,1e-6,1e-6";

#[test]
fn place_lqr_and_kalman_on_the_printed_model() {
    // From the printed A, B, C, K, L alone: eig(A − B·K) and eig(A − L·C) are the printed
    // "requested" poles (the Hamiltonians' stable eigenvalues), all stable; the sampled K_d
    // places eig(Φ − Γ·K_d) inside the unit circle. (K against scipy: the crate's tests/it/lqr.rs.)
    let robot = fixture("sirts.json");
    let j = json_of(&ftarm(&[
        "place",
        "--robot",
        &robot,
        "--method",
        "lqr",
        "--q-diag",
        Q,
        "--r-diag",
        R,
        "--observer",
        "kalman",
        "--w-diag",
        W,
        "--v-diag",
        V,
        "--json",
    ]));
    assert_eq!(j["method"], "lqr");
    assert_eq!(j["observer_method"], "kalman");
    let lin = json_of(&ftarm(&["linearise", "--robot", &robot, "--json"]));
    let (a, b, c) = (matrix(&lin["A"]), matrix(&lin["B"]), matrix(&lin["C"]));
    let (k, l) = (matrix(&j["K"]), matrix(&j["L"]));
    let want = poles(&j["controller_poles"]);
    assert!(want.iter().all(|p| p.re < 0.0));
    assert_eigenvalues(&(&a - &b * &k), &want);
    let want = poles(&j["observer_poles"]);
    assert!(want.iter().all(|p| p.re < 0.0));
    assert_eigenvalues(&(&a - &l * &c), &want);
    assert!(j["max_rel_error"].as_f64().unwrap() < 1e-8);
    let kd = matrix(&j["K_d"]);
    assert_eq!(kd.shape(), (5, 10));
    for z in poles(&j["achieved_poles_z"]) {
        assert!(z.norm() < 1.0, "{z}");
    }
    // --dt designs the sampled regulator: 1 ms and 0.1 ms differ in K_d, not in K.
    let j2 = json_of(&ftarm(&[
        "place", "--robot", &robot, "--method", "lqr", "--q-diag", Q, "--r-diag", R, "--dt",
        "1e-4", "--json",
    ]));
    assert_eq!(matrix(&j2["K"]), k);
    assert!((matrix(&j2["K_d"]) - &kd).amax() > 1e-6 * kd.amax());
}

#[test]
fn bad_weights_are_one_line_and_exit_code_2() {
    let robot = fixture("sirts.json");
    let lqr = |q: &str, r: &str| {
        ftarm(&[
            "place", "--robot", &robot, "--method", "lqr", "--q-diag", q, "--r-diag", r, "--json",
        ])
    };
    assert_one_line_error(&lqr("1,2", R), &["--q-diag", "expected 10", "got 2"]);
    assert_one_line_error(&lqr(Q, "1,1,1"), &["--r-diag", "expected 5"]);
    assert_one_line_error(
        &lqr("1,1,1,1,1,1,1,1,1,-1", R),
        &["--q-diag", "entry 10", "positive semi-definite"],
    );
    assert_one_line_error(
        &lqr("1,1,1,1,1,1,1,1,1,nan", R),
        &["--q-diag", "not finite"],
    );
    assert_one_line_error(
        &lqr(Q, "1,1,0,1,1"),
        &["--r-diag", "entry 3", "positive definite"],
    );
    assert_one_line_error(&lqr(Q, "1,1,-2,1,1"), &["--r-diag", "positive definite"]);
    assert_one_line_error(&lqr(Q, "1,x,1,1,1"), &["--r-diag", "'x' is not a number"]);
    // Weights without their method, a method without its weights.
    assert_one_line_error(
        &ftarm(&["place", "--robot", &robot, "--q-diag", Q, "--json"]),
        &["only used with --method lqr"],
    );
    assert_one_line_error(
        &ftarm(&["place", "--robot", &robot, "--method", "lqr", "--json"]),
        &["--method lqr needs both --q-diag and --r-diag"],
    );
    let kalman = |w: &str, v: &str| {
        ftarm(&[
            "place",
            "--robot",
            &robot,
            "--observer",
            "kalman",
            "--w-diag",
            w,
            "--v-diag",
            v,
            "--json",
        ])
    };
    assert_one_line_error(
        &kalman(W, "1e-6,1e-6,0,1e-6,1e-6"),
        &["--v-diag", "positive definite"],
    );
    assert_one_line_error(&kalman("1,1,1", V), &["--w-diag", "expected 10"]);
    // Position-only weights with zero joint-1 weight leave joint 1's free double integrator
    // undetectable: the crate's typed error, one line.
    assert_one_line_error(
        &lqr("0,1,1,1,1,0,0,0,0,0", R),
        &["not detectable", "(A, Q)"],
    );
}

#[test]
fn place_on_a_real_arm_from_a_tool_pose_with_derived_poles() {
    // The Panda with assumed motors: the operating point from a tool pose (numeric IK), the
    // controller poles derived per joint (no poles given, none in the robot file).
    let robot = fixture("robots/panda_assumed_motors.json");
    let j = json_of(&ftarm(&[
        "place",
        "--robot",
        &robot,
        "--position",
        "0.45,0.2,0.35",
        "--rpy",
        "180,0,0",
        "--deg",
        "--json",
    ]));
    let lin = json_of(&ftarm(&[
        "linearise",
        "--robot",
        &robot,
        "--position",
        "0.45,0.2,0.35",
        "--quat",
        "0,1,0,0",
        "--json",
    ]));
    assert_eq!(lin["source"]["kind"], "pose", "{lin}");
    let (a, b) = (matrix(&lin["A"]), matrix(&lin["B"]));
    let k = matrix(&j["K"]);
    assert_eq!(k.shape(), (7, 14));
    // Derived poles: integral action by default, K_i (7×7) and the augmented loop
    // ([[A, 0], [C, 0]], [B; 0]) with [K, K_i] has the achieved poles, a triple per joint.
    assert_eq!(j["integral_source"], "default", "{j}");
    assert!(j["integral_band_deg"].as_f64().unwrap() >= 0.5, "{j}");
    let ki = matrix(&j["K_i"]);
    assert_eq!(ki.shape(), (7, 7));
    let mut aa = nalgebra::DMatrix::zeros(21, 21);
    aa.view_mut((0, 0), (14, 14)).copy_from(&a);
    for i in 0..7 {
        aa[(14 + i, i)] = 1.0;
    }
    let mut ba = nalgebra::DMatrix::zeros(21, 7);
    ba.view_mut((0, 0), (14, 7)).copy_from(&b);
    let mut kfull = nalgebra::DMatrix::zeros(7, 21);
    kfull.view_mut((0, 0), (7, 14)).copy_from(&k);
    kfull.view_mut((0, 14), (7, 7)).copy_from(&ki);
    // rpy (180°, 0, 0) and the quaternion (0, 1, 0, 0) are the same rotation, so the same θe.
    let want = poles(&j["achieved_poles"]);
    assert_eq!(want.len(), 21);
    assert_eigenvalues(&(&aa - &ba * &kfull), &want);
    // Real poles (the seven integral poles sit together at −3 rad/s, where the eigenvalue
    // solver may split them into pairs with a rounding-sized imaginary part).
    assert!(
        want.iter()
            .all(|p| p.re < 0.0 && p.im.abs() <= 1e-4 * p.re.abs()),
        "{want:?}"
    );
    assert_eq!(j["pole_source"], "derived", "{j}");
    // An orientation is required with a position, and named when missing.
    let o = ftarm(&["place", "--robot", &robot, "--position", "0.45,0.2,0.35"]);
    assert_one_line_error(&o, &["--rpy", "--quat"]);
}
