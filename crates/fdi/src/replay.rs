//! Replay of a recorded log ([`ftarm_log::Table`]) through the momentum monitor, and the
//! calibration of its thresholds from fault-free logs: what the `monitor` command will call.
//!
//! Both stream: each sample goes through [`crate::MomentumMonitor::step`] and then to the
//! caller's sink (write a CSV row, plot, nothing), so no residual is held unless the sink holds
//! it. [`replay_samples`] also streams the log itself ([`ftarm_log::Samples`], e.g. a CSV read
//! one row at a time by [`ftarm_log::columns::CsvSamples`]): memory stays bounded whatever the
//! log's length. The table must already be in the model's joint order, matched by name
//! ([`ftarm_log::Table::select`] with the robot's name map); it must carry q̇ (the observer
//! needs no acceleration, but needs velocity) and an input of the monitor's level.

#[cfg(doc)]
use crate::error::FdiError;
use crate::error::{Result, invalid};
use crate::momentum::{
    InputLevel, MomentumAlarm, MomentumChannel, MomentumDecision, MomentumMonitor, MomentumObserver,
};
use crate::thresholds::{MomentumThresholds, ThresholdCalibrator, ThresholdOptions};
use ftarm_log::{InputKind, Samples, Table, TableSamples};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// One replayed sample, as the sink sees it.
#[derive(Debug, Clone, Copy)]
pub struct ReplaySample<'a> {
    /// Row of the table, from 0.
    pub index: usize,
    /// Time [s].
    pub t: f64,
    /// Momentum residual per joint [N·m].
    pub residual: &'a [f64],
    /// Encoder-consistency channel per joint [rad].
    pub encoder: &'a [f64],
    /// The monitor's decision.
    pub decision: MomentumDecision,
}

/// What a replay found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReplaySummary {
    /// Samples replayed.
    pub samples: usize,
    /// Log time from the first to the last sample [s].
    pub duration_s: f64,
    /// Every alarm raised, in time order.
    pub alarms: Vec<MomentumAlarm>,
    /// Largest |r_j| / threshold per joint over the log.
    pub peak_torque_ratio: Vec<f64>,
    /// Largest |e_j| / threshold per joint over the log.
    pub peak_encoder_ratio: Vec<f64>,
}

fn level_of(kind: InputKind) -> InputLevel {
    match kind {
        InputKind::Torque => InputLevel::Torque,
        InputKind::Current => InputLevel::Current,
        InputKind::Voltage => InputLevel::Voltage,
    }
}

/// Checks that `table` fits `observer`: same joints in the same order, q̇ and an input of the
/// observer's level logged.
pub fn check_table(table: &Table, observer: &MomentumObserver) -> Result<()> {
    check_signals(
        table.joints(),
        table.qd(0).is_some() || table.is_empty(),
        table.input_kind(),
        observer,
    )?;
    if table.is_empty() {
        return Err(invalid("log", "no samples"));
    }
    Ok(())
}

fn check_signals(
    joints: &[String],
    has_qd: bool,
    kind: Option<InputKind>,
    observer: &MomentumObserver,
) -> Result<()> {
    let names = observer.model().joint_names();
    if joints != names {
        return Err(invalid(
            "log joints",
            format!(
                "the log's joints [{}] are not the model's [{}] in order: select them by name \
                 (ftarm_log::Table::select with the name map)",
                joints.join(", "),
                names.join(", ")
            ),
        ));
    }
    if !has_qd {
        return Err(invalid(
            "log qd",
            "the log has no joint velocities; the momentum observer needs q̇",
        ));
    }
    match kind {
        None => Err(invalid(
            "log input",
            "the log has no input (torque, current or voltage)",
        )),
        Some(k) if level_of(k) != observer.level() => Err(invalid(
            "log input",
            format!(
                "the log's input is a {k:?} [{}] but the monitor takes {:?}",
                k.unit(),
                observer.level()
            ),
        )),
        Some(_) => Ok(()),
    }
}

/// Replays `table` through `monitor` from a fresh state, calling `sink` after every sample;
/// returns the alarms and the peaks. Errors name the row (a sample the observer refuses).
pub fn replay(
    table: &Table,
    monitor: &mut MomentumMonitor,
    sink: &mut dyn FnMut(&ReplaySample<'_>),
) -> Result<ReplaySummary> {
    check_table(table, monitor.observer())?;
    replay_samples(
        &mut TableSamples::new(Path::new("log"), table),
        monitor,
        sink,
    )
}

/// Replays a stream of samples (e.g. [`ftarm_log::columns::CsvSamples`], which reads a CSV
/// one row at a time) through `monitor` from a fresh state, calling `sink` after every
/// sample. Memory is bounded whatever the log's length: one sample and the alarms are held.
/// The stream's joints must be the model's in order (select them by name first), with q̇ and
/// an input of the monitor's level. Errors name the file and the line or row: a bad log
/// ([`FdiError::Log`]) or a sample the observer refuses.
pub fn replay_samples(
    samples: &mut dyn Samples,
    monitor: &mut MomentumMonitor,
    sink: &mut dyn FnMut(&ReplaySample<'_>),
) -> Result<ReplaySummary> {
    check_signals(
        samples.joints(),
        samples.has_qd(),
        samples.input_kind(),
        monitor.observer(),
    )?;
    monitor.reset();
    let n = samples.joints().len();
    let mut summary = ReplaySummary {
        samples: 0,
        duration_s: 0.0,
        alarms: Vec::new(),
        peak_torque_ratio: vec![0.0; n],
        peak_encoder_ratio: vec![0.0; n],
    };
    let mut t0 = None;
    let mut peaks = vec![0.0; 2 * n];
    while let Some(row) = samples.next_sample()? {
        let (t, k) = (row.t, summary.samples);
        let decision = monitor
            .step(t, &row.q, &row.qd, &row.input)
            .map_err(|e| invalid(format!("log row {k}"), e.to_string()))?;
        record(monitor, decision.raised_count, &mut peaks, &mut summary);
        let obs = monitor.observer();
        sink(&ReplaySample {
            index: k,
            t,
            residual: obs.residual(),
            encoder: obs.encoder(),
            decision,
        });
        summary.duration_s = t - *t0.get_or_insert(t);
        summary.samples += 1;
    }
    if summary.samples == 0 {
        return Err(invalid(
            "log",
            format!("{}: no samples", samples.file().display()),
        ));
    }
    peak_ratios(monitor, &peaks, &mut summary);
    Ok(summary)
}

/// The peaks |r_j| and |e_j| of the monitor's last sample into `peaks` (torque channels then
/// encoder channels), and the alarms raised into `summary`. The peaks are divided by their
/// thresholds once, at the end ([`peak_ratios`]): max(|x|)/h is max(|x|/h) bit for bit, since
/// rounding a quotient is monotonic, and saves 2n divisions a sample. `raised`: the channels
/// raised at this sample (the decision's count): none, and the channels are not looked at.
fn record(
    monitor: &MomentumMonitor,
    raised: usize,
    peaks: &mut [f64],
    summary: &mut ReplaySummary,
) {
    let obs = monitor.observer();
    let n = obs.dof();
    let (torque, encoder) = peaks.split_at_mut(n);
    for (p, x) in torque.iter_mut().zip(obs.residual()) {
        *p = p.max(x.abs());
    }
    for (p, x) in encoder.iter_mut().zip(obs.encoder()) {
        *p = p.max(x.abs());
    }
    if raised == 0 {
        return;
    }
    let h = monitor.thresholds();
    for (c, o) in monitor.channel_outputs().iter().enumerate() {
        if let Some(e) = o.raised {
            let (joint, channel, x) = if c < n {
                (c, MomentumChannel::Torque, obs.residual()[c])
            } else {
                (c - n, MomentumChannel::Encoder, obs.encoder()[c - n])
            };
            summary.alarms.push(MomentumAlarm {
                time: e.time,
                first_exceeded: e.first_exceeded,
                joint,
                channel,
                ratio: x.abs() / h[c],
            });
        }
    }
}

/// The peaks of [`record`] over their thresholds, into the summary.
fn peak_ratios(monitor: &MomentumMonitor, peaks: &[f64], summary: &mut ReplaySummary) {
    let h = monitor.thresholds();
    let n = summary.peak_torque_ratio.len();
    for j in 0..n {
        summary.peak_torque_ratio[j] = peaks[j] / h[j];
        summary.peak_encoder_ratio[j] = peaks[n + j] / h[n + j];
    }
}

/// Calibrates thresholds on fault-free `tables` (each checked as for [`replay`]) run through
/// `observer` from a fresh state each; see [`crate::thresholds`].
pub fn calibrate_on_tables(
    tables: &[&Table],
    observer: &mut MomentumObserver,
    topts: &ThresholdOptions,
) -> Result<MomentumThresholds> {
    let names = observer.model().joint_names().to_vec();
    let mut cal = ThresholdCalibrator::new(&names, topts)?;
    for (i, table) in tables.iter().enumerate() {
        feed_calibrator(&mut cal, table, observer)
            .map_err(|e| invalid(format!("log {}", i + 1), e.to_string()))?;
    }
    cal.finish(observer.level(), &observer.options())
}

/// Runs one fault-free `table` (checked as for [`replay`]) through `observer` from a fresh
/// state into `cal`, and ends the log there: what [`calibrate_on_tables`] does per table, for
/// a caller that reads its logs one at a time (one table held at once).
pub fn feed_calibrator(
    cal: &mut ThresholdCalibrator,
    table: &Table,
    observer: &mut MomentumObserver,
) -> Result<()> {
    check_table(table, observer)?;
    observer.reset();
    let mut tau = vec![0.0; table.n()];
    for k in 0..table.len() {
        let t = table.time()[k];
        let qd = table.qd(k).expect("checked: q̇ logged");
        let u = table.input(k).expect("checked: input logged");
        observer
            .step(t, table.q(k), qd, u)
            .map_err(|e| invalid(format!("row {k}"), e.to_string()))?;
        for (j, v) in tau.iter_mut().enumerate() {
            *v = observer.input_torque(j);
        }
        cal.push(t, observer.residual(), observer.encoder(), &tau);
    }
    cal.end_log();
    Ok(())
}

/// Replays a stream of samples through `observer` alone, from a fresh state (residuals and no
/// alarm: a first look at a log before thresholds exist), calling `sink` after every sample
/// (its decision is the empty one). Returns the samples replayed. The stream is checked as
/// for [`replay_samples`]; memory is bounded whatever the log's length.
pub fn observe_samples(
    samples: &mut dyn Samples,
    observer: &mut MomentumObserver,
    sink: &mut dyn FnMut(&ReplaySample<'_>),
) -> Result<usize> {
    check_signals(
        samples.joints(),
        samples.has_qd(),
        samples.input_kind(),
        observer,
    )?;
    observer.reset();
    let mut k = 0;
    while let Some(row) = samples.next_sample()? {
        observer
            .step(row.t, &row.q, &row.qd, &row.input)
            .map_err(|e| invalid(format!("log row {k}"), e.to_string()))?;
        sink(&ReplaySample {
            index: k,
            t: row.t,
            residual: observer.residual(),
            encoder: observer.encoder(),
            decision: MomentumDecision::default(),
        });
        k += 1;
    }
    if k == 0 {
        return Err(invalid(
            "log",
            format!("{}: no samples", samples.file().display()),
        ));
    }
    Ok(k)
}

/// Runs one fault-free stream of samples (checked as for [`replay_samples`]) through
/// `observer` from a fresh state into `cal`, and ends the log there: [`feed_calibrator`] for a
/// log read one sample at a time, so that calibrating on long logs holds none of them.
pub fn feed_calibrator_samples(
    cal: &mut ThresholdCalibrator,
    samples: &mut dyn Samples,
    observer: &mut MomentumObserver,
) -> Result<()> {
    check_signals(
        samples.joints(),
        samples.has_qd(),
        samples.input_kind(),
        observer,
    )?;
    observer.reset();
    let mut tau = vec![0.0; samples.joints().len()];
    let mut k = 0;
    while let Some(row) = samples.next_sample()? {
        observer
            .step(row.t, &row.q, &row.qd, &row.input)
            .map_err(|e| invalid(format!("row {k}"), e.to_string()))?;
        for (j, v) in tau.iter_mut().enumerate() {
            *v = observer.input_torque(j);
        }
        cal.push(row.t, observer.residual(), observer.encoder(), &tau);
        k += 1;
    }
    if k == 0 {
        return Err(invalid(
            "log",
            format!("{}: no samples", samples.file().display()),
        ));
    }
    cal.end_log();
    Ok(())
}
