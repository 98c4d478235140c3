//! The reduced arm and its redesigned controller (§5: "a trajectory reconfiguration will
//! enable a working in a more limited form").
//!
//! **Reduced arm.** With joint k held by its brake at angle c, links k−1 and k move as one rigid
//! body. [`reduced_robot`] builds the (n − 1)-joint robot exactly: joint k+1's placement becomes
//! `placement_k · Rot(axis_k, c) · placement_{k+1}` (the tool's when k is the last joint), and
//! link k's inertial parameters are carried into link k−1's frame by `X = placement_k · Rot(c)`
//! and merged (masses add, centre of mass averaged, inertia about the new centre by the parallel
//! axis theorem, `I = Σ R I_i Rᵀ + m_i (|d_i|² 1 − d_i d_iᵀ)`; Featherstone 2008, §2.13). A lock
//! on joint 1 fixes link 1 to the base, where its mass no longer matters. The locked joint's
//! motor is off and its rotor stands still, so its actuator is dropped. The reduced model's
//! H, C, g are then those of the full arm restricted to the free joints at θ_k = c, θ̇_k = 0
//! (checked in the tests), and the locked joint is removed from the state: 2(n − 1) states.
//!
//! **Redesigned controller.** The control crate's §4.2 design on the reduced arm: linearised at
//! the new configuration (eqs. 5–6), the locked joint's pole pair dropped from the pole list,
//! poles re-placed for the remaining joints, observer from the remaining encoders.

use crate::error::{AccommodationError, Result};
use crate::task::Lock;
use ftarm_control::{Arm, Design, DesignOptions, OperatingPoint, design, operating_point};
use ftarm_kinematics::robot::{GeneralPlacement, JointFile, JointKind, LinkFile, Placement};
use ftarm_kinematics::{Robot, RobotFile};
use nalgebra::{Complex, Isometry3, Matrix3, UnitQuaternion, Vector3};

/// The reduced robot with `lock.joint` fused at `lock.angle` (module docs).
pub fn reduced_robot(robot: &Robot, lock: Lock) -> Result<Robot> {
    let n = robot.dof();
    let chain = robot.chain();
    lock.check_in(chain)?;
    if n < 2 {
        return Err(AccommodationError::InvalidInput {
            what: "a reduced arm needs at least two joints".into(),
            value: n as f64,
        });
    }
    let k = lock.joint;
    let jk = &chain.joints()[k];
    // Frame k in frame k−1 with the joint at its lock angle.
    let x_k = jk.placement * UnitQuaternion::from_axis_angle(&jk.axis, lock.angle);
    let desc = robot.description();
    let mut joints = Vec::with_capacity(n - 1);
    for (j, joint) in chain.joints().iter().enumerate() {
        if j == k {
            continue;
        }
        let placement = if j == k + 1 {
            x_k * joint.placement
        } else {
            joint.placement
        };
        let link = if j + 1 == k {
            merge(
                robot.link(j).map(link_file),
                robot.link(k).map(|l| transformed(&link_file(l), &x_k)),
            )
        } else {
            robot.link(j).map(link_file)
        };
        joints.push(JointFile {
            name: Some(joint.name.clone()),
            // A joint without limits stays continuous (its ±∞ limits are not written).
            kind: if joint.limits.min.is_finite() || joint.limits.max.is_finite() {
                JointKind::Revolute
            } else {
                JointKind::Continuous
            },
            placement: Placement::General(general(&placement, joint.axis.into_inner())),
            limits_deg: [joint.limits.min.to_degrees(), joint.limits.max.to_degrees()],
            link,
            actuator: robot.actuator(j).copied(),
            servo_poles_rad_s: desc.joints.get(j).and_then(|jf| jf.servo_poles_rad_s),
        });
    }
    let tool = if k == n - 1 {
        x_k * chain.tool()
    } else {
        *chain.tool()
    };
    let file = RobotFile {
        name: format!(
            "{} (joint {} locked at {:.6}°)",
            robot.name(),
            k + 1,
            lock.angle.to_degrees()
        ),
        note: Some(format!(
            "Reduced arm of '{}': joint {} held by its brake at {} rad; links {} and {} merged.",
            robot.name(),
            k + 1,
            lock.angle,
            k,
            k + 1
        )),
        gravity: desc.gravity,
        joints,
        tool: Some(general(&tool, Vector3::z())),
    };
    Ok(Robot::new(file)?)
}

/// The free joints (0-based, in order) of a chain of `n` joints with `lock`.
pub fn free_joints(n: usize, lock: Lock) -> Vec<usize> {
    (0..n).filter(|&j| j != lock.joint).collect()
}

/// The reduced arm's joint vector from the full one.
pub fn reduce(q: &[f64], lock: Lock) -> Vec<f64> {
    free_joints(q.len(), lock)
        .into_iter()
        .map(|j| q[j])
        .collect()
}

/// The full joint vector from the reduced one and the lock.
pub fn expand(q_free: &[f64], lock: Lock) -> Vec<f64> {
    let mut q = Vec::with_capacity(q_free.len() + 1);
    q.extend_from_slice(&q_free[..lock.joint]);
    q.push(lock.angle);
    q.extend_from_slice(&q_free[lock.joint..]);
    q
}

/// The controller poles of the reduced arm: `full` (2 per joint, joint by joint) without the
/// locked joint's pair.
pub fn reduced_poles(full: &[Complex<f64>], lock: Lock) -> Vec<Complex<f64>> {
    full.iter()
        .enumerate()
        .filter(|(i, _)| i / 2 != lock.joint)
        .map(|(_, p)| *p)
        .collect()
}

/// A reduced arm ready for control: the reduced robot's control-crate [`Arm`] and the lock.
#[derive(Debug, Clone)]
pub struct ReducedArm {
    /// The (n − 1)-joint arm (robot + dynamic model).
    pub arm: Arm,
    /// The lock.
    pub lock: Lock,
    /// Joints of the full arm.
    pub full_dof: usize,
}

impl ReducedArm {
    /// Builds the reduced robot and its dynamic model.
    pub fn new(robot: &Robot, lock: Lock) -> Result<Self> {
        let reduced = reduced_robot(robot, lock)?;
        Ok(Self {
            arm: Arm::new(reduced).map_err(control_err)?,
            lock,
            full_dof: robot.dof(),
        })
    }

    /// The operating point of the reduced arm at full-arm configuration `q` [rad] (the locked
    /// entry must equal the lock angle).
    pub fn operating_point(&self, q: &[f64]) -> Result<OperatingPoint> {
        self.check_full(q)?;
        operating_point::from_joints(&self.arm, &reduce(q, self.lock)).map_err(control_err)
    }

    /// The redesigned controller and observer at full-arm configuration `q` [rad]: `opts`'
    /// controller poles are those of the *full* arm (2n, joint by joint) and lose the locked
    /// joint's pair here; explicit observer poles, if given, likewise.
    pub fn redesign(&self, q: &[f64], opts: &DesignOptions) -> Result<Design> {
        let op = self.operating_point(q)?;
        let mut o = opts.clone();
        o.controller_poles = reduced_poles(&opts.controller_poles, self.lock);
        o.observer_poles = opts
            .observer_poles
            .as_ref()
            .map(|p| reduced_poles(p, self.lock));
        if let ftarm_control::IntegralChoice::On(int) = &mut o.integral {
            int.poles = int
                .poles
                .iter()
                .enumerate()
                .filter(|(i, _)| *i != self.lock.joint)
                .map(|(_, p)| *p)
                .collect();
        }
        design(&self.arm, &op, &o).map_err(control_err)
    }

    fn check_full(&self, q: &[f64]) -> Result<()> {
        if q.len() != self.full_dof {
            return Err(ftarm_kinematics::KinematicsError::DofMismatch {
                expected: self.full_dof,
                got: q.len(),
            }
            .into());
        }
        if (q[self.lock.joint] - self.lock.angle).abs() > 1e-12 {
            return Err(AccommodationError::InvalidInput {
                what: format!(
                    "joint {} must sit at its lock angle {}",
                    self.lock.joint + 1,
                    self.lock.angle
                ),
                value: q[self.lock.joint],
            });
        }
        Ok(())
    }
}

pub(crate) fn control_err(e: ftarm_control::ControlError) -> AccommodationError {
    AccommodationError::Control {
        reason: e.to_string(),
    }
}

fn general(x: &Isometry3<f64>, axis: Vector3<f64>) -> GeneralPlacement {
    let (r, p, y) = x.rotation.euler_angles();
    let t = x.translation.vector;
    GeneralPlacement {
        xyz: [t.x, t.y, t.z],
        rpy_deg: [r.to_degrees(), p.to_degrees(), y.to_degrees()],
        axis: [axis.x, axis.y, axis.z],
    }
}

fn link_file(l: &ftarm_kinematics::LinkInertia) -> LinkFile {
    let i = l.inertia;
    LinkFile {
        mass: l.mass,
        com: [l.com.x, l.com.y, l.com.z],
        inertia: [
            [i[(0, 0)], i[(0, 1)], i[(0, 2)]],
            [i[(1, 0)], i[(1, 1)], i[(1, 2)]],
            [i[(2, 0)], i[(2, 1)], i[(2, 2)]],
        ],
        triangle_inequality: true,
    }
}

fn to_matrix(a: &[[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::new(
        a[0][0], a[0][1], a[0][2], a[1][0], a[1][1], a[1][2], a[2][0], a[2][1], a[2][2],
    )
}

fn from_matrix(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    // Symmetrised: the product R I Rᵀ is symmetric up to rounding.
    let s = 0.5 * (m + m.transpose());
    [
        [s[(0, 0)], s[(0, 1)], s[(0, 2)]],
        [s[(1, 0)], s[(1, 1)], s[(1, 2)]],
        [s[(2, 0)], s[(2, 1)], s[(2, 2)]],
    ]
}

/// A link's parameters expressed in the parent frame through `x` (child frame in parent).
fn transformed(l: &LinkFile, x: &Isometry3<f64>) -> LinkFile {
    let r = x.rotation.to_rotation_matrix().into_inner();
    let c = x * nalgebra::Point3::from(Vector3::from(l.com));
    LinkFile {
        mass: l.mass,
        com: [c.x, c.y, c.z],
        inertia: from_matrix(&(r * to_matrix(&l.inertia) * r.transpose())),
        triangle_inequality: l.triangle_inequality,
    }
}

/// Two rigid bodies in one frame as one (parallel axis theorem).
fn merge(a: Option<LinkFile>, b: Option<LinkFile>) -> Option<LinkFile> {
    match (a, b) {
        (None, b) => b,
        (a, None) => a,
        (Some(a), Some(b)) => {
            let m = a.mass + b.mass;
            let (ca, cb) = (Vector3::from(a.com), Vector3::from(b.com));
            // Two massless links (mass 0 is valid) have no centre of mass to average: any
            // point serves, the shift terms vanish.
            let c = if m > 0.0 {
                (ca * a.mass + cb * b.mass) / m
            } else {
                Vector3::zeros()
            };
            let shift = |d: Vector3<f64>, mass: f64| {
                (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * mass
            };
            let i = to_matrix(&a.inertia)
                + shift(ca - c, a.mass)
                + to_matrix(&b.inertia)
                + shift(cb - c, b.mass);
            Some(LinkFile {
                mass: m,
                com: [c.x, c.y, c.z],
                inertia: from_matrix(&i),
                triangle_inequality: true,
            })
        }
    }
}

/// The redesigned controller of the reduced arm driving the *full* simulated arm: state
/// feedback and the full-order observer of a reduced [`Design`], in deviation coordinates
/// around a moving reference (the reconfiguration trajectory), with a computed-torque
/// feedforward from the reduced model:
///
/// ```text
/// ỹ_k  = y_f,k − q_ref(t_k)                                   (free joints' encoders)
/// x̂[k|k] = x̂[k|k−1] + L_c (ỹ_k − C x̂[k|k−1])
/// v_ff = (N·Kc·K)⁻¹ [(Ia N² + H) q̈_ref + C q̇_ref + N² Fv q̇_ref + g](q_ref)   (eq. 1, reduced)
/// v_f  = v_ff − K x̂[k|k],   v_locked = 0 (its power is cut)
/// x̂[k+1|k] = Φ x̂[k|k] + Γ (sat(v_f) − v_ff) + Γ_y ỹ_k
/// ```
///
/// At rest on the design point `v_ff` is the design's holding voltage `v_e`, and the loop is
/// the control crate's closed loop on the reduced model.
#[derive(Debug, Clone)]
pub struct ReducedController {
    design: Design,
    model: std::sync::Arc<ftarm_dynamics::Model>,
    data: ftarm_dynamics::Data,
    lock: Lock,
    free: Vec<usize>,
    k: nalgebra::DMatrix<f64>,
    state: ftarm_control::ObserverState,
    y_dev: nalgebra::DVector<f64>,
    v_dev: nalgebra::DVector<f64>,
    v_ff: nalgebra::DVector<f64>,
}

impl ReducedController {
    /// A controller from a reduced design; the observer starts at the measurement `y_full`
    /// (all n joints) relative to the reference `q_ref` (free joints), with zero speed error.
    pub fn new(design: Design, reduced: &ReducedArm, y_full: &[f64], q_ref: &[f64]) -> Self {
        let m = design.dof();
        let free = free_joints(reduced.full_dof, reduced.lock);
        let mut x0 = nalgebra::DVector::zeros(2 * m);
        for (i, &j) in free.iter().enumerate() {
            x0[i] = y_full[j] - q_ref[i];
        }
        let model = reduced.arm.model().clone();
        Self {
            k: design.k(),
            data: ftarm_dynamics::Data::new(&model),
            model,
            lock: reduced.lock,
            free,
            state: ftarm_control::ObserverState::new(x0, m),
            y_dev: nalgebra::DVector::zeros(m),
            v_dev: nalgebra::DVector::zeros(m),
            v_ff: nalgebra::DVector::zeros(m),
            design,
        }
    }

    /// The design in use.
    pub fn design(&self) -> &Design {
        &self.design
    }

    /// The feedforward voltages [V] of the reduced arm for a reference state (eq. 1 solved for
    /// v, Coulomb friction included while the reference moves).
    pub fn feedforward(&mut self, q: &[f64], qd: &[f64], qdd: &[f64]) -> &nalgebra::DVector<f64> {
        let m = self.model.clone();
        let tau = ftarm_dynamics::rnea(&m, &mut self.data, q, qd, qdd).clone();
        for i in 0..q.len() {
            let coulomb = if qd[i].abs() > 1e-9 {
                m.coulomb_joint()[i] * qd[i].signum()
            } else {
                0.0
            };
            let t =
                tau[i] + m.reflected_inertia()[i] * qdd[i] + m.viscous_joint()[i] * qd[i] + coulomb;
            self.v_ff[i] = t / m.input_gain()[i];
        }
        &self.v_ff
    }

    /// One tick: from the measurement `y_full` [rad] and the reference (free joints: position,
    /// speed, acceleration), the commanded voltages of all n joints into `v_full` [V] (the
    /// locked joint's is 0). Returns the observer innovation of the free joints [rad].
    pub fn command(
        &mut self,
        y_full: &[f64],
        q_ref: &[f64],
        qd_ref: &[f64],
        qdd_ref: &[f64],
        v_full: &mut [f64],
    ) -> &nalgebra::DVector<f64> {
        for (i, &j) in self.free.iter().enumerate() {
            self.y_dev[i] = y_full[j] - q_ref[i];
        }
        let obs = &self.design.digital.observer;
        obs.correct(&mut self.state, &self.y_dev);
        self.feedforward(q_ref, qd_ref, qdd_ref);
        self.v_dev.gemv(-1.0, &self.k, &self.state.post, 0.0);
        v_full.fill(0.0);
        let lim = &self.design.op.v_limit;
        for (i, &j) in self.free.iter().enumerate() {
            let v = self.v_ff[i] + self.v_dev[i];
            v_full[j] = v;
            // The observer is told what the amplifier can deliver.
            self.v_dev[i] = v.clamp(-lim[i], lim[i]) - self.v_ff[i];
        }
        &self.state.innovation
    }

    /// The observer's prediction to the next tick (call after advancing the arm).
    pub fn predict(&mut self) {
        self.design
            .digital
            .observer
            .predict(&mut self.state, &self.v_dev);
    }

    /// The lock.
    pub fn lock(&self) -> Lock {
        self.lock
    }
}
