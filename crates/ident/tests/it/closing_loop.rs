//! Closing the loop: monitor thresholds calibrated with the identified model are smaller than
//! with the robot file's model, on the same healthy data, and a fault between the two is then
//! detected.
//!
//! The world is MuJoCo's Panda of fixtures/ident/ (fixtures/ident/mint_mujoco_ident.py): the
//! URDF's links plus armature, viscous and Coulomb friction that the robot file
//! (fixtures/robots/panda.json, its URDF's damping 0.003 N·m·s/rad and nothing else) lacks.
//!
//! 1. Identify on the 20-s excitation log with seeded torque noise (σ 0.05 N·m, so that the
//!    identified model is not the world's by construction): the consistent fit's links go into
//!    a robot file ([`identify::identified_robot`]), its per-joint viscous, Coulomb and
//!    armature into a torque model.
//! 2. Calibrate the momentum observer's thresholds (fdi's defaults: Gumbel fit of 0.1-s block
//!    maxima, 1 false alarm per channel-hour; a 10 mN·m floor, one encoder count) on the
//!    healthy 3-s, 1-kHz log `panda_monitor_a` with each model, each torque threshold then
//!    raised by what a velocity reversal can add with that model's Coulomb level
//!    ([`reversal_allowance`]: without it, monitor_b's reversals of joints 5 and 7 at 1.18 and
//!    1.51 s, sampled at other phases than monitor_a's, raise false alarms).
//! 3. On the other healthy log, `panda_monitor_b` (another motion), the identified model's
//!    monitor raises no alarm; with an actuator fault injected there — joint 2 applies Δ more
//!    than commanded from 1.5 s, Δ between the two models' thresholds — it raises one on
//!    joint 2 within 50 ms, while the robot file's thresholds are above Δ.

use ftarm_dynamics::{JointTorqueFile, Model, TorqueModel, TorqueModelFile};
use ftarm_fdi::{
    InputHold, InputLevel, MomentumAlarm, MomentumMonitor, MomentumObserver, MomentumOptions,
    MomentumThresholds, ThresholdOptions, calibrate_on_tables, replay,
};
use ftarm_ident::estimate::Weighting;
use ftarm_ident::fit::{self, Log, Prepare, Signals};
use ftarm_ident::identify::{self, Options};
use ftarm_ident::{Columns, LINK_PARAMETERS};
use ftarm_kinematics::Robot;
use ftarm_log::columns::{ColumnMap, read_csv};
use ftarm_log::{Budget, Table};
use nalgebra::DVector;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::sync::Arc;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn dir() -> PathBuf {
    root().join("fixtures/ident/mujoco")
}

fn meta() -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir().join("mujoco_ident.json")).unwrap())
        .unwrap()
}

/// Observer gain [1/s] (fdi's MuJoCo tests use 100: the logs carry no sensor noise).
const GAIN: f64 = 100.0;
/// The injected actuator fault's onset [s] and its joint (0-based).
const ONSET: f64 = 1.5;
const JOINT: usize = 1;

const COLUMNS: Columns = Columns {
    viscous: true,
    coulomb: true,
    offset: false,
    armature: true,
};

/// The identified robot and the per-joint (viscous, Coulomb, armature) of the consistent fit.
fn identified(robot: &Robot) -> (Robot, Vec<[f64; 3]>) {
    let text = std::fs::read_to_string(dir().join("panda_excite.csv")).unwrap();
    let n = robot.dof();
    let (mut time, mut sig) = (vec![], vec![vec![]; 4]);
    for line in text.lines().skip(1) {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        time.push(v[0]);
        for (s, out) in sig.iter_mut().enumerate() {
            out.extend_from_slice(&v[1 + s * n..1 + (s + 1) * n]);
        }
    }
    let mut rng = ChaCha8Rng::seed_from_u64(22);
    let noise = Normal::new(0.0, 0.05).unwrap();
    let tau: Vec<f64> = sig[3].iter().map(|t| t + noise.sample(&mut rng)).collect();
    let log = Log {
        n,
        time: &time,
        q: &sig[0],
        qd: Some(&sig[1]),
        qdd: Some(&sig[2]),
        tau: &tau,
    };
    let prep = Prepare {
        signals: Signals::Logged,
        trim_s: 0.0,
        decimate: 1,
        ..Prepare::default()
    };
    let samples = fit::prepare(&log, &prep).unwrap();
    let opts = Options {
        columns: COLUMNS,
        weighting: Weighting::JointVariance,
        ..Options::default()
    };
    let id = identify::identify(robot, &samples, &opts).unwrap();
    let pi: &DVector<f64> = &id.consistent.pi;
    let file = identify::identified_robot(robot, &id.reg, pi, "identified (test)").unwrap();
    let joints = (0..n)
        .map(|j| {
            let c = n * LINK_PARAMETERS + 3 * j;
            [pi[c], pi[c + 1], pi[c + 2]]
        })
        .collect();
    (Robot::new(file).unwrap(), joints)
}

fn observer(model: Arc<Model>, torque: TorqueModel) -> MomentumObserver {
    // The script holds each torque over the millisecond after its sample.
    let opts = MomentumOptions::uniform(model.dof(), GAIN).with_input_hold(InputHold::ZeroOrder);
    MomentumObserver::new(model, torque, InputLevel::Torque, &opts).unwrap()
}

/// The robot file's observer: panda.json and its URDF's joint damping.
fn nominal(robot: &Robot) -> MomentumObserver {
    let model = Arc::new(Model::new(robot).unwrap());
    let torque = TorqueModel::from_file(&model, root().join("fixtures/robots/panda.urdf")).unwrap();
    observer(model, torque)
}

/// The identified observer: identified links, friction and armature.
fn identified_observer(robot: &Robot, joints: &[[f64; 3]]) -> MomentumObserver {
    let model = Arc::new(Model::new(robot).unwrap());
    let mut file = TorqueModelFile::default();
    for (name, [fv, fc, ia]) in model.joint_names().iter().zip(joints) {
        let mut j = JointTorqueFile {
            armature: *ia,
            ..Default::default()
        };
        j.friction.viscous = *fv;
        j.friction.coulomb = *fc;
        file.joints.insert(name.clone(), j);
    }
    let torque = TorqueModel::from_parsed(&model, "identified", &file).unwrap();
    observer(model, torque)
}

/// A monitor log, the drive on `fault`'s joint applying Δ more than logged from [`ONSET`].
fn table(obs: &MomentumObserver, name: &str, fault: Option<f64>) -> Table {
    let src = dir().join(name);
    let text = std::fs::read_to_string(&src).unwrap();
    let n = obs.model().dof();
    let path = match fault {
        None => src,
        Some(delta) => {
            let mut out = String::new();
            for (k, line) in text.lines().enumerate() {
                let mut v: Vec<String> = line.split(',').map(str::to_owned).collect();
                if k > 0 && v[0].parse::<f64>().unwrap() >= ONSET - 1e-9 {
                    let c = 1 + 2 * n + JOINT;
                    v[c] = format!("{:.9}", v[c].parse::<f64>().unwrap() - delta);
                }
                out.push_str(&v.join(","));
                out.push('\n');
            }
            let p = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("fault_{name}"));
            std::fs::write(&p, out).unwrap();
            p
        }
    };
    let map = ColumnMap::parse(&path, meta()["monitor"]["columns"].as_str().unwrap()).unwrap();
    let names: Vec<&str> = obs
        .model()
        .joint_names()
        .iter()
        .map(String::as_str)
        .collect();
    read_csv(&path, &map, Budget::default())
        .unwrap()
        .select(&path, &Default::default(), &names)
        .unwrap()
}

/// One count of a 17-bit joint-side encoder [rad]: the encoder channel's floor. The channel
/// sums q_k − q_{k−1} − dt·(q̇_k + q̇_{k−1})/2 with weights λ^i, so a rounding δ_k of each
/// logged q (|δ| ≤ half a count) leaves δ_k − (1 − λ)·Σ λ^(i−1)·δ_(k−i) in it, up to one count:
/// a real arm's encoder sets that floor, which these unquantised simulated logs lack. (The
/// Panda's robot file states no encoder; 17 bits is the assumption, as in fdi's MuJoCo tests.)
const ENCODER_COUNT: f64 = std::f64::consts::TAU / 131_072.0;

/// fdi's defaults with a 10 mN·m floor on the torque thresholds, as fdi's MuJoCo tests have
/// (crates/fdi/tests/mujoco_detection.rs), and one encoder count on the encoder channels;
/// then each torque threshold raised by the model's own Coulomb allowance
/// ([`reversal_allowance`]).
fn calibrate(obs: &mut MomentumObserver, coulomb: &[f64]) -> MomentumThresholds {
    let t = table(obs, "panda_monitor_a.csv", None);
    let opts = ThresholdOptions {
        floor_torque: 0.01,
        floor_encoder: ENCODER_COUNT,
        ..ThresholdOptions::default()
    };
    let mut th = calibrate_on_tables(&[&t], obs, &opts).unwrap();
    let dt = t.time()[1] - t.time()[0];
    for (h, fc) in th.torque.iter_mut().zip(coulomb) {
        *h += (1.0 + opts.margin) * reversal_allowance(*fc, GAIN, dt, opts.persistence);
    }
    th
}

/// What a velocity reversal can add to a torque channel of a model with Coulomb level `fc`
/// [N·m], observer gain `gain` [1/s], sample period `dt` [s], persistence `p` samples:
/// 2·fc·(1 − e^(−gain·p·dt)).
///
/// The observer integrates the friction by the trapezoid of its values at the samples,
/// ∓fc·sign(q̇_k); the world's friction follows the continuous q̇. Across a reversal, and
/// while a joint whose net torque is below fc chatters about zero velocity, the two differ by
/// up to 2·fc in a step's mean. The residual, a first-order filter of that error with time
/// constant 1/gain, grows from it by at most 2·fc·(1 − e^(−gain·p·dt)) over the p samples an
/// alarm needs (a longer chatter could exceed it: the allowance covers reversals that settle
/// within the persistence window). One motion's calibration sees a reversal only where it
/// happens and at whatever phase it takes between two samples (monitor_a's joint 6 never
/// reverses, joint 7 once); the allowance does not depend on that luck.
fn reversal_allowance(fc: f64, gain: f64, dt: f64, p: usize) -> f64 {
    2.0 * fc * (1.0 - (-gain * p as f64 * dt).exp())
}

fn alarms(obs: &MomentumObserver, th: &MomentumThresholds, t: &Table) -> Vec<MomentumAlarm> {
    peaks(obs, th, t).0
}

/// The alarms, and per channel (torque channels, then encoder channels) the largest |x| and
/// its time.
fn peaks(
    obs: &MomentumObserver,
    th: &MomentumThresholds,
    t: &Table,
) -> (Vec<MomentumAlarm>, Vec<(f64, f64)>) {
    let mut mon = MomentumMonitor::new(obs.clone(), &th.channels(), th.persistence).unwrap();
    let mut top = vec![(0.0f64, 0.0f64); 2 * th.torque.len()];
    let sum = replay(t, &mut mon, &mut |s| {
        for (c, x) in s.residual.iter().chain(s.encoder).enumerate() {
            if x.abs() > top[c].0 {
                top[c] = (x.abs(), s.t);
            }
        }
    })
    .unwrap();
    (sum.alarms, top)
}

#[test]
fn the_identified_model_gives_smaller_thresholds_and_still_detects() {
    let robot = Robot::from_file(root().join("fixtures/robots/panda.json")).unwrap();
    let (id_robot, joints) = identified(&robot);
    let mut nom = nominal(&robot);
    let mut ide = identified_observer(&id_robot, &joints);
    // The robot file's model has no Coulomb friction: no allowance.
    let coulomb: Vec<f64> = joints.iter().map(|j| j[1]).collect();
    let h_nom = calibrate(&mut nom, &vec![0.0; robot.dof()]);
    let h_id = calibrate(&mut ide, &coulomb);
    for j in 0..robot.dof() {
        eprintln!(
            "joint {}: torque threshold {:.4} N·m with the robot file's model, {:.4} with the \
             identified one ({:.1}× smaller)",
            j + 1,
            h_nom.torque[j],
            h_id.torque[j],
            h_nom.torque[j] / h_id.torque[j]
        );
        assert!(h_id.torque[j] < h_nom.torque[j], "joint {}", j + 1);
    }
    // Healthy, another motion: no alarm with the identified model.
    let (healthy, top) = peaks(&ide, &h_id, &table(&ide, "panda_monitor_b.csv", None));
    let (_, top_a) = peaks(&ide, &h_id, &table(&ide, "panda_monitor_a.csv", None));
    let n = robot.dof();
    for j in 0..n {
        eprintln!(
            "joint {}: identified, torque threshold {:.4}, peak |r| a {:.4} b {:.4} at {:.3} s; \
             encoder threshold {:.3e}, peak |e| a {:.3e} b {:.3e} at {:.3} s",
            j + 1,
            h_id.torque[j],
            top_a[j].0,
            top[j].0,
            top[j].1,
            h_id.encoder[j],
            top_a[n + j].0,
            top[n + j].0,
            top[n + j].1
        );
    }
    eprintln!("identified joint terms (fv, fc, Ia): {joints:?}");
    assert!(healthy.is_empty(), "false alarms {healthy:?}");
    // A fault between the two thresholds.
    let delta = (h_nom.torque[JOINT] * h_id.torque[JOINT]).sqrt();
    assert!(delta > h_id.torque[JOINT] && delta < h_nom.torque[JOINT]);
    let faulty = table(&ide, "panda_monitor_b.csv", Some(delta));
    let first = alarms(&ide, &h_id, &faulty)
        .into_iter()
        .next()
        .expect("an alarm");
    eprintln!(
        "Δ = {delta:.4} N·m on joint {} from {ONSET} s: first alarm joint {} {:?} at {:.3} s",
        JOINT + 1,
        first.joint + 1,
        first.channel,
        first.time
    );
    assert!(first.joint == JOINT && first.time >= ONSET && first.time < ONSET + 0.05);
}
