//! The torque-level arm: what a monitor needs beside the rigid body when its input is a joint
//! torque or a motor current, with no motor figures — joint-side friction and an armature.
//!
//! M(θ)·θ̈ + C(θ, θ̇)·θ̇ + g(θ) + τ_f(θ̇) = τ, M = H + diag(a), per joint j:
//!
//! τ_f,j(θ̇) = F_v·θ̇ + F_c·sgn_ε(θ̇) + τ_0 + φ1/(1 + e^(−φ2(θ̇ + φ3))) − φ1/(1 + e^(−φ2·φ3))
//!
//! - viscous F_v [N·m·s/rad], Coulomb F_c [N·m] with sgn_ε = tanh(θ̇/ε) when a smoothing velocity
//!   ε > 0 is given and the sign (0 at rest) otherwise, and a constant offset τ_0 [N·m] (an
//!   unmodelled bias such as a torque-sensor offset or a spring);
//! - the sigmoid that Gaz, Cognetti, Oliva, Robuffo Giordano & De Luca identified for the
//!   Franka Panda ("Dynamic identification of the Franka Emika Panda robot with retrieval of
//!   feasible parameters using penalty-based optimization", IEEE RA-L 4(4), 2019, eq. 11),
//!   written so that it is 0 at rest (the second term);
//! - the armature a_j [kg·m²]: the reflected rotor inertia, constant, on M's diagonal.
//!
//! Sources, each checked to give every joint of the model once:
//! - [`TorqueModel::from_actuators`]: the joint side of the paper's eq. 1 (a = Ia·N²,
//!   F_v = N²·Fv, F_c = N·Fs, drive gain N·Kc), for the voltage-level robot files;
//! - [`TorqueModel::from_urdf_str`]: URDF's `<dynamics damping friction>` (damping → F_v,
//!   friction → F_c; URDF has no armature, so a = 0);
//! - [`TorqueModel::from_json_str`] / [`TorqueModel::from_file`]: a torque-model file, by joint
//!   name (below), which is also where a current input's drive gain k [N·m/A] lives (τ = k·i).
//!
//! ```json
//! {"note": "provenance",
//!  "joints": {"panda_joint1": {"armature": 0.0, "viscous": 0.0, "coulomb": 0.0,
//!                              "coulomb_velocity": 0.0, "offset": 0.0,
//!                              "sigmoid": [0.54615, 5.1181, 0.039533], "drive_gain": 1.0}}}
//! ```

use crate::error::{DynamicsError, Result};
use crate::model::Model;
use nalgebra::DVector;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// One joint's friction law (module docs). Every field defaults to 0 / absent.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct JointFriction {
    /// Viscous coefficient F_v [N·m·s/rad], ≥ 0.
    pub viscous: f64,
    /// Coulomb level F_c [N·m], ≥ 0.
    pub coulomb: f64,
    /// Smoothing velocity ε of the Coulomb sign [rad/s], ≥ 0 (0: the sign itself).
    pub coulomb_velocity: f64,
    /// Constant offset τ_0 [N·m].
    pub offset: f64,
    /// Gaz et al.'s sigmoid (φ1 [N·m], φ2 [s/rad] > 0, φ3 [rad/s]), if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sigmoid: Option<[f64; 3]>,
}

impl JointFriction {
    /// The friction torque τ_f(θ̇) [N·m] that the joint's drive must overcome (module docs).
    pub fn torque(&self, qd: f64) -> f64 {
        self.torque_with_rest(qd, self.sigmoid_at_rest())
    }

    /// The sigmoid's value at rest, φ1/(1 + e^(−φ2·φ3)) (0 without a sigmoid): the constant
    /// that [`JointFriction::torque`] subtracts.
    pub fn sigmoid_at_rest(&self) -> f64 {
        self.sigmoid
            .map_or(0.0, |[p1, p2, p3]| p1 / (1.0 + (-p2 * p3).exp()))
    }

    /// τ_f(θ̇) with the sigmoid's rest value given (precomputed by [`TorqueModel`]).
    fn torque_with_rest(&self, qd: f64, rest: f64) -> f64 {
        let sign = if self.coulomb_velocity > 0.0 {
            (qd / self.coulomb_velocity).tanh()
        } else if qd > 0.0 {
            1.0
        } else if qd < 0.0 {
            -1.0
        } else {
            0.0
        };
        let mut t = self.viscous * qd + self.coulomb * sign + self.offset;
        if let Some([p1, p2, p3]) = self.sigmoid {
            t += p1 / (1.0 + (-p2 * (qd + p3)).exp()) - rest;
        }
        t
    }

    fn check(&self, joint: &str) -> std::result::Result<(), (String, String)> {
        let bad = |f: &str, why: String| Err((format!("joints.{joint}.{f}"), why));
        for (f, v) in [
            ("viscous", self.viscous),
            ("coulomb", self.coulomb),
            ("coulomb_velocity", self.coulomb_velocity),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(f, format!("{v} must be finite and >= 0"));
            }
        }
        if !self.offset.is_finite() {
            return bad("offset", format!("{} is not finite", self.offset));
        }
        if let Some(s) = self.sigmoid
            && (!s.iter().all(|x| x.is_finite()) || s[1] <= 0.0)
        {
            return bad(
                "sigmoid",
                format!("{s:?}: φ1, φ2, φ3 must be finite and φ2 > 0"),
            );
        }
        Ok(())
    }
}

/// One joint of a torque-model file.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct JointTorqueFile {
    /// Armature a [kg·m²], ≥ 0.
    pub armature: f64,
    /// Drive gain k of a current input, τ = k·i [N·m/A], > 0, if given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub drive_gain: Option<f64>,
    /// The friction law.
    #[serde(flatten)]
    pub friction: JointFriction,
}

/// A torque-model file: friction, armature and drive gain by joint name (module docs).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TorqueModelFile {
    /// Free text: provenance of the figures, frame convention.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
    /// Every joint of the model, by name.
    pub joints: BTreeMap<String, JointTorqueFile>,
}

/// Joint-side friction, armature and drive gains of an arm (module docs), in the model's
/// joint order.
#[derive(Debug, Clone, PartialEq)]
pub struct TorqueModel {
    friction: Vec<JointFriction>,
    /// Each joint's [`JointFriction::sigmoid_at_rest`], kept in step with `friction`.
    rest: Vec<f64>,
    armature: DVector<f64>,
    drive_gain: Vec<Option<f64>>,
}

fn err(file: &str, field: impl Into<String>, reason: impl Into<String>) -> DynamicsError {
    DynamicsError::TorqueModel {
        file: file.to_owned(),
        field: field.into(),
        reason: reason.into(),
    }
}

impl TorqueModel {
    /// The rigid body alone: no friction, no armature, no drive gain, n joints.
    pub fn rigid(n: usize) -> Self {
        Self {
            friction: vec![JointFriction::default(); n],
            rest: vec![0.0; n],
            armature: DVector::zeros(n),
            drive_gain: vec![None; n],
        }
    }

    /// The joint side of the actuators of eq. 1: a = Ia·N², F_v = N²·Fv, F_c = N·Fs (sign, no
    /// smoothing), drive gain N·Kc [N·m/A]. Errors: [`DynamicsError::MissingActuator`].
    pub fn from_actuators(model: &Model) -> Result<Self> {
        model.check_actuated()?;
        let n = model.dof();
        let mut m = Self::rigid(n);
        for j in 0..n {
            let a = model
                .actuator(j)
                .expect("checked: every joint has an actuator");
            m.friction[j].viscous = model.viscous_joint()[j];
            m.friction[j].coulomb = model.coulomb_joint()[j];
            m.armature[j] = model.reflected_inertia()[j];
            m.drive_gain[j] = Some(a.gear_ratio * a.torque_constant);
        }
        Ok(m)
    }

    /// Friction from the `<dynamics damping friction>` of the URDF's joints, matched to the
    /// model's joints by name (a joint without `<dynamics>` has none); no armature, no gain.
    /// `file` names the source in errors. Errors: [`DynamicsError::TorqueModel`] when the text
    /// is not URDF, a model joint is not in it, or a value is negative or not finite.
    pub fn from_urdf_str(model: &Model, file: &str, text: &str) -> Result<Self> {
        let urdf = urdf_rs::read_from_string(text).map_err(|e| err(file, "urdf", e.to_string()))?;
        let mut m = Self::rigid(model.dof());
        for (j, name) in model.joint_names().iter().enumerate() {
            let joint = urdf
                .joints
                .iter()
                .find(|u| &u.name == name)
                .ok_or_else(|| err(file, format!("joint {name}"), "not in the URDF"))?;
            if let Some(d) = &joint.dynamics {
                m.friction[j].viscous = d.damping;
                m.friction[j].coulomb = d.friction;
            }
        }
        m.check_named(file, model.joint_names())?;
        Ok(m)
    }

    /// A torque-model file's text (module docs). `file` names the source in errors. Every
    /// model joint must be listed, and no other. Errors: [`DynamicsError::TorqueModel`] naming
    /// the field.
    pub fn from_json_str(model: &Model, file: &str, text: &str) -> Result<Self> {
        let parsed: TorqueModelFile =
            serde_json::from_str(text).map_err(|e| err(file, "json", e.to_string()))?;
        Self::from_parsed(model, file, &parsed)
    }

    /// Reads a torque-model file (`.json`) or a URDF (`.urdf`) from disk.
    pub fn from_file(model: &Model, path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| err(&name, "file", e.to_string()))?;
        if path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("urdf"))
        {
            Self::from_urdf_str(model, &name, &text)
        } else {
            Self::from_json_str(model, &name, &text)
        }
    }

    /// From a parsed torque-model file (see [`TorqueModel::from_json_str`]).
    pub fn from_parsed(model: &Model, file: &str, parsed: &TorqueModelFile) -> Result<Self> {
        let names = model.joint_names();
        if let Some(extra) = parsed.joints.keys().find(|k| !names.contains(k)) {
            return Err(err(
                file,
                format!("joints.{extra}"),
                format!("the model has no such joint (it has {})", names.join(", ")),
            ));
        }
        let mut m = Self::rigid(model.dof());
        for (j, name) in names.iter().enumerate() {
            let e = parsed
                .joints
                .get(name)
                .ok_or_else(|| err(file, format!("joints.{name}"), "missing"))?;
            m.friction[j] = e.friction;
            m.rest[j] = e.friction.sigmoid_at_rest();
            m.armature[j] = e.armature;
            m.drive_gain[j] = e.drive_gain;
        }
        m.check_named(file, names)?;
        Ok(m)
    }

    fn check(&self, file: &str) -> Result<()> {
        let names: Vec<String> = (1..=self.dof()).map(|j| format!("joint{j}")).collect();
        self.check_named(file, &names)
    }

    fn check_named(&self, file: &str, names: &[String]) -> Result<()> {
        for (j, name) in names.iter().enumerate() {
            self.friction[j]
                .check(name)
                .map_err(|(f, r)| err(file, f, r))?;
            let a = self.armature[j];
            if !(a.is_finite() && a >= 0.0) {
                return Err(err(
                    file,
                    format!("joints.{name}.armature"),
                    format!("{a} must be finite and >= 0"),
                ));
            }
            if let Some(k) = self.drive_gain[j]
                && !(k.is_finite() && k > 0.0)
            {
                return Err(err(
                    file,
                    format!("joints.{name}.drive_gain"),
                    format!("{k} must be finite and > 0"),
                ));
            }
        }
        Ok(())
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.friction.len()
    }
    /// The friction law of each joint.
    pub fn friction(&self) -> &[JointFriction] {
        &self.friction
    }
    /// The armature of each joint [kg·m²].
    pub fn armature(&self) -> &DVector<f64> {
        &self.armature
    }
    /// The drive gain k of joint `j` (0-based) [N·m/A], τ = k·i, if known.
    #[track_caller]
    pub fn drive_gain(&self, j: usize) -> Option<f64> {
        self.drive_gain[j]
    }
    /// The same model with the given drive gains [N·m/A] (each finite and > 0).
    pub fn with_drive_gains(mut self, gains: &[f64]) -> Result<Self> {
        if gains.len() != self.dof() {
            return Err(DynamicsError::DofMismatch {
                what: "drive gains".into(),
                expected: self.dof(),
                got: gains.len(),
            });
        }
        self.drive_gain = gains.iter().map(|&k| Some(k)).collect();
        self.check("drive gains")?;
        Ok(self)
    }
    /// The same model with joint `j`'s friction law replaced.
    #[track_caller]
    pub fn with_friction(mut self, j: usize, friction: JointFriction) -> Self {
        self.friction[j] = friction;
        self.rest[j] = friction.sigmoid_at_rest();
        self
    }
    /// The same model with the given armature [kg·m²].
    #[track_caller]
    pub fn with_armature(mut self, armature: &[f64]) -> Self {
        self.armature.copy_from_slice(armature);
        self
    }
    /// The friction torques τ_f(θ̇) into `out` [N·m]. Panics on wrong lengths.
    #[track_caller]
    pub fn friction_torque(&self, qd: &[f64], out: &mut [f64]) {
        assert!(
            qd.len() == self.dof() && out.len() == self.dof(),
            "friction_torque: wrong vector length"
        );
        for (((o, f), &r), &v) in out.iter_mut().zip(&self.friction).zip(&self.rest).zip(qd) {
            *o = f.torque_with_rest(v, r);
        }
    }
}
