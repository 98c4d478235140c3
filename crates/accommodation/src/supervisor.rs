//! The fault-tolerant loop as a library type: a [`Supervisor`] that a user drives with their
//! own arm and controller, one control period per [`Supervisor::step`], through the chain of
//! §5 of the paper generalised to any revolute arm:
//!
//! 1. **monitor**: the user's controller runs the arm ([`NominalLoop::tick`]); every period's
//!    measurement and command go to the fault detector ([`FaultDetector`], implemented for the
//!    fdi crate's monitor);
//! 2. **isolate**: the first alarm names the joint (its channel), true or false: the
//!    supervisor acts on it;
//! 3. **cut power and brake**: that joint's power is cut at once (a stuck amplifier cannot be
//!    told to stop), so its brake engages (Table 1: active when power is interrupted); the
//!    other joints hold where they are under a controller redesigned for the reduced arm at
//!    the configuration of the cut;
//! 4. **lock**: once the joint is at rest, it stays where the brake stopped it
//!    ([`LockMode::WhereBraked`]) or is brought back to an angle during the maintenance stop
//!    ([`LockMode::Original`], §5.1's assumption), the others holding through `hold_time`;
//! 5. **reconfigure**: the reduced (n − 1)-joint arm, its controller re-designed (re-linearised,
//!    the locked joint's poles dropped, the locked joint out of the state);
//! 6. **re-plan**: the locked-joint IK gives the alternative configuration for the target pose
//!    under the priority — [`Priority::Pose`] keeps the whole pose where redundancy allows and
//!    falls back to `fallback` (reported) where it does not — and a synchronised trajectory
//!    goes there within velocity and acceleration limits, tracked with a computed-torque
//!    feedforward;
//! 7. **resume**: [`Event::Arrived`] at the first period after the move with every joint
//!    within `arrival_band` of the alternative configuration (an online event: the first
//!    period inside the band, not "inside it for good", which only the whole run can tell).
//!
//! Every transition is an [`Event`] with its time, kept in [`Supervisor::events`]. Nothing here
//! knows the paper's arm: n, the axes, the fault and the target are the user's.
//!
//! ```
//! use ftarm_accommodation::supervisor::{ControlLoop, Supervisor, SupervisorOptions};
//! use ftarm_accommodation::{LockMode, Target};
//! use ftarm_control::{Arm, ClosedLoop, DesignOptions, Implementation, LoopOptions, design, operating_point};
//! use ftarm_dynamics::{Fault, FaultKind, FaultSet, SimOptions};
//! use ftarm_fdi::NoiseOptions;
//! use ftarm_fdi::monitor::{Monitor, MonitorOptions};
//! use ftarm_kinematics::Robot;
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/sirts.json");
//! let robot = Robot::from_file(path)?;
//! let arm = Arm::new(robot.clone())?;
//! let q_e = ftarm_paper::q_e().to_vec();
//! let op = operating_point::from_joints(&arm, &q_e)?;
//! let d = design(&arm, &op, &DesignOptions::default())?;
//! // The user's loop: the §4.2 controller at θe, amplifier 3 stuck at +5 V from t = 0.5 s.
//! let noise = NoiseOptions::default();
//! let loop_opts = LoopOptions {
//!     implementation: Implementation::Discrete,
//!     sim: SimOptions { quantize_encoders: noise.quantise, ..SimOptions::default() },
//!     faults: FaultSet::new().with(Fault::new(FaultKind::AmplifierStuck { joint: 2, voltage: 5.0 }, 0.5)),
//! };
//! let cl = ClosedLoop::new(d, arm.model().clone(), &q_e, &loop_opts)?;
//! let dt = cl.dt();
//! let mut user = ControlLoop::new(cl, &q_e);
//! let model = arm.model().clone();
//! let mut monitor = Monitor::new(&model, dt, &noise, &MonitorOptions::for_model(&model, &noise)?)?;
//! monitor.reset(&q_e, &[0.0; 5])?;
//! let target = Target::from_pose(&robot.chain().forward(&q_e)?);
//! let opts = SupervisorOptions { lock_mode: LockMode::WhereBraked, ..SupervisorOptions::default() };
//! let mut sup = Supervisor::new(&robot, target, dt, monitor, opts)?;
//! while sup.plan().is_none() {
//!     sup.step(&mut user)?;
//! }
//! // Detected, cut, braked, stopped, locked and re-planned, each with its time.
//! let names: Vec<&str> = sup.events().iter().map(|e| e.name()).collect();
//! assert_eq!(&names[..3], ["fault_detected", "power_cut", "brake_engaged"]);
//! assert_eq!(sup.locked().map(|l| l.joint), Some(2));
//! # Ok(())
//! # }
//! ```

use crate::error::{AccommodationError, Result};
use crate::locked_ik::{Accommodated, LockedIk, LockedIkOptions, LockedIkRequest};
use crate::reconfigure::{ReducedArm, ReducedController, control_err, expand, reduce};
use crate::task::{Lock, Priority, Target};
use crate::trajectory::{JointTrajectory, Profile, TrajectoryLimits};
use ftarm_control::{Arm, ClosedLoop, DesignOptions};
use ftarm_dynamics::{Fault, FaultKind, SimulatedArm};
use ftarm_kinematics::Robot;
use nalgebra::DVector;
use serde::{Deserialize, Serialize};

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

/// Which detection channel raised the alarm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Channel {
    /// The fault-torque observer's residual of the joint.
    Torque,
    /// The joint's observer innovation.
    Innovation,
}

impl Channel {
    /// `torque` or `innovation`.
    pub fn name(self) -> &'static str {
        match self {
            Channel::Torque => "torque",
            Channel::Innovation => "innovation",
        }
    }
}

/// An alarm raised in one sample: the channel and the joint it names (0-based).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Detection {
    /// The channel.
    pub channel: Channel,
    /// The joint (0-based).
    pub joint: usize,
}

/// What the detector says about one sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct DetectorSample {
    /// Any alarm up.
    pub alarm: bool,
    /// An alarm raised at this sample (the first of the sample if several).
    pub raised: Option<Detection>,
    /// The faulty joint (0-based) when the detector's isolation reaches its verdict at this
    /// sample (a detector that isolates, [`FaultDetector::isolates`]).
    pub isolated: Option<usize>,
}

/// How long the supervisor waits after an alarm for an isolating detector's verdict before it
/// acts on the joint the alarm named [s]. The fdi monitor's verdict comes within its signature
/// window (tens of ms at 1 ms); this bounds the wait should it never come.
pub const ISOLATION_TIMEOUT: f64 = 0.1;

/// A fault detector and isolator the supervisor consults every period (the fdi crate's monitor
/// implements it; a user may bring their own).
pub trait FaultDetector {
    /// One sample: time `t` [s], measured angles `y` [rad], commanded voltages `v` [V] and the
    /// scheduling variable `s` (the distance of the estimated state from the operating point).
    fn detect(&mut self, t: f64, y: &[f64], v: &[f64], s: f64) -> Result<DetectorSample>;

    /// Whether the detector isolates (names the faulty joint after its alarm, which may come
    /// first on another joint's channel through the arm's coupling). The supervisor then acts on
    /// the verdict, not on the alarm. Default: no.
    fn isolates(&self) -> bool {
        false
    }
}

// The one place the supervisor meets the fdi crate's API.
impl FaultDetector for ftarm_fdi::monitor::Monitor {
    fn detect(&mut self, t: f64, y: &[f64], v: &[f64], s: f64) -> Result<DetectorSample> {
        let n = self.dof();
        let ms = self.step(t, y, v, s).map_err(fdi_err)?;
        // Channels 0..n are the torque residuals, n..2n the innovations.
        let raised = ms.raised.map(|(c, _)| {
            if c < n {
                Detection {
                    channel: Channel::Torque,
                    joint: c,
                }
            } else {
                Detection {
                    channel: Channel::Innovation,
                    joint: c - n,
                }
            }
        });
        Ok(DetectorSample {
            alarm: ms.alarm,
            raised,
            isolated: ms.diagnosis.as_ref().map(|d| d.location.joint),
        })
    }

    fn isolates(&self) -> bool {
        true
    }
}

impl<T: FaultDetector + ?Sized> FaultDetector for Box<T> {
    fn detect(&mut self, t: f64, y: &[f64], v: &[f64], s: f64) -> Result<DetectorSample> {
        (**self).detect(t, y, v, s)
    }

    fn isolates(&self) -> bool {
        (**self).isolates()
    }
}

/// The fdi crate's monitor for an arm of any n (sized at run time), reset to the measured
/// angles `y0` at rest, as a boxed [`FaultDetector`].
pub fn fdi_monitor(
    model: &ftarm_dynamics::Model,
    dt: f64,
    noise: &ftarm_fdi::NoiseOptions,
    opts: &ftarm_fdi::monitor::MonitorOptions,
    y0: &[f64],
) -> Result<Box<dyn FaultDetector + Send>> {
    let n = model.dof();
    if y0.len() != n {
        return Err(ftarm_kinematics::KinematicsError::DofMismatch {
            expected: n,
            got: y0.len(),
        }
        .into());
    }
    let mut m = ftarm_fdi::monitor::Monitor::new(model, dt, noise, opts).map_err(fdi_err)?;
    m.reset(y0, &vec![0.0; n]).map_err(fdi_err)?;
    Ok(Box::new(m))
}

/// What the supervisor needs of the arm once it has taken over (implemented for the dynamics
/// crate's [`SimulatedArm`]).
pub trait Plant {
    /// Number of joints.
    fn dof(&self) -> usize;
    /// Current time [s].
    fn time(&self) -> f64;
    /// The encoders into `y` [rad].
    fn measure(&mut self, y: &mut [f64]);
    /// The joint angles as well as the arm knows them [rad] (a simulation gives the true
    /// ones), for the hold references.
    fn angles(&self) -> Vec<f64>;
    /// Joint `j`'s speed [rad/s], to see the braked joint come to rest.
    fn joint_speed(&self, j: usize) -> f64;
    /// Cuts joint `j`'s power now; its brake engages `brake.delay` later and holds up to
    /// its capacity ([`Brake::capacity_for`] on a simulated arm).
    fn cut_power(&mut self, j: usize, brake: Brake) -> Result<()>;
    /// The maintenance stop: joint `j` brought to `angle` [rad] and held at rest there.
    fn reposition(&mut self, j: usize, angle: f64) -> Result<()>;
    /// Applies the commands `v` [V] for one period `dt` [s].
    fn advance(&mut self, v: &[f64], dt: f64) -> Result<()>;
}

/// A spring-applied brake.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Brake {
    /// Time from the power cut to the engagement [s].
    pub delay: f64,
    /// Holding torque, joint side [N·m] (`f64::INFINITY`: a rigid lock); `None`: the robot
    /// file's `brake_holding_torque` of the braked joint, or else
    /// [`DEFAULT_BRAKE_STALL_FRACTION`] of its stall torque ([`Brake::capacity_for`]).
    pub capacity: Option<f64>,
}

/// Holding torque of a brake whose capacity is not given, as a fraction of its joint's stall
/// torque N·Kc·K·V_max: an assumption (holding brakes are commonly sized near the motor's
/// rated torque, below its stall torque). The paper arm's 60 N·m on joint 3 is 0.71 of its
/// 84 N·m.
pub const DEFAULT_BRAKE_STALL_FRACTION: f64 = 0.7;

impl Brake {
    /// The holding torque on joint `j` of `model` [N·m]: the given capacity; else the robot
    /// file's published `brake_holding_torque` for the joint; else the assumption
    /// [`DEFAULT_BRAKE_STALL_FRACTION`] × N·Kc·K·V_max of the joint.
    pub fn capacity_for(&self, model: &ftarm_dynamics::Model, j: usize) -> f64 {
        self.capacity
            .or_else(|| model.brake_holding_torque(j))
            .unwrap_or_else(|| {
                DEFAULT_BRAKE_STALL_FRACTION * model.input_gain()[j] * model.voltage_limit()[j]
            })
    }
}

impl Plant for SimulatedArm {
    fn dof(&self) -> usize {
        self.q().len()
    }
    fn time(&self) -> f64 {
        self.t()
    }
    fn measure(&mut self, y: &mut [f64]) {
        self.measured_q_into(y);
    }
    fn angles(&self) -> Vec<f64> {
        self.q().to_vec()
    }
    fn joint_speed(&self, j: usize) -> f64 {
        self.qd()[j]
    }
    fn cut_power(&mut self, joint: usize, brake: Brake) -> Result<()> {
        let t = self.t();
        // The motor gives no torque from the cut; the brake slips above its capacity.
        self.add_fault(Fault::new(FaultKind::TorqueLoss { joint }, t))
            .map_err(dyn_err)?;
        let capacity = brake.capacity_for(self.model(), joint);
        if capacity.is_finite() {
            self.add_fault(Fault::new(FaultKind::BrakeWeak { joint, capacity }, t))
                .map_err(dyn_err)?;
        }
        self.add_fault(Fault::new(FaultKind::Locked { joint }, t + brake.delay))
            .map_err(dyn_err)
    }
    fn reposition(&mut self, j: usize, angle: f64) -> Result<()> {
        let mut q = self.q().to_vec();
        q[j] = angle;
        let mut qd = self.qd().to_vec();
        qd[j] = 0.0;
        self.set_state(&q, &qd).map_err(dyn_err)
    }
    fn advance(&mut self, v: &[f64], dt: f64) -> Result<()> {
        SimulatedArm::advance(self, v, dt).map_err(dyn_err)
    }
}

/// One period of the user's own controller, as the detector sees it.
#[derive(Debug, Clone, Copy)]
pub struct Observation<'a> {
    /// Time of the sample [s] (the start of the period).
    pub t: f64,
    /// Measured angles [rad].
    pub y: &'a [f64],
    /// Commanded voltages [V].
    pub v_command: &'a [f64],
    /// The controller's reference [rad].
    pub q_ref: &'a [f64],
    /// The detector's scheduling variable (distance of the estimate from the operating point).
    pub distance: f64,
}

/// The user's arm under the user's controller before the fault.
pub trait NominalLoop {
    /// The arm.
    type Plant: Plant;
    /// One period of the user's controller on the arm.
    fn tick(&mut self) -> Result<Observation<'_>>;
    /// The arm, handed to the supervisor when it takes over.
    fn plant(&mut self) -> &mut Self::Plant;
}

/// The control crate's discrete closed loop around a fixed operating point as a
/// [`NominalLoop`]: the detector's scheduling variable is `‖θ̂ − θe‖`.
#[derive(Debug, Clone)]
pub struct ControlLoop {
    cl: ClosedLoop,
    q_e: DVector<f64>,
}

impl ControlLoop {
    /// The loop regulating around `q_e` [rad].
    pub fn new(cl: ClosedLoop, q_e: &[f64]) -> Self {
        Self {
            cl,
            q_e: DVector::from_column_slice(q_e),
        }
    }

    /// The closed loop (its last tick has the true state, the applied voltages).
    pub fn closed_loop(&self) -> &ClosedLoop {
        &self.cl
    }
}

impl NominalLoop for ControlLoop {
    type Plant = SimulatedArm;
    fn tick(&mut self) -> Result<Observation<'_>> {
        let tk = self.cl.tick().map_err(control_err)?;
        Ok(Observation {
            t: tk.t,
            y: tk.y.as_slice(),
            v_command: tk.v_command.as_slice(),
            q_ref: self.q_e.as_slice(),
            distance: (&tk.theta_hat - &self.q_e).norm(),
        })
    }
    fn plant(&mut self) -> &mut SimulatedArm {
        self.cl.arm_mut()
    }
}

/// Tunables of the [`Supervisor`].
#[derive(Debug, Clone, PartialEq)]
pub struct SupervisorOptions {
    /// Where the locked joint is held. Default where the brake stopped it.
    pub lock_mode: LockMode,
    /// Task priority of the alternative configuration. Default the exact pose.
    pub priority: Priority,
    /// The priority used when the exact pose is not reachable with the joints left. Default
    /// position first.
    pub fallback: Priority,
    /// The brake. Default 20 ms to engage (an assumption: spring-applied brakes engage in
    /// tens of milliseconds), rigid.
    pub brake: Brake,
    /// The locked joint counts as stopped below this speed [rad/s] for 20 periods. Default 1e-3.
    pub stop_speed: f64,
    /// Longest braking allowed [s]. Default 1.
    pub max_braking_time: f64,
    /// Hold after the stop before moving [s]. Default 0.3.
    pub hold_time: f64,
    /// Extra hold for the maintenance stop in [`LockMode::Original`] [s]. Default 0 (ideal).
    pub maintenance_duration: f64,
    /// The trajectory profile. Default quintic.
    pub profile: Profile,
    /// Trajectory limits; `None` (default): 0.5 rad/s and 1 rad/s² on every joint.
    pub trajectory_limits: Option<TrajectoryLimits>,
    /// [`Event::Arrived`] comes once every joint is within this of the alternative
    /// configuration after the move [rad]. Default 0.5°.
    pub arrival_band: f64,
    /// The full arm's controller and observer design (the reduced arm drops the locked joint's
    /// poles). Default the control crate's (the paper's 5R table: give
    /// `DesignOptions::for_arm` for any other arm).
    pub design: DesignOptions,
    /// The locked-joint IK. Default: the crate's defaults with a working margin of 0.1° inside
    /// the limits (the controller settles with a small overshoot, which must not cross a limit
    /// the configuration rests on).
    pub ik: LockedIkOptions,
    /// Act on an isolating detector's verdict (default), or on the joint its first alarm names
    /// (`false`: the paper's §4.3 reading, one residual per joint; on a coupled arm the first
    /// alarm may come on another joint's channel).
    pub act_on_isolation: bool,
}

impl Default for SupervisorOptions {
    fn default() -> Self {
        Self {
            lock_mode: LockMode::WhereBraked,
            priority: Priority::Pose,
            fallback: Priority::PositionFirst,
            brake: Brake {
                delay: 0.02,
                capacity: Some(f64::INFINITY),
            },
            stop_speed: 1e-3,
            max_braking_time: 1.0,
            hold_time: 0.3,
            maintenance_duration: 0.0,
            profile: Profile::Quintic,
            trajectory_limits: None,
            arrival_band: 0.5f64.to_radians(),
            design: DesignOptions::default(),
            ik: LockedIkOptions {
                limit_margin: 0.1f64.to_radians(),
                ..LockedIkOptions::default()
            },
            act_on_isolation: true,
        }
    }
}

impl SupervisorOptions {
    fn validate(&self) -> Result<()> {
        for (what, v) in [
            ("stop_speed", self.stop_speed),
            ("max_braking_time", self.max_braking_time),
            ("arrival_band", self.arrival_band),
        ] {
            positive(what, v)?;
        }
        for (what, v) in [
            ("brake_delay", self.brake.delay),
            ("hold_time", self.hold_time),
            ("maintenance_duration", self.maintenance_duration),
        ] {
            non_negative(what, v)?;
        }
        if let Some(c) = self.brake.capacity
            && (c.is_nan() || c < 0.0)
        {
            return Err(AccommodationError::InvalidInput {
                what: "brake_capacity".into(),
                value: c,
            });
        }
        Ok(())
    }
}

/// What the supervisor is doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// The user's controller runs the arm, the detector watches.
    Monitoring,
    /// Power cut, brake engaging and stopping the joint, the others holding.
    Braking,
    /// Locked joint at rest (repositioned in the maintenance mode), the others holding.
    Holding,
    /// Following the trajectory to the alternative configuration.
    Reconfiguring,
    /// At the alternative configuration (the trajectory has ended).
    Settling,
}

/// A transition of the fault-tolerant loop, with its time [s].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "event")]
pub enum Event {
    /// The detector raised its alarm and, if it isolates, named the faulty joint (the end of
    /// the period of the verdict; the channel is the alarm's).
    FaultDetected {
        /// Time [s].
        t: f64,
        /// The channel.
        channel: Channel,
        /// The joint it names (0-based).
        joint: usize,
    },
    /// That joint's power cut.
    PowerCut {
        /// Time [s].
        t: f64,
        /// The joint (0-based).
        joint: usize,
        /// Its angle at the cut [rad].
        angle: f64,
    },
    /// Its brake engaged (the cut plus the brake's delay).
    BrakeEngaged {
        /// Time [s].
        t: f64,
        /// The joint (0-based).
        joint: usize,
    },
    /// The braked joint at rest.
    JointStopped {
        /// Time [s].
        t: f64,
        /// The joint (0-based).
        joint: usize,
        /// Where the brake stopped it [rad].
        angle: f64,
    },
    /// The joint locked for the reconfigured work (where braked, or brought back).
    Locked {
        /// Time [s].
        t: f64,
        /// The lock.
        lock: Lock,
        /// How.
        mode: LockMode,
    },
    /// The reduced arm's controller redesigned and the move to the alternative configuration
    /// planned.
    Replanned {
        /// Time [s] (the move starts).
        t: f64,
        /// The priority solved for in the end.
        priority: Priority,
        /// Whether the whole tool pose is kept.
        pose_reached: bool,
        /// The alternative configuration [rad].
        q: Vec<f64>,
        /// The move's duration [s].
        duration: f64,
    },
    /// The move ended (the reference is at the alternative configuration).
    MoveEnded {
        /// Time [s].
        t: f64,
    },
    /// The first period, once the move has ended, with every joint within
    /// [`SupervisorOptions::arrival_band`] of the alternative configuration: an online event,
    /// so it says "arrived", not "stays there" (a report that has the whole run can say when
    /// the joints entered the band for good, which is no earlier than the move's start and
    /// may be before its end: the xtask's `task_resumed_s`).
    Arrived {
        /// Time [s].
        t: f64,
    },
}

impl Event {
    /// The event's time [s].
    pub fn time(&self) -> f64 {
        match self {
            Event::FaultDetected { t, .. }
            | Event::PowerCut { t, .. }
            | Event::BrakeEngaged { t, .. }
            | Event::JointStopped { t, .. }
            | Event::Locked { t, .. }
            | Event::Replanned { t, .. }
            | Event::MoveEnded { t }
            | Event::Arrived { t } => *t,
        }
    }

    /// Its name (the serialised tag).
    pub fn name(&self) -> &'static str {
        match self {
            Event::FaultDetected { .. } => "fault_detected",
            Event::PowerCut { .. } => "power_cut",
            Event::BrakeEngaged { .. } => "brake_engaged",
            Event::JointStopped { .. } => "joint_stopped",
            Event::Locked { .. } => "locked",
            Event::Replanned { .. } => "replanned",
            Event::MoveEnded { .. } => "move_ended",
            Event::Arrived { .. } => "arrived",
        }
    }
}

/// The alternative configuration and the move there.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// The locked-joint IK's answer (pose kept, or the fallback's, and why).
    pub accommodated: Accommodated,
    /// The trajectory from the held configuration.
    pub trajectory: JointTrajectory,
    /// The move's start [s].
    pub start: f64,
    /// Controller poles the reduced design placed [rad/s] (real parts).
    pub reduced_poles: Vec<f64>,
    /// States of the reduced controller, 2(n − 1).
    pub reduced_states: usize,
}

/// What one period did.
#[derive(Debug, Clone, PartialEq)]
pub struct SupervisorTick {
    /// Time at the start of the period [s].
    pub t: f64,
    /// The mode the period ran in.
    pub mode: Mode,
    /// The reference of all n joints [rad] (the locked joint's: its lock angle).
    pub q_ref: Vec<f64>,
    /// The commanded voltages [V] (the locked joint's: 0, its power is cut).
    pub v_command: Vec<f64>,
    /// The detector's alarm (false once the supervisor has taken over).
    pub alarm: bool,
}

/// The supervisor's internal stage (the data each mode needs).
#[derive(Debug, Clone)]
enum Stage {
    Monitoring,
    Braking {
        joint: usize,
        t_cut: f64,
        t_brake: f64,
        engaged: bool,
        still: usize,
    },
    Holding {
        until: f64,
    },
    Moving {
        ended: bool,
        resumed: bool,
    },
}

/// The fault-tolerant supervisor (module docs).
#[derive(Debug)]
pub struct Supervisor<D> {
    robot: Robot,
    brakes: Vec<bool>,
    target: Target,
    dt: f64,
    detector: D,
    /// The first alarm (time, what it named) while an isolating detector's verdict is awaited.
    pending: Option<(f64, Detection)>,
    opts: SupervisorOptions,
    stage: Stage,
    events: Vec<Event>,
    ctrl: Option<ReducedController>,
    lock: Option<Lock>,
    r_hold: Vec<f64>,
    plan: Option<Plan>,
    y: Vec<f64>,
    tick: SupervisorTick,
}

impl<D: FaultDetector> Supervisor<D> {
    /// A supervisor of `robot` (n joints, any axes) whose task is the tool pose `target`,
    /// stepping every `dt` [s], consulting `detector` (ready: reset to the arm's state).
    pub fn new(
        robot: &Robot,
        target: Target,
        dt: f64,
        detector: D,
        opts: SupervisorOptions,
    ) -> Result<Self> {
        positive("dt", dt)?;
        target.validate()?;
        opts.validate()?;
        if let LockMode::Original { angle } = opts.lock_mode
            && !angle.is_finite()
        {
            return Err(AccommodationError::InvalidInput {
                what: "lock_mode angle".into(),
                value: angle,
            });
        }
        let n = robot.dof();
        if n < 2 {
            return Err(AccommodationError::InvalidInput {
                what: "a fault-tolerant arm needs at least two joints".into(),
                value: n as f64,
            });
        }
        if let Some(l) = &opts.trajectory_limits
            && (l.velocity.len() != n || l.acceleration.len() != n)
        {
            return Err(AccommodationError::InvalidInput {
                what: format!("trajectory limits must have {n} entries each; got"),
                value: l.velocity.len().min(l.acceleration.len()) as f64,
            });
        }
        let arm = Arm::new(robot.clone()).map_err(control_err)?;
        let brakes = (0..n).map(|j| arm.model().has_brake(j)).collect();
        Ok(Self {
            robot: robot.clone(),
            brakes,
            target,
            dt,
            detector,
            pending: None,
            opts,
            stage: Stage::Monitoring,
            events: Vec::new(),
            ctrl: None,
            lock: None,
            r_hold: Vec::new(),
            plan: None,
            y: vec![0.0; n],
            tick: SupervisorTick {
                t: 0.0,
                mode: Mode::Monitoring,
                q_ref: vec![0.0; n],
                v_command: vec![0.0; n],
                alarm: false,
            },
        })
    }

    /// The mode of the next period.
    pub fn mode(&self) -> Mode {
        match &self.stage {
            Stage::Monitoring => Mode::Monitoring,
            Stage::Braking { .. } => Mode::Braking,
            Stage::Holding { .. } => Mode::Holding,
            Stage::Moving { ended: false, .. } => Mode::Reconfiguring,
            Stage::Moving { ended: true, .. } => Mode::Settling,
        }
    }

    /// The transitions so far, in time order.
    pub fn events(&self) -> &[Event] {
        &self.events
    }

    /// The lock, once the braked joint is at rest.
    pub fn locked(&self) -> Option<Lock> {
        self.lock
    }

    /// The alternative configuration and its move, once re-planned.
    pub fn plan(&self) -> Option<&Plan> {
        self.plan.as_ref()
    }

    /// The detector.
    pub fn detector(&self) -> &D {
        &self.detector
    }

    /// The options.
    pub fn options(&self) -> &SupervisorOptions {
        &self.opts
    }

    /// The target pose.
    pub fn target(&self) -> &Target {
        &self.target
    }

    /// One control period (module docs): the user's controller while monitoring, the
    /// supervisor's reduced controller on the arm after the take-over.
    pub fn step<L: NominalLoop>(&mut self, sys: &mut L) -> Result<&SupervisorTick> {
        match self.stage {
            Stage::Monitoring => self.monitor(sys)?,
            _ => self.reduced_period(sys.plant())?,
        }
        Ok(&self.tick)
    }

    fn monitor<L: NominalLoop>(&mut self, sys: &mut L) -> Result<()> {
        let obs = sys.tick()?;
        let n = self.y.len();
        for got in [obs.y.len(), obs.v_command.len(), obs.q_ref.len()] {
            if got != n {
                return Err(
                    ftarm_kinematics::KinematicsError::DofMismatch { expected: n, got }.into(),
                );
            }
        }
        let ds = self
            .detector
            .detect(obs.t, obs.y, obs.v_command, obs.distance)?;
        let tk = &mut self.tick;
        tk.t = obs.t;
        tk.mode = Mode::Monitoring;
        tk.q_ref.copy_from_slice(obs.q_ref);
        tk.v_command.copy_from_slice(obs.v_command);
        tk.alarm = ds.alarm;
        if let Some(d) = ds.raised
            && self.pending.is_none()
        {
            self.pending = Some((obs.t, d));
        }
        // Act on the isolation's verdict when the detector gives one, else on the alarm.
        let act = match (ds.isolated, self.pending) {
            (Some(joint), pending) if self.opts.act_on_isolation => Some(Detection {
                channel: pending.map_or(Channel::Torque, |(_, d)| d.channel),
                joint,
            }),
            (None, Some((t0, d)))
                if !(self.opts.act_on_isolation && self.detector.isolates())
                    || obs.t - t0 >= ISOLATION_TIMEOUT - 1e-9 =>
            {
                Some(d)
            }
            _ => None,
        };
        if let Some(d) = act {
            self.pending = None;
            self.take_over(sys.plant(), d)?;
        }
        Ok(())
    }

    /// Steps 2–3: act on the alarm, cut the power, hold the others where they are.
    fn take_over(&mut self, plant: &mut impl Plant, d: Detection) -> Result<()> {
        let jf = d.joint;
        let t_cut = plant.time();
        self.events.push(Event::FaultDetected {
            t: t_cut,
            channel: d.channel,
            joint: jf,
        });
        if !self.brakes.get(jf).copied().unwrap_or(false) {
            return Err(AccommodationError::NoBrake { joint: jf });
        }
        plant.cut_power(jf, self.opts.brake)?;
        let mut q_hold = plant.angles();
        self.events.push(Event::PowerCut {
            t: t_cut,
            joint: jf,
            angle: q_hold[jf],
        });
        let lim = self.robot.chain().joints()[jf].limits;
        q_hold[jf] = lim.clamp(q_hold[jf]);
        let lock = Lock {
            joint: jf,
            angle: q_hold[jf],
        };
        self.hold_at(plant, &q_hold, lock)?;
        self.stage = Stage::Braking {
            joint: jf,
            t_cut,
            t_brake: t_cut + self.opts.brake.delay,
            engaged: false,
            still: 0,
        };
        Ok(())
    }

    /// The hold controller: the reduced arm with `lock`, designed at `q_hold`, regulating the
    /// free joints there.
    fn hold_at(&mut self, plant: &mut impl Plant, q_hold: &[f64], lock: Lock) -> Result<()> {
        let red = ReducedArm::new(&self.robot, lock)?;
        let d = red.redesign(q_hold, &self.opts.design)?;
        let r = reduce(q_hold, lock);
        plant.measure(&mut self.y);
        self.ctrl = Some(ReducedController::new(d, &red, &self.y, &r));
        self.r_hold = r;
        Ok(())
    }

    /// One period of the reduced controller after the take-over.
    fn reduced_period(&mut self, plant: &mut impl Plant) -> Result<()> {
        let n = self.y.len();
        let mode = self.mode();
        let lock = self
            .ctrl
            .as_ref()
            .expect("a controller after the take-over")
            .lock();
        let (rq, rqd, rqdd, t_move) = self.reduced_reference(plant.time(), n, lock);
        let ctrl = self
            .ctrl
            .as_mut()
            .expect("a controller after the take-over");
        let t = plant.time();
        plant.measure(&mut self.y);
        ctrl.command(&self.y, &rq, &rqd, &rqdd, &mut self.tick.v_command);
        plant.advance(&self.tick.v_command, self.dt)?;
        ctrl.predict();
        self.tick.t = t;
        self.tick.mode = mode;
        self.tick.q_ref = expand(&rq, lock);
        self.tick.alarm = false;
        let now = plant.time();
        match &mut self.stage {
            Stage::Braking {
                joint,
                t_cut,
                t_brake,
                engaged,
                still,
            } => {
                let (jf, t_cut, t_brake) = (*joint, *t_cut, *t_brake);
                if !*engaged && now >= t_brake {
                    *engaged = true;
                    self.events.push(Event::BrakeEngaged {
                        t: t_brake,
                        joint: jf,
                    });
                }
                let speed = plant.joint_speed(jf);
                if now >= t_brake && speed.abs() < self.opts.stop_speed {
                    *still += 1;
                } else {
                    *still = 0;
                }
                if *still >= 20 {
                    self.lock_joint(plant, jf, now)?;
                } else if now > t_cut + self.opts.max_braking_time {
                    return Err(AccommodationError::NotStopped { joint: jf, speed });
                }
            }
            Stage::Holding { until } => {
                if now >= *until - 0.5 * self.dt {
                    self.replan(plant)?;
                }
            }
            Stage::Moving { ended, resumed } => {
                let p = self.plan.as_ref().expect("a plan while moving");
                // The next period samples the trajectory at this τ: it settles once τ ≥ T.
                let tau = now - t_move.unwrap_or(now);
                if !*ended && tau >= p.trajectory.duration {
                    *ended = true;
                    self.events.push(Event::MoveEnded { t: now });
                }
                if *ended && !*resumed {
                    let band = self.opts.arrival_band;
                    let q = plant.angles();
                    let q_alt = &p.accommodated.solution.q;
                    if q.iter().zip(q_alt).all(|(a, b)| (a - b).abs() <= band) {
                        *resumed = true;
                        self.events.push(Event::Arrived { t: now });
                    }
                }
            }
            Stage::Monitoring => unreachable!("the reduced controller runs after the take-over"),
        }
        Ok(())
    }

    /// The reduced controller's reference at `now`: the planned move's sample (and its start
    /// time) while moving, else the hold at rest.
    #[allow(clippy::type_complexity)]
    fn reduced_reference(
        &self,
        now: f64,
        n: usize,
        lock: Lock,
    ) -> (Vec<f64>, Vec<f64>, Vec<f64>, Option<f64>) {
        match (&self.plan, &self.stage) {
            (Some(p), Stage::Moving { .. }) => {
                let tau = now - p.start;
                let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
                p.trajectory.sample_into(tau, &mut q, &mut qd, &mut qdd);
                (
                    reduce(&q, lock),
                    reduce(&qd, lock),
                    reduce(&qdd, lock),
                    Some(p.start),
                )
            }
            _ => (
                self.r_hold.clone(),
                vec![0.0; n - 1],
                vec![0.0; n - 1],
                None,
            ),
        }
    }

    /// Step 4: the joint at rest is locked (where braked, or brought back), the others hold.
    fn lock_joint(&mut self, plant: &mut impl Plant, jf: usize, now: f64) -> Result<()> {
        let chain = self.robot.chain();
        let braking_angle = plant.angles()[jf];
        self.events.push(Event::JointStopped {
            t: now,
            joint: jf,
            angle: braking_angle,
        });
        let lim = chain.joints()[jf].limits;
        let angle = match self.opts.lock_mode {
            LockMode::WhereBraked => lim.clamp(braking_angle),
            LockMode::Original { angle } => {
                Lock { joint: jf, angle }.check_in(chain)?;
                plant.reposition(jf, angle)?;
                angle
            }
        };
        let lock = Lock { joint: jf, angle };
        // The others hold where they were told to hold.
        let q_hold = expand(&self.r_hold, lock);
        self.hold_at(plant, &q_hold, lock)?;
        self.lock = Some(lock);
        self.events.push(Event::Locked {
            t: now,
            lock,
            mode: self.opts.lock_mode,
        });
        let until = now
            + self.opts.hold_time
            + if matches!(self.opts.lock_mode, LockMode::Original { .. }) {
                self.opts.maintenance_duration
            } else {
                0.0
            };
        self.stage = Stage::Holding { until };
        if plant.time() >= until - 0.5 * self.dt {
            self.replan(plant)?;
        }
        Ok(())
    }

    /// Steps 5–6: the alternative configuration, the controller redesigned there, the move.
    fn replan(&mut self, plant: &mut impl Plant) -> Result<()> {
        let lock = self.lock.expect("locked before re-planning");
        let n = self.y.len();
        let ik = LockedIk::new(self.robot.chain(), self.opts.ik)?;
        let q_start = expand(&self.r_hold, lock);
        let acc = ik.solve_or_fall_back(
            &LockedIkRequest {
                target: self.target,
                lock,
                priority: self.opts.priority,
                tolerance: None,
                start: Some(q_start.clone()),
            },
            self.opts.fallback,
        )?;
        let q_alt = acc.solution.q.clone();
        let red = ReducedArm::new(&self.robot, lock)?;
        let d_alt = red.redesign(&q_alt, &self.opts.design)?;
        let reduced_states = d_alt.lin.A.nrows();
        // The poles the reduced design actually placed (not a recomputation from the options).
        let reduced_poles: Vec<f64> = d_alt.controller.requested.iter().map(|p| p.re).collect();
        plant.measure(&mut self.y);
        self.ctrl = Some(ReducedController::new(d_alt, &red, &self.y, &self.r_hold));
        let limits = self
            .opts
            .trajectory_limits
            .clone()
            .unwrap_or_else(|| TrajectoryLimits::uniform(n, 0.5, 1.0));
        let trajectory = JointTrajectory::plan(&q_start, &q_alt, &limits, self.opts.profile)?;
        let start = plant.time();
        self.events.push(Event::Replanned {
            t: start,
            priority: acc.priority,
            pose_reached: acc.pose_reached,
            q: q_alt,
            duration: trajectory.duration,
        });
        self.plan = Some(Plan {
            accommodated: acc,
            trajectory,
            start,
            reduced_poles,
            reduced_states,
        });
        let ended = trajectory_is_empty(self.plan.as_ref());
        if ended {
            self.events.push(Event::MoveEnded { t: start });
        }
        self.stage = Stage::Moving {
            ended,
            resumed: false,
        };
        Ok(())
    }
}

/// A plan whose move takes no time (already at the alternative configuration).
fn trajectory_is_empty(plan: Option<&Plan>) -> bool {
    plan.is_some_and(|p| p.trajectory.duration <= 0.0)
}

pub(crate) fn dyn_err(e: ftarm_dynamics::DynamicsError) -> AccommodationError {
    AccommodationError::Dynamics {
        reason: e.to_string(),
    }
}

pub(crate) fn fdi_err(e: ftarm_fdi::FdiError) -> AccommodationError {
    AccommodationError::Fdi {
        reason: e.to_string(),
    }
}

pub(crate) fn positive(what: &str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(AccommodationError::InvalidInput {
            what: what.into(),
            value: v,
        })
    }
}

pub(crate) fn non_negative(what: &str, v: f64) -> Result<()> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(AccommodationError::InvalidInput {
            what: what.into(),
            value: v,
        })
    }
}
