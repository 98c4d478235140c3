//! Model uncertainty: the *true* arm of a campaign run, drawn apart from the monitor's model.
//!
//! Without an `uncertainty` block the simulated arm is the monitor's model, so a campaign's
//! "0 false alarms" holds for a perfect model only. With it, every run draws (seeded, from its
//! own random stream: [`crate::CampaignSpec::run_for`]) a [`ModelDraw`] — relative factors on
//! each link's inertial parameters and each drive's figures, a payload at the tool, the friction
//! law, the noise levels — and simulates the arm built from the perturbed parameters
//! ([`ModelDraw::true_robot`]: a new robot description, validated, then a new
//! `ftarm_dynamics::Model`), while the controller and the monitor keep the nominal model.
//!
//! Every relative range `r` draws `u ~ U[−1, 1]` and multiplies the figure by `1 + r·u`; the
//! draw of `u` happens whatever `r` (also for `r = 0`), so two specs that differ only in their
//! levels perturb in the same directions ("common random numbers": a sweep over the level
//! compares like with like).
//!
//! Physical consistency (Traversaro et al. 2016, "Identification of fully physical consistent
//! inertial parameters"): a body's inertia about its centre of mass is I = tr(Σ)·1 − Σ with
//! Σ = ∫ρ·r·rᵀ the second moment of its mass, and the body is physical iff Σ ⪰ 0, which is
//! the triangle inequality of I's principal moments. The draw scales Σ's principal values
//! σᵢ by factors in [1 − r, 1 + r]: for `r < 1` they stay ≥ 0, so the perturbed I is positive
//! definite and satisfies the triangle inequality whenever the nominal one does. Masses are
//! scaled by factors > 0, centres of mass shifted by a fraction of the link's radius of
//! gyration ρ = √(tr I / 2m), the payload is a point mass folded into the last link by the
//! parallel-axis theorem (Steiner).

use crate::error::{FdiError, Result, invalid, non_negative};
use ftarm_kinematics::{Robot, RobotFile};
use nalgebra::{Matrix3, SymmetricEigen, UnitQuaternion, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// A campaign's `uncertainty` block: how far the true arm may be from the monitor's model.
/// Every field defaults to "no error".
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct UncertaintySpec {
    /// Relative half-range of each link's mass, in [0, 1) (a mass must stay > 0).
    pub mass_rel: f64,
    /// Half-range of each component of a link's centre-of-mass shift, as a fraction of the
    /// link's radius of gyration √(tr I / 2m), ≥ 0.
    pub com_rel: f64,
    /// Relative half-range of the principal second moments of each link's mass, in [0, 1)
    /// (keeps the inertia positive definite and the triangle inequality; module docs).
    pub inertia_rel: f64,
    /// A payload at the tool; none by default.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub payload: Option<PayloadSpec>,
    /// Relative half-range of each motor's viscous friction Fv, in [0, 1).
    pub viscous_rel: f64,
    /// Relative half-range of each motor's Coulomb friction Fs, in [0, 1).
    pub coulomb_rel: f64,
    /// Probability that a run's true friction law is smooth (N·Fs·tanh(θ̇/σ)) instead of the
    /// campaign's (Karnopp stick–slip by default), in [0, 1].
    pub smooth_friction_probability: f64,
    /// Relative half-range of each motor's torque constant Kc, in [0, 1).
    pub torque_constant_rel: f64,
    /// Relative half-range of each amplifier's gain K, in [0, 1).
    pub amplifier_gain_rel: f64,
    /// Relative half-range of each gear ratio N, in [0, 1) (it scales the reflected inertia,
    /// the joint-side friction and torque, and the encoder's joint-side resolution).
    pub gear_ratio_rel: f64,
    /// Relative half-range of each rotor inertia Ia, in [0, 1).
    pub rotor_inertia_rel: f64,
    /// Range `[min, max]` of the true encoders' white Gaussian noise σ [rad], drawn uniformly
    /// per run; absent: the campaign's `noise.gaussian_std_rad` (what the monitor assumes).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub encoder_noise_std_rad: Option<[f64; 2]>,
    /// Range `[min, max]` of the white Gaussian motor-current noise σ [A], held over each tick
    /// (the amplifier's error, unseen by the monitor); absent: none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub current_noise_std_a: Option<[f64; 2]>,
}

/// A payload at the tool: a point mass.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PayloadSpec {
    /// Mass range `[min, max]` [kg], 0 ≤ min ≤ max.
    pub mass_kg: [f64; 2],
    /// Centre of the payload's position in the tool frame [m].
    #[serde(default)]
    pub offset_m: [f64; 3],
    /// Half-range of each component of the position around `offset_m` [m], ≥ 0.
    #[serde(default)]
    pub offset_spread_m: f64,
}

/// One link's draw: factors on its inertial parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LinkDraw {
    /// Factor on the mass.
    pub mass: f64,
    /// Shift of the centre of mass per component, in radii of gyration.
    pub com_shift: [f64; 3],
    /// Factors on the principal second moments σ₁ ≤ σ₂ ≤ σ₃ of the mass.
    pub second_moments: [f64; 3],
}

/// One joint's draw: factors on its drive's figures.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DriveDraw {
    /// Factor on the viscous friction Fv.
    pub viscous: f64,
    /// Factor on the Coulomb friction Fs.
    pub coulomb: f64,
    /// Factor on the torque constant Kc.
    pub torque_constant: f64,
    /// Factor on the amplifier gain K.
    pub amplifier_gain: f64,
    /// Factor on the gear ratio N.
    pub gear_ratio: f64,
    /// Factor on the rotor inertia Ia.
    pub rotor_inertia: f64,
}

/// The payload drawn for a run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PayloadDraw {
    /// Mass [kg].
    pub mass_kg: f64,
    /// Position in the tool frame [m].
    pub offset_m: [f64; 3],
}

/// What one run draws: the true arm's departure from the model (module docs). Recorded in the
/// run's line of `runs.jsonl`; [`ModelDraw::true_robot`] rebuilds the true arm from it alone.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelDraw {
    /// Per link, base to tip.
    pub links: Vec<LinkDraw>,
    /// Per joint, base to tip.
    pub drives: Vec<DriveDraw>,
    /// The payload, if the block has one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub payload: Option<PayloadDraw>,
    /// Whether the true friction law is the smooth one.
    pub smooth_friction: bool,
    /// The true encoders' Gaussian noise σ [rad]; `None`: the campaign's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub encoder_noise_std_rad: Option<f64>,
    /// The motor-current noise σ [A].
    pub current_noise_std_a: f64,
}

/// Checks a relative half-range: finite, in [0, 1).
fn relative(field: &str, r: f64, why: &str) -> Result<()> {
    non_negative(field, r)?;
    if r >= 1.0 {
        return Err(invalid(
            field,
            format!("{r} reaches 1: a factor 1 − {r} ≤ 0 would make {why}"),
        ));
    }
    Ok(())
}

/// Checks a `[min, max]` range: finite, 0 ≤ min ≤ max.
fn range(field: &str, [lo, hi]: [f64; 2]) -> Result<()> {
    non_negative(field, lo)?;
    non_negative(field, hi)?;
    if lo > hi {
        return Err(invalid(field, format!("min {lo} is above max {hi}")));
    }
    Ok(())
}

impl UncertaintySpec {
    /// The same relative half-range `r` on every link and drive figure (masses, centres of
    /// mass, inertias, viscous and Coulomb friction, Kc, K, N, Ia), no payload, the campaign's
    /// friction law and noise: one "uncertainty level" of a sweep ([`crate::sweep`]).
    pub fn uniform(r: f64) -> Self {
        Self {
            mass_rel: r,
            com_rel: r,
            inertia_rel: r,
            payload: None,
            viscous_rel: r,
            coulomb_rel: r,
            smooth_friction_probability: 0.0,
            torque_constant_rel: r,
            amplifier_gain_rel: r,
            gear_ratio_rel: r,
            rotor_inertia_rel: r,
            encoder_noise_std_rad: None,
            current_noise_std_a: None,
        }
    }

    /// Checks every field by name (module docs): negative ranges, relative ranges that would
    /// make a mass ≤ 0, an inertia lose positive-definiteness or a drive figure ≤ 0.
    pub fn validate(&self) -> Result<()> {
        relative("uncertainty.mass_rel", self.mass_rel, "a link's mass ≤ 0")?;
        non_negative("uncertainty.com_rel", self.com_rel)?;
        relative(
            "uncertainty.inertia_rel",
            self.inertia_rel,
            "a link's inertia lose positive-definiteness",
        )?;
        for (f, r) in [
            ("uncertainty.viscous_rel", self.viscous_rel),
            ("uncertainty.coulomb_rel", self.coulomb_rel),
            ("uncertainty.torque_constant_rel", self.torque_constant_rel),
            ("uncertainty.amplifier_gain_rel", self.amplifier_gain_rel),
            ("uncertainty.gear_ratio_rel", self.gear_ratio_rel),
            ("uncertainty.rotor_inertia_rel", self.rotor_inertia_rel),
        ] {
            relative(f, r, "a drive figure ≤ 0")?;
        }
        let p = self.smooth_friction_probability;
        if !(0.0..=1.0).contains(&p) {
            return Err(invalid(
                "uncertainty.smooth_friction_probability",
                format!("{p} is not a probability in [0, 1]"),
            ));
        }
        if let Some(r) = self.encoder_noise_std_rad {
            range("uncertainty.encoder_noise_std_rad", r)?;
        }
        if let Some(r) = self.current_noise_std_a {
            range("uncertainty.current_noise_std_a", r)?;
        }
        if let Some(p) = &self.payload {
            range("uncertainty.payload.mass_kg", p.mass_kg)?;
            non_negative("uncertainty.payload.offset_spread_m", p.offset_spread_m)?;
            if let Some(x) = p.offset_m.iter().find(|x| !x.is_finite()) {
                return Err(invalid(
                    "uncertainty.payload.offset_m",
                    format!("{x} is not finite"),
                ));
            }
        }
        Ok(())
    }

    /// Checks the block against the arm's own links: every link's inertia stays positive
    /// definite over the whole box of second-moment factors (its 8 corners suffice: I is
    /// linear in the factors and the positive-definite matrices are convex). Needed for links
    /// whose published figures break the triangle inequality (a robot file's
    /// `triangle_inequality: false`), for which `inertia_rel < 1` alone does not guarantee it.
    pub fn check_arm(&self, robot: &Robot) -> Result<()> {
        self.validate()?;
        let r = self.inertia_rel;
        for j in 0..robot.dof() {
            let Some(link) = robot.link(j) else { continue };
            let tol = 1e-12 * link.inertia.abs().max();
            let nominal = SymmetricEigen::new(link.inertia).eigenvalues.min();
            for corner in 0..8u32 {
                let f = [0, 1, 2].map(|i| {
                    if corner >> i & 1 == 1 {
                        1.0 + r
                    } else {
                        1.0 - r
                    }
                });
                let least = SymmetricEigen::new(perturbed_inertia(&link.inertia, f))
                    .eigenvalues
                    .min();
                // Definite stays definite; a semi-definite one (a rod) must stay semi-definite.
                let lost = if nominal > tol {
                    least <= tol
                } else {
                    least < -tol
                };
                if lost {
                    return Err(invalid(
                        "uncertainty.inertia_rel",
                        format!(
                            "{r} would make link {}'s inertia lose positive-definiteness (its \
                             principal moments break the triangle inequality)",
                            j + 1
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The draw of a run from `seed` for an arm of `dof` joints (module docs: every factor is
    /// drawn whatever its range, in a fixed order: links, drives, friction law, payload,
    /// noises).
    pub fn draw(&self, seed: u64, dof: usize) -> ModelDraw {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut f = |r: f64| 1.0 + r * rng.random_range(-1.0..=1.0);
        let links = (0..dof)
            .map(|_| LinkDraw {
                mass: f(self.mass_rel),
                com_shift: [0; 3].map(|_| f(self.com_rel) - 1.0),
                second_moments: [0; 3].map(|_| f(self.inertia_rel)),
            })
            .collect();
        let drives = (0..dof)
            .map(|_| DriveDraw {
                viscous: f(self.viscous_rel),
                coulomb: f(self.coulomb_rel),
                torque_constant: f(self.torque_constant_rel),
                amplifier_gain: f(self.amplifier_gain_rel),
                gear_ratio: f(self.gear_ratio_rel),
                rotor_inertia: f(self.rotor_inertia_rel),
            })
            .collect();
        let smooth_friction = rng.random::<f64>() < self.smooth_friction_probability;
        let unit = rng.random::<f64>();
        let shift = [0; 3].map(|_| rng.random_range(-1.0..=1.0));
        let payload = self.payload.as_ref().map(|p| PayloadDraw {
            mass_kg: p.mass_kg[0] + unit * (p.mass_kg[1] - p.mass_kg[0]),
            offset_m: [0, 1, 2].map(|i| p.offset_m[i] + p.offset_spread_m * shift[i]),
        });
        let mut within = |r: Option<[f64; 2]>| {
            let u = rng.random::<f64>();
            r.map(|[lo, hi]| lo + u * (hi - lo))
        };
        let encoder_noise_std_rad = within(self.encoder_noise_std_rad);
        let current_noise_std_a = within(self.current_noise_std_a).unwrap_or(0.0);
        ModelDraw {
            links,
            drives,
            payload,
            smooth_friction,
            encoder_noise_std_rad,
            current_noise_std_a,
        }
    }
}

/// I' = tr(Σ')·1 − Σ' with Σ' = Σ's principal values scaled by `f` (ascending order of σ).
fn perturbed_inertia(i: &Matrix3<f64>, f: [f64; 3]) -> Matrix3<f64> {
    let sigma = Matrix3::identity() * (0.5 * i.trace()) - i;
    let e = SymmetricEigen::new(sigma);
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| e.eigenvalues[a].total_cmp(&e.eigenvalues[b]));
    let mut s = Matrix3::zeros();
    for (k, &c) in order.iter().enumerate() {
        let v = e.eigenvectors.column(c);
        s += v * v.transpose() * (e.eigenvalues[c] * f[k]);
    }
    let s = 0.5 * (s + s.transpose());
    Matrix3::identity() * s.trace() - s
}

/// The tool frame's placement in the frame the last link's parameters are written in (the
/// robot file's `tool`, which is relative to that frame for every placement convention).
fn tool_placement(file: &RobotFile) -> (Matrix3<f64>, Vector3<f64>) {
    match &file.tool {
        None => (Matrix3::identity(), Vector3::zeros()),
        Some(t) => {
            let [r, p, y] = t.rpy_deg.map(f64::to_radians);
            let rot = UnitQuaternion::from_euler_angles(r, p, y);
            (*rot.to_rotation_matrix().matrix(), Vector3::from(t.xyz))
        }
    }
}

/// (mass, com, inertia about the com) of two bodies joined (parallel-axis theorem).
fn join(
    (m1, c1, i1): (f64, Vector3<f64>, Matrix3<f64>),
    (m2, c2, i2): (f64, Vector3<f64>, Matrix3<f64>),
) -> (f64, Vector3<f64>, Matrix3<f64>) {
    let m = m1 + m2;
    if m <= 0.0 {
        return (m, c1, i1 + i2);
    }
    let c = (c1 * m1 + c2 * m2) / m;
    let steiner =
        |mass: f64, d: Vector3<f64>| (Matrix3::identity() * d.dot(&d) - d * d.transpose()) * mass;
    (m, c, i1 + i2 + steiner(m1, c1 - c) + steiner(m2, c2 - c))
}

impl ModelDraw {
    /// The true robot: `nominal`'s description with this draw applied (module docs), validated
    /// again by [`Robot::new`]. Errors when the draw is not for this arm (another number of
    /// joints) or the perturbed description is refused.
    pub fn true_robot(&self, nominal: &Robot) -> Result<Robot> {
        let mut file = nominal.description().clone();
        let n = file.joints.len();
        if self.links.len() != n || self.drives.len() != n {
            return Err(invalid(
                "model_draw",
                format!(
                    "{} links and {} drives drawn for a {n}-joint arm",
                    self.links.len(),
                    self.drives.len()
                ),
            ));
        }
        for (jf, d) in file.joints.iter_mut().zip(&self.links) {
            if let Some(l) = jf.link.as_mut() {
                apply_link(l, d);
            }
        }
        for (jf, d) in file.joints.iter_mut().zip(&self.drives) {
            if let Some(a) = jf.actuator.as_mut() {
                a.viscous *= d.viscous;
                a.coulomb *= d.coulomb;
                a.torque_constant *= d.torque_constant;
                a.amplifier_gain *= d.amplifier_gain;
                a.gear_ratio *= d.gear_ratio;
                a.rotor_inertia *= d.rotor_inertia;
            }
        }
        if let Some(p) = &self.payload {
            self.add_payload(&mut file, p)?;
        }
        Robot::new(file).map_err(|e| FdiError::Invalid {
            field: "uncertainty".into(),
            reason: format!("the drawn true arm is refused: {e}"),
        })
    }

    fn add_payload(&self, file: &mut RobotFile, p: &PayloadDraw) -> Result<()> {
        let (rot, xyz) = tool_placement(file);
        let at = rot * Vector3::from(p.offset_m) + xyz;
        let last = file.joints.last_mut().and_then(|j| j.link.as_mut());
        let Some(l) = last else {
            return Err(invalid(
                "uncertainty.payload",
                "the last link has no inertial parameters to carry the payload",
            ));
        };
        let i = Matrix3::from_fn(|r, c| l.inertia[r][c]);
        let (m, c, i) = join(
            (l.mass, Vector3::from(l.com), i),
            (p.mass_kg, at, Matrix3::zeros()),
        );
        l.mass = m;
        l.com = c.into();
        l.inertia = [0, 1, 2].map(|r| [0, 1, 2].map(|k| i[(r, k)]));
        Ok(())
    }
}

/// Applies a link draw to a robot file's link (module docs).
fn apply_link(l: &mut ftarm_kinematics::robot::LinkFile, d: &LinkDraw) {
    let i = Matrix3::from_fn(|r, c| l.inertia[r][c]);
    let rho = if l.mass > 0.0 {
        (0.5 * i.trace() / l.mass).max(0.0).sqrt()
    } else {
        0.0
    };
    for k in 0..3 {
        l.com[k] += d.com_shift[k] * rho;
    }
    l.mass *= d.mass;
    let i = perturbed_inertia(&i, d.second_moments);
    l.inertia = [0, 1, 2].map(|r| [0, 1, 2].map(|k| i[(r, k)]));
}
