//! Campaign statistics: detection rate, false alarms per hour, missed detections within a
//! deadline, the detection-delay distribution and the isolation confusion matrix.
//!
//! Definitions, over the runs that completed (failed runs are counted apart):
//! - a faulty run is *detected* when an alarm is up at some time in
//!   `[onset, onset + deadline]`; *late* when the first alarm after the onset comes after the
//!   deadline; *missed* when no alarm comes at all. Missed within the deadline = late + missed;
//! - *false alarms* are alarm events before the onset (the whole run when fault-free); their
//!   rate is per hour of fault-free operation, the sum of every run's fault-free time;
//! - the false-alarm rate comes with a one-sided 95 % upper bound, the Poisson bound
//!   χ²₀.₉₅(2n + 2) / 2 per observed hour (Wilson–Hilferty approximation of the χ² quantile;
//!   3.0 alarms per observed hour when none was seen — the "rule of three");
//! - *effective* faults are those whose effect exceeded the detector's threshold (the record's
//!   `effective`): a gain loss on a joint that carries no load at rest changes nothing the
//!   encoders or the torque balance can show, and is reported apart;
//! - the *delay* distribution is over the runs detected within the deadline; percentiles
//!   interpolate linearly between order statistics (Hyndman & Fan 1996, type 7);
//! - the *confusion matrix* has one row per true location (and `none` for fault-free runs),
//!   one column per diagnosis (and `none`: no alarm within the deadline, or no diagnosis);
//!   isolation accuracy is the share of detected faulty runs whose diagnosis is the true
//!   location.

use crate::record::{FaultKind, FaultLocation, RunRecord};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};

/// Seconds per hour.
const SECONDS_PER_HOUR: f64 = 3600.0;

/// The `q`-quantile (0 ≤ q ≤ 1) of `values`, linear between order statistics (type 7);
/// `None` when empty. NaNs are ignored.
pub fn quantile(values: &[f64], q: f64) -> Option<f64> {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| !x.is_nan()).collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let h = (v.len() - 1) as f64 * q.clamp(0.0, 1.0);
    let lo = h.floor() as usize;
    let hi = h.ceil() as usize;
    Some(v[lo] + (h - lo as f64) * (v[hi] - v[lo]))
}

/// Distribution of the detection delays [s].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DelayStats {
    /// Number of delays.
    pub count: usize,
    /// Median [s].
    pub median_s: Option<f64>,
    /// 95th percentile [s].
    pub p95_s: Option<f64>,
    /// Mean [s].
    pub mean_s: Option<f64>,
    /// Largest [s].
    pub max_s: Option<f64>,
}

impl DelayStats {
    /// Statistics of `delays`.
    pub fn of(delays: &[f64]) -> Self {
        let n = delays.len();
        Self {
            count: n,
            median_s: quantile(delays, 0.5),
            p95_s: quantile(delays, 0.95),
            mean_s: (n > 0).then(|| delays.iter().sum::<f64>() / n as f64),
            max_s: delays.iter().copied().reduce(f64::max),
        }
    }
}

/// Rows: true location; columns: diagnosis. Labels are `actuator j`, `sensor j` (joints from 1)
/// and `none`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConfusionMatrix {
    /// Row and column labels, in order.
    pub labels: Vec<String>,
    /// `counts[row][column]`.
    pub counts: Vec<Vec<usize>>,
}

impl ConfusionMatrix {
    /// The count for a (truth, diagnosis) pair of labels.
    pub fn get(&self, truth: &str, diagnosis: &str) -> usize {
        let r = self.labels.iter().position(|l| l == truth);
        let c = self.labels.iter().position(|l| l == diagnosis);
        match (r, c) {
            (Some(r), Some(c)) => self.counts[r][c],
            _ => 0,
        }
    }
}

/// One-sided 95 % upper bound on the mean of a Poisson count when `n` events were seen:
/// χ²₀.₉₅(2n + 2) / 2, with the Wilson–Hilferty approximation of the χ² quantile.
pub fn poisson_upper95(n: usize) -> f64 {
    const Z95: f64 = 1.644_853_626_951_472_2;
    let k = 2.0 * n as f64 + 2.0;
    let a = 2.0 / (9.0 * k);
    0.5 * k * (1.0 - a + Z95 * a.sqrt()).powi(3)
}

/// Figures for one subset of runs (a fault kind, a cell).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GroupStats {
    /// Runs in the group.
    pub runs: usize,
    /// Runs whose fault effect exceeded the detector's threshold.
    pub effective: usize,
    /// Detected within the deadline.
    pub detected: usize,
    /// Effective runs detected within the deadline.
    pub detected_effective: usize,
    /// Detected within the deadline with the right diagnosis.
    pub isolated: usize,
    /// `detected / runs`.
    pub detection_rate: f64,
    /// `isolated / detected` (NaN-free: 0 when nothing was detected).
    pub isolation_accuracy: f64,
    /// Delays of the detected runs.
    pub delay: DelayStats,
}

/// Figures for one (kind, joint) cell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CellStats {
    /// Fault kind.
    pub kind: FaultKind,
    /// Joint, 0-based (numbered from 1 in files).
    #[serde(with = "crate::one_based::joint")]
    pub joint: usize,
    /// The cell's figures.
    #[serde(flatten)]
    pub stats: GroupStats,
}

/// Everything a campaign measured; see the module docs for the definitions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CampaignStats {
    /// Completed runs.
    pub runs: usize,
    /// Runs that could not be completed (their records carry the error).
    pub failed_runs: usize,
    /// Completed runs with a fault.
    pub faulty_runs: usize,
    /// Completed runs without a fault.
    pub fault_free_runs: usize,
    /// Detection deadline [s].
    pub deadline_s: f64,
    /// Faulty runs detected within the deadline.
    pub detected: usize,
    /// Faulty runs first alarmed after the deadline.
    pub late: usize,
    /// Faulty runs never alarmed after the onset.
    pub missed: usize,
    /// `late + missed`.
    pub missed_within_deadline: usize,
    /// `detected / faulty_runs`.
    pub detection_rate: f64,
    /// Faulty runs whose fault effect exceeded the detector's threshold.
    pub effective_faulty_runs: usize,
    /// Effective faulty runs detected within the deadline.
    pub detected_effective: usize,
    /// `detected_effective / effective_faulty_runs`.
    pub detection_rate_effective: f64,
    /// Fault-free operation observed [h].
    pub fault_free_hours: f64,
    /// False alarm events.
    pub false_alarms: usize,
    /// `false_alarms / fault_free_hours`.
    pub false_alarms_per_hour: f64,
    /// One-sided 95 % upper bound on the false-alarm rate [alarms/hour].
    pub false_alarms_per_hour_upper95: f64,
    /// Runs with at least one false alarm.
    pub runs_with_false_alarms: usize,
    /// Delays of the runs detected within the deadline.
    pub delay: DelayStats,
    /// Detected faulty runs with the right diagnosis.
    pub isolated: usize,
    /// `isolated / detected`.
    pub isolation_accuracy: f64,
    /// Truth × diagnosis.
    pub confusion: ConfusionMatrix,
    /// Per fault kind.
    pub by_kind: BTreeMap<FaultKind, GroupStats>,
    /// Per (kind, joint) cell.
    pub by_cell: Vec<CellStats>,
}

/// Whether a faulty record was detected within `deadline` [s].
fn detected_in(r: &RunRecord, deadline: f64) -> bool {
    r.fault.is_some() && r.delay_s.is_some_and(|d| d <= deadline)
}

fn ratio(a: usize, b: usize) -> f64 {
    if b == 0 { 0.0 } else { a as f64 / b as f64 }
}

fn group(records: &[&RunRecord], deadline: f64) -> GroupStats {
    let det: Vec<&&RunRecord> = records
        .iter()
        .filter(|r| detected_in(r, deadline))
        .collect();
    let isolated = det
        .iter()
        .filter(|r| r.diagnosis == r.fault.map(|f| f.location()))
        .count();
    let delays: Vec<f64> = det.iter().filter_map(|r| r.delay_s).collect();
    let effective = records.iter().filter(|r| r.effective == Some(true)).count();
    let detected_effective = det.iter().filter(|r| r.effective == Some(true)).count();
    GroupStats {
        runs: records.len(),
        effective,
        detected: det.len(),
        detected_effective,
        isolated,
        detection_rate: ratio(det.len(), records.len()),
        isolation_accuracy: ratio(isolated, det.len()),
        delay: DelayStats::of(&delays),
    }
}

const NONE: &str = "none";

/// Summarises campaign records with a detection deadline [s].
pub fn summarise(records: &[RunRecord], deadline_s: f64) -> CampaignStats {
    let ok: Vec<&RunRecord> = records.iter().filter(|r| r.error.is_none()).collect();
    let faulty: Vec<&RunRecord> = ok.iter().copied().filter(|r| r.fault.is_some()).collect();
    let mut detected = 0;
    let mut late = 0;
    let mut missed = 0;
    for r in &faulty {
        match r.delay_s {
            Some(d) if d <= deadline_s => detected += 1,
            Some(_) => late += 1,
            None => missed += 1,
        }
    }
    let fault_free_s: f64 = ok.iter().map(|r| r.fault_free_s()).sum();
    let false_alarms: usize = ok.iter().map(|r| r.false_alarms).sum();
    let hours = fault_free_s / SECONDS_PER_HOUR;

    let confusion = confusion(&ok, deadline_s);
    let all = group(&faulty, deadline_s);
    let (by_kind, by_cell) = by_kind_and_cell(&faulty, deadline_s);

    CampaignStats {
        runs: ok.len(),
        failed_runs: records.len() - ok.len(),
        faulty_runs: faulty.len(),
        fault_free_runs: ok.len() - faulty.len(),
        deadline_s,
        detected,
        late,
        missed,
        missed_within_deadline: late + missed,
        detection_rate: ratio(detected, faulty.len()),
        effective_faulty_runs: all.effective,
        detected_effective: all.detected_effective,
        detection_rate_effective: ratio(all.detected_effective, all.effective),
        fault_free_hours: hours,
        false_alarms,
        false_alarms_per_hour: if hours > 0.0 {
            false_alarms as f64 / hours
        } else {
            0.0
        },
        false_alarms_per_hour_upper95: if hours > 0.0 {
            poisson_upper95(false_alarms) / hours
        } else {
            f64::INFINITY
        },
        runs_with_false_alarms: ok.iter().filter(|r| r.false_alarms > 0).count(),
        delay: all.delay,
        isolated: all.isolated,
        isolation_accuracy: all.isolation_accuracy,
        confusion,
        by_kind,
        by_cell,
    }
}

/// The confusion matrix of true fault location against diagnosis, over every location that
/// occurs as either, plus "none".
fn confusion(ok: &[&RunRecord], deadline_s: f64) -> ConfusionMatrix {
    let mut locs: BTreeSet<FaultLocation> = BTreeSet::new();
    for r in ok {
        if let Some(f) = r.fault {
            locs.insert(f.location());
        }
        if let Some(d) = r.diagnosis {
            locs.insert(d);
        }
    }
    let mut labels: Vec<String> = locs.iter().map(|l| l.to_string()).collect();
    labels.push(NONE.to_string());
    let index = |label: &str| labels.iter().position(|l| l == label).expect("label");
    let mut counts = vec![vec![0usize; labels.len()]; labels.len()];
    for r in ok {
        let row = r
            .fault
            .map_or(NONE.to_string(), |f| f.location().to_string());
        let col = match (r.fault, r.diagnosis) {
            // A faulty run counts its diagnosis only when detected within the deadline.
            (Some(_), Some(d)) if detected_in(r, deadline_s) => d.to_string(),
            (Some(_), _) => NONE.to_string(),
            // A fault-free run is diagnosed only by a false alarm.
            (None, Some(d)) if r.false_alarms > 0 => d.to_string(),
            (None, _) => NONE.to_string(),
        };
        counts[index(&row)][index(&col)] += 1;
    }
    ConfusionMatrix { labels, counts }
}

/// The faulty runs' statistics by fault kind and by (kind, joint) cell.
fn by_kind_and_cell(
    faulty: &[&RunRecord],
    deadline_s: f64,
) -> (BTreeMap<FaultKind, GroupStats>, Vec<CellStats>) {
    let mut by_kind = BTreeMap::new();
    let mut cells: BTreeMap<(FaultKind, usize), Vec<&RunRecord>> = BTreeMap::new();
    for r in faulty {
        let f = r.fault.expect("faulty");
        cells.entry((f.kind, f.joint)).or_default().push(r);
    }
    let kinds: BTreeSet<FaultKind> = cells.keys().map(|k| k.0).collect();
    for k in kinds {
        let rs: Vec<&RunRecord> = faulty
            .iter()
            .copied()
            .filter(|r| r.fault.is_some_and(|f| f.kind == k))
            .collect();
        by_kind.insert(k, group(&rs, deadline_s));
    }
    let by_cell = cells
        .into_iter()
        .map(|((kind, joint), rs)| CellStats {
            kind,
            joint,
            stats: group(&rs, deadline_s),
        })
        .collect();
    (by_kind, by_cell)
}
