//! What a campaign run injects and what the detector concluded: the lines of `runs.jsonl`.
//!
//! Joints are 0-based in Rust and numbered from 1 in the files.

use serde::{Deserialize, Serialize};
use std::fmt;

/// The fault kinds a campaign injects (the dynamics crate models more; these are the ones the
/// detector is scored on).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum FaultKind {
    /// The amplifier output is stuck at a voltage (§3.3's saturated op-amp); magnitude [V].
    ActuatorStuck,
    /// The amplifier gain K is reduced by a fraction; magnitude ∈ [0, 1] (1 = no torque).
    ActuatorGainLoss,
    /// The encoder reads an offset f_m (§3.3's sensor fault); magnitude [rad].
    EncoderOffset,
}

impl FaultKind {
    /// Where this kind of fault sits: the actuator chain or the position sensor.
    pub fn component(self) -> Component {
        match self {
            FaultKind::ActuatorStuck | FaultKind::ActuatorGainLoss => Component::Actuator,
            FaultKind::EncoderOffset => Component::Sensor,
        }
    }
    /// The name used in files.
    pub fn name(self) -> &'static str {
        match self {
            FaultKind::ActuatorStuck => "actuator_stuck",
            FaultKind::ActuatorGainLoss => "actuator_gain_loss",
            FaultKind::EncoderOffset => "encoder_offset",
        }
    }
}

impl fmt::Display for FaultKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Actuator chain (amplifier, motor, gear: a torque fault) or position sensor (encoder: a
/// measurement fault).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Component {
    /// Dynamic fault f_d of §3.3.
    Actuator,
    /// Measurement fault f_m of §3.3.
    Sensor,
}

/// A located fault: which component of which joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct FaultLocation {
    /// Actuator or sensor.
    pub component: Component,
    /// Joint index, 0-based (numbered from 1 in files).
    #[serde(with = "crate::one_based::joint")]
    pub joint: usize,
}

impl FaultLocation {
    /// An actuator fault on joint `joint` (0-based).
    pub fn actuator(joint: usize) -> Self {
        Self {
            component: Component::Actuator,
            joint,
        }
    }
    /// A sensor fault on joint `joint` (0-based).
    pub fn sensor(joint: usize) -> Self {
        Self {
            component: Component::Sensor,
            joint,
        }
    }
}

impl fmt::Display for FaultLocation {
    /// `actuator 3`, `sensor 1` (joints from 1).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let c = match self.component {
            Component::Actuator => "actuator",
            Component::Sensor => "sensor",
        };
        write!(f, "{c} {}", self.joint + 1)
    }
}

/// One injected fault: the ground truth of a run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct InjectedFault {
    /// Kind.
    pub kind: FaultKind,
    /// Joint index, 0-based (numbered from 1 in files).
    #[serde(with = "crate::one_based::joint")]
    pub joint: usize,
    /// Onset time [s].
    pub onset_s: f64,
    /// Signed magnitude: stuck voltage [V], gain fraction lost [1], encoder offset [rad].
    pub magnitude: f64,
}

impl InjectedFault {
    /// Where the fault is.
    pub fn location(&self) -> FaultLocation {
        FaultLocation {
            component: self.kind.component(),
            joint: self.joint,
        }
    }
}

/// The outcome of one run: one line of `runs.jsonl`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// Run id (0-based position in the campaign).
    pub id: usize,
    /// The injected fault, or `None` for a fault-free run.
    pub fault: Option<InjectedFault>,
    /// Simulated duration [s].
    pub duration_s: f64,
    /// Alarm events before the fault onset (the whole run when fault-free).
    pub false_alarms: usize,
    /// Time of the first false alarm [s].
    pub first_false_alarm_s: Option<f64>,
    /// First time at or after the onset with an alarm up [s].
    pub detection_s: Option<f64>,
    /// `detection_s − onset_s` [s].
    pub delay_s: Option<f64>,
    /// The isolation stage's verdict for the alarm that counts: the detection for a faulty
    /// run, the first false alarm for a fault-free one.
    pub diagnosis: Option<FaultLocation>,
    /// Time the diagnosis was made [s].
    pub diagnosis_s: Option<f64>,
    /// The size of the fault's effect: the largest true actuator fault torque on the faulty
    /// joint within the deadline after the onset [N·m], or the encoder offset [rad].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fault_effect: Option<f64>,
    /// Whether that effect exceeds the monitor's threshold for the fault's channel (torque or
    /// innovation of its joint): a fault below it has no visible effect for this detector
    /// (e.g. a gain loss on a joint that carries no load at rest).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub effective: Option<bool>,
    /// The run's true arm as drawn from the campaign's `uncertainty` block (absent without
    /// one): the error of the monitor's model that this run's result is traced to.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model_draw: Option<crate::uncertainty::ModelDraw>,
    /// Why the run could not be completed, when it could not (the other fields are then empty).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

impl RunRecord {
    /// A record for a run that failed with `error`.
    pub fn failed(id: usize, fault: Option<InjectedFault>, error: impl Into<String>) -> Self {
        Self {
            id,
            fault,
            duration_s: 0.0,
            false_alarms: 0,
            first_false_alarm_s: None,
            detection_s: None,
            delay_s: None,
            diagnosis: None,
            diagnosis_s: None,
            fault_effect: None,
            effective: None,
            model_draw: None,
            error: Some(error.into()),
        }
    }
    /// Fault-free time at risk of false alarms in this run [s]: the whole run when fault-free,
    /// the time before the onset otherwise.
    pub fn fault_free_s(&self) -> f64 {
        match self.fault {
            None => self.duration_s,
            Some(f) => f.onset_s.min(self.duration_s),
        }
    }
}
