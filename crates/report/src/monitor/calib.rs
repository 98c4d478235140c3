//! `monitor calibrate`: per-joint thresholds of the momentum monitor from fault-free logs
//! ([`ftarm_fdi::thresholds`]: block maxima of the persistence-filtered |residual|, a Gumbel
//! fit or a quantile with a margin, aimed at a stated false-alarm rate per channel).
//!
//! The logs are streamed one after another, a sample at a time (only the block maxima and
//! running sums stay). Besides the fit report of [`ftarm_fdi::FitReport`] (residual RMS
//! against the torque's RMS), each torque threshold is set against the joint's torque limit
//! (`<limit effort>` of the URDF behind the robot): a threshold that is a large share of the
//! limit means a fault torque of that size goes unseen, and the model fits that joint badly.

use super::arm::{MonitoredArm, level_of};
use super::source::{LogSource, open_log};
use crate::error::{Context, Result, bail};
use ftarm_fdi::momentum::{DEFAULT_ENCODER_HORIZON_S, DEFAULT_GAIN_PER_S};
use ftarm_fdi::replay::feed_calibrator_samples;
use ftarm_fdi::{
    InputHold, InputLevel, MomentumOptions, MomentumThresholds, ThresholdCalibrator,
    ThresholdOptions,
};
use ftarm_kinematics::Robot;
use ftarm_log::Samples;
use serde::Serialize;
use std::path::Path;

/// One joint's torque threshold against its torque limit.
#[derive(Debug, Clone, Serialize)]
pub struct LimitLine {
    /// Joint, from 0.
    pub joint: usize,
    /// Its name.
    pub name: String,
    /// The torque threshold [N·m].
    pub threshold: f64,
    /// The joint's torque limit [N·m], if the URDF gives one.
    pub limit: Option<f64>,
    /// threshold / limit.
    pub fraction: Option<f64>,
    /// Whether `fraction` exceeds the stated share (the joint is flagged).
    pub large: bool,
}

/// What [`calibrate`] returns: the thresholds, the file's bytes, and what to tell the user.
#[derive(Debug, Clone)]
pub struct CalibrationRun {
    /// The thresholds (with their fit report).
    pub thresholds: MomentumThresholds,
    /// The thresholds file's bytes (pretty JSON), for [`crate::writer::write_file`].
    pub bytes: Vec<u8>,
    /// Per joint, the torque threshold against the torque limit.
    pub limits: Vec<LimitLine>,
    /// The share of the torque limit above which a threshold is flagged.
    pub limit_fraction: f64,
    /// Lines for the terminal: the method, the joints that fit badly and by how much.
    pub lines: Vec<String>,
}

/// The observer a calibration runs: its gain and how it takes the input between samples.
#[derive(Debug, Clone, Copy, Default)]
pub struct ObserverChoice {
    /// Observer gain K [1/s] of every joint; `None`: the default, 50 /s.
    pub gain_per_s: Option<f64>,
    /// How the input is taken between samples (default linear: a measured torque).
    pub input_hold: InputHold,
}

/// Calibrates thresholds on the fault-free logs `sources` (module docs), each streamed one
/// sample at a time (none is held). `limit_fraction` is the share of a joint's torque limit
/// above which its threshold is flagged.
pub fn calibrate(
    robot: &Robot,
    robot_path: &Path,
    torque_model: Option<&Path>,
    sources: &[LogSource],
    observer: ObserverChoice,
    topts: &ThresholdOptions,
    limit_fraction: f64,
) -> Result<CalibrationRun> {
    if sources.is_empty() {
        bail!("monitor calibrate: give at least one fault-free --log");
    }
    if !(limit_fraction.is_finite() && limit_fraction > 0.0) {
        bail!("--limit-fraction {limit_fraction}: must be a finite share > 0");
    }
    let arm = MonitoredArm::new(robot, robot_path, torque_model)?;
    let opts = MomentumOptions {
        gain_per_s: vec![observer.gain_per_s.unwrap_or(DEFAULT_GAIN_PER_S); arm.joints().len()],
        encoder_horizon_s: DEFAULT_ENCODER_HORIZON_S,
        input_hold: observer.input_hold,
    };
    let mut cal = ThresholdCalibrator::new(arm.joints(), topts)?;
    let mut level: Option<(InputLevel, &Path)> = None;
    let mut observer = None;
    for src in sources {
        let (mut samples, _) = open_log(src, arm.joints())?;
        let l = level_of(samples.input_kind(), &src.path)?;
        match level {
            Some((first, file)) if first != l => bail!(
                "{}: its input is a {l:?}, but {} gave a {first:?}: calibrate on logs of one \
                 input level",
                src.path.display(),
                file.display()
            ),
            _ => level = Some((l, &src.path)),
        }
        let obs = match &mut observer {
            Some(o) => o,
            None => observer.insert(arm.observer(l, &opts)?),
        };
        match feed_calibrator_samples(&mut cal, &mut samples, obs).map_err(super::log_first) {
            Err(e @ crate::error::ReportError::Log(_)) => return Err(e),
            r => r.with_context(|| src.path.display().to_string())?,
        }
    }
    let (l, _) = level.context("no log")?;
    let th = cal
        .finish(l, &opts)
        .context("calibration (each channel needs min_blocks complete blocks of fault-free log)")?;
    let limits = limit_lines(&arm, &th, limit_fraction);
    let lines = summary_lines(&th, &limits, limit_fraction);
    let mut bytes = serde_json::to_vec_pretty(&th)?;
    bytes.push(b'\n');
    Ok(CalibrationRun {
        thresholds: th,
        bytes,
        limits,
        limit_fraction,
        lines,
    })
}

fn limit_lines(arm: &MonitoredArm, th: &MomentumThresholds, share: f64) -> Vec<LimitLine> {
    th.torque
        .iter()
        .enumerate()
        .map(|(j, &h)| {
            let limit = arm.torque_limits[j];
            let fraction = limit.map(|l| h / l);
            LimitLine {
                joint: j,
                name: th.joints[j].clone(),
                threshold: h,
                limit,
                fraction,
                large: fraction.is_some_and(|f| f > share),
            }
        })
        .collect()
}

fn summary_lines(th: &MomentumThresholds, limits: &[LimitLine], share: f64) -> Vec<String> {
    let c = &th.calibration;
    let mut lines = vec![format!(
        "method: {:?} over {} s blocks of the persistence-filtered |residual| (persistence {}), \
         margin {}, aimed at {} false alarm(s) per hour per channel",
        c.method, c.block_s, c.persistence, c.margin, c.false_alarms_per_hour
    )];
    if let Some(rep) = &th.report {
        lines.push(format!(
            "fault-free data: {} samples, {:.4} h, {} complete blocks per channel",
            rep.samples,
            rep.hours,
            rep.joints.first().map_or(0, |j| j.torque.blocks)
        ));
        lines.extend(rep.lines());
    }
    let known = limits.iter().filter(|l| l.limit.is_some()).count();
    if known == 0 {
        lines.push("no torque limits known (no URDF <limit effort> behind the robot)".into());
    }
    let mut large: Vec<&LimitLine> = limits.iter().filter(|l| l.large).collect();
    large.sort_by(|a, b| {
        let f = |l: &LimitLine| l.fraction.unwrap_or(0.0);
        f(b).total_cmp(&f(a))
    });
    for l in large {
        lines.push(format!(
            "joint {} ({}): threshold {:.3} N·m is {:.1} % of its torque limit {:.1} N·m \
             (above {:.1} %): a fault torque below it goes unseen; the model fits this joint badly",
            l.joint + 1,
            l.name,
            l.threshold,
            100.0 * l.fraction.unwrap_or(0.0),
            l.limit.unwrap_or(0.0),
            100.0 * share
        ));
    }
    lines
}
