//! The free-fall analysis of §3.2 (Fig. 3): all inputs at 0 V for 5 s from θ0 = 0, nominal
//! versus joint 2's Coulomb coefficient × 100, with the smooth and stick–slip friction
//! treatments. Prints the posture at t = 5 s of each case.
//!
//! `cargo run -p ftarm-dynamics --release --example free_fall [robot.json]`

use ftarm_dynamics::Model;
use ftarm_dynamics::scenario::{FreeFallOptions, free_fall};
use ftarm_kinematics::Robot;
use std::sync::Arc;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args().nth(1).unwrap_or_else(|| {
        concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/sirts.json").to_owned()
    });
    let model = Arc::new(Model::new(&Robot::from_file(&path)?)?);
    // The paper's case, given explicitly: θ0 = 0, joint 2 (index 1) × 100, 5 s.
    let options = FreeFallOptions::new(vec![0.0; model.dof()], 1, 100.0, 5.0);
    let report = free_fall(&model, &options)?;
    println!(
        "{}: gravity on joint {} at θ0 = {:.2} N·m; Coulomb level {:.3} N·m nominal, {:.1} N·m faulty",
        report.robot,
        report.faulty_joint,
        report.gravity_torque_at_start,
        report.nominal_coulomb_level,
        report.faulty_coulomb_level
    );
    for c in &report.cases {
        let q: Vec<String> = c.final_q_deg.iter().map(|a| format!("{a:8.2}")).collect();
        println!(
            "{:>10} {:<22} θ(5 s) = [{}] deg, KE = {:.2e} J",
            c.friction.name(),
            c.label,
            q.join(","),
            c.final_kinetic_energy
        );
    }
    Ok(())
}
