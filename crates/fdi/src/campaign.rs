//! Campaign specs: fault kind × joint × onset × magnitude, seeded, validated.
//!
//! A campaign is `runs` runs. Run `i` takes slot `i mod (cells + fault_free_per_cycle)` of a
//! cycle that visits every (family, joint) cell once and then `fault_free_per_cycle` fault-free
//! runs, so every cell gets the same number of runs (± 1). Its onset, magnitude and sign are
//! drawn uniformly from the family's ranges with a ChaCha8 generator seeded with the campaign
//! seed on stream `i`: run `i` is the same whatever the order, the number of threads, or an
//! interruption — which is what `resume` needs.

use crate::calibrate::CalibrationOptions;
use crate::error::{FdiError, Result, invalid, non_negative, positive};
use crate::record::{FaultKind, InjectedFault};
use crate::task::TaskSpec;
use crate::uncertainty::{ModelDraw, UncertaintySpec};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Most runs one campaign may have: every record is kept in memory for the summary (a few
/// hundred bytes each) and the run ids are listed before the runs start. A larger `runs` is
/// refused with the number and the limit.
pub const MAX_RUNS: usize = 1_000_000;

/// Most samples (`duration_s / dt_s`) one run may have: a calibration run keeps every sample of
/// its 2n residual channels, so 10⁶ samples are 80 MB for the five-joint arm.
pub const MAX_STEPS_PER_RUN: f64 = 1e6;

/// Most samples all the calibration runs together may keep (`calibration.runs` × samples per
/// run): 2 × 10⁶ are 160 MB of residuals for the five-joint arm.
pub const MAX_CALIBRATION_SAMPLES: f64 = 2e6;

/// A family of faults: one kind, on some joints, with onset and magnitude ranges.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultFamily {
    /// The fault kind.
    pub kind: FaultKind,
    /// The joints it is injected on, 0-based (numbered from 1 in files).
    #[serde(with = "crate::one_based::joints")]
    pub joints: Vec<usize>,
    /// Magnitude range `[min, max]`, both ≥ 0: stuck voltage [V], gain fraction lost [1],
    /// encoder offset [rad].
    pub magnitude: [f64; 2],
    /// Whether the sign is drawn at random (±, equal odds); otherwise magnitudes are positive.
    #[serde(default)]
    pub signed: bool,
    /// Onset range `[min, max]` [s], `0 ≤ min ≤ max < duration`.
    pub onset_s: [f64; 2],
}

/// Measurement imperfections of the simulated encoders.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NoiseOptions {
    /// Round the measured positions to the encoder resolution 2π/(counts·N). Default true.
    pub quantise: bool,
    /// Standard deviation of white Gaussian noise added to each measured position [rad].
    /// Default 0.
    pub gaussian_std_rad: f64,
}

impl Default for NoiseOptions {
    fn default() -> Self {
        Self {
            quantise: true,
            gaussian_std_rad: 0.0,
        }
    }
}

/// The limits of the arm a spec is validated against.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmLimits {
    /// Number of joints.
    pub dof: usize,
    /// Amplifier input range ±v_max [V].
    pub v_max: f64,
}

/// A campaign: how many runs, which faults, how long, how measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CampaignSpec {
    /// Number of runs.
    pub runs: usize,
    /// Seed of every random draw (fault parameters and measurement noise).
    pub seed: u64,
    /// Duration of each run [s].
    pub duration_s: f64,
    /// Controller / monitor sampling period [s].
    pub dt_s: f64,
    /// Detection deadline: an alarm later than this after the onset counts as missed [s].
    pub deadline_s: f64,
    /// Fault families.
    pub families: Vec<FaultFamily>,
    /// Fault-free runs per cycle over the (family, joint) cells.
    pub fault_free_per_cycle: usize,
    /// Largest initial offset from the operating point, per joint, drawn uniformly in ± this
    /// [rad]; 0 starts every run at rest at the operating point.
    #[serde(default)]
    pub start_offset_rad: f64,
    /// Encoder imperfections.
    #[serde(default)]
    pub noise: NoiseOptions,
    /// Threshold calibration on fault-free runs before the campaign.
    #[serde(default)]
    pub calibration: CalibrationSpec,
    /// The operating point θe the runs start from (plus their offsets), one angle per joint
    /// [deg]; absent: the arm's default ([`crate::campaign_sim::default_operating_point`]: the
    /// middle of each joint's limits, 0 for a continuous joint).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub operating_point_deg: Option<Vec<f64>>,
    /// The controller; absent: the default design for the arm
    /// ([`crate::campaign_sim::default_design_options`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controller: Option<ControllerSpec>,
    /// How far each run's true arm is from the monitor's model ([`crate::uncertainty`]);
    /// absent: the simulated arm is the model (and the runs are what they were before the
    /// block existed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub uncertainty: Option<UncertaintySpec>,
    /// The task every run follows ([`crate::task`]: moves between waypoints around θe and
    /// holds); absent: every run regulates to θe, as before the block existed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub task: Option<TaskSpec>,
}

/// A campaign's controller block: pole placement with given poles.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSpec {
    /// Real controller poles, one pair per joint [rad/s] (canonical placement, §4.2).
    pub poles: Vec<[f64; 2]>,
    /// Observer poles as this multiple of the controller's. Default 4.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub observer_speedup: Option<f64>,
}

impl CampaignSpec {
    /// Parses a spec from JSON (no validation: call [`CampaignSpec::validate`]).
    pub fn from_json_str(text: &str) -> Result<Self> {
        serde_json::from_str(text).map_err(|e| FdiError::Json {
            path: "<campaign spec>".into(),
            line: e.line(),
            source: e,
        })
    }

    /// Checks every field against the arm: typed errors for a negative magnitude, a joint the
    /// arm lacks, an onset at or past the end, and any other unusable value.
    pub fn validate(&self, arm: &ArmLimits) -> Result<()> {
        self.validate_timing()?;
        positive("deadline_s", self.deadline_s)?;
        non_negative("start_offset_rad", self.start_offset_rad)?;
        // An offset beyond half a turn means nothing for a revolute joint, and a huge one
        // would make the uniform draw's range overflow to infinity.
        if self.start_offset_rad > std::f64::consts::PI {
            return Err(invalid(
                "start_offset_rad",
                format!(
                    "{:e} rad is more than half a turn (π)",
                    self.start_offset_rad
                ),
            ));
        }
        non_negative("noise.gaussian_std_rad", self.noise.gaussian_std_rad)?;
        if let Some(u) = &self.uncertainty {
            u.validate()?;
        }
        if let Some(t) = &self.task {
            t.validate()?;
        }
        self.validate_arm_settings(arm)?;
        if self.families.is_empty() && self.fault_free_per_cycle == 0 {
            return Err(invalid(
                "families",
                "no fault family and no fault-free run: nothing to simulate",
            ));
        }
        for (i, f) in self.families.iter().enumerate() {
            self.validate_family(i, f, arm)?;
        }
        Ok(())
    }

    /// The run count, the run length and step within their budgets, and the calibration's
    /// samples within theirs.
    fn validate_timing(&self) -> Result<()> {
        if self.runs == 0 {
            return Err(invalid("runs", "must be at least 1"));
        }
        if self.runs > MAX_RUNS {
            return Err(invalid(
                "runs",
                format!("{} is over the limit of {MAX_RUNS} runs", self.runs),
            ));
        }
        positive("duration_s", self.duration_s)?;
        positive("dt_s", self.dt_s)?;
        if self.dt_s > self.duration_s {
            return Err(invalid(
                "dt_s",
                format!(
                    "{} s is longer than the run ({} s)",
                    self.dt_s, self.duration_s
                ),
            ));
        }
        let steps = self.duration_s / self.dt_s;
        if steps > MAX_STEPS_PER_RUN {
            return Err(invalid(
                "dt_s",
                format!(
                    "{} s over a {} s run is {steps:.3e} samples, over the limit of {MAX_STEPS_PER_RUN:e} per run",
                    self.dt_s, self.duration_s
                ),
            ));
        }
        let cal = self.calibration.runs as f64 * steps;
        if cal > MAX_CALIBRATION_SAMPLES {
            return Err(invalid(
                "calibration.runs",
                format!(
                    "{} runs of {steps:.0} samples keep {cal:.3e} samples, over the limit of {MAX_CALIBRATION_SAMPLES:e}",
                    self.calibration.runs
                ),
            ));
        }
        Ok(())
    }

    /// The operating point and the controller's poles, against the arm.
    fn validate_arm_settings(&self, arm: &ArmLimits) -> Result<()> {
        if let Some(q) = &self.operating_point_deg {
            if q.len() != arm.dof {
                return Err(invalid(
                    "operating_point_deg",
                    format!("{} angles for a {}-joint arm", q.len(), arm.dof),
                ));
            }
            if let Some((i, v)) = q.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(invalid(
                    format!("operating_point_deg[{}]", i + 1),
                    format!("{v} is not finite"),
                ));
            }
        }
        if let Some(c) = &self.controller {
            if c.poles.len() != arm.dof {
                return Err(invalid(
                    "controller.poles",
                    format!("{} pole pairs for a {}-joint arm", c.poles.len(), arm.dof),
                ));
            }
            if let Some(p) = c
                .poles
                .iter()
                .flatten()
                .find(|p| !(p.is_finite() && **p < 0.0))
            {
                return Err(invalid(
                    "controller.poles",
                    format!("{p} rad/s is not a stable (negative, finite) pole"),
                ));
            }
            if let Some(k) = c.observer_speedup {
                positive("controller.observer_speedup", k)?;
            }
        }
        Ok(())
    }

    /// Family `i`: joints the arm has, finite magnitudes within the kind's range, onsets
    /// within the run, and each range in order.
    fn validate_family(&self, i: usize, f: &FaultFamily, arm: &ArmLimits) -> Result<()> {
        let kind = f.kind.to_string();
        if f.joints.is_empty() {
            return Err(invalid(format!("families[{i}].joints"), "is empty"));
        }
        for &j in &f.joints {
            if j >= arm.dof {
                return Err(FdiError::JointOutOfRange {
                    joint: j + 1,
                    dof: arm.dof,
                });
            }
        }
        for &m in &f.magnitude {
            if !m.is_finite() {
                return Err(invalid(
                    format!("families[{i}].magnitude"),
                    format!("{m} is not finite"),
                ));
            }
            if m < 0.0 {
                return Err(FdiError::NegativeMagnitude {
                    family: i,
                    kind,
                    magnitude: m,
                });
            }
            let max = match f.kind {
                FaultKind::ActuatorStuck => arm.v_max,
                FaultKind::ActuatorGainLoss => 1.0,
                FaultKind::EncoderOffset => std::f64::consts::PI,
            };
            if m > max {
                return Err(FdiError::MagnitudeOutOfRange {
                    family: i,
                    kind,
                    magnitude: m,
                    min: 0.0,
                    max,
                });
            }
        }
        if f.magnitude[0] > f.magnitude[1] {
            return Err(invalid(
                format!("families[{i}].magnitude"),
                format!("min {} is above max {}", f.magnitude[0], f.magnitude[1]),
            ));
        }
        for &t in &f.onset_s {
            if !t.is_finite() || t < 0.0 {
                return Err(invalid(
                    format!("families[{i}].onset_s"),
                    format!("{t} must be finite and >= 0"),
                ));
            }
            if t >= self.duration_s {
                return Err(FdiError::OnsetPastEnd {
                    onset_s: t,
                    duration_s: self.duration_s,
                });
            }
        }
        if f.onset_s[0] > f.onset_s[1] {
            return Err(invalid(
                format!("families[{i}].onset_s"),
                format!("min {} is above max {}", f.onset_s[0], f.onset_s[1]),
            ));
        }
        Ok(())
    }

    /// Number of (family, joint) cells.
    pub fn cells(&self) -> usize {
        self.families.iter().map(|f| f.joints.len()).sum()
    }

    /// The parameters of run `id` (see the module docs) with the start offsets of the first
    /// [`START_OFFSET_DRAWS`] joints; [`Self::run_for`] gives those of an arm of any size. Call
    /// on a validated spec.
    #[track_caller]
    pub fn run(&self, id: usize) -> RunSpec {
        self.run_for(id, START_OFFSET_DRAWS)
    }

    /// The parameters of run `id` on an arm of `dof` joints (see the module docs): one start
    /// offset per joint. Call on a validated spec.
    ///
    /// The draws of stream `id` are, in order: onset, magnitude, sign, [`START_OFFSET_DRAWS`]
    /// offsets, the noise seed, then the offsets of joints [`START_OFFSET_DRAWS`] + 1…n. So a
    /// run's fault and noise seed do not depend on the arm, and the first offsets are those of
    /// [`Self::run`]; an arm with fewer joints uses the first `dof` of them. With an
    /// `uncertainty` block, one more draw follows: the seed of the run's [`ModelDraw`] (so the
    /// other draws are those of the same spec without the block); with a `task` block, one
    /// more after it: the seed of the run's task.
    #[track_caller]
    pub fn run_for(&self, id: usize, dof: usize) -> RunSpec {
        assert!(id < self.runs, "run {id} of a {}-run campaign", self.runs);
        let cells = self.cells();
        let slot = id % (cells + self.fault_free_per_cycle);
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        rng.set_stream(id as u64);
        let fault = (slot < cells).then(|| {
            let (fam, joint) = self.cell(slot);
            let onset_s = uniform(&mut rng, fam.onset_s);
            let mut magnitude = uniform(&mut rng, fam.magnitude);
            if fam.signed && rng.random::<bool>() {
                magnitude = -magnitude;
            }
            InjectedFault {
                kind: fam.kind,
                joint,
                onset_s,
                magnitude,
            }
        });
        let offset = self.start_offset_rad;
        let draw = |rng: &mut ChaCha8Rng| {
            if offset > 0.0 {
                rng.random_range(-offset..=offset)
            } else {
                0.0
            }
        };
        let mut start_offset_rad: Vec<f64> =
            (0..START_OFFSET_DRAWS).map(|_| draw(&mut rng)).collect();
        let noise_seed = rng.random();
        start_offset_rad.extend((START_OFFSET_DRAWS..dof).map(|_| draw(&mut rng)));
        start_offset_rad.truncate(dof);
        let model = self.uncertainty.as_ref().map(|u| u.draw(rng.random(), dof));
        let task_seed = self.task.map(|_| rng.random());
        RunSpec {
            id,
            fault,
            start_offset_rad,
            noise_seed,
            model,
            task_seed,
        }
    }

    fn cell(&self, mut slot: usize) -> (&FaultFamily, usize) {
        for f in &self.families {
            if slot < f.joints.len() {
                return (f, f.joints[slot]);
            }
            slot -= f.joints.len();
        }
        unreachable!("slot below the number of cells")
    }
}

/// Number of start offsets drawn before a run's noise seed ([`CampaignSpec::run_for`]). The
/// layout of the random stream, not a limit on the arm: it is the reference arm's dof, kept so
/// that the reference campaign's runs stay what they were when offsets were drawn for five
/// joints only.
pub const START_OFFSET_DRAWS: usize = 5;

fn uniform(rng: &mut ChaCha8Rng, [lo, hi]: [f64; 2]) -> f64 {
    if hi > lo {
        rng.random_range(lo..=hi)
    } else {
        lo
    }
}

/// How the thresholds are calibrated before a campaign.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CalibrationSpec {
    /// Fault-free runs simulated for the calibration (seeded apart from the campaign's). 0
    /// keeps the default scales. Default 24.
    pub runs: usize,
    /// The calibration's tunables. Default: 1 false alarm per hour, blocks of 0.1 s, the
    /// monitor's persistence, 10 % margin, and a floor of half the stick band 2·N·Fs_j on the
    /// torque channels (N·Fs_j in N·m) and of half the default scale on the innovation channels
    /// (normalised threshold ≥ 0.5; [`crate::CampaignSetup::calibrate`]).
    pub options: CalibrationOptions,
}

/// Threshold floor of the campaign calibration: in units of the stick band 2·N·Fs_j on the torque
/// channels, of the channel's scale on the innovation channels.
pub const CALIBRATION_FLOOR: f64 = 0.5;

impl Default for CalibrationSpec {
    fn default() -> Self {
        Self {
            runs: 24,
            options: CalibrationOptions {
                floor: CALIBRATION_FLOOR,
                persistence: DEFAULT_CALIBRATION_PERSISTENCE,
                ..CalibrationOptions::default()
            },
        }
    }
}

/// Persistence assumed by the default calibration (the monitor's default) [samples].
pub const DEFAULT_CALIBRATION_PERSISTENCE: usize = 2;

/// The parameters of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSpec {
    /// Run id.
    pub id: usize,
    /// The fault to inject, if any.
    pub fault: Option<InjectedFault>,
    /// Initial offset from the operating point, per joint [rad].
    pub start_offset_rad: Vec<f64>,
    /// Seed of the run's measurement noise.
    pub noise_seed: u64,
    /// The run's true arm, drawn from the spec's `uncertainty` block; `None`: the model.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model: Option<ModelDraw>,
    /// The seed of the run's task, with the spec's `task` block.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub task_seed: Option<u64>,
}
