//! What the reduced arm is asked to do: a target pose, which of its orientation components
//! matter, the locked joint, and the priority between position and orientation.
//!
//! The orientation task is defined for a general arm on the components the user selects:
//! the full rotation ([`OrientationComponents::Full`]: approach direction **and** the rotation
//! about it), or the approach direction only ([`OrientationComponents::Approach`]: the tool's z
//! axis, free to turn about itself). For the paper's 5R arm, whose reachable orientations are
//! described by the pitch θ234 and the yaw θ5 (eq. 8: the approach vector `a` lies in the arm's
//! vertical plane at θ1, the yaw turns `s`, `n` about `a`), [`Target::pitch_yaw`] builds the full
//! rotation of eq. 8 with θ1 = atan2(Py, Px) (§4.1's first equation), as the paper does.

use crate::error::{AccommodationError, Result};
use nalgebra::{Isometry3, Rotation3, Unit, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// Which task comes first when both cannot be met (paper-notes #6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Priority {
    /// The exact pose: position and the selected orientation components, both within the
    /// tolerances, or an [`AccommodationError::Unreachable`] error.
    Pose,
    /// Position first; orientation as close as the freedom left allows.
    PositionFirst,
    /// Orientation first; position as close as the freedom left allows (§5.1's implicit choice).
    OrientationFirst,
}

impl Priority {
    /// The command-line spelling: `pose`, `position`, `orientation`.
    pub fn name(self) -> &'static str {
        match self {
            Priority::Pose => "pose",
            Priority::PositionFirst => "position",
            Priority::OrientationFirst => "orientation",
        }
    }
}

/// Which components of the target rotation the orientation task constrains.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum OrientationComponents {
    /// The whole rotation (3 components): approach direction and the rotation about it.
    #[default]
    Full,
    /// The approach direction only (2 components): the tool z axis; rotation about it is free.
    Approach,
}

/// A target for the tool frame E, in the base frame 0.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Target {
    /// Desired tool position `p_0E` [m].
    pub position: Vector3<f64>,
    /// Desired tool orientation `R_0E`.
    pub orientation: UnitQuaternion<f64>,
    /// The orientation components that count.
    pub components: OrientationComponents,
}

impl Target {
    /// A target with the full rotation as orientation task.
    pub fn new(position: Vector3<f64>, orientation: UnitQuaternion<f64>) -> Self {
        Self {
            position,
            orientation,
            components: OrientationComponents::Full,
        }
    }

    /// A full-pose target from an isometry `X_0E`.
    pub fn from_pose(x: &Isometry3<f64>) -> Self {
        Self::new(x.translation.vector, x.rotation)
    }

    /// A target whose orientation task is the approach direction only: the tool z axis along
    /// `approach` (unit, base frame).
    pub fn approach(position: Vector3<f64>, approach: Unit<Vector3<f64>>) -> Self {
        let orientation = UnitQuaternion::rotation_between(&Vector3::z(), &approach)
            .unwrap_or_else(|| {
                UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
            });
        Self {
            position,
            orientation,
            components: OrientationComponents::Approach,
        }
    }

    /// The paper's 5R target (§4.1): position `P` [m], pitch θ234 [rad] and yaw θ5 [rad], the
    /// rotation being eq. 8's `[s n a]` at θ1 = atan2(Py, Px). At Px = Py = 0 the arm plane is
    /// undefined and θ1 = 0 is used.
    pub fn pitch_yaw(position: Vector3<f64>, pitch: f64, yaw: f64) -> Self {
        Self::new(
            position,
            eq8_rotation(arm_plane_azimuth(&position), pitch, yaw),
        )
    }

    /// Checks that every number is finite.
    pub fn validate(&self) -> Result<()> {
        for (i, v) in self.position.iter().enumerate() {
            if !v.is_finite() {
                return Err(AccommodationError::InvalidInput {
                    what: format!("target position component {i}"),
                    value: *v,
                });
            }
        }
        for v in self.orientation.coords.iter() {
            if !v.is_finite() {
                return Err(AccommodationError::InvalidInput {
                    what: "target orientation".into(),
                    value: *v,
                });
            }
        }
        Ok(())
    }

    /// Position error `‖p_d − p‖` [m] of a tool pose.
    pub fn position_error(&self, x: &Isometry3<f64>) -> f64 {
        (self.position - x.translation.vector).norm()
    }

    /// Orientation error [rad] of a tool pose on the selected components: the geodesic angle
    /// of `R_dᵀ R` for [`OrientationComponents::Full`]; the angle between the tool z axis and the
    /// desired approach direction for [`OrientationComponents::Approach`].
    pub fn orientation_error(&self, x: &Isometry3<f64>) -> f64 {
        match self.components {
            OrientationComponents::Full => self.orientation.angle_to(&x.rotation),
            OrientationComponents::Approach => {
                let a = x.rotation * Vector3::z();
                let ad = self.orientation * Vector3::z();
                a.cross(&ad).norm().atan2(a.dot(&ad))
            }
        }
    }

    /// Orientation residual, a rotation vector in the base frame [rad] whose norm is
    /// [`Target::orientation_error`]: `log(R_d Rᵀ)` (Full) or the rotation taking `a` onto `a_d`
    /// (Approach, always ⟂ `a`).
    pub fn orientation_residual(&self, x: &Isometry3<f64>) -> Vector3<f64> {
        match self.components {
            OrientationComponents::Full => (self.orientation * x.rotation.inverse()).scaled_axis(),
            OrientationComponents::Approach => {
                let a = x.rotation * Vector3::z();
                let ad = self.orientation * Vector3::z();
                let c = a.cross(&ad);
                let s = c.norm();
                let angle = s.atan2(a.dot(&ad));
                if s > 1e-300 {
                    c * (angle / s)
                } else if angle > 1.0 {
                    // Opposite directions: any axis ⟂ a will do.
                    let perp = a.cross(&Vector3::x());
                    let perp = if perp.norm() < 1e-6 {
                        a.cross(&Vector3::y())
                    } else {
                        perp
                    };
                    perp.normalize() * angle
                } else {
                    Vector3::zeros()
                }
            }
        }
    }
}

/// A locked joint: which one (0-based) and where [rad].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Lock {
    /// The joint (0-based).
    pub joint: usize,
    /// The angle it is held at [rad].
    pub angle: f64,
}

impl Lock {
    /// Checks the lock against an arm whose joint `j` has the limits `limits(j)`, for `dof`
    /// joints: [`AccommodationError::NoSuchJoint`] for a joint past the last,
    /// [`AccommodationError::LockOutsideLimits`] for an angle that is not finite or outside the
    /// closed range (eq. 7).
    pub fn check(
        &self,
        dof: usize,
        limits: impl Fn(usize) -> ftarm_kinematics::Limits,
    ) -> Result<()> {
        if self.joint >= dof {
            return Err(AccommodationError::NoSuchJoint {
                joint: self.joint,
                dof,
            });
        }
        let lim = limits(self.joint);
        if !self.angle.is_finite() || !lim.contains(self.angle) {
            return Err(AccommodationError::LockOutsideLimits {
                joint: self.joint,
                angle_rad: self.angle,
                min_rad: lim.min,
                max_rad: lim.max,
            });
        }
        Ok(())
    }

    /// [`Lock::check`] against the joints of `chain`.
    pub fn check_in(&self, chain: &ftarm_kinematics::Chain) -> Result<()> {
        self.check(chain.dof(), |j| chain.joints()[j].limits)
    }
}

/// Eq. 8's tool rotation `[s n a]` of the 5R arm from θ1, the pitch θ234 and the yaw θ5 [rad].
pub fn eq8_rotation(theta1: f64, pitch: f64, yaw: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
        ftarm_kinematics::Sirts5r::rotation(theta1, pitch, yaw),
    ))
}

/// The azimuth θ1 = atan2(p_y, p_x) [rad] of the vertical arm plane through a tool position `p`
/// of the 5R arm (§4.1: joint 1 turns that plane, joints 2–4 move in it); 0 on the base axis,
/// where every plane contains the tool.
pub fn arm_plane_azimuth(p: &Vector3<f64>) -> f64 {
    if p.x == 0.0 && p.y == 0.0 {
        0.0
    } else {
        p.y.atan2(p.x)
    }
}

/// Pitch θ234 and yaw θ5 [rad] of a tool pose of the 5R arm, relative to the vertical arm plane
/// through its position ([`arm_plane_azimuth`], [`pitch_yaw_of`]): the inverse of
/// [`Target::pitch_yaw`] for poses of that form.
pub fn pitch_yaw_of_pose(pose: &Isometry3<f64>) -> (f64, f64) {
    let p = pose.translation.vector;
    pitch_yaw_of(&pose.rotation, arm_plane_azimuth(&p))
}

/// Pitch θ234 and yaw θ5 [rad] of a tool rotation of the 5R arm, relative to the vertical arm
/// plane at azimuth `theta1` [rad] (the inverse of [`eq8_rotation`] for rotations of that form):
/// from eq. 8, `a = sinθ234·h − cosθ234·z` with `h = (cosθ1, sinθ1, 0)`, and
/// `s = cosθ5·e + sinθ5·f` with `e = (c1 c234, s1 c234, s234)`, `f = (s1, −c1, 0)`.
pub fn pitch_yaw_of(rotation: &UnitQuaternion<f64>, theta1: f64) -> (f64, f64) {
    let (s1, c1) = theta1.sin_cos();
    let a = rotation * Vector3::z();
    let s = rotation * Vector3::x();
    let h = Vector3::new(c1, s1, 0.0);
    let pitch = a.dot(&h).atan2(-a.z);
    let (s234, c234) = pitch.sin_cos();
    let e = Vector3::new(c1 * c234, s1 * c234, s234);
    let f = Vector3::new(s1, -c1, 0.0);
    (pitch, s.dot(&f).atan2(s.dot(&e)))
}
