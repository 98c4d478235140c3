//! ROS 2 message definitions as bags carry them (`ros2msg` text: an MCAP schema record, a
//! sqlite bag's `message_definitions` table), and a JointState decoder that follows them.
//!
//! The text is the type's own `.msg` fields, then each type it uses after a line of `=` and a
//! line `MSG: pkg/Type`. [`JointStatePlan`] flattens the fields of the bag's JointState in the
//! bag's order, nested messages inlined, into steps that either keep a value ftarm reads
//! (`header.stamp.sec`, `header.stamp.nanosec`, `name`, `position`, `velocity`, `effort`) or
//! skip one by its declared type. A bag whose JointState has other fields, or the same ones in
//! another order, is so read as written; a kept field of another type than the standard one is
//! refused when the schema is read, before any message.

use std::collections::HashMap;

use crate::cdr::Cdr;
use crate::ros2::JointState;

/// Nesting deeper than this is refused (a ROS type cannot contain itself; this bounds a
/// malformed schema).
const MAX_DEPTH: usize = 16;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Prim {
    /// A fixed-size primitive of this many bytes (bool, byte, char, intN, uintN, floatN).
    Fixed(usize),
    /// string (bounded or not).
    Str,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Ty {
    Prim(Prim),
    /// Index into [`Defs::types`].
    Msg(usize),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Arity {
    One,
    Fixed(usize),
    Seq,
}

#[derive(Debug, Clone)]
struct Field {
    name: String,
    /// The type as written, for error messages.
    text: String,
    ty: Ty,
    arity: Arity,
}

/// The message types of one schema text, the schema's own type first.
#[derive(Debug, Clone)]
struct Defs {
    types: Vec<Vec<Field>>,
}

/// `pkg/Type`, `pkg/msg/Type` or a bare `Type` (of `pkg`; `Header` is std_msgs') as
/// `pkg/msg/Type`.
fn full_name(name: &str, pkg: &str) -> String {
    match name.split('/').collect::<Vec<_>>().as_slice() {
        [p, t] => format!("{p}/msg/{t}"),
        ["Header"] => "std_msgs/msg/Header".into(),
        [t] => format!("{pkg}/msg/{t}"),
        _ => name.into(),
    }
}

fn prim(base: &str) -> Option<Prim> {
    Some(match base {
        "bool" | "byte" | "char" | "int8" | "uint8" => Prim::Fixed(1),
        "int16" | "uint16" => Prim::Fixed(2),
        "int32" | "uint32" | "float32" => Prim::Fixed(4),
        "int64" | "uint64" | "float64" => Prim::Fixed(8),
        "string" => Prim::Str,
        s if s.starts_with("string<=") => Prim::Str,
        _ => return None,
    })
}

/// `float64[]`, `int32[3]`, `string<=8[<=4]` into the base type and the arity.
fn arity(t: &str) -> Result<(&str, Arity), String> {
    let Some(open) = t.strip_suffix(']').and_then(|r| r.rfind('[')) else {
        return Ok((t, Arity::One));
    };
    let inner = &t[open + 1..t.len() - 1];
    let a = if inner.is_empty() || inner.starts_with("<=") {
        Arity::Seq
    } else {
        Arity::Fixed(
            inner
                .parse()
                .map_err(|_| format!("bad array size in `{t}`"))?,
        )
    };
    Ok((&t[..open], a))
}

/// One section's field lines (constants, defaults and comments dropped) as (type, name).
fn field_lines(section: &str) -> Vec<(&str, &str)> {
    section
        .lines()
        .map(|l| l.split('#').next().unwrap_or("").trim())
        .filter(|l| !l.is_empty() && !l.starts_with("MSG:"))
        .filter_map(|l| {
            let mut it = l.split_whitespace();
            let (t, n) = (it.next()?, it.next()?);
            // A constant: `int32 X=1`, `int32 X = 1`.
            let constant = n.contains('=') || it.next().is_some_and(|x| x.starts_with('='));
            (!constant).then_some((t, n))
        })
        .collect()
}

impl Defs {
    /// Parses `text`, the definition of `top` (`pkg/msg/Type`) and its dependencies.
    fn parse(top: &str, text: &str) -> Result<Defs, String> {
        let mut names = vec![top.to_string()];
        let mut bodies = vec![String::new()];
        for line in text.lines() {
            let l = line.trim();
            if l.len() >= 3 && l.bytes().all(|b| b == b'=') {
                names.push(String::new());
                bodies.push(String::new());
            } else if let Some(n) = l.strip_prefix("MSG:") {
                *names.last_mut().expect("one section") = full_name(n.trim(), "");
            } else {
                let b = bodies.last_mut().expect("one section");
                b.push_str(line);
                b.push('\n');
            }
        }
        let index: HashMap<&str, usize> = names
            .iter()
            .enumerate()
            .map(|(i, n)| (n.as_str(), i))
            .collect();
        let mut types = Vec::with_capacity(names.len());
        for (name, body) in names.iter().zip(&bodies) {
            let pkg = name.split('/').next().unwrap_or("");
            let mut fields = Vec::new();
            for (t, n) in field_lines(body) {
                let (base, arity) = arity(t)?;
                let ty = match prim(base) {
                    Some(p) => Ty::Prim(p),
                    None if base == "wstring" || base.starts_with("wstring<=") => {
                        return Err(format!("field `{n}`: wstring is not read"));
                    }
                    None => {
                        Ty::Msg(*index.get(full_name(base, pkg).as_str()).ok_or_else(|| {
                            format!("field `{n}`: type `{base}` is not defined in the schema")
                        })?)
                    }
                };
                fields.push(Field {
                    name: n.to_string(),
                    text: t.to_string(),
                    ty,
                    arity,
                });
            }
            types.push(fields);
        }
        Ok(Defs { types })
    }

    /// Skips one value of `ty` × `arity`.
    fn skip(&self, c: &mut Cdr, ty: Ty, arity: Arity, depth: usize) -> Result<(), String> {
        if depth > MAX_DEPTH {
            return Err("nested too deep".into());
        }
        let count = match arity {
            Arity::One => 1,
            Arity::Fixed(n) => n,
            Arity::Seq => c.len(match ty {
                Ty::Prim(Prim::Fixed(s)) => s,
                _ => 1,
            })?,
        };
        match ty {
            Ty::Prim(Prim::Fixed(s)) => {
                let n = count.checked_mul(s).ok_or("array too long")?;
                c.take(n, s.min(8))?;
            }
            Ty::Prim(Prim::Str) => {
                for _ in 0..count {
                    let n = c.len(1)?;
                    c.take(n, 1)?;
                }
            }
            Ty::Msg(i) => {
                if count > c.left() {
                    return Err(format!("sequence of {count} longer than the message"));
                }
                for _ in 0..count {
                    for f in &self.types[i] {
                        self.skip(c, f.ty, f.arity, depth + 1)?;
                    }
                }
            }
        }
        Ok(())
    }
}

/// A JointState field ftarm keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Slot {
    Sec,
    Nanosec,
    Name,
    Position,
    Velocity,
    Effort,
}

/// What a kept field must be declared as, and the path it is found at.
const SLOTS: [(Slot, &str, &[&str]); 6] = [
    (Slot::Sec, "header.stamp.sec", &["int32", "uint32"]),
    (Slot::Nanosec, "header.stamp.nanosec", &["uint32", "int32"]),
    (Slot::Name, "name", &["string[]"]),
    (Slot::Position, "position", &["float64[]"]),
    (Slot::Velocity, "velocity", &["float64[]"]),
    (Slot::Effort, "effort", &["float64[]"]),
];

#[derive(Debug, Clone)]
struct Step {
    path: String,
    ty: Ty,
    arity: Arity,
    keep: Option<Slot>,
    /// Declared `uint…` (for the stamp's two fields).
    unsigned: bool,
}

/// A decoder of one bag's `sensor_msgs/msg/JointState`, following the bag's schema text.
#[derive(Debug, Clone)]
pub(crate) struct JointStatePlan {
    defs: Defs,
    steps: Vec<Step>,
}

impl JointStatePlan {
    /// The plan for a schema of `encoding` (only `ros2msg` is read) and `text`; on failure,
    /// why, in a phrase.
    pub(crate) fn new(encoding: &str, text: &str) -> Result<JointStatePlan, String> {
        if encoding != "ros2msg" {
            return Err(format!(
                "schema encoding `{encoding}` is not read (ros2msg is)"
            ));
        }
        let defs = Defs::parse("sensor_msgs/msg/JointState", text)?;
        let mut steps = Vec::new();
        flatten(&defs, 0, "", &mut steps, 0)?;
        for (slot, path, _) in SLOTS {
            let needed = !matches!(slot, Slot::Velocity | Slot::Effort);
            if needed && !steps.iter().any(|s| s.keep == Some(slot)) {
                return Err(format!("schema has no field `{path}`"));
            }
        }
        Ok(JointStatePlan { defs, steps })
    }

    /// Decodes CDR `bytes`; on failure, the field being read and why.
    pub(crate) fn decode(&self, bytes: &[u8]) -> Result<JointState, (String, String)> {
        let mut c = Cdr::new(bytes).map_err(|e| ("encapsulation".to_string(), e))?;
        let mut js = JointState {
            stamp: 0.0,
            name: Vec::new(),
            position: Vec::new(),
            velocity: Vec::new(),
            effort: Vec::new(),
        };
        let (mut sec, mut nsec) = (0i64, 0i64);
        for s in &self.steps {
            let r = match (s.keep, s.ty) {
                (Some(Slot::Sec), Ty::Prim(_)) => c.i32().map(|v| sec = signed(v, s)),
                (Some(Slot::Nanosec), Ty::Prim(_)) => c.i32().map(|v| nsec = signed(v, s)),
                (Some(Slot::Name), _) => c.strings().map(|v| js.name = v),
                (Some(Slot::Position), _) => c.f64s().map(|v| js.position = v),
                (Some(Slot::Velocity), _) => c.f64s().map(|v| js.velocity = v),
                (Some(Slot::Effort), _) => c.f64s().map(|v| js.effort = v),
                _ => self.defs.skip(&mut c, s.ty, s.arity, 0),
            };
            r.map_err(|e| (s.path.clone(), e))?;
        }
        js.stamp = sec as f64 + nsec as f64 * 1e-9;
        Ok(js)
    }
}

/// An int32 or uint32 field's value (read as int32 bits) by its declared type.
fn signed(v: i32, s: &Step) -> i64 {
    if s.unsigned {
        v as u32 as i64
    } else {
        v as i64
    }
}

/// Appends the steps of type `i`'s fields under `prefix`, nested single messages inlined.
fn flatten(
    defs: &Defs,
    i: usize,
    prefix: &str,
    out: &mut Vec<Step>,
    depth: usize,
) -> Result<(), String> {
    if depth > MAX_DEPTH {
        return Err("schema nested too deep".into());
    }
    for f in &defs.types[i] {
        let path = format!("{prefix}{}", f.name);
        if let (Ty::Msg(j), Arity::One) = (f.ty, f.arity) {
            flatten(defs, j, &format!("{path}."), out, depth + 1)?;
            continue;
        }
        let keep = SLOTS.iter().find(|(_, p, _)| *p == path);
        if let Some((_, _, types)) = keep
            && !types.contains(&f.text.as_str())
        {
            return Err(format!(
                "field `{path}` is `{}`, expected `{}`",
                f.text, types[0]
            ));
        }
        out.push(Step {
            path,
            ty: f.ty,
            arity: f.arity,
            keep: keep.map(|(s, _, _)| *s),
            unsigned: f.text.starts_with('u'),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const STANDARD: &str = "std_msgs/Header header\nstring[] name\nfloat64[] position\n\
        float64[] velocity\nfloat64[] effort\n\
        ================================================================================\n\
        MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n\
        ================================================================================\n\
        MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n";

    #[test]
    fn the_standard_schema_flattens_to_the_six_kept_fields_and_frame_id() {
        let p = JointStatePlan::new("ros2msg", STANDARD).unwrap();
        let paths: Vec<&str> = p.steps.iter().map(|s| s.path.as_str()).collect();
        assert_eq!(
            paths,
            [
                "header.stamp.sec",
                "header.stamp.nanosec",
                "header.frame_id",
                "name",
                "position",
                "velocity",
                "effort"
            ]
        );
        assert_eq!(p.steps[2].keep, None);
    }

    #[test]
    fn wrong_or_missing_fields_are_refused_by_name() {
        let e = JointStatePlan::new(
            "ros2msg",
            &STANDARD.replace("float64[] position", "float32[] position"),
        )
        .unwrap_err();
        assert_eq!(e, "field `position` is `float32[]`, expected `float64[]`");
        let e =
            JointStatePlan::new("ros2msg", &STANDARD.replace("string[] name\n", "")).unwrap_err();
        assert_eq!(e, "schema has no field `name`");
        let e = JointStatePlan::new(
            "ros2msg",
            &STANDARD.replace("MSG: std_msgs/Header", "MSG: x/Y"),
        )
        .unwrap_err();
        assert_eq!(
            e,
            "field `header`: type `std_msgs/Header` is not defined in the schema"
        );
        let e = JointStatePlan::new("ros2idl", STANDARD).unwrap_err();
        assert!(e.contains("`ros2idl` is not read"), "{e}");
    }
}
