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
//! - τ_p(θ, θ̇, θ̈): the joint torques a payload of the stated mass at the stated place in the
//!   last link adds. Inverse dynamics is linear in the links' inertial parameters, so τ_p is the
//!   Newton–Euler inverse dynamics of the same chain carrying the payload alone (every link
//!   massless, the last one the payload): one pass, without the cancellation of differencing
//!   the arm with and without it. It is also linear in the payload's mass at a fixed place and
//!   shape, so any payload from 0 up to the stated mass stays within |τ_p|. θ̈ is the backward
//!   difference of the measured θ̇.
//!
//! β = F∗b (the same lag, β_k = a·β_{k−1} + (1 − a)·b_k with a = e^(−K·Δt)) bounds the model
//! error's share of r at each sample; [`crate::MomentumMonitor::with_bound`] subtracts it from
//! |r_j| before the thresholds, which then need cover only what the bound does not (the
//! model's own gap to the world, the sampling).

use crate::error::{FdiError, Result, invalid, non_negative};
use ftarm_dynamics::{Data, Model, rnea};
use ftarm_kinematics::Robot;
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
    /// The chain carrying the payload alone, if one is stated.
    payload: Option<(Model, Data)>,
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
        let payload = match &unc.payload {
            Some(p) => {
                let m = Model::new(&payload_alone(robot, p)?)?;
                let d = Data::new(&m);
                Some((m, d))
            }
            None => None,
        };
        Ok(Self {
            payload,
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
        let tau_p = self
            .payload
            .as_mut()
            .map(|(m, d)| rnea(m, d, q, qd, &self.qdd));
        for j in 0..n {
            let b =
                self.coulomb[j] + self.viscous[j] * qd[j].abs() + tau_p.map_or(0.0, |t| t[j].abs());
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

/// `robot`'s chain carrying the payload alone: every link massless, the last one the payload
/// (a solid sphere of the stated mass and radius centred at the stated offset), validated.
fn payload_alone(robot: &Robot, p: &PayloadBound) -> Result<Robot> {
    non_negative("uncertainty.payload.mass_kg", p.mass_kg)?;
    non_negative("uncertainty.payload.radius_m", p.radius_m)?;
    if p.offset_m.iter().any(|x| !x.is_finite()) {
        return Err(invalid("uncertainty.payload.offset_m", "not finite"));
    }
    let mut file = robot.description().clone();
    for l in file.joints.iter_mut().filter_map(|j| j.link.as_mut()) {
        (l.mass, l.com, l.inertia) = (0.0, [0.0; 3], [[0.0; 3]; 3]);
    }
    let Some(l) = file.joints.last_mut().and_then(|j| j.link.as_mut()) else {
        return Err(invalid(
            "uncertainty.payload",
            "the last link has no inertial parameters to carry the payload",
        ));
    };
    let i = 0.4 * p.mass_kg * p.radius_m * p.radius_m;
    (l.mass, l.com) = (p.mass_kg, p.offset_m);
    l.inertia = [[i, 0.0, 0.0], [0.0, i, 0.0], [0.0, 0.0, i]];
    Robot::new(file).map_err(|e| FdiError::Invalid {
        field: "uncertainty.payload".into(),
        reason: format!("the chain carrying the payload is refused: {e}"),
    })
}
