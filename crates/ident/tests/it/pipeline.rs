//! Identification end to end on a log simulated by ftarm: a designed Fourier excitation of the
//! paper's arm sampled at 1 kHz, its torques from ftarm's RNEA plus the motors' friction and
//! armature; from the logged q alone (zero-phase filtered, differentiated twice) the base
//! parameters come back.

use ftarm_dynamics::{Data, Model};
use ftarm_ident::base::{self, BaseOptions};
use ftarm_ident::estimate::{Weighting, estimate};
use ftarm_ident::excitation::{self, Bounds, DesignOptions};
use ftarm_ident::fit::{self, Samples};
use ftarm_ident::signal::{Butterworth, derivative};
use ftarm_ident::{Columns, Regressor};
use ftarm_kinematics::Robot;

#[test]
fn the_base_parameters_come_back_from_a_simulated_excitation_log() {
    let robot = Robot::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/sirts.json"
    ))
    .unwrap();
    // Viscous friction and armature; no Coulomb column (its sign at q̇ ≈ 0 is what a
    // differentiated log gets wrong, the subject of another test).
    let cols = Columns {
        coulomb: false,
        offset: false,
        ..Columns::default()
    };
    let reg = Regressor::new(&robot, cols);
    let b = base::base_parameters(&reg, &robot, &BaseOptions::default()).unwrap();
    let bounds = Bounds::uniform(&robot, 1.5, 4.0);
    let opts = DesignOptions {
        iterations: 60,
        samples: 100,
        ..DesignOptions::default()
    };
    let d = excitation::design(&reg, &b, &bounds, &opts).unwrap();
    assert!(d.condition < 1e4, "condition {}", d.condition);
    // The limits hold on a fine grid.
    let fs = 1000.0;
    let len = (d.trajectory.period * fs) as usize;
    let path: Vec<_> = (0..len).map(|k| d.trajectory.at(k as f64 / fs)).collect();
    for (q, qd, qdd) in &path {
        for j in 0..reg.dof() {
            assert!(q[j] >= bounds.position[j].0 && q[j] <= bounds.position[j].1);
            assert!(qd[j].abs() <= 1.5 && qdd[j].abs() <= 4.0);
        }
    }
    // The log: torques from ftarm's own RNEA with the motors' terms.
    let model = Model::new(&robot).unwrap();
    let mut data = Data::new(&model);
    let n = reg.dof();
    let tau: Vec<Vec<f64>> = path
        .iter()
        .map(|(q, qd, qdd)| {
            let t = ftarm_dynamics::rnea(&model, &mut data, q, qd, qdd).clone();
            (0..n)
                .map(|i| {
                    let a = robot.actuator(i).unwrap();
                    let g = a.gear_ratio;
                    t[i] + a.rotor_inertia * g * g * qdd[i] + a.viscous * g * g * qd[i]
                })
                .collect()
        })
        .collect();
    let samples = from_q_alone(&path, &tau, fs);
    let (w, t) = fit::stack(&reg, &b, &samples).unwrap();
    let e = estimate(&w, &t, n, Weighting::Ordinary, 1e-12).unwrap();
    let truth = b.of(&reg.parameters_of(&robot).unwrap());
    let err = (&e.beta - &truth).amax() / truth.amax();
    eprintln!(
        "condition {:.1}, relative error {err:e}, torque RMS {:?}",
        d.condition, e.rms
    );
    // 1.3e-6 reached: the O(h²) error of the differences at 1 kHz (≈ 1e-6 rad/s on q̇).
    assert!(err < 1e-5, "relative error {err:e}");
}

/// The samples from the logged q alone (filtered, differentiated twice) and the torques, half
/// a second left out at each end, where the filter settles from its padding (a real log
/// records several periods and keeps the middle ones); every 5th kept.
fn from_q_alone(path: &[excitation::Sample], tau: &[Vec<f64>], fs: f64) -> Samples {
    let (len, n) = (path.len(), path[0].0.len());
    let f = Butterworth::low_pass(4, 20.0, fs).unwrap();
    let mut sig = vec![vec![vec![0.0; len]; n]; 3];
    for j in 0..n {
        let q: Vec<f64> = path.iter().map(|s| s.0[j]).collect();
        sig[0][j] = f.filtfilt(&q).unwrap();
        sig[1][j] = derivative(&sig[0][j], 1.0 / fs).unwrap();
        sig[2][j] = derivative(&sig[1][j], 1.0 / fs).unwrap();
    }
    let keep: Vec<usize> = (500..len - 500).step_by(5).collect();
    let rows = |v: &Vec<Vec<f64>>| -> Vec<f64> {
        keep.iter()
            .flat_map(|&k| (0..n).map(move |j| v[j][k]))
            .collect()
    };
    Samples {
        n,
        time: keep.iter().map(|&k| k as f64 / fs).collect(),
        q: rows(&sig[0]),
        qd: rows(&sig[1]),
        qdd: rows(&sig[2]),
        tau: keep.iter().flat_map(|&k| tau[k].iter().copied()).collect(),
    }
}
