//! ftarm-fta: fault tree analysis on binary decision diagrams.
//!
//! A fault tree is read from the Open-PSA Model Exchange Format (the XML subset the public
//! benchmarks use, [`mef`]) or from ftarm's plain JSON form ([`json`]), checked (no gate
//! cycle, no undefined event, probabilities in [0, 1], k ≤ n; [`FtaError`] names the element
//! at fault), and its top event is compiled to a reduced ordered BDD ([`bdd`], [`build`]).
//! On that BDD:
//!
//! - the **exact** top-event probability (Shannon decomposition, Bryant 1986; Rauzy 1993);
//! - the **minimal cut sets** by Rauzy's minimal-solutions algorithm, and the **prime
//!   implicants** of a non-coherent tree, as a ZBDD: counted, split by order and weighed
//!   without enumeration ([`products`]);
//! - the **rare-event** and **min-cut upper bound** approximations;
//! - the **importance** factors Birnbaum, criticality, Fussell–Vesely, RAW, RRW and the
//!   diagnostic P(x | top) ([`Analysis::importance`] states each definition);
//! - the **unavailability** Q(t) over a mission and the **MTTF** of the top event;
//! - seeded **Monte Carlo** on the event probabilities (mean, σ, quantiles).
//!
//! [`arm`] generates the fault tree of a manipulator from its failure modes and joint count
//! and gives R(t) and the MTTF with and without fault tolerance (imperfect coverage).
//!
//! [`fmeca`] adds the MIL-STD-1629A criticality analysis (Cm = β·α·λp·t, Cr per severity
//! class, the criticality matrix as SVG) over FMEA rows extended with rates.
//!
//! Resource limits ([`Budget`]) are checked before memory is taken: an input file too
//! large is not read, a BDD that would exceed its node budget is refused.
//!
//! ```
//! use ftarm_fta::{Analysis, Options};
//!
//! // SCRAM's two-train system: top = (valve1 ∨ pump1) ∧ (valve2 ∨ pump2).
//! let xml = r#"<opsa-mef><define-fault-tree name="TwoTrains">
//!   <define-gate name="Top"><and><gate name="T1"/><gate name="T2"/></and></define-gate>
//!   <define-gate name="T1"><or><basic-event name="V1"/><basic-event name="P1"/></or></define-gate>
//!   <define-gate name="T2"><or><basic-event name="V2"/><basic-event name="P2"/></or></define-gate>
//!   <define-basic-event name="V1"><float value="0.4"/></define-basic-event>
//!   <define-basic-event name="V2"><float value="0.5"/></define-basic-event>
//!   <define-basic-event name="P1"><float value="0.6"/></define-basic-event>
//!   <define-basic-event name="P2"><float value="0.7"/></define-basic-event>
//! </define-fault-tree></opsa-mef>"#;
//! let tree = ftarm_fta::load_mef_str("two-train.xml", xml)?;
//! let analysis = Analysis::new(tree, Options::default())?;
//!
//! // P = (1 − 0.6·0.4)(1 − 0.5·0.3) = 0.76 · 0.85 = 0.646.
//! assert!((analysis.probability() - 0.646).abs() < 1e-15);
//! let mcs = analysis.minimal_cut_sets()?;
//! assert_eq!(mcs.count(), 4);
//! // Rare-event approximation: 0.2 + 0.28 + 0.3 + 0.42 = 1.2.
//! assert!((analysis.rare_event(&mcs) - 1.2).abs() < 1e-12);
//!
//! // An undefined event is refused, naming the gate that refers to it.
//! let bad = xml.replace(r#"<basic-event name="P2"/>"#, r#"<basic-event name="P3"/>"#);
//! let err = ftarm_fta::load_mef_str("bad.xml", &bad).unwrap_err();
//! assert_eq!(err.to_string(), "gate `T2` refers to undefined basic event `P3`");
//! # Ok::<(), ftarm_fta::FtaError>(())
//! ```

pub mod analysis;
pub mod arm;
pub mod bdd;
pub mod build;
mod error;
pub mod fmeca;
pub mod json;
pub mod mef;
pub mod model;
pub mod products;

pub use analysis::{Analysis, Budget, Importance, Options, Uncertainty};
pub use error::FtaError;
pub use model::{Arg, BasicEvent, Expr, FaultTree, Formula, Gate, HouseEvent, Op, Parameter};
pub use products::{Literal, Products};

use std::path::Path;

/// Reads a file whole, refusing one larger than `max_bytes` before reading it.
fn read_limited(path: &Path, max_bytes: u64) -> Result<String, FtaError> {
    let io = |error| FtaError::Io {
        path: path.to_path_buf(),
        error,
    };
    let len = std::fs::metadata(path).map_err(io)?.len();
    if len > max_bytes {
        return Err(FtaError::Budget {
            what: "input bytes",
            limit: max_bytes,
        });
    }
    std::fs::read_to_string(path).map_err(io)
}

/// Loads one model from one or more MEF files (definitions may be split across them).
pub fn load_mef_files(paths: &[&Path], budget: &Budget) -> Result<FaultTree, FtaError> {
    let inputs = paths
        .iter()
        .map(|p| {
            Ok((
                p.display().to_string(),
                read_limited(p, budget.max_input_bytes)?,
            ))
        })
        .collect::<Result<Vec<_>, FtaError>>()?;
    mef::parse(&inputs)
}

/// Loads a model from MEF text; `name` names it in messages.
pub fn load_mef_str(name: &str, text: &str) -> Result<FaultTree, FtaError> {
    mef::parse(&[(name.to_string(), text.to_string())])
}

/// Loads a model from ftarm's JSON form; `name` names it in messages.
pub fn load_json_str(name: &str, text: &str) -> Result<FaultTree, FtaError> {
    json::parse(name, text)
}

/// Loads a file: `.json` as the JSON form, anything else as MEF XML.
pub fn load_path(path: &Path, budget: &Budget) -> Result<FaultTree, FtaError> {
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("json"))
    {
        let text = read_limited(path, budget.max_input_bytes)?;
        json::parse(&path.display().to_string(), &text)
    } else {
        load_mef_files(&[path], budget)
    }
}
