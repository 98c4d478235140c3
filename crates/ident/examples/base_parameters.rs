//! The base parameters of an arm: how many, how well the random states condition them, and how
//! each combines the standard ones; then an identification from torques simulated by ftarm's
//! RNEA with noise, with the estimates' standard deviations.
//!
//! `cargo run -p ftarm-ident --example base_parameters -- [ROBOT_FILE]` (default: the UR5 with
//! its assumed motors).

use ftarm_ident::base::{self, BaseOptions};
use ftarm_ident::estimate::{Weighting, estimate};
use ftarm_ident::{Columns, Regressor};
use ftarm_kinematics::Robot;
use nalgebra::DVector;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let file = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "fixtures/robots/ur5_assumed_motors.json".to_owned());
    let robot = Robot::from_file(&file)?;
    let columns = Columns {
        offset: false,
        ..Columns::default()
    };
    let reg = Regressor::new(&robot, columns);
    let opts = BaseOptions::default();
    let b = base::base_parameters(&reg, &robot, &opts)?;
    println!(
        "{}: {} standard parameters, {} base parameters (QR pivots: last kept {:.2e}, first \
         dropped {:.2e}, tolerance {:e})",
        robot.name(),
        reg.parameters(),
        b.rank(),
        b.smallest_kept,
        b.largest_dropped,
        b.tolerance
    );
    for k in 0..b.rank().min(12) {
        println!("  β{k:<3} = {}", b.describe(k, reg.names()));
    }
    // Torques at fresh states: Y·π with π from the file, plus 0.1 N·m of noise (a fixed
    // pseudo-random sequence keeps the example free of extra dependencies).
    let pi = reg.parameters_of(&robot)?;
    let w = base::random_stack(&reg, &robot, &BaseOptions { seed: 1, ..opts })?;
    let mut tau = &w * &pi;
    for (k, t) in tau.iter_mut().enumerate() {
        *t += 0.1 * ((k as f64 * 12.9898).sin() * 43758.5453).fract();
    }
    let e = estimate(
        &b.reduce(&w),
        &tau,
        reg.dof(),
        Weighting::JointVariance,
        1e-12,
    )?;
    let truth: DVector<f64> = b.of(&pi);
    println!("identified (condition number {:.1}):", e.condition);
    for k in 0..b.rank().min(8) {
        println!(
            "  β{k:<3} {:>12.6} ± {:.6}   (true {:>12.6})",
            e.beta[k], e.std[k], truth[k]
        );
    }
    println!("torque RMS per joint [N·m]: {:.4?}", e.rms);
    Ok(())
}
