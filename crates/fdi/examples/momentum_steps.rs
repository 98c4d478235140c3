//! Runs the momentum monitor on the Panda (n = 7) for N seeded samples (argument 1, default
//! 10 000) and prints the last residual: a program to read the library's per-sample cost with
//! callgrind (instructions of N₂ samples minus N₁, divided by N₂ − N₁), independent of the load.
//!
//! `cargo build --profile bench -p ftarm-fdi --example momentum_steps &&
//!  valgrind --tool=callgrind target/release/examples/momentum_steps 11000`

use ftarm_dynamics::{JointFriction, Model, TorqueModel};
use ftarm_fdi::{InputLevel, MomentumMonitor, MomentumObserver, MomentumOptions};
use ftarm_kinematics::Robot;
use std::sync::Arc;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let steps: usize = std::env::args().nth(1).map_or(Ok(10_000), |s| s.parse())?;
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/robots/panda.json"
    );
    let model = Arc::new(Model::new(&Robot::from_file(path)?)?);
    let n = model.dof();
    let mut side = TorqueModel::rigid(n).with_armature(&vec![0.05; n]);
    for j in 0..n {
        let f = JointFriction {
            viscous: 0.1,
            sigmoid: Some([0.5, 5.0, 0.04]),
            ..Default::default()
        };
        side = side.with_friction(j, f);
    }
    let opts = MomentumOptions::uniform(n, 50.0);
    let obs = MomentumObserver::new(model, side, InputLevel::Torque, &opts)?;
    let mut h = vec![1e3; n];
    h.extend(vec![1e3; n]);
    let mut mon = MomentumMonitor::new(obs, &h, 3)?;
    let (mut q, mut qd, mut tau) = ([0.0; 7], [0.0; 7], [0.0; 7]);
    let mut alarms = 0;
    for k in 0..steps {
        let t = k as f64 * 1e-3;
        for j in 0..n {
            let w = 1.0 + 0.3 * j as f64;
            q[j] = 0.5 * (w * t).sin();
            qd[j] = 0.5 * w * (w * t).cos();
            tau[j] = 3.0 * (w * t).cos();
        }
        alarms += mon.step(t, &q, &qd, &tau)?.raised_count;
    }
    println!(
        "{steps} samples, {alarms} alarms, r = {:.4?}",
        mon.observer().residual()
    );
    Ok(())
}
