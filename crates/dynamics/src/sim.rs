//! The simulated arm: state, time, faults and integrator, advanced by a discrete controller
//! through [`SimulatedArm::advance`] (zero-order hold on the voltage), and [`simulate`] which
//! records a [`TimeSeries`].

use crate::derivative::{applied_voltage, state_derivative};
use crate::error::{DynamicsError, Result, check_vec};
use crate::fault::{Fault, FaultEffects, FaultKind, FaultSet};
use crate::friction::{CoulombFriction, DynamicsOptions};
use crate::integrate::{DormandPrince, Integrator, Rk4, StepStats};
use crate::kernel::{ldlt_in_place, ldlt_solve};
use crate::mass_matrix_actuated;
use crate::model::{Data, Model};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// The real-axis edge of classic RK4's stability region: a mode decaying at rate λ [1/s] is
/// integrated stably only with a step h ≤ 2.785/λ (Hairer & Wanner, Solving ODEs II, §IV.2).
pub const RK4_STABILITY_LIMIT: f64 = 2.785;

/// Options of a simulation.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimOptions {
    /// Friction treatment, stops, lock capacity.
    pub dynamics: DynamicsOptions,
    /// Integrator (default RK4 with substeps ≤ 0.5 ms).
    pub integrator: Integrator,
    /// Quantise [`SimulatedArm::measured_q`] to the encoder resolution 2π/(counts·N), rounding
    /// to the nearest count. Default off.
    pub quantize_encoders: bool,
}

impl SimOptions {
    /// Checks every tunable.
    pub fn validate(&self) -> Result<()> {
        self.dynamics.validate()?;
        self.integrator.validate()
    }
}

/// A simulated arm, driven step by step (see the crate docs for the API summary).
#[derive(Debug, Clone)]
pub struct SimulatedArm {
    model: Arc<Model>,
    data: Data,
    options: SimOptions,
    faults: FaultSet,
    effects: FaultEffects,
    sensor_effects: FaultEffects,
    x: Vec<f64>,
    t: f64,
    rk4: Rk4,
    dp: DormandPrince,
    was_locked: Vec<bool>,
    applied: Vec<f64>,
    motor_torque: Vec<f64>,
    reaction: Vec<Option<f64>>,
    xdot: Vec<f64>,
    stats: StepStats,
}

impl SimulatedArm {
    /// An arm at rest or moving, at t = 0, with `faults` scheduled.
    ///
    /// `q0` [rad], `qd0` [rad/s]. Errors on wrong lengths, non-finite values, invalid faults or
    /// options.
    pub fn new(
        model: impl Into<Arc<Model>>,
        q0: &[f64],
        qd0: &[f64],
        faults: FaultSet,
        options: SimOptions,
    ) -> Result<Self> {
        let model: Arc<Model> = model.into();
        model.check_actuated()?;
        let n = model.dof();
        check_vec("q0", q0, n)?;
        check_vec("qd0", qd0, n)?;
        faults.validate(n)?;
        options.validate()?;
        let mut x = Vec::with_capacity(2 * n);
        x.extend_from_slice(q0);
        x.extend_from_slice(qd0);
        let dp_opts = match options.integrator {
            Integrator::DormandPrince(o) => o,
            Integrator::Rk4 { .. } => Default::default(),
        };
        let mut arm = Self {
            // The arm owns its model and scratch for good: the mass-matrix memo is safe.
            data: Data::new(&model).with_mass_memo(),
            options,
            faults,
            effects: FaultEffects::nominal(n),
            sensor_effects: FaultEffects::nominal(n),
            x,
            t: 0.0,
            rk4: Rk4::new(2 * n),
            dp: DormandPrince::new(2 * n, dp_opts),
            was_locked: vec![false; n],
            applied: vec![0.0; n],
            motor_torque: vec![0.0; n],
            reaction: vec![None; n],
            xdot: vec![0.0; 2 * n],
            stats: StepStats::default(),
            model,
        };
        arm.refresh(&vec![0.0; n])?;
        arm.check_stiffness(None)?;
        Ok(arm)
    }

    /// Refuses a smooth Coulomb model too stiff for the fixed RK4 step: near θ̇ = 0 the term
    /// N·Fs·tanh(θ̇/σ) is a damping N·Fs/σ, so joint j's speed decays at the rate
    /// λ_j = (M⁻¹)_jj·N·Fs_j/σ (with every Coulomb-scale fault on it, whatever its onset), and
    /// RK4 is stable only for h·λ ≤ [`RK4_STABILITY_LIMIT`] (the real-axis edge of its
    /// stability region). Beyond it the joint does not stick or creep: it oscillates and
    /// drifts, and the trajectory is wrong. Checked at the current posture; the adaptive
    /// integrator needs no check (it shrinks its step, or reports a step underflow).
    fn check_stiffness(&mut self, extra: Option<&Fault>) -> Result<()> {
        let CoulombFriction::Smooth { velocity_scale } = self.options.dynamics.coulomb else {
            return Ok(());
        };
        let Integrator::Rk4 { max_step } = self.options.integrator else {
            return Ok(());
        };
        let n = self.dof();
        let q = self.x[..n].to_vec();
        let mut l = mass_matrix_actuated(&self.model, &mut self.data, &q).clone();
        ldlt_in_place(l.as_mut_slice(), n, n)?;
        let mut col = vec![0.0; n];
        for j in 0..n {
            // (M⁻¹)_jj = e_jᵀ·M⁻¹·e_j.
            col.fill(0.0);
            col[j] = 1.0;
            ldlt_solve(l.as_slice(), n, n, &mut col);
            let m_inv_jj = col[j];
            let mut level = self.model.coulomb_joint()[j];
            for f in self.faults.faults().iter().chain(extra) {
                if let FaultKind::CoulombScale { joint, factor } = f.kind
                    && joint == j
                {
                    level *= factor;
                }
            }
            let rate = m_inv_jj * level / velocity_scale;
            if max_step * rate > RK4_STABILITY_LIMIT {
                return Err(DynamicsError::TooStiff {
                    joint: j + 1,
                    step: max_step,
                    max_step: RK4_STABILITY_LIMIT / rate,
                    rate,
                });
            }
        }
        Ok(())
    }

    /// The model.
    pub fn model(&self) -> &Arc<Model> {
        &self.model
    }
    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.model.dof()
    }
    /// Time [s].
    pub fn t(&self) -> f64 {
        self.t
    }
    /// True joint angles θ [rad].
    pub fn q(&self) -> &[f64] {
        &self.x[..self.dof()]
    }
    /// True joint speeds θ̇ [rad/s].
    pub fn qd(&self) -> &[f64] {
        &self.x[self.dof()..]
    }
    /// The state x = (θ, θ̇).
    pub fn state(&self) -> &[f64] {
        &self.x
    }
    /// The options.
    pub fn options(&self) -> &SimOptions {
        &self.options
    }
    /// The faults (scheduled, active or over).
    pub fn faults(&self) -> &FaultSet {
        &self.faults
    }
    /// Integrator counters (accepted/rejected steps; RK4 counts accepted substeps).
    pub fn stats(&self) -> StepStats {
        self.stats
    }

    /// Encoder reading y = θ + K_m·f_m (eq. 4's output with the sensor faults active now)
    /// [rad], quantised to the encoder resolution when the options say so.
    pub fn measured_q(&mut self) -> Vec<f64> {
        let mut y = vec![0.0; self.dof()];
        self.measured_q_into(&mut y);
        y
    }

    /// [`SimulatedArm::measured_q`] into a buffer (no allocation). Panics on a wrong length.
    #[track_caller]
    pub fn measured_q_into(&mut self, y: &mut [f64]) {
        let n = self.dof();
        assert_eq!(y.len(), n, "measured_q_into: wrong length");
        self.sensor_effects.reset();
        for f in self.faults.active_at(self.t).filter(|f| f.kind.is_sensor()) {
            self.sensor_effects.apply(f, self.t);
        }
        for i in 0..n {
            let v = self.x[i] + self.sensor_effects.encoder_offset[i];
            y[i] = if self.options.quantize_encoders {
                let res = self.model.encoder_resolution()[i];
                (v / res).round() * res
            } else {
                v
            };
        }
    }

    /// Voltages the amplifiers output over the last interval (after saturation and faults) [V].
    pub fn applied_voltage(&self) -> &[f64] {
        &self.applied
    }
    /// Motor torque at the joint over the last interval, k·N·Kc·K·v_applied [N·m].
    pub fn joint_torque(&self) -> &[f64] {
        &self.motor_torque
    }
    /// Holding (reaction) torque of each locked joint at the current state [N·m]; `None` for
    /// joints that are not locked.
    pub fn locked_reaction(&self) -> &[Option<f64>] {
        &self.reaction
    }
    /// Which joints are locked now.
    pub fn locked_joints(&self) -> Vec<usize> {
        (0..self.dof()).filter(|&i| self.was_locked[i]).collect()
    }
    /// The faults active now, as text.
    pub fn active_fault_labels(&self) -> Vec<String> {
        self.faults
            .active_at(self.t)
            .map(|f| f.kind.to_string())
            .collect()
    }

    /// Adds a fault during a run (its onset may be now or later; an onset in the past acts
    /// from now on, except for the drift which counts from its onset).
    pub fn add_fault(&mut self, fault: Fault) -> Result<()> {
        fault.validate(self.dof())?;
        self.check_stiffness(Some(&fault))?;
        self.faults.push(fault);
        Ok(())
    }

    /// Alias of [`SimulatedArm::add_fault`].
    pub fn set_fault(&mut self, fault: Fault) -> Result<()> {
        self.add_fault(fault)
    }

    /// Removes every fault (scheduled or active). Locks release.
    pub fn clear_faults(&mut self) {
        self.faults = FaultSet::new();
    }

    /// Sets the state (θ [rad], θ̇ [rad/s]) keeping time and faults.
    pub fn set_state(&mut self, q: &[f64], qd: &[f64]) -> Result<()> {
        let n = self.dof();
        check_vec("q", q, n)?;
        check_vec("qd", qd, n)?;
        self.x[..n].copy_from_slice(q);
        self.x[n..].copy_from_slice(qd);
        Ok(())
    }

    /// Re-evaluates the applied voltage, motor torque and lock reactions at the current state
    /// and time for command `v_command` [V] (without advancing).
    pub fn refresh(&mut self, v_command: &[f64]) -> Result<()> {
        check_vec("voltage", v_command, self.dof())?;
        self.faults.effects_at(self.t, &mut self.effects);
        self.evaluate(v_command)
    }

    /// The applied voltages, motor torques and lock reactions at the current state under `v`.
    /// Only a lock's reaction needs the dynamics (the stick–slip solve); without a locked
    /// joint the amplifier and motor model alone give the same numbers as
    /// [`state_derivative`] would, for a tenth of its cost, at the end of every interval.
    fn evaluate(&mut self, v: &[f64]) -> Result<()> {
        let n = self.dof();
        if !self.effects.locked.iter().any(|&l| l) {
            applied_voltage(&self.model, v, &self.effects, &mut self.applied);
            let gain = self.model.input_gain();
            for i in 0..n {
                // As the dynamics' joint torques: k·N·Kc·K·v_applied, 0 after loss of torque.
                self.motor_torque[i] = if self.effects.torque_lost[i] {
                    0.0
                } else {
                    self.effects.gain_scale[i] * gain[i] * self.applied[i]
                };
            }
            self.reaction.fill(None);
            return Ok(());
        }
        state_derivative(
            &self.model,
            &mut self.data,
            &self.options.dynamics,
            &self.x,
            v,
            &self.effects,
            &mut self.xdot,
        )?;
        self.applied
            .copy_from_slice(self.data.applied_voltage.as_slice());
        self.motor_torque
            .copy_from_slice(self.data.motor_torque.as_slice());
        for i in 0..n {
            self.reaction[i] = self.effects.locked[i].then(|| self.data.lock_torque[i]);
        }
        Ok(())
    }

    /// A rigid lock engaging on a moving joint stops it at once (see [`Self::plastic_stop`]).
    fn engage_locks(&mut self) -> Result<()> {
        let n = self.dof();
        let mut newly = false;
        for i in 0..n {
            if self.effects.locked[i]
                && !self.was_locked[i]
                && self.rigid(i)
                && self.x[n + i] != 0.0
            {
                newly = true;
            }
        }
        if newly {
            let lock: Vec<bool> = (0..n)
                .map(|i| self.effects.locked[i] && self.rigid(i))
                .collect();
            self.plastic_stop(&lock)?;
        }
        self.was_locked.copy_from_slice(&self.effects.locked);
        Ok(())
    }

    /// Whether joint `i`'s lock, when engaged, is rigid (infinite holding capacity).
    fn rigid(&self, i: usize) -> bool {
        self.effects.brake_capacity[i]
            .unwrap_or(self.options.dynamics.lock_capacity)
            .is_infinite()
    }

    /// Stops the joints of `stop` at once by the plastic impact θ̇⁺_S = 0,
    /// θ̇⁺_F = θ̇_F + M_FF⁻¹·M_FS·θ̇_S that conserves the free joints' generalised momentum
    /// (M·Δθ̇ has no component on the free joints F).
    fn plastic_stop(&mut self, stop: &[bool]) -> Result<()> {
        let n = self.dof();
        let m = mass_matrix_actuated(&self.model, &mut self.data, &self.x[..n]).clone();
        let free: Vec<usize> = (0..n).filter(|&i| !stop[i]).collect();
        let locked: Vec<usize> = (0..n).filter(|&i| stop[i]).collect();
        if !free.is_empty() {
            let mff = DMatrix::from_fn(free.len(), free.len(), |r, c| m[(free[r], free[c])]);
            let rhs = DVector::from_fn(free.len(), |r, _| {
                locked
                    .iter()
                    .map(|&l| m[(free[r], l)] * self.x[n + l])
                    .sum::<f64>()
            });
            let k = free.len();
            let mut l = mff;
            ldlt_in_place(l.as_mut_slice(), k, k)?;
            let mut dq = rhs;
            ldlt_solve(l.as_slice(), k, k, dq.as_mut_slice());
            for (r, &i) in free.iter().enumerate() {
                self.x[n + i] += dq[r];
            }
        }
        for &l in &locked {
            self.x[n + l] = 0.0;
        }
        Ok(())
    }

    /// A joint held by a slipping brake of finite capacity that the brake alone would stop
    /// within the coming step of `h` [s] — |θ̇_i| < level_i·h/M_ii, with level_i the brake's
    /// capacity plus the joint's Coulomb level — is stopped now, by [`Self::plastic_stop`]
    /// (the rigid locks held at zero); the Karnopp solve then decides, inside the stick band,
    /// whether the brake holds. Left to the explicit step, such a joint never sticks once
    /// level·h/M_ii exceeds the stick band (`stick.velocity_band`): the brake's torque changes
    /// sign between the RK4 stages, and the joint creeps at a speed where the stages' ±level
    /// average out. The stop comes at most one step early and removes at most level·h/M_ii of
    /// speed, which the brake would have removed within the step anyway.
    fn stop_braked_joints(&mut self, h: f64) -> Result<()> {
        let n = self.dof();
        let band = self.options.dynamics.stick.velocity_band;
        let slipping =
            |a: &Self, i: usize| a.effects.locked[i] && !a.rigid(i) && a.x[n + i].abs() >= band;
        // Called before every substep while a joint is locked: nothing is computed or
        // allocated unless a finite brake slips.
        if !(0..n).any(|i| slipping(self, i)) {
            return Ok(());
        }
        mass_matrix_actuated(&self.model, &mut self.data, &self.x[..n]);
        let stops = |a: &Self, i: usize| {
            let level = a.effects.brake_capacity[i].unwrap_or(a.options.dynamics.lock_capacity)
                + a.effects.coulomb_scale[i] * a.model.coulomb_joint()[i];
            slipping(a, i) && a.x[n + i].abs() < level * h / a.data.M[(i, i)]
        };
        if !(0..n).any(|i| stops(self, i)) {
            return Ok(());
        }
        let stop: Vec<bool> = (0..n)
            .map(|i| stops(self, i) || (self.effects.locked[i] && self.rigid(i)))
            .collect();
        self.plastic_stop(&stop)
    }

    /// Integrates from t to t + `dt` [s] holding `v_command` [V] (zero-order hold), with
    /// amplifier saturation and the faults active in the interval: the interval is split at
    /// every fault onset and end inside it, and each piece is integrated by the configured
    /// integrator (RK4 substeps ≤ max_step, or adaptive Dormand–Prince).
    ///
    /// Errors: wrong length or non-finite command, `dt` not positive, a non-finite state
    /// ([`DynamicsError::NonFiniteState`]) or a step-size underflow.
    pub fn advance(&mut self, v_command: &[f64], dt: f64) -> Result<()> {
        let n = self.dof();
        check_vec("voltage", v_command, n)?;
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(DynamicsError::InvalidOption {
                field: "dt".into(),
                reason: format!("{dt} s is not a positive duration"),
            });
        }
        let t_end = self.t + dt;
        loop {
            self.faults.effects_at(self.t, &mut self.effects);
            self.engage_locks()?;
            // A change closer to the end than rounding (t accumulated in floating point) is
            // left to the next interval rather than integrated as a sliver.
            let snap = 1e-12 * t_end.abs().max(1.0);
            let seg_end = match self.faults.next_change_after(self.t) {
                Some(s) if s < t_end - snap => s,
                _ => t_end,
            };
            let model = &self.model;
            let data = &mut self.data;
            let opts = &self.options.dynamics;
            let effects = &self.effects;
            let mut rhs = |_t: f64, x: &[f64], xd: &mut [f64]| {
                state_derivative(model, data, opts, x, v_command, effects, xd)
            };
            let braking = self.effects.locked.iter().any(|&l| l);
            match self.options.integrator {
                Integrator::Rk4 { max_step } if braking => {
                    // Step by step, so that a brake that stops its joint within a step can
                    // do so (see `stop_braked_joints`).
                    let span = seg_end - self.t;
                    let steps = Rk4::steps(span, max_step);
                    let h = span / steps.max(1) as f64;
                    for s in 0..steps {
                        self.stop_braked_joints(h)?;
                        let (model, data) = (&self.model, &mut self.data);
                        let (opts, effects) = (&self.options.dynamics, &self.effects);
                        let mut rhs = |_t: f64, x: &[f64], xd: &mut [f64]| {
                            state_derivative(model, data, opts, x, v_command, effects, xd)
                        };
                        self.rk4
                            .step(&mut rhs, self.t + s as f64 * h, &mut self.x, h)?;
                    }
                    self.stats.accepted += steps;
                }
                Integrator::Rk4 { max_step } => {
                    let k = self
                        .rk4
                        .integrate(&mut rhs, self.t, seg_end, &mut self.x, max_step)?;
                    self.stats.accepted += k;
                }
                Integrator::DormandPrince(_) => {
                    // Adaptive steps shrink to follow the brake's sign changes; no stop needed.
                    let s = self.dp.integrate(&mut rhs, self.t, seg_end, &mut self.x)?;
                    self.stats.accepted += s.accepted;
                    self.stats.rejected += s.rejected;
                }
            }
            self.t = seg_end;
            if seg_end >= t_end {
                break;
            }
        }
        self.evaluate(v_command)
    }
}

/// One recorded sample.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Sample {
    /// Time [s].
    pub t: f64,
    /// Joint angles [rad].
    pub q: Vec<f64>,
    /// Joint speeds [rad/s].
    pub qd: Vec<f64>,
    /// Applied amplifier voltages (after saturation and faults) [V].
    pub v: Vec<f64>,
    /// Motor torque at the joint [N·m].
    pub tau: Vec<f64>,
    /// The faults active.
    pub faults: Vec<String>,
}

/// A recorded simulation.
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct TimeSeries {
    /// The samples, in time order.
    pub samples: Vec<Sample>,
}

impl TimeSeries {
    /// The last sample.
    pub fn last(&self) -> Option<&Sample> {
        self.samples.last()
    }
}

/// Runs `arm` for `duration` [s], recording a sample every `output_dt` [s] (and at the end).
/// At each sample the command for the next interval is `voltage(t, measured_q)` [V], held
/// (zero-order hold) until the next sample.
pub fn simulate(
    arm: &mut SimulatedArm,
    duration: f64,
    output_dt: f64,
    mut voltage: impl FnMut(f64, &[f64]) -> Vec<f64>,
) -> Result<TimeSeries> {
    if !(duration >= 0.0 && duration.is_finite() && output_dt > 0.0 && output_dt.is_finite()) {
        return Err(DynamicsError::InvalidOption {
            field: "duration/output_dt".into(),
            reason: format!(
                "need duration ≥ 0 and output_dt > 0, got {duration} s and {output_dt} s"
            ),
        });
    }
    let t0 = arm.t();
    let steps = (duration / output_dt - 1e-9).ceil().max(0.0) as usize;
    let mut series = TimeSeries {
        samples: Vec::with_capacity(steps + 1),
    };
    let record = |arm: &SimulatedArm, series: &mut TimeSeries| {
        series.samples.push(Sample {
            t: arm.t(),
            q: arm.q().to_vec(),
            qd: arm.qd().to_vec(),
            v: arm.applied_voltage().to_vec(),
            tau: arm.joint_torque().to_vec(),
            faults: arm.active_fault_labels(),
        })
    };
    let mut v = voltage(arm.t(), &arm.measured_q());
    arm.refresh(&v)?;
    record(arm, &mut series);
    for k in 1..=steps {
        let t_next = (t0 + k as f64 * output_dt).min(t0 + duration);
        arm.advance(&v, t_next - arm.t())?;
        v = voltage(arm.t(), &arm.measured_q());
        arm.refresh(&v)?;
        record(arm, &mut series);
    }
    Ok(series)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::equilibrium_voltage;
    use ftarm_kinematics::Robot;

    /// The mass-matrix memo changes no bit: an arm coming to rest under Karnopp friction (its
    /// joints stick, and θ then stays the same bit for bit, where the memo serves every stage)
    /// follows the same trajectory, bit for bit, as the same arm without the memo.
    #[test]
    fn mass_memo_changes_no_bit() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/sirts.json");
        let model = Arc::new(Model::new(&Robot::from_file(path).unwrap()).unwrap());
        let q0 = [0.3, -0.5, 0.8, 0.2, -0.4];
        let qd0 = [0.05, -0.03, 0.02, 0.04, -0.05];
        let v = equilibrium_voltage(&model, &mut Data::new(&model), &q0).unwrap();
        let opts = SimOptions::default();
        let mut with = SimulatedArm::new(model.clone(), &q0, &qd0, FaultSet::new(), opts).unwrap();
        let mut without = with.clone();
        without.data.memo = None;
        let mut frozen_ticks = 0;
        for _ in 0..400 {
            let before = with.q().to_vec();
            with.advance(v.as_slice(), 1e-3).unwrap();
            without.advance(v.as_slice(), 1e-3).unwrap();
            let bits = |a: &SimulatedArm| a.state().iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&with), bits(&without), "t = {}", with.t());
            if before
                .iter()
                .zip(with.q())
                .all(|(a, b)| a.to_bits() == b.to_bits())
            {
                frozen_ticks += 1;
            }
        }
        // The memo's own path ran: the arm rested with θ unchanged bit for bit.
        assert!(frozen_ticks > 50, "θ frozen over {frozen_ticks} ticks only");
    }
}
