//! One campaign run on the simulated arm, and the calibration of the monitor's thresholds on
//! fault-free runs.
//!
//! A run starts at rest at the operating point θe (the spec's `operating_point_deg`, or
//! [`default_operating_point`] of the arm) plus its random offset (so that most runs
//! begin with a short settling move, and the faults arrive while the arm moves or after it has
//! settled), injects its fault at its onset, and records what the monitor said: false alarms
//! before the onset, the first alarm after it, the diagnosis. It stops as soon as the fault has
//! been detected and diagnosed, or at the end of the run.

use crate::calibrate::{Calibration, CalibrationOptions, Sequence, calibrate};
use crate::campaign::{ArmLimits, CalibrationSpec, CampaignSpec, RunSpec};
use crate::error::{FdiError, Result, invalid};
use crate::monitor::MonitorOptions;
use crate::monitored_loop::{LoopOptions, LoopTick, MonitoredLoop, Plant};
use crate::record::{FaultKind, InjectedFault, RunRecord};
use crate::uncertainty::ModelDraw;
use ftarm_control::{Arm, Design, DesignOptions, design};
use ftarm_dynamics::{CoulombFriction, Fault, FaultSet, Model, SimOptions};
use ftarm_kinematics::Robot;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use std::sync::Arc;

/// The default operating point of an arm whose spec or scenario gives none [rad]: each joint at
/// the middle of its limits, a continuous joint (limits a full turn or more apart, or infinite)
/// at 0. The middle of the range keeps the arm as far from its stops as it can be, whatever
/// its geometry.
pub fn default_operating_point(arm: &Arm) -> Vec<f64> {
    arm.robot()
        .chain()
        .joints()
        .iter()
        .map(|j| {
            let (lo, hi) = (j.limits.min, j.limits.max);
            if !(lo.is_finite() && hi.is_finite()) || hi - lo >= std::f64::consts::TAU {
                0.0
            } else {
                0.5 * (lo + hi)
            }
        })
        .collect()
}

/// The controller design options of an arm whose spec or scenario gives no controller block,
/// at period `dt` [s], about the operating point `q_e` [rad]: the control crate's default,
/// whose controller poles are the robot file's own (`servo_poles_rad_s`: the paper arm's
/// documented pairs in fixtures/sirts.json) or else derived per joint from the linearised model
/// at the operating point and the amplifier's voltage budget. The one place where that choice
/// is made for the fdi crate.
pub fn default_design_options(arm: &Arm, q_e: &[f64], dt: f64) -> Result<DesignOptions> {
    let n = arm.dof();
    if q_e.len() != n {
        return Err(invalid(
            "operating_point",
            format!("{} values for {n} joints", q_e.len()),
        ));
    }
    Ok(DesignOptions {
        dt,
        ..DesignOptions::default()
    })
}

/// Seed offset of the calibration runs, so that they never coincide with campaign runs.
const CALIBRATION_SEED_SALT: u64 = 0x9e37_79b9_7f4a_7c15;

/// The calibrated thresholds of every channel.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MonitorCalibration {
    /// Fault-free runs used.
    pub runs: usize,
    /// Per channel (torque channels of joints 1…n, then innovation channels).
    pub channels: Vec<Calibration>,
    /// The thresholds, in normalised units, as given to [`MonitorOptions::channel_thresholds`].
    pub thresholds: Vec<f64>,
    /// The thresholds in physical units: torque [N·m] for joints 1…n.
    pub torque_threshold: Vec<f64>,
    /// Innovation thresholds [rad] for joints 1…n.
    pub innovation_threshold: Vec<f64>,
}

/// Everything a campaign run needs, shared by the workers (immutable).
#[derive(Debug, Clone)]
pub struct CampaignSetup {
    robot: Arc<Robot>,
    model: Arc<Model>,
    design: Arc<Design>,
    spec: CampaignSpec,
    monitor: MonitorOptions,
    sim: SimOptions,
}

impl CampaignSetup {
    /// The setup for `spec` on `arm` (any number of joints) at the spec's operating point
    /// (`operating_point_deg`; none: [`default_operating_point`]), with the spec's controller
    /// (none: [`default_design_options`]) at the spec's period and `monitor` (`None`:
    /// [`MonitorOptions::for_model`]). Validates the spec.
    pub fn new(arm: &Arm, spec: &CampaignSpec, monitor: Option<MonitorOptions>) -> Result<Self> {
        spec.validate(&Self::limits(arm))?;
        if let Some(u) = &spec.uncertainty {
            u.check_arm(arm.robot())?;
        }
        let q_e: Vec<f64> = match &spec.operating_point_deg {
            Some(q) => q.iter().map(|d| d.to_radians()).collect(),
            None => default_operating_point(arm),
        };
        let op = ftarm_control::operating_point::from_joints(arm, &q_e)?;
        let opts = match &spec.controller {
            Some(c) => DesignOptions {
                controller_poles: c
                    .poles
                    .iter()
                    .flatten()
                    .map(|&p| nalgebra::Complex::new(p, 0.0))
                    .collect(),
                observer_factor: c.observer_speedup.unwrap_or(4.0),
                dt: spec.dt_s,
                ..DesignOptions::default()
            },
            None => default_design_options(arm, &q_e, spec.dt_s)?,
        };
        let d = design(arm, &op, &opts)?;
        let monitor = match monitor {
            Some(m) => m,
            None => MonitorOptions::for_model_at(arm.model(), &spec.noise, spec.dt_s)?,
        };
        Ok(Self {
            robot: Arc::new(arm.robot().clone()),
            model: arm.model().clone(),
            design: Arc::new(d),
            spec: spec.clone(),
            monitor,
            sim: SimOptions::default(),
        })
    }

    /// The arm's limits for spec validation (joints, amplifier range).
    pub fn limits(arm: &Arm) -> ArmLimits {
        let v = arm.model().voltage_limit();
        ArmLimits {
            dof: arm.dof(),
            v_max: v.iter().copied().fold(f64::INFINITY, f64::min),
        }
    }

    /// The monitor options in use.
    pub fn monitor(&self) -> &MonitorOptions {
        &self.monitor
    }
    /// The spec.
    pub fn spec(&self) -> &CampaignSpec {
        &self.spec
    }

    /// The dynamics fault of an injected one.
    pub fn fault_of(f: &InjectedFault) -> Fault {
        use ftarm_dynamics::FaultKind as K;
        let kind = match f.kind {
            FaultKind::ActuatorStuck => K::AmplifierStuck {
                joint: f.joint,
                voltage: f.magnitude,
            },
            FaultKind::ActuatorGainLoss => K::AmplifierGain {
                joint: f.joint,
                factor: 1.0 - f.magnitude,
            },
            FaultKind::EncoderOffset => K::EncoderOffset {
                joint: f.joint,
                offset: f.magnitude,
            },
        };
        Fault::new(kind, f.onset_s)
    }

    /// The number of joints.
    pub fn dof(&self) -> usize {
        self.model.dof()
    }
    /// The controller design (its `op.q_e` is the campaign's operating point).
    pub fn design(&self) -> &Design {
        &self.design
    }

    fn start(&self, run: &RunSpec) -> Result<Vec<f64>> {
        let q_e = &self.design.op.q_e;
        if run.start_offset_rad.len() != q_e.len() {
            return Err(invalid(
                "start_offset_rad",
                format!(
                    "{} offsets for {} joints",
                    run.start_offset_rad.len(),
                    q_e.len()
                ),
            ));
        }
        Ok(q_e
            .iter()
            .zip(&run.start_offset_rad)
            .map(|(q, o)| q + o)
            .collect())
    }

    /// The true arm of a run's draw: the model rebuilt from the perturbed robot description
    /// ([`ModelDraw::true_robot`]), its friction law and noises. Needs only the draw (e.g. read
    /// back from a line of `runs.jsonl`).
    pub fn plant(&self, draw: &ModelDraw) -> Result<Plant> {
        let robot = draw.true_robot(&self.robot)?;
        let model = if self.model.has_fast_path() {
            Model::new(&robot)?
        } else {
            Model::new_general(&robot)?
        }
        .with_forward_algorithm(self.model.forward_algorithm());
        Ok(Plant {
            model: Arc::new(model),
            coulomb: draw.smooth_friction.then(CoulombFriction::smooth),
            encoder_noise_std_rad: draw.encoder_noise_std_rad,
            current_noise_std_a: draw.current_noise_std_a,
        })
    }

    /// Run `id` of the campaign replayed alone: the same record as in the campaign's
    /// `runs.jsonl` (same draws: [`CampaignSpec::run_for`] is independent of order and shards),
    /// given the same monitor options (the calibrated ones: [`Self::with_monitor`]).
    pub fn replay(&self, id: usize) -> Result<RunRecord> {
        if id >= self.spec.runs {
            return Err(invalid(
                "run",
                format!("{id} is not a run of this {}-run campaign", self.spec.runs),
            ));
        }
        self.simulate(&self.spec.run_for(id, self.dof()))
    }

    fn make_loop(&self, run: &RunSpec, monitor: &MonitorOptions) -> Result<MonitoredLoop> {
        let faults = match &run.fault {
            Some(f) => FaultSet::new().with(Self::fault_of(f)),
            None => FaultSet::new(),
        };
        let opts = LoopOptions {
            sim: self.sim,
            faults,
            noise: self.spec.noise,
            noise_seed: run.noise_seed,
            ..LoopOptions::default()
        };
        let plant = run.model.as_ref().map(|d| self.plant(d)).transpose()?;
        let mut ml = MonitoredLoop::with_plant(
            self.design.clone(),
            self.model.clone(),
            plant.as_ref(),
            &self.start(run)?,
            &opts,
            monitor,
        )?;
        if let (Some(t), Some(seed)) = (&self.spec.task, run.task_seed) {
            let limits: Vec<(f64, f64)> =
                self.model.limits().iter().map(|l| (l.min, l.max)).collect();
            ml.set_task(t.draw(
                seed,
                self.design.op.q_e.as_slice(),
                &limits,
                self.spec.duration_s,
            ))?;
        }
        Ok(ml)
    }

    /// Simulates one run and scores the monitor's output (see the module docs).
    pub fn simulate(&self, run: &RunSpec) -> Result<RunRecord> {
        let mut ml = self.make_loop(run, &self.monitor)?;
        let ticks = (self.spec.duration_s / ml.dt()).round() as u64;
        let onset = run.fault.map_or(f64::INFINITY, |f| f.onset_s);
        let effect_end = onset + self.spec.deadline_s;
        let mut false_alarms = 0;
        let mut first_false = None;
        let mut detection = None;
        let mut peak_torque = 0.0f64;
        let mut end = 0.0;
        let dt = ml.dt();
        for _ in 0..ticks {
            let tk = ml.tick()?;
            let t = tk.t;
            end = t + dt;
            let m = &tk.monitor;
            if tk.t < onset {
                if let Some((_, e)) = m.raised {
                    false_alarms += 1;
                    first_false.get_or_insert(e.time);
                }
            } else {
                // An alarm raised at or after the onset, on any channel: a false alarm still
                // up from before the onset is not a detection of the fault.
                if detection.is_none() && m.raised.is_some() {
                    detection = Some(tk.t);
                }
                if tk.t <= effect_end
                    && let Some(f) = run.fault
                {
                    peak_torque = peak_torque.max(tk.fault_torque[f.joint].abs());
                }
            }
            if detection.is_some()
                && t >= effect_end
                && ml
                    .monitor()
                    .diagnoses()
                    .iter()
                    .any(|d| d.alarm_time >= onset)
            {
                break;
            }
        }
        let diagnosis = match (run.fault, detection) {
            (Some(_), Some(_)) => ml
                .monitor()
                .diagnoses()
                .iter()
                .find(|d| d.alarm_time >= onset)
                .copied(),
            (None, _) => ml.monitor().diagnoses().first().copied(),
            (Some(_), None) => None,
        };
        let (fault_effect, effective) = self.fault_effect(run, peak_torque);
        Ok(RunRecord {
            id: run.id,
            fault: run.fault,
            duration_s: if run.fault.is_some() {
                end
            } else {
                self.spec.duration_s
            },
            false_alarms,
            first_false_alarm_s: first_false,
            detection_s: detection,
            delay_s: detection.map(|t| t - onset),
            diagnosis: diagnosis.map(|d| d.location),
            diagnosis_s: diagnosis.map(|d| d.time),
            fault_effect,
            effective,
            model_draw: run.model.clone(),
            error: None,
        })
    }

    /// Runs `run` tick by tick over the spec's duration with the setup's monitor, handing
    /// every tick to `f` until it returns `false`: the loop [`Self::simulate`] scores, for
    /// callers that score it their own way ([`crate::sweep`]).
    pub fn trace(&self, run: &RunSpec, mut f: impl FnMut(&LoopTick) -> bool) -> Result<()> {
        let mut ml = self.make_loop(run, &self.monitor)?;
        let ticks = (self.spec.duration_s / ml.dt()).round() as u64;
        for _ in 0..ticks {
            if !f(ml.tick()?) {
                break;
            }
        }
        Ok(())
    }

    /// The fault's effect (the peak fault torque over the deadline for an actuator fault [N·m],
    /// the offset for a sensor fault [rad]) and whether it exceeds its channel's threshold.
    pub(crate) fn fault_effect(
        &self,
        run: &RunSpec,
        peak_torque: f64,
    ) -> (Option<f64>, Option<bool>) {
        match run.fault {
            None => (None, None),
            Some(f) => {
                let effect = match f.kind.component() {
                    crate::record::Component::Actuator => peak_torque,
                    crate::record::Component::Sensor => f.magnitude.abs(),
                };
                let channel = match f.kind.component() {
                    crate::record::Component::Actuator => f.joint,
                    crate::record::Component::Sensor => self.dof() + f.joint,
                };
                (Some(effect), self.threshold(channel).map(|h| effect > h))
            }
        }
    }

    /// The threshold of channel `c` in physical units (torque channels [N·m] of joints 1…n,
    /// then innovation channels [rad]) at the operating point (schedule 0), for the fixed and
    /// adaptive rules; `None` for CUSUM and GLR, whose thresholds are not in residual units.
    pub fn threshold(&self, c: usize) -> Option<f64> {
        use crate::decision::RuleSpec;
        let rule = &self.monitor.rule;
        if !matches!(rule, RuleSpec::Fixed { .. } | RuleSpec::Adaptive { .. }) {
            return None;
        }
        let h = self
            .monitor
            .channel_thresholds
            .as_ref()
            .map_or(rule.threshold(), |t| t[c]);
        let n = self.dof();
        let scale = if c < n {
            self.monitor.scales.torque[c]
        } else {
            self.monitor.scales.innovation[c - n]
        };
        Some(h * scale)
    }

    /// Calibrates every channel's threshold on `spec.runs` fault-free runs, in parallel; returns
    /// the calibration and the monitor options with the thresholds set.
    pub fn calibrate(
        &self,
        spec: &CalibrationSpec,
    ) -> Result<(MonitorCalibration, MonitorOptions)> {
        if spec.runs == 0 {
            return Err(invalid("calibration.runs", "must be at least 1"));
        }
        // Calibration runs: fault-free, start offsets and noise seeded apart from the campaign.
        let mut cal_spec = self.spec.clone();
        cal_spec.seed = self.spec.seed ^ CALIBRATION_SEED_SALT;
        cal_spec.families.clear();
        cal_spec.fault_free_per_cycle = 1;
        cal_spec.runs = spec.runs;
        let base = MonitorOptions {
            channel_thresholds: None,
            ..self.monitor.clone()
        };
        let n = self.dof();
        let sequences: Vec<Vec<Vec<f64>>> = (0..spec.runs)
            .into_par_iter()
            .map(|i| -> Result<Vec<Vec<f64>>> {
                let run = cal_spec.run_for(i, n);
                let mut ml = self.make_loop(&run, &base)?;
                let ticks = (self.spec.duration_s / ml.dt()).round() as usize;
                let mut ch: Vec<Vec<f64>> = (0..2 * n).map(|_| Vec::with_capacity(ticks)).collect();
                for _ in 0..ticks {
                    let m = &ml.tick()?.monitor;
                    for j in 0..n {
                        ch[j].push(m.tau_f[j] / base.scales.torque[j]);
                        ch[n + j].push(m.innovation[j] / base.scales.innovation[j]);
                    }
                }
                Ok(ch)
            })
            .collect::<Result<_>>()?;
        let dt = self.design.digital.observer.dt;
        let mut channels = Vec::with_capacity(2 * n);
        for c in 0..2 * n {
            let seqs: Vec<Sequence<'_>> = sequences
                .iter()
                .map(|s| Sequence {
                    values: &s[c],
                    schedule: None,
                })
                .collect();
            let options = CalibrationOptions {
                floor: self.channel_floor(c, spec.options.floor, &base),
                ..spec.options.clone()
            };
            channels.push(calibrate(&base.rule, &seqs, dt, &options).map_err(|e| {
                FdiError::Calibration {
                    reason: format!("channel {c}: {e}"),
                }
            })?);
        }
        let thresholds: Vec<f64> = channels.iter().map(|c| c.threshold).collect();
        let monitor = MonitorOptions {
            channel_thresholds: Some(thresholds.clone()),
            ..base.clone()
        };
        let cal = MonitorCalibration {
            runs: spec.runs,
            torque_threshold: (0..n)
                .map(|j| thresholds[j] * base.scales.torque[j])
                .collect(),
            innovation_threshold: (0..n)
                .map(|j| thresholds[n + j] * base.scales.innovation[j])
                .collect(),
            channels,
            thresholds,
        };
        Ok((cal, monitor))
    }

    /// The calibration floor of channel `c` in its normalised units: `floor` × the stick band
    /// 2·N·Fs_j of joint j for a torque channel, divided by the channel's scale; `floor` itself
    /// for an innovation channel; never below the calibration's own default floor. The stick
    /// band was the whole default torque scale before the scale became a sum of worst-case
    /// bounds ([`crate::Scales::from_model`]): a calibrated threshold keeps its physical floor
    /// and does not grow with the bounds' conservative terms (quantisation, transient margin),
    /// which the calibration is there to replace by what the fault-free runs show.
    fn channel_floor(&self, c: usize, floor: f64, monitor: &MonitorOptions) -> f64 {
        let n = self.dof();
        if c >= n {
            return floor;
        }
        let stick_band = 2.0 * self.model.coulomb_joint()[c];
        (floor * stick_band / monitor.scales.torque[c]).max(CalibrationOptions::default().floor)
    }

    /// The same setup with other monitor options (e.g. the calibrated ones).
    pub fn with_monitor(&self, monitor: MonitorOptions) -> Self {
        Self {
            monitor,
            ..self.clone()
        }
    }
}
