//! ftarm-log: readers of real robot logs into one time-aligned table.
//!
//! Every reader yields the same [`Table`]: time [s], and per joint q [rad], q̇ [rad/s] where
//! logged, and the input — joint torque [N·m], motor current [A] or voltage [V] — where
//! logged, its kind stated by the user or by the format's documentation, never guessed.
//! Monitor replay, calibration and identification read this type and never a format.
//!
//! - [`rtde`]: UR RTDE recordings (UR's `record.py`, ur_rtde's file recording).
//! - [`columns`]: any CSV with a column map (time column and unit, a pattern and unit per
//!   signal).
//! - [`franka`]: Franka RobotState logs (q, dq, tau_J or tau_J_d), one value per line.
//! - [`ros2`]: ROS 2 bags (sqlite3 or MCAP) of `sensor_msgs/msg/JointState`, matched by joint
//!   name, decoded by the bag's own schema text where it carries one.
//!
//! Every table's time is strictly increasing. An exact repeat of a sample is dropped and
//! counted ([`Table::repeats_dropped`]); the same stamp with other values, time going back,
//! NaN, a short row, a missing column or joint are each a [`LogError`] naming the file, the
//! line or message, and the field. A [`Budget`] bounds the samples held, checked before each
//! is stored. Streams sampled at other times are put on a table's times by a stated rule
//! ([`Alignment`]): the nearest earlier sample, or linear interpolation; never a later
//! sample. A replay that needs one sample at a time streams it ([`Samples`],
//! [`columns::CsvSamples`]) instead of holding the table. docs/logs.md explains the formats, the units and the name map.
//!
//! ```
//! use ftarm_log::rtde::{read_rtde_from, RtdeInput};
//! use ftarm_log::{Budget, InputKind};
//! use std::path::Path;
//!
//! // ur_rtde's recorder, two joints shown of six, one row repeated by its polling.
//! let mut csv = String::from("timestamp");
//! for v in ["actual_q", "actual_qd", "target_moment"] {
//!     for k in 0..6 { csv += &format!(",{v}_{k}"); }
//! }
//! csv += "\n";
//! for (t, q0) in [(0.000, 0.10), (0.002, 0.11), (0.002, 0.11), (0.004, 0.12)] {
//!     csv += &format!("{t},{q0},0,0,0,0,0,{},0,0,0,0,0,1.5,0,0,0,0,0\n", 5.0);
//! }
//! let table = read_rtde_from(Path::new("run.csv"), csv.as_bytes(),
//!                            RtdeInput::TargetMoment, Budget::default())?;
//! assert_eq!(table.len(), 3);
//! assert_eq!(table.repeats_dropped(), 1);
//! assert_eq!(table.joints()[0], "shoulder_pan_joint");
//! assert_eq!(table.q(1)[0], 0.11);
//! assert_eq!(table.input_kind(), Some(InputKind::Torque));
//! assert_eq!(table.input(2).unwrap()[0], 1.5);
//! # Ok::<(), ftarm_log::LogError>(())
//! ```

mod align;
mod cdr;
pub mod columns;
mod csvio;
mod error;
mod fastnum;
pub mod franka;
mod mcap_bag;
mod msgdef;
mod names;
pub mod ros2;
pub mod rtde;
mod stream;
mod table;

pub use align::{Alignment, align};
pub use error::LogError;
pub use names::NameMap;
pub use stream::{Samples, Selected, TableSamples};
pub use table::{Budget, Builder, InputKind, Row, Table};
