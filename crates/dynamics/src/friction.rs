//! Numerical treatments of the Coulomb term N·Fs·sgn(θ̇) of eq. 1 (paper-notes #2), mechanical
//! stops at the joint limits (paper-notes #8), and the stick–slip solve shared by Coulomb
//! friction and locked joints.
//!
//! - [`CoulombFriction::Sign`]: the discontinuous N·Fs·sgn(θ̇), sgn(0) = 0 (as printed).
//! - [`CoulombFriction::Smooth`]: N·Fs·tanh(θ̇/σ) with a stated velocity scale σ [rad/s]. Never
//!   adds energy (θ̇·tanh(θ̇/σ) ≥ 0), but a joint under a net torque below N·Fs creeps at
//!   σ·atanh(τ/(N·Fs)) instead of sticking. The equivalent damping N·Fs/σ is stiff: an explicit
//!   step must stay below ≈ 2.7·M_jj·σ/(N·Fs).
//! - [`CoulombFriction::StickSlip`]: Karnopp's model (Karnopp 1985), generalised to coupled
//!   joints. A joint whose speed is inside the band |θ̇| < `velocity_band` is a stick candidate:
//!   the friction torques of the candidates are solved for so that each sticks
//!   (θ̈_i = −θ̇_i / `relaxation_time`, which brings the residual speed inside the band to zero),
//!   given the coupled dynamics M·θ̈ = τ + f. A candidate whose required |f_i| exceeds its level
//!   N·Fs slips, with f_i = −N·Fs·sgn(θ̇_i) (or N·Fs·sgn(f_i) at θ̇_i = 0), and the others are
//!   solved again. Outside the band f_i = −N·Fs·sgn(θ̇_i).
//!
//! A locked joint (brake engaged, [`crate::FaultKind::Locked`]) is always a stick candidate with
//! level N·Fs + brake capacity; with the default infinite capacity it never slips.

use crate::error::{DynamicsError, Result};
use crate::kernel::{self, ldlt_in_place, ldlt_solve};
use crate::model::{Data, Model};
use nalgebra::Dim;
use serde::{Deserialize, Serialize};

/// Default velocity scale of the smooth model σ [rad/s].
pub const DEFAULT_VELOCITY_SCALE: f64 = 1e-2;
/// Default stick band of the Karnopp model [rad/s].
pub const DEFAULT_VELOCITY_BAND: f64 = 1e-2;
/// Default relaxation time of a sticking joint's residual speed [s].
pub const DEFAULT_RELAXATION_TIME: f64 = 2e-3;

/// How the Coulomb term N·Fs·sgn(θ̇) is computed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "snake_case")]
pub enum CoulombFriction {
    /// No Coulomb friction (the paper's eq. 1 as printed, and the linear model of §4.2).
    Off,
    /// N·Fs·sgn(θ̇) with sgn(0) = 0.
    Sign,
    /// N·Fs·tanh(θ̇/σ).
    Smooth {
        /// σ [rad/s].
        velocity_scale: f64,
    },
    /// Karnopp stick–slip, with the band and relaxation of [`StickSlipOptions`].
    StickSlip,
}

impl Default for CoulombFriction {
    /// Karnopp stick–slip.
    fn default() -> Self {
        CoulombFriction::StickSlip
    }
}

impl CoulombFriction {
    /// The smooth model with the default σ = [`DEFAULT_VELOCITY_SCALE`].
    pub const fn smooth() -> Self {
        CoulombFriction::Smooth {
            velocity_scale: DEFAULT_VELOCITY_SCALE,
        }
    }
    /// A short name for reports (`off`, `sign`, `smooth`, `stick_slip`).
    pub fn name(&self) -> &'static str {
        match self {
            CoulombFriction::Off => "off",
            CoulombFriction::Sign => "sign",
            CoulombFriction::Smooth { .. } => "smooth",
            CoulombFriction::StickSlip => "stick_slip",
        }
    }
}

/// The stick band of Karnopp's model and of locked joints.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StickSlipOptions {
    /// A joint with |θ̇| below this may stick [rad/s]. Default [`DEFAULT_VELOCITY_BAND`]; it
    /// should exceed the speed change of one integration step near a stop.
    pub velocity_band: f64,
    /// Time constant with which a sticking joint's residual speed is brought to zero [s].
    /// Default [`DEFAULT_RELAXATION_TIME`]; keep it above a few integration steps.
    pub relaxation_time: f64,
}

impl Default for StickSlipOptions {
    fn default() -> Self {
        Self {
            velocity_band: DEFAULT_VELOCITY_BAND,
            relaxation_time: DEFAULT_RELAXATION_TIME,
        }
    }
}

/// Mechanical stops at the joint limits: a one-sided spring–damper beyond each limit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StopOptions {
    /// Stiffness [N·m/rad]. Default 1e4.
    pub stiffness: f64,
    /// Damping while in contact [N·m·s/rad]. Default 20. The stop torque never pulls the joint
    /// towards the stop.
    pub damping: f64,
}

impl Default for StopOptions {
    fn default() -> Self {
        Self {
            stiffness: 1e4,
            damping: 20.0,
        }
    }
}

impl StopOptions {
    /// Stop torque [N·m] at angle `q` [rad], speed `qd` [rad/s] for limits [min, max] [rad].
    pub fn torque(&self, q: f64, qd: f64, min: f64, max: f64) -> f64 {
        if q > max {
            (-self.stiffness * (q - max) - self.damping * qd).min(0.0)
        } else if q < min {
            (self.stiffness * (min - q) - self.damping * qd).max(0.0)
        } else {
            0.0
        }
    }
}

/// Options of the simulated dynamics (friction treatment, stops, brakes).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DynamicsOptions {
    /// Treatment of the Coulomb term. Default: Karnopp stick–slip.
    pub coulomb: CoulombFriction,
    /// Stick band (Karnopp and locked joints).
    pub stick: StickSlipOptions,
    /// Mechanical stops at the joint limits; `None` (default) ignores the limits
    /// (paper-notes #8).
    pub stops: Option<StopOptions>,
    /// Holding torque of an engaged brake / locked joint at the joint side [N·m]; default
    /// infinite (a rigid lock). [`crate::FaultKind::BrakeWeak`] lowers it per joint.
    pub lock_capacity: f64,
}

impl Default for DynamicsOptions {
    fn default() -> Self {
        Self {
            coulomb: CoulombFriction::default(),
            stick: StickSlipOptions::default(),
            stops: None,
            lock_capacity: f64::INFINITY,
        }
    }
}

impl DynamicsOptions {
    /// Checks the tunables.
    pub fn validate(&self) -> Result<()> {
        let bad = |field: &str, reason: String| {
            Err(DynamicsError::InvalidOption {
                field: field.to_owned(),
                reason,
            })
        };
        let positive = |v: f64| v > 0.0 && v.is_finite();
        let non_negative = |v: f64| v >= 0.0 && v.is_finite();
        if let CoulombFriction::Smooth { velocity_scale } = self.coulomb
            && !positive(velocity_scale)
        {
            return bad(
                "coulomb.velocity_scale",
                format!("{velocity_scale} is not a positive number"),
            );
        }
        if !positive(self.stick.velocity_band) {
            return bad(
                "stick.velocity_band",
                format!("{} is not a positive number", self.stick.velocity_band),
            );
        }
        if !positive(self.stick.relaxation_time) {
            return bad(
                "stick.relaxation_time",
                format!("{} is not a positive number", self.stick.relaxation_time),
            );
        }
        if let Some(s) = self.stops
            && !(non_negative(s.stiffness) && non_negative(s.damping))
        {
            return bad(
                "stops",
                "stiffness and damping must be finite and non-negative".into(),
            );
        }
        if self.lock_capacity.is_nan() || self.lock_capacity < 0.0 {
            return bad(
                "lock_capacity",
                format!("{} is negative", self.lock_capacity),
            );
        }
        Ok(())
    }
}

/// Solves M·θ̈ = τ + f for θ̈ and the friction torques f of the stick candidates
/// (`data.stuck[i]` true on entry), with `data.level` the friction levels [N·m] and
/// `data.target` the accelerations of sticking joints [rad/s²]. On return `data.qdd` holds θ̈,
/// `data.stuck` the joints that stick, `data.friction_torque[i]` (for candidates) the sticking
/// or sliding friction, and `tau` includes the sliding friction of the candidates that slipped.
/// `data.M` must hold M(θ). Allocates nothing.
///
/// Generic over the size `d` (as the recursions of [`crate::kernel`]): near rest every
/// dynamics step of a simulated arm comes here, and at a fixed size the loops unroll and the
/// slices below carry no bounds checks.
#[inline(always)]
pub(crate) fn stick_slip_solve<D: Dim>(
    d: D,
    data: &mut Data,
    tau: &mut [f64],
    qd: &[f64],
) -> Result<()> {
    let n = d.value();
    let Data {
        M,
        chol,
        rhs,
        qdd,
        stuck,
        level,
        target,
        friction_torque,
        idx,
        ..
    } = data;
    // M(i, j) = m[i + j·n] (column-major).
    let m = &M.as_slice()[..n * n];
    let chol = &mut chol.as_mut_slice()[..n * n];
    let rhs = &mut rhs.as_mut_slice()[..n];
    let qdd = &mut qdd.as_mut_slice()[..n];
    let stuck = &mut stuck[..n];
    let level = &level.as_slice()[..n];
    let target = &target.as_slice()[..n];
    let fric = &mut friction_torque.as_mut_slice()[..n];
    let (tau, qd) = (&mut tau[..n], &qd[..n]);
    loop {
        idx.clear();
        for (i, &s) in stuck.iter().enumerate() {
            if !s {
                idx.push(i);
            }
        }
        let k = idx.len();
        reduced_system(n, m, stuck, idx, tau, target, rhs, chol);
        factor_solve(chol, k, n, rhs)?;
        for i in 0..n {
            if stuck[i] {
                qdd[i] = target[i];
            }
        }
        for (r, &i) in idx.iter().enumerate() {
            qdd[i] = rhs[r];
        }
        // Friction each candidate needs to stick: f_s = (M·θ̈)_s − τ_s.
        let mut worst: Option<(usize, f64)> = None;
        for s in 0..n {
            if !stuck[s] {
                continue;
            }
            let mut f = -tau[s];
            for j in 0..n {
                f += m[s + j * n] * qdd[j];
            }
            fric[s] = f;
            overload(s, f, level[s], &mut worst);
        }
        let Some((s, _)) = worst else {
            return Ok(());
        };
        slip(s, stuck, level, qd, fric, tau);
    }
}

/// Factors the reduced matrix of `k` free joints in `chol` (leading dimension `n`) and solves
/// for `rhs[..k]` in place: [`ldlt_in_place`] and [`ldlt_solve`] at a literal size for
/// k ≤ 7, so that at a fixed n (the 5–7-joint instances) the loops unroll as the full solve's
/// do, where a run-time k keeps every loop and bounds check; the same arithmetic either way.
#[inline(always)]
fn factor_solve(chol: &mut [f64], k: usize, n: usize, rhs: &mut [f64]) -> Result<()> {
    macro_rules! at {
        ($k:expr) => {{
            ldlt_in_place(chol, $k, n)?;
            ldlt_solve(chol, $k, n, &mut rhs[..$k]);
        }};
    }
    match k {
        0 => {}
        1 => at!(1),
        2 => at!(2),
        3 => at!(3),
        4 => at!(4),
        5 => at!(5),
        6 => at!(6),
        7 => at!(7),
        _ => at!(k),
    }
    Ok(())
}

/// The reduced system M_FF·θ̈_F = τ_F − M_FS·a_S over the free joints `idx`: its matrix into
/// `chol` (leading dimension n) and its right-hand side into `rhs`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn reduced_system(
    n: usize,
    m: &[f64],
    stuck: &[bool],
    idx: &[usize],
    tau: &[f64],
    target: &[f64],
    rhs: &mut [f64],
    chol: &mut [f64],
) {
    for (r, &i) in idx.iter().enumerate() {
        let mut s = tau[i];
        for j in 0..n {
            if stuck[j] {
                s -= m[i + j * n] * target[j];
            }
        }
        rhs[r] = s;
        for (c, &j) in idx.iter().enumerate() {
            chol[r + c * n] = m[i + j * n];
        }
    }
}

/// Records candidate `s` in `worst` if its sticking friction `f` exceeds its `level` by a
/// larger ratio |f|/level than the worst so far (Karnopp: that one slips first). An infinite
/// level (a rigid lock) always holds.
#[inline(always)]
fn overload(s: usize, f: f64, level: f64, worst: &mut Option<(usize, f64)>) {
    let ratio = if level.is_infinite() {
        0.0
    } else {
        f.abs() / level.max(f64::MIN_POSITIVE)
    };
    if ratio > 1.0 && worst.is_none_or(|(_, r)| ratio > r) {
        *worst = Some((s, ratio));
    }
}

/// Candidate `s` slips: it leaves the stuck set with the sliding friction −level·sign(θ̇) (at
/// θ̇ = 0, against the torque it could not hold), recorded in `fric` and added to `tau`.
#[inline(always)]
fn slip(
    s: usize,
    stuck: &mut [bool],
    level: &[f64],
    qd: &[f64],
    fric: &mut [f64],
    tau: &mut [f64],
) {
    stuck[s] = false;
    let lv = level[s];
    let f = if qd[s] != 0.0 {
        -lv * qd[s].signum()
    } else {
        lv * fric[s].signum()
    };
    fric[s] = f;
    tau[s] += f;
}

/// [`stick_slip_solve`]'s Karnopp solve by the articulated-body algorithm: the same candidates,
/// the same order of slipping (the worst ratio |f|/level first), the same sliding friction,
/// with each reduced system M_FF·θ̈_F = τ_F − M_FS·a_S solved as hybrid dynamics (Featherstone
/// 2008 §9.2: the candidates are joints of prescribed acceleration `data.target`, and the
/// recursion returns the torque each must carry, (M·θ̈ + C·θ̇ + g)_s, so that the sticking
/// friction is f_s = that − τ_s). `data.rhs2` holds every torque but the sticking friction and
/// C·θ̇ + g, `data.ab` the first ABA pass at (θ, θ̇). O(n) per try, where the reduced LDLᵀ is
/// O(k³). Allocates nothing.
#[inline(always)]
pub(crate) fn stick_slip_aba<D: Dim>(
    d: D,
    model: &Model,
    data: &mut Data,
    qd: &[f64],
) -> Result<()> {
    let n = d.value();
    let Data {
        sn,
        cs,
        ab,
        rhs,
        rhs2,
        qdd,
        stuck,
        level,
        target,
        friction_torque,
        ..
    } = data;
    let armature = Some(model.reflected_inertia().as_slice());
    let tau = &mut rhs2.as_mut_slice()[..n];
    let level = &level.as_slice()[..n];
    let fric = &mut friction_torque.as_mut_slice()[..n];
    let qd = &qd[..n];
    loop {
        kernel::aba_solve(
            d,
            &model.links,
            sn,
            cs,
            armature,
            model.gravity(),
            tau,
            Some((&stuck[..n], target.as_slice())),
            ab,
            qdd.as_mut_slice(),
            rhs.as_mut_slice(),
        )?;
        let carried = &rhs.as_slice()[..n];
        let mut worst: Option<(usize, f64)> = None;
        for s in 0..n {
            if !stuck[s] {
                continue;
            }
            let f = carried[s] - tau[s];
            fric[s] = f;
            overload(s, f, level[s], &mut worst);
        }
        let Some((s, _)) = worst else {
            return Ok(());
        };
        slip(s, &mut stuck[..n], level, qd, fric, tau);
    }
}
