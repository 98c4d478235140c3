//! The robot description: a JSON file format (serde) and its validated form.
//!
//! A robot file holds the name, gravity, and for each joint its placement (modified DH after
//! Khalil–Kleinfinger, standard DH, or a general URDF-like placement), its limits (eq. 7 of the
//! paper, closed intervals — paper-notes #9; a `continuous` joint has none) and, for the
//! dynamics, the link's inertial parameters and the joint's actuator. Angles in files are in
//! degrees (fields end in `_deg`), lengths in metres, everything else SI. `fixtures/sirts.json`
//! is the paper's 5R arm.
//!
//! Frames of a link's `com` and `inertia` (what published tables use):
//! - `mdh` (Khalil–Kleinfinger): frame j, the frame whose z axis is joint j's axis;
//! - `dh` (standard, distal): DH frame j, at the *far* end of link j (z along joint j+1), as in
//!   Corke's Robotics Toolbox and Spong–Hutchinson–Vidyasagar. ftarm turns them into its own
//!   joint frame (the proximal frame turned by θ_j) by the row's constant transform
//!   Rz(offset)·Tz(d)·Tx(a)·Rx(α), so a table such as Corke's Puma 560 is typed as published;
//! - `general`: the joint frame after its rotation (the URDF child link frame).
//!
//! A second form of robot file sits over a URDF ([`UrdfRobotFile`]): `{"urdf": "ur5.urdf",
//! "tip": "tool0", "actuators": {"shoulder_pan_joint": {…}}}` — the URDF stays the single
//! source of geometry and inertia, the robot file adds motor, gear and limit data by joint
//! name. Its path is relative to the robot file.
//!
//! Loading ([`Robot::from_file`], [`Robot::from_json_str`], [`Robot::new`], [`load`]) validates
//! everything and names the joint and the field of the first problem it finds.

use crate::chain::{Chain, Joint, Limits};
use crate::error::{KinematicsError, Result};
use crate::urdf::{ChainSelection, ImportSummary};
use nalgebra::{Isometry3, Matrix3, Point3, Translation3, Unit, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A robot file as written on disk (before validation).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotFile {
    /// The robot's name.
    pub name: String,
    /// Free text: provenance of the figures, what is assumed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
    /// Gravity in the base frame [m/s²], e.g. `[0, 0, -9.81]`.
    pub gravity: [f64; 3],
    /// The joints from the base to the tool.
    pub joints: Vec<JointFile>,
    /// The tool frame relative to the last joint's frame (identity when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tool: Option<GeneralPlacement>,
}

/// The kind of a joint. Only revolute joints are supported by the models.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum JointKind {
    /// Rotation about the joint axis, within `limits_deg`.
    #[default]
    Revolute,
    /// Rotation about the joint axis without limits (URDF's `continuous`): limits ±∞, and the
    /// file gives no `limits_deg`.
    Continuous,
    /// Translation along the joint axis (accepted by the format, rejected by validation).
    Prismatic,
}

/// The `limits_deg` of a joint that has none (a `continuous` joint): ±∞.
fn unbounded_deg() -> [f64; 2] {
    [f64::NEG_INFINITY, f64::INFINITY]
}

fn is_unbounded(l: &[f64; 2]) -> bool {
    *l == unbounded_deg()
}

/// One joint of a robot file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointFile {
    /// The joint's name (defaults to `joint<j>`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// The joint kind (revolute by default).
    #[serde(default)]
    pub kind: JointKind,
    /// Where the joint sits relative to the previous frame.
    pub placement: Placement,
    /// Joint limits `[min, max]` [deg], closed interval (paper eq. 7, paper-notes #9). Absent
    /// (±∞) for a `continuous` joint, and only there.
    #[serde(default = "unbounded_deg", skip_serializing_if = "is_unbounded")]
    pub limits_deg: [f64; 2],
    /// Inertial parameters of the link this joint moves.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub link: Option<LinkFile>,
    /// The joint's actuator (DC motor, gear, amplifier, encoder).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub actuator: Option<Actuator>,
    /// The arm's own servo tuning for this joint: the closed-loop pole pair [rad/s] (two
    /// negative reals) that the state-feedback design places for it when the design is not
    /// given poles. Absent on every joint: the control crate derives the pairs from the
    /// linearised model and the amplifier's voltage budget. Either every joint gives it or none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub servo_poles_rad_s: Option<[f64; 2]>,
}

/// A joint placement, in one of three conventions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Placement {
    /// Modified DH (Khalil–Kleinfinger, as in the paper):
    /// T(j−1 → j) = Rx(α) · Tx(d) · Rz(θ + offset) · Tz(r).
    Mdh {
        /// α_j [deg].
        alpha_deg: f64,
        /// d_j [m].
        d: f64,
        /// r_j [m].
        r: f64,
        /// Constant added to the joint variable [deg].
        #[serde(default)]
        theta_offset_deg: f64,
    },
    /// Standard (distal) DH: T(j−1 → j) = Rz(θ + offset) · Tz(d) · Tx(a) · Rx(α).
    Dh {
        /// d_j [m].
        d: f64,
        /// a_j [m].
        a: f64,
        /// α_j [deg].
        alpha_deg: f64,
        /// Constant added to the joint variable [deg].
        #[serde(default)]
        theta_offset_deg: f64,
    },
    /// A general placement (as a URDF joint origin) then rotation about `axis`.
    General(GeneralPlacement),
}

/// A rigid placement `xyz` + roll-pitch-yaw (URDF's fixed-axis X-Y-Z convention), and an axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GeneralPlacement {
    /// Translation [m].
    pub xyz: [f64; 3],
    /// Roll, pitch, yaw [deg]: R = Rz(yaw) · Ry(pitch) · Rx(roll).
    #[serde(default)]
    pub rpy_deg: [f64; 3],
    /// Joint axis in the joint frame (unit length after normalisation). Default z. Ignored for
    /// the tool.
    #[serde(default = "z_axis")]
    pub axis: [f64; 3],
}

fn z_axis() -> [f64; 3] {
    [0.0, 0.0, 1.0]
}

/// Inertial parameters of one link as written in a robot file.
///
/// The frame is the placement's (module docs): frame j for `mdh` and `general`, the distal DH
/// frame j for `dh`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkFile {
    /// Mass [kg]; 0 for a massless link (it may still have an inertia, e.g. a rotor's).
    pub mass: f64,
    /// Centre of mass in the link's frame [m].
    pub com: [f64; 3],
    /// Inertia tensor about the centre of mass, in the link frame's axes [kg·m²] (rows).
    pub inertia: [[f64; 3]; 3],
    /// Whether the principal moments must satisfy the triangle inequality I1 + I2 ≥ I3 (default
    /// true). Set false only to keep published figures that violate it as they are (Corke's
    /// Puma 560 links 1 and 3): the dynamics do not need it, a physical body does.
    #[serde(default = "yes", skip_serializing_if = "is_yes")]
    pub triangle_inequality: bool,
}

fn yes() -> bool {
    true
}

fn is_yes(b: &bool) -> bool {
    *b
}

/// A joint's actuator (motor side, the paper's eq. 1 notation).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Actuator {
    /// Rotor inertia Ia [kg·m²] (motor side).
    pub rotor_inertia: f64,
    /// Gear ratio N (motor angle = N · joint angle).
    pub gear_ratio: f64,
    /// Viscous friction Fv [N·m·s/rad] (motor side).
    pub viscous: f64,
    /// Coulomb friction Fs [N·m] (motor side).
    pub coulomb: f64,
    /// Motor torque constant Kc [N·m/A].
    pub torque_constant: f64,
    /// Current amplifier gain K [A/V].
    pub amplifier_gain: f64,
    /// Whether the joint has a brake (engaged when power is cut, Table 1).
    pub brake: bool,
    /// The brake's holding torque, joint side [N·m], where the maker publishes it; absent, the
    /// accommodation assumes a fraction of the stall torque
    /// (`ftarm_accommodation::supervisor::DEFAULT_BRAKE_STALL_FRACTION`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub brake_holding_torque: Option<f64>,
    /// Amplifier input range ±`voltage_limit` [V].
    pub voltage_limit: f64,
    /// Encoder counts per motor revolution.
    pub encoder_counts: u32,
}

impl Actuator {
    /// Joint-side encoder resolution 2π / (counts · N) [rad].
    pub fn encoder_resolution(&self) -> f64 {
        std::f64::consts::TAU / (f64::from(self.encoder_counts) * self.gear_ratio)
    }
}

/// Validated inertial parameters of one link, in the chain's joint frame j (after the joint's
/// rotation; for a standard-DH row converted from the distal DH frame, see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkInertia {
    /// Mass [kg] (≥ 0).
    pub mass: f64,
    /// Centre of mass in the joint frame [m].
    pub com: Vector3<f64>,
    /// Inertia tensor about the centre of mass, joint-frame axes [kg·m²] (positive
    /// semi-definite, principal moments satisfying the triangle inequality).
    pub inertia: Matrix3<f64>,
}

/// A validated robot: its kinematic chain, and the dynamic parameters where given.
#[derive(Debug, Clone, PartialEq)]
pub struct Robot {
    name: String,
    gravity: Vector3<f64>,
    chain: Chain,
    links: Vec<Option<LinkInertia>>,
    actuators: Vec<Option<Actuator>>,
    description: RobotFile,
}

impl Robot {
    /// Reads and validates a robot file (either form: joints, or over a URDF, whose path is
    /// then relative to the robot file's folder). See [`load`] for URDF files and the chain
    /// selection.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self> {
        Ok(load(path, &ChainSelection::default())?.robot)
    }

    /// Parses and validates a robot description in JSON (either form; a URDF path is relative
    /// to the working directory).
    pub fn from_json_str(text: &str) -> Result<Self> {
        Ok(from_json_in(text, Path::new(""), &ChainSelection::default())?.robot)
    }

    /// Validates a description and builds the robot.
    pub fn new(file: RobotFile) -> Result<Self> {
        if file.name.trim().is_empty() {
            return Err(robot_err("name", "is empty"));
        }
        check_finite_vec(&file.gravity).map_err(|r| robot_err("gravity", &r))?;
        if file.joints.is_empty() {
            return Err(robot_err("joints", "a robot needs at least one joint"));
        }
        let mut joints = Vec::with_capacity(file.joints.len());
        let mut links = Vec::with_capacity(file.joints.len());
        let mut actuators = Vec::with_capacity(file.joints.len());
        // A standard-DH row's transform lies *after* its joint's rotation: it is carried over
        // into the next joint's placement (or the tool). See `Placement`.
        let mut carry = Isometry3::identity();
        for (i, jf) in file.joints.iter().enumerate() {
            let j = i + 1;
            let (pre, post, axis) = placement_parts(j, &jf.placement)?;
            check_kind_and_limits(j, jf)?;
            let [lo, hi] = jf.limits_deg;
            joints.push(Joint {
                name: jf.name.clone().unwrap_or_else(|| format!("joint{j}")),
                placement: carry * pre,
                axis,
                limits: Limits {
                    min: lo.to_radians(),
                    max: hi.to_radians(),
                },
            });
            carry = post;
            // A standard-DH row gives its link in the distal frame, `post` past the joint frame.
            links.push(
                jf.link
                    .as_ref()
                    .map(|l| validate_link(j, l).map(|b| b.seen_from(&post)))
                    .transpose()?,
            );
            if let Some(a) = &jf.actuator {
                validate_actuator(j, a)?;
            }
            actuators.push(jf.actuator);
            check_servo_poles(j, jf)?;
        }
        check_poles_all_or_none(&file)?;
        let tool = match &file.tool {
            Some(t) => {
                let (x, _) = general_placement(t).map_err(|r| robot_err("tool", &r))?;
                carry * x
            }
            None => carry,
        };
        Ok(Self {
            name: file.name.clone(),
            gravity: Vector3::from(file.gravity),
            chain: Chain::new(joints, tool),
            links,
            actuators,
            description: file,
        })
    }

    /// The robot's name.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// Gravity in the base frame [m/s²].
    pub fn gravity(&self) -> Vector3<f64> {
        self.gravity
    }
    /// The kinematic chain.
    pub fn chain(&self) -> &Chain {
        &self.chain
    }
    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.chain.dof()
    }
    /// Inertial parameters of link `j` (0-based), if the file gives them.
    pub fn link(&self, j: usize) -> Option<&LinkInertia> {
        self.links.get(j).and_then(Option::as_ref)
    }
    /// Actuator of joint `j` (0-based), if the file gives it.
    pub fn actuator(&self, j: usize) -> Option<&Actuator> {
        self.actuators.get(j).and_then(Option::as_ref)
    }
    /// The arm's own servo pole pairs [rad/s], joint by joint, when its file gives them
    /// (`servo_poles_rad_s` on every joint; the paper arm's `fixtures/sirts.json` does).
    pub fn servo_poles(&self) -> Option<Vec<[f64; 2]>> {
        self.description
            .joints
            .iter()
            .map(|jf| jf.servo_poles_rad_s)
            .collect()
    }
    /// The description this robot was built from (for writing it back out).
    pub fn description(&self) -> &RobotFile {
        &self.description
    }
    /// The description as pretty JSON.
    pub fn to_json_string(&self) -> String {
        serde_json::to_string_pretty(&self.description).expect("a RobotFile always serialises")
    }
}

fn field_err(joint: usize, field: &str, reason: &str) -> KinematicsError {
    KinematicsError::InvalidField {
        joint,
        field: field.to_owned(),
        reason: reason.to_owned(),
    }
}

fn robot_err(field: &str, reason: &str) -> KinematicsError {
    KinematicsError::InvalidRobot {
        field: field.to_owned(),
        reason: reason.to_owned(),
    }
}

fn check_finite_vec(v: &[f64]) -> std::result::Result<(), String> {
    match v.iter().find(|x| !x.is_finite()) {
        Some(x) => Err(format!("{x} is not finite")),
        None => Ok(()),
    }
}

fn check_finite(joint: usize, field: &str, v: f64) -> Result<()> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(field_err(joint, field, &format!("{v} is not finite")))
    }
}

/// A placement split into (transform before the rotation, transform after it, axis).
type PlacementParts = (Isometry3<f64>, Isometry3<f64>, Unit<Vector3<f64>>);

/// Splits a placement into (transform before the rotation, transform after it, axis).
fn placement_parts(j: usize, p: &Placement) -> Result<PlacementParts> {
    let z = Vector3::z_axis();
    match *p {
        Placement::Mdh {
            alpha_deg,
            d,
            r,
            theta_offset_deg,
        } => {
            for (f, v) in [
                ("placement.mdh.alpha_deg", alpha_deg),
                ("placement.mdh.d", d),
                ("placement.mdh.r", r),
                ("placement.mdh.theta_offset_deg", theta_offset_deg),
            ] {
                check_finite(j, f, v)?;
            }
            // Rz(θ + off)·Tz(r) = Rz(off)·Tz(r)·Rz(θ): both commute with Rz(θ).
            let pre = rot_x(alpha_deg.to_radians())
                * tr(d, 0.0, 0.0)
                * rot_z(theta_offset_deg.to_radians())
                * tr(0.0, 0.0, r);
            Ok((pre, Isometry3::identity(), z))
        }
        Placement::Dh {
            d,
            a,
            alpha_deg,
            theta_offset_deg,
        } => {
            for (f, v) in [
                ("placement.dh.d", d),
                ("placement.dh.a", a),
                ("placement.dh.alpha_deg", alpha_deg),
                ("placement.dh.theta_offset_deg", theta_offset_deg),
            ] {
                check_finite(j, f, v)?;
            }
            let post = rot_z(theta_offset_deg.to_radians())
                * tr(0.0, 0.0, d)
                * tr(a, 0.0, 0.0)
                * rot_x(alpha_deg.to_radians());
            Ok((Isometry3::identity(), post, z))
        }
        Placement::General(ref g) => {
            let (x, axis) =
                general_placement(g).map_err(|r| field_err(j, "placement.general", &r))?;
            Ok((x, Isometry3::identity(), axis))
        }
    }
}

fn general_placement(
    g: &GeneralPlacement,
) -> std::result::Result<(Isometry3<f64>, Unit<Vector3<f64>>), String> {
    check_finite_vec(&g.xyz).map_err(|r| format!("xyz: {r}"))?;
    check_finite_vec(&g.rpy_deg).map_err(|r| format!("rpy_deg: {r}"))?;
    check_finite_vec(&g.axis).map_err(|r| format!("axis: {r}"))?;
    let axis = Unit::try_new(Vector3::from(g.axis), 1e-12).ok_or("axis: zero vector")?;
    let [r, p, y] = g.rpy_deg.map(f64::to_radians);
    let rot = UnitQuaternion::from_euler_angles(r, p, y);
    Ok((
        Isometry3::from_parts(Translation3::from(Vector3::from(g.xyz)), rot),
        axis,
    ))
}

fn rot_x(a: f64) -> Isometry3<f64> {
    Isometry3::rotation(Vector3::x() * a)
}
fn rot_z(a: f64) -> Isometry3<f64> {
    Isometry3::rotation(Vector3::z() * a)
}
fn tr(x: f64, y: f64, z: f64) -> Isometry3<f64> {
    Isometry3::translation(x, y, z)
}

impl LinkInertia {
    /// The same body seen from a frame in which the link's frame sits at `x`: COM moved, inertia
    /// turned, `I' = R·I·Rᵀ`.
    pub fn seen_from(&self, x: &Isometry3<f64>) -> Self {
        let r = x.rotation.to_rotation_matrix();
        Self {
            mass: self.mass,
            com: (x * Point3::from(self.com)).coords,
            inertia: r.matrix() * self.inertia * r.matrix().transpose(),
        }
    }
}

fn validate_link(j: usize, l: &LinkFile) -> Result<LinkInertia> {
    check_finite(j, "link.mass", l.mass)?;
    if l.mass < 0.0 {
        return Err(field_err(
            j,
            "link.mass",
            &format!("{} kg is negative", l.mass),
        ));
    }
    check_finite_vec(&l.com).map_err(|r| field_err(j, "link.com", &r))?;
    let flat: Vec<f64> = l.inertia.iter().flatten().copied().collect();
    check_finite_vec(&flat).map_err(|r| field_err(j, "link.inertia", &r))?;
    let i = Matrix3::from_row_slice(&flat);
    let scale = i.abs().max().max(f64::MIN_POSITIVE);
    if (i - i.transpose()).abs().max() > 1e-9 * scale {
        return Err(field_err(j, "link.inertia", "tensor is not symmetric"));
    }
    let tol = 1e-9 * scale;
    let mut eig: Vec<f64> = nalgebra::SymmetricEigen::new(i)
        .eigenvalues
        .iter()
        .copied()
        .collect();
    eig.sort_by(f64::total_cmp);
    // Positive semi-definite: a point mass (zero inertia) and a massless link are allowed.
    if eig[0] < -tol {
        return Err(field_err(
            j,
            "link.inertia",
            &format!("tensor is not positive semi-definite (principal moments {eig:?})"),
        ));
    }
    // A physical body's principal moments satisfy I1 + I2 ≥ I3 (I3 the largest).
    let (a, b, c) = (eig[0], eig[1], eig[2]);
    if l.triangle_inequality && a + b < c - tol {
        return Err(field_err(
            j,
            "link.inertia",
            &format!(
                "principal moments {a}, {b}, {c} violate the triangle inequality {a} + {b} ≥ {c} \
                 (no rigid body has them). Fix: raise the two smaller moments until they sum to \
                 at least {c}, e.g. both to {h} (where only the moment about the joint axis \
                 matters, as for a first link turning about a fixed axis, no torque changes); or, \
                 to keep published figures as they are (some tables violate it, e.g. Corke's \
                 Puma 560), set \"triangle_inequality\": false in this link",
                h = 0.5 * c
            ),
        ));
    }
    Ok(LinkInertia {
        mass: l.mass,
        com: Vector3::from(l.com),
        inertia: i,
    })
}

fn validate_actuator(j: usize, a: &Actuator) -> Result<()> {
    if let Some(h) = a.brake_holding_torque {
        check_finite(j, "actuator.brake_holding_torque", h)?;
        if h <= 0.0 {
            return Err(field_err(
                j,
                "actuator.brake_holding_torque",
                &format!("{h} N·m is not positive"),
            ));
        }
        if !a.brake {
            return Err(field_err(
                j,
                "actuator.brake_holding_torque",
                "given for a joint without a brake (brake: false)",
            ));
        }
    }
    let positive = [
        ("actuator.gear_ratio", a.gear_ratio),
        ("actuator.torque_constant", a.torque_constant),
        ("actuator.amplifier_gain", a.amplifier_gain),
        ("actuator.voltage_limit", a.voltage_limit),
    ];
    let non_negative = [
        ("actuator.rotor_inertia", a.rotor_inertia),
        ("actuator.viscous", a.viscous),
        ("actuator.coulomb", a.coulomb),
    ];
    for (f, v) in positive.iter().chain(non_negative.iter()) {
        check_finite(j, f, *v)?;
    }
    if a.gear_ratio < 0.0 {
        return Err(field_err(
            j,
            "actuator.gear_ratio",
            &format!(
                "{} is negative: give |G| = {} (ftarm's N is the magnitude, motor angle = N · \
                 joint angle; a negative G, as in the Robotics Toolbox, only says that the motor \
                 turns the other way)",
                a.gear_ratio,
                a.gear_ratio.abs()
            ),
        ));
    }
    for (f, v) in positive {
        if v <= 0.0 {
            return Err(field_err(j, f, &format!("{v} is not positive")));
        }
    }
    for (f, v) in non_negative {
        if v < 0.0 {
            return Err(field_err(j, f, &format!("{v} is negative")));
        }
    }
    if a.encoder_counts == 0 {
        return Err(field_err(
            j,
            "actuator.encoder_counts",
            "must be at least 1",
        ));
    }
    Ok(())
}

/// A robot file over a URDF: the URDF gives the geometry, the inertia and the chain; this file
/// adds what URDF lacks (actuators, tighter limits, gravity) by joint name.
///
/// ```json
/// {"urdf": "ur5_robot.urdf", "tip": "tool0",
///  "actuators": {"shoulder_pan_joint": {"rotor_inertia": 3e-5, "gear_ratio": 101, …}}}
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UrdfRobotFile {
    /// The URDF, relative to this file's folder.
    pub urdf: PathBuf,
    /// Name (default: the URDF's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Free text: provenance, what is assumed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
    /// Gravity in the base frame [m/s²] (default (0, 0, −9.81)).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gravity: Option<[f64; 3]>,
    /// Base link of the chain (default: the URDF's root).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base: Option<String>,
    /// Tip link of the chain (default: the only leaf reached through the most revolute joints).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tip: Option<String>,
    /// Actuators by joint name.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub actuators: BTreeMap<String, Actuator>,
    /// Joint limits by joint name [deg], replacing the URDF's (e.g. tighter working limits).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub limits_deg: BTreeMap<String, [f64; 2]>,
}

/// A loaded robot and, when it came from a URDF, what the import welded and lumped.
#[derive(Debug, Clone)]
pub struct Loaded {
    /// The validated robot.
    pub robot: Robot,
    /// The URDF import's summary (None for a robot file that lists its joints).
    pub import: Option<ImportSummary>,
}

/// Loads a robot from a URDF (`.urdf`), a robot file listing its joints, or a robot file over
/// a URDF, with the chain chosen by `selection` (base and tip links; for a robot file over a
/// URDF, they replace the file's `base` and `tip`).
///
/// A selection given for a robot file that lists its joints is an error: such a file has no
/// tree to choose from.
pub fn load(path: impl AsRef<Path>, selection: &ChainSelection) -> Result<Loaded> {
    let path = path.as_ref();
    if is_urdf(path) {
        let import = crate::urdf::import_file(path, selection)?;
        let robot = Robot::new(import.file)?;
        return Ok(Loaded {
            robot,
            import: Some(import.summary),
        });
    }
    let text = read(path)?;
    let dir = path.parent().unwrap_or(Path::new(""));
    from_json_in(&text, dir, selection)
}

/// Whether [`load`] reads `path` as a URDF (its extension, in any case).
fn is_urdf(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("urdf"))
}

/// What a failed [`load`] of `path` is said to be about, `URDF path` or `robot file path`: the
/// CLI and the Python package both write the error as `{load_label}: {error}`, so that a bad
/// file gives the same line in both.
///
/// ```
/// assert_eq!(ftarm_kinematics::load_label("arm.URDF".as_ref()), "URDF arm.URDF");
/// assert_eq!(ftarm_kinematics::load_label("arm.json".as_ref()), "robot file arm.json");
/// ```
pub fn load_label(path: &Path) -> String {
    let what = if is_urdf(path) { "URDF" } else { "robot file" };
    format!("{what} {}", path.display())
}

fn read(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|e| KinematicsError::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    })
}

fn parse_err(e: serde_json::Error) -> KinematicsError {
    KinematicsError::Parse {
        reason: e.to_string(),
    }
}

/// Parses a robot file in either form; a URDF path is taken relative to `dir`.
pub fn from_json_in(text: &str, dir: &Path, selection: &ChainSelection) -> Result<Loaded> {
    let value: serde_json::Value = serde_json::from_str(text).map_err(parse_err)?;
    if value.get("urdf").is_none() {
        if let Some((field, _)) = selection.given() {
            return Err(robot_err(
                field,
                "chooses a chain in a URDF tree; this robot file lists its joints (give a URDF, \
                 or a robot file with \"urdf\")",
            ));
        }
        let file: RobotFile = serde_json::from_value(value).map_err(parse_err)?;
        return Ok(Loaded {
            robot: Robot::new(file)?,
            import: None,
        });
    }
    let over: UrdfRobotFile = serde_json::from_value(value).map_err(parse_err)?;
    let selection = ChainSelection {
        base: selection.base.clone().or_else(|| over.base.clone()),
        tip: selection.tip.clone().or_else(|| over.tip.clone()),
    };
    let urdf_path = dir.join(&over.urdf);
    let import = crate::urdf::import_file(&urdf_path, &selection)?;
    let mut file = import.file;
    let names: Vec<String> = file
        .joints
        .iter()
        .map(|j| j.name.clone().unwrap_or_default())
        .collect();
    let index = |field: &str, name: &str| {
        names.iter().position(|n| n == name).ok_or_else(|| {
            robot_err(
                &format!("{field}.{name}"),
                &format!(
                    "no joint of that name on the chain {} → {} (its joints: {})",
                    import.summary.base,
                    import.summary.tip,
                    names.join(", ")
                ),
            )
        })
    };
    for (name, a) in &over.actuators {
        let i = index("actuators", name)?;
        file.joints[i].actuator = Some(*a);
    }
    for (name, l) in &over.limits_deg {
        let i = index("limits_deg", name)?;
        file.joints[i].kind = JointKind::Revolute;
        file.joints[i].limits_deg = *l;
    }
    if let Some(n) = &over.name {
        file.name = n.clone();
    }
    if let Some(g) = over.gravity {
        file.gravity = g;
    }
    if let Some(n) = &over.note {
        file.note = Some(match file.note.take() {
            Some(imported) => format!("{n} {imported}"),
            None => n.clone(),
        });
    }
    Ok(Loaded {
        robot: Robot::new(file)?,
        import: Some(import.summary),
    })
}

/// A joint's kind against its limits: revolute joints need finite limits, continuous ones
/// none, and min ≤ max (robot-file joint `j`, 1-based).
fn check_kind_and_limits(j: usize, jf: &JointFile) -> Result<()> {
    let [lo, hi] = jf.limits_deg;
    match jf.kind {
        JointKind::Prismatic => {
            return Err(field_err(
                j,
                "kind",
                "only revolute (and continuous) joints are supported",
            ));
        }
        JointKind::Continuous if !is_unbounded(&jf.limits_deg) => {
            return Err(field_err(
                j,
                "limits_deg",
                "a continuous joint has no limits: drop limits_deg, or make it revolute",
            ));
        }
        JointKind::Revolute if is_unbounded(&jf.limits_deg) => {
            return Err(field_err(
                j,
                "limits_deg",
                "missing: a revolute joint needs limits (a joint without limits is \
                 kind \"continuous\")",
            ));
        }
        JointKind::Revolute if !lo.is_finite() || !hi.is_finite() => {
            return Err(field_err(j, "limits_deg", "limits must be finite"));
        }
        _ => {}
    }
    if lo > hi {
        return Err(field_err(j, "limits_deg", &format!("min {lo} > max {hi}")));
    }
    Ok(())
}

/// A joint's servo poles, if given, are negative reals (stable).
fn check_servo_poles(j: usize, jf: &JointFile) -> Result<()> {
    if let Some(p) = jf.servo_poles_rad_s
        && let Some(x) = p.iter().find(|x| !(x.is_finite() && **x < 0.0))
    {
        return Err(field_err(
            j,
            "servo_poles_rad_s",
            &format!("{x} is not a negative number (a stable real pole)"),
        ));
    }
    Ok(())
}

/// Servo poles are given for every joint or for none.
fn check_poles_all_or_none(file: &RobotFile) -> Result<()> {
    let with_poles = file
        .joints
        .iter()
        .filter(|jf| jf.servo_poles_rad_s.is_some())
        .count();
    if with_poles != 0 && with_poles != file.joints.len() {
        let j = file
            .joints
            .iter()
            .position(|jf| jf.servo_poles_rad_s.is_none())
            .map_or(1, |i| i + 1);
        return Err(field_err(
            j,
            "servo_poles_rad_s",
            "missing: give every joint's servo pole pair, or none (the design then derives them)",
        ));
    }
    Ok(())
}
