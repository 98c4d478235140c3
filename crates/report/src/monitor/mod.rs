//! The `monitor` command as a library: a recorded log of a real arm through the momentum
//! monitor ([`ftarm_fdi::MomentumMonitor`]), and the calibration of its thresholds from
//! fault-free logs ([`calibrate`]).
//!
//! [`monitor_into`] streams one log ([`source`]: UR RTDE, ROS 2 bag, Franka, CSV), its joints
//! put in the model's order by name, sample by sample through the monitor, and writes the
//! files whole or not at all ([`crate::writer::StagedSet`]); [`run_monitor`] returns the same
//! files in memory instead:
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
//! **Memory.** [`monitor_into`] holds neither the log nor the residuals: the readers stream
//! ([`open_log`]: a text log a line at a time, a sqlite bag a page of 2048 messages at a time,
//! an MCAP bag a record or chunk at a time), the residuals CSV is streamed into a staging
//! file of the output folder and renamed into place at the end, each plot curve holds at most
//! [`crate::series::MAX_PLOT_POINTS`] points (thinned as they come), and the alarms list is
//! kept. The peak heap does not grow with the log (`tests/monitor_memory.rs`). [`run_monitor`]
//! holds the residuals CSV in memory, as asked. [`calibrate`] streams its logs one after the
//! other and keeps block maxima only.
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
pub use calib::{CalibrationRun, LimitLine, ObserverChoice, calibrate};
pub use source::{LogFormat, LogSource, joint_map, open_log, parse_input, read_log};

use crate::error::{Context, ReportError, Result, bail};
use ftarm_fdi::momentum::{DEFAULT_ENCODER_HORIZON_S, DEFAULT_GAIN_PER_S};
use ftarm_fdi::replay::observe_samples;
use ftarm_fdi::{
    InputHold, InputLevel, MomentumAlarm, MomentumBound, MomentumChannel, MomentumMonitor,
    MomentumOptions, MomentumThresholds, MomentumUncertainty, replay_samples,
};
use ftarm_kinematics::Robot;
use ftarm_log::{InputKind, LogError, Row, Samples};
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
    /// How the input is taken between samples ([`InputHold`]); `None`: the thresholds file's,
    /// else linear (a measured torque is a sampled signal). A thresholds file calibrated with
    /// another hold is refused: its thresholds hold for its observer only.
    pub input_hold: Option<InputHold>,
    /// The stated model uncertainty (a [`MomentumUncertainty`] JSON): the torque channels'
    /// adaptive bound ([`ftarm_fdi::momentum_bound`]) on top of the thresholds, which it needs.
    pub uncertainty: Option<PathBuf>,
}

impl Default for MonitorConfig {
    fn default() -> Self {
        Self {
            torque_model: None,
            thresholds: None,
            gain_per_s: DEFAULT_GAIN_PER_S,
            csv_every: 1,
            input_hold: None,
            uncertainty: None,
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
    /// The stated uncertainty of the adaptive bound, if one was given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub uncertainty: Option<MomentumUncertainty>,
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

/// The observer's options: the thresholds file's (a hold other than theirs refused), else
/// the configured gain and hold.
fn observer_options(
    cfg: &MonitorConfig,
    th: Option<&MomentumThresholds>,
    n: usize,
) -> Result<MomentumOptions> {
    let Some(t) = th else {
        return Ok(MomentumOptions {
            gain_per_s: vec![cfg.gain_per_s; n],
            encoder_horizon_s: DEFAULT_ENCODER_HORIZON_S,
            // A measured torque is a sampled signal: the trapezoid rule between samples.
            input_hold: cfg.input_hold.unwrap_or(InputHold::Linear),
        });
    };
    if let Some(h) = cfg.input_hold
        && h != t.observer.input_hold
    {
        bail!(
            "--input-hold {}: the thresholds were calibrated with the input held {} (their \
             observer's); calibrate again with this hold",
            hold_name(h),
            hold_name(t.observer.input_hold)
        );
    }
    Ok(t.observer.clone())
}

/// The adaptive bound of `cfg.uncertainty`, if given: refused without thresholds (the bound is
/// added to them) and for another arm's joints.
fn stated_bound(
    robot: &Robot,
    cfg: &MonitorConfig,
    th: Option<&MomentumThresholds>,
    opts: &MomentumOptions,
) -> Result<Option<(MomentumBound, MomentumUncertainty)>> {
    let Some(path) = &cfg.uncertainty else {
        return Ok(None);
    };
    if th.is_none() {
        bail!(
            "--uncertainty {}: needs --thresholds (the adaptive bound is added to the thresholds)",
            path.display()
        );
    }
    let text = std::fs::read_to_string(path).with_context(|| format!("{}", path.display()))?;
    let unc: MomentumUncertainty =
        serde_json::from_str(&text).with_context(|| format!("{}", path.display()))?;
    let b = MomentumBound::new(robot, &unc, &opts.gain_per_s)
        .with_context(|| format!("{}", path.display()))?;
    Ok(Some((b, unc)))
}

/// The `--input-hold` word of a hold.
pub fn hold_name(h: InputHold) -> &'static str {
    match h {
        InputHold::Linear => "linear",
        InputHold::ZeroOrder => "zoh",
    }
}

/// Parses `linear` or `zoh` (zero-order hold: a digital controller's command).
pub fn parse_hold(text: &str) -> Result<InputHold> {
    Ok(match text {
        "linear" => InputHold::Linear,
        "zoh" => InputHold::ZeroOrder,
        _ => bail!("--input-hold {text:?}: expected linear or zoh"),
    })
}

/// A stream of samples watched as it passes: the count, the first and the last sample, the
/// smallest and largest interval, and the sample budget (`--max-samples`, if given).
struct Watch<S> {
    inner: S,
    count: usize,
    max: Option<usize>,
    first: Option<Row>,
    last: Row,
    dt: [f64; 2],
}

impl<S: Samples> Watch<S> {
    fn new(inner: S, max: Option<usize>) -> Self {
        Watch {
            inner,
            count: 0,
            max,
            first: None,
            last: Row::default(),
            dt: [f64::INFINITY, 0.0],
        }
    }

    fn sample_read(&self, row: &Row, index: usize) -> SampleRead {
        SampleRead {
            index,
            t: row.t,
            q: row.q.clone(),
            qd: self.inner.has_qd().then(|| row.qd.clone()),
            input: self.inner.input_kind().map(|_| row.input.clone()),
        }
    }

    /// The first and the last sample as read (both the first for a one-sample log).
    fn first_last(&self) -> [SampleRead; 2] {
        let first = self.first.as_ref().unwrap_or(&self.last);
        [
            self.sample_read(first, 0),
            self.sample_read(&self.last, self.count.saturating_sub(1)),
        ]
    }
}

impl<S: Samples> Samples for Watch<S> {
    fn file(&self) -> &Path {
        self.inner.file()
    }
    fn joints(&self) -> &[String] {
        self.inner.joints()
    }
    fn has_qd(&self) -> bool {
        self.inner.has_qd()
    }
    fn input_kind(&self) -> Option<InputKind> {
        self.inner.input_kind()
    }
    fn next_sample(&mut self) -> std::result::Result<Option<&Row>, LogError> {
        // The row is copied into `self.last` and that copy is returned: returning the inner
        // reader's borrow on one path only would keep it borrowed on the error path too.
        let over = self.max.is_some_and(|max| self.count >= max);
        {
            let Some(row) = self.inner.next_sample()? else {
                return Ok(None);
            };
            if !over {
                if self.count == 0 {
                    self.first = Some(row.clone());
                } else {
                    let dt = row.t - self.last.t;
                    self.dt = [self.dt[0].min(dt), self.dt[1].max(dt)];
                }
                self.last.copy_from(row);
            }
        }
        if let Some(limit) = self.max.filter(|_| over) {
            return Err(LogError::Budget {
                file: self.inner.file().to_path_buf(),
                at: self.inner.at(),
                limit,
            });
        }
        self.count += 1;
        Ok(Some(&self.last))
    }
    fn at(&self) -> String {
        self.inner.at()
    }
    fn repeats_dropped(&self) -> usize {
        self.inner.repeats_dropped()
    }
}

/// Replays the stream through the observer (and the monitor, with thresholds) into `rec`.
fn replay_into<W: std::io::Write>(
    arm: &MonitoredArm,
    samples: &mut dyn Samples,
    level: InputLevel,
    th: Option<&MomentumThresholds>,
    opts: &MomentumOptions,
    bound: Option<MomentumBound>,
    rec: &mut Recorder<W>,
) -> Result<Vec<MomentumAlarm>> {
    let mut obs = arm.observer(level, opts)?;
    let mut sink =
        |s: &ftarm_fdi::ReplaySample<'_>| rec.push(s.t, s.residual, s.encoder, s.decision.alarm_up);
    let Some(th) = th else {
        observe_samples(samples, &mut obs, &mut sink).map_err(log_first)?;
        return Ok(Vec::new());
    };
    let mut mon = MomentumMonitor::new(obs, &th.channels(), th.persistence)?;
    if let Some(b) = bound {
        mon = mon.with_bound(b)?;
    }
    Ok(replay_samples(samples, &mut mon, &mut sink)
        .map_err(log_first)?
        .alarms)
}

/// A bad log met while streaming is the log reader's error, as when a table is read (it names
/// the file, the line or message and the field); any other is the monitor's.
pub(super) fn log_first(e: ftarm_fdi::FdiError) -> ReportError {
    match e {
        ftarm_fdi::FdiError::Log(e) => ReportError::Log(e),
        e => ReportError::Fdi(e),
    }
}

/// What one replay gave, before any file is made.
struct Replayed<W> {
    summary: MonitorSummary,
    th: Option<MomentumThresholds>,
    recorded: Recorded<W>,
}

/// Opens the log, replays it into `out` (the residuals CSV) and summarises.
fn replay_log<W: std::io::Write>(
    robot: &Robot,
    robot_path: &Path,
    arm: &MonitoredArm,
    src: &LogSource,
    cfg: &MonitorConfig,
    out: W,
) -> Result<Replayed<W>> {
    let (samples, format) = open_log(src, arm.joints())?;
    let level = arm::level_of(samples.input_kind(), &src.path)?;
    let th = match &cfg.thresholds {
        Some(p) => Some(load_thresholds(p, arm.joints(), level)?),
        None => None,
    };
    let opts = observer_options(cfg, th.as_ref(), arm.joints().len())?;
    let bound = stated_bound(robot, cfg, th.as_ref(), &opts)?;
    let mut rec = Recorder::new(arm.joints(), out, cfg.csv_every)?;
    let mut watch = Watch::new(samples, src.max_samples);
    let (bound, stated) = bound.unzip();
    let alarms = match replay_into(arm, &mut watch, level, th.as_ref(), &opts, bound, &mut rec) {
        Err(ReportError::Log(e)) => return Err(ReportError::Log(e)),
        r => r.with_context(|| format!("{}", src.path.display()))?,
    };
    let recorded = rec.finish()?;
    let summary = summarise(
        robot_path,
        src,
        cfg,
        arm,
        &watch,
        format,
        th.as_ref(),
        opts,
        stated.as_ref(),
        alarms,
        &recorded,
    );
    Ok(Replayed {
        summary,
        th,
        recorded,
    })
}

/// The files of a run, the residuals CSV first: what [`monitor_into`] writes.
pub const MONITOR_FILES: [&str; 5] = [
    "residuals.csv",
    "summary.json",
    "alarms.csv",
    "residuals.svg",
    "encoder.svg",
];

/// Runs the monitor on one log (module docs) and returns the files in memory, the residuals
/// CSV included (it grows with the log: [`monitor_into`] streams it instead). Nothing is
/// written.
pub fn run_monitor(
    robot: &Robot,
    robot_path: &Path,
    src: &LogSource,
    cfg: &MonitorConfig,
) -> Result<MonitorRun> {
    let arm = MonitoredArm::new(robot, robot_path, cfg.torque_model.as_deref())?;
    let r = replay_log(robot, robot_path, &arm, src, cfg, Vec::new())?;
    let (summary, mut files) = monitor_files(&r.summary, r.th.as_ref(), &r.recorded)?;
    files.insert(2, ("residuals.csv".into(), r.recorded.csv));
    let headline = headline(&summary);
    Ok(MonitorRun {
        summary,
        files,
        headline,
    })
}

/// What [`monitor_into`] returns: the summary, the paths written, a few lines for the terminal.
#[derive(Debug, Clone)]
pub struct MonitorWritten {
    /// The summary (also `summary.json`).
    pub summary: MonitorSummary,
    /// The paths written.
    pub written: Vec<PathBuf>,
    /// Headline lines.
    pub headline: Vec<String>,
}

/// Runs the monitor on one log (module docs) and writes its files ([`MONITOR_FILES`]) into
/// the folder `out`, whole or not at all ([`crate::writer::StagedSet`]): the residuals CSV is
/// streamed into a staging file as the log is replayed, the rest written at the end, and the
/// set renamed into place. Memory stays bounded whatever the log's length: one sample, the
/// thinned plot curves and the alarms are held. On any error nothing is written.
pub fn monitor_into(
    robot: &Robot,
    robot_path: &Path,
    src: &LogSource,
    cfg: &MonitorConfig,
    out: &Path,
) -> Result<MonitorWritten> {
    let arm = MonitoredArm::new(robot, robot_path, cfg.torque_model.as_deref())?;
    let set = crate::writer::StagedSet::begin(out, &MONITOR_FILES)?;
    let csv = set.create("residuals.csv")?;
    let r = replay_log(robot, robot_path, &arm, src, cfg, csv)?;
    r.recorded
        .csv
        .sync_all()
        .context("writing the residuals CSV")?;
    let (summary, files) = monitor_files(&r.summary, r.th.as_ref(), &r.recorded)?;
    for (name, bytes) in &files {
        set.put(name, bytes)?;
    }
    let written = set.commit()?;
    let headline = headline(&summary);
    Ok(MonitorWritten {
        summary,
        written,
        headline,
    })
}

#[allow(clippy::too_many_arguments)] // one summary from the parts of one run
fn summarise<S: Samples, W>(
    robot_path: &Path,
    src: &LogSource,
    cfg: &MonitorConfig,
    arm: &MonitoredArm,
    watch: &Watch<S>,
    format: LogFormat,
    th: Option<&MomentumThresholds>,
    observer: MomentumOptions,
    stated: Option<&MomentumUncertainty>,
    alarms: Vec<MomentumAlarm>,
    rec: &Recorded<W>,
) -> MonitorSummary {
    let n = arm.joints().len();
    let kind = watch.input_kind();
    let [first, last] = watch.first_last();
    MonitorSummary {
        log: src.path.display().to_string(),
        format,
        robot: robot_path.display().to_string(),
        joints: arm.joints().to_vec(),
        input: arm::level_of(kind, &src.path).unwrap_or(InputLevel::Torque),
        input_unit: kind.map_or("", |k| k.unit()).to_string(),
        torque_model: arm.torque_source.clone(),
        samples: watch.count,
        repeats_dropped: watch.repeats_dropped(),
        duration_s: last.t - first.t,
        dt_range_s: watch.dt,
        first_last: [first, last],
        thresholds_file: cfg.thresholds.as_ref().map(|p| p.display().to_string()),
        thresholds: th.map(|t| [t.torque.clone(), t.encoder.clone()]),
        observer,
        persistence: th.map(|t| t.persistence),
        uncertainty: stated.cloned(),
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

/// Files in memory, each its name and bytes.
type NamedFiles = Vec<(String, Vec<u8>)>;

/// The summary (its list of files filled in) and every file but the residuals CSV, in
/// memory: the summary, the alarms and the two plots.
fn monitor_files<W>(
    summary: &MonitorSummary,
    th: Option<&MomentumThresholds>,
    rec: &Recorded<W>,
) -> Result<(MonitorSummary, NamedFiles)> {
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
        ("residuals.svg".to_string(), torque.into_bytes()),
        ("encoder.svg".to_string(), encoder.into_bytes()),
    ];
    let mut summary = summary.clone();
    summary.files = [
        "summary.json",
        "alarms.csv",
        "residuals.csv",
        "residuals.svg",
        "encoder.svg",
    ]
    .map(String::from)
    .to_vec();
    files.insert(
        0,
        ("summary.json".into(), serde_json::to_vec_pretty(&summary)?),
    );
    Ok((summary, files))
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
