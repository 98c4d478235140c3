//! The closed loop with the detection stage (Fig. 6 of the paper): the control crate's
//! controller and linear observer driving the simulated arm, plus the fault [`Monitor`].
//!
//! Each tick is `ftarm_control::ClosedLoop::tick` — the control crate's [`Controller`] fed by
//! the simulated arm's encoders (a test checks that both produce the same ticks without
//! noise) — with two additions: seeded white Gaussian noise on the encoder readings, which the
//! controller and the monitor both see, and the monitor. At tick k, period T:
//!
//! ```text
//! y_k   = encoders(θ(t_k)) + n_k                       (quantised, sensor faults, noise)
//! r_k   = y_k − θ̂[k|k−1]                               (the paper's residual, §4.3)
//! v_k   = v_e − K·x̂[k|k] (− K_i·z_k)                   (state feedback)
//! monitor ← (t_k, y_k, v_k)                            (fault-torque observer, decisions)
//! arm   ← advance over [t_k, t_k + T] holding v_k
//! x̂[k+1|k] = Φ·x̂[k|k] + Γ·(sat(v_k) − v_e) + Γ_y·(y_k − θe)
//! ```
//!
//! With the continuous implementation the tick is its fine step (0.1 ms by default) and the
//! monitor runs at that rate too, so that its zero-order-hold model of the input is exact.

use crate::campaign::NoiseOptions;
use crate::error::{Result, invalid, non_negative};
use crate::monitor::{Monitor, MonitorOptions, MonitorSample};
use crate::task::Task;
use ftarm_control::{Controller, Design, Implementation};
use ftarm_dynamics::{CoulombFriction, Data, FaultSet, Model, SimOptions, SimulatedArm, rnea};
use nalgebra::DVector;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use std::sync::Arc;

/// Options of a monitored closed-loop run.
#[derive(Debug, Clone, PartialEq)]
pub struct LoopOptions {
    /// Digital (the design's period) or continuous (a fine step). Default digital.
    pub implementation: Implementation,
    /// The simulated arm's options; its `quantize_encoders` is overridden by `noise.quantise`.
    /// Default: the dynamics crate's defaults (Karnopp stick–slip friction, RK4).
    pub sim: SimOptions,
    /// Faults injected into the simulated arm. Default none.
    pub faults: FaultSet,
    /// Encoder quantisation and Gaussian noise.
    pub noise: NoiseOptions,
    /// Seed of the Gaussian noise.
    pub noise_seed: u64,
}

impl Default for LoopOptions {
    fn default() -> Self {
        Self {
            implementation: Implementation::Discrete,
            sim: SimOptions::default(),
            faults: FaultSet::new(),
            noise: NoiseOptions::default(),
            noise_seed: 0,
        }
    }
}

/// The true arm of a run when it is not the monitor's model ([`crate::uncertainty`]): the
/// simulated arm's model, friction law and noises. The controller and the monitor keep the
/// nominal model; they never see these.
#[derive(Debug, Clone)]
pub struct Plant {
    /// The true arm's model.
    pub model: Arc<Model>,
    /// The true Coulomb friction law, replacing `LoopOptions::sim`'s; `None`: that one.
    pub coulomb: Option<CoulombFriction>,
    /// The true encoders' white Gaussian noise σ [rad]; `None`: `LoopOptions::noise`'s.
    pub encoder_noise_std_rad: Option<f64>,
    /// White Gaussian motor-current noise σ [A], held over each tick (added to the commanded
    /// voltage as σ/K of the true amplifier gain K; drawn from its own random stream).
    pub current_noise_std_a: f64,
}

/// Random stream of the current noise (stream 0 is the encoder noise's).
const CURRENT_NOISE_STREAM: u64 = 1;

/// The current noise of a tick: the voltage-equivalent σ per joint, its generator, and the
/// drive voltages it makes.
#[derive(Debug, Clone)]
struct CurrentNoise {
    volt_std: DVector<f64>,
    rng: ChaCha8Rng,
    v_drive: DVector<f64>,
    v_limit: DVector<f64>,
}

/// What one tick saw and did (vectors of the arm's n joints).
#[derive(Debug, Clone, PartialEq)]
pub struct LoopTick {
    /// Tick index k.
    pub k: u64,
    /// Time t_k [s].
    pub t: f64,
    /// True joint angles θ(t_k) [rad].
    pub q: DVector<f64>,
    /// Measured angles y_k [rad].
    pub y: DVector<f64>,
    /// The control observer's estimate θ̂[k|k] [rad].
    pub theta_hat: DVector<f64>,
    /// The paper's residual r = y_k − θ̂[k|k−1] [rad] (§4.3).
    pub residual: DVector<f64>,
    /// Commanded voltages v_k [V].
    pub v_command: DVector<f64>,
    /// Voltages the amplifiers applied over the tick [V].
    pub v_applied: DVector<f64>,
    /// The true actuator fault torque over the tick: the motor torque the arm got minus the
    /// nominal N·Kc·K·sat(v_k) [N·m] (zero without an actuator fault; for validation only —
    /// the monitor never sees it).
    pub fault_torque: DVector<f64>,
    /// Distance of θ̂ to the operating point, ‖θ̂ − θe‖₂ [rad] (the schedule of adaptive
    /// rules).
    pub distance: f64,
    /// The monitor's output.
    pub monitor: MonitorSample,
}

impl LoopTick {
    fn zeros(n: usize) -> Self {
        let z = DVector::zeros(n);
        Self {
            k: 0,
            t: 0.0,
            q: z.clone(),
            y: z.clone(),
            theta_hat: z.clone(),
            residual: z.clone(),
            v_command: z.clone(),
            v_applied: z.clone(),
            fault_torque: z,
            distance: 0.0,
            monitor: MonitorSample::zeros(n),
        }
    }
}

/// Controller, linear observer, simulated arm and fault monitor; see the module docs. Sized at
/// run time on the model's joints; a tick allocates nothing (its [`LoopTick`] is kept in the
/// loop and lent out).
#[derive(Debug, Clone)]
pub struct MonitoredLoop {
    arm: SimulatedArm,
    controller: Controller,
    monitor: Monitor,
    dt: f64,
    noise: Option<Normal<f64>>,
    /// N·Kc·K [N·m/V].
    input_gain: DVector<f64>,
    rng: ChaCha8Rng,
    tick: LoopTick,
    count: u64,
    current: Option<CurrentNoise>,
    /// The monitor's (nominal) model: the controller's feed-forward is computed on it.
    model: Arc<Model>,
    task: Option<TaskRun>,
}

/// A task being followed: the reference of each tick and its feed-forward.
#[derive(Debug, Clone)]
struct TaskRun {
    task: Task,
    data: Data,
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    v: Vec<f64>,
}

impl MonitoredLoop {
    /// A monitored loop starting from rest at `q0` [rad]; both observers start at the first
    /// measurement with zero speed. The simulated arm is `model` ([`Self::with_plant`] for
    /// another true arm).
    pub fn new(
        design: impl Into<Arc<Design>>,
        model: Arc<Model>,
        q0: &[f64],
        opts: &LoopOptions,
        monitor: &MonitorOptions,
    ) -> Result<Self> {
        Self::with_plant(design, model, None, q0, opts, monitor)
    }

    /// [`Self::new`] with the simulated arm `plant` (`None`: `model`, bit for bit the loop of
    /// [`Self::new`]); the controller's design and the monitor use `model`.
    pub fn with_plant(
        design: impl Into<Arc<Design>>,
        model: Arc<Model>,
        plant: Option<&Plant>,
        q0: &[f64],
        opts: &LoopOptions,
        monitor: &MonitorOptions,
    ) -> Result<Self> {
        let design: Arc<Design> = design.into();
        let n = model.dof();
        if design.dof() != n {
            return Err(invalid(
                "design",
                format!("a {}-joint design for a {n}-joint model", design.dof()),
            ));
        }
        non_negative("noise.gaussian_std_rad", opts.noise.gaussian_std_rad)?;
        let truth = plant.map_or(&model, |p| &p.model).clone();
        if truth.dof() != n {
            return Err(invalid(
                "plant",
                format!("a {}-joint true arm for a {n}-joint model", truth.dof()),
            ));
        }
        let mut sim = SimOptions {
            quantize_encoders: opts.noise.quantise,
            ..opts.sim
        };
        if let Some(c) = plant.and_then(|p| p.coulomb) {
            sim.dynamics.coulomb = c;
        }
        let mut arm =
            SimulatedArm::new(truth.clone(), q0, &vec![0.0; n], opts.faults.clone(), sim)?;
        let encoder_std = plant
            .and_then(|p| p.encoder_noise_std_rad)
            .unwrap_or(opts.noise.gaussian_std_rad);
        non_negative("plant.encoder_noise_std_rad", encoder_std)?;
        let noise = (encoder_std > 0.0)
            .then(|| Normal::new(0.0, encoder_std).expect("std checked finite and > 0"));
        let mut rng = ChaCha8Rng::seed_from_u64(opts.noise_seed);
        let mut tick = LoopTick::zeros(n);
        arm.measured_q_into(tick.y.as_mut_slice());
        if let Some(d) = &noise {
            tick.y.iter_mut().for_each(|v| *v += d.sample(&mut rng));
        }
        let controller = Controller::new(design, opts.implementation, tick.y.as_slice())?;
        let dt = controller.dt();
        let mut mon = Monitor::new(&model, dt, &opts.noise, monitor)?;
        mon.reset(tick.y.as_slice(), &vec![0.0; n])?;
        // The first tick measures again: rewind the noise so that it reads the same sample.
        let rng = ChaCha8Rng::seed_from_u64(opts.noise_seed);
        let current = match plant {
            Some(p) => current_noise(p, opts.noise_seed)?,
            None => None,
        };
        Ok(Self {
            arm,
            controller,
            monitor: mon,
            dt,
            noise,
            input_gain: truth.input_gain().clone(),
            rng,
            tick,
            count: 0,
            current,
            model,
            task: None,
        })
    }

    /// Follows `task` from the next tick on ([`crate::task`]): at each tick the controller
    /// tracks the task's reference θr(t_k), θ̇r(t_k) with the feed-forward voltage of the
    /// nominal model, v_ff = (τ_RNEA(θr, θ̇r, θ̈r) + Ia·N²·θ̈r + N²·Fv·θ̇r) / (N·Kc·K) (eq. 1
    /// without the Coulomb term, which the feedback takes up). The monitor only listens, as
    /// before. Errors if the task's joints are not the arm's.
    pub fn set_task(&mut self, task: Task) -> Result<()> {
        let n = self.model.dof();
        if task.dof() != n {
            return Err(invalid(
                "task",
                format!("a {}-joint task for a {n}-joint arm", task.dof()),
            ));
        }
        self.model.check_actuated()?;
        self.task = Some(TaskRun {
            task,
            data: Data::new(&self.model),
            q: vec![0.0; n],
            qd: vec![0.0; n],
            qdd: vec![0.0; n],
            v: vec![0.0; n],
        });
        Ok(())
    }

    /// The task's reference and feed-forward at `t`, handed to the controller.
    fn follow(&mut self, t: f64) -> Result<()> {
        let Some(r) = &mut self.task else {
            return Ok(());
        };
        r.task.sample(t, &mut r.q, &mut r.qd, &mut r.qdd);
        let m = &self.model;
        let tau = rnea(m, &mut r.data, &r.q, &r.qd, &r.qdd);
        for j in 0..r.v.len() {
            let t = tau[j] + m.reflected_inertia()[j] * r.qdd[j] + m.viscous_joint()[j] * r.qd[j];
            r.v[j] = t / m.input_gain()[j];
        }
        self.controller.set_reference(&r.q, &r.qd, &r.v)?;
        Ok(())
    }

    /// The tick period [s].
    pub fn dt(&self) -> f64 {
        self.dt
    }
    /// Current time (the start of the next tick) [s].
    pub fn t(&self) -> f64 {
        self.arm.t()
    }
    /// The simulated arm.
    pub fn arm(&self) -> &SimulatedArm {
        &self.arm
    }
    /// The monitor.
    pub fn monitor(&self) -> &Monitor {
        &self.monitor
    }
    /// The design.
    pub fn design(&self) -> &Design {
        self.controller.design()
    }
    /// The last tick.
    pub fn last(&self) -> &LoopTick {
        &self.tick
    }

    /// One tick (see the module docs). Allocates nothing.
    pub fn tick(&mut self) -> Result<&LoopTick> {
        let n = self.input_gain.len();
        let tk = &mut self.tick;
        tk.k = self.count;
        tk.t = self.arm.t();
        tk.q.copy_from_slice(self.arm.q());
        self.arm.measured_q_into(tk.y.as_mut_slice());
        if let Some(d) = &self.noise {
            for v in tk.y.iter_mut() {
                *v += d.sample(&mut self.rng);
            }
        }
        let t = tk.t;
        self.follow(t)?;
        let tk = &mut self.tick;
        tk.v_command
            .copy_from(self.controller.update(tk.y.as_slice()));
        let st = self.controller.observer_state();
        let op = &self.controller.design().op;
        for i in 0..n {
            tk.theta_hat[i] = op.q_e[i] + st.post[i];
        }
        tk.residual.copy_from(&st.innovation);
        tk.distance = st.post.rows(0, n).norm();
        self.monitor.step_into(
            tk.t,
            tk.y.as_slice(),
            tk.v_command.as_slice(),
            tk.distance,
            &mut tk.monitor,
        )?;
        match &mut self.current {
            None => {
                self.arm.advance(tk.v_command.as_slice(), self.dt)?;
                let v_sat = self.controller.v_saturated();
                for i in 0..n {
                    tk.fault_torque[i] = self.arm.joint_torque()[i] - self.input_gain[i] * v_sat[i];
                }
            }
            Some(c) => {
                for i in 0..n {
                    let e: f64 = rand_distr::StandardNormal.sample(&mut c.rng);
                    c.v_drive[i] = tk.v_command[i] + c.volt_std[i] * e;
                }
                self.arm.advance(c.v_drive.as_slice(), self.dt)?;
                // The fault's torque alone: what the arm got minus what the healthy (true)
                // drive makes of the noisy voltage.
                for i in 0..n {
                    let v = c.v_drive[i].clamp(-c.v_limit[i], c.v_limit[i]);
                    tk.fault_torque[i] = self.arm.joint_torque()[i] - self.input_gain[i] * v;
                }
            }
        }
        tk.v_applied.copy_from_slice(self.arm.applied_voltage());
        self.count += 1;
        Ok(&self.tick)
    }
}

/// The current noise of `plant`, if it has any: σ_v = σ_i / K per joint, on its own stream.
fn current_noise(plant: &Plant, seed: u64) -> Result<Option<CurrentNoise>> {
    non_negative("plant.current_noise_std_a", plant.current_noise_std_a)?;
    if plant.current_noise_std_a == 0.0 {
        return Ok(None);
    }
    plant.model.check_actuated()?;
    let n = plant.model.dof();
    let volt_std = DVector::from_fn(n, |j, _| {
        let k = plant.model.actuator(j).map_or(1.0, |a| a.amplifier_gain);
        plant.current_noise_std_a / k
    });
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(CURRENT_NOISE_STREAM);
    Ok(Some(CurrentNoise {
        volt_std,
        rng,
        v_drive: DVector::zeros(n),
        v_limit: plant.model.voltage_limit().clone(),
    }))
}
