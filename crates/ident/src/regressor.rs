//! The inverse-dynamics identification model τ = Y(q, q̇, q̈)·π (Khalil & Dombre, *Modeling,
//! Identification and Control of Robots*, 2002, §12.3; Atkeson, An & Hollerbach 1986).
//!
//! π holds, per link j, its ten standard inertial parameters in Pinocchio's order
//! (`Inertia::toDynamicParameters`, so that Y can be compared with
//! `computeJointTorqueRegressor`): m, m·cₓ, m·c_y, m·c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz,
//! with I the inertia about the **joint frame's origin** (I = I_c + m(|c|²1 − c·cᵀ), Huygens–
//! Steiner), in the link's joint frame after its rotation (the frame ftarm's robot files give
//! the link in, whatever the placement: modified DH, standard DH or URDF). Then, per joint and
//! as chosen by [`Columns`], the joint-side viscous coefficient (column q̇ⱼ), the Coulomb level
//! (sign q̇ⱼ), a constant offset (1), and the armature, the rotor inertia reflected through the
//! gear N²·J_m (q̈ⱼ).
//!
//! The rows come from the Newton–Euler equations, which are linear in each link's parameters:
//! in link j's frame, with ω, α its angular velocity and acceleration and a the classical
//! acceleration of its origin (gravity entered as a base acceleration −g),
//!
//! - force  F = m·a + (α× + ω×ω×)·(m c)
//! - moment about the origin  N = I·α + ω×(I·ω) − a×(m c)
//!
//! and joint i's torque sums, for every link j ≥ i, the i-axis component of that wrench moved
//! to joint i's origin.

use crate::error::{IdentError, Result};
use ftarm_kinematics::Robot;
use nalgebra::{DMatrix, DVector, Matrix3, SMatrix, UnitQuaternion, Vector3};

/// Standard inertial parameters per link.
pub const LINK_PARAMETERS: usize = 10;

/// The names of the ten inertial parameters of a link, in their order in π.
pub const LINK_PARAMETER_NAMES: [&str; LINK_PARAMETERS] = [
    "m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz",
];

/// The per-joint columns appended after the inertial ones.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Columns {
    /// Viscous friction, τ = f_v·q̇ [N·m·s/rad].
    pub viscous: bool,
    /// Coulomb friction, τ = f_c·sign(q̇) [N·m].
    pub coulomb: bool,
    /// A constant torque offset [N·m] (sensor offset, friction asymmetry).
    pub offset: bool,
    /// Armature, N²·J_m [kg·m²], on q̈.
    pub armature: bool,
}

impl Default for Columns {
    /// All four.
    fn default() -> Self {
        Self {
            viscous: true,
            coulomb: true,
            offset: true,
            armature: true,
        }
    }
}

impl Columns {
    /// None: the rigid-body regressor alone (Pinocchio's).
    pub const RIGID: Self = Self {
        viscous: false,
        coulomb: false,
        offset: false,
        armature: false,
    };

    fn names(&self) -> Vec<&'static str> {
        [
            (self.viscous, "fv"),
            (self.coulomb, "fc"),
            (self.offset, "off"),
            (self.armature, "Ia"),
        ]
        .iter()
        .filter(|(on, _)| *on)
        .map(|(_, n)| *n)
        .collect()
    }
}

/// One joint's constant geometry: the placement of its frame in the parent's and its axis.
#[derive(Debug, Clone)]
struct JointGeometry {
    rot: UnitQuaternion<f64>,
    trans: Vector3<f64>,
    axis: nalgebra::Unit<Vector3<f64>>,
}

/// The regressor of one arm: its geometry and the column layout.
#[derive(Debug, Clone)]
pub struct Regressor {
    joints: Vec<JointGeometry>,
    gravity: Vector3<f64>,
    columns: Columns,
    names: Vec<String>,
}

/// Per-sample scratch, so that building rows allocates nothing.
#[derive(Debug, Clone)]
struct Kin {
    rot: Matrix3<f64>,
    omega: Vector3<f64>,
    alpha: Vector3<f64>,
    acc: Vector3<f64>,
}

/// [v]×, the cross-product matrix.
fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// L(w) with I·w = L(w)·(I_xx, I_xy, I_yy, I_xz, I_yz, I_zz).
fn inertia_map(w: &Vector3<f64>) -> SMatrix<f64, 3, 6> {
    SMatrix::<f64, 3, 6>::from_row_slice(&[
        w.x, w.y, 0.0, w.z, 0.0, 0.0, //
        0.0, w.x, w.y, 0.0, w.z, 0.0, //
        0.0, 0.0, 0.0, w.x, w.y, w.z,
    ])
}

impl Regressor {
    /// The regressor of `robot`'s chain with the per-joint `columns`.
    pub fn new(robot: &Robot, columns: Columns) -> Self {
        let joints: Vec<JointGeometry> = robot
            .chain()
            .joints()
            .iter()
            .map(|j| JointGeometry {
                rot: j.placement.rotation,
                trans: j.placement.translation.vector,
                axis: j.axis,
            })
            .collect();
        let n = joints.len();
        let mut names = Vec::with_capacity(n * (LINK_PARAMETERS + 4));
        for j in 1..=n {
            names.extend(LINK_PARAMETER_NAMES.iter().map(|p| format!("link{j}.{p}")));
        }
        for j in 1..=n {
            names.extend(columns.names().iter().map(|p| format!("joint{j}.{p}")));
        }
        Self {
            joints,
            gravity: robot.gravity(),
            columns,
            names,
        }
    }

    /// Number of joints n.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// Number of parameters (columns of Y): 10·n plus the per-joint columns.
    pub fn parameters(&self) -> usize {
        self.names.len()
    }

    /// The column layout.
    pub fn columns(&self) -> Columns {
        self.columns
    }

    /// The parameters' names, `link3.Ixy`, `joint2.fv`, in the order of π.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Y(q, q̇, q̈), n × [`Regressor::parameters`], written into `y` (resized if needed).
    pub fn compute_into(
        &self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        y: &mut DMatrix<f64>,
    ) -> Result<()> {
        let n = self.dof();
        for (what, v) in [("q", q), ("qd", qd), ("qdd", qdd)] {
            if v.len() != n {
                return Err(IdentError::Length {
                    what: what.to_owned(),
                    got: v.len(),
                    expected: n,
                });
            }
        }
        if y.nrows() != n || y.ncols() != self.parameters() {
            *y = DMatrix::zeros(n, self.parameters());
        } else {
            y.fill(0.0);
        }
        let kin = self.forward_pass(q, qd, qdd);
        self.inertial_rows(&kin, y);
        self.joint_columns(qd, qdd, y);
        Ok(())
    }

    /// Y(q, q̇, q̈) as a new matrix.
    pub fn compute(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> Result<DMatrix<f64>> {
        let mut y = DMatrix::zeros(self.dof(), self.parameters());
        self.compute_into(q, qd, qdd, &mut y)?;
        Ok(y)
    }

    /// Velocities and accelerations of every link, in its own frame: the forward pass of the
    /// recursive Newton–Euler algorithm (Featherstone 2008, §5.3) with classical accelerations,
    /// gravity as the base acceleration −g.
    fn forward_pass(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> Vec<Kin> {
        let mut out = Vec::with_capacity(self.dof());
        let (mut w, mut dw, mut a) = (Vector3::zeros(), Vector3::zeros(), -self.gravity);
        for (i, j) in self.joints.iter().enumerate() {
            let r = (j.rot * UnitQuaternion::from_axis_angle(&j.axis, q[i]))
                .to_rotation_matrix()
                .into_inner();
            let z = j.axis.into_inner();
            // The parent's origin acceleration carried to this joint's origin.
            let a_here = a + dw.cross(&j.trans) + w.cross(&w.cross(&j.trans));
            let w_in = r.transpose() * w;
            let dw_new = r.transpose() * dw + z * qdd[i] + w_in.cross(&(z * qd[i]));
            w = w_in + z * qd[i];
            dw = dw_new;
            a = r.transpose() * a_here;
            out.push(Kin {
                rot: r,
                omega: w,
                alpha: dw,
                acc: a,
            });
        }
        out
    }

    /// The inertial columns: each link's wrench (linear in its 10 parameters) carried down the
    /// chain, projected on every joint axis below it.
    fn inertial_rows(&self, kin: &[Kin], y: &mut DMatrix<f64>) {
        for (j, k) in kin.iter().enumerate() {
            // Rows 0..3 moment about the origin, 3..6 force; columns (m, h, Ī).
            let mut b = SMatrix::<f64, 6, 10>::zeros();
            let wx = skew(&k.omega);
            b.fixed_view_mut::<3, 1>(3, 0).copy_from(&k.acc);
            b.fixed_view_mut::<3, 3>(3, 1)
                .copy_from(&(skew(&k.alpha) + wx * wx));
            b.fixed_view_mut::<3, 3>(0, 1).copy_from(&(-skew(&k.acc)));
            b.fixed_view_mut::<3, 6>(0, 4)
                .copy_from(&(inertia_map(&k.alpha) + wx * inertia_map(&k.omega)));
            let col = j * LINK_PARAMETERS;
            for i in (0..=j).rev() {
                let z = self.joints[i].axis.into_inner();
                let row = z.transpose() * b.fixed_rows::<3>(0);
                y.view_mut((i, col), (1, LINK_PARAMETERS)).copy_from(&row);
                if i > 0 {
                    // Into the parent frame: F' = R·F, N' = R·N + p × (R·F).
                    let r = kin[i].rot;
                    let p = skew(&self.joints[i].trans);
                    let f = r * b.fixed_rows::<3>(3);
                    let m = r * b.fixed_rows::<3>(0) + p * f;
                    b.fixed_rows_mut::<3>(0).copy_from(&m);
                    b.fixed_rows_mut::<3>(3).copy_from(&f);
                }
            }
        }
    }

    /// The per-joint friction, offset and armature columns.
    fn joint_columns(&self, qd: &[f64], qdd: &[f64], y: &mut DMatrix<f64>) {
        let n = self.dof();
        let per = self.columns.names().len();
        for i in 0..n {
            let mut c = n * LINK_PARAMETERS + i * per;
            let values = [
                (self.columns.viscous, qd[i]),
                (self.columns.coulomb, sign(qd[i])),
                (self.columns.offset, 1.0),
                (self.columns.armature, qdd[i]),
            ];
            for (on, v) in values {
                if on {
                    y[(i, c)] = v;
                    c += 1;
                }
            }
        }
    }

    /// The parameter vector π of `robot` as its file gives it: the links' inertial parameters,
    /// then per joint the joint-side viscous and Coulomb coefficients and the armature of its
    /// actuator (N²·f_v, N·f_c, N²·J_m; zero without one), and a zero offset.
    pub fn parameters_of(&self, robot: &Robot) -> Result<DVector<f64>> {
        let n = self.dof();
        let mut pi = DVector::zeros(self.parameters());
        for j in 0..n {
            let l = robot
                .link(j)
                .ok_or(IdentError::MissingLink { joint: j + 1 })?;
            let c = l.com;
            let i_o = l.inertia + l.mass * (c.dot(&c) * Matrix3::identity() - c * c.transpose());
            let h = l.mass * c;
            let p = [
                l.mass,
                h.x,
                h.y,
                h.z,
                i_o[(0, 0)],
                i_o[(0, 1)],
                i_o[(1, 1)],
                i_o[(0, 2)],
                i_o[(1, 2)],
                i_o[(2, 2)],
            ];
            pi.rows_mut(j * LINK_PARAMETERS, LINK_PARAMETERS)
                .copy_from_slice(&p);
        }
        let per = self.columns.names().len();
        for j in 0..n {
            let (fv, fc, ia) = robot.actuator(j).map_or((0.0, 0.0, 0.0), |a| {
                let g = a.gear_ratio;
                (a.viscous * g * g, a.coulomb * g, a.rotor_inertia * g * g)
            });
            let mut c = n * LINK_PARAMETERS + j * per;
            for (on, v) in [
                (self.columns.viscous, fv),
                (self.columns.coulomb, fc),
                (self.columns.offset, 0.0),
                (self.columns.armature, ia),
            ] {
                if on {
                    pi[c] = v;
                    c += 1;
                }
            }
        }
        Ok(pi)
    }
}

/// sign(x), 0 at 0 (a joint at rest: the Coulomb term is then whatever holds it, not ±f_c).
fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}
