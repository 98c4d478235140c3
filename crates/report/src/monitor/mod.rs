//! The `monitor` command as a library: a recorded log of a real arm through the momentum
//! monitor ([`ftarm_fdi::MomentumMonitor`]), and the calibration of its thresholds from
//! fault-free logs ([`calibrate`]).
//!
//! [`run_monitor`] reads one log ([`source`]: UR RTDE, ROS 2 bag, Franka, CSV), puts its
//! joints in the model's order by name, replays it sample by sample and returns, in memory,
//! the files the command writes whole or not at all ([`crate::writer::write_set`]):
//!
//! - `alarms.csv`: time, first exceedance, joint, channel (the isolated kind: a torque on that
//!   joint the model does not explain, or an encoder disagreeing with its velocity), ratio;
//! - `residuals.csv`: t, r_j [N·m], e_j [rad] per joint, whether an alarm is up (one row in
//!   `csv_every`);
//! - `residuals.svg`, `encoder.svg`: each joint's channel against ±threshold, alarms marked;
//! - `summary.json`: the log (samples, span, sampling, first and last sample as read), the
//!   model, the thresholds and where they came from, the alarms, per channel RMS and peak.
//!
//! Without a thresholds file the residuals are computed and plotted, and no alarm is raised
//! (the summary says so): a first look at a log before [`calibrate`].
//!
//! **Memory.** The log's table is held (the readers return one table, bounded by their sample
//! budget, 4 M samples by default: 8·(1 + 3n) bytes a sample); the residuals CSV is held as
//! text until it is written (about 20 bytes a value: `csv_every` thins it); the plots hold at
//! most [`crate::series::MAX_PLOT_POINTS`] points per curve, and the alarms list. No residual
//! is kept per sample otherwise. [`calibrate`] reads its logs one at a time and keeps block
//! maxima only.
//!
//! ```
//! use ftarm_report::monitor::{LogSource, MonitorConfig, run_monitor};
//! use ftarm_log::InputKind;
//!
//! let root = ftarm_report::repo_root();
//! let robot_path = root.join("fixtures/robots/ur5.json");
//! let robot = ftarm_kinematics::Robot::from_file(&robot_path)?;
//! // A UR RTDE recording (ur_rtde's recorder), its target moment as the input torque.
//! let src = LogSource {
//!     path: root.join("fixtures/logs/ur_rtde_recording.csv"),
//!     input: Some(InputKind::Torque),
//!     ..Default::default()
//! };
//! let run = run_monitor(&robot, &robot_path, &src, &MonitorConfig::default())?;
//! assert_eq!(run.summary.samples, 39);
//! assert!(run.summary.alarms.is_empty()); // no thresholds given: residuals only
//! assert!(run.files.iter().any(|(name, _)| name == "residuals.svg"));
//! # Ok::<(), ftarm_report::ReportError>(())
//! ```

mod arm;
mod calib;
mod record;
pub mod source;

pub use arm::MonitoredArm;
pub use calib::{CalibrationRun, LimitLine, calibrate};
pub use source::{LogFormat, LogSource, joint_map, parse_input, read_log};

use crate::error::{Context, Result, bail};
use ftarm_fdi::momentum::{DEFAULT_ENCODER_HORIZON_S, DEFAULT_GAIN_PER_S};
use ftarm_fdi::{
    InputHold, InputLevel, MomentumAlarm, MomentumChannel, MomentumMonitor, MomentumOptions,
    MomentumThresholds, replay,
};
use ftarm_kinematics::Robot;
use ftarm_log::Table;
use record::{Recorded, Recorder, channel_plot};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// How the monitor is run.
#[derive(Debug, Clone)]
pub struct MonitorConfig {
    /// Torque-model file (friction, armature, drive gains; JSON or URDF), if any.
    pub torque_model: Option<PathBuf>,
    /// Thresholds file (`monitor calibrate`); `None`: residuals only, no alarm.
    pub thresholds: Option<PathBuf>,
    /// Observer gain K [1/s] on every joint when no thresholds file gives the observer.
    pub gain_per_s: f64,
    /// One residuals-CSV row in this many samples (≥ 1).
    pub csv_every: usize,
}

impl Default for MonitorConfig {
    fn default() -> Self {
        Self {
            torque_model: None,
            thresholds: None,
            gain_per_s: DEFAULT_GAIN_PER_S,
            csv_every: 1,
        }
    }
}

/// One sample as read from the log (after the name map and reordering).
#[derive(Debug, Clone, Serialize)]
pub struct SampleRead {
    /// Row of the table, from 0.
    pub index: usize,
    /// Time [s].
    pub t: f64,
    /// q [rad].
    pub q: Vec<f64>,
    /// q̇ [rad/s].
    pub qd: Option<Vec<f64>>,
    /// The input, in its unit.
    pub input: Option<Vec<f64>>,
}

/// The summary of a monitor run (`summary.json`).
#[derive(Debug, Clone, Serialize)]
pub struct MonitorSummary {
    /// The log.
    pub log: String,
    /// Its format.
    pub format: LogFormat,
    /// The robot file.
    pub robot: String,
    /// The model's joints, the order of every per-joint list.
    pub joints: Vec<String>,
    /// The input level, and its unit.
    pub input: InputLevel,
    /// The input's unit.
    pub input_unit: String,
    /// What the joint side (friction, armature) came from.
    pub torque_model: String,
    /// Samples replayed.
    pub samples: usize,
    /// Exact repeats the reader dropped.
    pub repeats_dropped: usize,
    /// First to last time [s].
    pub duration_s: f64,
    /// Smallest and largest sampling interval [s].
    pub dt_range_s: [f64; 2],
    /// The first and the last sample as read.
    pub first_last: [SampleRead; 2],
    /// The thresholds file, or `None` (residuals only).
    pub thresholds_file: Option<String>,
    /// Torque thresholds [N·m] and encoder thresholds [rad] per joint, if any.
    pub thresholds: Option<[Vec<f64>; 2]>,
    /// Observer gains K [1/s] and encoder horizon [s].
    pub observer: MomentumOptions,
    /// Persistence [samples], if thresholds are given.
    pub persistence: Option<usize>,
    /// Every alarm, in time order.
    pub alarms: Vec<MomentumAlarm>,
    /// RMS of r_j [N·m] per joint.
    pub residual_rms: Vec<f64>,
    /// Largest |r_j| [N·m] per joint.
    pub residual_peak: Vec<f64>,
    /// RMS of e_j [rad] per joint.
    pub encoder_rms: Vec<f64>,
    /// Largest |e_j| [rad] per joint.
    pub encoder_peak: Vec<f64>,
    /// Residuals CSV: one row in this many samples.
    pub csv_every: usize,
    /// The files written.
    pub files: Vec<String>,
}

/// What [`run_monitor`] returns: the summary, the files, a few lines for the terminal.
#[derive(Debug, Clone)]
pub struct MonitorRun {
    /// The summary (also `summary.json` in `files`).
    pub summary: MonitorSummary,
    /// Relative path and bytes of each file, for [`crate::writer::write_set`].
    pub files: Vec<(String, Vec<u8>)>,
    /// Headline lines.
    pub headline: Vec<String>,
}

/// Reads the thresholds file and checks it fits the model and the log's level.
fn load_thresholds(
    path: &Path,
    joints: &[String],
    level: InputLevel,
) -> Result<MomentumThresholds> {
    let th =
        MomentumThresholds::read(path).with_context(|| format!("thresholds {}", path.display()))?;
    if th.joints != joints {
        bail!(
            "thresholds {}: its joints [{}] are not the model's [{}]",
            path.display(),
            th.joints.join(", "),
            joints.join(", ")
        );
    }
    if th.input != level {
        bail!(
            "thresholds {}: calibrated on {:?} inputs, but the log's input is a {level:?}",
            path.display(),
            th.input
        );
    }
    Ok(th)
}

/// Replays `table` through the observer (and the monitor, with thresholds) into `rec`.
fn replay_into(
    arm: &MonitoredArm,
    table: &Table,
    level: InputLevel,
    th: Option<&MomentumThresholds>,
    opts: &MomentumOptions,
    rec: &mut Recorder,
) -> Result<Vec<MomentumAlarm>> {
    let obs = arm.observer(level, opts)?;
    let Some(th) = th else {
        let mut obs = obs;
        ftarm_fdi::replay::check_table(table, &obs)?;
        for k in 0..table.len() {
            let (qd, u) = (table.qd(k), table.input(k));
            let (Some(qd), Some(u)) = (qd, u) else {
                bail!("log row {k}: no q̇ or input")
            };
            obs.step(table.time()[k], table.q(k), qd, u)
                .with_context(|| format!("log row {k}"))?;
            rec.push(table.time()[k], obs.residual(), obs.encoder(), false);
        }
        return Ok(Vec::new());
    };
    let mut mon = MomentumMonitor::new(obs, &th.channels(), th.persistence)?;
    let summary = replay(table, &mut mon, &mut |s: &ftarm_fdi::ReplaySample<'_>| {
        rec.push(s.t, s.residual, s.encoder, s.decision.alarm_up)
    })?;
    Ok(summary.alarms)
}

fn sample_read(table: &Table, k: usize) -> SampleRead {
    SampleRead {
        index: k,
        t: table.time()[k],
        q: table.q(k).to_vec(),
        qd: table.qd(k).map(<[f64]>::to_vec),
        input: table.input(k).map(<[f64]>::to_vec),
    }
}

/// Runs the monitor on one log (module docs). Nothing is written: the files are returned.
pub fn run_monitor(
    robot: &Robot,
    robot_path: &Path,
    src: &LogSource,
    cfg: &MonitorConfig,
) -> Result<MonitorRun> {
    let arm = MonitoredArm::new(robot, robot_path, cfg.torque_model.as_deref())?;
    let (table, format) = read_log(src, arm.joints())?;
    let level = arm::level_of(table.input_kind(), &src.path)?;
    let th = match &cfg.thresholds {
        Some(p) => Some(load_thresholds(p, arm.joints(), level)?),
        None => None,
    };
    let opts = match &th {
        Some(t) => t.observer.clone(),
        None => MomentumOptions {
            gain_per_s: vec![cfg.gain_per_s; arm.joints().len()],
            encoder_horizon_s: DEFAULT_ENCODER_HORIZON_S,
            // A measured torque is a sampled signal: the trapezoid rule between samples.
            input_hold: InputHold::Linear,
        },
    };
    let mut rec = Recorder::new(arm.joints(), table.len(), cfg.csv_every)?;
    let alarms = replay_into(&arm, &table, level, th.as_ref(), &opts, &mut rec)
        .with_context(|| format!("{}", src.path.display()))?;
    let recorded = rec.finish()?;
    let summary = summarise(
        robot_path,
        src,
        cfg,
        &arm,
        &table,
        format,
        th.as_ref(),
        opts,
        alarms,
        &recorded,
    );
    let files = monitor_files(&summary, th.as_ref(), recorded)?;
    let headline = headline(&summary);
    Ok(MonitorRun {
        summary,
        files,
        headline,
    })
}

fn summarise(
    robot_path: &Path,
    src: &LogSource,
    cfg: &MonitorConfig,
    arm: &MonitoredArm,
    table: &Table,
    format: LogFormat,
    th: Option<&MomentumThresholds>,
    observer: MomentumOptions,
    alarms: Vec<MomentumAlarm>,
    rec: &Recorded,
) -> MonitorSummary {
    let n = arm.joints().len();
    let t = table.time();
    let dt = t.windows(2).map(|w| w[1] - w[0]);
    let dt_range_s = [
        dt.clone().fold(f64::INFINITY, f64::min),
        dt.fold(0.0, f64::max),
    ];
    let kind = table.input_kind();
    MonitorSummary {
        log: src.path.display().to_string(),
        format,
        robot: robot_path.display().to_string(),
        joints: arm.joints().to_vec(),
        input: arm::level_of(kind, &src.path).unwrap_or(InputLevel::Torque),
        input_unit: kind.map_or("", |k| k.unit()).to_string(),
        torque_model: arm.torque_source.clone(),
        samples: table.len(),
        repeats_dropped: table.repeats_dropped(),
        duration_s: t[t.len() - 1] - t[0],
        dt_range_s,
        first_last: [sample_read(table, 0), sample_read(table, table.len() - 1)],
        thresholds_file: cfg.thresholds.as_ref().map(|p| p.display().to_string()),
        thresholds: th.map(|t| [t.torque.clone(), t.encoder.clone()]),
        observer,
        persistence: th.map(|t| t.persistence),
        alarms,
        residual_rms: rec.rms[..n].to_vec(),
        residual_peak: rec.peak[..n].to_vec(),
        encoder_rms: rec.rms[n..].to_vec(),
        encoder_peak: rec.peak[n..].to_vec(),
        csv_every: cfg.csv_every.max(1),
        files: Vec::new(),
    }
}

/// The alarms CSV: one row per alarm.
fn alarms_csv(joints: &[String], alarms: &[MomentumAlarm]) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "time [s]",
        "first_exceeded [s]",
        "joint",
        "joint_name",
        "channel",
        "isolated",
        "ratio",
    ])?;
    for a in alarms {
        let (channel, isolated) = match a.channel {
            MomentumChannel::Torque => (
                "torque",
                "unexplained joint torque (actuator fault, collision or model error)",
            ),
            MomentumChannel::Encoder => (
                "encoder",
                "encoder fault (q disagrees with the integrated q̇)",
            ),
        };
        w.write_record([
            a.time.to_string(),
            a.first_exceeded.to_string(),
            (a.joint + 1).to_string(),
            joints[a.joint].clone(),
            channel.to_string(),
            isolated.to_string(),
            a.ratio.to_string(),
        ])?;
    }
    w.into_inner()
        .map_err(|e| crate::error::ReportError::Io(e.into_error()))
        .context("finishing the alarms CSV")
}

fn monitor_files(
    summary: &MonitorSummary,
    th: Option<&MomentumThresholds>,
    rec: Recorded,
) -> Result<Vec<(String, Vec<u8>)>> {
    let n = summary.joints.len();
    let (js, al) = (&summary.joints, &summary.alarms);
    let torque = channel_plot(
        "Momentum residual r against its thresholds",
        js,
        &rec.curves[..n],
        th.map(|t| t.torque.as_slice()),
        al,
        MomentumChannel::Torque,
    )?;
    let encoder = channel_plot(
        "Encoder consistency e against its thresholds",
        js,
        &rec.curves[n..],
        th.map(|t| t.encoder.as_slice()),
        al,
        MomentumChannel::Encoder,
    )?;
    let mut files = vec![
        ("alarms.csv".to_string(), alarms_csv(js, al)?),
        ("residuals.csv".to_string(), rec.csv),
        ("residuals.svg".to_string(), torque.into_bytes()),
        ("encoder.svg".to_string(), encoder.into_bytes()),
    ];
    let mut summary = summary.clone();
    summary.files = std::iter::once("summary.json".to_string())
        .chain(files.iter().map(|(f, _)| f.clone()))
        .collect();
    files.insert(
        0,
        ("summary.json".into(), serde_json::to_vec_pretty(&summary)?),
    );
    Ok(files)
}

fn headline(s: &MonitorSummary) -> Vec<String> {
    let mut lines = vec![format!(
        "{} ({:?}): {} samples over {:.3} s, {} joints, input {:?} [{}]",
        s.log,
        s.format,
        s.samples,
        s.duration_s,
        s.joints.len(),
        s.input,
        s.input_unit
    )];
    match &s.thresholds_file {
        None => lines.push("no thresholds (--thresholds): residuals only, no alarm".into()),
        Some(f) => lines.push(format!("thresholds {f}: {} alarms", s.alarms.len())),
    }
    for a in s.alarms.iter().take(10) {
        lines.push(format!(
            "alarm at {:.4} s: joint {} ({}), {:?} channel, {:.2}× its threshold",
            a.time,
            a.joint + 1,
            s.joints[a.joint],
            a.channel,
            a.ratio
        ));
    }
    let rms: Vec<String> = s.residual_rms.iter().map(|r| format!("{r:.3}")).collect();
    lines.push(format!("residual RMS per joint [N·m]: {}", rms.join(", ")));
    lines
}
