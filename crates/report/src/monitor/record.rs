//! What a replay writes, built sample by sample: the residuals CSV (one row in `every`,
//! streamed into any writer: a staging file, or memory when asked), the plot curves thinned
//! as they come (at most [`MAX_PLOT_POINTS`] per curve, each bucket's first, lowest and
//! highest point kept, so a one-sample spike survives), and per channel the RMS and the peak.
//! Nothing per sample is held: the log's length need not be known beforehand (the buckets
//! double whenever a curve fills up).

use crate::error::{Context, Result};
use crate::plot::{self, Mark, Panel, Series};
use crate::series::MAX_PLOT_POINTS;
use ftarm_fdi::{MomentumAlarm, MomentumChannel};
use plotters::style::{BLACK, RED};
use std::io::Write;

/// A streaming min/max thinning of one curve (the streaming form of
/// [`crate::series::decimate`]).
#[derive(Debug, Clone)]
struct Thinner {
    bucket: usize,
    filled: usize,
    first: (f64, f64),
    lo: (f64, f64),
    hi: (f64, f64),
    out: Vec<(f64, f64)>,
}

impl Thinner {
    fn new() -> Self {
        Self {
            bucket: 1,
            filled: 0,
            first: (0.0, 0.0),
            lo: (0.0, 0.0),
            hi: (0.0, 0.0),
            out: Vec::with_capacity(MAX_PLOT_POINTS + 3),
        }
    }
    fn push(&mut self, p: (f64, f64)) {
        if self.filled == 0 {
            (self.first, self.lo, self.hi) = (p, p, p);
        } else if p.1 < self.lo.1 {
            self.lo = p;
        } else if p.1 > self.hi.1 {
            self.hi = p;
        }
        self.filled += 1;
        if self.filled == self.bucket {
            self.flush();
        }
    }
    fn flush(&mut self) {
        if self.filled == 0 {
            return;
        }
        let mut pts = [self.first, self.lo, self.hi];
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        for p in pts {
            if self.out.last() != Some(&p) {
                self.out.push(p);
            }
        }
        self.filled = 0;
        if self.out.len() >= MAX_PLOT_POINTS {
            // Full: thin what is kept to half (each group's first, lowest and highest point,
            // as above) and take twice the samples per bucket from here on.
            self.out = crate::series::decimate(std::mem::take(&mut self.out), MAX_PLOT_POINTS / 2);
            self.bucket *= 2;
        }
    }
    fn finish(mut self) -> Vec<(f64, f64)> {
        self.flush();
        self.out
    }
}

/// The per-sample outputs of a replay of n joints (module docs), the residuals CSV into `W`.
#[derive(Debug)]
pub struct Recorder<W: Write> {
    n: usize,
    every: usize,
    seen: usize,
    csv: csv::Writer<W>,
    curves: Vec<Thinner>,
    sum_sq: Vec<f64>,
    peak: Vec<f64>,
    error: Option<csv::Error>,
    text: String,
}

/// Per channel (torque channels of joints 1…n, then encoder channels): RMS and peak |x|.
#[derive(Debug, Clone)]
pub struct Recorded<W> {
    /// The residuals CSV's writer, flushed.
    pub csv: W,
    /// RMS per channel [N·m or rad].
    pub rms: Vec<f64>,
    /// Largest |x| per channel [N·m or rad].
    pub peak: Vec<f64>,
    /// The thinned curves, per channel.
    pub curves: Vec<Vec<(f64, f64)>>,
}

impl<W: Write> Recorder<W> {
    /// A recorder for the joints `joints`, one CSV row in `every` written to `out`.
    pub fn new(joints: &[String], out: W, every: usize) -> Result<Self> {
        let n = joints.len();
        let mut csv = csv::WriterBuilder::new()
            .buffer_capacity(1 << 16)
            .from_writer(out);
        let mut header = vec!["t [s]".to_string()];
        header.extend(joints.iter().map(|j| format!("r_{j} [N·m]")));
        header.extend(joints.iter().map(|j| format!("e_{j} [rad]")));
        header.push("alarm_up".into());
        csv.write_record(&header)?;
        Ok(Self {
            n,
            every: every.max(1),
            seen: 0,
            csv,
            curves: vec![Thinner::new(); 2 * n],
            sum_sq: vec![0.0; 2 * n],
            peak: vec![0.0; 2 * n],
            error: None,
            text: String::with_capacity(32),
        })
    }

    /// One sample: time [s], the residual r [N·m] and encoder channel e [rad] per joint, and
    /// whether an alarm is up.
    pub fn push(&mut self, t: f64, r: &[f64], e: &[f64], alarm_up: bool) {
        for (c, &x) in r.iter().chain(e).enumerate() {
            self.curves[c].push((t, x));
            self.sum_sq[c] += x * x;
            self.peak[c] = self.peak[c].max(x.abs());
        }
        if self.seen.is_multiple_of(self.every)
            && self.error.is_none()
            && let Err(err) = self.row(t, r, e, alarm_up)
        {
            self.error = Some(err);
        }
        self.seen += 1;
    }

    /// One CSV row, each number as `f64`'s `Display` (the shortest text that reads back to
    /// the same value), formatted into one reused buffer: no allocation per row.
    fn row(&mut self, t: f64, r: &[f64], e: &[f64], alarm_up: bool) -> csv::Result<()> {
        use std::fmt::Write as _;
        for x in std::iter::once(t)
            .chain(r.iter().copied())
            .chain(e.iter().copied())
        {
            self.text.clear();
            let _ = write!(self.text, "{x}");
            self.csv.write_field(self.text.as_bytes())?;
        }
        self.csv.write_field(if alarm_up { "1" } else { "0" })?;
        self.csv.write_record(None::<&[u8]>)
    }

    /// The outputs.
    pub fn finish(self) -> Result<Recorded<W>> {
        if let Some(e) = self.error {
            return Err(e).context("residuals CSV");
        }
        let s = self.seen.max(1) as f64;
        let csv = self
            .csv
            .into_inner()
            .map_err(|e| crate::error::ReportError::Io(e.into_error()))
            .context("finishing the residuals CSV")?;
        debug_assert_eq!(self.curves.len(), 2 * self.n);
        Ok(Recorded {
            csv,
            rms: self.sum_sq.iter().map(|q| (q / s).sqrt()).collect(),
            peak: self.peak,
            curves: self.curves.into_iter().map(Thinner::finish).collect(),
        })
    }
}

/// Most alarm marks drawn per panel (every alarm is in the CSV).
const MAX_MARKS: usize = 50;

/// The SVG of one channel kind: a panel per joint, the residual, ±threshold and the alarms.
pub fn channel_plot(
    title: &str,
    joints: &[String],
    curves: &[Vec<(f64, f64)>],
    thresholds: Option<&[f64]>,
    alarms: &[MomentumAlarm],
    channel: MomentumChannel,
) -> Result<String> {
    let (sym, unit) = match channel {
        MomentumChannel::Torque => ("r", "N·m"),
        MomentumChannel::Encoder => ("e", "rad"),
    };
    let panels: Vec<Panel> = joints
        .iter()
        .enumerate()
        .map(|(j, name)| {
            let mut hlines = Vec::new();
            if let Some(h) = thresholds {
                hlines.push(Mark::new(
                    format!("±threshold {:.3e} {unit}", h[j]),
                    h[j],
                    BLACK,
                ));
                hlines.push(Mark::new("", -h[j], BLACK));
            }
            let vlines = alarms
                .iter()
                .filter(|a| a.joint == j && a.channel == channel)
                .take(MAX_MARKS)
                .enumerate()
                .map(|(k, a)| Mark::new(if k == 0 { "alarm" } else { "" }, a.time, RED))
                .collect();
            Panel {
                title: format!("joint {} ({name})", j + 1),
                y_label: format!("{sym}_{} [{unit}]", j + 1),
                series: vec![Series::solid(
                    format!("{sym}_{}", j + 1),
                    curves[j].clone(),
                    plot::joint_color(j),
                )],
                hlines,
                vlines,
                y_min_span: 0.0,
            }
        })
        .collect();
    plot::time_series(title, "t [s]", &panels)
}
