//! ftarm's plain JSON form of a fault tree.
//!
//! ```json
//! {
//!   "name": "two-train",
//!   "gates": [
//!     {"name": "top", "op": "and", "args": ["train1", "train2"]},
//!     {"name": "train1", "op": "or", "args": ["valve1", "pump1"]},
//!     {"name": "train2", "op": "atleast", "k": 1, "args": ["valve2", "pump2"]}
//!   ],
//!   "basic_events": [
//!     {"name": "valve1", "probability": 0.4},
//!     {"name": "pump1", "lambda": 1e-5},
//!     {"name": "valve2", "glm": {"gamma": 0.01, "lambda": 1e-4, "mu": 0.1}},
//!     {"name": "pump2", "probability": 0.7, "error_factor": 3}
//!   ],
//!   "house_events": [{"name": "maintenance", "state": false}]
//! }
//! ```
//!
//! `op` is one of `and or not atleast cardinality xor nand nor imply iff null` (`k` for
//! atleast, `min`/`max` for cardinality); an argument is the name of a gate, basic event or
//! house event. A basic event has exactly one of `probability`, `lambda` (exponential at the
//! mission time) or `glm`; `error_factor` makes its value the mean of a lognormal deviate
//! with that 95 % error factor (for Monte Carlo).

use crate::FtaError;
use crate::model::{Arg, BasicEvent, Expr, FaultTree, Formula, Gate, HouseEvent, Op};
use rustc_hash::FxHashMap;
use serde::Deserialize;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Tree {
    #[serde(default)]
    name: String,
    gates: Vec<GateJ>,
    #[serde(default)]
    basic_events: Vec<EventJ>,
    #[serde(default)]
    house_events: Vec<HouseJ>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct GateJ {
    name: String,
    op: String,
    #[serde(default)]
    k: Option<u32>,
    #[serde(default)]
    min: Option<u32>,
    #[serde(default)]
    max: Option<u32>,
    args: Vec<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct EventJ {
    name: String,
    probability: Option<f64>,
    lambda: Option<f64>,
    glm: Option<GlmJ>,
    error_factor: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct GlmJ {
    gamma: f64,
    lambda: f64,
    mu: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct HouseJ {
    name: String,
    state: bool,
}

/// Parses the JSON form (`file` names the input in messages).
pub fn parse(file: &str, text: &str) -> Result<FaultTree, FtaError> {
    let t: Tree = serde_json::from_str(text).map_err(|error| FtaError::Json {
        file: file.to_string(),
        error,
    })?;
    resolve(&t)
}

fn resolve<'t>(t: &'t Tree) -> Result<FaultTree, FtaError> {
    let mut index: FxHashMap<&'t str, Arg> = FxHashMap::default();
    let mut claim = |name: &'t str, a: Arg, kind: &'static str| {
        if index.insert(name, a).is_some() {
            return Err(FtaError::Duplicate {
                kind,
                name: name.to_string(),
            });
        }
        Ok(())
    };
    for (i, g) in t.gates.iter().enumerate() {
        claim(&g.name, Arg::Gate(i), "gate")?;
    }
    for (i, e) in t.basic_events.iter().enumerate() {
        claim(&e.name, Arg::Basic(i), "event")?;
    }
    for (i, h) in t.house_events.iter().enumerate() {
        claim(&h.name, Arg::House(i), "event")?;
    }
    let mut tree = FaultTree {
        name: t.name.clone(),
        ..FaultTree::default()
    };
    for g in &t.gates {
        tree.gates.push(gate(g, &index)?);
    }
    for e in &t.basic_events {
        tree.basic_events.push(event(e)?);
    }
    tree.house_events = t
        .house_events
        .iter()
        .map(|h| HouseEvent {
            name: h.name.clone(),
            state: h.state,
        })
        .collect();
    Ok(tree)
}

fn gate(g: &GateJ, index: &FxHashMap<&str, Arg>) -> Result<Gate, FtaError> {
    let who = format!("gate `{}`", g.name);
    let missing = |field: &str| FtaError::Arity {
        gate: g.name.clone(),
        reason: format!("op `{}` needs the field `{field}`", g.op),
    };
    let op = match g.op.as_str() {
        "and" => Op::And,
        "or" => Op::Or,
        "not" => Op::Not,
        "xor" => Op::Xor,
        "nand" => Op::Nand,
        "nor" => Op::Nor,
        "imply" => Op::Imply,
        "iff" => Op::Iff,
        "null" => Op::Null,
        "atleast" => Op::Atleast(g.k.ok_or_else(|| missing("k"))?),
        "cardinality" => Op::Cardinality(
            g.min.ok_or_else(|| missing("min"))?,
            g.max.ok_or_else(|| missing("max"))?,
        ),
        other => {
            return Err(FtaError::Arity {
                gate: g.name.clone(),
                reason: format!("unknown op `{other}`"),
            });
        }
    };
    let args = g
        .args
        .iter()
        .map(|a| {
            index
                .get(a.as_str())
                .cloned()
                .ok_or_else(|| FtaError::Undefined {
                    kind: "event",
                    name: a.clone(),
                    referrer: who.clone(),
                })
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Gate {
        name: g.name.clone(),
        formula: Formula { op, args },
    })
}

fn event(e: &EventJ) -> Result<BasicEvent, FtaError> {
    let bad = || {
        FtaError::Unsupported(format!(
            "basic event `{}`: give exactly one of `probability`, `lambda`, `glm`",
            e.name
        ))
    };
    let expr = match (e.probability, e.lambda, &e.glm) {
        (Some(p), None, None) => Expr::Const(p),
        (None, Some(l), None) => {
            Expr::Exponential(Box::new(Expr::Const(l)), Box::new(Expr::MissionTime))
        }
        (None, None, Some(g)) => Expr::Glm(Box::new([
            Expr::Const(g.gamma),
            Expr::Const(g.lambda),
            Expr::Const(g.mu),
            Expr::MissionTime,
        ])),
        _ => return Err(bad()),
    };
    let expr = match e.error_factor {
        None => expr,
        Some(ef) if ef >= 1.0 && ef.is_finite() => {
            Expr::Lognormal(Box::new([expr, Expr::Const(ef), Expr::Const(0.95)]))
        }
        Some(ef) => {
            return Err(FtaError::Value {
                event: e.name.clone(),
                what: "error_factor".into(),
                value: ef,
                range: "[1, ∞)",
            });
        }
    };
    Ok(BasicEvent {
        name: e.name.clone(),
        expr,
    })
}
