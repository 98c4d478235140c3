//! Replay of a recorded log ([`ftarm_log::Table`]) through the momentum monitor, and the
//! calibration of its thresholds from fault-free logs: what the `monitor` command will call.
//!
//! Both stream: each sample goes through [`crate::MomentumMonitor::step`] and then to the
//! caller's sink (write a CSV row, plot, nothing), so no residual is held unless the sink holds
//! it. The table must already be in the model's joint order, matched by name
//! ([`ftarm_log::Table::select`] with the robot's name map); it must carry q̇ (the observer
//! needs no acceleration, but needs velocity) and an input of the monitor's level.

use crate::error::{Result, invalid};
use crate::momentum::{
    InputLevel, MomentumAlarm, MomentumDecision, MomentumMonitor, MomentumObserver,
};
use crate::thresholds::{MomentumThresholds, ThresholdCalibrator, ThresholdOptions};
use ftarm_log::{InputKind, Table};
use serde::{Deserialize, Serialize};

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
    let names = observer.model().joint_names();
    if table.joints() != names {
        return Err(invalid(
            "log joints",
            format!(
                "the log's joints [{}] are not the model's [{}] in order: select them by name \
                 (ftarm_log::Table::select with the name map)",
                table.joints().join(", "),
                names.join(", ")
            ),
        ));
    }
    if table.is_empty() {
        return Err(invalid("log", "no samples"));
    }
    if table.qd(0).is_none() {
        return Err(invalid(
            "log qd",
            "the log has no joint velocities; the momentum observer needs q̇",
        ));
    }
    match table.input_kind() {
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
    monitor.reset();
    let n = table.n();
    let h = monitor.thresholds().to_vec();
    let mut summary = ReplaySummary {
        samples: 0,
        duration_s: table.time()[table.len() - 1] - table.time()[0],
        alarms: Vec::new(),
        peak_torque_ratio: vec![0.0; n],
        peak_encoder_ratio: vec![0.0; n],
    };
    for k in 0..table.len() {
        let t = table.time()[k];
        let qd = table.qd(k).expect("checked: q̇ logged");
        let u = table.input(k).expect("checked: input logged");
        let decision = monitor
            .step(t, table.q(k), qd, u)
            .map_err(|e| invalid(format!("log row {k}"), e.to_string()))?;
        let obs = monitor.observer();
        for j in 0..n {
            let rt = obs.residual()[j].abs() / h[j];
            let re = obs.encoder()[j].abs() / h[n + j];
            summary.peak_torque_ratio[j] = summary.peak_torque_ratio[j].max(rt);
            summary.peak_encoder_ratio[j] = summary.peak_encoder_ratio[j].max(re);
        }
        for (c, o) in monitor.channel_outputs().iter().enumerate() {
            if let Some(e) = o.raised {
                let (joint, channel) = if c < n {
                    (c, crate::momentum::MomentumChannel::Torque)
                } else {
                    (c - n, crate::momentum::MomentumChannel::Encoder)
                };
                let x = if c < n {
                    obs.residual()[joint]
                } else {
                    obs.encoder()[joint]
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
        sink(&ReplaySample {
            index: k,
            t,
            residual: obs.residual(),
            encoder: obs.encoder(),
            decision,
        });
        summary.samples += 1;
    }
    Ok(summary)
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
