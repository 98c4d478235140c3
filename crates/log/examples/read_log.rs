//! Reads a log and prints its shape and its first and last samples.
//!
//! ```text
//! cargo run -p ftarm-log --example read_log -- rtde fixtures/logs/ur_rtde_recording.csv
//! cargo run -p ftarm-log --example read_log -- csv fixtures/logs/generic_deg_ms.csv \
//!     "time=time_ms[ms]; joints=1..3; q=pos_{j}[deg]; input=tau_{j}[N·m]"
//! cargo run -p ftarm-log --example read_log -- franka ../shared/data/franka-panda-gaz2019
//! cargo run -p ftarm-log --example read_log -- ros2 ../shared/data/ros2/panda_exciting_trajectory.db3 \
//!     "fer_joint1=panda_joint1,fer_joint2=panda_joint2"
//! cargo run -p ftarm-log --example read_log -- ros2 fixtures/logs/mcap/ur10_head_zstd.mcap
//! cargo run -p ftarm-log --example read_log -- csv fixtures/logs/mujoco/ur5_torque_loss.csv \
//!     "time=t[s]; joints=shoulder_pan_joint,shoulder_lift_joint,elbow_joint,wrist_1_joint,wrist_2_joint,wrist_3_joint; q=q_{j}[rad]; qd=qd_{j}[rad/s]; input=tau_true_{j}[N·m]"
//! ```
//!
//! Errors print one line and exit 2.

use std::path::Path;
use std::process::ExitCode;

use ftarm_log::columns::{ColumnMap, read_csv};
use ftarm_log::franka::{FrankaFiles, read_franka};
use ftarm_log::ros2::{Ros2Options, read_ros2};
use ftarm_log::rtde::{RtdeInput, read_rtde};
use ftarm_log::{Budget, InputKind, LogError, NameMap, Table};

fn read(format: &str, path: &Path, extra: Option<&str>) -> Result<Table, LogError> {
    let b = Budget::default();
    match format {
        "rtde" => read_rtde(path, RtdeInput::None, b),
        "csv" => read_csv(path, &ColumnMap::parse(path, extra.unwrap_or(""))?, b),
        "franka" => read_franka(&FrankaFiles::gaz(path, "exciting_traj"), b),
        "ros2" => {
            let opts = Ros2Options {
                names: NameMap::parse(path, extra.unwrap_or(""))?,
                // The unit is the user's statement: these bags log joint torque as effort.
                effort: Some(InputKind::Torque),
                ..Ros2Options::default()
            };
            read_ros2(path, &opts)
        }
        _ => Err(LogError::BadMap {
            file: path.to_path_buf(),
            detail: format!("unknown format {format:?} (rtde, csv, franka, ros2)"),
        }),
    }
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (format, path, extra) = match args.as_slice() {
        [f, p] => (f, p, None),
        [f, p, e] => (f, p, Some(e.as_str())),
        _ => {
            eprintln!("usage: read_log rtde|csv|franka|ros2 PATH [COLUMN-MAP|NAME-MAP]");
            return ExitCode::from(2);
        }
    };
    match read(format, Path::new(path), extra) {
        Ok(t) => {
            let last = t.len() - 1;
            println!(
                "{} samples, {} joints: {}",
                t.len(),
                t.n(),
                t.joints().join(", ")
            );
            println!(
                "time {} .. {} s, repeats dropped {}, input {:?}",
                t.time()[0],
                t.time()[last],
                t.repeats_dropped(),
                t.input_kind().map(|k| k.unit())
            );
            for k in [0, last] {
                println!("t = {} s  q = {:?}", t.time()[k], t.q(k));
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("{e}");
            ExitCode::from(2)
        }
    }
}
