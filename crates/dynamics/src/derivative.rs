//! The simulated arm's state derivative ẋ = f(x, v) with x = (θ, θ̇): eq. 2 of the paper with
//! the Coulomb term (paper-notes #2), amplifier saturation, the faults active at the time, the
//! chosen Coulomb treatment and, optionally, mechanical stops.
//!
//! With v_a the voltage the amplifier actually outputs (command clamped to ±voltage_limit, or
//! the stuck value), k_j the gain factor (0 after loss of torque):
//!
//! M(θ)·θ̈ = k·N·Kc·K·v_a − N²·Fv·θ̇ − C(θ, θ̇)·θ̇ − g(θ) + f_coulomb + τ_stop + f_d + M·K_d·f_d'
//!
//! where f_coulomb follows [`crate::CoulombFriction`], locked joints are held (the holding
//! torque is reported in [`Data::lock_torque`]), f_d is the additive torque fault and K_d·f_d'
//! the additive acceleration fault of eq. 4 (so that θ̈ gains exactly K_d·f_d' when nothing
//! sticks). This is the hot path of simulation: it allocates nothing.

use crate::actuated::sign0;
use crate::crba::{HOut, terms_into};
use crate::error::{DynamicsError, Result, check_vec};
use crate::fault::FaultEffects;
use crate::forward::solve_in_place;
use crate::friction::{CoulombFriction, DynamicsOptions, stick_slip_aba, stick_slip_solve};
use crate::kernel;
use crate::model::{Data, Model, dispatch, work};
use nalgebra::{DVector, Dim};

/// The voltages the amplifiers output for command `v_cmd` [V]: clamped to ±voltage_limit
/// (amplifier saturation), or the stuck value of an [`crate::FaultKind::AmplifierStuck`] fault
/// (itself within the rails). Written into `out`. Panics on wrong lengths.
#[track_caller]
pub fn applied_voltage(model: &Model, v_cmd: &[f64], effects: &FaultEffects, out: &mut [f64]) {
    let n = model.dof();
    assert!(
        v_cmd.len() == n && out.len() == n && effects.dof() == n,
        "applied_voltage: wrong length"
    );
    for i in 0..n {
        let lim = model.voltage_limit()[i];
        out[i] = effects.stuck_voltage[i]
            .unwrap_or(v_cmd[i])
            .clamp(-lim, lim);
    }
}

/// ẋ = f(x, v) for state `x` = (θ [rad], θ̇ [rad/s]) (length 2n) and commanded amplifier
/// voltages `v` [V] (length n), with the faults resolved in `effects`; written into `xdot`
/// (length 2n: θ̇, then θ̈ [rad/s²]). Also fills `data.applied_voltage`, `data.motor_torque`,
/// `data.friction_torque`, `data.stop_torque`, `data.lock_torque`, `data.stuck` and
/// `data.qdd`; on the CRBA path (the model's [`crate::ForwardAlgorithm`]: by default below
/// [`crate::ABA_MIN_DOF`] joints, and with an acceleration fault) also `data.M` and `data.nle`,
/// which the articulated-body algorithm does not form (call [`crate::actuated_terms`] for
/// them).
///
/// Errors: [`DynamicsError::NonFiniteInput`] if `x` or `v` holds NaN or ±∞,
/// [`DynamicsError::NotPositiveDefinite`] for a degenerate mass matrix. Panics (API misuse) on
/// wrong lengths.
#[track_caller]
pub fn state_derivative(
    model: &Model,
    data: &mut Data,
    options: &DynamicsOptions,
    x: &[f64],
    v: &[f64],
    effects: &FaultEffects,
    xdot: &mut [f64],
) -> Result<()> {
    let n = model.dof();
    assert!(
        x.len() == 2 * n && v.len() == n && xdot.len() == 2 * n && effects.dof() == n,
        "state_derivative: wrong vector length"
    );
    model.check_actuated()?;
    // One branch for the common case: x·0 is 0 for a finite x and NaN for NaN or ±∞, so the
    // sum is 0 exactly when every input is finite; the slow scans then name the culprit.
    let probe: f64 = x.iter().chain(v).map(|a| a * 0.0).sum();
    if probe != 0.0 {
        if let Some(i) = x.iter().position(|a| !a.is_finite()) {
            return Err(DynamicsError::NonFiniteInput {
                what: "x".into(),
                index: i,
                value: x[i],
            });
        }
        check_vec("voltage", v, n)?;
    }
    dispatch!(
        model,
        derivative_into(model, data, options, x, v, effects, xdot)
    )
}

/// [`state_derivative`] at size `d` (inputs checked by the caller).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn derivative_into<D: Dim>(
    d: D,
    model: &Model,
    data: &mut Data,
    options: &DynamicsOptions,
    x: &[f64],
    v: &[f64],
    effects: &FaultEffects,
    xdot: &mut [f64],
) -> Result<()> {
    let n = d.value();
    if model.aba && effects.additive_acceleration[..n].iter().all(|&a| a == 0.0) {
        return derivative_aba(d, model, data, options, x, v, effects, xdot);
    }
    let (q, qd) = (&x[..n], &x[n..2 * n]);
    mass_and_bias(d, model, data, q, qd);
    if options.stops.is_none() && nominal_torques(d, model, data, options, effects, qd, v, false) {
        // Nominal arm, no joint in the stick band: θ̈ = M⁻¹τ with τ in `data.qdd`.
        data.chol.as_mut_slice()[..n * n].copy_from_slice(&data.M.as_slice()[..n * n]);
        solve_in_place(d, data)?;
        xdot[..n].copy_from_slice(qd);
        xdot[n..2 * n].copy_from_slice(&data.qdd.as_slice()[..n]);
        return Ok(());
    }
    let (any_candidate, any_accel_fault) =
        joint_torques(d, model, data, options, q, qd, v, effects, true);
    if any_accel_fault {
        add_accel_fault(data, effects);
    }
    if any_candidate {
        return finish_stick(d, data, effects, qd, xdot);
    }
    data.chol.as_mut_slice()[..n * n].copy_from_slice(&data.M.as_slice()[..n * n]);
    data.qdd.copy_from(&data.rhs2);
    solve_in_place(d, data)?;
    xdot[..n].copy_from_slice(qd);
    xdot[n..].copy_from_slice(data.qdd.as_slice());
    Ok(())
}

/// M = Ia·N² + H into `data.M` and C·θ̇ + g into `data.nle` at size `d`, sharing the joint
/// rotations. With the memo of a simulated arm ([`crate::model::MassMemo`]) and θ unchanged
/// bit for bit since the last call, M and the rotations are the memo's (the same numbers) and
/// only the Newton–Euler passes run.
#[inline(always)]
fn mass_and_bias<D: Dim>(d: D, model: &Model, data: &mut Data, q: &[f64], qd: &[f64]) {
    let n = d.value();
    if let Some(memo) = &data.memo
        && memo.holds(q)
    {
        memo.restore(&mut data.sn, &mut data.cs, data.M.as_mut_slice());
        kernel::ne_passes(
            d,
            &model.links,
            &mut work!(data),
            model.gravity(),
            Some(qd),
            None,
            data.nle.as_mut_slice(),
        );
        return;
    }
    terms_into(d, model, data, q, qd, HOut::M);
    let m = &mut data.M.as_mut_slice()[..n * n];
    let ri = &model.reflected_inertia().as_slice()[..n];
    for j in 0..n {
        m[j + j * n] += ri[j];
    }
    if let Some(memo) = &mut data.memo {
        memo.store(q, &data.sn, &data.cs, data.M.as_slice());
    }
}

/// [`state_derivative`] by the articulated-body algorithm at size `d` (no acceleration fault:
/// M·K_d·f_d' needs M, and takes the CRBA path). The same torques as the CRBA path, without
/// C·θ̇ + g (ABA's recursion holds it); a joint inside the stick band or locked is a joint of
/// prescribed acceleration in the same Karnopp solve ([`stick_slip_aba`]).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn derivative_aba<D: Dim>(
    d: D,
    model: &Model,
    data: &mut Data,
    options: &DynamicsOptions,
    x: &[f64],
    v: &[f64],
    effects: &FaultEffects,
    xdot: &mut [f64],
) -> Result<()> {
    let n = d.value();
    let (q, qd) = (&x[..n], &x[n..2 * n]);
    kernel::sin_cos_all(q, &mut data.sn[..n], &mut data.cs[..n]);
    kernel::aba_velocities(d, &model.links, &data.sn, &data.cs, qd, &mut data.ab);
    let nominal =
        options.stops.is_none() && nominal_torques(d, model, data, options, effects, qd, v, true);
    if !nominal {
        let (any_candidate, _) = joint_torques(d, model, data, options, q, qd, v, effects, false);
        if any_candidate {
            stick_slip_aba(d, model, data, qd)?;
            finish_locks(d, data, effects, qd, xdot);
            return Ok(());
        }
    }
    kernel::aba_solve(
        d,
        &model.links,
        &data.sn,
        &data.cs,
        Some(model.reflected_inertia().as_slice()),
        model.gravity(),
        data.rhs2.as_slice(),
        None,
        &mut data.ab,
        data.qdd.as_mut_slice(),
        data.rhs.as_mut_slice(),
    )?;
    xdot[..n].copy_from_slice(qd);
    xdot[n..2 * n].copy_from_slice(&data.qdd.as_slice()[..n]);
    Ok(())
}

/// The joint torques of the nominal arm (no fault, no stops) at size `d`: with `data.nle` =
/// C·θ̇ + g, τ = N·Kc·K·sat(v) − N²·Fv·θ̇ − (C·θ̇ + g) + f_coulomb into `data.qdd`; for the
/// articulated-body algorithm (`aba`, which takes C·θ̇ + g in its recursion) the same without
/// C·θ̇ + g, into `data.rhs2`. The applied voltage, motor and friction torques go into `data`. Returns false (writing nothing)
/// when a fault acts on the dynamics or Karnopp stick–slip has a joint inside the stick band:
/// that needs the general path. The band is tested first: near rest it is the cheaper test
/// that fails.
#[inline(always)]
fn nominal_torques<D: Dim>(
    d: D,
    model: &Model,
    data: &mut Data,
    options: &DynamicsOptions,
    effects: &FaultEffects,
    qd: &[f64],
    v: &[f64],
    aba: bool,
) -> bool {
    let n = d.value();
    let qd = &qd[..n];
    if let CoulombFriction::StickSlip = options.coulomb {
        let band = options.stick.velocity_band;
        if !qd.iter().all(|w| w.abs() >= band) {
            return false;
        }
    }
    if !effects.is_nominal_dynamics() {
        return false;
    }
    let v = &v[..n];
    let lim = &model.voltage_limit().as_slice()[..n];
    let gain = &model.input_gain().as_slice()[..n];
    let visc = &model.viscous_joint().as_slice()[..n];
    let coul = &model.coulomb_joint().as_slice()[..n];
    let Data {
        nle,
        applied_voltage,
        motor_torque,
        friction_torque,
        qdd,
        rhs2,
        ..
    } = data;
    let nle = &nle.as_slice()[..n];
    let va = &mut applied_voltage.as_mut_slice()[..n];
    let motor = &mut motor_torque.as_mut_slice()[..n];
    let fric = &mut friction_torque.as_mut_slice()[..n];
    let tau = &mut if aba { rhs2 } else { qdd }.as_mut_slice()[..n];
    for i in 0..n {
        va[i] = v[i].clamp(-lim[i], lim[i]);
        motor[i] = gain[i] * va[i];
        fric[i] = match options.coulomb {
            CoulombFriction::Off => 0.0,
            CoulombFriction::Sign | CoulombFriction::StickSlip => -(coul[i] * sign0(qd[i])),
            CoulombFriction::Smooth { velocity_scale } => {
                -(coul[i] * (qd[i] / velocity_scale).tanh())
            }
        };
        let b = if aba { 0.0 } else { nle[i] };
        tau[i] = motor[i] - visc[i] * qd[i] - b + fric[i];
    }
    data.stop_torque.as_mut_slice()[..n].fill(0.0);
    data.lock_torque.as_mut_slice()[..n].fill(0.0);
    data.stuck[..n].fill(false);
    true
}

/// + M·K_d·f_d' so that θ̈ gains K_d·f_d' exactly (eq. 4).
fn add_accel_fault(data: &mut Data, effects: &FaultEffects) {
    let n = effects.dof();
    for i in 0..n {
        let mut s = 0.0;
        for j in 0..n {
            s += data.M[(i, j)] * effects.additive_acceleration[j];
        }
        data.rhs2[i] += s;
    }
}

/// The stick–slip solve with `data.M` and the torques in `data.rhs2`, then ẋ.
#[inline(always)]
fn finish_stick<D: Dim>(
    d: D,
    data: &mut Data,
    effects: &FaultEffects,
    qd: &[f64],
    xdot: &mut [f64],
) -> Result<()> {
    let mut tau = std::mem::take(&mut data.rhs2);
    let r = stick_slip_solve(d, data, tau.as_mut_slice(), qd);
    data.rhs2 = tau;
    r?;
    finish_locks(d, data, effects, qd, xdot);
    Ok(())
}

/// The locks' reactions (the sticking friction of locked joints) and ẋ = (θ̇, `data.qdd`).
#[inline(always)]
fn finish_locks<D: Dim>(
    d: D,
    data: &mut Data,
    effects: &FaultEffects,
    qd: &[f64],
    xdot: &mut [f64],
) {
    let n = d.value();
    let locked = &effects.locked[..n];
    for i in 0..n {
        if locked[i] {
            data.lock_torque[i] = data.friction_torque[i];
        }
    }
    xdot[..n].copy_from_slice(&qd[..n]);
    xdot[n..2 * n].copy_from_slice(&data.qdd.as_slice()[..n]);
}

/// Every joint torque but the sticking friction, into `data.rhs2`, minus `data.nle` = C·θ̇ + g
/// (already computed) when `with_nle` (the articulated-body algorithm takes C·θ̇ + g in its
/// recursion); marks the stick candidates. Returns (any candidate, any acceleration
/// fault). Generic over the size, as the recursions: near rest it runs on every step.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn joint_torques<D: Dim>(
    d: D,
    model: &Model,
    data: &mut Data,
    options: &DynamicsOptions,
    q: &[f64],
    qd: &[f64],
    v: &[f64],
    effects: &FaultEffects,
    with_nle: bool,
) -> (bool, bool) {
    let n = d.value();
    drive_and_stop_torques(d, model, data, options, q, qd, v, effects);
    let qd = &qd[..n];
    let visc = &model.viscous_joint().as_slice()[..n];
    let coul = &model.coulomb_joint().as_slice()[..n];
    let e = effects;
    let (coulomb_scale, viscous_scale) = (&e.coulomb_scale[..n], &e.viscous_scale[..n]);
    let (additive_torque, additive_acc) = (&e.additive_torque[..n], &e.additive_acceleration[..n]);
    let (locked, brake_capacity) = (&e.locked[..n], &e.brake_capacity[..n]);
    let Data {
        motor_torque,
        stop_torque,
        stuck,
        lock_torque,
        level,
        friction_torque,
        rhs2,
        target,
        nle,
        ..
    } = data;
    let (motor_torque, stop_torque) = (&motor_torque.as_slice()[..n], &stop_torque.as_slice()[..n]);
    let stuck = &mut stuck[..n];
    let lock_torque = &mut lock_torque.as_mut_slice()[..n];
    let level = &mut level.as_mut_slice()[..n];
    let friction_torque = &mut friction_torque.as_mut_slice()[..n];
    let rhs2 = &mut rhs2.as_mut_slice()[..n];
    let target = &mut target.as_mut_slice()[..n];
    let nle = &nle.as_slice()[..n];
    let band = options.stick.velocity_band;
    let mut any_candidate = false;
    for i in 0..n {
        let coulomb_level = coulomb_scale[i] * coul[i];
        let b = if with_nle { nle[i] } else { 0.0 };
        let mut tau = motor_torque[i] - viscous_scale[i] * visc[i] * qd[i] - b
            + stop_torque[i]
            + additive_torque[i];
        stuck[i] = false;
        lock_torque[i] = 0.0;
        if locked[i] {
            let cap = brake_capacity[i].unwrap_or(options.lock_capacity);
            let lv = cap + coulomb_level;
            if lv.is_infinite() || qd[i].abs() < band {
                stuck[i] = true;
                level[i] = lv;
                any_candidate = true;
                friction_torque[i] = 0.0;
            } else {
                let f = -lv * sign0(qd[i]);
                friction_torque[i] = f;
                lock_torque[i] = f;
                tau += f;
            }
        } else {
            let (f, candidate) = free_joint_friction(options.coulomb, band, coulomb_level, qd[i]);
            if candidate {
                stuck[i] = true;
                level[i] = coulomb_level;
                any_candidate = true;
            }
            friction_torque[i] = f;
            tau += f;
        }
        rhs2[i] = tau;
        target[i] = -qd[i] / options.stick.relaxation_time;
    }
    (any_candidate, additive_acc.iter().any(|&a| a != 0.0))
}

/// What the drives and the end stops apply at each joint: the motor torque (0 if lost, the
/// amplifier's gain fault applied) into `data.motor_torque`, and the stop torque into
/// `data.stop_torque` (0 without stops).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn drive_and_stop_torques<D: Dim>(
    d: D,
    model: &Model,
    data: &mut Data,
    options: &DynamicsOptions,
    q: &[f64],
    qd: &[f64],
    v: &[f64],
    effects: &FaultEffects,
) {
    let n = d.value();
    let (q, qd) = (&q[..n], &qd[..n]);
    applied_voltage(model, v, effects, data.applied_voltage.as_mut_slice());
    let gain = &model.input_gain().as_slice()[..n];
    let limits = &model.limits()[..n];
    let (torque_lost, gain_scale) = (&effects.torque_lost[..n], &effects.gain_scale[..n]);
    let va = &data.applied_voltage.as_slice()[..n];
    let motor_torque = &mut data.motor_torque.as_mut_slice()[..n];
    let stop_torque = &mut data.stop_torque.as_mut_slice()[..n];
    for i in 0..n {
        motor_torque[i] = if torque_lost[i] {
            0.0
        } else {
            gain_scale[i] * gain[i] * va[i]
        };
        stop_torque[i] = options.stops.map_or(0.0, |s| {
            let l = limits[i];
            s.torque(q[i], qd[i], l.min, l.max)
        });
    }
}

/// The friction torque at a joint that is not locked, and whether the joint is a stick
/// candidate (Karnopp's band, [`CoulombFriction::StickSlip`]: its friction is then solved for).
#[inline(always)]
fn free_joint_friction(coulomb: CoulombFriction, band: f64, level: f64, qd: f64) -> (f64, bool) {
    match coulomb {
        CoulombFriction::Off => (0.0, false),
        CoulombFriction::Sign => (-level * sign0(qd), false),
        CoulombFriction::Smooth { velocity_scale } => {
            (-level * (qd / velocity_scale).tanh(), false)
        }
        CoulombFriction::StickSlip if qd.abs() < band => (0.0, true),
        CoulombFriction::StickSlip => (-level * sign0(qd), false),
    }
}

/// [`state_derivative`] returning a new vector (allocates; for finite differences and tests).
#[track_caller]
pub fn state_derivative_vec(
    model: &Model,
    data: &mut Data,
    options: &DynamicsOptions,
    x: &[f64],
    v: &[f64],
    effects: &FaultEffects,
) -> Result<DVector<f64>> {
    let mut xd = DVector::zeros(x.len());
    state_derivative(model, data, options, x, v, effects, xd.as_mut_slice())?;
    Ok(xd)
}
