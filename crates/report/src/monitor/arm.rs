//! The arm the monitor runs on: the rigid-body model, its joint side (friction, armature,
//! drive gains) and, where the URDF gives them, the joints' torque limits.

use crate::error::{Context, Result, bail};
use ftarm_dynamics::{Model, TorqueModel};
use ftarm_fdi::{InputLevel, MomentumObserver, MomentumOptions};
use ftarm_kinematics::Robot;
use ftarm_log::InputKind;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The arm: model, joint side, torque limits.
#[derive(Debug, Clone)]
pub struct MonitoredArm {
    /// The rigid-body model.
    pub model: Arc<Model>,
    /// Friction, armature and drive gains.
    pub torque: TorqueModel,
    /// What `torque` came from (a file, the actuators, or none: the rigid body alone).
    pub torque_source: String,
    /// `<limit effort>` of each joint [N·m] from the URDF behind the robot, where given.
    pub torque_limits: Vec<Option<f64>>,
}

impl MonitoredArm {
    /// The arm of `robot` (loaded from `robot_path`), with the joint side read from
    /// `torque_model` (a torque-model JSON or a URDF's `<dynamics>`), else the actuators'
    /// (an actuated robot file), else none.
    pub fn new(robot: &Robot, robot_path: &Path, torque_model: Option<&Path>) -> Result<Self> {
        let model = Arc::new(Model::new(robot)?);
        let (torque, torque_source) = match torque_model {
            Some(p) => (
                TorqueModel::from_file(&model, p)
                    .with_context(|| format!("torque model {}", p.display()))?,
                p.display().to_string(),
            ),
            None if model.is_actuated() => (
                TorqueModel::from_actuators(&model)?,
                "the robot file's actuators".to_string(),
            ),
            None => (
                TorqueModel::rigid(model.dof()),
                "none: the rigid body alone (no friction, no armature)".to_string(),
            ),
        };
        let torque_limits = torque_limits(robot_path, model.joint_names())?;
        Ok(Self {
            model,
            torque,
            torque_source,
            torque_limits,
        })
    }

    /// The model's joint names, base to tip.
    pub fn joints(&self) -> &[String] {
        self.model.joint_names()
    }

    /// A momentum observer of this arm fed `level` inputs.
    pub fn observer(&self, level: InputLevel, opts: &MomentumOptions) -> Result<MomentumObserver> {
        Ok(MomentumObserver::new(
            self.model.clone(),
            self.torque.clone(),
            level,
            opts,
        )?)
    }
}

/// The monitor's level for a log's input kind.
pub fn level_of(kind: Option<InputKind>, file: &Path) -> Result<InputLevel> {
    Ok(match kind {
        Some(InputKind::Torque) => InputLevel::Torque,
        Some(InputKind::Current) => InputLevel::Current,
        Some(InputKind::Voltage) => InputLevel::Voltage,
        None => bail!(
            "{}: the log has no input (torque, current or voltage): give --input (and for a \
             bag, the JointState effort's kind)",
            file.display()
        ),
    })
}

/// The URDF behind `robot_path`: itself (`.urdf`) or a robot file's `"urdf"` (relative to it).
fn urdf_behind(robot_path: &Path) -> Option<PathBuf> {
    if robot_path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("urdf"))
    {
        return Some(robot_path.to_path_buf());
    }
    let text = std::fs::read_to_string(robot_path).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    let rel = v.get("urdf")?.as_str()?;
    Some(robot_path.parent().unwrap_or(Path::new("")).join(rel))
}

/// Each model joint's `<limit effort>` [N·m] (> 0) in the URDF behind the robot, if any.
fn torque_limits(robot_path: &Path, joints: &[String]) -> Result<Vec<Option<f64>>> {
    let Some(urdf) = urdf_behind(robot_path) else {
        return Ok(vec![None; joints.len()]);
    };
    let parsed = urdf_rs::read_file(&urdf)
        .map_err(|e| crate::error::ReportError::Invalid(e.to_string()))
        .with_context(|| format!("URDF {} (torque limits)", urdf.display()))?;
    Ok(joints
        .iter()
        .map(|name| {
            parsed
                .joints
                .iter()
                .find(|j| &j.name == name)
                .map(|j| j.limit.effort)
                .filter(|e| e.is_finite() && *e > 0.0)
        })
        .collect())
}
