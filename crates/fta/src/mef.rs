//! The Open-PSA Model Exchange Format (MEF 2.0d) reader, for the subset that fault-tree
//! benchmarks use: `define-fault-tree` and `model-data` holding `define-gate`,
//! `define-basic-event`, `define-house-event` and `define-parameter`; the connectives of
//! [`Op`], nested formulas and constants; and the expressions of [`Expr`].
//!
//! A model may span several files (SCRAM's Baobab1 keeps its basic events in a second file):
//! definitions are collected from all of them first, then references are resolved by name.
//! An untyped `<event name="…"/>` resolves to whichever of gate, basic event or house event
//! carries the name.

use crate::FtaError;
use crate::model::{Arg, BasicEvent, Expr, FaultTree, Formula, Gate, HouseEvent, Op, Parameter};
use roxmltree::{Document, Node};
use rustc_hash::FxHashMap;

/// What a name is defined as.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Gate,
    Basic,
    House,
}

/// One parsed input: its name (for messages) and its document.
struct Source<'a> {
    file: String,
    doc: Document<'a>,
}

/// Names of everything defined, with the defining elements.
#[derive(Default)]
struct Names<'a, 'i> {
    gates: Vec<(String, Node<'a, 'i>, usize)>,
    basic: Vec<(String, Node<'a, 'i>, usize)>,
    house: Vec<(String, Node<'a, 'i>, usize)>,
    params: Vec<(String, Node<'a, 'i>, usize)>,
    index: FxHashMap<String, Vec<(Kind, usize)>>,
    param_index: FxHashMap<String, usize>,
}

/// Parses MEF documents given as `(name, text)` pairs into one validated-shape model (the
/// caller runs [`FaultTree::validate`]).
pub fn parse(inputs: &[(String, String)]) -> Result<FaultTree, FtaError> {
    let mut sources = Vec::with_capacity(inputs.len());
    for (file, text) in inputs {
        let doc = Document::parse(text).map_err(|error| FtaError::Xml {
            file: file.clone(),
            error,
        })?;
        sources.push(Source {
            file: file.clone(),
            doc,
        });
    }
    let mut names = Names::default();
    let mut tree_name = String::new();
    for (i, s) in sources.iter().enumerate() {
        collect(s, i, &mut names, &mut tree_name)?;
    }
    resolve(&sources, &names, tree_name)
}

fn element_error(s: &Source, node: Node, reason: impl Into<String>) -> FtaError {
    let line = s.doc.text_pos_at(node.range().start).row;
    let name = node
        .attribute("name")
        .map(|n| format!(" name=\"{n}\""))
        .unwrap_or_default();
    FtaError::Element {
        file: s.file.clone(),
        line,
        element: node.tag_name().name().to_string(),
        name,
        reason: reason.into(),
    }
}

/// Element children, skipping the descriptive ones (`label`, `attributes`).
fn children<'a, 'i>(node: Node<'a, 'i>) -> impl Iterator<Item = Node<'a, 'i>> {
    node.children()
        .filter(|c| c.is_element())
        .filter(|c| !matches!(c.tag_name().name(), "label" | "attributes"))
}

fn name_of<'a>(s: &Source, node: Node<'a, '_>) -> Result<&'a str, FtaError> {
    match node.attribute("name") {
        Some(n) if !n.trim().is_empty() => Ok(n),
        _ => Err(element_error(s, node, "has no `name` attribute")),
    }
}

/// Phase 1: record every definition under its name.
fn collect<'a, 'i>(
    s: &'a Source<'i>,
    si: usize,
    names: &mut Names<'a, 'i>,
    tree_name: &mut String,
) -> Result<(), FtaError> {
    let root = s.doc.root_element();
    if root.tag_name().name() != "opsa-mef" {
        return Err(element_error(
            s,
            root,
            "the root element must be <opsa-mef>",
        ));
    }
    for block in children(root) {
        match block.tag_name().name() {
            "define-fault-tree" => {
                if tree_name.is_empty() {
                    *tree_name = name_of(s, block)?.to_string();
                }
            }
            "model-data" => {}
            other => {
                return Err(element_error(
                    s,
                    block,
                    format!(
                        "<{other}> is outside the supported MEF subset (fault trees and model data)"
                    ),
                ));
            }
        }
        for def in children(block) {
            define(s, si, def, names)?;
        }
    }
    Ok(())
}

fn define<'a, 'i>(
    s: &'a Source<'i>,
    si: usize,
    def: Node<'a, 'i>,
    names: &mut Names<'a, 'i>,
) -> Result<(), FtaError> {
    let name = name_of(s, def)?.to_string();
    let (kind, list, label) = match def.tag_name().name() {
        "define-gate" => (Some(Kind::Gate), &mut names.gates, "gate"),
        "define-basic-event" => (Some(Kind::Basic), &mut names.basic, "basic event"),
        "define-house-event" => (Some(Kind::House), &mut names.house, "house event"),
        "define-parameter" => (None, &mut names.params, "parameter"),
        other => {
            return Err(element_error(
                s,
                def,
                format!("<{other}> is outside the supported MEF subset"),
            ));
        }
    };
    let idx = list.len();
    match kind {
        Some(k) => {
            let entry = names.index.entry(name.clone()).or_default();
            if entry.iter().any(|&(kk, _)| kk == k) {
                return Err(FtaError::Duplicate { kind: label, name });
            }
            entry.push((k, idx));
        }
        None => {
            if names.param_index.insert(name.clone(), idx).is_some() {
                return Err(FtaError::Duplicate { kind: label, name });
            }
        }
    }
    list.push((name, def, si));
    Ok(())
}

/// Phase 2: parse the bodies, resolving names.
fn resolve(sources: &[Source], names: &Names, name: String) -> Result<FaultTree, FtaError> {
    let mut tree = FaultTree {
        name,
        ..FaultTree::default()
    };
    for (n, node, si) in &names.params {
        let s = &sources[*si];
        let body = single_child(s, *node)?;
        let expr = parse_expr(s, body, names, &format!("parameter `{n}`"), 0)?;
        tree.parameters.push(Parameter {
            name: n.clone(),
            expr,
        });
    }
    for (n, node, si) in &names.basic {
        let s = &sources[*si];
        let body = single_child(s, *node)?;
        let expr = parse_expr(s, body, names, &format!("basic event `{n}`"), 0)?;
        tree.basic_events.push(BasicEvent {
            name: n.clone(),
            expr,
        });
    }
    for (n, node, si) in &names.house {
        let s = &sources[*si];
        let state = match children(*node).next() {
            None => false,
            Some(c) if c.tag_name().name() == "constant" => parse_bool(s, c)?,
            Some(c) => return Err(element_error(s, c, "a house event holds one <constant>")),
        };
        tree.house_events.push(HouseEvent {
            name: n.clone(),
            state,
        });
    }
    for (n, node, si) in &names.gates {
        let s = &sources[*si];
        let body = single_child(s, *node)?;
        let formula = parse_formula(s, body, names, &format!("gate `{n}`"), 0)?;
        tree.gates.push(Gate {
            name: n.clone(),
            formula,
        });
    }
    Ok(tree)
}

/// Deepest nesting of formulas or expressions accepted: they are parsed, checked and built
/// recursively, so the depth is bounded here (gates referring to gates are not nested and
/// have no such limit).
pub const MAX_NESTING: usize = 256;

fn check_depth(s: &Source, node: Node, depth: usize) -> Result<(), FtaError> {
    if depth > MAX_NESTING {
        return Err(element_error(
            s,
            node,
            format!("formulas or expressions nested deeper than {MAX_NESTING}"),
        ));
    }
    Ok(())
}

fn single_child<'a, 'i>(s: &Source, node: Node<'a, 'i>) -> Result<Node<'a, 'i>, FtaError> {
    let mut it = children(node);
    match (it.next(), it.next()) {
        (Some(c), None) => Ok(c),
        (None, _) => Err(element_error(
            s,
            node,
            "has no body (expected one child element)",
        )),
        (Some(_), Some(extra)) => Err(element_error(
            s,
            extra,
            "unexpected second child element of the definition",
        )),
    }
}

fn parse_bool(s: &Source, node: Node) -> Result<bool, FtaError> {
    match node.attribute("value") {
        Some("true") => Ok(true),
        Some("false") => Ok(false),
        _ => Err(element_error(s, node, "`value` must be true or false")),
    }
}

fn parse_u32(s: &Source, node: Node, attr: &str) -> Result<u32, FtaError> {
    node.attribute(attr)
        .and_then(|v| v.trim().parse().ok())
        .ok_or_else(|| element_error(s, node, format!("`{attr}` must be a non-negative integer")))
}

fn parse_formula(
    s: &Source,
    node: Node,
    names: &Names,
    who: &str,
    depth: usize,
) -> Result<Formula, FtaError> {
    check_depth(s, node, depth)?;
    let tag = node.tag_name().name();
    let op = match tag {
        "and" => Op::And,
        "or" => Op::Or,
        "not" => Op::Not,
        "xor" => Op::Xor,
        "nand" => Op::Nand,
        "nor" => Op::Nor,
        "imply" => Op::Imply,
        "iff" => Op::Iff,
        "atleast" => Op::Atleast(parse_u32(s, node, "min")?),
        "cardinality" => Op::Cardinality(parse_u32(s, node, "min")?, parse_u32(s, node, "max")?),
        _ => {
            // A gate whose body is one reference or constant.
            let arg = parse_arg(s, node, names, who, depth)?;
            return Ok(Formula {
                op: Op::Null,
                args: vec![arg],
            });
        }
    };
    let args = children(node)
        .map(|c| parse_arg(s, c, names, who, depth + 1))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Formula { op, args })
}

fn parse_arg(
    s: &Source,
    node: Node,
    names: &Names,
    who: &str,
    depth: usize,
) -> Result<Arg, FtaError> {
    let wanted = match node.tag_name().name() {
        "event" => match node.attribute("type") {
            None => None,
            Some("gate") => Some(Kind::Gate),
            Some("basic-event") => Some(Kind::Basic),
            Some("house-event") => Some(Kind::House),
            Some(t) => return Err(element_error(s, node, format!("unknown event type `{t}`"))),
        },
        "gate" => Some(Kind::Gate),
        "basic-event" => Some(Kind::Basic),
        "house-event" => Some(Kind::House),
        "constant" => return Ok(Arg::Const(parse_bool(s, node)?)),
        "and" | "or" | "not" | "xor" | "nand" | "nor" | "imply" | "iff" | "atleast"
        | "cardinality" => {
            return Ok(Arg::Formula(Box::new(parse_formula(
                s, node, names, who, depth,
            )?)));
        }
        other => {
            return Err(element_error(
                s,
                node,
                format!("<{other}> is not a formula or an event reference (in {who})"),
            ));
        }
    };
    let name = name_of(s, node)?;
    let defs = names.index.get(name).map(Vec::as_slice).unwrap_or(&[]);
    let found: Vec<_> = defs
        .iter()
        .filter(|(k, _)| wanted.is_none_or(|w| w == *k))
        .collect();
    match found[..] {
        [&(k, i)] => Ok(match k {
            Kind::Gate => Arg::Gate(i),
            Kind::Basic => Arg::Basic(i),
            Kind::House => Arg::House(i),
        }),
        [] => Err(FtaError::Undefined {
            kind: match wanted {
                None => "event",
                Some(Kind::Gate) => "gate",
                Some(Kind::Basic) => "basic event",
                Some(Kind::House) => "house event",
            },
            name: name.to_string(),
            referrer: who.to_string(),
        }),
        _ => Err(FtaError::Ambiguous {
            name: name.to_string(),
            referrer: who.to_string(),
        }),
    }
}

/// `<float value=…/>` or `<int value=…/>`: a finite constant.
fn parse_number(s: &Source, node: Node) -> Result<Expr, FtaError> {
    let v: f64 = node
        .attribute("value")
        .and_then(|v| v.trim().parse().ok())
        .filter(|v: &f64| v.is_finite())
        .ok_or_else(|| element_error(s, node, "`value` must be a finite number"))?;
    Ok(Expr::Const(v))
}

/// `<parameter name=…/>` inside an expression: a reference to a defined parameter.
fn parse_parameter_ref(s: &Source, node: Node, names: &Names, who: &str) -> Result<Expr, FtaError> {
    let n = name_of(s, node)?;
    let i = names
        .param_index
        .get(n)
        .ok_or_else(|| FtaError::Undefined {
            kind: "parameter",
            name: n.to_string(),
            referrer: who.to_string(),
        })?;
    Ok(Expr::Param(*i))
}

/// The arguments of an expression that takes exactly `N` of them.
fn fixed_args<const N: usize>(
    s: &Source,
    node: Node,
    names: &Names,
    who: &str,
    depth: usize,
) -> Result<[Expr; N], FtaError> {
    let v = children(node)
        .map(|c| parse_expr(s, c, names, who, depth + 1))
        .collect::<Result<Vec<Expr>, FtaError>>()?;
    let got = v.len();
    v.try_into().map_err(|_| {
        element_error(
            s,
            node,
            format!("takes {N} arguments, got {got} (in {who})"),
        )
    })
}

fn parse_expr(
    s: &Source,
    node: Node,
    names: &Names,
    who: &str,
    depth: usize,
) -> Result<Expr, FtaError> {
    check_depth(s, node, depth)?;
    let tag = node.tag_name().name();
    let args = || -> Result<Vec<Expr>, FtaError> {
        children(node)
            .map(|c| parse_expr(s, c, names, who, depth + 1))
            .collect()
    };
    Ok(match tag {
        "float" | "int" => parse_number(s, node)?,
        "bool" => Expr::Const(if parse_bool(s, node)? { 1.0 } else { 0.0 }),
        "system-mission-time" => Expr::MissionTime,
        "parameter" => parse_parameter_ref(s, node, names, who)?,
        "exponential" => {
            let [l, t] = fixed_args(s, node, names, who, depth)?;
            Expr::Exponential(Box::new(l), Box::new(t))
        }
        "GLM" => Expr::Glm(Box::new(fixed_args(s, node, names, who, depth)?)),
        "add" | "sub" | "mul" | "div" => {
            let v = args()?;
            if v.is_empty() {
                return Err(element_error(
                    s,
                    node,
                    format!("has no argument (in {who})"),
                ));
            }
            match tag {
                "add" => Expr::Add(v),
                "sub" => Expr::Sub(v),
                "mul" => Expr::Mul(v),
                _ => Expr::Div(v),
            }
        }
        "uniform-deviate" | "normal-deviate" | "beta-deviate" | "gamma-deviate" => {
            let [x, y] = fixed_args(s, node, names, who, depth)?.map(Box::new);
            match tag {
                "uniform-deviate" => Expr::Uniform(x, y),
                "normal-deviate" => Expr::Normal(x, y),
                "beta-deviate" => Expr::Beta(x, y),
                _ => Expr::Gamma(x, y),
            }
        }
        "lognormal-deviate" => Expr::Lognormal(Box::new(fixed_args(s, node, names, who, depth)?)),
        other => {
            return Err(element_error(
                s,
                node,
                format!("<{other}> is outside the supported expressions (in {who})"),
            ));
        }
    })
}
