//! Identification from a log, end to end: the log resampled onto a uniform grid, filtered
//! without phase and differentiated ([`prepare`]), the base regressor stacked over its samples
//! ([`stack`]), the least squares of [`crate::estimate`], and the torques a parameter set
//! predicts on other samples ([`predict`], [`rms`]).
//!
//! The filtering follows Gautier's practice (Khalil & Dombre 2002, §12.6): one zero-phase
//! low-pass (Butterworth, order and cut-off stated) on the positions — or on the logged
//! velocities where a log has them, differentiated once — and the same filter on the torques,
//! so that the regressor's rows and the torques they are fitted to have seen the same filter;
//! then explicit decimation. Real logs are sampled irregularly (a Franka log's step runs from
//! 0.7 to 8.8 ms): the samples are first put on a uniform grid by linear interpolation
//! ([`ftarm_log::align`]), offline, between the bracketing samples.

use crate::base::{BaseParameters, MAX_ROWS};
use crate::error::{IdentError, Result};
use crate::regressor::Regressor;
use crate::signal::{Butterworth, decimate, derivative};
use ftarm_log::{Alignment, align};
use nalgebra::{DMatrix, DVector};

/// Where q̇ and q̈ come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Signals {
    /// From the logged q (or q̇) by zero-phase filtering and differentiation, the torques
    /// through the same filter: a real arm's log.
    #[default]
    Filtered,
    /// As logged: q, q̇, q̈ and τ at the logged samples, neither resampled nor filtered (a
    /// simulator's log, where q̈ is the integrator's own acceleration and the identification
    /// model then holds exactly at every sample; the filter would break that, since Y is not
    /// linear in q and q̇). Needs q̇ and q̈ in the log; trim and decimation still apply
    /// (`rate_hz`, the order and the cut-off do not).
    Logged,
}

/// How a log becomes identification samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prepare {
    /// Filtered and differentiated, or as logged.
    pub signals: Signals,
    /// The uniform grid's rate [Hz] the log is resampled to.
    pub rate_hz: f64,
    /// The Butterworth filter's order (applied forward and backward: twice that in effect).
    pub order: usize,
    /// Its cut-off [Hz]: above the motion's bandwidth, below the torque noise.
    pub cutoff_hz: f64,
    /// Keep every `decimate`-th sample after filtering.
    pub decimate: usize,
    /// Drop this much [s] at each end, where the filter settles from its padding.
    pub trim_s: f64,
}

impl Default for Prepare {
    /// Filtered: 1 kHz, order 4 at 10 Hz, every 10th sample (100 Hz), 0.5 s trimmed at each end.
    fn default() -> Self {
        Self {
            signals: Signals::Filtered,
            rate_hz: 1000.0,
            order: 4,
            cutoff_hz: 10.0,
            decimate: 10,
            trim_s: 0.5,
        }
    }
}

/// Most samples of the uniform grid: an hour at 1 kHz, with margin.
pub const MAX_GRID: usize = 5_000_000;

/// Identification samples: per sample the filtered q, q̇, q̈ and τ, row-major (n per sample).
#[derive(Debug, Clone, PartialEq)]
pub struct Samples {
    /// Number of joints.
    pub n: usize,
    /// Times [s].
    pub time: Vec<f64>,
    /// q [rad].
    pub q: Vec<f64>,
    /// q̇ [rad/s].
    pub qd: Vec<f64>,
    /// q̈ [rad/s²].
    pub qdd: Vec<f64>,
    /// τ [N·m].
    pub tau: Vec<f64>,
}

impl Samples {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.time.len()
    }

    /// True when there is none.
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }

    /// (q, q̇, q̈) of sample `k`.
    pub fn state(&self, k: usize) -> (&[f64], &[f64], &[f64]) {
        let r = k * self.n..(k + 1) * self.n;
        (&self.q[r.clone()], &self.qd[r.clone()], &self.qdd[r])
    }

    /// τ of sample `k`.
    pub fn torque(&self, k: usize) -> &[f64] {
        &self.tau[k * self.n..(k + 1) * self.n]
    }

    /// The samples in `range` (sample indices).
    pub fn slice(&self, range: std::ops::Range<usize>) -> Samples {
        let n = self.n;
        let rows = |v: &Vec<f64>| v[range.start * n..range.end * n].to_vec();
        Samples {
            n,
            time: self.time[range.clone()].to_vec(),
            q: rows(&self.q),
            qd: rows(&self.qd),
            qdd: rows(&self.qdd),
            tau: rows(&self.tau),
        }
    }

    /// The first `fraction` of the samples and the rest (a fit on the first, a check on the
    /// held-out second).
    pub fn split(&self, fraction: f64) -> (Samples, Samples) {
        let k = ((self.len() as f64) * fraction.clamp(0.0, 1.0)).round() as usize;
        (self.slice(0..k), self.slice(k..self.len()))
    }
}

/// A log's signals: strictly increasing `time` [s], and row-major (n per sample) `q` [rad], `qd`
/// [rad/s] and `qdd` [rad/s²] where logged, and the joint torque `tau` [N·m].
#[derive(Debug, Clone, Copy)]
pub struct Log<'a> {
    /// Joints per sample.
    pub n: usize,
    /// Times [s].
    pub time: &'a [f64],
    /// Positions.
    pub q: &'a [f64],
    /// Velocities, if logged.
    pub qd: Option<&'a [f64]>,
    /// Accelerations, if logged (read only with [`Signals::Logged`]).
    pub qdd: Option<&'a [f64]>,
    /// Torques.
    pub tau: &'a [f64],
}

/// The log's samples on a uniform grid, filtered and differentiated, trimmed and decimated.
pub fn prepare(log: &Log<'_>, opts: &Prepare) -> Result<Samples> {
    check(log)?;
    if opts.signals == Signals::Logged {
        return logged(log, opts);
    }
    let grid = grid(log, opts)?;
    let trim = (opts.trim_s * opts.rate_hz).round() as usize;
    if grid.len() <= 2 * trim + 1 {
        let span = grid.last().unwrap_or(&0.0) - grid.first().unwrap_or(&0.0);
        return Err(IdentError::Signal {
            reason: format!(
                "too short: the log spans {span:.3} s, and {} s is trimmed at each end (where \
                 the zero-phase filter settles)",
                opts.trim_s
            ),
        });
    }
    let n = log.n;
    let on_grid = |v: &[f64]| -> Result<Vec<f64>> {
        let mut out = Vec::with_capacity(grid.len() * n);
        for (k, row) in align(log.time, v, n, &grid, Alignment::Linear)
            .into_iter()
            .enumerate()
        {
            // The grid is clamped to the log's span, so every time has bracketing samples.
            let row = row.ok_or_else(|| IdentError::Signal {
                reason: format!("no sample brackets the grid time {} s", grid[k]),
            })?;
            out.extend(row);
        }
        Ok(out)
    };
    let filter = Butterworth::low_pass(opts.order, opts.cutoff_hz, opts.rate_hz)?;
    let dt = 1.0 / opts.rate_hz;
    let (q, tau) = (on_grid(log.q)?, on_grid(log.tau)?);
    let qd_logged = log.qd.map(on_grid).transpose()?;
    let zeros = vec![0.0; q.len()];
    let mut out = [zeros.clone(), zeros.clone(), zeros.clone(), zeros];
    for j in 0..n {
        let column = |v: &[f64]| v.iter().skip(j).step_by(n).copied().collect::<Vec<f64>>();
        let q_f = filter.filtfilt(&column(&q))?;
        let qd_f = match &qd_logged {
            Some(v) => filter.filtfilt(&column(v))?,
            None => derivative(&q_f, dt)?,
        };
        let qdd_f = derivative(&qd_f, dt)?;
        let tau_f = filter.filtfilt(&column(&tau))?;
        for (dst, src) in out.iter_mut().zip([q_f, qd_f, qdd_f, tau_f]) {
            for (k, v) in src.into_iter().enumerate() {
                dst[k * n + j] = v;
            }
        }
    }
    let keep: Vec<usize> = (trim..grid.len().saturating_sub(trim))
        .step_by(opts.decimate.max(1))
        .collect();
    let pick = |v: &[f64]| -> Vec<f64> {
        keep.iter()
            .flat_map(|&k| v[k * n..(k + 1) * n].iter().copied())
            .collect()
    };
    let [q, qd, qdd, tau] = out;
    Ok(Samples {
        n,
        time: decimate(&grid[trim..grid.len().saturating_sub(trim)], opts.decimate),
        q: pick(&q),
        qd: pick(&qd),
        qdd: pick(&qdd),
        tau: pick(&tau),
    })
}

/// The log's samples as logged (see [`Signals::Logged`]).
fn logged(log: &Log<'_>, opts: &Prepare) -> Result<Samples> {
    let (Some(qd), Some(qdd)) = (log.qd, log.qdd) else {
        return Err(IdentError::Signal {
            reason: format!(
                "the logged signals are asked for, and the log has no {}",
                if log.qd.is_none() { "q̇" } else { "q̈" }
            ),
        });
    };
    // An empty log keeps nothing and is refused below.
    let (t0, t1) = (
        log.time.first().copied().unwrap_or(0.0),
        log.time.last().copied().unwrap_or(0.0),
    );
    let keep: Vec<usize> = (0..log.time.len())
        .filter(|&k| log.time[k] >= t0 + opts.trim_s && log.time[k] <= t1 - opts.trim_s)
        .step_by(opts.decimate.max(1))
        .collect();
    if keep.len() < 2 {
        return Err(IdentError::Signal {
            reason: format!(
                "too short: the log spans {:.3} s, and {} s is trimmed at each end",
                t1 - t0,
                opts.trim_s
            ),
        });
    }
    let n = log.n;
    let pick = |v: &[f64]| -> Vec<f64> {
        keep.iter()
            .flat_map(|&k| v[k * n..(k + 1) * n].iter().copied())
            .collect()
    };
    Ok(Samples {
        n,
        time: keep.iter().map(|&k| log.time[k]).collect(),
        q: pick(log.q),
        qd: pick(qd),
        qdd: pick(qdd),
        tau: pick(log.tau),
    })
}

/// Checks the log's shape, finiteness and time order.
fn check(log: &Log<'_>) -> Result<()> {
    let (n, len) = (log.n, log.time.len());
    let signals = [
        ("q", Some(log.q)),
        ("qd", log.qd),
        ("qdd", log.qdd),
        ("torque", Some(log.tau)),
    ];
    for (what, v) in signals.iter().filter_map(|(w, v)| v.map(|v| (w, v))) {
        if n == 0 || v.len() != len * n {
            return Err(IdentError::Length {
                what: (*what).to_owned(),
                got: v.len(),
                expected: len * n,
            });
        }
        if let Some(k) = v.iter().position(|x| !x.is_finite()) {
            return Err(IdentError::NonFinite {
                what: (*what).to_owned(),
                sample: k / n,
                joint: Some(k % n + 1),
                value: v[k],
            });
        }
    }
    if let Some(k) = log.time.iter().position(|t| !t.is_finite()) {
        return Err(IdentError::NonFinite {
            what: "time".to_owned(),
            sample: k,
            joint: None,
            value: log.time[k],
        });
    }
    if let Some(k) = (1..len).find(|&k| log.time[k] <= log.time[k - 1]) {
        return Err(IdentError::Signal {
            reason: format!("time does not increase at sample {k}"),
        });
    }
    Ok(())
}

/// The uniform grid over the (checked) log's span, within its budget.
fn grid(log: &Log<'_>, opts: &Prepare) -> Result<Vec<f64>> {
    let len = log.time.len();
    if !(opts.rate_hz.is_finite() && opts.rate_hz > 0.0) || len < 2 {
        return Err(IdentError::Signal {
            reason: format!(
                "resampling needs 2 samples or more and a positive rate (got {len} samples, {} Hz)",
                opts.rate_hz
            ),
        });
    }
    let (t0, t1) = (log.time[0], log.time[len - 1]);
    let count = ((t1 - t0) * opts.rate_hz).floor() + 1.0;
    if !count.is_finite() || count > MAX_GRID as f64 {
        return Err(IdentError::Budget {
            what: "resampled log (samples)".to_owned(),
            value: count.min(usize::MAX as f64) as usize,
            limit: MAX_GRID,
        });
    }
    Ok((0..count as usize)
        .map(|k| (t0 + k as f64 / opts.rate_hz).min(t1))
        .collect())
}

/// The base regressor W stacked over `samples` (n rows per sample) and the torques beside it.
pub fn stack(
    reg: &Regressor,
    base: &BaseParameters,
    samples: &Samples,
) -> Result<(DMatrix<f64>, DVector<f64>)> {
    let n = reg.dof();
    let rows = samples.len().saturating_mul(n);
    if rows > MAX_ROWS {
        return Err(IdentError::Budget {
            what: "stacked regressor rows (samples × joints); decimate more".to_owned(),
            value: rows,
            limit: MAX_ROWS,
        });
    }
    let mut w = DMatrix::zeros(rows, base.rank());
    let mut tau = DVector::zeros(rows);
    let mut y = DMatrix::zeros(n, reg.parameters());
    let mut yb = DMatrix::zeros(n, base.rank());
    for k in 0..samples.len() {
        let (q, qd, qdd) = samples.state(k);
        reg.compute_into(q, qd, qdd, &mut y)?;
        base.reduce_into(&y, &mut yb);
        w.view_mut((k * n, 0), (n, base.rank())).copy_from(&yb);
        tau.rows_mut(k * n, n).copy_from_slice(samples.torque(k));
    }
    Ok((w, tau))
}

/// The torques (row-major, n per sample) that the base parameters `beta` predict on `samples`.
pub fn predict(
    reg: &Regressor,
    base: &BaseParameters,
    beta: &DVector<f64>,
    samples: &Samples,
) -> Result<Vec<f64>> {
    let mut y = DMatrix::zeros(reg.dof(), reg.parameters());
    let mut yb = DMatrix::zeros(reg.dof(), base.rank());
    let mut t = DVector::zeros(reg.dof());
    let mut out = Vec::with_capacity(samples.tau.len());
    for k in 0..samples.len() {
        let (q, qd, qdd) = samples.state(k);
        reg.compute_into(q, qd, qdd, &mut y)?;
        base.reduce_into(&y, &mut yb);
        yb.mul_to(beta, &mut t);
        out.extend(t.iter());
    }
    Ok(out)
}

/// Per joint, the RMS of `samples`' torque minus `predicted` (row-major, n per sample) [N·m].
pub fn rms(samples: &Samples, predicted: &[f64]) -> Vec<f64> {
    let n = samples.n;
    let count = samples.len().max(1) as f64;
    (0..n)
        .map(|j| {
            let ss: f64 = (0..samples.len())
                .map(|k| (samples.tau[k * n + j] - predicted[k * n + j]).powi(2))
                .sum();
            (ss / count).sqrt()
        })
        .collect()
}
