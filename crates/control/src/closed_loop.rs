//! The closed loop on the nonlinear simulated arm: controller + observer driving the dynamics
//! crate's [`SimulatedArm`] (Fig. 6 of the paper without the detection stage).
//!
//! One tick at time t_k, period T:
//!
//! ```text
//! y_k        = encoders(θ(t_k))                                 (quantised, sensor faults)
//! x̂[k|k]     = x̂[k|k−1] + L_c·(y_k − θe − C·x̂[k|k−1])            (observer correction)
//! v_k        = v_e − K·x̂[k|k] − K_i·z_k                          (state feedback)
//! v_k^sat    = clamp(v_k, ±v_max)                                 (what the amplifier delivers)
//! arm        ← advance over [t_k, t_k + T] holding v_k           (ZOH; the arm saturates too)
//! x̂[k+1|k]   = Φ·x̂[k|k] + Γ·(v_k^sat − v_e) + Γ_y·(y_k − θe)     (observer prediction)
//! z_{k+1}    = z_k + T·(y_k − θe)   for joints within the band whose amplifier is not
//!                                    saturated                      (integral action, optional)
//! ```
//!
//! The observer is fed the saturated command — the voltage actually applied as far as the
//! controller can know it. Under an amplifier fault the arm applies something else
//! ([`Tick::v_applied`]); that mismatch is what the residual r = y − θ̂ detects (§4.3).
//!
//! Two implementations ([`Implementation`]): the digital one (period 1 ms by default, the exact
//! discrete observer) and the continuous one (the continuous observer and controller sampled
//! at a fine step, 0.1 ms by default).

use crate::design::Design;
use crate::error::{ControlError, Result};
use crate::linalg::check_vector;
use crate::observer::{DiscreteObserver, ObserverState};
use ftarm_dynamics::{FaultSet, SimOptions, SimulatedArm};
use nalgebra::{DMatrix, DVector};
use serde::Serialize;
use std::sync::Arc;

/// Default step of the continuous implementation [s].
pub const DEFAULT_CONTINUOUS_STEP: f64 = 1e-4;

/// How the controller and observer are implemented.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Implementation {
    /// Digital, at the design's period (default 1 ms): exact discrete observer.
    #[default]
    Discrete,
    /// The continuous observer and controller, sampled at `step` [s] (inputs held over it).
    Continuous {
        /// Step [s].
        step: f64,
    },
}

/// Options of a closed-loop run.
#[derive(Debug, Clone, PartialEq)]
pub struct LoopOptions {
    /// Digital or continuous. Default digital.
    pub implementation: Implementation,
    /// The simulated arm's options. Default: the dynamics crate's defaults (Karnopp stick–slip
    /// Coulomb friction, RK4) with encoder quantisation on.
    pub sim: SimOptions,
    /// Faults injected into the simulated arm. Default none.
    pub faults: FaultSet,
}

impl Default for LoopOptions {
    fn default() -> Self {
        Self {
            implementation: Implementation::Discrete,
            sim: SimOptions {
                quantize_encoders: true,
                ..SimOptions::default()
            },
            faults: FaultSet::new(),
        }
    }
}

/// What one tick saw and did (absolute coordinates unless said otherwise).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Tick {
    /// Tick index k.
    pub k: u64,
    /// Time t_k [s].
    pub t: f64,
    /// True joint angles θ(t_k) [rad].
    pub q: DVector<f64>,
    /// True joint speeds θ̇(t_k) [rad/s].
    pub qd: DVector<f64>,
    /// Measured angles y_k [rad].
    pub y: DVector<f64>,
    /// Estimated angles θ̂ = θe + x̂1[k|k] [rad].
    pub theta_hat: DVector<f64>,
    /// Estimated speeds θ̂̇ = x̂2[k|k] [rad/s].
    pub theta_hat_dot: DVector<f64>,
    /// Residual r = y_k − θ̂[k|k−1] (the innovation, before the correction) [rad].
    pub residual: DVector<f64>,
    /// Commanded voltage v_k [V].
    pub v_command: DVector<f64>,
    /// Saturated command, fed to the observer [V].
    pub v_saturated: DVector<f64>,
    /// Voltage the amplifiers actually applied over [t_k, t_k + T] [V] (after saturation and
    /// faults, as the simulated arm reports it).
    pub v_applied: DVector<f64>,
    /// Integral state z_k [rad·s] (zero without integral action).
    pub z: DVector<f64>,
}

impl Tick {
    fn new(n: usize) -> Self {
        let z = || DVector::zeros(n);
        Self {
            k: 0,
            t: 0.0,
            q: z(),
            qd: z(),
            y: z(),
            theta_hat: z(),
            theta_hat_dot: z(),
            residual: z(),
            v_command: z(),
            v_saturated: z(),
            v_applied: z(),
            z: z(),
        }
    }
}

/// Recorded ticks, row by row.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Series {
    /// Times [s].
    pub t: Vec<f64>,
    /// True θ [rad].
    pub q: Vec<Vec<f64>>,
    /// True θ̇ [rad/s].
    pub qd: Vec<Vec<f64>>,
    /// Measured y [rad].
    pub y: Vec<Vec<f64>>,
    /// Estimated θ̂ [rad].
    pub theta_hat: Vec<Vec<f64>>,
    /// Estimated θ̂̇ [rad/s].
    pub theta_hat_dot: Vec<Vec<f64>>,
    /// Residual y − θ̂[k|k−1] [rad].
    pub residual: Vec<Vec<f64>>,
    /// Commanded v [V].
    pub v_command: Vec<Vec<f64>>,
    /// Applied v [V].
    pub v_applied: Vec<Vec<f64>>,
}

impl Series {
    fn push(&mut self, t: &Tick) {
        let v = |x: &DVector<f64>| x.as_slice().to_vec();
        self.t.push(t.t);
        self.q.push(v(&t.q));
        self.qd.push(v(&t.qd));
        self.y.push(v(&t.y));
        self.theta_hat.push(v(&t.theta_hat));
        self.theta_hat_dot.push(v(&t.theta_hat_dot));
        self.residual.push(v(&t.residual));
        self.v_command.push(v(&t.v_command));
        self.v_applied.push(v(&t.v_applied));
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}

/// The digital controller: observer + state feedback (+ integral action), in deviation
/// coordinates around the operating point. One [`Controller::update`] per sample: correction
/// with y_k, the command v_k, its saturation, and the prediction fed with the saturated command.
/// Allocates nothing after construction.
#[derive(Debug, Clone)]
pub struct Controller {
    design: Arc<Design>,
    observer: DiscreteObserver,
    state: ObserverState,
    k: DMatrix<f64>,
    k_i: Option<DMatrix<f64>>,
    band: f64,
    dt: f64,
    z: DVector<f64>,
    y_dev: DVector<f64>,
    v_dev: DVector<f64>,
    iz: DVector<f64>,
    v_command: DVector<f64>,
    v_saturated: DVector<f64>,
    /// The reference being tracked ([`Controller::set_reference`]); `None`: regulation to θe.
    reference: Option<Reference>,
}

/// A moving set point in the controller's deviation coordinates: x_r = (θr − θe, θ̇r) and the
/// feed-forward voltage offset v_ff − v_e.
#[derive(Debug, Clone)]
struct Reference {
    x: DVector<f64>,
    v_ff: DVector<f64>,
}

impl Controller {
    /// A controller for `design`, implemented as `implementation`, with the observer started at
    /// the first measurement `y0` [rad] and zero speed.
    pub fn new(
        design: impl Into<Arc<Design>>,
        implementation: Implementation,
        y0: &[f64],
    ) -> Result<Self> {
        let design: Arc<Design> = design.into();
        let n = design.dof();
        check_vector("y0", y0, n)?;
        let (observer, dt) = match implementation {
            Implementation::Discrete => {
                (design.digital.observer.clone(), design.digital.observer.dt)
            }
            Implementation::Continuous { step } => {
                if !(step.is_finite() && step > 0.0) {
                    return Err(ControlError::InvalidOption {
                        name: "implementation.step".to_owned(),
                        reason: format!("{step} s is not a positive number"),
                    });
                }
                (
                    DiscreteObserver::from_continuous(&design.continuous_observer(), step)?,
                    step,
                )
            }
        };
        let mut x0 = DVector::zeros(2 * n);
        for i in 0..n {
            x0[i] = y0[i] - design.op.q_e[i];
        }
        // The digital loop runs the gain designed for the sampled system (LQR: the DARE's);
        // the continuous implementation the continuous one.
        let k = match implementation {
            Implementation::Discrete => design.k_digital(),
            Implementation::Continuous { .. } => design.k(),
        };
        Ok(Self {
            k,
            k_i: design.k_i(),
            band: design.integral.as_ref().map_or(0.0, |i| i.band),
            state: ObserverState::new(x0, n),
            observer,
            dt,
            z: DVector::zeros(n),
            y_dev: DVector::zeros(n),
            v_dev: DVector::zeros(n),
            iz: DVector::zeros(n),
            v_command: DVector::zeros(n),
            v_saturated: DVector::zeros(n),
            reference: None,
            design,
        })
    }

    /// Tracks the set point θr [rad] moving at θ̇r [rad/s] with the feed-forward voltage
    /// `v_ff` [V] from the next [`Controller::update`] on: v = v_ff − K·(x̂ − x_r) (− K_i·z, z
    /// integrating y − θr), the usual two-degree-of-freedom tracking law around the design's
    /// linearisation (Åström & Murray, *Feedback Systems*, 2008, §7.5: feedforward from the
    /// reference's model inverse, feedback on the error). `v_ff` is the voltage the model needs
    /// to follow the reference (its inverse dynamics over N·Kc·K); at θr = θe, θ̇r = 0, v_ff = v_e
    /// the law is the regulator's. The observer is not told: it keeps predicting with the
    /// voltage actually applied. Errors on a wrong length or a non-finite value.
    pub fn set_reference(&mut self, q_r: &[f64], qd_r: &[f64], v_ff: &[f64]) -> Result<()> {
        let n = self.k.nrows();
        for (what, v) in [("q_r", q_r), ("qd_r", qd_r), ("v_ff", v_ff)] {
            check_vector(what, v, n)?;
        }
        let op = &self.design.op;
        let r = self.reference.get_or_insert_with(|| Reference {
            x: DVector::zeros(2 * n),
            v_ff: DVector::zeros(n),
        });
        for i in 0..n {
            r.x[i] = q_r[i] - op.q_e[i];
            r.x[n + i] = qd_r[i];
            r.v_ff[i] = v_ff[i] - op.v_e[i];
        }
        Ok(())
    }

    /// One sample: takes the measured angles y_k [rad], returns the command v_k [V] (see the
    /// module docs for the order of operations). No allocation.
    #[track_caller]
    pub fn update(&mut self, y: &[f64]) -> &DVector<f64> {
        let n = self.k.nrows();
        assert_eq!(y.len(), n, "Controller::update: wrong measurement length");
        let op = &self.design.op;
        for i in 0..n {
            self.y_dev[i] = y[i] - op.q_e[i];
        }
        self.observer.correct(&mut self.state, &self.y_dev);
        // ṽ = −K x̂ − K_i z; with a reference, ṽ = (v_ff − v_e) − K (x̂ − x_r) − K_i z.
        self.v_dev.gemv(-1.0, &self.k, &self.state.post, 0.0);
        if let Some(r) = &self.reference {
            self.v_dev.gemv(1.0, &self.k, &r.x, 1.0);
            self.v_dev += &r.v_ff;
            for i in 0..n {
                // The integrator acts on the tracking error y − θr.
                self.y_dev[i] -= r.x[i];
            }
        }
        if let Some(ki) = &self.k_i {
            self.v_dev.gemv(-1.0, ki, &self.z, 1.0);
        }
        for i in 0..n {
            self.v_command[i] = op.v_e[i] + self.v_dev[i];
            self.v_saturated[i] = self.v_command[i].clamp(-op.v_limit[i], op.v_limit[i]);
            self.v_dev[i] = self.v_saturated[i] - op.v_e[i];
        }
        self.observer.predict(&mut self.state, &self.v_dev);
        if self.k_i.is_some() {
            for i in 0..n {
                // Conditional integration (Åström & Hägglund, *Advanced PID Control*, 2006,
                // §3.5): a joint integrates only inside the band and while its amplifier is
                // not saturated, so that a joint held off target against a saturated
                // amplifier (or by static friction beyond what the rail allows) does not wind
                // up its integrator.
                let saturated = self.v_saturated[i] != self.v_command[i];
                self.iz[i] = if self.y_dev[i].abs() < self.band && !saturated {
                    self.dt * self.y_dev[i]
                } else {
                    0.0
                };
            }
            self.z += &self.iz;
        }
        &self.v_command
    }

    /// The design in use.
    pub fn design(&self) -> &Design {
        &self.design
    }

    /// Sample period [s].
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The last command v_k [V].
    pub fn v_command(&self) -> &DVector<f64> {
        &self.v_command
    }

    /// The last command after saturation, fed to the observer [V].
    pub fn v_saturated(&self) -> &DVector<f64> {
        &self.v_saturated
    }

    /// The observer state (deviation coordinates): x̂[k|k] in `post`, x̂[k+1|k] in `prior`, the
    /// last residual y_k − θ̂[k|k−1] in `innovation`.
    pub fn observer_state(&self) -> &ObserverState {
        &self.state
    }

    /// The integral state z_k [rad·s] (zero without integral action).
    pub fn z(&self) -> &DVector<f64> {
        &self.z
    }
}

/// The controller + observer + simulated arm, advanced tick by tick.
#[derive(Debug, Clone)]
pub struct ClosedLoop {
    controller: Controller,
    arm: SimulatedArm,
    tick: Tick,
    count: u64,
}

impl ClosedLoop {
    /// A closed loop starting from rest at `q0` [rad], observer initialised at the first
    /// measurement with zero speed.
    pub fn new(
        design: impl Into<Arc<Design>>,
        model: Arc<ftarm_dynamics::Model>,
        q0: &[f64],
        opts: &LoopOptions,
    ) -> Result<Self> {
        let design: Arc<Design> = design.into();
        let n = design.dof();
        if model.dof() != n {
            return Err(ControlError::Dimension {
                what: "model".to_owned(),
                expected_rows: n,
                expected_cols: 1,
                rows: model.dof(),
                cols: 1,
            });
        }
        let mut arm = SimulatedArm::new(model, q0, &vec![0.0; n], opts.faults.clone(), opts.sim)?;
        let mut y = vec![0.0; n];
        arm.measured_q_into(&mut y);
        Ok(Self {
            controller: Controller::new(design, opts.implementation, &y)?,
            arm,
            tick: Tick::new(n),
            count: 0,
        })
    }

    /// The design in use.
    pub fn design(&self) -> &Design {
        self.controller.design()
    }

    /// The controller (observer state, integral state, last commands).
    pub fn controller(&self) -> &Controller {
        &self.controller
    }

    /// The simulated arm (true state, faults, …).
    pub fn arm(&self) -> &SimulatedArm {
        &self.arm
    }

    /// The simulated arm, mutable (e.g. to add a fault during a run).
    pub fn arm_mut(&mut self) -> &mut SimulatedArm {
        &mut self.arm
    }

    /// The tick period [s].
    pub fn dt(&self) -> f64 {
        self.controller.dt()
    }

    /// Current time (the start of the next tick) [s].
    pub fn t(&self) -> f64 {
        self.arm.t()
    }

    /// The last tick.
    pub fn last(&self) -> &Tick {
        &self.tick
    }

    /// One tick (see the module docs); returns what it saw and did. The controller side
    /// allocates nothing.
    pub fn tick(&mut self) -> Result<&Tick> {
        let n = self.tick.q.len();
        let tk = &mut self.tick;
        tk.k = self.count;
        tk.t = self.arm.t();
        tk.q.copy_from_slice(self.arm.q());
        tk.qd.copy_from_slice(self.arm.qd());
        self.arm.measured_q_into(tk.y.as_mut_slice());
        // The z used for v_k (before this sample's integration).
        tk.z.copy_from(self.controller.z());
        self.controller.update(tk.y.as_slice());
        let c = &self.controller;
        let st = c.observer_state();
        let q_e = &c.design().op.q_e;
        for i in 0..n {
            tk.theta_hat[i] = q_e[i] + st.post[i];
            tk.theta_hat_dot[i] = st.post[n + i];
        }
        tk.residual.copy_from(&st.innovation);
        tk.v_command.copy_from(c.v_command());
        tk.v_saturated.copy_from(c.v_saturated());
        self.arm.advance(tk.v_command.as_slice(), c.dt())?;
        tk.v_applied.copy_from_slice(self.arm.applied_voltage());
        self.count += 1;
        Ok(&self.tick)
    }

    /// Runs ticks until `duration` [s] has elapsed from the current time, recording every
    /// `record_every`-th tick (≥ 1).
    pub fn run(&mut self, duration: f64, record_every: usize) -> Result<Series> {
        if !(duration.is_finite() && duration >= 0.0) {
            return Err(ControlError::InvalidOption {
                name: "duration".to_owned(),
                reason: format!("{duration} s is not a non-negative number"),
            });
        }
        let every = record_every.max(1) as u64;
        let ticks = (duration / self.dt()).round() as u64;
        let mut s = Series::default();
        for _ in 0..ticks {
            let t = self.tick()?;
            if t.k % every == 0 {
                s.push(t);
            }
        }
        Ok(s)
    }
}
