//! Identification of arms MuJoCo simulated from known parameters (fixtures/ident/mujoco/, minted
//! by fixtures/ident/mint_mujoco_ident.py): a UR5 and a Panda tracking a 5-harmonic Fourier
//! excitation for 20 s, logged at 100 Hz with MuJoCo's own q̈ (qacc) and the drive torque.
//!
//! The known parameters are MuJoCo's: the links as its URDF import compiled them (read back
//! from the compiled model by the script), its armature and viscous damping, and the Coulomb
//! level the script applies as a joint force. MuJoCo's joint equation is then the regressor's
//! τ = Y(q, q̇, q̈)·π at every logged sample, so with the logged q̈ ([`Signals::Logged`]):
//!
//! - without noise the base parameters come back to 1e-6 relative, from the least squares and
//!   from the consistent fit;
//! - with seeded Gaussian torque noise of a stated σ per joint, over five seeds, every estimate
//!   lies within 5 of its standard deviations, ≥ 88 % within 2 (95 % expected), and the WLS
//!   weights find the noise levels.

use ftarm_ident::base::{self, BaseOptions};
use ftarm_ident::estimate::Weighting;
use ftarm_ident::fit::{self, Log, Prepare, Samples, Signals};
use ftarm_ident::identify::{self, Options};
use ftarm_ident::{Columns, LINK_PARAMETERS, Regressor};
use ftarm_kinematics::Robot;
use nalgebra::DVector;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde_json::Value;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The per-joint columns MuJoCo's world has: viscous, Coulomb, armature (no offset).
const COLUMNS: Columns = Columns {
    viscous: true,
    coulomb: true,
    offset: false,
    armature: true,
};

/// One simulated arm: the robot file ftarm loads, the script's record of it, and the log.
struct Case {
    robot: Robot,
    meta: Value,
    time: Vec<f64>,
    /// q, q̇, q̈, τ, row-major.
    signals: [Vec<f64>; 4],
}

fn case(name: &str) -> Case {
    let all: Value = serde_json::from_str(
        &std::fs::read_to_string(root().join("fixtures/ident/mujoco/mujoco_ident.json")).unwrap(),
    )
    .unwrap();
    let meta = all["robots"][name].clone();
    let robot = Robot::from_file(root().join(format!("fixtures/robots/{name}.json"))).unwrap();
    let n = robot.dof();
    let text = std::fs::read_to_string(
        root()
            .join("fixtures/ident/mujoco")
            .join(meta["log"].as_str().unwrap()),
    )
    .unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    // The script's column order: t, then q, q̇, q̈, τ of every joint in chain order.
    let joints: Vec<&str> = meta["joints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|j| j.as_str().unwrap())
        .collect();
    for (s, prefix) in ["q", "qd", "qdd", "tau"].iter().enumerate() {
        for (j, name) in joints.iter().enumerate() {
            assert_eq!(head[1 + s * n + j], format!("{prefix}_{name}"));
        }
    }
    let mut time = vec![];
    let mut signals: [Vec<f64>; 4] = Default::default();
    for line in lines {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        time.push(v[0]);
        for (s, sig) in signals.iter_mut().enumerate() {
            sig.extend_from_slice(&v[1 + s * n..1 + (s + 1) * n]);
        }
    }
    Case {
        robot,
        meta,
        time,
        signals,
    }
}

impl Case {
    /// The known π: MuJoCo's compiled links, then per joint (fv, fc, Ia) as stated.
    fn truth(&self, reg: &Regressor) -> DVector<f64> {
        let n = self.robot.dof();
        let mut pi = DVector::zeros(reg.parameters());
        for (j, link) in self.meta["links"].as_array().unwrap().iter().enumerate() {
            for (k, v) in link["pi"].as_array().unwrap().iter().enumerate() {
                pi[j * LINK_PARAMETERS + k] = v.as_f64().unwrap();
            }
        }
        for j in 0..n {
            for (k, key) in ["viscous", "coulomb", "armature"].iter().enumerate() {
                pi[n * LINK_PARAMETERS + 3 * j + k] = self.meta[key][j].as_f64().unwrap();
            }
        }
        pi
    }

    /// The logged samples (no filter), torques with `noise` added.
    fn samples(&self, noise: &[f64]) -> Samples {
        let n = self.robot.dof();
        let tau: Vec<f64> = self.signals[3]
            .iter()
            .enumerate()
            .map(|(k, t)| t + noise[k])
            .collect();
        let log = Log {
            n,
            time: &self.time,
            q: &self.signals[0],
            qd: Some(&self.signals[1]),
            qdd: Some(&self.signals[2]),
            tau: &tau,
        };
        let opts = Prepare {
            signals: Signals::Logged,
            trim_s: 0.0,
            decimate: 1,
            ..Prepare::default()
        };
        fit::prepare(&log, &opts).unwrap()
    }
}

fn options(weighting: Weighting) -> Options {
    Options {
        columns: COLUMNS,
        weighting,
        ..Options::default()
    }
}

/// max |a − b| / max |b|, the norm of the ftarm-simulated tests.
fn relative(a: &DVector<f64>, b: &DVector<f64>) -> f64 {
    (a - b).amax() / b.amax()
}

#[test]
fn ftarm_reads_the_urdf_as_mujoco_compiled_it() {
    for name in ["ur5", "panda"] {
        let c = case(name);
        let reg = Regressor::new(&c.robot, COLUMNS);
        let ours = reg.parameters_of(&c.robot).unwrap();
        let theirs = c.truth(&reg);
        let links = c.robot.dof() * LINK_PARAMETERS;
        let err = (ours.rows(0, links) - theirs.rows(0, links)).amax();
        eprintln!("{name}: links, ftarm's URDF import − MuJoCo's, max {err:e}");
        assert!(err < 1e-9, "{name}: {err:e}");
    }
}

#[test]
fn noise_free_mujoco_logs_give_the_base_parameters_back_to_1e_6() {
    for name in ["ur5", "panda"] {
        let c = case(name);
        let reg = Regressor::new(&c.robot, COLUMNS);
        let samples = c.samples(&vec![0.0; c.signals[3].len()]);
        let id = identify::identify(&c.robot, &samples, &options(Weighting::Ordinary)).unwrap();
        let truth = id.base.of(&c.truth(&reg));
        let ls = relative(&id.estimate.beta, &truth);
        let consistent = relative(&id.consistent.beta, &truth);
        // Each parameter on its own, where it is not negligible.
        let worst = (0..truth.len())
            .filter(|&k| truth[k].abs() > 1e-3 * truth.amax())
            .map(|k| ((id.estimate.beta[k] - truth[k]) / truth[k]).abs())
            .fold(0.0, f64::max);
        eprintln!(
            "{name}: {} base parameters, condition {:.0}; relative error LS {ls:.1e} (worst single \
             {worst:.1e}), consistent fit {consistent:.1e} (least squares returned: {}); LS \
             {:.2} σ from the consistent set; torque RMS {:?}",
            id.base.rank(),
            id.estimate.condition,
            id.consistent.least_squares,
            id.ls_distance,
            id.estimate.rms
        );
        assert!(
            ls < 1e-6 && worst < 1e-6,
            "{name}: LS {ls:e}, worst {worst:e}"
        );
        assert!(consistent < 1e-6, "{name}: consistent fit {consistent:e}");
        // The true parameters are consistent, so least squares is, and is kept.
        assert!(
            id.consistent.least_squares && id.ls_distance == 0.0,
            "{name}"
        );
        let margins = &id.consistent.margins;
        assert!(margins.iter().all(|m| *m > 0.0), "{name}: {margins:?}");
    }
}

/// Torque noise σ per joint [N·m]: the big joints noisier, as on a real arm.
fn noise_levels(n: usize) -> Vec<f64> {
    (0..n).map(|j| if j < 3 { 0.3 } else { 0.05 }).collect()
}

#[test]
fn with_noise_the_estimates_fall_within_their_standard_deviations() {
    for name in ["ur5", "panda"] {
        let c = case(name);
        let n = c.robot.dof();
        let reg = Regressor::new(&c.robot, COLUMNS);
        let b = base::base_parameters(&reg, &c.robot, &BaseOptions::default()).unwrap();
        let truth = b.of(&c.truth(&reg));
        let sd = noise_levels(n);
        let (mut inside, mut total, mut worst) = (0usize, 0usize, 0.0f64);
        for seed in 1..=5u64 {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let noise: Vec<f64> = (0..c.signals[3].len())
                .map(|k| Normal::new(0.0, sd[k % n]).unwrap().sample(&mut rng))
                .collect();
            let samples = c.samples(&noise);
            for weighting in [Weighting::Ordinary, Weighting::JointVariance] {
                let id = identify::identify(&c.robot, &samples, &options(weighting)).unwrap();
                assert_eq!(id.base.independent, b.independent, "the same base");
                for k in 0..truth.len() {
                    let z = (id.estimate.beta[k] - truth[k]).abs() / id.estimate.std[k];
                    worst = worst.max(z);
                    inside += usize::from(z < 2.0);
                    total += 1;
                }
                if weighting == Weighting::JointVariance {
                    for j in 0..n {
                        let s = id.estimate.sigma[j];
                        assert!(
                            (s - sd[j]).abs() < 0.1 * sd[j],
                            "{name} seed {seed}: joint {} σ {s} for {}",
                            j + 1,
                            sd[j]
                        );
                    }
                }
            }
        }
        let share = inside as f64 / total as f64;
        eprintln!("{name}: {inside}/{total} estimates within 2σ, worst {worst:.2} σ");
        assert!(
            worst < 5.0 && share > 0.88,
            "{name}: {inside}/{total}, worst {worst:.1} σ"
        );
    }
}
