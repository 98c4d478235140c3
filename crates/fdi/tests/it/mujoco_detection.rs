//! Detection and isolation on the MuJoCo logs (fixtures/logs/mujoco/, minted by
//! fixtures/logs/mint_mujoco.py): a world ftarm did not simulate — MuJoCo's URDF import, RK4
//! integrator and friction — monitored by the momentum observer with the robot file's model.
//!
//! - **Faults** (torque loss, stuck torque, encoder offset; UR5 and Panda). The monitor is fed
//!   the *commanded* torque, as on a real arm; the script also records the torque MuJoCo
//!   applied, so the fault torque Δτ = τ_true − τ_cmd of the faulty joint is known. Its effect
//!   first exceeds the threshold at the first sample where |Δτ_j| > h_j (the encoder offset: at
//!   the onset, where the logged q jumps by 0.05 rad ≫ the encoder threshold). The first alarm
//!   must come within 20 ms of that moment, on the faulty joint and the right channel (torque
//!   or encoder), and no alarm may come before the onset. Thresholds are calibrated on the four
//!   fault-free logs of the same world (the robot file's).
//! - **Fault-free** logs of each world — the robot file's, one with friction the model lacks,
//!   one with a payload it lacks — raise no alarm with thresholds calibrated on the three
//!   *other* fault-free logs of that world (leave one out).
//!
//! The figures (delay, joint, margins) are printed (`--nocapture`) and given in docs/fdi.md.

use ftarm_dynamics::{Model, TorqueModel};
use ftarm_fdi::{
    InputHold, InputLevel, MomentumAlarm, MomentumBound, MomentumChannel, MomentumMonitor,
    MomentumObserver, MomentumOptions, MomentumThresholds, MomentumUncertainty, PayloadBound,
    ReplaySummary, ThresholdOptions, calibrate_on_tables, replay, replay_samples,
};
use ftarm_kinematics::Robot;
use ftarm_log::columns::{ColumnMap, CsvSamples, read_csv};
use ftarm_log::{Budget, Table};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Observer gain [1/s]: a 10 ms time constant. A ramp-like fault (a stuck torque as the
/// command drifts away from it) is followed with a lag of up to 1/K, and the logs carry only
/// the CSV's rounding as noise, so a faster filter than the default 50 /s costs nothing here.
const GAIN: f64 = 100.0;
/// Detection budget [s] from the moment the fault's effect first exceeds the threshold.
const BUDGET_S: f64 = 0.020;
/// Smallest torque threshold [N·m]: above what ftarm's model is known to agree with MuJoCo's
/// world to (the commanded torque against ftarm's RNEA on the logged motion: max 3.3–3.8 mN·m
/// on the UR5, 8.6–8.7 on the Panda, crates/log/tests/it/mujoco.rs) and 100 × the CSV's 1e-4 N·m
/// rounding. Without it the calibrated thresholds are 0.2–0.5 mN·m, the residual's floor on
/// three seconds of other motion, which a fourth motion exceeds (printed by the test).
const FLOOR_TORQUE: f64 = 0.01;
/// Smallest encoder threshold [rad]: a fifth of one count of a 17-bit encoder (4.8e-5 rad),
/// 100 × the CSV's 1e-7 rad rounding; the channel's fault-free floor here (the trapezoid
/// error of integrating q̇, ∝ the jerk) is 0.2–8 µrad.
const FLOOR_ENCODER: f64 = 1e-5;

/// The calibration: the defaults (Gumbel fit of 0.1 s block maxima, 1 false alarm per
/// channel-hour, persistence 3, margin 10 %) with the floors above, or without them.
fn calibration(floors: bool) -> ThresholdOptions {
    let mut o = ThresholdOptions::default();
    if floors {
        o.floor_torque = FLOOR_TORQUE;
        o.floor_encoder = FLOOR_ENCODER;
    }
    o
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn meta(robot: &str) -> Value {
    let p = root().join(format!("fixtures/logs/mujoco/mujoco_{robot}.json"));
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

/// The robot file's model and its URDF's joint friction (the Panda's damping, none on the
/// UR5): the model the controller and the monitor have, not the world's.
fn observer(robot: &str) -> MomentumObserver {
    let (file, urdf) = match robot {
        "ur5" => ("ur5.json", "ur5_robot.urdf"),
        _ => ("panda.json", "panda.urdf"),
    };
    let dir = root().join("fixtures/robots");
    let model = Arc::new(Model::new(&Robot::from_file(dir.join(file)).unwrap()).unwrap());
    let torque = TorqueModel::from_file(&model, dir.join(urdf)).unwrap();
    // The script applies each command over the millisecond after its sample (zero-order hold).
    let opts = MomentumOptions::uniform(model.dof(), GAIN).with_input_hold(InputHold::ZeroOrder);
    MomentumObserver::new(model, torque, InputLevel::Torque, &opts).unwrap()
}

/// A log read with one of its column maps ("commanded" or "applied" torque as the input), in
/// the model's joint order.
fn table(robot: &str, obs: &MomentumObserver, case: &str, which: &str) -> Table {
    let path = root().join(format!("fixtures/logs/mujoco/{robot}_{case}.csv"));
    let map = ColumnMap::parse(&path, meta(robot)["columns"][which].as_str().unwrap()).unwrap();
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

fn calibrate(
    robot: &str,
    obs: &mut MomentumObserver,
    cases: &[String],
    floors: bool,
) -> MomentumThresholds {
    let tables: Vec<Table> = cases
        .iter()
        .map(|c| table(robot, obs, c, "commanded"))
        .collect();
    let refs: Vec<&Table> = tables.iter().collect();
    calibrate_on_tables(&refs, obs, &calibration(floors)).unwrap()
}

/// The replay's summary and the monitor's first decision with an alarm raised (when several
/// channels rise at one sample, the one furthest above its threshold: the isolated kind).
fn run(
    obs: &MomentumObserver,
    th: &MomentumThresholds,
    t: &Table,
) -> (ReplaySummary, Option<MomentumAlarm>) {
    let mut mon = MomentumMonitor::new(obs.clone(), &th.channels(), th.persistence).unwrap();
    let mut first = None;
    let s = replay(t, &mut mon, &mut |x| first = first.or(x.decision.raised)).unwrap();
    (s, first)
}

/// The first sample time at or after `onset` where |τ_true − τ_cmd| of joint `j` exceeds `h`.
fn effect_time(cmd: &Table, applied: &Table, j: usize, h: f64, onset: f64) -> f64 {
    (0..cmd.len())
        .find(|&k| {
            cmd.time()[k] >= onset - 1e-12
                && (applied.input(k).unwrap()[j] - cmd.input(k).unwrap()[j]).abs() > h
        })
        .map(|k| cmd.time()[k])
        .expect("the fault's effect exceeds the threshold")
}

fn fault_case(robot: &str, case: &str, obs: &mut MomentumObserver) -> Vec<String> {
    let m = meta(robot);
    let e = &m["logs"][format!("{robot}_{case}.csv")];
    let onset = e["onset"].as_f64().unwrap();
    let joint = obs
        .model()
        .joint_names()
        .iter()
        .position(|n| n == e["joint"].as_str().unwrap());
    let j = joint.unwrap();
    let healthy: Vec<String> = ["a", "b", "c", "d"]
        .iter()
        .map(|s| format!("nominal_{s}"))
        .collect();
    let th = calibrate(robot, obs, &healthy, true);
    let cmd = table(robot, obs, case, "commanded");
    let (channel, h, t_effect) = if case == "encoder_offset" {
        let h = th.encoder[j];
        assert!(
            e["offset"].as_f64().unwrap() > h,
            "{robot} {case}: offset under h"
        );
        (MomentumChannel::Encoder, h, onset)
    } else {
        let h = th.torque[j];
        let applied = table(robot, obs, case, "applied");
        (
            MomentumChannel::Torque,
            h,
            effect_time(&cmd, &applied, j, h, onset),
        )
    };
    let (s, first) = run(obs, &th, &cmd);
    let first = first.expect("an alarm");
    let delay = first.time - t_effect;
    let line = format!(
        "{robot} {case}: joint {} ({}) channel {:?}, h = {h:.4}, effect > h at {t_effect:.3} s, \
         alarm at {:.3} s (first exceeded {:.3} s): delay {:.1} ms, {:.1} ms under the budget; \
         |x|/h = {:.2} at the alarm; {} alarms in all, first later on another joint or channel: {}",
        j + 1,
        e["joint"].as_str().unwrap(),
        first.channel,
        first.time,
        first.first_exceeded,
        1e3 * delay,
        1e3 * (BUDGET_S - delay),
        first.ratio,
        s.alarms.len(),
        s.alarms
            .iter()
            .find(|a| a.joint != j || a.channel != channel)
            .filter(|a| a.time > first.time)
            .map_or("none".to_string(), |a| format!(
                "joint {} {:?} at {:.3} s",
                a.joint + 1,
                a.channel,
                a.time
            )),
    );
    eprintln!("{line}");
    let mut wrong = Vec::new();
    if first.time < onset - 1e-12 {
        wrong.push(format!("{robot} {case}: an alarm before the onset"));
    }
    if (first.joint, first.channel) != (j, channel) {
        wrong.push(format!(
            "{robot} {case}: isolated to the wrong joint or channel"
        ));
    }
    if delay > BUDGET_S + 1e-9 {
        wrong.push(format!("{robot} {case}: late"));
    }
    wrong
}

#[test]
fn each_injected_fault_is_detected_within_20_ms_of_its_effect_and_isolated() {
    let mut wrong = Vec::new();
    for robot in ["ur5", "panda"] {
        let mut obs = observer(robot);
        for case in ["torque_loss", "stuck_torque", "encoder_offset"] {
            wrong.extend(fault_case(robot, case, &mut obs));
        }
    }
    assert!(wrong.is_empty(), "{wrong:#?}");
}

/// Replays fault-free `case` with thresholds calibrated on the other three of its world; the
/// alarms it raised, if any.
fn fault_free_case(
    robot: &str,
    world: &str,
    test: &str,
    obs: &mut MomentumObserver,
) -> Option<String> {
    let others: Vec<String> = ["a", "b", "c", "d"]
        .iter()
        .filter(|s| **s != test)
        .map(|s| format!("{world}_{s}"))
        .collect();
    let case = format!("{world}_{test}");
    let log = table(robot, obs, &case, "commanded");
    let bare = calibrate(robot, obs, &others, false);
    let (s0, _) = run(obs, &bare, &log);
    let th = calibrate(robot, obs, &others, true);
    let (s, _) = run(obs, &th, &log);
    let arg = |v: &[f64]| {
        v.iter()
            .enumerate()
            .fold((0, 0.0f64), |b, (j, &x)| if x > b.1 { (j, x) } else { b })
    };
    let (jt, rt) = arg(&s.peak_torque_ratio);
    let (je, re) = arg(&s.peak_encoder_ratio);
    eprintln!(
        "{robot} {case}: calibrated on {others:?}: peak |r|/h {rt:.2} (joint {}), peak |e|/h \
         {re:.2} (joint {}); torque thresholds {:.3?} N·m, encoder {:?} rad; {} alarms (without \
         the floors: {}, peak ratios {:.2}, {:.2})",
        jt + 1,
        je + 1,
        th.torque,
        th.encoder
            .iter()
            .map(|x| format!("{x:.1e}"))
            .collect::<Vec<_>>(),
        s.alarms.len(),
        s0.alarms.len(),
        s0.peak_torque_ratio.iter().copied().fold(0.0, f64::max),
        s0.peak_encoder_ratio.iter().copied().fold(0.0, f64::max),
    );
    (!s.alarms.is_empty()).then(|| format!("{robot} {case}: {:?}", s.alarms))
}

#[test]
fn fault_free_logs_raise_no_alarm_with_thresholds_from_the_other_logs_of_their_world() {
    let mut wrong = Vec::new();
    for robot in ["ur5", "panda"] {
        let mut obs = observer(robot);
        for world in ["nominal", "friction", "payload"] {
            for test in ["a", "b", "c", "d"] {
                wrong.extend(fault_free_case(robot, world, test, &mut obs));
            }
        }
    }
    assert!(wrong.is_empty(), "{wrong:#?}");
}

#[test]
fn the_streamed_replay_equals_the_table_replay() {
    // The same fault log read whole and replayed, or streamed row by row from the file with
    // the joints selected by name: the same alarms and peaks to the bit.
    let mut obs = observer("panda");
    let healthy: Vec<String> = ["a", "b"].iter().map(|s| format!("nominal_{s}")).collect();
    let mut topts = calibration(true);
    topts.min_blocks = 10;
    let tables: Vec<Table> = healthy
        .iter()
        .map(|c| table("panda", &obs, c, "commanded"))
        .collect();
    let refs: Vec<&Table> = tables.iter().collect();
    let th = calibrate_on_tables(&refs, &mut obs, &topts).unwrap();
    let t = table("panda", &obs, "stuck_torque", "commanded");
    let (whole, _) = run(&obs, &th, &t);
    let path = root().join("fixtures/logs/mujoco/panda_stuck_torque.csv");
    let map = ColumnMap::parse(
        &path,
        meta("panda")["columns"]["commanded"].as_str().unwrap(),
    )
    .unwrap();
    let names: Vec<&str> = obs
        .model()
        .joint_names()
        .iter()
        .map(String::as_str)
        .collect();
    let mut src = CsvSamples::open(&path, &map)
        .unwrap()
        .select(&Default::default(), &names)
        .unwrap();
    let mut mon = MomentumMonitor::new(obs.clone(), &th.channels(), th.persistence).unwrap();
    let streamed = replay_samples(&mut src, &mut mon, &mut |_| {}).unwrap();
    assert_eq!(streamed, whole);
    assert!(!whole.alarms.is_empty());
}

/// Each joint's `<limit effort>` in the robot's URDF [N·m], in the model's joint order.
fn effort_limits(robot: &str) -> Vec<f64> {
    match robot {
        "ur5" => vec![150.0, 150.0, 150.0, 28.0, 28.0, 28.0],
        _ => vec![87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0],
    }
}

/// The uncertainty a user would state for these worlds, from their description alone, not
/// from their logs: joint friction the robot file may lack of up to 1 % of each effort limit
/// (Coulomb, N·m) and 2 % per rad/s (viscous), and a payload of up to 2 kg (UR5) or 1 kg
/// (Panda), a solid sphere of radius 4 cm, centred 10 cm out along the flange body's z axis.
/// The mint script asks MuJoCo for the payload body at 5 cm and records 5 cm in the logs'
/// metadata, but MuJoCo's compiled model, which the logs came from, holds its centre at 10 cm:
/// the flange body's inertial, fused with the payload's, gives (m·c − m₀·c₀)/(m − m₀) =
/// (0, 0, 0.100) m for both arms (mujoco 4.2.0, `world(robot, "payload_a")` of
/// fixtures/logs/mint_mujoco.py). With 5 cm the bound covers half of the payload's torque on
/// the wrists and the test fails, as it should.
fn stated_uncertainty(robot: &str) -> MomentumUncertainty {
    let lim = effort_limits(robot);
    MomentumUncertainty {
        coulomb_nm: lim.iter().map(|l| 0.01 * l).collect(),
        viscous_nms: lim.iter().map(|l| 0.02 * l).collect(),
        payload: Some(PayloadBound {
            mass_kg: if robot == "ur5" { 2.0 } else { 1.0 },
            offset_m: [0.0, 0.0, 0.10],
            radius_m: 0.04,
        }),
    }
}

/// The mismatched logs (friction, payload) and the nominal ones, monitored with no calibration
/// on any log: torque thresholds at the floor (0.01 N·m, the model's known gap to MuJoCo's
/// world) plus the adaptive bound of the stated uncertainty, encoder thresholds at theirs.
/// None alarms. The fault logs are replayed the same way and their first alarm printed (the
/// bound is wide where the stated payload and friction could act, so it costs sensitivity;
/// the figures are in docs/fdi.md).
#[test]
fn the_mismatched_logs_stay_quiet_with_the_adaptive_bound_of_the_stated_uncertainty() {
    let mut wrong = Vec::new();
    for robot in ["ur5", "panda"] {
        let obs = observer(robot);
        let n = obs.dof();
        // The stated friction is the world's added friction (the script's own figures).
        let e = &meta(robot)["logs"][format!("{robot}_friction_a.csv")];
        let unc = stated_uncertainty(robot);
        for (j, c) in unc.coulomb_nm.iter().enumerate() {
            assert!(
                (c - e["coulomb"][j].as_f64().unwrap()).abs() < 1e-9,
                "{robot}"
            );
        }
        let file = if robot == "ur5" {
            "ur5.json"
        } else {
            "panda.json"
        };
        let r = Robot::from_file(root().join("fixtures/robots").join(file)).unwrap();
        let bound = MomentumBound::new(&r, &unc, &vec![GAIN; n]).unwrap();
        let th: Vec<f64> = (0..2 * n)
            .map(|c| if c < n { FLOOR_TORQUE } else { FLOOR_ENCODER })
            .collect();
        let mon = MomentumMonitor::new(obs.clone(), &th, 3)
            .unwrap()
            .with_bound(bound)
            .unwrap();
        let mut cases: Vec<String> = ["nominal", "friction", "payload"]
            .iter()
            .flat_map(|w| ["a", "b", "c", "d"].map(|s| format!("{w}_{s}")))
            .collect();
        cases.extend(["torque_loss", "stuck_torque", "encoder_offset"].map(String::from));
        for case in &cases {
            let log = table(robot, &obs, case, "commanded");
            let mut m = mon.clone();
            let mut peak_beta = 0.0f64;
            let s = replay(&log, &mut m, &mut |_| {}).unwrap();
            if let Some(b) = m.bound() {
                peak_beta = b.beta().iter().copied().fold(0.0, f64::max);
            }
            let first = s.alarms.first();
            eprintln!(
                "{robot} {case}: peak |r|/h (before the bound) {:.2}, largest β at the end \
                 {peak_beta:.3} N·m; first alarm {}",
                s.peak_torque_ratio.iter().copied().fold(0.0, f64::max),
                first.map_or("none".into(), |a| format!(
                    "joint {} {:?} at {:.3} s",
                    a.joint + 1,
                    a.channel,
                    a.time
                )),
            );
            let fault_free =
                !["torque_loss", "stuck_torque", "encoder_offset"].contains(&case.as_str());
            if fault_free && !s.alarms.is_empty() {
                wrong.push(format!("{robot} {case}: {:?}", s.alarms));
            }
        }
    }
    assert!(wrong.is_empty(), "{wrong:#?}");
}
