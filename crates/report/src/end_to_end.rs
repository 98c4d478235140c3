//! The paper's end-to-end accommodation run (§5.1 and Fig. 9, after §4.3.1's fault), built on
//! the accommodation crate's fault-tolerant [`Supervisor`]:
//!
//! 1. **healthy**: the §4.2 controller and observer designed at θe drive the arm from θ0 to θe
//!    (the control crate's closed loop, the user's controller as the supervisor sees it),
//!    watched by the fdi crate's monitor;
//! 2. **fault**: the scenario file's (the paper's: amplifier 3 stuck at +5 V at t = 3 s);
//! 3. to 7., the supervisor's chain: detection and isolation on the first alarm, power cut
//!    and brake, the lock (where braked, or brought back during the maintenance stop, the
//!    paper's assumption), the controller redesigned for the reduced arm, the re-planned move
//!    to the alternative configuration, the task resumed.
//!
//! What is the paper's here and not the library's: θe and θ0 = 0 as defaults of the file, the
//! §5.1 comparison with the printed alternative (60°, 18°, 0°, −8°, 0°) for the 5R arm, the
//! pitch θ234 of eq. 8 in the report, and the brake figures assumed for the paper's motors.
//! The result is a serialisable [`ScenarioReport`] and the time series [`ScenarioSeries`].

use crate::error::{Context, Result, bail};
use crate::output::Table;
use crate::series::{self, DEG, Quantity, Scalar};
use ftarm_accommodation::fault_tolerance::{FaultTolerance, TaskSpace, fault_tolerance};
use ftarm_accommodation::supervisor::{
    Brake, ControlLoop, Event, FaultDetector, Mode, NominalLoop, Supervisor, SupervisorOptions,
    fdi_monitor,
};
use ftarm_accommodation::{
    Arm5R, LockMode, LockedIkOptions, Met, Priority, Profile, Target, TrajectoryLimits,
    pitch_yaw_of,
};
use ftarm_control::{
    Arm, ClosedLoop, DesignOptions, Implementation, LoopOptions, design, operating_point,
};
use ftarm_dynamics::{Fault, FaultKind, FaultSet, SimOptions};
use ftarm_fdi::NoiseOptions;
use ftarm_fdi::monitor::MonitorOptions;
use ftarm_kinematics::Robot;
use serde::{Deserialize, Serialize};

/// Options of [`run`].
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioOptions {
    /// Initial joint angles [rad]; `None` (default): all zero (Fig. 2).
    pub q0: Option<Vec<f64>>,
    /// Operating point [rad], whose tool pose is the target of the reconfiguration; `None`
    /// (default): the arm-neutral default, the middle of each joint's limits
    /// ([`ftarm_fdi::campaign_sim::default_operating_point`]). The paper's scenario file gives
    /// its θe through its target.
    pub q_e: Option<Vec<f64>>,
    /// The fault. Default: amplifier of joint 3 stuck at +5 V from t = 3 s (§3.3, §4.3.1).
    pub fault: Fault,
    /// Where the locked joint is held. Default the paper's: brought back to 0.
    pub lock_mode: LockMode,
    /// Task priority of the alternative configuration. Default orientation first (§5.1).
    pub priority: Priority,
    /// The priority used when `priority` is the exact pose and the joints left cannot reach
    /// it. Default position first.
    pub fallback: Priority,
    /// Act on the fdi isolator's verdict (`true`) or on the first alarm's joint (default, the
    /// paper's reading; the scenario file's `accommodation.act_on`).
    pub act_on_isolation: bool,
    /// Time from the power cut to the brake's engagement [s]. Default 0.02 (an assumption:
    /// spring-applied brakes engage in tens of milliseconds).
    pub brake_delay: f64,
    /// Holding torque of the brake, joint side [N·m] (`f64::INFINITY` for a rigid lock).
    /// Default `None`: [`ftarm_accommodation::supervisor::DEFAULT_BRAKE_STALL_FRACTION`] of the
    /// braked joint's stall torque N·Kc·K·V_max (an assumption; the paper's scenario file gives
    /// the paper arm's 60 N·m).
    pub brake_capacity: Option<f64>,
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
                    joint: ftarm_paper::FAULTY_JOINT,
                    voltage: ftarm_paper::STUCK_VOLTAGE,
                },
                ftarm_paper::FAULT_TIME,
            ),
            lock_mode: LockMode::Original { angle: 0.0 },
            priority: Priority::OrientationFirst,
            fallback: Priority::PositionFirst,
            act_on_isolation: false,
            brake_delay: 0.02,
            brake_capacity: None,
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

/// The time series (radians inside; [`ScenarioSeries::table`] writes degrees).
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

    /// No samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// The series as a table: `t [s]`, per joint θ, θ_ref [deg], θ̇ [deg/s], commanded and
    /// applied voltages [V], then the tool's position [m] and orientation [deg] errors, the
    /// alarm (0/1) and the phase's name.
    pub fn table(&self) -> Table {
        let n = self.q.first().map_or(0, Vec::len);
        let alarm: Vec<f64> = self.alarm.iter().map(|&a| f64::from(u8::from(a))).collect();
        let mut t = series::table_with(
            &self.t,
            &[
                Quantity::new("theta", "deg", &self.q, DEG),
                Quantity::new("theta_ref", "deg", &self.q_ref, DEG),
                Quantity::new("theta_dot", "deg/s", &self.qd, DEG),
                Quantity::new("v_command", "V", &self.v_command, 1.0),
                Quantity::new("v_applied", "V", &self.v_applied, 1.0),
            ],
            &[
                Scalar {
                    name: "position_error",
                    unit: "m",
                    values: &self.position_error,
                    scale: 1.0,
                },
                Scalar {
                    name: "orientation_error",
                    unit: "deg",
                    values: &self.orientation_error,
                    scale: DEG,
                },
                Scalar {
                    name: "alarm",
                    unit: "flag",
                    values: &alarm,
                    scale: 1.0,
                },
            ],
            n,
        );
        let phase = self.phase.iter().map(|p| {
            serde_json::to_value(p)
                .ok()
                .and_then(|v| v.as_str().map(str::to_owned))
                .unwrap_or_default()
        });
        t.push_text_column("phase", phase.collect());
        t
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
    /// When the exact pose was asked for and is out of reach of the joints left: why, and the
    /// priority that replaced it (absent otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pose_refused: Option<String>,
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
    /// Position error of the paper's printed configuration [m]; `None` (null) on other arms,
    /// which have no printed configuration.
    pub paper_alternative_position_error_m: Option<f64>,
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
    /// Where the healthy arm's controller got its integral action (`default`: on derived
    /// poles); absent without integral action (the paper arm's own poles).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub integral_source: Option<ftarm_control::IntegralSource>,
    /// The task resumed: from this time on, every joint stays within `arrival_band` of the
    /// alternative configuration, found post hoc on the recorded series (from the move's
    /// start, so it may come before the move ends when the tracking stays inside the band).
    /// Not the supervisor's online `Event::Arrived` (the first period inside the band after
    /// the move's end), which cannot know the future [s].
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

fn positive(what: &str, v: f64) -> Result<()> {
    if !(v.is_finite() && v > 0.0) {
        bail!("{what}: invalid value {v}");
    }
    Ok(())
}

/// The state of the arm at the start of a period, for the series.
fn state(sys: &mut ControlLoop) -> (f64, Vec<f64>, Vec<f64>) {
    let p = sys.plant();
    (p.t(), p.q().to_vec(), p.qd().to_vec())
}

/// Refuses options the run cannot take, naming the field.
fn check_options(opts: &ScenarioOptions) -> Result<()> {
    positive("detection_deadline", opts.detection_deadline)?;
    if !(opts.settle_time.is_finite() && opts.settle_time >= 0.0) {
        bail!("settle_time: invalid value {}", opts.settle_time);
    }
    if opts.record_every == 0 {
        bail!("record_every: must be at least 1");
    }
    Ok(())
}

/// The supervised system, ready at θ0: the user's loop with the fault, and the supervisor
/// watching it through the fdi monitor.
struct Rig {
    /// The start θ0 [rad].
    q0: Vec<f64>,
    /// The operating point θe [rad], whose tool pose is the target.
    q_e: Vec<f64>,
    /// The tool pose at θe.
    x_e: nalgebra::Isometry3<f64>,
    /// The target: the pose at θe.
    target: Target,
    /// Where the healthy design's integral action comes from.
    integral_source: Option<ftarm_control::IntegralSource>,
    /// The controlled arm.
    sys: ControlLoop,
    /// Its supervisor.
    sup: Supervisor<Box<dyn FaultDetector + Send>>,
}

/// 1–2: the user's loop (the §4.2 design at θe) with the fault, its monitor and the supervisor.
fn rig(robot: &Robot, opts: &ScenarioOptions) -> Result<Rig> {
    let n = robot.dof();
    let chain = robot.chain();
    let arm = Arm::new(robot.clone())?;
    let model = arm.model().clone();
    let q0 = opts.q0.clone().unwrap_or_else(|| vec![0.0; n]);
    chain.check_q(&q0)?;
    let q_e = match &opts.q_e {
        Some(q) => q.clone(),
        None => ftarm_fdi::campaign_sim::default_operating_point(&arm),
    };
    let op = operating_point::from_joints(&arm, &q_e)?;
    let x_e = chain.forward(&q_e)?;
    let target = Target::from_pose(&x_e);
    let full_design = design(&arm, &op, &opts.design)?;
    let integral_source = full_design.integral_source;
    let loop_opts = LoopOptions {
        implementation: Implementation::Discrete,
        sim: SimOptions {
            quantize_encoders: opts.noise.quantise,
            ..opts.sim
        },
        faults: FaultSet::new().with(opts.fault),
    };
    let mut cl = ClosedLoop::new(full_design, model.clone(), &q0, &loop_opts)?;
    let dt = cl.dt();
    let monitor_opts = match &opts.monitor {
        Some(m) => m.clone(),
        None => MonitorOptions::for_model_at(&model, &opts.noise, dt)?,
    };
    let y0 = cl.arm_mut().measured_q();
    let monitor = fdi_monitor(&model, dt, &opts.noise, &monitor_opts, &y0)?;
    let sys = ControlLoop::new(cl, &q_e);
    let sup = Supervisor::new(robot, target, dt, monitor, supervisor_options(opts))?;
    Ok(Rig {
        q0,
        q_e,
        x_e,
        target,
        integral_source,
        sys,
        sup,
    })
}

/// The supervisor's options: the scenario's lock, priorities, brake and trajectory.
fn supervisor_options(opts: &ScenarioOptions) -> SupervisorOptions {
    SupervisorOptions {
        lock_mode: opts.lock_mode,
        priority: opts.priority,
        fallback: opts.fallback,
        act_on_isolation: opts.act_on_isolation,
        brake: Brake {
            delay: opts.brake_delay,
            capacity: opts.brake_capacity,
        },
        stop_speed: opts.stop_speed,
        max_braking_time: opts.max_braking_time,
        hold_time: opts.hold_time,
        maintenance_duration: opts.maintenance_duration,
        profile: opts.profile,
        trajectory_limits: opts.trajectory_limits.clone(),
        arrival_band: opts.arrival_band,
        design: opts.design.clone(),
        ik: opts.ik,
    }
}

/// What the simulation loop counted beside the series, and where it ended.
struct Counts {
    /// The final joint angles [rad].
    q_final: Vec<f64>,
    /// The simulated duration [s].
    duration: f64,
    /// Alarms before the fault's onset (the supervisor acts on the first, true or false).
    false_alarms: usize,
    /// Largest command after the reconfiguration [V].
    max_v: f64,
}

/// The phase of the series for a tick run in `mode`.
fn phase_of(mode: Mode, t: f64, onset: f64) -> Phase {
    match mode {
        Mode::Monitoring if t < onset => Phase::Healthy,
        Mode::Monitoring => Phase::Faulty,
        Mode::Braking => Phase::Braking,
        Mode::Holding => Phase::Hold,
        Mode::Reconfiguring => Phase::Reconfiguring,
        Mode::Settling => Phase::Settling,
    }
}

/// 3–7: steps the supervised arm, period by period, until the re-planned move has ended and
/// settled; each period recorded.
fn simulate(rig: &mut Rig, rec: &mut Recorder, opts: &ScenarioOptions) -> Result<Counts> {
    let (sys, sup) = (&mut rig.sys, &mut rig.sup);
    let dt = sys.closed_loop().dt();
    let onset = opts.fault.onset;
    let mut counts = Counts {
        q_final: Vec::new(),
        duration: 0.0,
        false_alarms: 0,
        max_v: 0.0,
    };
    let mut t_end = f64::INFINITY;
    loop {
        let (t0, q, qd) = state(sys);
        if t0 >= t_end - 0.5 * dt {
            break;
        }
        let tick = sup.step(sys)?.clone();
        let v_applied = if tick.mode == Mode::Monitoring {
            sys.closed_loop().last().v_applied.as_slice().to_vec()
        } else {
            sys.plant().applied_voltage().to_vec()
        };
        let phase = phase_of(tick.mode, tick.t, onset);
        rec.push(
            tick.t,
            phase,
            &q,
            &qd,
            &tick.q_ref,
            &tick.v_command,
            &v_applied,
            tick.alarm,
        );
        if matches!(tick.mode, Mode::Reconfiguring | Mode::Settling) {
            counts.max_v = tick
                .v_command
                .iter()
                .fold(counts.max_v, |m, x| m.max(x.abs()));
        }
        match sup.mode() {
            Mode::Monitoring if sys.plant().t() > onset + opts.detection_deadline => {
                bail!(
                    "detection deadline: no alarm within {} s of the fault's onset",
                    opts.detection_deadline
                );
            }
            Mode::Braking if tick.mode == Mode::Monitoring && tick.t < onset => {
                counts.false_alarms += 1;
            }
            _ => {}
        }
        if t_end.is_infinite()
            && let Some(p) = sup.plan()
        {
            t_end = p.start + p.trajectory.duration + opts.settle_time;
        }
    }
    counts.q_final = sys.plant().q().to_vec();
    counts.duration = sys.plant().t();
    Ok(counts)
}

/// The supervisor's events, read back for the report.
struct Events {
    /// Time of the alarm [s].
    t_det: f64,
    /// The alarm's channel.
    channel: String,
    /// The failed joint (0-based).
    joint: usize,
    /// Its angle at the power cut [rad].
    angle_at_detection: f64,
    /// When it stopped [s].
    stopped_at: f64,
    /// Where it stopped [rad].
    braking_angle: f64,
    /// The lock.
    lock: ftarm_accommodation::Lock,
}

/// Finds each event of the chain, or says which the run ended without.
fn events<D: FaultDetector>(sup: &Supervisor<D>) -> Result<Events> {
    let ev = sup.events();
    let find = |name: &str| ev.iter().find(|e| e.name() == name);
    let Some(Event::FaultDetected {
        t: t_det,
        channel,
        joint,
    }) = find("fault_detected")
    else {
        bail!("the run ended without a detection");
    };
    let Some(Event::PowerCut {
        angle: angle_at_detection,
        ..
    }) = find("power_cut")
    else {
        bail!("the run ended without a power cut");
    };
    let Some(Event::JointStopped {
        t: stopped_at,
        angle: braking_angle,
        ..
    }) = find("joint_stopped")
    else {
        bail!("the run ended before the braked joint stopped");
    };
    let Some(Event::Locked { lock, .. }) = find("locked") else {
        bail!("the run ended before the lock");
    };
    Ok(Events {
        t_det: *t_det,
        channel: channel.name().into(),
        joint: *joint,
        angle_at_detection: *angle_at_detection,
        stopped_at: *stopped_at,
        braking_angle: *braking_angle,
        lock: *lock,
    })
}

/// 7: when the task resumed for good: every joint within `band` of `q_alt` from then on,
/// after the move started at `t_move`.
fn resumed_at(series: &ScenarioSeries, q_alt: &[f64], t_move: f64, band: f64) -> Option<f64> {
    let within = |q: &[f64]| q.iter().zip(q_alt).all(|(a, b)| (a - b).abs() <= band);
    let mut resumed = None;
    for k in (0..series.len()).rev() {
        if series.t[k] < t_move || !within(&series.q[k]) {
            break;
        }
        resumed = Some(series.t[k]);
    }
    resumed
}

/// Degrees of each angle [rad].
fn to_deg(v: &[f64]) -> Vec<f64> {
    v.iter().map(|a| a.to_degrees()).collect()
}

/// §5.1's printed alternative (60°, 18°, 0°, −8°, 0°), for the paper's 5R arm only (else
/// empty), and its distance from the target.
fn paper_alternative(
    chain: &ftarm_kinematics::Chain,
    target: &Target,
) -> Result<(Vec<f64>, Option<f64>)> {
    if Arm5R::from_chain(chain).is_err() {
        return Ok((Vec::new(), None));
    }
    let q: Vec<f64> = [60.0f64, 18.0, 0.0, -8.0, 0.0]
        .iter()
        .map(|d| d.to_radians())
        .collect();
    let err = target.position_error(&chain.forward(&q)?);
    Ok((q, Some(err)))
}

/// The alternative configuration the supervisor planned, for the report.
fn alternative_summary(
    chain: &ftarm_kinematics::Chain,
    plan: &ftarm_accommodation::supervisor::Plan,
    priority: Priority,
) -> Result<AlternativeSummary> {
    let sol = &plan.accommodated.solution;
    let x_alt = chain.forward(&sol.q)?;
    let (alt_pitch, _) = pitch_yaw_of(&x_alt.rotation, sol.q[0]);
    Ok(AlternativeSummary {
        priority,
        q_deg: to_deg(&sol.q),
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
        pose_refused: plan
            .accommodated
            .pose_refused
            .as_ref()
            .map(|e| format!("{e}; fell back to {}", plan.accommodated.priority.name())),
    })
}

/// Runs the scenario on `robot` (see the module docs): any revolute arm whose joints have
/// actuators and the failed joint a brake.
pub fn run(robot: &Robot, opts: &ScenarioOptions) -> Result<ScenarioRun> {
    check_options(opts)?;
    let mut rig = rig(robot, opts)?;
    let mut rec = Recorder {
        robot,
        target: rig.target,
        every: opts.record_every as u64,
        count: 0,
        series: ScenarioSeries::default(),
        limit_violation: None,
    };
    let counts = simulate(&mut rig, &mut rec, opts)?;
    let ev = events(&rig.sup)?;
    let plan = rig.sup.plan().context("the run ended before the re-plan")?;
    let report = report(robot, opts, &rig, &rec, &ev, plan, &counts)?;
    Ok(ScenarioRun {
        report,
        series: rec.series,
    })
}

/// The run's report from its rig, record, events and plan.
fn report(
    robot: &Robot,
    opts: &ScenarioOptions,
    rig: &Rig,
    rec: &Recorder,
    ev: &Events,
    plan: &ftarm_accommodation::supervisor::Plan,
    counts: &Counts,
) -> Result<ScenarioReport> {
    let chain = robot.chain();
    let (target, x_e, q_e) = (&rig.target, &rig.x_e, &rig.q_e);
    let q_alt = &plan.accommodated.solution.q;
    let traj = &plan.trajectory;
    let onset = opts.fault.onset;
    let q_final = &counts.q_final;
    let x_final = chain.forward(q_final)?;
    let (final_pitch, _) = pitch_yaw_of(&x_final.rotation, q_final[0]);
    let (target_pitch, _) = pitch_yaw_of(&x_e.rotation, q_e[0]);
    let (paper_alt, paper_err) = paper_alternative(chain, target)?;
    Ok(ScenarioReport {
        q0_deg: to_deg(&rig.q0),
        q_e_deg: to_deg(q_e),
        target_position_m: [x_e.translation.x, x_e.translation.y, x_e.translation.z],
        target_pitch_deg: target_pitch.to_degrees(),
        fault: opts.fault.kind.to_string(),
        fault_onset_s: onset,
        detection: DetectionSummary {
            time_s: ev.t_det,
            delay_s: ev.t_det - onset,
            channel: ev.channel.clone(),
            joint: ev.joint + 1,
            false_alarms: counts.false_alarms,
        },
        locked_joint: ev.joint + 1,
        power_cut_s: ev.t_det,
        brake_engaged_s: ev.t_det + opts.brake_delay,
        stopped_s: ev.stopped_at,
        angle_at_detection_deg: ev.angle_at_detection.to_degrees(),
        braking_angle_deg: ev.braking_angle.to_degrees(),
        lock_mode: opts.lock_mode,
        lock_angle_deg: ev.lock.angle.to_degrees(),
        alternative: alternative_summary(chain, plan, opts.priority)?,
        paper_alternative_deg: to_deg(&paper_alt),
        paper_alternative_position_error_m: paper_err,
        profile: opts.profile,
        trajectory_start_s: plan.start,
        trajectory_duration_s: traj.duration,
        trajectory_peak_velocity_deg_s: to_deg(&traj.peak_velocity()),
        reduced_poles: plan.reduced_poles.clone(),
        reduced_states: plan.reduced_states,
        integral_source: rig.integral_source,
        task_resumed_s: resumed_at(&rec.series, q_alt, plan.start, opts.arrival_band),
        final_deviation_deg: q_final
            .iter()
            .zip(q_alt)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
            .to_degrees(),
        final_q_deg: to_deg(q_final),
        final_position_error_m: target.position_error(&x_final),
        final_orientation_error_rad: target.orientation_error(&x_final),
        final_pitch_deg: final_pitch.to_degrees(),
        limits_respected: rec.limit_violation.is_none(),
        first_limit_violation: rec.limit_violation,
        max_command_after_fault_v: counts.max_v,
        fault_tolerance_at_q_e: fault_tolerance(chain, q_e, TaskSpace::Position)?,
        fault_tolerance_at_alternative: fault_tolerance(chain, q_alt, TaskSpace::Position)?,
        duration_s: counts.duration,
    })
}

#[cfg(test)]
mod tests {
    //! The paper's end-to-end run: what must hold of it, checked on the time series (not on the
    //! summary's own claims) and against the locked-joint IK solved on its own.

    use super::*;
    use ftarm_accommodation::{Lock, LockedIk, LockedIkRequest};

    fn robot() -> Robot {
        Robot::from_file(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../fixtures/sirts.json"
        ))
        .unwrap()
    }

    /// The alternative configuration is the locked-joint IK's, solved here independently of
    /// the scenario (orientation first, joint 3 at 0, the pose of θe as target).
    fn check_alternative(r: &Robot, rep: &ScenarioReport) -> ftarm_accommodation::LockedIkSolution {
        let qe: Vec<f64> = rep.q_e_deg.iter().map(|d| d.to_radians()).collect();
        let target = Target::from_pose(&r.chain().forward(&qe).unwrap());
        let ik = LockedIk::new(r.chain(), LockedIkOptions::default()).unwrap();
        let sol = ik
            .solve(&LockedIkRequest::new(
                target,
                Lock {
                    joint: 2,
                    angle: 0.0,
                },
                Priority::OrientationFirst,
            ))
            .unwrap();
        for (a, b) in rep.alternative.q_deg.iter().zip(&sol.q) {
            assert!(
                (a - b.to_degrees()).abs() < 1e-6,
                "{:?}",
                rep.alternative.q_deg
            );
        }
        sol
    }

    /// Limits never violated by the true joint angles; no amplifier saturated after the
    /// fault; the reference continuous (a planned trajectory, no jump) during the move.
    fn check_limits_and_move(r: &Robot, run: &ScenarioRun) {
        let (rep, s) = (&run.report, &run.series);
        for q in &s.q {
            r.chain().check_limits(q).unwrap();
        }
        assert!(rep.limits_respected);
        let k_move = s
            .phase
            .iter()
            .position(|p| *p == Phase::Reconfiguring)
            .unwrap();
        assert!(
            s.v_command[k_move..]
                .iter()
                .flatten()
                .all(|v| v.abs() < 10.0)
        );
        // The reference is continuous (a planned trajectory, no jump) during the move.
        for w in s.q_ref[k_move..].windows(2) {
            for j in 0..5 {
                assert!((w[1][j] - w[0][j]).abs() < 1e-3);
            }
        }
    }

    #[test]
    fn paper_scenario_end_to_end() {
        let r = robot();
        let opts = ScenarioOptions {
            q_e: Some(crate::paper::q_e()),
            ..ScenarioOptions::default()
        };
        let run = run(&r, &opts).unwrap();
        let (rep, s) = (&run.report, &run.series);
        // Detection of the stuck amplifier of joint 3, shortly after 3 s, no false alarm.
        assert_eq!(rep.detection.joint, 3);
        assert_eq!(rep.detection.false_alarms, 0);
        assert!(
            rep.detection.delay_s > 0.0 && rep.detection.delay_s < 0.05,
            "{:?}",
            rep.detection
        );
        // Law: after the power cut joint 3 receives no command; once stopped it does not move
        // (brake), and after the maintenance repositioning it sits at 0 for good.
        let k_cut = s.t.iter().position(|&t| t >= rep.power_cut_s).unwrap();
        assert!(s.v_command[k_cut..].iter().all(|v| v[2] == 0.0));
        let k_stop = s.t.iter().position(|&t| t >= rep.stopped_s).unwrap();
        assert!(s.qd[k_stop..].iter().all(|qd| qd[2].abs() < 1e-3));
        let k_hold = s.phase.iter().position(|p| *p == Phase::Hold).unwrap();
        assert!(s.q[k_hold..].iter().all(|q| q[2] == 0.0));
        // The brake stopped it close to where it was at detection (a few tenths of a degree).
        assert!((rep.braking_angle_deg - rep.angle_at_detection_deg).abs() < 2.0);
        let sol = check_alternative(&r, rep);
        // The arm reached it: final joints within 0.05° and the tool error the IK's, to 1 mm.
        let last = s.q.last().unwrap();
        for (a, b) in last.iter().zip(&sol.q) {
            assert!((a - b).abs() < 0.05f64.to_radians(), "{last:?}");
        }
        let e_last = *s.position_error.last().unwrap();
        assert!((e_last - sol.position_error).abs() < 1e-3, "{e_last}");
        assert!(*s.orientation_error.last().unwrap() < 1e-3);
        // The task resumed after the move started, and the tool stays near the target thereafter.
        let t_res = rep.task_resumed_s.unwrap();
        assert!(
            t_res > rep.trajectory_start_s
                && t_res < rep.trajectory_start_s + rep.trajectory_duration_s + 1.0
        );
        check_limits_and_move(&r, &run);
        // The reduced controller has 8 states and the full arm's poles minus joint 3's pair.
        assert_eq!(rep.reduced_states, 8);
        // (The control crate's defaults, joint by joint: pair j is entries 2j and 2j + 1.)
        let full: Vec<f64> = ftarm_paper::controller_poles()
            .iter()
            .map(|p| p.re)
            .collect();
        let expected: Vec<f64> = full
            .iter()
            .enumerate()
            .filter(|(i, _)| i / 2 != 2)
            .map(|(_, p)| *p)
            .collect();
        assert_eq!(rep.reduced_poles, expected);
        // The table has a row per sample, the phase's name last.
        let table = s.table();
        assert_eq!(table.rows.len(), s.len());
        assert_eq!(table.text[0].1[0], "healthy");
    }

    #[test]
    fn locked_where_braked() {
        let r = robot();
        let opts = ScenarioOptions {
            q_e: Some(crate::paper::q_e()),
            lock_mode: LockMode::WhereBraked,
            priority: Priority::PositionFirst,
            ..ScenarioOptions::default()
        };
        let run = run(&r, &opts).unwrap();
        let rep = &run.report;
        assert_eq!(rep.lock_angle_deg, rep.braking_angle_deg);
        // Held near 45°, joints 2 and 4 can restore the position exactly (θe's own geometry, a
        // fraction of a degree off): position met, a small pitch error left.
        assert!(rep.alternative.position_error_m < 1e-6);
        assert!(rep.alternative.orientation_error_rad < 0.05);
        // Law: the brake holds: from the stop on, joint 3 stays at the braking angle (to the creep
        // of the stick–slip band, far below an encoder count).
        let k_stop = run
            .series
            .t
            .iter()
            .position(|&t| t >= rep.stopped_s)
            .unwrap();
        for q in &run.series.q[k_stop..] {
            assert!(
                (q[2] - rep.braking_angle_deg.to_radians()).abs() < 1e-6,
                "{}",
                q[2].to_degrees()
            );
        }
        assert!(*run.series.position_error.last().unwrap() < 1e-3);
        assert!(rep.limits_respected);
    }
}
