//! The whole identification of the `identify` command: logs in, a checked estimate and a robot
//! file out.
//!
//! 1. Each log table (from [`ftarm_log`]'s readers) is checked — a joint torque [N·m] is needed,
//!    every joint must move — and prepared by [`fit::prepare`].
//! 2. The base parameters come from the seeded random stack ([`base`]); the identification
//!    logs are stacked together and fitted by Gautier's WLS ([`estimate`]): the data are
//!    refused when they do not excite every base parameter (rank and condition number named).
//! 3. The nearest consistent point to the WLS estimate says whether it was physically
//!    consistent; if it was, the estimate is kept as the consistent fit (with that point's
//!    standard parameters); if not, the constrained fit ([`consistent`]) gives standard
//!    parameters that are, in the same row weighting.
//! 4. [`identified_robot`] writes those into the robot file: masses, centres of mass and
//!    inertias per link, and, where the joint has an actuator, its friction and rotor inertia
//!    (joint-side coefficients divided by the gear ratio as the file stores them).
//!
//! Drive gains (current logs) are not identified: with current i and τ = K·i the regressor is
//! Y·π = K·i, which fixes π only up to the scale K; a known payload breaks the scale (Gautier
//! & Briot 2014). Without one the log is refused; with one it is refused as not implemented.

use crate::base::{self, BaseOptions, BaseParameters};
use crate::consistent::{self, ConsistencyOptions, ConsistentFit};
use crate::error::{IdentError, Result};
use crate::estimate::{Estimate, Weighting, estimate};
use crate::fit::{self, Log, Prepare, Samples};
use crate::regressor::{Columns, LINK_PARAMETERS, Regressor};
use ftarm_kinematics::robot::{LinkFile, Placement};
use ftarm_kinematics::{Robot, RobotFile};
use ftarm_log::{InputKind, Table};
use nalgebra::{DVector, Matrix3, Vector3};

/// Settings of [`identify`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Resampling, filter and decimation.
    pub prepare: Prepare,
    /// Friction, offset and armature columns.
    pub columns: Columns,
    /// Base parameters.
    pub base: BaseOptions,
    /// Row weighting of the least squares.
    pub weighting: Weighting,
    /// Refuse data whose base regressor's condition number is over 1/`tolerance`.
    pub tolerance: f64,
    /// The constrained fit.
    pub consistency: ConsistencyOptions,
    /// A joint whose position range over all logs is below this never moved [rad].
    pub min_motion: f64,
}

impl Default for Options {
    /// The defaults of [`Prepare`], [`BaseOptions`] and [`ConsistencyOptions`]; viscous,
    /// Coulomb and offset columns (no armature: a joint-torque sensor sits after the gear);
    /// WLS; tolerance 1e-10; 0.05 rad of motion at least.
    fn default() -> Self {
        Self {
            prepare: Prepare::default(),
            columns: Columns {
                armature: false,
                ..Columns::default()
            },
            base: BaseOptions::default(),
            weighting: Weighting::JointVariance,
            tolerance: 1e-10,
            consistency: ConsistencyOptions::default(),
            min_motion: 0.05,
        }
    }
}

/// What the drive gains are asked with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DriveGains {
    /// Not asked: the logs must hold joint torques.
    No,
    /// Asked, with the payload's mass [kg] if known.
    Asked(Option<f64>),
}

/// A log table's signals as identification samples (joint torque required).
pub fn samples_of(table: &Table, name: &str, opts: &Prepare) -> Result<Samples> {
    match table.input_kind() {
        Some(InputKind::Torque) => {}
        other => {
            return Err(IdentError::Input {
                log: name.to_owned(),
                reason: match other {
                    None => "no joint torque logged".to_owned(),
                    Some(k) => format!(
                        "its input is a {k:?} [{}], not a joint torque: drive gains need a known \
                         payload (--drive-gains --payload-kg)",
                        k.unit()
                    ),
                },
            });
        }
    }
    let flat = |f: &dyn Fn(usize) -> Vec<f64>| (0..table.len()).flat_map(f).collect::<Vec<_>>();
    let q = flat(&|k| table.q(k).to_vec());
    let qd = (!table.is_empty() && table.qd(0).is_some())
        .then(|| flat(&|k| table.qd(k).map(<[f64]>::to_vec).unwrap_or_default()));
    let tau = flat(&|k| table.input(k).map(<[f64]>::to_vec).unwrap_or_default());
    let log = Log {
        n: table.n(),
        time: table.time(),
        q: &q,
        qd: qd.as_deref(),
        qdd: None,
        tau: &tau,
    };
    let in_log = |e| IdentError::InLog {
        log: name.to_owned(),
        source: Box::new(e),
    };
    let s = fit::prepare(&log, opts).map_err(in_log)?;
    if s.len() < 2 {
        let span = table.time().last().unwrap_or(&0.0) - table.time().first().unwrap_or(&0.0);
        return Err(in_log(IdentError::Signal {
            reason: format!(
                "too short: {} samples left after trimming {} s at each end of a {span:.3} s log",
                s.len(),
                opts.trim_s
            ),
        }));
    }
    Ok(s)
}

/// Refuses the drive gains (see the module docs).
pub fn check_drive_gains(asked: DriveGains) -> Result<()> {
    match asked {
        DriveGains::No => Ok(()),
        DriveGains::Asked(None) => Err(IdentError::DriveGains {
            reason: "drive gains need a known payload (--payload-kg): with τ = K·i the \
                     parameters are fixed only up to the scale K"
                .to_owned(),
        }),
        DriveGains::Asked(Some(m)) => Err(IdentError::DriveGains {
            reason: format!(
                "drive-gain identification with a known payload ({m} kg) is not implemented; \
                 identify from joint-torque logs"
            ),
        }),
    }
}

/// The samples of several logs one after the other (each filtered on its own).
pub fn concat(parts: &[Samples]) -> Samples {
    let n = parts.first().map_or(0, |s| s.n);
    let mut out = Samples {
        n,
        time: vec![],
        q: vec![],
        qd: vec![],
        qdd: vec![],
        tau: vec![],
    };
    for s in parts {
        out.time.extend(&s.time);
        out.q.extend(&s.q);
        out.qd.extend(&s.qd);
        out.qdd.extend(&s.qdd);
        out.tau.extend(&s.tau);
    }
    out
}

/// Refuses a joint whose position range over `samples` is below `min_motion` [rad].
pub fn check_motion(samples: &Samples, min_motion: f64) -> Result<()> {
    for j in 0..samples.n {
        let (lo, hi) = (0..samples.len())
            .map(|k| samples.q[k * samples.n + j])
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
        let range = if hi >= lo { hi - lo } else { 0.0 };
        if range < min_motion {
            return Err(IdentError::Still {
                joint: j + 1,
                range,
                needed: min_motion,
            });
        }
    }
    Ok(())
}

/// The identification of one arm.
#[derive(Debug, Clone)]
pub struct Identified {
    /// The regressor.
    pub reg: Regressor,
    /// Its base parameters.
    pub base: BaseParameters,
    /// The least-squares estimate (weighted as asked).
    pub estimate: Estimate,
    /// The least-squares estimate's distance to the consistent set, in its σ.
    pub ls_distance: f64,
    /// The constrained fit.
    pub consistent: ConsistentFit,
}

/// Identifies `robot`'s parameters on `samples` (every joint moving, torques logged).
pub fn identify(robot: &Robot, samples: &Samples, opts: &Options) -> Result<Identified> {
    check_motion(samples, opts.min_motion)?;
    let reg = Regressor::new(robot, opts.columns);
    let b = base::base_parameters(&reg, robot, &opts.base)?;
    let (w, tau) = fit::stack(&reg, &b, samples)?;
    let n = reg.dof();
    let e = estimate(&w, &tau, n, opts.weighting, opts.tolerance)?;
    let prior = prior_of(&reg, robot);
    let (ls_distance, near) =
        consistent::nearest_consistent(&reg, &b, &e.beta, &e.std, &prior, &opts.consistency)?;
    let c = if ls_distance == 0.0 {
        // Least squares is consistent: it is the constrained optimum (consistent's docs).
        ConsistentFit::from_least_squares(n, e.beta.clone(), near)
    } else {
        // The constrained fit in the same row weighting as the estimate.
        let scale = DVector::from_fn(w.nrows(), |i, _| 1.0 / e.sigma[i % n]);
        let ww = nalgebra::DMatrix::from_fn(w.nrows(), w.ncols(), |i, j| w[(i, j)] * scale[i]);
        let tw = tau.component_mul(&scale);
        consistent::fit(&reg, &b, &ww, &tw, &prior, &opts.consistency)?
    };
    Ok(Identified {
        reg,
        base: b,
        estimate: e,
        ls_distance,
        consistent: c,
    })
}

/// The robot file's own figures as the prior (zeros for links it does not give).
fn prior_of(reg: &Regressor, robot: &Robot) -> DVector<f64> {
    reg.parameters_of(robot)
        .unwrap_or_else(|_| DVector::zeros(reg.parameters()))
}

/// `robot`'s file with the links and actuator friction of `pi` (standard parameters of
/// `reg`), `note` appended to its note. Standard-DH rows are refused: their links are given
/// in the distal frame, not the joint frame the regressor uses.
pub fn identified_robot(
    robot: &Robot,
    reg: &Regressor,
    pi: &DVector<f64>,
    note: &str,
) -> Result<RobotFile> {
    let mut file = robot.description().clone();
    for (j, jf) in file.joints.iter_mut().enumerate() {
        if matches!(jf.placement, Placement::Dh { .. }) {
            return Err(IdentError::Unsupported {
                reason: format!(
                    "joint {}: a standard-DH row gives its link in the distal frame; identify \
                     writes mdh and general placements only",
                    j + 1
                ),
            });
        }
        let p = &pi.as_slice()[j * LINK_PARAMETERS..(j + 1) * LINK_PARAMETERS];
        jf.link = Some(link_file(p));
        if let Some(a) = jf.actuator.as_mut() {
            let g = a.gear_ratio;
            for (name, v) in reg.names().iter().zip(pi.iter()) {
                let own = format!("joint{}.", j + 1);
                match name.strip_prefix(&own) {
                    Some("fv") => a.viscous = v / (g * g),
                    Some("fc") => a.coulomb = v / g,
                    Some("Ia") => a.rotor_inertia = v / (g * g),
                    _ => {}
                }
            }
        }
    }
    file.note = Some(match &file.note {
        Some(n) => format!("{note} Before: {n}"),
        None => note.to_owned(),
    });
    Ok(file)
}

/// Mass, centre of mass and inertia about it from (m, h, I at the origin).
fn link_file(p: &[f64]) -> LinkFile {
    let m = p[0];
    let c = Vector3::new(p[1], p[2], p[3]) / m;
    let io = Matrix3::new(p[4], p[5], p[7], p[5], p[6], p[8], p[7], p[8], p[9]);
    let ic = io - m * (c.dot(&c) * Matrix3::identity() - c * c.transpose());
    let row = |i: usize| [ic[(i, 0)], ic[(i, 1)], ic[(i, 2)]];
    LinkFile {
        mass: m,
        com: [c.x, c.y, c.z],
        inertia: [row(0), row(1), row(2)],
        triangle_inequality: true,
    }
}
