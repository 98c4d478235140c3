//! An adaptive threshold for the momentum monitor's torque channels (issue 23): a bound on what
//! friction the model lacks and a payload it does not carry put into the residual, built along
//! the measured trajectory from the stated uncertainty alone (Frank & Ding's adaptive
//! threshold, as [`crate::adaptive`] for the voltage-level monitor; S. X. Ding, *Model-Based
//! Fault Diagnosis Techniques*, 2008, §10.2).
//!
//! # The bound
//! Without a fault, the momentum observer's residual r follows the torque the model does not
//! explain, e(t) = τ_true − τ_model, through a first-order lag per joint, ṙ = K·(e − r)
//! (De Luca & Mattone 2003), whose impulse response is non-negative: |r_j| ≤ F∗|e_j|. Here
//! |e_j| ≤ b_j with
//!
//! ```text
//! b_j = Fc_j + Fv_j·|θ̇_j| + |τ_p,j(θ, θ̇, θ̈)|
//! ```
//!
//! - Fc_j, Fv_j [N·m, N·m·s/rad]: the Coulomb and viscous friction the model may lack at joint
//!   j (stated; a real arm's drive data, or the spread of an identification);
//! - τ_p = ID_p(θ, θ̇, θ̈) − ID(θ, θ̇, θ̈): the joint torques a payload of the stated mass at
//!   the stated place in the last link adds, by Newton–Euler on the model with the payload
//!   folded into its last link and on the model itself. The torques are linear in the payload's
//!   mass at a fixed place and shape, so any payload from 0 up to the stated mass stays within
//!   |τ_p|. θ̈ is the backward difference of the measured θ̇.
//!
//! β = F∗b (the same lag, β_k = a·β_{k−1} + (1 − a)·b_k with a = e^(−K·Δt)) bounds the model
//! error's share of r at each sample; [`crate::MomentumMonitor::with_bound`] subtracts it from
//! |r_j| before the thresholds, which then need cover only what the bound does not (the
//! model's own gap to the world, the sampling).

use crate::error::{FdiError, Result, invalid, non_negative};
use ftarm_dynamics::{Data, Model, rnea};
use ftarm_kinematics::Robot;
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// A payload the model may lack, in the last link's frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PayloadBound {
    /// Largest mass [kg].
    pub mass_kg: f64,
    /// Its centre, in the frame the last link's parameters are written in [m].
    pub offset_m: [f64; 3],
    /// Radius of a solid sphere of that mass (its inertia about its centre, 0.4·m·r²) [m];
    /// 0 for a point mass.
    #[serde(default)]
    pub radius_m: f64,
}

/// The stated uncertainty of the momentum monitor's model (absolute terms).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct MomentumUncertainty {
    /// Coulomb friction the model may lack, per joint [N·m] (empty: none).
    pub coulomb_nm: Vec<f64>,
    /// Viscous friction the model may lack, per joint [N·m·s/rad] (empty: none).
    pub viscous_nms: Vec<f64>,
    /// A payload the model may lack.
    pub payload: Option<PayloadBound>,
}

/// The bound β(t) of [the module docs](self), sample by sample. Allocates nothing per sample.
#[derive(Debug, Clone)]
pub struct MomentumBound {
    model: Model,
    data: Data,
    heavy: Option<(Model, Data)>,
    coulomb: Vec<f64>,
    viscous: Vec<f64>,
    gain: Vec<f64>,
    prev: Option<f64>,
    qd_prev: Vec<f64>,
    qdd: Vec<f64>,
    beta: Vec<f64>,
}

impl MomentumBound {
    /// The bound for `robot` (the monitor's model) under `unc`, with the observer's gains
    /// `gain_per_s` [1/s]. Errors: a list of the wrong length, a negative or non-finite figure,
    /// a payload on an arm whose last link has no inertial parameters.
    pub fn new(robot: &Robot, unc: &MomentumUncertainty, gain_per_s: &[f64]) -> Result<Self> {
        let n = robot.dof();
        let per_joint = |field: &str, v: &[f64]| -> Result<Vec<f64>> {
            if v.is_empty() {
                return Ok(vec![0.0; n]);
            }
            if v.len() != n {
                return Err(invalid(field, format!("{} values for {n} joints", v.len())));
            }
            v.iter().try_for_each(|&x| non_negative(field, x))?;
            Ok(v.to_vec())
        };
        let coulomb = per_joint("uncertainty.coulomb_nm", &unc.coulomb_nm)?;
        let viscous = per_joint("uncertainty.viscous_nms", &unc.viscous_nms)?;
        if gain_per_s.len() != n || gain_per_s.iter().any(|k| !(k.is_finite() && *k > 0.0)) {
            return Err(invalid(
                "gain_per_s",
                format!("{gain_per_s:?}: need {n} gains > 0"),
            ));
        }
        let model = Model::new(robot)?;
        let heavy = match &unc.payload {
            Some(p) => {
                let m = Model::new(&with_payload(robot, p)?)?;
                let d = Data::new(&m);
                Some((m, d))
            }
            None => None,
        };
        Ok(Self {
            data: Data::new(&model),
            model,
            heavy,
            coulomb,
            viscous,
            gain: gain_per_s.to_vec(),
            prev: None,
            qd_prev: vec![0.0; n],
            qdd: vec![0.0; n],
            beta: vec![0.0; n],
        })
    }

    /// Forgets the past (the next sample starts the bound from zero).
    pub fn reset(&mut self) {
        self.prev = None;
        self.beta.fill(0.0);
    }

    /// The bound β [N·m] after the sample at `t` [s] with measured `q` [rad], `qd` [rad/s]
    /// (the monitor has checked them).
    pub fn step(&mut self, t: f64, q: &[f64], qd: &[f64]) -> &[f64] {
        let n = self.beta.len();
        let dt = self.prev.map_or(0.0, |p| t - p);
        for j in 0..n {
            self.qdd[j] = if dt > 0.0 {
                (qd[j] - self.qd_prev[j]) / dt
            } else {
                0.0
            };
        }
        self.qd_prev.copy_from_slice(&qd[..n]);
        self.prev = Some(t);
        let nominal = rnea(&self.model, &mut self.data, q, qd, &self.qdd);
        for j in 0..n {
            let mut b = self.coulomb[j] + self.viscous[j] * qd[j].abs();
            if let Some((m, d)) = &mut self.heavy {
                b += (rnea(m, d, q, qd, &self.qdd)[j] - nominal[j]).abs();
            }
            let a = (-self.gain[j] * dt).exp();
            self.beta[j] = a * self.beta[j] + (1.0 - a) * b;
        }
        &self.beta
    }

    /// The bound of the last sample [N·m].
    pub fn beta(&self) -> &[f64] {
        &self.beta
    }
}

/// `robot` with the payload folded into its last link (parallel-axis theorem), validated.
fn with_payload(robot: &Robot, p: &PayloadBound) -> Result<Robot> {
    non_negative("uncertainty.payload.mass_kg", p.mass_kg)?;
    non_negative("uncertainty.payload.radius_m", p.radius_m)?;
    if p.offset_m.iter().any(|x| !x.is_finite()) {
        return Err(invalid("uncertainty.payload.offset_m", "not finite"));
    }
    let mut file = robot.description().clone();
    let Some(l) = file.joints.last_mut().and_then(|j| j.link.as_mut()) else {
        return Err(invalid(
            "uncertainty.payload",
            "the last link has no inertial parameters to carry the payload",
        ));
    };
    let (m1, m2) = (l.mass, p.mass_kg);
    let (c1, c2) = (Vector3::from(l.com), Vector3::from(p.offset_m));
    let m = m1 + m2;
    let c = if m > 0.0 { (c1 * m1 + c2 * m2) / m } else { c1 };
    let steiner =
        |mass: f64, d: Vector3<f64>| (Matrix3::identity() * d.dot(&d) - d * d.transpose()) * mass;
    let i = Matrix3::from_fn(|r, k| l.inertia[r][k])
        + Matrix3::identity() * (0.4 * m2 * p.radius_m * p.radius_m)
        + steiner(m1, c1 - c)
        + steiner(m2, c2 - c);
    l.mass = m;
    l.com = c.into();
    l.inertia = [0, 1, 2].map(|r| [0, 1, 2].map(|k| i[(r, k)]));
    Robot::new(file).map_err(|e| FdiError::Invalid {
        field: "uncertainty.payload".into(),
        reason: format!("the arm with the payload is refused: {e}"),
    })
}
