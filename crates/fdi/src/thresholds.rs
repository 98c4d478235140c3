//! Thresholds of the momentum monitor from fault-free data, and the thresholds file.
//!
//! Each channel (torque residual r_j [N·m], encoder channel e_j [rad]) is calibrated on its own
//! from fault-free logs, streamed: [`ThresholdCalibrator::push`] takes one sample at a time
//! and keeps only block maxima and running sums. With a persistence of k samples an alarm needs
//! k consecutive exceedances, so the score of a sample is the smallest |x| of the last k
//! (the rolling minimum, as [`crate::calibrate`]). The data is cut into blocks of `block_s`
//! seconds of log time (irregular sampling is fine) and the block maxima M are kept. For a
//! target false-alarm rate λ [per hour] a block may hold an alarm with probability
//! p = λ·T_b/3600, and the threshold is, by the method asked:
//!
//! - [`ThresholdMethod::Gumbel`] — an extreme-value fit: the Gumbel law of the block maxima
//!   fitted by moments (β = s·√6/π, μ = m̄ − γ·β; Coles 2001, §3.1–3.3),
//!   h = μ − β·ln(−ln(1 − p)), never below (1 + margin) × the largest block maximum;
//! - [`ThresholdMethod::Quantile`] — no law assumed: h = (1 + margin) × the empirical (1 − p)
//!   quantile of the block maxima (linear interpolation). The data cannot show rates below one
//!   block in all the blocks seen: when 1 − p is above the largest plotting position the
//!   quantile is the largest maximum, and [`ChannelFit::quantile_capped`] says so.
//!
//! Both report the rate the Gumbel fit predicts at h. The threshold is never below `floor`
//! (a noise-free simulation's residual is exactly zero).
//!
//! **A model that fits badly** shows up as large torque thresholds. The report
//! ([`FitReport`]) gives, per joint, the residual's RMS and mean (bias) beside the RMS of the
//! joint's input torque: a joint whose residual RMS exceeds `bad_fit_fraction` of its torque
//! RMS is named in [`FitReport::bad_joints`] with that fraction ([`FitReport::lines`]).

use crate::calibrate::gumbel_fit;
use crate::error::{FdiError, Result, invalid, non_negative, positive};
use crate::momentum::{InputLevel, MomentumOptions};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Seconds per hour.
const SECONDS_PER_HOUR: f64 = 3600.0;

/// How a channel's threshold is set from its block maxima (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ThresholdMethod {
    /// Gumbel fit of the block maxima (extreme-value).
    #[default]
    Gumbel,
    /// Empirical quantile of the block maxima with a margin.
    Quantile,
}

/// Tunables of the calibration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ThresholdOptions {
    /// The method. Default Gumbel.
    pub method: ThresholdMethod,
    /// Target false-alarm rate per channel [alarms per hour]. Default 1.
    pub false_alarms_per_hour: f64,
    /// Block duration T_b [s] (log time). Default 0.1 s.
    pub block_s: f64,
    /// Persistence k of the alarms the thresholds are for [samples]. Default 3.
    pub persistence: usize,
    /// Margin over the largest block maximum (Gumbel) or the quantile (Quantile). Default 0.1.
    pub margin: f64,
    /// Fewest complete blocks per channel. Default 20.
    pub min_blocks: usize,
    /// Smallest torque threshold [N·m]. Default 1e-9.
    pub floor_torque: f64,
    /// Smallest encoder threshold [rad]. Default 1e-12.
    pub floor_encoder: f64,
    /// A joint whose residual RMS exceeds this fraction of its torque RMS fits badly. Default
    /// 0.1.
    pub bad_fit_fraction: f64,
}

impl Default for ThresholdOptions {
    fn default() -> Self {
        Self {
            method: ThresholdMethod::Gumbel,
            false_alarms_per_hour: 1.0,
            block_s: 0.1,
            persistence: 3,
            margin: 0.1,
            min_blocks: 20,
            floor_torque: 1e-9,
            floor_encoder: 1e-12,
            bad_fit_fraction: 0.1,
        }
    }
}

impl ThresholdOptions {
    fn validate(&self) -> Result<()> {
        positive("false_alarms_per_hour", self.false_alarms_per_hour)?;
        positive("block_s", self.block_s)?;
        non_negative("margin", self.margin)?;
        positive("floor_torque", self.floor_torque)?;
        positive("floor_encoder", self.floor_encoder)?;
        positive("bad_fit_fraction", self.bad_fit_fraction)?;
        if self.persistence == 0 {
            return Err(invalid("persistence", "must be at least 1 sample"));
        }
        let p = self.false_alarms_per_hour * self.block_s / SECONDS_PER_HOUR;
        if p >= 1.0 {
            return Err(invalid(
                "false_alarms_per_hour",
                format!(
                    "{} alarms/hour allows one in every {} s block: lower it or shorten the blocks",
                    self.false_alarms_per_hour, self.block_s
                ),
            ));
        }
        Ok(())
    }
}

/// How one channel's threshold came out.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChannelFit {
    /// The threshold [N·m or rad].
    pub threshold: f64,
    /// Complete blocks fitted.
    pub blocks: usize,
    /// Largest block maximum (persistence-filtered) [N·m or rad].
    pub max_block: f64,
    /// Gumbel location μ and scale β of the block maxima.
    pub gumbel: [f64; 2],
    /// Rate the Gumbel fit predicts at the threshold [alarms/hour].
    pub predicted_false_alarms_per_hour: f64,
    /// Quantile method: the asked quantile was beyond the data (the largest maximum was used).
    pub quantile_capped: bool,
    /// RMS of the channel over the data [N·m or rad].
    pub rms: f64,
    /// Mean of the channel over the data (a bias) [N·m or rad].
    pub mean: f64,
}

/// One joint of the fit report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointFit {
    /// Joint name.
    pub joint: String,
    /// The torque channel.
    pub torque: ChannelFit,
    /// The encoder channel.
    pub encoder: ChannelFit,
    /// RMS of the joint's input torque over the data [N·m].
    pub input_rms: f64,
    /// torque.rms / input_rms; `None` when the joint carried no torque.
    pub relative_residual: Option<f64>,
}

/// What the calibration saw, per joint, and which joints the model fits badly.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitReport {
    /// Per joint, in model order.
    pub joints: Vec<JointFit>,
    /// Joints (from 0) whose relative residual exceeds `bad_fit_fraction`, worst first.
    pub bad_joints: Vec<usize>,
    /// The fraction used.
    pub bad_fit_fraction: f64,
    /// Fault-free log time used [h].
    pub hours: f64,
    /// Samples used.
    pub samples: usize,
}

impl FitReport {
    /// One line per badly fitting joint: name, residual RMS, its share of the torque RMS, bias.
    pub fn lines(&self) -> Vec<String> {
        self.bad_joints
            .iter()
            .map(|&j| {
                let f = &self.joints[j];
                format!(
                    "joint {} ({}) fits badly: residual RMS {:.3} N·m is {:.0} % of its torque RMS \
                     {:.3} N·m (bias {:+.3} N·m); threshold {:.3} N·m",
                    j + 1,
                    f.joint,
                    f.torque.rms,
                    100.0 * f.relative_residual.unwrap_or(f64::INFINITY),
                    f.input_rms,
                    f.torque.mean,
                    f.torque.threshold
                )
            })
            .collect()
    }
}

/// A thresholds file: what [`crate::MomentumMonitor::new`] takes, and how it was obtained.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MomentumThresholds {
    /// Joint names, model order.
    pub joints: Vec<String>,
    /// Torque thresholds per joint [N·m].
    pub torque: Vec<f64>,
    /// Encoder thresholds per joint [rad].
    pub encoder: Vec<f64>,
    /// Persistence the thresholds are for [samples].
    pub persistence: usize,
    /// The input level of the calibration logs.
    pub input: InputLevel,
    /// The observer the residuals came from (the thresholds hold for these gains only).
    pub observer: MomentumOptions,
    /// The calibration's options (method, target rate, blocks, margin).
    pub calibration: ThresholdOptions,
    /// The fit report, if calibrated.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub report: Option<FitReport>,
}

impl MomentumThresholds {
    /// The 2n thresholds in channel order (torque channels then encoder channels).
    pub fn channels(&self) -> Vec<f64> {
        self.torque.iter().chain(&self.encoder).copied().collect()
    }

    /// Checks sizes and values: one name, torque and encoder threshold per joint, each > 0.
    pub fn validate(&self) -> Result<()> {
        let n = self.joints.len();
        if self.torque.len() != n || self.encoder.len() != n || self.observer.gain_per_s.len() != n
        {
            return Err(invalid(
                "thresholds",
                format!(
                    "{n} joints but {} torque, {} encoder thresholds and {} gains",
                    self.torque.len(),
                    self.encoder.len(),
                    self.observer.gain_per_s.len()
                ),
            ));
        }
        for (j, (&a, &b)) in self.torque.iter().zip(&self.encoder).enumerate() {
            positive(&format!("torque[{j}]"), a)?;
            positive(&format!("encoder[{j}]"), b)?;
        }
        if self.persistence == 0 {
            return Err(invalid("persistence", "must be at least 1 sample"));
        }
        Ok(())
    }

    /// Writes the file whole (pretty JSON), or nothing: a temporary beside it, then a rename.
    pub fn write(&self, path: &Path) -> Result<()> {
        let text = serde_json::to_string_pretty(self).map_err(|source| FdiError::Json {
            path: path.to_path_buf(),
            line: 0,
            source,
        })?;
        let tmp = path.with_extension("json.tmp");
        let io = |source| FdiError::Io {
            path: path.to_path_buf(),
            source,
        };
        std::fs::write(&tmp, text + "\n").map_err(io)?;
        std::fs::rename(&tmp, path).map_err(io)
    }

    /// Reads and validates a thresholds file.
    pub fn read(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|source| FdiError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let t: Self = serde_json::from_str(&text).map_err(|source| FdiError::Json {
            path: path.to_path_buf(),
            line: source.line(),
            source,
        })?;
        t.validate()?;
        Ok(t)
    }
}

/// Streaming state of one channel.
#[derive(Debug, Clone, Default)]
struct ChannelAcc {
    ring: Vec<f64>,
    filled: usize,
    block_max: f64,
    maxima: Vec<f64>,
    sum: f64,
    sum_sq: f64,
}

impl ChannelAcc {
    fn push(&mut self, x: f64, k: usize, samples_in_log: usize) {
        self.sum += x;
        self.sum_sq += x * x;
        self.ring[samples_in_log % k] = x.abs();
        self.filled = (self.filled + 1).min(k);
        if self.filled == k {
            let score = self.ring.iter().copied().fold(f64::INFINITY, f64::min);
            self.block_max = self.block_max.max(score);
        }
    }
    fn close_block(&mut self) {
        if self.block_max.is_finite() {
            self.maxima.push(self.block_max);
        }
        self.block_max = f64::NEG_INFINITY;
    }
}

/// Calibrates the monitor's thresholds from fault-free samples, one at a time (module docs).
#[derive(Debug, Clone)]
pub struct ThresholdCalibrator {
    joints: Vec<String>,
    opts: ThresholdOptions,
    ch: Vec<ChannelAcc>,
    input_sq: Vec<f64>,
    block_start: Option<f64>,
    last_t: f64,
    in_log: usize,
    samples: usize,
    seconds: f64,
}

impl ThresholdCalibrator {
    /// A calibrator for the joints `joints` (model order) with `opts`.
    pub fn new(joints: &[String], opts: &ThresholdOptions) -> Result<Self> {
        opts.validate()?;
        let n = joints.len();
        let acc = ChannelAcc {
            ring: vec![0.0; opts.persistence],
            block_max: f64::NEG_INFINITY,
            ..Default::default()
        };
        Ok(Self {
            joints: joints.to_vec(),
            opts: opts.clone(),
            ch: vec![acc; 2 * n],
            input_sq: vec![0.0; n],
            block_start: None,
            last_t: 0.0,
            in_log: 0,
            samples: 0,
            seconds: 0.0,
        })
    }

    /// One fault-free sample at time `t` [s]: the residual r [N·m], the encoder channel e
    /// [rad] and the input torque [N·m] of each joint.
    pub fn push(&mut self, t: f64, residual: &[f64], encoder: &[f64], input_torque: &[f64]) {
        let n = self.joints.len();
        let start = *self.block_start.get_or_insert(t);
        if t - start >= self.opts.block_s {
            self.ch.iter_mut().for_each(ChannelAcc::close_block);
            self.block_start = Some(t);
        }
        if self.in_log > 0 {
            self.seconds += t - self.last_t;
        }
        let k = self.opts.persistence;
        for j in 0..n {
            self.ch[j].push(residual[j], k, self.in_log);
            self.ch[n + j].push(encoder[j], k, self.in_log);
            self.input_sq[j] += input_torque[j] * input_torque[j];
        }
        self.last_t = t;
        self.in_log += 1;
        self.samples += 1;
    }

    /// Ends one log: the open block is dropped (it is shorter than `block_s`) and the next
    /// sample starts a new log (persistence windows do not span logs).
    pub fn end_log(&mut self) {
        for c in &mut self.ch {
            c.block_max = f64::NEG_INFINITY;
            c.filled = 0;
        }
        self.block_start = None;
        self.in_log = 0;
    }

    /// The thresholds and the fit report. Errors: [`FdiError::NotEnoughData`] when a channel
    /// has fewer than `min_blocks` complete blocks.
    pub fn finish(
        mut self,
        input: InputLevel,
        observer: &MomentumOptions,
    ) -> Result<MomentumThresholds> {
        self.end_log();
        let n = self.joints.len();
        let mut fits = Vec::with_capacity(2 * n);
        for (c, acc) in self.ch.iter().enumerate() {
            let floor = if c < n {
                self.opts.floor_torque
            } else {
                self.opts.floor_encoder
            };
            fits.push(self.fit(acc, floor)?);
        }
        let report = self.report(&fits);
        let enc = fits.split_off(n);
        Ok(MomentumThresholds {
            joints: self.joints.clone(),
            torque: fits.iter().map(|f| f.threshold).collect(),
            encoder: enc.iter().map(|f| f.threshold).collect(),
            persistence: self.opts.persistence,
            input,
            observer: observer.clone(),
            calibration: self.opts.clone(),
            report: Some(report),
        })
    }

    fn fit(&self, acc: &ChannelAcc, floor: f64) -> Result<ChannelFit> {
        let b = acc.maxima.len();
        if b < self.opts.min_blocks.max(2) {
            return Err(FdiError::NotEnoughData {
                got: b,
                needed: self.opts.min_blocks.max(2),
            });
        }
        let (mu, beta) = gumbel_fit(&acc.maxima);
        let p = self.opts.false_alarms_per_hour * self.opts.block_s / SECONDS_PER_HOUR;
        let max_block = acc.maxima.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let (raw, capped) = match self.opts.method {
            ThresholdMethod::Gumbel => (
                (mu - beta * (-(1.0 - p).ln()).ln()).max(max_block * (1.0 + self.opts.margin)),
                false,
            ),
            ThresholdMethod::Quantile => {
                // Linear interpolation between order statistics at positions (b − 1)·q; beyond
                // the largest plotting position (b − 1)/b the data says nothing finer than
                // its largest maximum.
                let q = 1.0 - p;
                let capped = q >= (b - 1) as f64 / b as f64;
                let v = if capped {
                    max_block
                } else {
                    crate::stats::quantile(&acc.maxima, q).unwrap_or(max_block)
                };
                (v * (1.0 + self.opts.margin), capped)
            }
        };
        let threshold = raw.max(floor);
        let predicted = if beta > 0.0 {
            let pb = 1.0 - (-(-(threshold - mu) / beta).exp()).exp();
            pb * SECONDS_PER_HOUR / self.opts.block_s
        } else {
            0.0
        };
        let s = self.samples.max(1) as f64;
        Ok(ChannelFit {
            threshold,
            blocks: b,
            max_block,
            gumbel: [mu, beta],
            predicted_false_alarms_per_hour: predicted,
            quantile_capped: capped,
            rms: (acc.sum_sq / s).sqrt(),
            mean: acc.sum / s,
        })
    }

    fn report(&self, fits: &[ChannelFit]) -> FitReport {
        let n = self.joints.len();
        let s = self.samples.max(1) as f64;
        let joints: Vec<JointFit> = (0..n)
            .map(|j| {
                let input_rms = (self.input_sq[j] / s).sqrt();
                let rel = (input_rms > 0.0).then(|| fits[j].rms / input_rms);
                JointFit {
                    joint: self.joints[j].clone(),
                    torque: fits[j].clone(),
                    encoder: fits[n + j].clone(),
                    input_rms,
                    relative_residual: rel,
                }
            })
            .collect();
        let mut bad: Vec<usize> = (0..n)
            .filter(|&j| match joints[j].relative_residual {
                Some(r) => r > self.opts.bad_fit_fraction,
                // No torque at all: any residual is unexplained.
                None => joints[j].torque.rms > 0.0,
            })
            .collect();
        let key = |j: usize| joints[j].relative_residual.unwrap_or(f64::INFINITY);
        bad.sort_by(|&a, &b| key(b).total_cmp(&key(a)));
        FitReport {
            joints,
            bad_joints: bad,
            bad_fit_fraction: self.opts.bad_fit_fraction,
            hours: self.seconds / SECONDS_PER_HOUR,
            samples: self.samples,
        }
    }
}
