//! A long log minted at bench time (shared by benches/replay.rs and examples/replay_log.rs):
//! the UR5 (n = 6) tracking a smooth multi-sine motion, its joint torque from ftarm's inverse
//! dynamics (RNEA) of that motion, written as a column-map CSV at 1 kHz with the MuJoCo
//! fixtures' precision (1e-7 rad, 1e-6 rad/s, 1e-4 N·m). The model is the monitor's own, so the
//! residual stays near the rounding's and no alarm is raised: the replay does the full work of
//! a fault-free hour.

use ftarm_dynamics::{Data, Model, rnea};
use ftarm_kinematics::Robot;
use std::io::{BufWriter, Write};
use std::path::Path;
use std::sync::Arc;

/// The UR5 model.
pub fn ur5() -> Arc<Model> {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/robots/ur5.json"
    );
    Arc::new(Model::new(&Robot::from_file(path).expect("ur5.json")).expect("ur5 model"))
}

/// The column map of the minted log.
pub fn column_map(model: &Model) -> String {
    format!(
        "time=t[s]; joints={}; q=q_{{j}}[rad]; qd=qd_{{j}}[rad/s]; input=tau_{{j}}[N·m]",
        model.joint_names().join(",")
    )
}

/// Writes `samples` rows (1 kHz from t = 0) to `path`.
pub fn write_log(model: &Model, path: &Path, samples: usize) -> std::io::Result<()> {
    let names = model.joint_names();
    let n = names.len();
    let mut w = BufWriter::with_capacity(1 << 20, std::fs::File::create(path)?);
    let mut head = vec!["t".to_string()];
    for p in ["q", "qd", "tau"] {
        head.extend(names.iter().map(|j| format!("{p}_{j}")));
    }
    writeln!(w, "{}", head.join(","))?;
    let mut data = Data::new(model);
    let home = [0.0, -1.2, 1.5, -1.8, -1.57, 0.0];
    let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    for k in 0..samples {
        let t = k as f64 * 1e-3;
        for j in 0..n {
            // Two incommensurate sines per joint, 0.3 rad, 0.2–0.9 Hz: never periodic in an hour.
            let (w1, w2) = (1.3 + 0.37 * j as f64, 4.1 + 0.53 * j as f64);
            q[j] = home[j % 6] + 0.2 * (w1 * t).sin() + 0.1 * (w2 * t + j as f64).sin();
            qd[j] = 0.2 * w1 * (w1 * t).cos() + 0.1 * w2 * (w2 * t + j as f64).cos();
            qdd[j] = -0.2 * w1 * w1 * (w1 * t).sin() - 0.1 * w2 * w2 * (w2 * t + j as f64).sin();
        }
        let tau = rnea(model, &mut data, &q, &qd, &qdd);
        write!(w, "{t:.3}")?;
        for x in &q {
            write!(w, ",{x:.7}")?;
        }
        for x in &qd {
            write!(w, ",{x:.6}")?;
        }
        for x in tau.iter() {
            write!(w, ",{x:.4}")?;
        }
        writeln!(w)?;
    }
    w.flush()
}
