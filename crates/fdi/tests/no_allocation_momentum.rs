//! The momentum monitor's per-sample step allocates nothing (issue 21: "allocation-free"):
//! dhat's counting allocator (testing mode) watches 2000 steps of [`MomentumMonitor::step`] on
//! the Panda (n = 7) with a sigmoid friction law, after a first step outside the watch. Its own
//! binary without the libtest harness (Cargo.toml), as crates/dynamics/tests/no_allocation.rs:
//! the allocator is per binary and the harness's threads allocate when they like.

use ftarm_dynamics::{JointFriction, Model, TorqueModel};
use ftarm_fdi::{InputLevel, MomentumMonitor, MomentumObserver, MomentumOptions};
use ftarm_kinematics::Robot;
use std::sync::Arc;

#[global_allocator]
static ALLOC: dhat::Alloc = dhat::Alloc;

fn main() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/robots/panda.json"
    );
    let model = Arc::new(Model::new(&Robot::from_file(path).unwrap()).unwrap());
    let n = model.dof();
    let mut side = TorqueModel::rigid(n).with_armature(&vec![0.05; n]);
    for j in 0..n {
        let f = JointFriction {
            viscous: 0.1,
            coulomb: 0.3,
            coulomb_velocity: 0.01,
            sigmoid: Some([0.5, 5.0, 0.04]),
            ..Default::default()
        };
        side = side.with_friction(j, f);
    }
    let opts = MomentumOptions::uniform(n, 50.0);
    let obs = MomentumObserver::new(model, side, InputLevel::Torque, &opts).unwrap();
    let mut h = vec![0.5; n];
    h.extend(vec![1e-3; n]);
    let mut mon = MomentumMonitor::new(obs, &h, 3).unwrap();
    let mut q = [0.1, -0.4, 0.2, -1.9, 0.1, 1.6, 0.7];
    let mut qd = [0.0; 7];
    let mut tau = [0.0; 7];
    mon.step(0.0, &q, &qd, &tau).unwrap();

    let _profiler = dhat::Profiler::builder().testing().build();
    let before = dhat::HeapStats::get();
    let mut alarms = 0;
    for k in 1..2001 {
        let t = k as f64 * 1e-3;
        for j in 0..7 {
            qd[j] = 0.3 * (t * (1.0 + j as f64)).cos();
            q[j] += 1e-3 * qd[j];
            // A torque that the model does not explain from k = 1000: alarms are raised too.
            tau[j] = if k > 1000 { 2.0 } else { 0.0 };
        }
        let d = mon.step(t, &q, &qd, &tau).unwrap();
        alarms += d.raised_count;
    }
    let after = dhat::HeapStats::get();
    assert!(alarms > 0, "the watched steps raised alarms as well");
    assert_eq!(
        after.total_blocks - before.total_blocks,
        0,
        "heap blocks allocated by MomentumMonitor::step"
    );
    println!("no_allocation_momentum: ok");
}
