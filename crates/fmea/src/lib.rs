//! ftarm-fmea: Failure Mode and Effects Analysis of a robot manipulator, as data (§2 and
//! Table 1 of Noureddine, Larroque & Rotella 2009, "Fault tolerance in robotics").
//!
//! A reliability engineer writes the analysis as a JSON or CSV file: the system, the scale
//! of the indices (1–4 as in the paper, 1–10 as in IEC 60812 and the AIAG & VDA handbook),
//! an optional critical threshold, and one row per failure mode — subsystem path
//! (`controller`; `arm/mechanical`, `arm/actuators`, `arm/sensors`), component, function,
//! characteristics, failure mode, causes, local and global effects, occurrence O, severity
//! S, detection D. The crate
//!
//! - validates it, with errors that name the row (1-based position and id) and the field
//!   ([`load`], [`FmeaError`]);
//! - ranks it by decreasing RPN = O·S·D with a stable, documented tie order, and flags the
//!   rows whose RPN exceeds the critical threshold ([`mod@rank`]);
//! - summarises it per subsystem and in a severity × occurrence matrix ([`summary`]);
//! - gives the AIAG-VDA Action Priority on 1–10 scales ([`mod@action_priority`]);
//! - writes it as Markdown, CSV or JSON ([`export`]).
//!
//! A row may name the dynamics fault model that represents it ([`FaultLink`], in [`fault`]):
//! plain data that the simulation layer turns into an injected fault, to check the stated
//! detection index against the detector's measured detectability. This crate imports no
//! simulation code.
//!
//! ```
//! use ftarm_fmea::{Analysis, ReportOptions};
//!
//! // Two rows of Table 1 (actuator subsystem), on the paper's 1–4 scale.
//! let json = r#"{
//!   "system": "Robot manipulator 'Sirts'", "scale": "1-4",
//!   "rows": [
//!     {"id": "motor-loss", "subsystem": "arm/actuators", "component": "Motor",
//!      "function": "Provides torque", "failure_mode": "Loss of function",
//!      "occurrence": 1, "severity": 2, "detection": 2},
//!     {"id": "brake-deterioration", "subsystem": "arm/actuators", "component": "Brake",
//!      "function": "Brakes shaft 2 and 3 to immobilise the joint",
//!      "failure_mode": "Deterioration of function",
//!      "occurrence": 2, "severity": 3, "detection": 2}
//!   ]
//! }"#;
//! let analysis = Analysis::from_json_str(json)?;
//! let report = analysis.report(&ReportOptions::default())?;
//!
//! // RPN = O·S·D; the brake's deterioration (2·3·2 = 12) ranks first and exceeds the
//! // default threshold of the 1–4 scale, 2·2·2 = 8.
//! assert_eq!(report.rows[0].row.id, "brake-deterioration");
//! assert_eq!(report.rows[0].rpn, 12);
//! assert!(report.rows[0].critical);
//! assert_eq!(report.rows[1].rpn, 4);
//! assert!(!report.rows[1].critical);
//!
//! // A 5 on a 1–4 scale is refused, naming the row and the field.
//! let bad = json.replace(r#""occurrence": 2"#, r#""occurrence": 5"#);
//! let err = Analysis::from_json_str(&bad).unwrap_err();
//! assert_eq!(
//!     err.to_string(),
//!     "row 2 (id \"brake-deterioration\"): field `occurrence` = 5 is outside the 1–4 scale of this analysis"
//! );
//! # Ok::<(), ftarm_fmea::FmeaError>(())
//! ```
//!
//! The file formats, the ranking rule, the Action Priority table's source and the
//! simulation link are described in `docs/fmea.md`.

pub mod action_priority;
pub mod analysis;
pub mod detectability;
pub mod error;
pub mod export;
pub mod fault;
pub mod load;
pub mod rank;
pub mod scale;
pub mod summary;

pub use action_priority::{ActionPriority, action_priority};
pub use analysis::{Analysis, Row};
pub use error::{FmeaError, RowRef};
pub use export::Format;
pub use fault::FaultLink;
pub use rank::{RankedRow, Report, ReportOptions, ThresholdSource, rank, ranking_key};
pub use scale::Scale;
pub use summary::{ApCounts, CriticalityMatrix, SubsystemSummary};
