//! The articulated-body algorithm against the CRBA path (CRBA + RNEA + LDLᵀ of M), two
//! independent solutions of M(θ)·θ̈ = τ − C·θ̇ − g: rigid (`aba` against `forward_dynamics`)
//! and actuated (`state_derivative` with `ForwardAlgorithm::Aba` against `Crba`, the reflected
//! rotor inertia as armature), on every arm in fixtures/ and on seeded random chains up to
//! n = 48, moving, inside the Karnopp stick band, with locked joints and slipping brakes, with
//! stops and faults. Tolerance 1e-12, normwise relative.

use crate::common;

use common::chain::random_chain;
use ftarm_dynamics::{
    CoulombFriction, Data, DynamicsOptions, FaultEffects, ForwardAlgorithm, Model, StopOptions,
    aba, forward_dynamics, state_derivative,
};
use ftarm_kinematics::Robot;
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::PathBuf;

const TOL: f64 = 1e-12;

/// ‖a − b‖∞ ≤ TOL·‖b‖∞ (with a floor of 1e-300 so that two zero vectors agree).
fn close(what: &str, a: &[f64], b: &[f64]) -> std::result::Result<(), String> {
    let scale = b.iter().fold(1e-300_f64, |s, x| s.max(x.abs()));
    let err = common::max_abs_diff(a, b);
    if err <= TOL * scale {
        Ok(())
    } else {
        Err(format!(
            "{what}: off by {err:e} (scale {scale:e})\n  aba  {a:?}\n  crba {b:?}"
        ))
    }
}

/// Every robot of fixtures/: fixtures/sirts.json and each robot file and URDF of
/// fixtures/robots/ (a URDF on its default chain, unless a robot file there names it: the
/// robot file chooses its chain, e.g. the Panda's hand among its fingers).
fn fixture_robots() -> Vec<(String, Robot)> {
    let root = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures"));
    let mut paths = vec![root.join("sirts.json")];
    let mut dir: Vec<PathBuf> = std::fs::read_dir(root.join("robots"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json" || e == "urdf"))
        .collect();
    dir.sort();
    let files: Vec<String> = dir
        .iter()
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .map(|p| std::fs::read_to_string(p).unwrap())
        .collect();
    dir.retain(|p| {
        let name = format!("\"{}\"", p.file_name().unwrap().to_string_lossy());
        p.extension().is_some_and(|e| e == "json") || !files.iter().any(|f| f.contains(&name))
    });
    paths.extend(dir);
    let robots: Vec<_> = paths
        .iter()
        .map(|p| {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            let robot = Robot::from_file(p).unwrap_or_else(|e| panic!("{name}: {e}"));
            (name, robot)
        })
        .collect();
    assert!(robots.len() >= 10, "the fixture arms: {}", robots.len());
    robots
}

/// The four instances to compare: the size's own (`Model::new`) and `Dyn`, each on ABA and CRBA.
fn pair(robot: &Robot, general: bool) -> (Model, Model) {
    let m = if general {
        Model::new_general(robot)
    } else {
        Model::new(robot)
    }
    .unwrap();
    (
        m.clone().with_forward_algorithm(ForwardAlgorithm::Aba),
        m.with_forward_algorithm(ForwardAlgorithm::Crba),
    )
}

/// A seeded state within ±π (θ), ±2 rad/s (θ̇), ±8 V, ±5 N·m.
fn state(n: usize, rng: &mut ChaCha8Rng) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
    let pi = std::f64::consts::PI;
    let q = (0..n).map(|_| rng.random_range(-pi..pi)).collect();
    let qd = (0..n).map(|_| rng.random_range(-2.0..2.0)).collect();
    let v = (0..n).map(|_| rng.random_range(-8.0..8.0)).collect();
    let tau = (0..n).map(|_| rng.random_range(-5.0..5.0)).collect();
    (q, qd, v, tau)
}

#[test]
fn rigid_aba_matches_crba_on_every_fixture_arm() {
    let mut rng = ChaCha8Rng::seed_from_u64(26);
    for (name, robot) in fixture_robots() {
        for general in [false, true] {
            let model = Model::new_general(&robot).unwrap();
            let model = if general {
                model
            } else {
                Model::new(&robot).unwrap()
            };
            let mut d = Data::new(&model);
            for k in 0..16 {
                let (q, qd, _, tau) = state(model.dof(), &mut rng);
                let a = aba(&model, &mut d, &q, &qd, &tau).unwrap().clone();
                let b = forward_dynamics(&model, &mut d, &q, &qd, &tau)
                    .unwrap()
                    .clone();
                let what = format!("{name} ({}) state {k}", model.instance_name());
                close(&what, a.as_slice(), b.as_slice()).unwrap();
            }
        }
    }
}

/// The regimes the actuated derivative distinguishes, as (label, options, effects, state
/// edit): moving; joints inside the stick band (some exactly still); a rigid lock; a weak
/// brake; stops with joints past their limits; torque, friction and amplifier faults; each
/// Coulomb treatment.
type Edit = Box<dyn Fn(&mut [f64])>;
type Case = (&'static str, DynamicsOptions, FaultEffects, Edit);

fn cases(n: usize, model: &Model) -> Vec<Case> {
    let base = DynamicsOptions::default();
    let nominal = FaultEffects::nominal(n);
    let keep: Edit = Box::new(|_| {});
    let band = base.stick.velocity_band;
    let mut out: Vec<Case> = vec![("moving", base, nominal.clone(), keep)];
    // Every other joint inside the band, joint 1 exactly still.
    out.push((
        "stick band",
        base,
        nominal.clone(),
        Box::new(move |x: &mut [f64]| {
            for j in (0..n).step_by(2) {
                x[n + j] = 0.3 * band * (j as f64 / n as f64);
            }
        }),
    ));
    // All joints inside the band: the whole arm is a stick candidate.
    out.push((
        "all in band",
        base,
        nominal.clone(),
        Box::new(move |x: &mut [f64]| {
            for j in 0..n {
                x[n + j] *= 1e-3 * band;
            }
        }),
    ));
    let mut locked = nominal.clone();
    locked.locked[n / 2] = true;
    out.push((
        "rigid lock",
        base,
        locked.clone(),
        Box::new(move |x: &mut [f64]| x[n + n / 2] = 0.0),
    ));
    let mut weak = locked.clone();
    weak.brake_capacity[n / 2] = Some(0.5);
    weak.locked[0] = true;
    weak.brake_capacity[0] = Some(2.0);
    out.push((
        "weak brakes, one sliding",
        base,
        weak,
        Box::new(move |x: &mut [f64]| x[n + n / 2] = 0.001),
    ));
    let stops = DynamicsOptions {
        stops: Some(StopOptions::default()),
        ..base
    };
    let limits: Vec<(f64, f64)> = model.limits().iter().map(|l| (l.min, l.max)).collect();
    out.push((
        "stops",
        stops,
        nominal.clone(),
        Box::new(move |x: &mut [f64]| {
            for (j, (lo, hi)) in limits.iter().enumerate() {
                if j % 2 == 0 && hi.is_finite() {
                    x[j] = hi + 0.01;
                } else if lo.is_finite() {
                    x[j] = lo - 0.02;
                }
            }
        }),
    ));
    let mut faults = nominal.clone();
    faults.additive_torque[0] = 3.0;
    faults.coulomb_scale[n - 1] = 100.0;
    faults.viscous_scale[n / 2] = 3.0;
    faults.stuck_voltage[n / 2] = Some(5.0);
    faults.torque_lost[n - 1] = true;
    faults.gain_scale[0] = 0.5;
    out.push(("faults", base, faults.clone(), Box::new(|_| {})));
    out.push((
        "faults in the band",
        base,
        faults,
        Box::new(move |x: &mut [f64]| x[2 * n - 1] = 0.002),
    ));
    for coulomb in [
        CoulombFriction::Off,
        CoulombFriction::Sign,
        CoulombFriction::smooth(),
    ] {
        let o = DynamicsOptions { coulomb, ..base };
        out.push((
            coulomb.name(),
            o,
            nominal.clone(),
            Box::new(move |x: &mut [f64]| x[n] = 0.0),
        ));
    }
    out
}

/// `state_derivative` on ABA and on CRBA agree on ẋ and on every reported torque.
fn compare_actuated(
    what: &str,
    robot: &Robot,
    general: bool,
    states: usize,
    seed: u64,
) -> std::result::Result<(), String> {
    let (ma, mc) = pair(robot, general);
    assert_eq!(
        (ma.forward_algorithm_name(), mc.forward_algorithm_name()),
        ("aba", "crba")
    );
    let n = ma.dof();
    let (mut da, mut dc) = (Data::new(&ma), Data::new(&mc));
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut xa, mut xc) = (vec![0.0; 2 * n], vec![0.0; 2 * n]);
    for (label, opts, effects, edit) in cases(n, &ma) {
        for k in 0..states {
            let (q, qd, v, _) = state(n, &mut rng);
            let mut x = [q, qd].concat();
            edit(&mut x);
            let at = |t: &str| format!("{what} {label} state {k}: {t}");
            let ra = state_derivative(&ma, &mut da, &opts, &x, &v, &effects, &mut xa);
            let rc = state_derivative(&mc, &mut dc, &opts, &x, &v, &effects, &mut xc);
            ra.map_err(|e| at(&format!("aba: {e}")))?;
            rc.map_err(|e| at(&format!("crba: {e}")))?;
            close(&at("ẋ"), &xa, &xc)?;
            if da.stuck != dc.stuck {
                return Err(at(&format!("stuck {:?} vs {:?}", da.stuck, dc.stuck)));
            }
            for (t, a, c) in [
                ("motor", &da.motor_torque, &dc.motor_torque),
                ("stop", &da.stop_torque, &dc.stop_torque),
                ("voltage", &da.applied_voltage, &dc.applied_voltage),
            ] {
                close(&at(t), a.as_slice(), c.as_slice())?;
            }
            // A sticking friction is a difference of the joint's torques, (M·θ̈ + C·θ̇ + g)_s −
            // τ_s: relative to the torques it balances (the CRBA side's C·θ̇ + g, the motor,
            // stop and friction torques), not to itself.
            let torques = [
                &dc.nle,
                &dc.motor_torque,
                &dc.stop_torque,
                &dc.friction_torque,
            ];
            let scale = torques
                .iter()
                .flat_map(|t| t.iter())
                .fold(0.0_f64, |s, x| s.max(x.abs()));
            for (t, a, c) in [
                ("friction", &da.friction_torque, &dc.friction_torque),
                ("lock", &da.lock_torque, &dc.lock_torque),
            ] {
                let err = common::max_abs_diff(a.as_slice(), c.as_slice());
                if err > TOL * scale.max(1e-300) {
                    return Err(at(&format!(
                        "{t}: off by {err:e} (torque scale {scale:e})\n  aba  {a:?}\n  crba {c:?}"
                    )));
                }
            }
        }
    }
    Ok(())
}

#[test]
fn actuated_aba_matches_crba_on_every_actuated_fixture_arm() {
    let mut checked = 0;
    for (name, robot) in fixture_robots() {
        if Model::new(&robot).unwrap().check_actuated().is_err() {
            continue;
        }
        for general in [false, true] {
            compare_actuated(&name, &robot, general, 8, 7).unwrap();
        }
        checked += 1;
    }
    // sirts.json and the UR5, Panda and xArm7 with assumed motors at least.
    assert!(checked >= 4, "{checked} actuated fixture arms");
}

#[test]
fn an_acceleration_fault_takes_the_crba_path_with_the_same_numbers() {
    // M·K_d·f_d' needs M: the ABA model falls back to the CRBA path for it.
    let robot = random_chain(12, 3);
    let (ma, mc) = pair(&robot, true);
    let (mut da, mut dc) = (Data::new(&ma), Data::new(&mc));
    let mut effects = FaultEffects::nominal(12);
    effects.additive_acceleration[4] = 2.0;
    let x: Vec<f64> = (0..24).map(|i| 0.1 * i as f64 - 1.0).collect();
    let v = vec![1.0; 12];
    let opts = DynamicsOptions::default();
    let (mut xa, mut xc) = (vec![0.0; 24], vec![0.0; 24]);
    state_derivative(&ma, &mut da, &opts, &x, &v, &effects, &mut xa).unwrap();
    state_derivative(&mc, &mut dc, &opts, &x, &v, &effects, &mut xc).unwrap();
    assert_eq!(xa, xc);
}

#[test]
fn the_size_picks_the_algorithm() {
    for n in [5, 6, 7, 8, 9, 12, 24] {
        let m = Model::new(&random_chain(n, 1)).unwrap();
        let want = if n >= ftarm_dynamics::ABA_MIN_DOF {
            "aba"
        } else {
            "crba"
        };
        assert_eq!(m.forward_algorithm_name(), want, "n = {n}");
        assert_eq!(m.forward_algorithm(), ForwardAlgorithm::Auto);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Seeded random chains of 1 to 48 joints (general axes and placements, motors with
    /// gears): every regime of `cases` on both instances.
    #[test]
    fn aba_matches_crba_on_random_chains(n in 1usize..=48, seed in 0u64..1_000_000) {
        let robot = random_chain(n, seed);
        compare_actuated(&format!("random{n} seed {seed}"), &robot, false, 2, seed)
            .map_err(TestCaseError::fail)?;
        // Rigid (no armature), a long random chain's H can be ill-conditioned (light distal
        // links carried by heavy proximal ones: κ(H) ~ 10⁴ at n ≈ 48), so that two exact
        // solvers differ by κ·ε in θ̈ itself: the rigid check is the backward one, ABA's θ̈
        // satisfies the CRBA path's H·θ̈ = τ − C·θ̇ − g to 1e-12 of its terms.
        let model = Model::new(&robot).unwrap();
        let mut d = Data::new(&model);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (q, qd, _, tau) = state(n, &mut rng);
        let a = aba(&model, &mut d, &q, &qd, &tau).unwrap().clone();
        forward_dynamics(&model, &mut d, &q, &qd, &tau).unwrap();
        let (h, nle) = (d.H.clone(), d.nle.clone());
        let tau = nalgebra::DVector::from_vec(tau);
        let residual = &h * &a + &nle - &tau;
        let scale = h.amax() * a.amax() + nle.amax() + tau.amax();
        prop_assert!(
            residual.amax() <= TOL * scale,
            "rigid n = {n} seed {seed}: residual {:e} of {scale:e}", residual.amax()
        );
    }
}
