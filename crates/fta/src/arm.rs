//! The reliability of a manipulator with fault tolerance: a fault tree generated from the
//! arm's failure modes and its structure, solved with imperfect coverage.
//!
//! Structure. Each failure mode is either **per joint** (its item is repeated at every
//! joint, and its failure loses that joint) or **system-wide** (the controller's computer,
//! the supply: its failure loses the task whatever the accommodation does). The generated
//! tree is
//!
//! ```text
//! task lost = OR( every system-wide mode,  ATLEAST(2, joint 1 lost, …, joint n lost) )
//! joint j lost = OR( every per-joint mode at joint j )
//! ```
//!
//! i.e. the accommodation keeps the task through the loss of one joint (the locked-joint
//! accommodation of the paper, §4, works on the n − 1 joints left) but not of two.
//!
//! Coverage. Each per-joint mode has a coverage c: the probability that its failure is
//! detected within the deadline, isolated to the right joint and accommodated. An uncovered
//! failure loses the task by itself. The tree and the coverages are combined by the
//! separable method of Amari, Dugan & Misra (1999), [`Analysis::probability_with_coverage`].
//! Without fault tolerance every c is 0 and the same tree gives
//! Q = 1 − Π(1 − q_e): the first failure of any mode loses the task.
//!
//! Every mode is non-repairable with a constant rate λ (per hour), q(t) = 1 − e^(−λt).
//!
//! ```
//! use ftarm_fta::arm::{Arm, ArmMode};
//!
//! // Two joints of one mode each (λ = 1e-4 /h), coverage 0.9: the duplex of Dugan & Trivedi,
//! // MTTF = 1/(2λ) + c/λ.
//! let arm = Arm {
//!     name: "duplex".into(),
//!     joints: 2,
//!     modes: vec![ArmMode { id: "motor".into(), rate: 1e-4, per_joint: true, coverage: 0.9 }],
//! };
//! let r = arm.reliability(&[1000.0])?;
//! assert!((r.mttf_with - (5000.0 + 9000.0)).abs() < 1e-6 * 14000.0);
//! assert!((r.mttf_without - 5000.0).abs() < 1e-6 * 5000.0);
//! # Ok::<(), ftarm_fta::FtaError>(())
//! ```

use crate::{Analysis, FaultTree, FtaError, Options};
use serde_json::json;

/// One failure mode of the arm.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmMode {
    /// The mode's id (an FMEA row id).
    pub id: String,
    /// Its constant failure rate λ [1/h] (per joint for a per-joint mode).
    pub rate: f64,
    /// Repeated at every joint (true) or once for the whole arm (false).
    pub per_joint: bool,
    /// Its coverage c ∈ [0, 1] (ignored for a system-wide mode, which no accommodation keeps).
    pub coverage: f64,
}

/// An arm: its joint count and its failure modes.
#[derive(Debug, Clone, PartialEq)]
pub struct Arm {
    /// Names the generated tree.
    pub name: String,
    /// The number of joints n (at least 1).
    pub joints: usize,
    /// The failure modes.
    pub modes: Vec<ArmMode>,
}

/// R(t) and the MTTF of an arm with and without fault tolerance.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmReliability {
    /// (t [h], R(t) without fault tolerance, R(t) with it).
    pub curve: Vec<(f64, f64, f64)>,
    /// MTTF without fault tolerance [h].
    pub mttf_without: f64,
    /// MTTF with fault tolerance [h].
    pub mttf_with: f64,
}

impl Arm {
    /// Name of the basic event of mode `id` at joint `j` (1-based; 0 for a system mode).
    fn event_name(id: &str, j: usize) -> String {
        if j == 0 {
            id.to_string()
        } else {
            format!("joint{j}/{id}")
        }
    }

    fn check(&self) -> Result<(), FtaError> {
        let bad = |what: &str, value: f64, range: &'static str, id: &str| FtaError::Value {
            event: id.to_string(),
            what: what.into(),
            value,
            range,
        };
        if self.joints == 0 {
            return Err(FtaError::Unsupported(format!(
                "arm `{}`: no joint",
                self.name
            )));
        }
        for m in &self.modes {
            if !(m.rate.is_finite() && m.rate > 0.0) {
                return Err(bad("failure rate λ", m.rate, "(0, ∞)", &m.id));
            }
            if !(0.0..=1.0).contains(&m.coverage) {
                return Err(bad("coverage c", m.coverage, "[0, 1]", &m.id));
            }
        }
        if !self.modes.iter().any(|m| m.per_joint) {
            return Err(FtaError::Unsupported(format!(
                "arm `{}`: no per-joint failure mode",
                self.name
            )));
        }
        Ok(())
    }

    /// The generated fault tree (module doc) and the coverage of each of its basic events.
    pub fn fault_tree(&self) -> Result<(FaultTree, Vec<f64>), FtaError> {
        self.check()?;
        let (mut events, mut coverage, mut top_args) = (Vec::new(), Vec::new(), Vec::new());
        for m in self.modes.iter().filter(|m| !m.per_joint) {
            events.push(json!({"name": Self::event_name(&m.id, 0), "lambda": m.rate}));
            coverage.push(0.0);
            top_args.push(Self::event_name(&m.id, 0));
        }
        let mut gates = Vec::new();
        let mut joints = Vec::new();
        for j in 1..=self.joints {
            let mut args = Vec::new();
            for m in self.modes.iter().filter(|m| m.per_joint) {
                let name = Self::event_name(&m.id, j);
                events.push(json!({"name": name, "lambda": m.rate}));
                coverage.push(m.coverage);
                args.push(name);
            }
            gates.push(json!({"name": format!("joint {j} lost"), "op": "or", "args": args}));
            joints.push(format!("joint {j} lost"));
        }
        // One joint lost is kept by the accommodation, two are not; a one-joint arm has no
        // joint to spare.
        let k = 2.min(self.joints);
        gates.push(json!({"name": "joints lost", "op": "atleast", "k": k, "args": joints}));
        top_args.push("joints lost".into());
        gates.insert(
            0,
            json!({"name": "task lost", "op": "or", "args": top_args}),
        );
        let text = json!({"name": self.name, "gates": gates, "basic_events": events});
        let tree = crate::json::parse(&self.name, &text.to_string())?;
        Ok((tree, coverage))
    }

    /// R(t) at each of `times` [h] and the MTTF, with the coverages (fault tolerance) and with
    /// every coverage 0 (none).
    pub fn reliability(&self, times: &[f64]) -> Result<ArmReliability, FtaError> {
        let (tree, coverage) = self.fault_tree()?;
        let analysis = Analysis::new(tree, Options::default())?;
        let none = vec![0.0; coverage.len()];
        let mut curve = Vec::with_capacity(times.len());
        for &t in times {
            let without = 1.0 - analysis.probability_with_coverage(&none, t)?;
            let with = 1.0 - analysis.probability_with_coverage(&coverage, t)?;
            curve.push((t, without, with));
        }
        Ok(ArmReliability {
            curve,
            mttf_without: analysis.mttf_with_coverage(&none)?,
            mttf_with: analysis.mttf_with_coverage(&coverage)?,
        })
    }
}
