//! The accommodation scenario end to end (§5.1 and Fig. 9, after §4.3.1's fault):
//!
//! 1. **healthy**: the §4.2 controller and observer designed at θe drive the arm from θ0 = 0 to
//!    θe (the control crate's [`ClosedLoop`]), watched by the fdi crate's [`Monitor`];
//! 2. **fault**: the amplifier of joint 3 sticks at +5 V at t = 3 s;
//! 3. **detection**: the first alarm of the monitor names the joint (its channel);
//! 4. **braking**: the power of that joint is cut at once (the amplifier cannot be told to stop:
//!    it is stuck), so its brake engages after `brake_delay` (Table 1: the brake is active when
//!    power is interrupted) and holds up to `brake_capacity` — the dynamics crate's locked-joint
//!    fault; meanwhile the other joints hold where they are under a controller redesigned for
//!    the reduced arm at the detection configuration;
//! 5. **lock**: the joint stays where the brake stopped it ([`LockMode::WhereBraked`]), or it is
//!    brought back to its original position during the maintenance stop ([`LockMode::Original`],
//!    the paper's assumption, §5.1: "it is generally thought that this arm can be repositioned in
//!    its original position"; modelled as an ideal repositioning at the end of braking, the
//!    other joints holding through `maintenance_duration`);
//! 6. **reconfiguration**: the locked-joint IK gives the alternative configuration for the
//!    operating point under the chosen priority, a synchronised joint trajectory goes there
//!    within velocity and acceleration limits, tracked by the controller redesigned at the
//!    alternative configuration (re-linearised, poles re-placed for the remaining joints, the
//!    locked joint out of the state), with a computed-torque feedforward;
//! 7. **task resumed** when every joint stays within `arrival_band` of the alternative
//!    configuration.
//!
//! The result is a serialisable [`ScenarioReport`] and the time series [`ScenarioSeries`];
//! writing files and plots is the caller's (the xtask's).

use crate::error::{AccommodationError, Result};
use crate::fault_tolerance::{FaultTolerance, TaskSpace, fault_tolerance};
use crate::locked_ik::{LockedIk, LockedIkOptions, LockedIkRequest, Met};
use crate::reconfigure::{ReducedArm, ReducedController, control_err, reduce};
use crate::task::{Lock, Priority, Target, pitch_yaw_of};
use crate::trajectory::{JointTrajectory, Profile, TrajectoryLimits};
use ftarm_control::{
    Arm, ClosedLoop, DesignOptions, Implementation, LoopOptions, design, operating_point,
};
use ftarm_dynamics::{Fault, FaultKind, FaultSet, SimOptions, SimulatedArm};
use ftarm_fdi::NoiseOptions;
use ftarm_fdi::monitor::{Monitor, MonitorOptions};
use ftarm_kinematics::Robot;
use serde::{Deserialize, Serialize};

/// Number of joints of the paper's arm (the fdi monitor is fixed-size).
pub const DOF: usize = 5;

/// Where the locked joint is held during the reconfigured work.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "mode")]
pub enum LockMode {
    /// Where the brake stopped it.
    WhereBraked,
    /// Brought back to `angle` [rad] during the maintenance stop (the paper: 0, its initial
    /// position).
    Original {
        /// The angle [rad].
        angle: f64,
    },
}

/// Options of [`accommodation_scenario`].
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioOptions {
    /// Initial joint angles [rad]; `None` (default): all zero (Fig. 2).
    pub q0: Option<Vec<f64>>,
    /// Operating point [rad]; `None` (default): the paper's θe = (60°, −4°, 45°, −31°, 0°),
    /// whose tool pose is the target of the reconfiguration.
    pub q_e: Option<Vec<f64>>,
    /// The fault. Default: amplifier of joint 3 stuck at +5 V from t = 3 s (§3.3, §4.3.1).
    pub fault: Fault,
    /// Where the locked joint is held. Default the paper's: brought back to 0.
    pub lock_mode: LockMode,
    /// Task priority of the alternative configuration. Default orientation first (§5.1).
    pub priority: Priority,
    /// Time from the power cut to the brake's engagement [s]. Default 0.02 (an assumption:
    /// spring-applied brakes engage in tens of milliseconds).
    pub brake_delay: f64,
    /// Holding torque of the brake, joint side [N·m]. Default 60 (an assumption: about 70 % of
    /// the motor's stall torque N·Kc·K·10 V = 84 N·m; `f64::INFINITY` for a rigid lock).
    pub brake_capacity: f64,
    /// The locked joint counts as stopped below this speed [rad/s]. Default 1e-3.
    pub stop_speed: f64,
    /// Longest braking allowed before the scenario fails [s]. Default 1.
    pub max_braking_time: f64,
    /// Hold after the stop before moving [s]. Default 0.3.
    pub hold_time: f64,
    /// Extra hold for the maintenance stop in [`LockMode::Original`] [s]. Default 0 (ideal).
    pub maintenance_duration: f64,
    /// The trajectory profile. Default quintic.
    pub profile: Profile,
    /// Trajectory limits; `None` (default): 0.5 rad/s and 1 rad/s² on every joint.
    pub trajectory_limits: Option<TrajectoryLimits>,
    /// Time simulated after the trajectory ends [s]. Default 2.
    pub settle_time: f64,
    /// The task has resumed once every joint stays within this of the alternative
    /// configuration [rad]. Default 0.5°.
    pub arrival_band: f64,
    /// Give up when no alarm has come this long after the fault's onset [s]. Default 1.
    pub detection_deadline: f64,
    /// Controller and observer design of the full arm (the reduced arm drops the locked
    /// joint's poles).
    pub design: DesignOptions,
    /// The simulated arm (its `quantize_encoders` follows `noise.quantise`).
    pub sim: SimOptions,
    /// Encoder quantisation (default on). Gaussian noise is not modelled in this scenario.
    pub noise: NoiseOptions,
    /// The detection stage; `None` (default): [`MonitorOptions::for_model`].
    pub monitor: Option<MonitorOptions>,
    /// The locked-joint IK. Default: the crate's defaults with a working margin of 0.1° inside
    /// the joint limits (the controller settles onto the alternative configuration with a small
    /// overshoot, which must not cross a limit the configuration rests on).
    pub ik: LockedIkOptions,
    /// Record every k-th tick. Default 1.
    pub record_every: usize,
}

impl Default for ScenarioOptions {
    fn default() -> Self {
        Self {
            q0: None,
            q_e: None,
            fault: Fault::new(
                FaultKind::AmplifierStuck {
                    joint: 2,
                    voltage: 5.0,
                },
                3.0,
            ),
            lock_mode: LockMode::Original { angle: 0.0 },
            priority: Priority::OrientationFirst,
            brake_delay: 0.02,
            brake_capacity: 60.0,
            stop_speed: 1e-3,
            max_braking_time: 1.0,
            hold_time: 0.3,
            maintenance_duration: 0.0,
            profile: Profile::Quintic,
            trajectory_limits: None,
            settle_time: 2.0,
            arrival_band: 0.5f64.to_radians(),
            detection_deadline: 1.0,
            design: DesignOptions::default(),
            sim: SimOptions::default(),
            noise: NoiseOptions::default(),
            monitor: None,
            ik: LockedIkOptions {
                limit_margin: 0.1f64.to_radians(),
                ..LockedIkOptions::default()
            },
            record_every: 1,
        }
    }
}

/// The stage of the run a sample belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// Healthy arm, before the fault.
    Healthy,
    /// Fault active, not yet detected.
    Faulty,
    /// Power cut, brake engaging and stopping the joint, the others holding.
    Braking,
    /// Locked joint at rest (repositioned in the maintenance mode), the others holding.
    Hold,
    /// Following the trajectory to the alternative configuration.
    Reconfiguring,
    /// At the alternative configuration.
    Settling,
}

/// The time series (radians inside; [`ScenarioSeries::to_csv`] can write degrees).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ScenarioSeries {
    /// Time [s].
    pub t: Vec<f64>,
    /// Stage.
    pub phase: Vec<Phase>,
    /// True joint angles [rad].
    pub q: Vec<Vec<f64>>,
    /// True joint speeds [rad/s].
    pub qd: Vec<Vec<f64>>,
    /// Reference joint angles [rad] (θe before the fault; the held / trajectory reference after).
    pub q_ref: Vec<Vec<f64>>,
    /// Commanded voltages [V].
    pub v_command: Vec<Vec<f64>>,
    /// Voltages the amplifiers deliver [V] (after saturation and faults; a cut joint's motor
    /// gives no torque whatever this says).
    pub v_applied: Vec<Vec<f64>>,
    /// Tool position error to the operating point's pose [m].
    pub position_error: Vec<f64>,
    /// Tool orientation error to it [rad].
    pub orientation_error: Vec<f64>,
    /// Detection alarm up (monitor, until the accommodation takes over).
    pub alarm: Vec<bool>,
}

impl ScenarioSeries {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether empty.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// CSV with a header: `t_s, phase, theta1…, theta_ref1…, theta_dot1…, v_cmd1…, v_applied1…,
    /// position_error_m, orientation_error_{unit}, alarm`; angles in degrees when `degrees`.
    pub fn to_csv(&self, degrees: bool) -> String {
        let n = self.q.first().map_or(0, Vec::len);
        let (f, au, su) = if degrees {
            (180.0 / std::f64::consts::PI, "deg", "deg_s")
        } else {
            (1.0, "rad", "rad_s")
        };
        let mut out = String::from("t_s,phase");
        for (name, unit) in [
            ("theta", au),
            ("theta_ref", au),
            ("theta_dot", su),
            ("v_cmd", "V"),
            ("v_applied", "V"),
        ] {
            for j in 1..=n {
                out.push_str(&format!(",{name}{j}_{unit}"));
            }
        }
        out.push_str(&format!(",position_error_m,orientation_error_{au},alarm\n"));
        for r in 0..self.len() {
            let phase = serde_json::to_value(self.phase[r])
                .ok()
                .and_then(|v| v.as_str().map(str::to_owned))
                .unwrap_or_default();
            out.push_str(&format!("{},{}", self.t[r], phase));
            for (rows, s) in [
                (&self.q, f),
                (&self.q_ref, f),
                (&self.qd, f),
                (&self.v_command, 1.0),
                (&self.v_applied, 1.0),
            ] {
                for v in &rows[r] {
                    out.push_str(&format!(",{}", v * s));
                }
            }
            out.push_str(&format!(
                ",{},{},{}\n",
                self.position_error[r],
                self.orientation_error[r] * f,
                u8::from(self.alarm[r])
            ));
        }
        out
    }
}

/// The detection, as the accommodation saw it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DetectionSummary {
    /// Time of the alarm [s].
    pub time_s: f64,
    /// Delay after the fault's onset [s] (negative: a false alarm before it).
    pub delay_s: f64,
    /// The alarm channel: `torque` (fault-torque observer) or `innovation`.
    pub channel: String,
    /// The joint it names (1-based), the one whose power is cut.
    pub joint: usize,
    /// Alarms raised before the fault's onset.
    pub false_alarms: usize,
}

/// The alternative configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AlternativeSummary {
    /// Task priority.
    pub priority: Priority,
    /// Joint angles [deg].
    pub q_deg: Vec<f64>,
    /// Position error of the configuration (kinematic, what the IK gives up) [m].
    pub position_error_m: f64,
    /// Orientation error of the configuration [rad].
    pub orientation_error_rad: f64,
    /// Its pitch θ234 [deg].
    pub pitch_deg: f64,
    /// Which tasks it meets.
    pub met: Met,
    /// Joints on a limit: (joint 1-based, `min`/`max`).
    pub active_limits: Vec<(usize, String)>,
}

/// The summary of a run (degrees and seconds in the field names).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScenarioReport {
    /// Initial configuration [deg].
    pub q0_deg: Vec<f64>,
    /// Operating point θe [deg].
    pub q_e_deg: Vec<f64>,
    /// Its tool position, the target [m].
    pub target_position_m: [f64; 3],
    /// Its pitch θ234 [deg].
    pub target_pitch_deg: f64,
    /// The fault, in words.
    pub fault: String,
    /// Its onset [s].
    pub fault_onset_s: f64,
    /// The detection.
    pub detection: DetectionSummary,
    /// The joint locked (1-based).
    pub locked_joint: usize,
    /// Power cut [s] (the detection time).
    pub power_cut_s: f64,
    /// Brake engaged [s].
    pub brake_engaged_s: f64,
    /// Locked joint at rest [s].
    pub stopped_s: f64,
    /// The locked joint's angle at detection [deg].
    pub angle_at_detection_deg: f64,
    /// Where the brake stopped it [deg].
    pub braking_angle_deg: f64,
    /// How the lock is held.
    pub lock_mode: LockMode,
    /// The angle it is held at during the reconfigured work [deg].
    pub lock_angle_deg: f64,
    /// The alternative configuration.
    pub alternative: AlternativeSummary,
    /// The paper's printed alternative (60°, 18°, 0°, −8°, 0°) and its position error [m].
    pub paper_alternative_deg: Vec<f64>,
    /// Position error of the paper's printed configuration [m].
    pub paper_alternative_position_error_m: f64,
    /// Trajectory profile.
    pub profile: Profile,
    /// The reconfiguration starts [s].
    pub trajectory_start_s: f64,
    /// Its duration [s].
    pub trajectory_duration_s: f64,
    /// Peak joint speeds of the plan [deg/s].
    pub trajectory_peak_velocity_deg_s: Vec<f64>,
    /// Controller poles of the reduced arm [rad/s] (real parts; the defaults are real).
    pub reduced_poles: Vec<f64>,
    /// States of the reduced controller (2(n − 1)).
    pub reduced_states: usize,
    /// The task resumed (every joint within the band of the alternative for good) [s].
    pub task_resumed_s: Option<f64>,
    /// Final joint angles [deg].
    pub final_q_deg: Vec<f64>,
    /// Largest final deviation from the alternative configuration [deg].
    pub final_deviation_deg: f64,
    /// Final tool position error to the target [m].
    pub final_position_error_m: f64,
    /// Final tool orientation error [rad].
    pub final_orientation_error_rad: f64,
    /// Final pitch [deg].
    pub final_pitch_deg: f64,
    /// Whether every joint stayed within its limits over the whole run.
    pub limits_respected: bool,
    /// First limit violation: (time s, joint 1-based, angle deg).
    pub first_limit_violation: Option<(f64, usize, f64)>,
    /// Largest |command| over the reconfiguration and settling [V].
    pub max_command_after_fault_v: f64,
    /// Fault-tolerance measure (position task) at θe.
    pub fault_tolerance_at_q_e: FaultTolerance,
    /// Fault-tolerance measure at the alternative configuration.
    pub fault_tolerance_at_alternative: FaultTolerance,
    /// Simulated duration [s].
    pub duration_s: f64,
}

/// The report and the series of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScenarioRun {
    /// The summary.
    pub report: ScenarioReport,
    /// The time series.
    pub series: ScenarioSeries,
}

fn dyn_err(e: ftarm_dynamics::DynamicsError) -> AccommodationError {
    AccommodationError::Dynamics {
        reason: e.to_string(),
    }
}

fn fdi_err(e: ftarm_fdi::FdiError) -> AccommodationError {
    AccommodationError::Fdi {
        reason: e.to_string(),
    }
}

fn positive(what: &str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(AccommodationError::InvalidInput {
            what: what.into(),
            value: v,
        })
    }
}

fn non_negative(what: &str, v: f64) -> Result<()> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(AccommodationError::InvalidInput {
            what: what.into(),
            value: v,
        })
    }
}

/// One control period of the reduced controller after the power cut: measure, command, advance
/// the arm, predict, and record the state the period started from. `reference` is the reduced
/// (θ, θ̇, θ̈) reference, `q_ref_full` the same θ with the locked joint put back.
#[allow(clippy::too_many_arguments)]
fn reduced_tick(
    sim: &mut SimulatedArm,
    ctrl: &mut ReducedController,
    rec: &mut Recorder<'_>,
    y: &mut [f64],
    v: &mut [f64],
    reference: (&[f64], &[f64], &[f64]),
    q_ref_full: &[f64],
    phase: Phase,
    dt: f64,
) -> Result<()> {
    sim.measured_q_into(y);
    ctrl.command(y, reference.0, reference.1, reference.2, v);
    let (t, q, qd) = (sim.t(), sim.q().to_vec(), sim.qd().to_vec());
    sim.advance(v, dt).map_err(dyn_err)?;
    ctrl.predict();
    rec.push(
        t,
        phase,
        &q,
        &qd,
        q_ref_full,
        v,
        sim.applied_voltage(),
        false,
    );
    Ok(())
}

/// Recording helper.
struct Recorder<'a> {
    robot: &'a Robot,
    target: Target,
    every: u64,
    count: u64,
    series: ScenarioSeries,
    limit_violation: Option<(f64, usize, f64)>,
}

impl Recorder<'_> {
    #[allow(clippy::too_many_arguments)]
    fn push(
        &mut self,
        t: f64,
        phase: Phase,
        q: &[f64],
        qd: &[f64],
        q_ref: &[f64],
        v_cmd: &[f64],
        v_app: &[f64],
        alarm: bool,
    ) {
        if self.limit_violation.is_none() {
            for (j, joint) in self.robot.chain().joints().iter().enumerate() {
                let tol = 1e-9;
                if q[j] < joint.limits.min - tol || q[j] > joint.limits.max + tol {
                    self.limit_violation = Some((t, j + 1, q[j].to_degrees()));
                    break;
                }
            }
        }
        let k = self.count;
        self.count += 1;
        if !k.is_multiple_of(self.every) {
            return;
        }
        let x = self.robot.chain().forward_unchecked(q);
        let s = &mut self.series;
        s.t.push(t);
        s.phase.push(phase);
        s.q.push(q.to_vec());
        s.qd.push(qd.to_vec());
        s.q_ref.push(q_ref.to_vec());
        s.v_command.push(v_cmd.to_vec());
        s.v_applied.push(v_app.to_vec());
        s.position_error.push(self.target.position_error(&x));
        s.orientation_error.push(self.target.orientation_error(&x));
        s.alarm.push(alarm);
    }
}

/// Runs the scenario on `robot` (the paper's 5-joint arm; see the module docs).
pub fn accommodation_scenario(robot: &Robot, opts: &ScenarioOptions) -> Result<ScenarioRun> {
    if robot.dof() != DOF {
        return Err(AccommodationError::InvalidInput {
            what: format!("the scenario is for a {DOF}-joint arm; joints"),
            value: robot.dof() as f64,
        });
    }
    for (what, v) in [
        ("stop_speed", opts.stop_speed),
        ("max_braking_time", opts.max_braking_time),
        ("arrival_band", opts.arrival_band),
        ("detection_deadline", opts.detection_deadline),
    ] {
        positive(what, v)?;
    }
    for (what, v) in [
        ("brake_delay", opts.brake_delay),
        ("hold_time", opts.hold_time),
        ("maintenance_duration", opts.maintenance_duration),
        ("settle_time", opts.settle_time),
    ] {
        non_negative(what, v)?;
    }
    if opts.brake_capacity.is_nan() || opts.brake_capacity < 0.0 {
        return Err(AccommodationError::InvalidInput {
            what: "brake_capacity".into(),
            value: opts.brake_capacity,
        });
    }
    if opts.record_every == 0 {
        return Err(AccommodationError::InvalidInput {
            what: "record_every".into(),
            value: 0.0,
        });
    }
    let chain = robot.chain();
    let arm = Arm::new(robot.clone()).map_err(control_err)?;
    let model = arm.model().clone();
    let q0 = opts.q0.clone().unwrap_or_else(|| vec![0.0; DOF]);
    chain.check_q(&q0)?;
    let q_e = opts
        .q_e
        .clone()
        .unwrap_or_else(|| operating_point::paper_q_e().to_vec());
    let op = operating_point::from_joints(&arm, &q_e).map_err(control_err)?;
    let x_e = chain.forward(&q_e)?;
    let target = Target::from_pose(&x_e);
    let (target_pitch, _) = pitch_yaw_of(&x_e.rotation, q_e[0]);

    // 1–3: healthy loop + monitor until the first alarm.
    let full_design = design(&arm, &op, &opts.design).map_err(control_err)?;
    let sim_opts = SimOptions {
        quantize_encoders: opts.noise.quantise,
        ..opts.sim
    };
    let loop_opts = LoopOptions {
        implementation: Implementation::Discrete,
        sim: sim_opts,
        faults: FaultSet::new().with(opts.fault),
    };
    let mut cl =
        ClosedLoop::new(full_design, model.clone(), &q0, &loop_opts).map_err(control_err)?;
    let dt = cl.dt();
    let monitor_opts = match &opts.monitor {
        Some(m) => m.clone(),
        None => MonitorOptions::for_model(&model, &opts.noise).map_err(fdi_err)?,
    };
    let mut monitor = Monitor::new(&model, dt, &opts.noise, &monitor_opts).map_err(fdi_err)?;
    let y0 = cl.arm_mut().measured_q();
    monitor.reset(&y0, &[0.0; DOF]).map_err(fdi_err)?;
    let mut rec = Recorder {
        robot,
        target,
        every: opts.record_every as u64,
        count: 0,
        series: ScenarioSeries::default(),
        limit_violation: None,
    };
    let onset = opts.fault.onset;
    let mut false_alarms = 0;
    let detection = loop {
        let tk = cl.tick().map_err(control_err)?.clone();
        let distance = (&tk.theta_hat - &op.q_e).norm();
        let ms = monitor
            .step(tk.t, tk.y.as_slice(), tk.v_command.as_slice(), distance)
            .map_err(fdi_err)?;
        let phase = if tk.t < onset {
            Phase::Healthy
        } else {
            Phase::Faulty
        };
        rec.push(
            tk.t,
            phase,
            tk.q.as_slice(),
            tk.qd.as_slice(),
            op.q_e.as_slice(),
            tk.v_command.as_slice(),
            tk.v_applied.as_slice(),
            ms.alarm,
        );
        if let Some((c, _)) = ms.raised {
            if tk.t < onset {
                false_alarms += 1;
            }
            // The accommodation acts on the first alarm, true or false.
            let (channel, joint) = if c < DOF {
                ("torque", c)
            } else {
                ("innovation", c - DOF)
            };
            break DetectionSummary {
                time_s: cl.t(),
                delay_s: cl.t() - onset,
                channel: channel.into(),
                joint: joint + 1,
                false_alarms,
            };
        }
        if cl.t() > onset + opts.detection_deadline {
            return Err(AccommodationError::InvalidInput {
                what: format!(
                    "no alarm within {} s of the fault's onset; detection deadline",
                    opts.detection_deadline
                ),
                value: opts.detection_deadline,
            });
        }
    };

    // 4: cut the power, brake, hold the others.
    let jf = detection.joint - 1;
    if !model.has_brake(jf) {
        return Err(AccommodationError::NoBrake { joint: jf });
    }
    let t_cut = cl.t();
    let mut sim: SimulatedArm = cl.arm().clone();
    sim.add_fault(Fault::new(FaultKind::TorqueLoss { joint: jf }, t_cut))
        .map_err(dyn_err)?;
    if opts.brake_capacity.is_finite() {
        sim.add_fault(Fault::new(
            FaultKind::BrakeWeak {
                joint: jf,
                capacity: opts.brake_capacity,
            },
            t_cut,
        ))
        .map_err(dyn_err)?;
    }
    let t_brake = t_cut + opts.brake_delay;
    sim.add_fault(Fault::new(FaultKind::Locked { joint: jf }, t_brake))
        .map_err(dyn_err)?;
    let lim = chain.joints()[jf].limits;
    let angle_at_detection = sim.q()[jf];
    let hold_design =
        |q_hold: &[f64], lock: Lock, y: &[f64]| -> Result<(ReducedController, Vec<f64>)> {
            let red = ReducedArm::new(robot, lock)?;
            let d = red.redesign(q_hold, &opts.design)?;
            let r = reduce(q_hold, lock);
            Ok((ReducedController::new(d, &red, y, &r), r))
        };
    // The hold controller during braking: the reduced arm at the detection configuration.
    let mut q_hold = sim.q().to_vec();
    q_hold[jf] = lim.clamp(q_hold[jf]);
    let mut y = vec![0.0; DOF];
    sim.measured_q_into(&mut y);
    let (mut ctrl, mut r_hold) = hold_design(
        &q_hold,
        Lock {
            joint: jf,
            angle: q_hold[jf],
        },
        &y,
    )?;
    let zeros = [0.0; DOF - 1];
    let mut v = vec![0.0; DOF];
    let expand_ref = |r: &[f64], lock: Lock| crate::reconfigure::expand(r, lock);
    let mut still = 0usize;
    let stopped_at = loop {
        let q_ref = expand_ref(&r_hold, ctrl.lock());
        let reference = (&r_hold[..], &zeros[..], &zeros[..]);
        reduced_tick(
            &mut sim,
            &mut ctrl,
            &mut rec,
            &mut y,
            &mut v,
            reference,
            &q_ref,
            Phase::Braking,
            dt,
        )?;
        if sim.t() >= t_brake && sim.qd()[jf].abs() < opts.stop_speed {
            still += 1;
        } else {
            still = 0;
        }
        if still >= 20 {
            break sim.t();
        }
        if sim.t() > t_cut + opts.max_braking_time {
            return Err(AccommodationError::NotStopped {
                joint: jf,
                speed: sim.qd()[jf],
            });
        }
    };
    let braking_angle = sim.q()[jf];

    // 5: the lock angle (maintenance repositioning in the paper's mode), hold.
    let lock_angle = match opts.lock_mode {
        LockMode::WhereBraked => lim.clamp(braking_angle),
        LockMode::Original { angle } => {
            Lock { joint: jf, angle }.check_in(chain)?;
            let mut q = sim.q().to_vec();
            q[jf] = angle;
            let mut qd = sim.qd().to_vec();
            qd[jf] = 0.0;
            sim.set_state(&q, &qd).map_err(dyn_err)?;
            angle
        }
    };
    let lock = Lock {
        joint: jf,
        angle: lock_angle,
    };
    q_hold = sim.q().to_vec();
    q_hold[jf] = lock_angle;
    // Others hold where they are now.
    for (i, j) in (0..DOF).filter(|&j| j != jf).enumerate() {
        q_hold[j] = r_hold[i];
    }
    sim.measured_q_into(&mut y);
    let (c2, r2) = hold_design(&q_hold, lock, &y)?;
    ctrl = c2;
    r_hold = r2;
    let hold_until = stopped_at
        + opts.hold_time
        + if matches!(opts.lock_mode, LockMode::Original { .. }) {
            opts.maintenance_duration
        } else {
            0.0
        };
    while sim.t() < hold_until - 0.5 * dt {
        let q_ref = expand_ref(&r_hold, lock);
        let reference = (&r_hold[..], &zeros[..], &zeros[..]);
        reduced_tick(
            &mut sim,
            &mut ctrl,
            &mut rec,
            &mut y,
            &mut v,
            reference,
            &q_ref,
            Phase::Hold,
            dt,
        )?;
    }

    // 6: the alternative configuration, the redesigned controller, the trajectory.
    let ik = LockedIk::new(chain, opts.ik)?;
    let q_start = expand_ref(&r_hold, lock);
    let sol = ik.solve(&LockedIkRequest {
        target,
        lock,
        priority: opts.priority,
        tolerance: None,
        start: Some(q_start.clone()),
    })?;
    let q_alt = sol.q.clone();
    let red = ReducedArm::new(robot, lock)?;
    let d_alt = red.redesign(&q_alt, &opts.design)?;
    let reduced_states = d_alt.lin.A.nrows();
    // The poles the reduced design actually placed (not a recomputation from the options).
    let rp: Vec<f64> = d_alt.controller.requested.iter().map(|p| p.re).collect();
    sim.measured_q_into(&mut y);
    let mut ctrl = ReducedController::new(d_alt, &red, &y, &r_hold);
    let limits = opts
        .trajectory_limits
        .clone()
        .unwrap_or_else(|| TrajectoryLimits::uniform(DOF, 0.5, 1.0));
    let traj = JointTrajectory::plan(&q_start, &q_alt, &limits, opts.profile)?;
    let t_move = sim.t();
    let t_end = t_move + traj.duration + opts.settle_time;
    let (mut qr, mut qdr, mut qddr) = (vec![0.0; DOF], vec![0.0; DOF], vec![0.0; DOF]);
    let mut max_v: f64 = 0.0;
    while sim.t() < t_end - 0.5 * dt {
        let tau = sim.t() - t_move;
        traj.sample_into(tau, &mut qr, &mut qdr, &mut qddr);
        let (rq, rqd, rqdd) = (reduce(&qr, lock), reduce(&qdr, lock), reduce(&qddr, lock));
        let phase = if tau < traj.duration {
            Phase::Reconfiguring
        } else {
            Phase::Settling
        };
        let mut qref_full = qr.clone();
        qref_full[jf] = lock_angle;
        let reference = (&rq[..], &rqd[..], &rqdd[..]);
        reduced_tick(
            &mut sim, &mut ctrl, &mut rec, &mut y, &mut v, reference, &qref_full, phase, dt,
        )?;
        max_v = v.iter().fold(max_v, |m, x| m.max(x.abs()));
    }

    // 7: when the task resumed, and the final state.
    let series = rec.series;
    let within = |q: &[f64]| {
        q.iter()
            .zip(&q_alt)
            .all(|(a, b)| (a - b).abs() <= opts.arrival_band)
    };
    let mut resumed = None;
    for k in (0..series.len()).rev() {
        if series.t[k] < t_move || !within(&series.q[k]) {
            break;
        }
        resumed = Some(series.t[k]);
    }
    let q_final = sim.q().to_vec();
    let x_final = chain.forward(&q_final)?;
    let (final_pitch, _) = pitch_yaw_of(&x_final.rotation, q_final[0]);
    let x_alt = chain.forward(&q_alt)?;
    let (alt_pitch, _) = pitch_yaw_of(&x_alt.rotation, q_alt[0]);
    let paper_alt: Vec<f64> = [60.0f64, 18.0, 0.0, -8.0, 0.0]
        .iter()
        .map(|d| d.to_radians())
        .collect();
    let deg = |v: &[f64]| v.iter().map(|a| a.to_degrees()).collect::<Vec<_>>();
    let report = ScenarioReport {
        q0_deg: deg(&q0),
        q_e_deg: deg(&q_e),
        target_position_m: [x_e.translation.x, x_e.translation.y, x_e.translation.z],
        target_pitch_deg: target_pitch.to_degrees(),
        fault: opts.fault.kind.to_string(),
        fault_onset_s: onset,
        detection,
        locked_joint: jf + 1,
        power_cut_s: t_cut,
        brake_engaged_s: t_brake,
        stopped_s: stopped_at,
        angle_at_detection_deg: angle_at_detection.to_degrees(),
        braking_angle_deg: braking_angle.to_degrees(),
        lock_mode: opts.lock_mode,
        lock_angle_deg: lock_angle.to_degrees(),
        alternative: AlternativeSummary {
            priority: opts.priority,
            q_deg: deg(&q_alt),
            position_error_m: sol.position_error,
            orientation_error_rad: sol.orientation_error,
            pitch_deg: alt_pitch.to_degrees(),
            met: sol.met,
            active_limits: sol
                .active_limits
                .iter()
                .map(|a| {
                    (
                        a.joint + 1,
                        serde_json::to_value(a.side)
                            .ok()
                            .and_then(|v| v.as_str().map(str::to_owned))
                            .unwrap_or_default(),
                    )
                })
                .collect(),
        },
        paper_alternative_deg: deg(&paper_alt),
        paper_alternative_position_error_m: target.position_error(&chain.forward(&paper_alt)?),
        profile: opts.profile,
        trajectory_start_s: t_move,
        trajectory_duration_s: traj.duration,
        trajectory_peak_velocity_deg_s: deg(&traj.peak_velocity()),
        reduced_poles: rp,
        reduced_states,
        task_resumed_s: resumed,
        final_deviation_deg: q_final
            .iter()
            .zip(&q_alt)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
            .to_degrees(),
        final_q_deg: deg(&q_final),
        final_position_error_m: target.position_error(&x_final),
        final_orientation_error_rad: target.orientation_error(&x_final),
        final_pitch_deg: final_pitch.to_degrees(),
        limits_respected: rec.limit_violation.is_none(),
        first_limit_violation: rec.limit_violation,
        max_command_after_fault_v: max_v,
        fault_tolerance_at_q_e: fault_tolerance(chain, &q_e, TaskSpace::Position)?,
        fault_tolerance_at_alternative: fault_tolerance(chain, &q_alt, TaskSpace::Position)?,
        duration_s: sim.t(),
    };
    Ok(ScenarioRun { report, series })
}
