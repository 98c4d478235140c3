//! The immutable dynamic model of a revolute serial arm ([`Model`]) and its mutable scratch and
//! results ([`Data`]), split as in Pinocchio (`Model` / `Data`) so that hot loops allocate
//! nothing and one model serves many simulations in parallel.
//!
//! The model holds, per joint: the constant placement in the parent frame and the rotation axis
//! (from the kinematic chain), the link's inertial parameters in the joint frame (mass m, first
//! moment h = m·c and the inertia J_O about the frame origin, Khalil–Dombre's "standard
//! inertial parameters"), the actuator (motor side, eq. 1 notation) where the robot gives one,
//! and the joint-side diagonal terms of eq. 1 precomputed: Ia·N², N²·Fv, N·Fs and N·Kc·K.
//!
//! Rigid-body dynamics need no motor data: a robot without actuators (a URDF, a published DH
//! table) gives H, C, C·θ̇, g, RNEA and rigid forward dynamics. The actuated quantities (eq. 1–3,
//! the simulator) need an actuator on every joint and say which joint lacks one
//! ([`Model::check_actuated`], [`DynamicsError::MissingActuator`]). Massless links (mass 0,
//! possibly with an inertia) are fine everywhere: no algorithm divides by a mass.

use crate::error::{DynamicsError, Result};
use crate::fixed::FixedModel;
use crate::kernel::{AbLink, Link, canonical_links};
use ftarm_kinematics::{Actuator, Limits, Robot};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

/// One joint of the model: placement and axis.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct JointModel {
    /// Rotation of the joint frame (before its rotation) in the parent frame.
    pub rot: Matrix3<f64>,
    /// Origin of the joint frame in the parent frame [m] (independent of q_j).
    pub trans: Vector3<f64>,
    /// Rotation axis in the joint frame (unit).
    pub axis: Vector3<f64>,
}

/// One link's inertial parameters, in its joint frame.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct BodyModel {
    /// Mass [kg].
    pub mass: f64,
    /// Centre of mass [m].
    pub com: Vector3<f64>,
    /// Inertia about the centre of mass [kg·m²].
    pub inertia_com: Matrix3<f64>,
}

/// The immutable dynamic model of a revolute serial arm with DC motors and gears (§3.1).
///
/// Built from a [`Robot`] whose every joint has link parameters; actuators are needed only for
/// the actuated quantities (module docs). Every algorithm of the crate is one generic
/// implementation ([`crate::kernel`]) over the size (`nalgebra::Const<N>` or `Dyn`) and the
/// joint placement; [`Model::new`] runs the fixed-size instance for arms of
/// [`FIXED_SIZES`] joints (5, 6, 7: loops unrolled, no bounds checks) and the `Dyn` instance
/// otherwise. [`Model::new_general`] always runs the `Dyn` instance (same numbers up to
/// rounding, used to test one instance against the other).
#[derive(Debug, Clone)]
pub struct Model {
    name: String,
    joint_names: Vec<String>,
    gravity: Vector3<f64>,
    pub(crate) joints: Vec<JointModel>,
    pub(crate) bodies: Vec<BodyModel>,
    limits: Vec<Limits>,
    actuators: Vec<Option<Actuator>>,
    /// The first joint (0-based) without an actuator, if any.
    unactuated: Option<usize>,
    reflected_inertia: DVector<f64>,
    viscous_joint: DVector<f64>,
    coulomb_joint: DVector<f64>,
    input_gain: DVector<f64>,
    voltage_limit: DVector<f64>,
    encoder_resolution: DVector<f64>,
    /// The chain in canonical frames (every joint about z), what the recursions read.
    pub(crate) links: Vec<Link>,
    /// Which instance of the generic recursions runs.
    pub(crate) instance: Instance,
    /// The [`FixedModel<5>`] wrapper (5 joints about z), for callers that hold `SVector`s.
    fixed5: Option<FixedModel<5>>,
    /// The forward-dynamics algorithm asked for.
    algorithm: ForwardAlgorithm,
    /// Whether [`crate::state_derivative`] runs the articulated-body algorithm (from
    /// `algorithm` and n).
    pub(crate) aba: bool,
}

/// The smallest number of joints from which [`ForwardAlgorithm::Auto`] runs the
/// articulated-body algorithm in [`crate::state_derivative`]; below it, CRBA + RNEA + LDLᵀ.
/// Chosen from instruction counts (callgrind) of both on the scaling bench's random chains
/// (docs/dynamics.md, "ABA or CRBA").
pub const ABA_MIN_DOF: usize = 8;

/// Which forward dynamics [`crate::state_derivative`] solves M(θ)·θ̈ = τ − C·θ̇ − g with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ForwardAlgorithm {
    /// By size: the articulated-body algorithm from [`ABA_MIN_DOF`] joints, CRBA below.
    #[default]
    Auto,
    /// CRBA + RNEA and a dense LDLᵀ of M (Featherstone 2008 §6.1, "method 1"): O(n³), the
    /// cheaper one for few joints.
    Crba,
    /// Featherstone's articulated-body algorithm with the reflected rotor inertia as joint
    /// armature (Featherstone 2008 ch. 7, hybrid dynamics §9.2 for sticking joints): O(n).
    Aba,
}

/// The sizes that get a fixed-size instance of the recursions in [`Model::new`] (the joint
/// counts of real arms: the paper's 5R, 6R industrial arms, 7R redundant ones).
pub const FIXED_SIZES: [usize; 3] = [5, 6, 7];

/// The instance of the generic recursions a model runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Instance {
    /// `Const<5>`.
    C5,
    /// `Const<6>`.
    C6,
    /// `Const<7>`.
    C7,
    /// `Dyn(n)`.
    Dyn,
}

/// Calls `$f(size, args…)` with the size of `$model`'s instance: `Const<5>`, `Const<6>`,
/// `Const<7>` or `Dyn(n)` — one generic function, monomorphised four times.
macro_rules! dispatch {
    ($model:expr, $f:ident ( $($arg:expr),* $(,)? )) => {
        match $model.instance {
            $crate::model::Instance::C5 => $f(nalgebra::Const::<5>, $($arg),*),
            $crate::model::Instance::C6 => $f(nalgebra::Const::<6>, $($arg),*),
            $crate::model::Instance::C7 => $f(nalgebra::Const::<7>, $($arg),*),
            $crate::model::Instance::Dyn => $f(nalgebra::Dyn($model.dof()), $($arg),*),
        }
    };
}
pub(crate) use dispatch;

impl Model {
    /// Builds the model of `robot`, running the fixed-size instance of the recursions when the
    /// arm has 5, 6 or 7 joints ([`FIXED_SIZES`]).
    ///
    /// Errors: [`DynamicsError::MissingLink`] naming the first joint whose link parameters the
    /// robot file does not give. Joints without actuators are accepted (see
    /// [`Model::check_actuated`]).
    pub fn new(robot: &Robot) -> Result<Self> {
        let mut m = Self::new_general(robot)?;
        m.instance = match m.dof() {
            5 => Instance::C5,
            6 => Instance::C6,
            7 => Instance::C7,
            _ => Instance::Dyn,
        };
        m.fixed5 = FixedModel::<5>::from_model(&m).ok();
        Ok(m.with_forward_algorithm(ForwardAlgorithm::Auto))
    }

    /// Builds the model of `robot` running the `Dyn` instance of the recursions whatever n.
    pub fn new_general(robot: &Robot) -> Result<Self> {
        let chain = robot.chain();
        let n = chain.dof();
        let mut joints = Vec::with_capacity(n);
        let mut bodies = Vec::with_capacity(n);
        let mut actuators = Vec::with_capacity(n);
        for (j, joint) in chain.joints().iter().enumerate() {
            let link = robot
                .link(j)
                .ok_or(DynamicsError::MissingLink { joint: j + 1 })?;
            let act = robot.actuator(j).copied();
            joints.push(JointModel {
                rot: *joint.placement.rotation.to_rotation_matrix().matrix(),
                trans: joint.placement.translation.vector,
                axis: joint.axis.into_inner(),
            });
            bodies.push(BodyModel {
                mass: link.mass,
                com: link.com,
                inertia_com: link.inertia,
            });
            actuators.push(act);
        }
        // Joints without an actuator get 0 in the actuated terms; every function that uses
        // them checks `unactuated` first.
        let col = |f: &dyn Fn(&Actuator) -> f64| {
            DVector::from_iterator(n, actuators.iter().map(|a| a.as_ref().map_or(0.0, f)))
        };
        let links = canonical_links(
            &joints
                .iter()
                .map(|j: &JointModel| (j.rot, j.trans, j.axis))
                .collect::<Vec<_>>(),
            &bodies
                .iter()
                .map(|b: &BodyModel| (b.mass, b.com, b.inertia_com))
                .collect::<Vec<_>>(),
        );
        Ok(Self {
            name: robot.name().to_owned(),
            joint_names: chain.joints().iter().map(|j| j.name.clone()).collect(),
            gravity: robot.gravity(),
            limits: chain.joints().iter().map(|j| j.limits).collect(),
            reflected_inertia: col(&|a| a.rotor_inertia * a.gear_ratio * a.gear_ratio),
            viscous_joint: col(&|a| a.viscous * a.gear_ratio * a.gear_ratio),
            coulomb_joint: col(&|a| a.coulomb * a.gear_ratio),
            input_gain: col(&|a| a.gear_ratio * a.torque_constant * a.amplifier_gain),
            voltage_limit: col(&|a| a.voltage_limit),
            encoder_resolution: col(&|a| a.encoder_resolution()),
            joints,
            bodies,
            unactuated: actuators.iter().position(Option::is_none),
            actuators,
            links,
            instance: Instance::Dyn,
            fixed5: None,
            algorithm: ForwardAlgorithm::Auto,
            aba: n >= ABA_MIN_DOF,
        })
    }

    /// The same model with [`crate::state_derivative`] on the given algorithm (the numbers
    /// agree to rounding: tests/it/aba.rs; the choice is a matter of speed).
    pub fn with_forward_algorithm(mut self, algorithm: ForwardAlgorithm) -> Self {
        self.algorithm = algorithm;
        self.aba = match algorithm {
            ForwardAlgorithm::Auto => self.dof() >= ABA_MIN_DOF,
            ForwardAlgorithm::Crba => false,
            ForwardAlgorithm::Aba => true,
        };
        self
    }

    /// The algorithm asked for ([`Model::with_forward_algorithm`]; `Auto` by default).
    pub fn forward_algorithm(&self) -> ForwardAlgorithm {
        self.algorithm
    }

    /// Which forward dynamics [`crate::state_derivative`] runs for this model: `"aba"` or
    /// `"crba"`.
    pub fn forward_algorithm_name(&self) -> &'static str {
        if self.aba { "aba" } else { "crba" }
    }

    /// The robot's name.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// Number of joints n.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }
    /// Gravity in the base frame [m/s²].
    pub fn gravity(&self) -> Vector3<f64> {
        self.gravity
    }
    /// Whether a fixed-size instance of the recursions runs (5, 6 or 7 joints, built by
    /// [`Model::new`]).
    pub fn has_fast_path(&self) -> bool {
        self.instance != Instance::Dyn
    }
    /// Which instance of the recursions runs: `"fixed-5"`, `"fixed-6"`, `"fixed-7"` or
    /// `"general"` (`Dyn`).
    pub fn instance_name(&self) -> &'static str {
        match self.instance {
            Instance::C5 => "fixed-5",
            Instance::C6 => "fixed-6",
            Instance::C7 => "fixed-7",
            Instance::Dyn => "general",
        }
    }
    /// The [`FixedModel<5>`] of a 5-joint arm about z built by [`Model::new`].
    pub fn fixed5(&self) -> Option<&FixedModel<5>> {
        self.fixed5.as_ref()
    }
    /// Joint limits [rad] (eq. 7 of the paper, closed intervals).
    pub fn limits(&self) -> &[Limits] {
        &self.limits
    }
    /// Actuator of joint `j` (0-based), motor-side figures, if the robot gives one. Panics if
    /// `j` ≥ n.
    #[track_caller]
    pub fn actuator(&self, j: usize) -> Option<&Actuator> {
        self.actuators[j].as_ref()
    }
    /// Whether every joint has an actuator (the actuated model of eq. 1–3 exists).
    pub fn is_actuated(&self) -> bool {
        self.unactuated.is_none()
    }
    /// `Ok` when every joint has an actuator, else [`DynamicsError::MissingActuator`] naming
    /// the first joint without one. Every actuated quantity checks this.
    pub fn check_actuated(&self) -> Result<()> {
        match self.unactuated {
            None => Ok(()),
            Some(j) => Err(DynamicsError::MissingActuator {
                joint: j + 1,
                name: self.joint_names[j].clone(),
            }),
        }
    }
    /// Names of the joints (from the robot), base to tip.
    pub fn joint_names(&self) -> &[String] {
        &self.joint_names
    }
    /// Whether joint `j` (0-based) has a brake (joints 2 and 3 of the paper's arm); false
    /// without an actuator.
    #[track_caller]
    pub fn has_brake(&self, j: usize) -> bool {
        self.actuators[j].is_some_and(|a| a.brake)
    }
    /// The published holding torque of joint `j`'s brake, joint side [N·m], where the robot
    /// file gives it (`brake_holding_torque`).
    #[track_caller]
    pub fn brake_holding_torque(&self, j: usize) -> Option<f64> {
        self.actuators[j].and_then(|a| a.brake_holding_torque)
    }
    /// Link mass of joint `j` (0-based) [kg].
    #[track_caller]
    pub fn link_mass(&self, j: usize) -> f64 {
        self.bodies[j].mass
    }
    /// Link centre of mass in frame j [m].
    #[track_caller]
    pub fn link_com(&self, j: usize) -> Vector3<f64> {
        self.bodies[j].com
    }
    /// Link inertia about its centre of mass, frame-j axes [kg·m²].
    #[track_caller]
    pub fn link_inertia(&self, j: usize) -> Matrix3<f64> {
        self.bodies[j].inertia_com
    }
    /// Origin of joint `j`'s frame in its parent's frame [m]: the constant translation of the
    /// joint's placement (its length bounds how far frame j sits from frame j − 1 at any θ).
    #[track_caller]
    pub fn joint_origin(&self, j: usize) -> Vector3<f64> {
        self.joints[j].trans
    }
    /// Joint-side reflected rotor inertia, the diagonal of Ia·N² [kg·m²] (eq. 1).
    pub fn reflected_inertia(&self) -> &DVector<f64> {
        &self.reflected_inertia
    }
    /// Joint-side viscous friction, the diagonal of N²·Fv [N·m·s/rad] (eq. 1).
    pub fn viscous_joint(&self) -> &DVector<f64> {
        &self.viscous_joint
    }
    /// Joint-side Coulomb friction level, the diagonal of N·Fs [N·m] (the term eq. 1 drops,
    /// paper-notes #2).
    pub fn coulomb_joint(&self) -> &DVector<f64> {
        &self.coulomb_joint
    }
    /// Input gain from amplifier voltage to joint torque, the diagonal of N·Kc·K [N·m/V]
    /// (eq. 1).
    pub fn input_gain(&self) -> &DVector<f64> {
        &self.input_gain
    }
    /// Amplifier input range ±limit, per joint [V].
    pub fn voltage_limit(&self) -> &DVector<f64> {
        &self.voltage_limit
    }
    /// Joint-side encoder resolution 2π / (counts·N) [rad].
    pub fn encoder_resolution(&self) -> &DVector<f64> {
        &self.encoder_resolution
    }
}

/// Mutable scratch and results of the algorithms (Pinocchio's `Data`). Create one per thread
/// with [`Data::new`]; every algorithm writes its result into the field named after it and
/// returns a reference to it. Nothing here allocates after construction, except `dH` (n³
/// values): it is sized by the first [`crate::inertia_derivatives`], so that a simulation of a
/// many-joint arm never holds it.
#[derive(Debug, Clone)]
#[allow(non_snake_case)]
pub struct Data {
    /// Joint torques from [`crate::rnea`] [N·m].
    pub tau: DVector<f64>,
    /// Rigid-body mass matrix H(θ) from [`crate::crba`] [kg·m²].
    pub H: DMatrix<f64>,
    /// Actuated mass matrix M(θ) = Ia·N² + H(θ) [kg·m²].
    pub M: DMatrix<f64>,
    /// Coriolis/centrifugal matrix C(θ, θ̇) (Christoffel form) [N·m·s/rad].
    pub C: DMatrix<f64>,
    /// ∂H/∂θ_k, stored as n blocks of n×n side by side (block k = columns k·n…k·n+n−1); empty
    /// until the first [`crate::inertia_derivatives`].
    pub dH: DMatrix<f64>,
    /// Gravity torques g(θ) [N·m].
    pub g: DVector<f64>,
    /// Nonlinear effects C(θ, θ̇)·θ̇ + g(θ) [N·m].
    pub nle: DVector<f64>,
    /// Joint accelerations from the last forward dynamics [rad/s²].
    pub qdd: DVector<f64>,
    /// From the last [`crate::state_derivative`]: voltage the amplifiers actually get, after
    /// saturation and faults [V].
    pub applied_voltage: DVector<f64>,
    /// From the last [`crate::state_derivative`]: actuator torque at the joint N·Kc·K·v [N·m].
    pub motor_torque: DVector<f64>,
    /// From the last [`crate::state_derivative`]: Coulomb friction torque at the joint (sliding
    /// friction, or the sticking torque of a stuck joint) [N·m].
    pub friction_torque: DVector<f64>,
    /// From the last [`crate::state_derivative`]: torque of the mechanical stops [N·m].
    pub stop_torque: DVector<f64>,
    /// From the last [`crate::state_derivative`]: holding torque of each locked joint's brake
    /// (reaction torque), 0 for joints that are not locked [N·m].
    pub lock_torque: DVector<f64>,
    /// From the last [`crate::state_derivative`]: whether each joint sticks (Karnopp) or is held
    /// by its lock.
    pub stuck: Vec<bool>,
    // --- scratch ---
    pub(crate) sn: Vec<f64>,
    pub(crate) cs: Vec<f64>,
    pub(crate) w: Vec<Vector3<f64>>,
    pub(crate) dv: Vec<Vector3<f64>>,
    pub(crate) f: Vec<Vector3<f64>>,
    pub(crate) nn: Vec<Vector3<f64>>,
    pub(crate) cm: Vec<f64>,
    pub(crate) ch: Vec<Vector3<f64>>,
    pub(crate) cj: Vec<Matrix3<f64>>,
    pub(crate) chol: DMatrix<f64>,
    pub(crate) rhs: DVector<f64>,
    pub(crate) rhs2: DVector<f64>,
    pub(crate) level: DVector<f64>,
    pub(crate) target: DVector<f64>,
    pub(crate) idx: Vec<usize>,
    pub(crate) ab: Vec<AbLink>,
    /// The mass matrix of the last joint angles, for a simulated arm ([`MassMemo`]); `None`
    /// (the default) on every `Data` but a [`crate::SimulatedArm`]'s.
    pub(crate) memo: Option<MassMemo>,
}

/// M(θ) = Ia·N² + H(θ) and the joint sines and cosines of the last θ [`crate::state_derivative`]
/// formed them at, so that a later call at the same θ (bit for bit) reuses them instead of
/// running the CRBA again: the same numbers, since they are a function of θ alone.
///
/// This is exact work that the RK4 stages repeat when the arm rests: once every joint sticks
/// (Karnopp), its speed decays as e^(−t/τ) and after a few tens of milliseconds h·θ̇ falls
/// below half an ulp of θ, so that every stage, substep and tick is at the same θ bit for bit
/// and only C·θ̇ + g (which moves with θ̇) has to be formed again. Kept only where one model
/// goes with one `Data` for good (the simulated arm owns both), because the key is θ alone.
#[derive(Debug, Clone)]
pub(crate) struct MassMemo {
    /// Whether the entries below hold a θ yet.
    valid: bool,
    /// θ [rad], compared bit for bit (−0.0 is not 0.0: sin differs).
    q: Vec<f64>,
    sn: Vec<f64>,
    cs: Vec<f64>,
    /// M(θ), column-major n×n [kg·m²].
    m: Vec<f64>,
}

impl MassMemo {
    fn new(n: usize) -> Self {
        Self {
            valid: false,
            q: vec![0.0; n],
            sn: vec![0.0; n],
            cs: vec![0.0; n],
            m: vec![0.0; n * n],
        }
    }

    /// Whether the memo holds θ = `q` (the first n entries, bit for bit).
    #[inline(always)]
    pub(crate) fn holds(&self, q: &[f64]) -> bool {
        let n = self.q.len();
        self.valid
            && q[..n]
                .iter()
                .zip(&self.q)
                .fold(true, |eq, (a, b)| eq & (a.to_bits() == b.to_bits()))
    }

    /// Restores the sines, cosines and M of the memo's θ into `sn`, `cs` and `m`.
    #[inline(always)]
    pub(crate) fn restore(&self, sn: &mut [f64], cs: &mut [f64], m: &mut [f64]) {
        let n = self.q.len();
        sn[..n].copy_from_slice(&self.sn);
        cs[..n].copy_from_slice(&self.cs);
        m[..n * n].copy_from_slice(&self.m);
    }

    /// Keeps θ = `q` with its sines, cosines and M.
    #[inline(always)]
    pub(crate) fn store(&mut self, q: &[f64], sn: &[f64], cs: &[f64], m: &[f64]) {
        let n = self.q.len();
        self.q.copy_from_slice(&q[..n]);
        self.sn.copy_from_slice(&sn[..n]);
        self.cs.copy_from_slice(&cs[..n]);
        self.m.copy_from_slice(&m[..n * n]);
        self.valid = true;
    }
}

impl Data {
    /// Scratch and results sized for `model`.
    pub fn new(model: &Model) -> Self {
        let n = model.dof();
        let v3 = vec![Vector3::zeros(); n];
        Self {
            tau: DVector::zeros(n),
            H: DMatrix::zeros(n, n),
            M: DMatrix::zeros(n, n),
            C: DMatrix::zeros(n, n),
            dH: DMatrix::zeros(0, 0),
            g: DVector::zeros(n),
            nle: DVector::zeros(n),
            qdd: DVector::zeros(n),
            applied_voltage: DVector::zeros(n),
            motor_torque: DVector::zeros(n),
            friction_torque: DVector::zeros(n),
            stop_torque: DVector::zeros(n),
            lock_torque: DVector::zeros(n),
            stuck: vec![false; n],
            sn: vec![0.0; n],
            cs: vec![0.0; n],
            w: v3.clone(),
            dv: v3.clone(),
            f: v3.clone(),
            nn: v3.clone(),
            cm: vec![0.0; n],
            ch: v3,
            cj: vec![Matrix3::zeros(); n],
            chol: DMatrix::zeros(n, n),
            rhs: DVector::zeros(n),
            rhs2: DVector::zeros(n),
            level: DVector::zeros(n),
            target: DVector::zeros(n),
            idx: Vec::with_capacity(n),
            ab: vec![AbLink::ZERO; n],
            memo: None,
        }
    }

    /// The same scratch with the mass-matrix memo ([`MassMemo`]) on: only for a `Data` that
    /// serves one model for good (the simulated arm's).
    pub(crate) fn with_mass_memo(mut self) -> Self {
        self.memo = Some(MassMemo::new(self.sn.len()));
        self
    }
}

/// The scratch of the recursions from `Data`'s fields, so that callers can borrow the result
/// fields beside it.
macro_rules! work {
    ($data:expr) => {
        $crate::kernel::Work {
            sn: &mut $data.sn,
            cs: &mut $data.cs,
            f: &mut $data.f,
            nn: &mut $data.nn,
            cm: &mut $data.cm,
            ch: &mut $data.ch,
            cj: &mut $data.cj,
        }
    };
}
pub(crate) use work;
