//! The controller and observer design for the arm at an operating point (§4.2): linear model,
//! state-feedback gain `v = v_e − K_p·x̃1 − K_v·x̃2` (optionally `− K_i·∫x̃1`), full-order observer
//! from the positions, and their digital versions.
//!
//! **Controller poles**, one real pair per joint, come from the first of:
//! 1. the options ([`DesignOptions::controller_poles`]);
//! 2. the arm's own setting (`servo_poles_rad_s` in its robot file, [`ftarm_kinematics::Robot::servo_poles`]);
//! 3. the rule of [`derived_controller_poles`]: for each joint, the stiffest pair (−ω, −ρ·ω) for
//!    which an error of [`PoleRule::design_step`] on that joint alone asks no amplifier for more
//!    than the voltage left after holding gravity at the operating point, capped where emulating
//!    the continuous gain at the sampling period stays accurate. Any arm gets a design this way.
//!
//! The paper arm's own setting (fixtures/sirts.json) is the reference set made slightly
//! stiffer: joint 1 (−7, −9), joint 2 (−14, −16), joint 3 (−13, −15), joints 4–5 (−30, −40)
//! (`ftarm_paper::controller_poles`). The reference set (`ftarm_paper::reference_controller_poles`: joints 2–3
//! (−12, −14)) leaves joint 3 a Coulomb dead band of 0.55° with the observer in the loop (see
//! [`Design::coulomb_dead_band`]): the observer, which does not model friction, holds a phantom
//! speed estimate at rest that the K_v term turns into torque. Joint 3 one rad/s stiffer brings
//! its band to 0.48°; joint 2 two rad/s stiffer keeps its amplifier below 10 V, since its command
//! carries the M23·p1·p2(joint 3)·x̃3 needed to hold the forearm's reaction at the start. The
//! rule gives that arm (−10.7, −14.3), (−8.6, −11.5), (−15.8, −21.0), (−30, −40), (−30, −40)
//! (tests/it/derived_poles.rs): the same scale, joints 1 and 3 stiffer, joint 2 softer, joints
//! 4–5 at the cap.
//!
//! Observer poles are 4× the controller's ("sufficiently negative", §4.2) for any arm. The
//! controller runs at the sampling period with the continuous gain (emulation; the fastest pole
//! −40 rad/s times T = 1 ms is 0.04, well inside the range where emulation is accurate, which is
//! the rule's cap), and the observer is designed exactly on the sampled model (poles e^{p·T}).
//!
//! **Integral action** augments the state with z = ∫(y − θe) dt: ż = C·x̃, and
//! `v = v_e − K·x̃ − K_i·z`. With the canonical method each joint gets a pole triple, its
//! characteristic polynomial s³ + c2·s² + c1·s + c0 = Π(s − p_k) giving
//! `K_i = B2⁻¹·diag(c0)`, `K_p = B2⁻¹·(A21 + diag(c1))`, `K_v = B2⁻¹·(A22 + diag(c2))`
//! (the second-order block form of [`crate::place::canonical`] one order up). The integrator
//! runs only while the joint is within `band` of its target (conditional integration, against
//! wind-up during the large move); outside the band the loop is the PD part s² + c2·s + c1.
//!
//! **Integral action by default where the poles are derived** ([`IntegralChoice::Auto`], the
//! default of [`DesignOptions::integral`]). A real arm tuned by the rule rests wherever its
//! joints' static friction balances the PD torque: the Coulomb dead band
//! ([`Design::coulomb_dead_band`]) is 1–2° on the 7R arms of fixtures/robots. A user expects
//! the arm to reach its operating point, so where the poles are derived the design adds
//! integral action with [`IntegralOptions::default()`], and:
//! - the rule budgets the proportional gain the loop runs, that of the triple:
//!   c1 = ρ·ω² + |p_i|·(1 + ρ)·ω ([`derived_integral_poles`]) — a design step still fits the
//!   voltage budget, so the integral action adds no saturation on the move;
//! - the band is widened to 1.1 × the widest dead band of the PD part where that exceeds the
//!   default 0.5°: the integrator must reach where friction can hold the joint, or it never
//!   starts (the loop has one band for all joints, so the widest joint sets it). The
//!   conditional integration is also the anti-windup: in the fault-free loop a joint inside
//!   the band asks far less than the budget (which holds a 20° step). A joint held inside the
//!   band against a saturated amplifier would still integrate: the loop does not stop the
//!   integrator on saturation;
//! - [`Design::integral_source`] says it came from the default ([`IntegralSource::Default`]).
//!
//! Where the poles are given by the options or by the robot file (the paper arm's
//! `servo_poles_rad_s`), and with LQR, the default stays plain state feedback, so the paper's
//! numbers are unchanged; [`IntegralChoice::On`] / [`IntegralChoice::Off`] decide explicitly.
//! The fdi monitor works on the commanded voltage and the measurement, not on the control law,
//! so it is indifferent to the choice.

use crate::arm::Arm;
use crate::discretise::{Discrete, map_poles, zoh};
use crate::error::{ControlError, Result};
use crate::linearise::{LinearModel, linearise_at};
use crate::lqr::{KalmanWeights, LqrWeights, dkalman, dlqr, kalman, lqr};
use crate::observer::{DiscreteObserver, Observer};
use crate::operating_point::OperatingPoint;
use crate::place::{Method, PlaceOptions, Placement, canonical, place, place_observer};
use crate::poles::{PoleSet, eigenvalues, match_poles};
use crate::riccati::RiccatiOptions;
use crate::structure::{StructureReport, controllability, observability};
use nalgebra::{Complex, DMatrix};
use serde::Serialize;

/// Sampling period of the digital controller by default [s].
pub const DEFAULT_PERIOD: f64 = 1e-3;

/// Where a design's controller poles came from (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PoleSource {
    /// [`DesignOptions::controller_poles`].
    Given,
    /// The robot file's `servo_poles_rad_s`.
    Robot,
    /// [`derived_controller_poles`].
    Derived,
}

/// The rule that derives a pole pair per joint ([`derived_controller_poles`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoleRule {
    /// The error on one joint [rad] that may use the whole voltage budget. Default 20°: a move
    /// larger than that saturates the amplifier briefly (as the paper's 60° move does on
    /// joint 1), a smaller one never does.
    pub design_step: f64,
    /// ρ ≥ 1 in the pair (−ω, −ρ·ω): two real poles, no overshoot. Default 4/3 (the paper
    /// table's ratios run from 1.15 to 1.33).
    pub ratio: f64,
    /// Cap on |p|·T for the faster pole at the sampling period T. Default 0.04 (−40 rad/s at
    /// 1 ms, the paper table's fastest).
    pub max_pole_period: f64,
    /// The slowest ω allowed [rad/s] (a joint whose budget affords less gets this, and its
    /// amplifier saturates on a design step). Default 1 rad/s.
    pub min_pole: f64,
}

impl Default for PoleRule {
    fn default() -> Self {
        Self {
            design_step: 20f64.to_radians(),
            ratio: 4.0 / 3.0,
            max_pole_period: 0.04,
            min_pole: 1.0,
        }
    }
}

/// One pole pair (−ω_i, −ρ·ω_i) per joint from the linear model at the operating point and the
/// amplifier's voltage budget b_k = V_max,k − |v_e,k| (module docs).
///
/// With the canonical gain `K_p = B2⁻¹·(A21 + diag(c1))`, c1 = ρ·ω², an error Δ on joint i alone
/// asks amplifier k for `|v_k| ≤ Δ·(|(B2⁻¹·A21)_ki| + c1_i·|(B2⁻¹)_ki|)`; the rule takes the
/// largest c1_i keeping every |v_k| ≤ b_k at Δ = `design_step`, then clamps ω_i to
/// [`min_pole`, `max_pole_period`/(ρ·T)]. Any number of joints; the velocity term K_v is zero at
/// the step's first instant and not budgeted.
///
/// [`min_pole`]: PoleRule::min_pole
/// [`max_pole_period`]: PoleRule::max_pole_period
pub fn derived_controller_poles(
    lin: &LinearModel,
    op: &OperatingPoint,
    dt: f64,
    rule: &PoleRule,
) -> Result<Vec<Complex<f64>>> {
    derive_poles(lin, op, dt, rule, None)
}

/// [`derived_controller_poles`] for a loop with integral action `integral`: joint i's
/// proportional gain is then set by c1 = ρ·ω² + |p_i|·(1 + ρ)·ω (the triple (−ω, −ρ·ω, p_i)),
/// not ρ·ω², so the rule solves that for the budgeted c1 — the loop outside the integral band
/// runs exactly that K_p, and the budget keeps holding. With the default integral poles
/// (p_i = −min(3, ω/2)) the equation depends on the branch: ω = √(c1/(ρ + (1 + ρ)/2)) where
/// that ω ≤ 6, else the quadratic with |p_i| = 3 (the two agree at ω = 6).
pub fn derived_integral_poles(
    lin: &LinearModel,
    op: &OperatingPoint,
    dt: f64,
    rule: &PoleRule,
    integral: &IntegralOptions,
) -> Result<Vec<Complex<f64>>> {
    derive_poles(lin, op, dt, rule, Some(integral))
}

/// The pole rule's figures and the sample time are positive, and the ratio ≥ 1.
fn check_rule(rule: &PoleRule, dt: f64) -> Result<()> {
    let positive = [
        ("pole_rule.design_step", rule.design_step),
        ("pole_rule.max_pole_period", rule.max_pole_period),
        ("pole_rule.min_pole", rule.min_pole),
        ("dt", dt),
    ];
    for (name, v) in positive {
        if !(v.is_finite() && v > 0.0) {
            return Err(ControlError::InvalidOption {
                name: name.to_owned(),
                reason: format!("{v} is not a positive number"),
            });
        }
    }
    if !(rule.ratio.is_finite() && rule.ratio >= 1.0) {
        return Err(ControlError::InvalidOption {
            name: "pole_rule.ratio".to_owned(),
            reason: format!("{} is not a number ≥ 1", rule.ratio),
        });
    }
    Ok(())
}

fn derive_poles(
    lin: &LinearModel,
    op: &OperatingPoint,
    dt: f64,
    rule: &PoleRule,
    integral: Option<&IntegralOptions>,
) -> Result<Vec<Complex<f64>>> {
    check_rule(rule, dt)?;
    let n = lin.dof();
    if let Some(int) = integral
        && !int.poles.is_empty()
        && int.poles.len() != n
    {
        return Err(ControlError::PoleCount {
            expected: n,
            got: int.poles.len(),
        });
    }
    let b2 = lin.B.view((n, 0), (n, n)).into_owned();
    let a21 = lin.A.view((n, 0), (n, n)).into_owned();
    let b2_inv = b2.try_inverse().ok_or_else(|| ControlError::Singular {
        what: "input block B2".to_owned(),
        rcond: 0.0,
    })?;
    let gravity = &b2_inv * &a21;
    let w_max = rule.max_pole_period / (rule.ratio * dt);
    let w_min = rule.min_pole.min(w_max);
    let mut poles = Vec::with_capacity(2 * n);
    for i in 0..n {
        let mut c1 = f64::INFINITY;
        for k in 0..n {
            let per_c1 = b2_inv[(k, i)].abs();
            if per_c1 <= f64::EPSILON * b2_inv[(i, i)].abs() {
                continue;
            }
            let budget = (op.v_limit[k] - op.v_e[k].abs()).max(0.0);
            c1 = c1.min((budget / rule.design_step - gravity[(k, i)].abs()) / per_c1);
        }
        let c1 = c1.max(0.0);
        let rho = rule.ratio;
        // ρ·ω² + a·(1 + ρ)·ω = c1 for a fixed integral pole magnitude a.
        let with_pole = |a: f64| {
            let b = a * (1.0 + rho);
            (-b + (b * b + 4.0 * rho * c1).sqrt()) / (2.0 * rho)
        };
        let w = match integral {
            None => (c1 / rho).sqrt(),
            Some(int) if !int.poles.is_empty() => with_pole(int.poles[i].norm()),
            Some(_) => {
                // p_i = −ω/2 while ω ≤ 6, then −3 ([`IntegralOptions::poles`]).
                let w = (c1 / (rho + 0.5 * (1.0 + rho))).sqrt();
                if w <= 2.0 * DEFAULT_INTEGRAL_POLE_CAP {
                    w
                } else {
                    with_pole(DEFAULT_INTEGRAL_POLE_CAP)
                }
            }
        }
        .clamp(w_min, w_max);
        poles.push(Complex::new(-w, 0.0));
        poles.push(Complex::new(-rule.ratio * w, 0.0));
    }
    Ok(poles)
}

/// The fastest default integral pole [rad/s] ([`IntegralOptions::poles`]).
const DEFAULT_INTEGRAL_POLE_CAP: f64 = 3.0;

/// Options of the integral action.
#[derive(Debug, Clone, PartialEq)]
pub struct IntegralOptions {
    /// One integral pole per joint [rad/s] (joint i's triple is its controller pair plus this
    /// pole). Empty (default): −min(3, ω_i/2) rad/s for joint i, ω_i its slower controller
    /// pole's magnitude — slow enough to leave the transient to the PD part, fast enough to
    /// remove the Coulomb offset within about a second (−3 rad/s on every joint of the paper's
    /// arm).
    pub poles: Vec<Complex<f64>>,
    /// Joint i integrates only while |y_i − θe_i| < band [rad]. Default 0.5°: about the
    /// Coulomb dead band of plain state feedback, so the integrator works only on the offset
    /// friction leaves, not on the transient.
    pub band: f64,
}

impl Default for IntegralOptions {
    fn default() -> Self {
        Self {
            poles: Vec::new(),
            band: 0.5f64.to_radians(),
        }
    }
}

/// Whether the design adds integral action ([`DesignOptions::integral`]).
#[derive(Debug, Clone, PartialEq, Default)]
pub enum IntegralChoice {
    /// Plain state feedback.
    Off,
    /// Integral action with these options.
    On(IntegralOptions),
    /// The default: integral action with [`IntegralOptions::default()`] where the controller
    /// poles are derived ([`PoleSource::Derived`]), plain state feedback where they are given
    /// by the options or by the robot file, and with the LQR method (module docs).
    #[default]
    Auto,
}

impl From<Option<IntegralOptions>> for IntegralChoice {
    /// `Some` → [`IntegralChoice::On`], `None` → [`IntegralChoice::Off`].
    fn from(o: Option<IntegralOptions>) -> Self {
        o.map_or(Self::Off, Self::On)
    }
}

/// Where a design's integral action came from ([`Design::integral_source`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum IntegralSource {
    /// [`IntegralChoice::On`] in the options.
    Given,
    /// [`IntegralChoice::Auto`] on derived poles.
    Default,
}

/// Options of the design.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignOptions {
    /// Placement method of the controller. Default [`Method::Canonical`] (the paper's route).
    pub method: Method,
    /// Placement method of the observer. Default [`Method::Canonical`] (observability form).
    pub observer_method: Method,
    /// Controller poles, 2n, joint by joint for the canonical method. Empty (default): the
    /// robot's own `servo_poles_rad_s`, or else [`derived_controller_poles`] (module docs).
    pub controller_poles: Vec<Complex<f64>>,
    /// The rule deriving the poles when neither the options nor the robot give them.
    pub pole_rule: PoleRule,
    /// Observer poles (2n); `None` (default): `observer_factor` × the controller poles.
    pub observer_poles: Option<Vec<Complex<f64>>>,
    /// Ratio of observer to controller poles when `observer_poles` is `None`. Default 4.
    pub observer_factor: f64,
    /// Sampling period of the digital implementation [s]. Default [`DEFAULT_PERIOD`] (1 ms).
    pub dt: f64,
    /// Integral action. Default [`IntegralChoice::Auto`]: on where the controller poles are
    /// derived, off where the options or the robot file give them (module docs).
    pub integral: IntegralChoice,
    /// Placement tunables.
    pub place: PlaceOptions,
    /// LQR weights, used when `method` is [`Method::Lqr`] (then `controller_poles` is
    /// ignored). Default `None`.
    pub lqr: Option<LqrWeights>,
    /// Kalman noise covariances, used when `observer_method` is [`Method::Kalman`] (then
    /// `observer_poles` and `observer_factor` are ignored). Default `None`.
    pub kalman: Option<KalmanWeights>,
    /// Riccati solver tunables (LQR and Kalman).
    pub riccati: RiccatiOptions,
}

impl Default for DesignOptions {
    fn default() -> Self {
        Self {
            method: Method::Canonical,
            observer_method: Method::Canonical,
            controller_poles: Vec::new(),
            pole_rule: PoleRule::default(),
            observer_poles: None,
            observer_factor: 4.0,
            dt: DEFAULT_PERIOD,
            integral: IntegralChoice::Auto,
            place: PlaceOptions::default(),
            lqr: None,
            kalman: None,
            riccati: RiccatiOptions::default(),
        }
    }
}

/// The digital parts of a design at period `dt`.
#[derive(Debug, Clone, PartialEq)]
pub struct DigitalDesign {
    /// ZOH model (Φ, Γ) of the linear model.
    pub model: Discrete,
    /// The exact discrete observer (poles e^{p·T}), or the sampled Kalman predictor.
    pub observer: DiscreteObserver,
    /// Its placement on (Φ, C): L_d, and the achieved discrete poles.
    pub observer_placement: Placement,
    /// With LQR: the sampled regulator on (Φ, Γ) (the DARE), which the digital loop runs; `None`
    /// for pole placement (the digital loop emulates the continuous K).
    pub controller_placement: Option<Placement>,
    /// Closed-loop poles of the sampled controller + plant, eig(Φ − Γ·K) with the K the digital
    /// loop runs (state feedback on the true state).
    pub controller_poles_z: Vec<Complex<f64>>,
}

/// A complete design for the arm at one operating point.
#[derive(Debug, Clone, PartialEq)]
pub struct Design {
    /// The operating point (θe, v_e).
    pub op: OperatingPoint,
    /// The linear model of eq. 6 at it.
    pub lin: LinearModel,
    /// Controllability of (A, B).
    pub controllability: StructureReport,
    /// Observability of (A, C).
    pub observability: StructureReport,
    /// The controller placement: K (n×2n), or [K, K_i] (n×3n) with integral action, and the
    /// achieved closed-loop poles.
    pub controller: Placement,
    /// The continuous observer placement: L (2n×n) and eig(A − L·C).
    pub observer: Placement,
    /// The requested observer poles (continuous) [rad/s].
    pub observer_poles: Vec<Complex<f64>>,
    /// Where the controller poles came from (`None` with LQR, which places none).
    pub controller_pole_source: Option<PoleSource>,
    /// Integral action settings, if any (poles filled in).
    pub integral: Option<IntegralOptions>,
    /// Where the integral action came from; `None` without integral action.
    pub integral_source: Option<IntegralSource>,
    /// The digital implementation.
    pub digital: DigitalDesign,
}

impl Design {
    /// Number of joints n.
    pub fn dof(&self) -> usize {
        self.lin.dof()
    }

    /// The state-feedback gain K = [K_p, K_v] (n×2n) [V/rad, V·s/rad].
    pub fn k(&self) -> DMatrix<f64> {
        let n = self.dof();
        self.controller.k.columns(0, 2 * n).into_owned()
    }

    /// The gain the digital loop runs: the sampled LQR gain (DARE on the ZOH model) with
    /// [`Method::Lqr`], else the continuous K (emulation).
    pub fn k_digital(&self) -> DMatrix<f64> {
        match &self.digital.controller_placement {
            Some(p) => p.k.clone(),
            None => self.k(),
        }
    }

    /// The integral gain K_i (n×n) [V/(rad·s)], if the design has integral action.
    pub fn k_i(&self) -> Option<DMatrix<f64>> {
        let n = self.dof();
        (self.controller.k.ncols() == 3 * n)
            .then(|| self.controller.k.columns(2 * n, n).into_owned())
    }

    /// The largest steady-state offset [rad] per joint that static (Coulomb) friction can hold
    /// under plain state feedback with the observer, from the linear model: with a constant
    /// friction torque f at the joints, ẋ = A·x − B·K·x̂ + D·f, D = [0; M⁻¹], and the observer
    /// error e = x − x̂ obeys ė = (A − L·C)·e + D·f (the observer does not model friction). At
    /// rest, e = −(A − L·C)⁻¹·D·f and x = −(A − B·K)⁻¹·(B·K·e + D·f) = G·f. Any f with
    /// |f_j| ≤ N·Fs_j can hold the arm, so the bound on joint i is Σ_j |G_ij|·N·Fs_j.
    ///
    /// `coulomb` gives N·Fs per joint [N·m]. `None` when a matrix is singular. Meaningful
    /// without integral action (which removes the offset).
    pub fn coulomb_dead_band(&self, coulomb: &[f64]) -> Option<Vec<f64>> {
        let n = self.dof();
        assert_eq!(coulomb.len(), n, "one Coulomb level per joint");
        let g = self.friction_offset_gain(true)?;
        Some(
            (0..n)
                .map(|i| (0..n).map(|j| g[(i, j)].abs() * coulomb[j]).sum())
                .collect(),
        )
    }

    /// The static map G (n×n) [rad/(N·m)] from a constant friction torque f at the joints to
    /// the rest offset θ − θe = G·f under plain state feedback (see
    /// [`Design::coulomb_dead_band`]). With `through_observer` the feedback uses the observer's
    /// estimate, biased at rest because the observer does not model f:
    /// G = rows 1…n of −(A − B·K)⁻¹·(D − B·K·(A − L·C)⁻¹·D); without it, feedback on the true
    /// state, G = rows 1…n of −(A − B·K)⁻¹·D. `None` when a matrix is singular.
    pub fn friction_offset_gain(&self, through_observer: bool) -> Option<DMatrix<f64>> {
        let n = self.dof();
        let k = self.k();
        let l = &self.observer.k;
        let (a, b, c) = (&self.lin.A, &self.lin.B, &self.lin.C);
        let minv = self.lin.M.clone().try_inverse()?;
        let mut d = DMatrix::zeros(2 * n, n);
        d.view_mut((n, 0), (n, n)).copy_from(&minv);
        let rhs = if through_observer {
            let e = (a - l * c).lu().solve(&d)? * -1.0;
            b * &k * e + &d
        } else {
            d
        };
        let g = (a - b * &k).lu().solve(&rhs)? * -1.0;
        Some(g.rows(0, n).into_owned())
    }

    /// The continuous observer (A, B, C, L).
    pub fn continuous_observer(&self) -> Observer {
        Observer {
            A: self.lin.A.clone(),
            B: self.lin.B.clone(),
            C: self.lin.C.clone(),
            L: self.observer.k.clone(),
        }
    }
}

/// Designs controller and observer for `arm` at `op` (see the module docs).
///
/// Errors: the linearisation's (NaN, missing parameters), uncontrollable / unobservable
/// linear model, pole lists of the wrong length or not self-conjugate, infeasible placements,
/// invalid options.
pub fn design(arm: &Arm, op: &OperatingPoint, opts: &DesignOptions) -> Result<Design> {
    let n = arm.dof();
    if !(opts.observer_factor.is_finite() && opts.observer_factor > 0.0) {
        return Err(ControlError::InvalidOption {
            name: "observer_factor".to_owned(),
            reason: format!("{} is not a positive number", opts.observer_factor),
        });
    }
    let lin = linearise_at(arm, op)?;
    let ctrb = controllability(&lin.A, &lin.B, &opts.place.structure)?;
    let obsv = observability(&lin.A, &lin.C, &opts.place.structure)?;
    if !(opts.dt.is_finite() && opts.dt > 0.0) {
        return Err(ControlError::InvalidOption {
            name: "dt".to_owned(),
            reason: format!("{} s is not a positive number", opts.dt),
        });
    }
    let model = zoh(&lin.A, &lin.B, opts.dt)?;
    let (pole_source, asked, integral_source, resolved) = resolve_poles(arm, &lin, op, opts)?;
    let integral = asked.as_ref().map(|int| resolve_integral(&resolved, int));
    let (controller, controller_d) = controller_design(
        &lin,
        &model,
        &resolved,
        integral.as_ref(),
        integral_source,
        opts,
    )?;
    // The controller's poles: requested ones, or for LQR the Hamiltonian's stable eigenvalues
    // (which the default observer poles are a multiple of).
    let cp: Vec<Complex<f64>> = if opts.method == Method::Lqr {
        controller.requested.clone()
    } else {
        resolved
    };
    let (observer, observer_poles, observer_placement) = observer_design(&lin, &model, &cp, opts)?;
    let observer_d =
        DiscreteObserver::exact(&lin.A, &lin.B, &lin.C, &observer_placement.k, opts.dt)?;
    let k = match &controller_d {
        Some(d) => d.k.clone(),
        None => controller.k.columns(0, 2 * n).into_owned(),
    };
    let controller_poles_z = eigenvalues(&(&model.phi - &model.gamma * &k))?;
    let mut d = Design {
        op: op.clone(),
        lin,
        controllability: ctrb,
        observability: obsv,
        controller,
        observer,
        observer_poles,
        controller_pole_source: if opts.method == Method::Lqr {
            None
        } else {
            Some(pole_source)
        },
        integral,
        integral_source,
        digital: DigitalDesign {
            model,
            observer: observer_d,
            observer_placement,
            controller_placement: controller_d,
            controller_poles_z,
        },
    };
    if integral_source == Some(IntegralSource::Default) {
        widen_band_over_dead_band(&mut d, arm);
    }
    Ok(d)
}

/// Where the controller's poles come from (given, the robot file's servo poles, or derived
/// from the voltage budget), the integral action asked for before its poles are filled in,
/// and the resolved poles.
#[allow(clippy::type_complexity)]
fn resolve_poles(
    arm: &Arm,
    lin: &LinearModel,
    op: &OperatingPoint,
    opts: &DesignOptions,
) -> Result<(
    PoleSource,
    Option<IntegralOptions>,
    Option<IntegralSource>,
    Vec<Complex<f64>>,
)> {
    let lqr_method = opts.method == Method::Lqr;
    let robot_poles = arm.robot().servo_poles();
    let pole_source = if !opts.controller_poles.is_empty() {
        PoleSource::Given
    } else if robot_poles.is_some() {
        PoleSource::Robot
    } else {
        PoleSource::Derived
    };
    // The integral action asked for, before its poles are filled in.
    let (asked, integral_source) = match &opts.integral {
        IntegralChoice::Off => (None, None),
        IntegralChoice::On(int) => (Some(int.clone()), Some(IntegralSource::Given)),
        // LQR places no poles of ours: the derived ones are not used, nor is the default
        // integral action.
        IntegralChoice::Auto if pole_source == PoleSource::Derived && !lqr_method => (
            Some(IntegralOptions::default()),
            Some(IntegralSource::Default),
        ),
        IntegralChoice::Auto => (None, None),
    };
    let resolved: Vec<Complex<f64>> = match (pole_source, robot_poles) {
        (PoleSource::Given, _) => opts.controller_poles.clone(),
        (PoleSource::Robot, Some(p)) => p.iter().flatten().map(|&r| Complex::new(r, 0.0)).collect(),
        _ => derive_poles(lin, op, opts.dt, &opts.pole_rule, asked.as_ref())?,
    };
    Ok((pole_source, asked, integral_source, resolved))
}

/// The controller: LQR on the continuous and the sampled model, or the placement of the
/// resolved poles (with the integral action if asked), continuous only.
fn controller_design(
    lin: &LinearModel,
    model: &Discrete,
    resolved: &[Complex<f64>],
    integral: Option<&IntegralOptions>,
    integral_source: Option<IntegralSource>,
    opts: &DesignOptions,
) -> Result<(Placement, Option<Placement>)> {
    let n = lin.A.nrows() / 2;
    if opts.method == Method::Lqr {
        let w = opts
            .lqr
            .as_ref()
            .ok_or_else(|| ControlError::InvalidOption {
                name: "lqr".to_owned(),
                reason: "the LQR method needs the weights Q and R".to_owned(),
            })?;
        if integral_source == Some(IntegralSource::Given) {
            return Err(ControlError::InvalidOption {
                name: "integral".to_owned(),
                reason: "integral action is designed by pole placement, not with the LQR method"
                    .to_owned(),
            });
        }
        let c = lqr(&lin.A, &lin.B, w, &opts.riccati)?.placement;
        let d = dlqr(&model.phi, &model.gamma, w, opts.dt, &opts.riccati)?.placement;
        Ok((c, Some(d)))
    } else {
        if resolved.len() != 2 * n {
            return Err(ControlError::PoleCount {
                expected: 2 * n,
                got: resolved.len(),
            });
        }
        let c = match integral {
            None => place(&lin.A, &lin.B, resolved, opts.method, &opts.place)?,
            Some(int) => place_integral(lin, resolved, int, opts)?,
        };
        Ok((c, None))
    }
}

/// The observer: Kalman (continuous and sampled), or the placement of the observer poles
/// (given, or the controller's times `observer_factor`) with its exact discrete counterpart
/// (poles e^{pT}). Returns (continuous, its poles, discrete).
fn observer_design(
    lin: &LinearModel,
    model: &Discrete,
    cp: &[Complex<f64>],
    opts: &DesignOptions,
) -> Result<(Placement, Vec<Complex<f64>>, Placement)> {
    if opts.observer_method == Method::Kalman {
        let w = opts
            .kalman
            .as_ref()
            .ok_or_else(|| ControlError::InvalidOption {
                name: "kalman".to_owned(),
                reason: "the Kalman observer needs the noise covariances W and V".to_owned(),
            })?;
        let o = kalman(&lin.A, &lin.C, w, &opts.riccati)?.placement;
        let d = dkalman(&lin.A, &lin.B, &lin.C, w, opts.dt, &opts.riccati)?.placement;
        let poles = o.requested.clone();
        Ok((o, poles, d))
    } else {
        let observer_poles: Vec<Complex<f64>> = match &opts.observer_poles {
            Some(p) => p.clone(),
            None => cp.iter().map(|p| p * opts.observer_factor).collect(),
        };
        let observer = place_observer(
            &lin.A,
            &lin.C,
            &observer_poles,
            opts.observer_method,
            &opts.place,
        )?;
        // Digital: exact discrete observer (poles e^{pT}).
        let zpoles = map_poles(&observer_poles, opts.dt);
        let observer_placement = place_observer(
            &model.phi,
            &lin.C,
            &zpoles,
            opts.observer_method,
            &opts.place,
        )?;
        Ok((observer, observer_poles, observer_placement))
    }
}

/// Margin of the default integral band over the PD part's Coulomb dead band.
const BAND_OVER_DEAD_BAND: f64 = 1.1;

/// The default integral action's band, widened to [`BAND_OVER_DEAD_BAND`] × the largest
/// Coulomb dead band of the design's PD part ([`Design::coulomb_dead_band`]) where that is
/// wider than [`IntegralOptions::default()`]'s: conditional integration only works if the
/// joint can come to rest inside the band, and on a real arm with derived poles static friction
/// holds it up to a few degrees out (the xArm7's joint 3: 2°), which a 0.5° band would never
/// reach. The band is one figure for all joints (the loop's), so the widest joint sets it.
fn widen_band_over_dead_band(d: &mut Design, arm: &Arm) {
    let coulomb = arm.model().coulomb_joint();
    let Some(dead) = d.coulomb_dead_band(coulomb.as_slice()) else {
        return;
    };
    let widest = dead.iter().copied().fold(0.0, f64::max);
    if let Some(int) = &mut d.integral {
        int.band = int.band.max(BAND_OVER_DEAD_BAND * widest);
    }
}

/// The integral options with their poles filled in when empty: −min(3, ω_i/2) rad/s for joint
/// i, ω_i the slower pole of its pair `cp[2i..2i+2]` ([`IntegralOptions::poles`]).
fn resolve_integral(cp: &[Complex<f64>], int: &IntegralOptions) -> IntegralOptions {
    let poles = if int.poles.is_empty() {
        cp.chunks(2)
            .map(|pair| {
                let slow = pair.iter().map(|p| p.norm()).fold(f64::INFINITY, f64::min);
                Complex::new(-(0.5 * slow).min(DEFAULT_INTEGRAL_POLE_CAP), 0.0)
            })
            .collect()
    } else {
        int.poles.clone()
    };
    IntegralOptions {
        poles,
        band: int.band,
    }
}

/// The augmented placement with integral action: (A_a, B_a) = ([[A, 0], [C, 0]], [B; 0]).
fn place_integral(
    lin: &LinearModel,
    cp: &[Complex<f64>],
    int: &IntegralOptions,
    opts: &DesignOptions,
) -> Result<Placement> {
    let n = lin.dof();
    let poles = &int.poles;
    if poles.len() != n {
        return Err(ControlError::PoleCount {
            expected: n,
            got: poles.len(),
        });
    }
    if !(int.band.is_finite() && int.band > 0.0) {
        return Err(ControlError::InvalidOption {
            name: "integral.band".to_owned(),
            reason: format!("{} rad is not a positive number", int.band),
        });
    }
    if let Some(p) = poles.iter().find(|p| p.im != 0.0) {
        return Err(ControlError::UnpairedPole { re: p.re, im: p.im });
    }
    let mut aa = DMatrix::zeros(3 * n, 3 * n);
    aa.view_mut((0, 0), (2 * n, 2 * n)).copy_from(&lin.A);
    aa.view_mut((2 * n, 0), (n, 2 * n)).copy_from(&lin.C);
    let mut ba = DMatrix::zeros(3 * n, n);
    ba.view_mut((0, 0), (2 * n, n)).copy_from(&lin.B);
    // All 3n poles, joint by joint: (p1, p2, p_i).
    let mut all = Vec::with_capacity(3 * n);
    for i in 0..n {
        all.extend_from_slice(&[cp[2 * i], cp[2 * i + 1], poles[i]]);
    }
    match opts.method {
        Method::Robust | Method::Lqr | Method::Kalman => {
            place(&aa, &ba, &all, opts.method, &opts.place)
        }
        Method::Canonical => canonical_integral(lin, cp, poles, (&aa, &ba), all, opts),
    }
}

/// The integral design by the canonical method: per joint, s³ + c2·s² + c1·s + c0 =
/// (s − p1)(s − p2)(s − p3) on the second-order form.
fn canonical_integral(
    lin: &LinearModel,
    cp: &[Complex<f64>],
    poles: &[Complex<f64>],
    (aa, ba): (&DMatrix<f64>, &DMatrix<f64>),
    all: Vec<Complex<f64>>,
    opts: &DesignOptions,
) -> Result<Placement> {
    let n = lin.dof();
    PoleSet::new(&all)?;
    crate::structure::require_controllable(aa, ba, &opts.place.structure)?;
    let so =
        canonical::second_order_form(&lin.A, &lin.B, &opts.place.structure).ok_or_else(|| {
            ControlError::Structure {
                method: "canonical".to_owned(),
                reason: "integral action with the canonical method needs the second-order form"
                    .to_owned(),
            }
        })?;
    // Per joint: s³ + c2 s² + c1 s + c0 = (s − p1)(s − p2)(s − p3).
    let mut kp_rhs = so.a21.clone();
    let mut kv_rhs = so.a22.clone();
    let mut ki_rhs = DMatrix::zeros(n, n);
    for i in 0..n {
        let (p1, p2, p3) = (cp[2 * i], cp[2 * i + 1], poles[i]);
        let c2 = -(p1 + p2 + p3).re;
        let c1 = (p1 * p2 + p1 * p3 + p2 * p3).re;
        let c0 = -(p1 * p2 * p3).re;
        kp_rhs[(i, i)] += c1;
        kv_rhs[(i, i)] += c2;
        ki_rhs[(i, i)] = c0;
    }
    let lu = so.b2.clone().lu();
    let solve = |m: &DMatrix<f64>| {
        lu.solve(m).ok_or(ControlError::Singular {
            what: "input block B2".to_owned(),
            rcond: 0.0,
        })
    };
    let mut k = DMatrix::zeros(n, 3 * n);
    k.view_mut((0, 0), (n, n)).copy_from(&solve(&kp_rhs)?);
    k.view_mut((0, n), (n, n)).copy_from(&solve(&kv_rhs)?);
    k.view_mut((0, 2 * n), (n, n)).copy_from(&solve(&ki_rhs)?);
    let achieved = eigenvalues(&(aa - ba * &k))?;
    Ok(Placement {
        k,
        method: Method::Canonical,
        variant: "second_order_block_integral",
        achieved: match_poles(&all, &achieved),
        requested: all,
        eigenvector_condition: None,
        sweeps: 0,
    })
}
