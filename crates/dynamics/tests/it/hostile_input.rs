//! Hostile input to the dynamics crate (issue 16): a smooth Coulomb model too stiff for the
//! fixed step is refused, not integrated into a wrong trajectory; the stick–slip model with a
//! tiny step says what the truth is; ∂H/∂θ is not allocated by `Data::new`.

use crate::common;

use common::*;
use ftarm_dynamics::scenario::{FreeFallOptions, free_fall};
use ftarm_dynamics::{
    CoulombFriction, Data, DynamicsError, Fault, FaultKind, FaultSet, Integrator,
    RK4_STABILITY_LIMIT, SimOptions, SimulatedArm, coriolis_matrix,
};
use std::sync::Arc;

/// Joint 2's Coulomb friction × 1e5 from θ0 = 0: the friction level (24 000 N·m) is far above
/// the gravity torque (29 N·m), so the joint must stay where it starts.
fn stiff(treatments: Vec<CoulombFriction>, step: f64, duration: f64) -> FreeFallOptions {
    FreeFallOptions {
        duration,
        coulomb_factor: 1e5,
        treatments,
        integrator: Integrator::Rk4 { max_step: step },
        ..paper_free_fall()
    }
}

#[test]
fn smooth_friction_too_stiff_for_the_step_is_refused() {
    let model = Arc::new(model());
    let e = free_fall(&model, &stiff(vec![CoulombFriction::smooth()], 5e-4, 5.0)).unwrap_err();
    let DynamicsError::TooStiff {
        joint,
        step,
        max_step,
        rate,
    } = e
    else {
        panic!("expected TooStiff, got {e}");
    };
    assert_eq!(joint, 2);
    assert_eq!(step, 5e-4);
    assert!((max_step * rate - RK4_STABILITY_LIMIT).abs() < 1e-9);
    assert!(max_step < step);
    // The paper's × 100 at the same step is within the limit (the reproduction runs it).
    let ok = free_fall(&model, &paper_free_fall());
    assert!(ok.is_ok(), "{:?}", ok.err());
}

#[test]
fn the_truth_of_the_stiff_case_is_a_joint_that_sticks() {
    // Stick–slip at the scenario's step and at a step ten times finer agree: joint 2 stays at
    // 0° (the gravity torque is a thousandth of the friction level).
    let model = Arc::new(model());
    let at = |h: f64| {
        let r = free_fall(&model, &stiff(vec![CoulombFriction::StickSlip], h, 5.0)).unwrap();
        r.case("stick_slip", true).unwrap().final_q_deg[1]
    };
    let (coarse, fine) = (at(5e-4), at(5e-5));
    assert!(coarse.abs() < 0.01, "θ2 = {coarse}°");
    assert!((coarse - fine).abs() < 0.01, "{coarse}° vs {fine}°");
    // The smooth model with a step inside its stability limit agrees (creep σ·atanh(τ/L) is
    // about 1e-5 rad/s): over a shorter run, to keep the test quick.
    let limit = {
        let e = free_fall(&model, &stiff(vec![CoulombFriction::smooth()], 5e-4, 0.1)).unwrap_err();
        match e {
            DynamicsError::TooStiff { max_step, .. } => max_step,
            other => panic!("{other}"),
        }
    };
    let r = free_fall(
        &model,
        &stiff(vec![CoulombFriction::smooth()], 0.5 * limit, 0.1),
    )
    .unwrap();
    let q2 = r.case("smooth", true).unwrap().final_q_deg[1];
    assert!(q2.abs() < 0.01, "smooth with a stable step: θ2 = {q2}°");
}

#[test]
fn a_stiff_fault_added_during_a_run_is_refused_and_not_kept() {
    let model = Arc::new(model());
    let options = SimOptions {
        integrator: Integrator::Rk4 { max_step: 5e-4 },
        dynamics: ftarm_dynamics::DynamicsOptions {
            coulomb: CoulombFriction::smooth(),
            ..Default::default()
        },
        ..Default::default()
    };
    let mut arm = SimulatedArm::new(model, &[0.0; 5], &[0.0; 5], FaultSet::new(), options).unwrap();
    let fault = Fault::new(
        FaultKind::CoulombScale {
            joint: 1,
            factor: 1e5,
        },
        1.0,
    );
    assert!(matches!(
        arm.add_fault(fault),
        Err(DynamicsError::TooStiff { joint: 2, .. })
    ));
    assert!(arm.faults().is_empty());
}

#[test]
fn data_does_not_hold_the_n_cubed_derivatives_until_asked() {
    let model = model();
    let mut data = Data::new(&model);
    assert_eq!(data.dH.len(), 0);
    let q = [0.1, -0.2, 0.3, 0.4, -0.5];
    let c = coriolis_matrix(&model, &mut data, &q, &[0.3; 5]).clone();
    assert_eq!(data.dH.shape(), (5, 25));
    // Same C from a fresh Data (sizing on first use changes nothing).
    let mut fresh = Data::new(&model);
    assert_eq!(coriolis_matrix(&model, &mut fresh, &q, &[0.3; 5]), &c);
}
