//! Faults as values (§3.3 of the paper and Table 1's failure modes): what goes wrong, on which
//! joint, from when (onset) and optionally until when (end). Faults compose: a [`FaultSet`]
//! holds any number, and [`FaultSet::effects_at`] resolves those active at a time into per-joint
//! [`FaultEffects`] that the dynamics read.
//!
//! | kind | paper | effect |
//! |---|---|---|
//! | [`FaultKind::AdditiveTorque`] | eq. 4, f_d as a joint torque | M·θ̈ = … + f_d |
//! | [`FaultKind::AdditiveAcceleration`] | eq. 4 literally, K_d·f_d | θ̈ += K_d·f_d |
//! | [`FaultKind::EncoderOffset`], [`FaultKind::EncoderDrift`] | eq. 4's y = C·x + K_m·f_m | measurements only |
//! | [`FaultKind::CoulombScale`], [`FaultKind::ViscousScale`] | §3.2 (Coulomb × 100 on joint 2) | friction level × factor |
//! | [`FaultKind::AmplifierStuck`] | §3.3 (+5 V on joint 3) | the amplifier output ignores the command |
//! | [`FaultKind::AmplifierGain`] | Table 1, motor deterioration | K × factor |
//! | [`FaultKind::TorqueLoss`] | Table 1, motor loss of function | no motor torque |
//! | [`FaultKind::Locked`] | Table 1, brake inappropriate function; §5 | θ̇_j = 0 held, reaction reported |
//! | [`FaultKind::BrakeWeak`] | Table 1, brake deterioration | a lock holds only up to a torque |
//!
//! Joints are 0-based here and 1-based in files and messages (serde converts).

use crate::error::{DynamicsError, Result};
use serde::{Deserialize, Serialize};
use std::fmt;

mod one_based {
    use serde::{Deserialize, Deserializer, Serializer, de::Error};
    #[allow(clippy::trivially_copy_pass_by_ref)]
    pub fn serialize<S: Serializer>(j: &usize, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_u64(*j as u64 + 1)
    }
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<usize, D::Error> {
        let j = u64::deserialize(d)?;
        if j == 0 {
            return Err(D::Error::custom("joints are numbered from 1"));
        }
        Ok((j - 1) as usize)
    }
}

/// What goes wrong. `joint` is 0-based in Rust, 1-based in JSON.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
#[non_exhaustive]
pub enum FaultKind {
    /// An additive joint torque f_d [N·m] (a dynamic fault of eq. 4 expressed as a torque).
    AdditiveTorque {
        /// Joint.
        #[serde(with = "one_based")]
        joint: usize,
        /// f_d [N·m].
        torque: f64,
    },
    /// An additive acceleration K_d·f_d [rad/s²], eq. 4 literally.
    AdditiveAcceleration {
        /// Joint.
        #[serde(with = "one_based")]
        joint: usize,
        /// K_d·f_d [rad/s²].
        acceleration: f64,
    },
    /// Encoder offset f_m [rad]: the measurement reads θ + offset (sensor side only).
    EncoderOffset {
        /// Joint.
        #[serde(with = "one_based")]
        joint: usize,
        /// Offset [rad].
        offset: f64,
    },
    /// Encoder drift: the measurement reads θ + rate·(t − onset) (sensor side only).
    EncoderDrift {
        /// Joint.
        #[serde(with = "one_based")]
        joint: usize,
        /// Drift rate [rad/s].
        rate: f64,
    },
    /// Coulomb friction level N·Fs multiplied by `factor` (§3.2: × 100 on joint 2).
    CoulombScale {
        /// Joint.
        #[serde(with = "one_based")]
        joint: usize,
        /// Factor (≥ 0).
        factor: f64,
    },
    /// Viscous friction N²·Fv multiplied by `factor`.
    ViscousScale {
        /// Joint.
        #[serde(with = "one_based")]
        joint: usize,
        /// Factor (≥ 0).
        factor: f64,
    },
    /// Amplifier output stuck at `voltage` whatever the command (§3.3: +5 V on joint 3). The
    /// amplifier cannot exceed its rails: the voltage is clamped to ±voltage_limit.
    AmplifierStuck {
        /// Joint.
        #[serde(with = "one_based")]
        joint: usize,
        /// The stuck output [V].
        voltage: f64,
    },
    /// Amplifier gain K multiplied by `factor` (gain loss for factor < 1).
    AmplifierGain {
        /// Joint.
        #[serde(with = "one_based")]
        joint: usize,
        /// Factor (≥ 0).
        factor: f64,
    },
    /// The motor delivers no torque (power supply off, shaft break).
    TorqueLoss {
        /// Joint.
        #[serde(with = "one_based")]
        joint: usize,
    },
    /// The joint is locked (brake engaged or seized): θ̇_j = 0 is held, up to the lock's
    /// capacity ([`crate::DynamicsOptions::lock_capacity`], lowered by [`FaultKind::BrakeWeak`]).
    /// A rigid lock (infinite capacity) stops a moving joint at once, by the plastic impact that
    /// conserves the other joints' generalised momentum.
    Locked {
        /// Joint.
        #[serde(with = "one_based")]
        joint: usize,
    },
    /// The brake of the joint fails to hold: when locked it holds at most `capacity` [N·m]
    /// (joint side) and slides beyond.
    BrakeWeak {
        /// Joint.
        #[serde(with = "one_based")]
        joint: usize,
        /// Holding torque [N·m] (≥ 0).
        capacity: f64,
    },
}

impl FaultKind {
    /// The joint the fault affects (0-based).
    pub fn joint(&self) -> usize {
        match *self {
            FaultKind::AdditiveTorque { joint, .. }
            | FaultKind::AdditiveAcceleration { joint, .. }
            | FaultKind::EncoderOffset { joint, .. }
            | FaultKind::EncoderDrift { joint, .. }
            | FaultKind::CoulombScale { joint, .. }
            | FaultKind::ViscousScale { joint, .. }
            | FaultKind::AmplifierStuck { joint, .. }
            | FaultKind::AmplifierGain { joint, .. }
            | FaultKind::TorqueLoss { joint }
            | FaultKind::Locked { joint }
            | FaultKind::BrakeWeak { joint, .. } => joint,
        }
    }

    /// Whether the fault acts on the measurements only (f_m of eq. 4).
    pub fn is_sensor(&self) -> bool {
        matches!(
            self,
            FaultKind::EncoderOffset { .. } | FaultKind::EncoderDrift { .. }
        )
    }

    fn value(&self) -> Option<(&'static str, f64)> {
        match *self {
            FaultKind::AdditiveTorque { torque, .. } => Some(("torque", torque)),
            FaultKind::AdditiveAcceleration { acceleration, .. } => {
                Some(("acceleration", acceleration))
            }
            FaultKind::EncoderOffset { offset, .. } => Some(("offset", offset)),
            FaultKind::EncoderDrift { rate, .. } => Some(("rate", rate)),
            FaultKind::CoulombScale { factor, .. }
            | FaultKind::ViscousScale { factor, .. }
            | FaultKind::AmplifierGain { factor, .. } => Some(("factor", factor)),
            FaultKind::AmplifierStuck { voltage, .. } => Some(("voltage", voltage)),
            FaultKind::BrakeWeak { capacity, .. } => Some(("capacity", capacity)),
            FaultKind::TorqueLoss { .. } | FaultKind::Locked { .. } => None,
        }
    }
}

impl fmt::Display for FaultKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let j = self.joint() + 1;
        match *self {
            FaultKind::AdditiveTorque { torque, .. } => {
                write!(f, "joint {j}: additive torque {torque} N·m")
            }
            FaultKind::AdditiveAcceleration { acceleration, .. } => {
                write!(f, "joint {j}: additive acceleration {acceleration} rad/s²")
            }
            FaultKind::EncoderOffset { offset, .. } => {
                write!(f, "joint {j}: encoder offset {offset} rad")
            }
            FaultKind::EncoderDrift { rate, .. } => {
                write!(f, "joint {j}: encoder drift {rate} rad/s")
            }
            FaultKind::CoulombScale { factor, .. } => {
                write!(f, "joint {j}: Coulomb friction ×{factor}")
            }
            FaultKind::ViscousScale { factor, .. } => {
                write!(f, "joint {j}: viscous friction ×{factor}")
            }
            FaultKind::AmplifierStuck { voltage, .. } => {
                write!(f, "joint {j}: amplifier stuck at {voltage} V")
            }
            FaultKind::AmplifierGain { factor, .. } => {
                write!(f, "joint {j}: amplifier gain ×{factor}")
            }
            FaultKind::TorqueLoss { .. } => write!(f, "joint {j}: loss of torque"),
            FaultKind::Locked { .. } => write!(f, "joint {j}: locked"),
            FaultKind::BrakeWeak { capacity, .. } => {
                write!(f, "joint {j}: brake holds only {capacity} N·m")
            }
        }
    }
}

/// A fault with its activity window: active for onset ≤ t < end.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Fault {
    /// What goes wrong.
    #[serde(flatten)]
    pub kind: FaultKind,
    /// Onset time [s].
    pub onset: f64,
    /// End time [s] (`None`: permanent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub end: Option<f64>,
}

impl Fault {
    /// A permanent fault from `onset` [s].
    pub fn new(kind: FaultKind, onset: f64) -> Self {
        Self {
            kind,
            onset,
            end: None,
        }
    }
    /// The same fault, ending at `end` [s].
    pub fn until(mut self, end: f64) -> Self {
        self.end = Some(end);
        self
    }
    /// Whether the fault is active at `t` [s] (onset ≤ t < end).
    pub fn is_active(&self, t: f64) -> bool {
        t >= self.onset && self.end.is_none_or(|e| t < e)
    }
    /// Checks the fault against an arm of `n` joints.
    pub fn validate(&self, n: usize) -> Result<()> {
        let bad = |reason: String| Err(DynamicsError::InvalidFault { reason });
        let j = self.kind.joint();
        if j >= n {
            return bad(format!("{}: the arm has {n} joints", self.kind));
        }
        if !self.onset.is_finite() {
            return bad(format!("{}: onset {} is not finite", self.kind, self.onset));
        }
        if let Some(e) = self.end
            && (e.is_nan() || e <= self.onset)
        {
            return bad(format!(
                "{}: end {e} is not after onset {}",
                self.kind, self.onset
            ));
        }
        if let Some((name, v)) = self.kind.value() {
            if !v.is_finite() {
                return bad(format!("{}: {name} is not finite", self.kind));
            }
            if matches!(name, "factor" | "capacity") && v < 0.0 {
                return bad(format!("{}: {name} must be non-negative", self.kind));
            }
        }
        Ok(())
    }
}

impl fmt::Display for Fault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} from t = {} s", self.kind, self.onset)?;
        if let Some(e) = self.end {
            write!(f, " to {e} s")?;
        }
        Ok(())
    }
}

/// Any number of faults, composed: factors multiply, additive terms add, offsets add; for
/// several stuck amplifiers on one joint the last listed wins.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct FaultSet {
    faults: Vec<Fault>,
}

impl FaultSet {
    /// No faults.
    pub fn new() -> Self {
        Self::default()
    }
    /// A set from a list of faults.
    pub fn from_faults(faults: Vec<Fault>) -> Self {
        Self { faults }
    }
    /// Adds a fault.
    pub fn push(&mut self, fault: Fault) {
        self.faults.push(fault);
    }
    /// The set with one more fault.
    pub fn with(mut self, fault: Fault) -> Self {
        self.push(fault);
        self
    }
    /// The faults.
    pub fn faults(&self) -> &[Fault] {
        &self.faults
    }
    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.faults.is_empty()
    }
    /// Checks every fault against an arm of `n` joints.
    pub fn validate(&self, n: usize) -> Result<()> {
        self.faults.iter().try_for_each(|f| f.validate(n))
    }
    /// The faults active at `t` [s].
    pub fn active_at(&self, t: f64) -> impl Iterator<Item = &Fault> {
        self.faults.iter().filter(move |f| f.is_active(t))
    }
    /// The earliest onset or end strictly after `t` [s], where the effects change.
    pub fn next_change_after(&self, t: f64) -> Option<f64> {
        self.faults
            .iter()
            .flat_map(|f| [Some(f.onset), f.end])
            .flatten()
            .filter(|&s| s > t)
            .min_by(f64::total_cmp)
    }
    /// Resolves the faults active at `t` [s] into `effects` (allocates nothing).
    pub fn effects_at(&self, t: f64, effects: &mut FaultEffects) {
        effects.reset();
        for f in self.active_at(t) {
            effects.apply(f, t);
        }
    }
}

/// The per-joint effect of the faults active at one time, as the dynamics read it.
#[derive(Debug, Clone, PartialEq)]
pub struct FaultEffects {
    /// Additive joint torque f_d [N·m].
    pub additive_torque: Vec<f64>,
    /// Additive acceleration K_d·f_d [rad/s²].
    pub additive_acceleration: Vec<f64>,
    /// Coulomb friction factor.
    pub coulomb_scale: Vec<f64>,
    /// Viscous friction factor.
    pub viscous_scale: Vec<f64>,
    /// Amplifier gain factor.
    pub gain_scale: Vec<f64>,
    /// Stuck amplifier output [V].
    pub stuck_voltage: Vec<Option<f64>>,
    /// Motor torque lost.
    pub torque_lost: Vec<bool>,
    /// Joint locked.
    pub locked: Vec<bool>,
    /// Reduced brake capacity [N·m] (`None`: the options' value).
    pub brake_capacity: Vec<Option<f64>>,
    /// Sensor fault K_m·f_m at this time [rad].
    pub encoder_offset: Vec<f64>,
}

impl FaultEffects {
    /// No fault on an arm of `n` joints.
    pub fn nominal(n: usize) -> Self {
        Self {
            additive_torque: vec![0.0; n],
            additive_acceleration: vec![0.0; n],
            coulomb_scale: vec![1.0; n],
            viscous_scale: vec![1.0; n],
            gain_scale: vec![1.0; n],
            stuck_voltage: vec![None; n],
            torque_lost: vec![false; n],
            locked: vec![false; n],
            brake_capacity: vec![None; n],
            encoder_offset: vec![0.0; n],
        }
    }
    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.locked.len()
    }
    /// Whether no fault acts on the dynamics (sensor offsets aside).
    pub fn is_nominal_dynamics(&self) -> bool {
        // One pass with non-short-circuit ors: this runs on every dynamics step, and eight
        // early-exit scans cost more than the loads they save.
        let n = self.dof();
        let mut off = false;
        for i in 0..n {
            off |= (self.additive_torque[i] != 0.0)
                | (self.additive_acceleration[i] != 0.0)
                | (self.coulomb_scale[i] != 1.0)
                | (self.viscous_scale[i] != 1.0)
                | (self.gain_scale[i] != 1.0)
                | self.stuck_voltage[i].is_some()
                | self.torque_lost[i]
                | self.locked[i];
        }
        !off
    }
    /// Back to no fault.
    pub fn reset(&mut self) {
        self.additive_torque.fill(0.0);
        self.additive_acceleration.fill(0.0);
        self.coulomb_scale.fill(1.0);
        self.viscous_scale.fill(1.0);
        self.gain_scale.fill(1.0);
        self.stuck_voltage.fill(None);
        self.torque_lost.fill(false);
        self.locked.fill(false);
        self.brake_capacity.fill(None);
        self.encoder_offset.fill(0.0);
    }
    /// Adds the effect of one fault (assumed active) at time `t` [s]. Panics if its joint is
    /// out of range (validate the set first).
    #[track_caller]
    pub fn apply(&mut self, fault: &Fault, t: f64) {
        let j = fault.kind.joint();
        assert!(
            j < self.dof(),
            "fault on joint {} of a {}-joint arm",
            j + 1,
            self.dof()
        );
        match fault.kind {
            FaultKind::AdditiveTorque { torque, .. } => self.additive_torque[j] += torque,
            FaultKind::AdditiveAcceleration { acceleration, .. } => {
                self.additive_acceleration[j] += acceleration
            }
            FaultKind::EncoderOffset { offset, .. } => self.encoder_offset[j] += offset,
            FaultKind::EncoderDrift { rate, .. } => {
                self.encoder_offset[j] += rate * (t - fault.onset)
            }
            FaultKind::CoulombScale { factor, .. } => self.coulomb_scale[j] *= factor,
            FaultKind::ViscousScale { factor, .. } => self.viscous_scale[j] *= factor,
            FaultKind::AmplifierStuck { voltage, .. } => self.stuck_voltage[j] = Some(voltage),
            FaultKind::AmplifierGain { factor, .. } => self.gain_scale[j] *= factor,
            FaultKind::TorqueLoss { .. } => self.torque_lost[j] = true,
            FaultKind::Locked { .. } => self.locked[j] = true,
            FaultKind::BrakeWeak { capacity, .. } => {
                self.brake_capacity[j] =
                    Some(self.brake_capacity[j].map_or(capacity, |c| c.min(capacity)))
            }
        }
    }
}
