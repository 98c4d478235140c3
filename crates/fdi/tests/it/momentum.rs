//! The momentum observer against truth: a simulated torque-driven arm (the paper's 5R, the
//! UR5, the Panda; rigid body from ftarm-dynamics, armature and a smooth friction law, RK4 at
//! 0.1 ms, a continuous-time controller) logged at 1 kHz. Without external torque the residual
//! stays at the integration error; with a constant external torque on joint j it follows
//! τ_ext·(1 − e^(−K(t − t₀))) (the observer's analytic first-order response) and isolates j; an
//! encoder offset raises the encoder channel of its joint; current and voltage inputs give the
//! torque input's residual; calibrated thresholds raise nothing on another fault-free log and
//! name the joint whose friction the model lacks; the thresholds file round-trips; replay over
//! an ftarm-log table gives the stepping's alarms.

use ftarm_dynamics::{Data, JointFriction, Model, TorqueModel, crba, nonlinear_effects};
use ftarm_fdi::{
    InputLevel, MomentumChannel, MomentumMonitor, MomentumObserver, MomentumOptions,
    MomentumThresholds, ThresholdMethod, ThresholdOptions, calibrate_on_tables, replay,
};
use ftarm_kinematics::Robot;
use ftarm_log::{Budget, Builder, InputKind, Row, Table};
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use std::path::Path;
use std::sync::Arc;

fn fixture(rel: &str) -> String {
    format!("{}/../../fixtures/{rel}", env!("CARGO_MANIFEST_DIR"))
}

fn arm(file: &str) -> Arc<Model> {
    Arc::new(Model::new(&Robot::from_file(fixture(file)).unwrap()).unwrap())
}

fn arms() -> Vec<Arc<Model>> {
    vec![
        arm("sirts.json"),
        arm("robots/ur5.json"),
        arm("robots/panda.json"),
    ]
}

/// A smooth joint side for the simulated world: armature, viscous and a Gaz-type sigmoid.
fn world_joint_side(n: usize) -> TorqueModel {
    let mut tm = TorqueModel::rigid(n).with_armature(&vec![0.05; n]);
    for j in 0..n {
        tm = tm.with_friction(
            j,
            JointFriction {
                viscous: 0.2,
                sigmoid: Some([0.5, 5.0, 0.04]),
                ..Default::default()
            },
        );
    }
    tm
}

/// One logged sample: t, q, q̇, τ (the controller's), with the true external torque beside.
#[derive(Clone)]
struct Log {
    t: Vec<f64>,
    q: Vec<Vec<f64>>,
    qd: Vec<Vec<f64>>,
    tau: Vec<Vec<f64>>,
}

struct World {
    model: Arc<Model>,
    side: TorqueModel,
    data: Data,
}

impl World {
    fn new(model: &Arc<Model>, side: TorqueModel) -> Self {
        Self {
            model: model.clone(),
            side,
            data: Data::new(model),
        }
    }
    /// The continuous-time controller: gravity compensation and a PD to a smooth path.
    fn control(&mut self, t: f64, q: &[f64], qd: &[f64], q0: &[f64]) -> Vec<f64> {
        let n = q.len();
        let g = ftarm_dynamics::gravity(&self.model, &mut self.data, q).clone();
        (0..n)
            .map(|j| {
                let w = 2.0 + 0.3 * j as f64;
                // Starts at rest on the path (q̇_r(0) = 0): no torque jump at t = 0.
                let qr = q0[j] + 0.4 * (1.0 - (w * t).cos());
                let qdr = 0.4 * w * (w * t).sin();
                g[j] + 60.0 * (qr - q[j]) + 12.0 * (qdr - qd[j])
            })
            .collect()
    }
    /// (H + A)·θ̈ = τ + τ_ext − C·θ̇ − g − τ_f.
    fn accel(&mut self, q: &[f64], qd: &[f64], tau: &[f64], ext: &[f64]) -> Vec<f64> {
        let n = q.len();
        let mut m = crba(&self.model, &mut self.data, q).clone();
        for j in 0..n {
            m[(j, j)] += self.side.armature()[j];
        }
        let nle = nonlinear_effects(&self.model, &mut self.data, q, qd).clone();
        let mut f = vec![0.0; n];
        self.side.friction_torque(qd, &mut f);
        let rhs = nalgebra::DVector::from_fn(n, |j, _| tau[j] + ext[j] - nle[j] - f[j]);
        m.cholesky().unwrap().solve(&rhs).iter().copied().collect()
    }
    /// Simulates `seconds` from (q0, 0) with the external torque `ext(t)`, logging every
    /// `dt_log` (RK4 substeps of at most 0.1 ms).
    fn run(&mut self, q0: &[f64], seconds: f64, dt_log: f64, ext: &dyn Fn(f64) -> Vec<f64>) -> Log {
        let n = q0.len();
        let sub = (dt_log / 1e-4).ceil() as usize;
        let h = dt_log / sub as f64;
        let (mut q, mut qd) = (q0.to_vec(), vec![0.0; n]);
        let steps = (seconds / dt_log).round() as usize;
        let mut log = Log {
            t: vec![],
            q: vec![],
            qd: vec![],
            tau: vec![],
        };
        for k in 0..=steps {
            let t = k as f64 * dt_log;
            log.t.push(t);
            log.q.push(q.clone());
            log.qd.push(qd.clone());
            log.tau.push(self.control(t, &q, &qd, q0));
            if k == steps {
                break;
            }
            for s in 0..sub {
                let t0 = t + s as f64 * h;
                self.rk4(t0, h, &mut q, &mut qd, q0, ext);
            }
        }
        log
    }
    fn rk4(
        &mut self,
        t: f64,
        h: f64,
        q: &mut [f64],
        qd: &mut [f64],
        q0: &[f64],
        ext: &dyn Fn(f64) -> Vec<f64>,
    ) {
        let n = q.len();
        let mut f = |t: f64, q: &[f64], v: &[f64]| {
            let tau = self.control(t, q, v, q0);
            (v.to_vec(), self.accel(q, v, &tau, &ext(t)))
        };
        let add = |a: &[f64], b: &[f64], s: f64| -> Vec<f64> {
            (0..n).map(|j| a[j] + s * b[j]).collect()
        };
        let (k1q, k1v) = f(t, q, qd);
        let (k2q, k2v) = f(t + h / 2.0, &add(q, &k1q, h / 2.0), &add(qd, &k1v, h / 2.0));
        let (k3q, k3v) = f(t + h / 2.0, &add(q, &k2q, h / 2.0), &add(qd, &k2v, h / 2.0));
        let (k4q, k4v) = f(t + h, &add(q, &k3q, h), &add(qd, &k3v, h));
        for j in 0..n {
            q[j] += h / 6.0 * (k1q[j] + 2.0 * k2q[j] + 2.0 * k3q[j] + k4q[j]);
            qd[j] += h / 6.0 * (k1v[j] + 2.0 * k2v[j] + 2.0 * k3v[j] + k4v[j]);
        }
    }
}

fn start(n: usize) -> Vec<f64> {
    (0..n).map(|j| 0.3 - 0.2 * j as f64).collect()
}

fn observer(model: &Arc<Model>, side: TorqueModel, k: f64) -> MomentumObserver {
    let opts = MomentumOptions::uniform(model.dof(), k);
    MomentumObserver::new(model.clone(), side, InputLevel::Torque, &opts).unwrap()
}

/// Residuals of every sample of `log` (torque input).
fn residuals(obs: &mut MomentumObserver, log: &Log) -> Vec<Vec<f64>> {
    obs.reset();
    (0..log.t.len())
        .map(|k| {
            obs.step(log.t[k], &log.q[k], &log.qd[k], &log.tau[k])
                .unwrap();
            obs.residual().to_vec()
        })
        .collect()
}

fn no_ext(n: usize) -> impl Fn(f64) -> Vec<f64> {
    move |_| vec![0.0; n]
}

#[test]
fn without_external_torque_the_residual_stays_at_the_integration_error() {
    for model in arms() {
        let n = model.dof();
        let mut w = World::new(&model, world_joint_side(n));
        let log = w.run(&start(n), 1.0, 1e-3, &no_ext(n));
        let mut obs = observer(&model, world_joint_side(n), 50.0);
        let r = residuals(&mut obs, &log);
        let tau_max = log
            .tau
            .iter()
            .flatten()
            .fold(0.0f64, |a, &b| a.max(b.abs()));
        let r_max = r.iter().flatten().fold(0.0f64, |a, &b| a.max(b.abs()));
        eprintln!(
            "{}: fault-free max |r| {r_max:.3e} N·m, max |τ| {tau_max:.3} N·m",
            model.name()
        );
        // The trapezoid rule on β over 1 ms with τ varying at a few Hz: seen 4e-6 to 7e-6 of τ.
        assert!(
            r_max < 2e-5 * tau_max,
            "{}: max |r| {r_max} for max |τ| {tau_max}",
            model.name()
        );
    }
}

/// r_j(t) = τ_e·(1 − e^(−K(t − t₀))) on joint j, ≈ 0 elsewhere, for onset t₀ on a sample.
fn check_step_response(model: &Arc<Model>, j: usize, tau_e: f64, k: f64, dt: f64, tol: f64) {
    let n = model.dof();
    let t0 = 0.2;
    let ext = move |t: f64| {
        let mut e = vec![0.0; n];
        if t >= t0 - 1e-12 {
            e[j] = tau_e;
        }
        e
    };
    let mut w = World::new(model, world_joint_side(n));
    let log = w.run(&start(n), 0.2 + 6.0 / k, dt, &ext);
    let mut obs = observer(model, world_joint_side(n), k);
    let r = residuals(&mut obs, &log);
    for (i, t) in log.t.iter().enumerate() {
        let want = if *t < t0 - 1e-9 {
            0.0
        } else {
            tau_e * (1.0 - (-k * (t - t0)).exp())
        };
        for c in 0..n {
            let expect = if c == j { want } else { 0.0 };
            let err = (r[i][c] - expect).abs();
            assert!(
                err < tol * tau_e.abs(),
                "{} joint {c} at t = {t}: r = {} vs {expect} (K = {k}, dt = {dt})",
                model.name(),
                r[i][c]
            );
        }
    }
}

#[test]
fn a_constant_external_torque_is_tracked_with_time_constant_one_over_k() {
    for model in arms() {
        let n = model.dof();
        check_step_response(&model, n - 2, 3.0, 50.0, 1e-3, 2e-3);
    }
    // The exact discretisation holds for K·dt = 0.4, where forward Euler would be 20 % off
    // in its pole (1 − K·dt vs e^(−K·dt)); the trapezoid error of β grows as dt².
    check_step_response(&arm("robots/panda.json"), 1, -2.0, 100.0, 4e-3, 1e-2);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(8))]
    #[test]
    fn step_response_on_seeded_joints_gains_and_magnitudes(
        j in 0usize..7, tau_e in 0.5..5.0f64, k in 20.0..120.0f64, neg in any::<bool>()
    ) {
        let tau_e = if neg { -tau_e } else { tau_e };
        check_step_response(&arm("robots/panda.json"), j, tau_e, k, 1e-3, 2e-3);
    }
}

/// Thresholds at `frac` of the fault size on torque channels and 1e-4 rad on encoders.
fn monitor(model: &Arc<Model>, torque_h: f64, enc_h: f64, persistence: usize) -> MomentumMonitor {
    let n = model.dof();
    let mut h = vec![torque_h; n];
    h.extend(vec![enc_h; n]);
    MomentumMonitor::new(observer(model, world_joint_side(n), 50.0), &h, persistence).unwrap()
}

#[test]
fn the_monitor_isolates_the_joint_at_the_analytic_time() {
    let model = arm("robots/ur5.json");
    let n = model.dof();
    for j in 0..n {
        let (t0, tau_e, h) = (0.3, 4.0, 1.0);
        let ext = move |t: f64| {
            let mut e = vec![0.0; n];
            if t >= t0 - 1e-12 {
                e[j] = tau_e;
            }
            e
        };
        let log = World::new(&model, world_joint_side(n)).run(&start(n), 0.5, 1e-3, &ext);
        let mut mon = monitor(&model, h, 1e-4, 3);
        let mut first = None;
        for k in 0..log.t.len() {
            let d = mon
                .step(log.t[k], &log.q[k], &log.qd[k], &log.tau[k])
                .unwrap();
            if let (None, Some(a)) = (first, d.raised) {
                first = Some(a);
            }
        }
        let a = first.expect("an alarm");
        assert_eq!((a.joint, a.channel), (j, MomentumChannel::Torque));
        // |r| > h first at t₀ − ln(1 − h/τ_e)/K, then 2 more samples of persistence.
        let cross = t0 - (1.0 - h / tau_e).ln() / 50.0;
        let expect = (cross / 1e-3).ceil() * 1e-3 + 2e-3;
        assert!(
            (a.time - expect).abs() < 1.5e-3,
            "joint {j}: alarm at {} vs {expect}",
            a.time
        );
        assert_eq!(mon.first_alarm().unwrap().joint, j);
    }
}

#[test]
fn an_encoder_offset_raises_the_encoder_channel_of_its_joint() {
    let model = arm("robots/panda.json");
    let n = model.dof();
    let mut log = World::new(&model, world_joint_side(n)).run(&start(n), 0.5, 1e-3, &no_ext(n));
    let (j, t1, offset) = (4, 0.25, 2e-3);
    for k in 0..log.t.len() {
        if log.t[k] >= t1 {
            log.q[k][j] += offset;
        }
    }
    let mut mon = monitor(&model, 5.0, 5e-4, 1);
    let mut first = None;
    for k in 0..log.t.len() {
        let d = mon
            .step(log.t[k], &log.q[k], &log.qd[k], &log.tau[k])
            .unwrap();
        first = first.or(d.raised);
        if log.t[k] < t1 {
            assert!(!d.alarm_up, "alarm before the offset at {}", log.t[k]);
        }
    }
    let a = first.expect("an alarm");
    assert_eq!((a.joint, a.channel), (j, MomentumChannel::Encoder));
    assert!((a.time - t1).abs() < 1e-9);
    assert!((a.ratio - offset / 5e-4).abs() < 0.01 * offset / 5e-4);
}

#[test]
fn current_and_voltage_inputs_give_the_torque_residual() {
    // Current: τ = k·i with the torque model's drive gains.
    let model = arm("robots/panda.json");
    let n = model.dof();
    let ext = move |t: f64| vec![if t > 0.1 { 1.0 } else { 0.0 }; n];
    let log = World::new(&model, world_joint_side(n)).run(&start(n), 0.3, 1e-3, &ext);
    let gains: Vec<f64> = (0..n).map(|j| 2.0 + j as f64).collect();
    let side = world_joint_side(n).with_drive_gains(&gains).unwrap();
    let opts = MomentumOptions::uniform(n, 50.0);
    let mut by_i = MomentumObserver::new(model.clone(), side, InputLevel::Current, &opts).unwrap();
    let mut by_tau = observer(&model, world_joint_side(n), 50.0);
    for k in 0..log.t.len() {
        let i: Vec<f64> = (0..n).map(|j| log.tau[k][j] / gains[j]).collect();
        by_i.step(log.t[k], &log.q[k], &log.qd[k], &i).unwrap();
        by_tau
            .step(log.t[k], &log.q[k], &log.qd[k], &log.tau[k])
            .unwrap();
        for j in 0..n {
            assert!((by_i.residual()[j] - by_tau.residual()[j]).abs() < 1e-9);
        }
    }
    // A current input without drive gains is refused, naming the joint.
    let e = MomentumObserver::new(
        model.clone(),
        world_joint_side(n),
        InputLevel::Current,
        &opts,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("joint 1") && e.contains("drive gain"), "{e}");
    // Voltage: τ = N·Kc·K·v (the paper's actuated arm), within the amplifier's range.
    let paper = arm("sirts.json");
    let n = paper.dof();
    let side = TorqueModel::from_actuators(&paper).unwrap();
    let log = World::new(&paper, side.clone()).run(&start(n), 0.2, 1e-3, &no_ext(n));
    let o5 = MomentumOptions::uniform(n, 50.0);
    let mut by_v =
        MomentumObserver::new(paper.clone(), side.clone(), InputLevel::Voltage, &o5).unwrap();
    let mut by_tau = MomentumObserver::new(paper.clone(), side, InputLevel::Torque, &o5).unwrap();
    for k in 0..log.t.len() {
        let v: Vec<f64> = (0..n)
            .map(|j| log.tau[k][j] / paper.input_gain()[j])
            .collect();
        if v.iter()
            .zip(paper.voltage_limit().iter())
            .any(|(v, l)| v.abs() > *l)
        {
            continue;
        }
        by_v.step(log.t[k], &log.q[k], &log.qd[k], &v).unwrap();
        by_tau
            .step(log.t[k], &log.q[k], &log.qd[k], &log.tau[k])
            .unwrap();
        for j in 0..n {
            assert!((by_v.residual()[j] - by_tau.residual()[j]).abs() < 1e-9);
        }
    }
    // A voltage input on a robot without actuators is refused.
    let ur5 = arm("robots/ur5.json");
    let o6 = MomentumOptions::uniform(6, 50.0);
    assert!(MomentumObserver::new(ur5, TorqueModel::rigid(6), InputLevel::Voltage, &o6).is_err());
}

#[test]
fn bad_samples_are_refused_and_lose_nothing() {
    let model = arm("robots/ur5.json");
    let mut obs = observer(&model, world_joint_side(6), 50.0);
    let z = [0.0; 6];
    obs.step(0.0, &z, &z, &z).unwrap();
    let mut nan = z;
    nan[3] = f64::NAN;
    let e = obs.step(0.001, &nan, &z, &z).unwrap_err().to_string();
    assert!(e.contains("q") && e.contains("3"), "{e}");
    let e = obs.step(0.0, &z, &z, &z).unwrap_err().to_string();
    assert!(e.contains("not after"), "{e}");
    assert!(obs.step(0.001, &z[..5], &z, &z).is_err());
    // The refused samples left the state as it was: the next good one steps from t = 0.
    obs.step(0.001, &z, &z, &z).unwrap();
    assert!(obs.residual().iter().all(|r| r.is_finite()));
    let bad = MomentumOptions::uniform(6, 0.0);
    assert!(MomentumObserver::new(model, TorqueModel::rigid(6), InputLevel::Torque, &bad).is_err());
}

/// A log as an ftarm-log table (torque input), with seeded white noise on q̇ and τ.
fn table(model: &Model, log: &Log, noise_seed: Option<u64>) -> Table {
    let n = model.dof();
    let names: Vec<String> = model.joint_names().to_vec();
    let mut b = Builder::new(
        Path::new("sim"),
        "t",
        names,
        true,
        Some(InputKind::Torque),
        Budget::default(),
    );
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(noise_seed.unwrap_or(0));
    let amp = if noise_seed.is_some() { 1.0 } else { 0.0 };
    for k in 0..log.t.len() {
        let mut row = Row::sized(n, true, true);
        row.t = log.t[k];
        for j in 0..n {
            row.q[j] = log.q[k][j];
            row.qd[j] = log.qd[k][j] + amp * 1e-3 * (rng.random::<f64>() - 0.5);
            row.input[j] = log.tau[k][j] + amp * 0.05 * (rng.random::<f64>() - 0.5);
        }
        b.push(&|| format!("sample {k}"), &row).unwrap();
    }
    b.finish().unwrap()
}

#[test]
fn calibrated_thresholds_hold_on_another_log_and_name_a_joint_the_model_misses() {
    let model = arm("robots/ur5.json");
    let n = model.dof();
    // Joint 3 of this world has a large sigmoid friction (15 N·m), that a wrong model lacks.
    let strong = JointFriction {
        viscous: 0.2,
        sigmoid: Some([15.0, 5.0, 0.04]),
        ..Default::default()
    };
    let world = world_joint_side(n).with_friction(2, strong);
    let mut w = World::new(&model, world.clone());
    let a = table(&model, &w.run(&start(n), 4.0, 1e-3, &no_ext(n)), Some(1));
    let b = table(&model, &w.run(&start(n), 4.0, 1e-3, &no_ext(n)), Some(2));
    let c = table(&model, &w.run(&start(n), 2.0, 1e-3, &no_ext(n)), Some(3));
    let topts = ThresholdOptions::default();
    let mut obs = observer(&model, world.clone(), 50.0);
    let th = calibrate_on_tables(&[&a, &b], &mut obs, &topts).unwrap();
    let report = th.report.as_ref().unwrap();
    assert!(report.bad_joints.is_empty(), "{:?}", report.lines());
    assert!((report.hours - 8.0 / 3600.0).abs() < 1e-6);
    // Another fault-free log of the same world: no alarm.
    let mut mon = MomentumMonitor::new(obs.clone(), &th.channels(), th.persistence).unwrap();
    let s = replay(&c, &mut mon, &mut |_| {}).unwrap();
    assert!(s.alarms.is_empty(), "{:?}", s.alarms);
    assert_eq!(s.samples, c.len());
    // The quantile method: 1 alarm/h in 0.1 s blocks is the 1 − 2.8e-5 quantile, beyond 78
    // blocks (39 complete per 4 s log): capped at the largest maximum, times 1 + margin; the Gumbel threshold is never
    // below that.
    let q = ThresholdOptions {
        method: ThresholdMethod::Quantile,
        ..topts.clone()
    };
    let thq = calibrate_on_tables(&[&a, &b], &mut obs, &q).unwrap();
    let rq = thq.report.as_ref().unwrap();
    for j in 0..n {
        let f = &rq.joints[j].torque;
        assert!(f.quantile_capped && f.blocks == 78, "{f:?}");
        assert!((thq.torque[j] - 1.1 * f.max_block).abs() < 1e-12 * thq.torque[j]);
        assert!(th.torque[j] >= thq.torque[j]);
        eprintln!(
            "joint {}: Gumbel {:.4} N·m, quantile {:.4} N·m",
            j + 1,
            th.torque[j],
            thq.torque[j]
        );
    }
    // A model without joint 3's friction: joint 3 is named, with its share of the torque.
    let side = world.with_friction(2, JointFriction::default());
    let mut wrong = observer(&model, side, 50.0);
    let th2 = calibrate_on_tables(&[&a, &b], &mut wrong, &topts).unwrap();
    let r2 = th2.report.as_ref().unwrap();
    eprintln!("{:?}", r2.lines());
    assert_eq!(r2.bad_joints, vec![2], "{:?}", r2.lines());
    assert!(
        r2.lines()[0].starts_with("joint 3 (elbow_joint) fits badly"),
        "{}",
        r2.lines()[0]
    );
    assert!(th2.torque[2] > 5.0 * th.torque[2]);
    // The thresholds file round-trips.
    let dir = std::env::temp_dir().join(format!("ftarm-thresholds-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("t.json");
    th2.write(&path).unwrap();
    assert_eq!(MomentumThresholds::read(&path).unwrap(), th2);
    std::fs::write(&path, "{\"joints\": []}").unwrap();
    let e = MomentumThresholds::read(&path).unwrap_err().to_string();
    assert!(e.contains("t.json"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn replay_gives_the_alarms_of_stepping_and_refuses_a_mismatched_table() {
    let model = arm("robots/ur5.json");
    let n = model.dof();
    let ext = move |t: f64| {
        let mut e = vec![0.0; n];
        if t >= 0.3 {
            e[1] = -3.0;
        }
        e
    };
    let log = World::new(&model, world_joint_side(n)).run(&start(n), 0.5, 1e-3, &ext);
    let tab = table(&model, &log, None);
    let mut mon = monitor(&model, 1.0, 1e-4, 3);
    let mut rows = 0;
    let s = replay(&tab, &mut mon, &mut |x| {
        rows += 1;
        assert_eq!(x.residual.len(), n);
    })
    .unwrap();
    assert_eq!(rows, log.t.len());
    assert_eq!(s.alarms[0].joint, 1);
    let mut direct = monitor(&model, 1.0, 1e-4, 3);
    for k in 0..log.t.len() {
        direct
            .step(log.t[k], &log.q[k], &log.qd[k], &log.tau[k])
            .unwrap();
    }
    assert_eq!(direct.first_alarm().unwrap().time, s.alarms[0].time);
    assert!(s.peak_torque_ratio[1] > 2.5);
    // Joints in another order than the model's are refused, naming both lists.
    let other = arm("sirts.json");
    let mut mon5 = monitor(&other, 1.0, 1e-4, 3);
    let e = replay(&tab, &mut mon5, &mut |_| {})
        .unwrap_err()
        .to_string();
    assert!(e.contains("shoulder_pan_joint"), "{e}");
}

#[test]
fn an_encoder_offset_in_a_seeded_noisy_log_still_isolates() {
    let model = arm("robots/panda.json");
    let n = model.dof();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let j = rng.random_range(0..n);
    let mut log = World::new(&model, world_joint_side(n)).run(&start(n), 0.4, 1e-3, &no_ext(n));
    for k in 0..log.t.len() {
        if log.t[k] >= 0.2 {
            log.q[k][j] += 1e-3;
        }
    }
    let mut mon = monitor(&model, 5.0, 3e-4, 1);
    let mut first = None;
    for k in 0..log.t.len() {
        first = first.or(mon
            .step(log.t[k], &log.q[k], &log.qd[k], &log.tau[k])
            .unwrap()
            .raised);
    }
    assert_eq!(
        first.map(|a| (a.joint, a.channel)),
        Some((j, MomentumChannel::Encoder))
    );
}

/// The payload part of the momentum monitor's adaptive bound at rest is the payload's gravity
/// torque, ∂(V_with − V_without)/∂θ by central differences of the dynamics crate's potential
/// energy on the two arms (the bound's filter run to its steady state), on the UR5 at seeded
/// random postures; and the stated uncertainty is refused by name when it is not one.
#[test]
fn payload_bound_at_rest_is_the_payloads_gravity_torque() {
    use ftarm_dynamics::potential_energy;
    use ftarm_fdi::{MomentumBound, MomentumUncertainty, PayloadBound};
    use rand::SeedableRng;
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/robots/");
    let robot = ftarm_kinematics::Robot::from_file(format!("{dir}ur5.json")).unwrap();
    let n = robot.dof();
    let p = PayloadBound {
        mass_kg: 2.0,
        offset_m: [0.01, -0.02, 0.10],
        radius_m: 0.04,
    };
    let unc = MomentumUncertainty {
        payload: Some(p),
        ..Default::default()
    };
    let nominal = Model::new(&robot).unwrap();
    let mut file = robot.description().clone();
    {
        // The payload folded by hand: a point mass only changes mass and first moment, which
        // is all the potential energy sees.
        let l = file.joints.last_mut().unwrap().link.as_mut().unwrap();
        let m = l.mass + p.mass_kg;
        for k in 0..3 {
            l.com[k] = (l.com[k] * l.mass + p.offset_m[k] * p.mass_kg) / m;
        }
        l.mass = m;
    }
    let heavy = Model::new(&ftarm_kinematics::Robot::new(file).unwrap()).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(23);
    for _ in 0..5 {
        let q: Vec<f64> = (0..n).map(|_| rng.random_range(-2.5..2.5)).collect();
        let mut bound = MomentumBound::new(&robot, &unc, &vec![50.0; n]).unwrap();
        let zero = vec![0.0; n];
        for k in 0..2000 {
            bound.step(k as f64 * 1e-3, &q, &zero);
        }
        for j in 0..n {
            let h = 1e-6;
            let dv = |s: f64| {
                let mut x = q.clone();
                x[j] += s;
                potential_energy(&heavy, &x) - potential_energy(&nominal, &x)
            };
            let tau = (dv(h) - dv(-h)) / (2.0 * h);
            let b = bound.beta()[j];
            assert!(
                (b - tau.abs()).abs() < 1e-6 * (1.0 + tau.abs()),
                "joint {j}: β {b}, |∂V/∂θ| {}",
                tau.abs()
            );
        }
    }
    for (unc, field) in [
        (
            MomentumUncertainty {
                coulomb_nm: vec![0.1; n + 1],
                ..Default::default()
            },
            "coulomb_nm",
        ),
        (
            MomentumUncertainty {
                viscous_nms: vec![-0.1; n],
                ..Default::default()
            },
            "viscous_nms",
        ),
        (
            MomentumUncertainty {
                payload: Some(PayloadBound { mass_kg: -1.0, ..p }),
                ..Default::default()
            },
            "mass_kg",
        ),
        (
            MomentumUncertainty {
                payload: Some(PayloadBound {
                    offset_m: [f64::NAN, 0.0, 0.0],
                    ..p
                }),
                ..Default::default()
            },
            "offset_m",
        ),
    ] {
        let e = MomentumBound::new(&robot, &unc, &vec![50.0; n])
            .unwrap_err()
            .to_string();
        assert!(e.contains(field), "{e}");
    }
}
