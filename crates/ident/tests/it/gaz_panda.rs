//! The Panda on real data: Gaz et al.'s excitation log (RA-L 2019; ../shared/data/
//! franka-panda-gaz2019, GPL-3.0, read in place) and their published parameters.
//!
//! 1. fixtures/robots/panda_gaz2019.json holds their parameters as typed from their
//!    supplementary material, in Franka's DH frames; ftarm's dynamics on it give the torques
//!    of their own generated C++ model (fixtures/reference/gaz_panda.json, minted by
//!    fixtures/reference/mint_gaz_panda.sh from their code) to within the difference between
//!    their code and their tables, and their friction exactly.
//! 2. Identified on the log's first 70 %, ftarm's model predicts the measured τ_J on the
//!    held-out last 30 % no worse, per joint, than their published model does on the same
//!    samples (issue 22's anchor).

use ftarm_dynamics::{Data, Model, TorqueModel, crba, gravity, rnea};
use ftarm_ident::base::{self, BaseOptions};
use ftarm_ident::estimate::{Weighting, estimate};
use ftarm_ident::fit::{self, Log, Prepare, Samples};
use ftarm_ident::identify;
use ftarm_ident::{Columns, Regressor};
use ftarm_kinematics::Robot;
use ftarm_log::Budget;
use ftarm_log::franka::{FrankaFiles, read_franka};

/// Their published per-joint MSE on their 10 validation trajectories, p̂ (Table IV) [(N·m)²].
const PUBLISHED_MSE: [f64; 7] = [0.4068, 1.0282, 0.5951, 0.4231, 0.1749, 0.0403, 0.0267];

/// Their joint friction (Table I of the supplementary material, a sigmoid per joint), read
/// from the one copy in the repository, fixtures/torque/panda_gaz2019_friction.json.
fn their_friction(model: &Model) -> TorqueModel {
    TorqueModel::from_file(
        model,
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../fixtures/torque/panda_gaz2019_friction.json"
        ),
    )
    .unwrap()
}

fn gaz_robot() -> Robot {
    Robot::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/robots/panda_gaz2019.json"
    ))
    .unwrap()
}

fn floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn the_typed_parameters_sit_in_their_codes_frames_and_friction() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/reference/gaz_panda.json"
    ))
    .unwrap();
    let r: serde_json::Value = serde_json::from_str(&text).unwrap();
    let robot = gaz_robot();
    let model = Model::new(&robot).unwrap();
    let mut data = Data::new(&model);
    let tm = their_friction(&model);
    let (mut worst_m, mut worst_g, mut worst_c, mut worst_f) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for s in r["states"].as_array().unwrap() {
        let (q, qd) = (floats(&s["q"]), floats(&s["qd"]));
        let m_ref: Vec<f64> = s["M"].as_array().unwrap().iter().flat_map(floats).collect();
        let m = crba(&model, &mut data, &q).clone();
        let m_row: Vec<f64> = (0..7)
            .flat_map(|i| (0..7).map(move |j| (i, j)))
            .map(|(i, j)| m[(i, j)])
            .collect();
        worst_m = worst_m.max(max_abs_diff(&m_row, &m_ref));
        let g = gravity(&model, &mut data, &q).clone();
        worst_g = worst_g.max(max_abs_diff(g.as_slice(), &floats(&s["gravity"])));
        let c: Vec<f64> = rnea(&model, &mut data, &q, &qd, &[0.0; 7])
            .iter()
            .zip(g.iter())
            .map(|(t, g)| t - g)
            .collect();
        worst_c = worst_c.max(max_abs_diff(&c, &floats(&s["coriolis"])));
        let f: Vec<f64> = (0..7).map(|j| tm.friction()[j].torque(qd[j])).collect();
        worst_f = worst_f.max(max_abs_diff(&f, &floats(&s["friction"])));
    }
    eprintln!(
        "worst |Δ|: M {worst_m:.2e} kg·m², g {worst_g:.2e} N·m, C·q̇ {worst_c:.2e} N·m, friction {worst_f:.2e} N·m"
    );
    // Their friction code is Table I to the digit.
    assert!(worst_f < 1e-12, "friction differs by {worst_f:e}");
    // Their rigid-body code was generated from a parameter set other than the one their tables
    // print (joint 7's gravity terms give m7·c7 = (6.23e-3, 4.88e-4) kg·m, the table
    // (7.74e-3, −3.13e-3)): 0.14 N·m on g of up to 40 N·m, 0.037 kg·m² on M. The check fixes
    // the frame convention — a wrong frame errs by whole links' moments, tens of N·m — not
    // the digits (typed from the table, checked against its text: 70 values, no mismatch).
    assert!(worst_m < 0.05, "M differs by {worst_m:e} kg·m²");
    assert!(worst_g < 0.2, "g differs by {worst_g:e} N·m");
    assert!(worst_c < 0.15, "C·q̇ differs by {worst_c:e} N·m");
}

/// The log, resampled, filtered and differentiated with the defaults (1 kHz; order 4 at
/// 10 Hz; every 10th sample; 0.5 s trimmed at each end). The logged q̇ is used.
fn gaz_log() -> Samples {
    let dir = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../../shared/data/franka-panda-gaz2019"
    );
    let t = read_franka(
        &FrankaFiles::gaz(std::path::Path::new(dir), "exciting_traj"),
        Budget::default(),
    )
    .unwrap();
    let flat = |f: &dyn Fn(usize) -> Vec<f64>| (0..t.len()).flat_map(f).collect::<Vec<f64>>();
    let q = flat(&|k| t.q(k).to_vec());
    let qd = flat(&|k| t.qd(k).unwrap().to_vec());
    let tau = flat(&|k| t.input(k).unwrap().to_vec());
    let log = Log {
        n: t.n(),
        time: t.time(),
        q: &q,
        qd: Some(&qd),
        qdd: None,
        tau: &tau,
    };
    fit::prepare(&log, &Prepare::default()).unwrap()
}

/// τ = Y(q, q̇, q̈)·π + τ_f(q̇) with their parameters, on every sample.
fn their_prediction(robot: &Robot, samples: &Samples) -> Vec<f64> {
    let reg = Regressor::new(robot, Columns::RIGID);
    let pi = reg.parameters_of(robot).unwrap();
    let tm = their_friction(&Model::new(robot).unwrap());
    let mut out = Vec::with_capacity(samples.tau.len());
    for k in 0..samples.len() {
        let (q, qd, qdd) = samples.state(k);
        let tau = reg.compute(q, qd, qdd).unwrap() * &pi;
        out.extend((0..7).map(|j| tau[j] + tm.friction()[j].torque(qd[j])));
    }
    out
}

#[test]
fn identified_on_70_percent_the_model_predicts_the_last_30_percent_as_well_as_theirs() {
    let samples = gaz_log();
    let (train, test) = samples.split(0.7);
    // The chain is theirs (Franka's DH frames); its link figures are not used by the fit.
    let robot = gaz_robot();
    // τ_J is measured at the link, after the gear: no rotor inertia in it, so no armature.
    let cols = Columns {
        armature: false,
        ..Columns::default()
    };
    let reg = Regressor::new(&robot, cols);
    let b = base::base_parameters(&reg, &robot, &BaseOptions::default()).unwrap();
    let (w, tau) = fit::stack(&reg, &b, &train).unwrap();
    let e = estimate(&w, &tau, 7, Weighting::JointVariance, 1e-12).unwrap();
    let ours = fit::rms(&test, &fit::predict(&reg, &b, &e.beta, &test).unwrap());
    let theirs = fit::rms(&test, &their_prediction(&robot, &test));
    eprintln!(
        "{} base parameters, condition {:.3e}; {} fit samples, {} held out",
        b.rank(),
        e.condition,
        train.len(),
        test.len()
    );
    for j in 0..7 {
        eprintln!(
            "joint {}: held-out RMS ours {:.3} N·m, their parameters {:.3} N·m (their published validation RMS {:.3})",
            j + 1,
            ours[j],
            theirs[j],
            PUBLISHED_MSE[j].sqrt()
        );
    }
    for j in 0..7 {
        assert!(
            ours[j] <= theirs[j],
            "joint {}: {:.3} N·m against their {:.3} N·m",
            j + 1,
            ours[j],
            theirs[j]
        );
    }
}

#[test]
fn the_consistent_fit_on_70_percent_is_physical_and_still_predicts_the_last_30_percent() {
    let samples = gaz_log();
    let (train, test) = samples.split(0.7);
    let robot = gaz_robot();
    let id = identify::identify(&robot, &train, &identify::Options::default()).unwrap();
    let ls = fit::rms(
        &test,
        &fit::predict(&id.reg, &id.base, &id.estimate.beta, &test).unwrap(),
    );
    let con = fit::rms(
        &test,
        &fit::predict(&id.reg, &id.base, &id.consistent.beta, &test).unwrap(),
    );
    let fit_ls = fit::rms(
        &train,
        &fit::predict(&id.reg, &id.base, &id.estimate.beta, &train).unwrap(),
    );
    let fit_con = fit::rms(
        &train,
        &fit::predict(&id.reg, &id.base, &id.consistent.beta, &train).unwrap(),
    );
    let theirs = fit::rms(&test, &their_prediction(&robot, &test));
    eprintln!(
        "least squares {:.3} σ from the consistent set; {} Newton steps; link margins {:?}",
        id.ls_distance, id.consistent.newton_steps, id.consistent.margins
    );
    for j in 0..7 {
        eprintln!(
            "joint {}: fit RMS LS {:.3} consistent {:.3}; held-out LS {:.3} consistent {:.3} theirs {:.3} N·m",
            j + 1,
            fit_ls[j],
            fit_con[j],
            ls[j],
            con[j],
            theirs[j]
        );
    }
    assert!(id.consistent.margins.iter().all(|m| *m > 0.0));
    for j in 0..7 {
        assert!(
            con[j] <= theirs[j],
            "joint {}: {:.3} N·m against their {:.3} N·m",
            j + 1,
            con[j],
            theirs[j]
        );
    }
}
