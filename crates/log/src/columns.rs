//! Any CSV with a column map: which column is time and in what unit, and a pattern per
//! signal (`q=pos_{j}`) with its unit. Units are never guessed: a signal without one is
//! [`LogError::UnitNotGiven`].
//!
//! The map is JSON or a `--columns`-style string, fields separated by `;`:
//!
//! ```text
//! time=t[ms]; joints=1..7; q=pos_{j}[deg]; qd=vel_{j}[deg/s]; input=tau_{j}[N·m]
//! {"time": "t[ms]", "joints": ["1", "2"], "q": "pos_{j}[deg]", "input": "i_{j}[A]"}
//! ```
//!
//! `joints` is a list of names (`a,b,c`) or an inclusive integer range (`1..7`); `{j}` in a
//! pattern is replaced by each in turn, and the table's joints carry those names. Units:
//! time `s`, `ms`, `us`, `ns`; q `rad`, `deg`; q̇ `rad/s`, `deg/s`; input `N·m` (also `Nm`,
//! `N.m`: torque), `A` (current), `V` (voltage).

use std::io::Read;
use std::path::Path;

use crate::csvio::{CsvStream, Record, RowPlan};
use crate::error::LogError;
use crate::table::{Budget, Builder, InputKind, Row, RowCheck, Table};

/// A column map, parsed and checked (see the module doc for its text forms).
#[derive(Debug, Clone, PartialEq)]
pub struct ColumnMap {
    /// Time column.
    pub time: String,
    /// Seconds per unit of the time column.
    pub time_scale: f64,
    /// Joint names, substituted for `{j}`.
    pub joints: Vec<String>,
    /// Position pattern and its factor to rad.
    pub q: (String, f64),
    /// Velocity pattern and its factor to rad/s.
    pub qd: Option<(String, f64)>,
    /// Input pattern and its kind.
    pub input: Option<(String, InputKind)>,
}

#[derive(serde::Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct Raw {
    time: Option<String>,
    joints: Option<Joints>,
    q: Option<String>,
    qd: Option<String>,
    input: Option<String>,
}

#[derive(serde::Deserialize)]
#[serde(untagged)]
enum Joints {
    List(Vec<String>),
    Text(String),
}

impl ColumnMap {
    /// Parses a map, JSON if it starts with `{`, else the `;`-separated string. `file` (the
    /// log the map is for) is named in errors.
    pub fn parse(file: &Path, text: &str) -> Result<ColumnMap, LogError> {
        let bad = |detail: String| LogError::BadMap {
            file: file.to_path_buf(),
            detail,
        };
        let raw = if text.trim_start().starts_with('{') {
            serde_json::from_str::<Raw>(text).map_err(|e| bad(e.to_string()))?
        } else {
            raw_from_string(text).map_err(bad)?
        };
        let need = |v: Option<String>, f: &str| v.ok_or_else(|| bad(format!("no `{f}` entry")));
        let (time, tu) = split_unit(&need(raw.time, "time")?);
        let joints = match raw.joints.ok_or_else(|| bad("no `joints` entry".into()))? {
            Joints::List(v) => v,
            Joints::Text(s) => joint_list(&s).map_err(bad)?,
        };
        if joints.is_empty() {
            return Err(bad("`joints` is empty".into()));
        }
        let (q, qu) = split_unit(&need(raw.q, "q")?);
        let time_scale = unit(
            file,
            "time",
            tu,
            &[("s", 1.0), ("ms", 1e-3), ("us", 1e-6), ("ns", 1e-9)],
        )?;
        let deg = std::f64::consts::PI / 180.0;
        let q = (q, unit(file, "q", qu, &[("rad", 1.0), ("deg", deg)])?);
        let qd = match raw.qd {
            Some(s) => {
                let (p, u) = split_unit(&s);
                Some((p, unit(file, "qd", u, &[("rad/s", 1.0), ("deg/s", deg)])?))
            }
            None => None,
        };
        let input = match raw.input {
            Some(s) => Some(input_unit(file, &s)?),
            None => None,
        };
        Ok(ColumnMap {
            time,
            time_scale,
            joints,
            q,
            qd,
            input,
        })
    }

    fn columns(&self, pattern: &str) -> Vec<String> {
        self.joints
            .iter()
            .map(|j| pattern.replace("{j}", j))
            .collect()
    }
}

/// `key=value; key=value` into the raw map.
fn raw_from_string(text: &str) -> Result<Raw, String> {
    let mut raw = Raw::default();
    for part in text.split(';').map(str::trim).filter(|p| !p.is_empty()) {
        let (k, v) = part
            .split_once('=')
            .ok_or(format!("entry {part:?} is not key=value"))?;
        let v = Some(v.trim().to_string());
        match k.trim() {
            "time" => raw.time = v,
            "joints" => raw.joints = v.map(Joints::Text),
            "q" => raw.q = v,
            "qd" => raw.qd = v,
            "input" => raw.input = v,
            other => {
                return Err(format!(
                    "unknown entry `{other}` (time, joints, q, qd, input)"
                ));
            }
        }
    }
    Ok(raw)
}

/// `a,b,c` or the inclusive range `1..7`.
fn joint_list(s: &str) -> Result<Vec<String>, String> {
    if let Some((a, b)) = s.split_once("..") {
        let (a, b): (u32, u32) = (
            a.trim().parse().map_err(|_| format!("bad range {s:?}"))?,
            b.trim().parse().map_err(|_| format!("bad range {s:?}"))?,
        );
        if b < a || b - a > 1000 {
            return Err(format!("bad range {s:?}"));
        }
        return Ok((a..=b).map(|k| k.to_string()).collect());
    }
    Ok(s.split(',')
        .map(|j| j.trim().to_string())
        .filter(|j| !j.is_empty())
        .collect())
}

/// `pattern[unit]` into the pattern and the unit, if given.
fn split_unit(s: &str) -> (String, Option<String>) {
    let s = s.trim();
    match s.strip_suffix(']').and_then(|r| r.rsplit_once('[')) {
        Some((p, u)) => (p.trim().to_string(), Some(u.trim().to_string())),
        None => (s.to_string(), None),
    }
}

fn unit(
    file: &Path,
    field: &str,
    u: Option<String>,
    known: &[(&str, f64)],
) -> Result<f64, LogError> {
    let hint = || known.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ");
    let u = u.ok_or_else(|| LogError::UnitNotGiven {
        file: file.to_path_buf(),
        field: field.to_string(),
        hint: format!("write {field}=pattern[unit], unit one of {}", hint()),
    })?;
    known
        .iter()
        .find(|(n, _)| *n == u)
        .map(|(_, f)| *f)
        .ok_or_else(|| LogError::BadMap {
            file: file.to_path_buf(),
            detail: format!("`{field}`: unknown unit `{u}` (one of {})", hint()),
        })
}

fn input_unit(file: &Path, s: &str) -> Result<(String, InputKind), LogError> {
    let (p, u) = split_unit(s);
    let known = "N·m (or Nm, N.m: torque), A (current), V (voltage)";
    let kind = match u.as_deref() {
        Some("N·m" | "Nm" | "N.m") => InputKind::Torque,
        Some("A") => InputKind::Current,
        Some("V") => InputKind::Voltage,
        Some(other) => {
            return Err(LogError::BadMap {
                file: file.to_path_buf(),
                detail: format!("`input`: unknown unit `{other}` (one of {known})"),
            });
        }
        None => {
            return Err(LogError::UnitNotGiven {
                file: file.to_path_buf(),
                field: "input".into(),
                hint: format!("write input=pattern[unit], unit one of {known}"),
            });
        }
    };
    Ok((p, kind))
}

/// Reads a CSV at `path` with `map`; see [`read_csv_from`].
pub fn read_csv(path: &Path, map: &ColumnMap, budget: Budget) -> Result<Table, LogError> {
    let f = std::fs::File::open(path).map_err(|source| LogError::Io {
        file: path.to_path_buf(),
        source,
    })?;
    read_csv_from(path, f, map, budget)
}

/// Reads a CSV (delimiter from its header line: `,`, `;`, tab or space) with `map`. Every
/// column the map names must be in the header ([`LogError::UnknownColumn`]); others are
/// ignored. Values are converted to s, rad, rad/s. The whole log is held; to replay it one
/// sample at a time instead, [`CsvSamples`].
pub fn read_csv_from<R: Read>(
    name: &Path,
    reader: R,
    map: &ColumnMap,
    budget: Budget,
) -> Result<Table, LogError> {
    let mut s = CsvStream::open(name, reader, None)?;
    let cols = Cols::resolve(name, &s, map)?;
    let mut b = Builder::new(
        name,
        &map.time,
        map.joints.clone(),
        cols.qd.is_some(),
        map.input.as_ref().map(|(_, k)| *k),
        budget,
    );
    let mut row = cols.row(map);
    while s.next()? {
        cols.fill(&s, map, &mut row)?;
        b.push(&|| s.at(), &row)?;
    }
    b.finish()
}

/// The header's columns of each signal of a map.
struct Cols {
    t: usize,
    q: Vec<(usize, String)>,
    qd: Option<Vec<(usize, String)>>,
    input: Option<Vec<(usize, String)>>,
}

impl Cols {
    fn resolve<R: Read>(name: &Path, s: &CsvStream<R>, map: &ColumnMap) -> Result<Cols, LogError> {
        let col = |c: &str| {
            s.columns
                .get(c)
                .copied()
                .ok_or_else(|| LogError::UnknownColumn {
                    file: name.to_path_buf(),
                    column: c.to_string(),
                    detail: "unknown",
                })
        };
        let cols = |p: &str| -> Result<Vec<(usize, String)>, LogError> {
            map.columns(p)
                .into_iter()
                .map(|c| Ok((col(&c)?, c)))
                .collect()
        };
        Ok(Cols {
            t: col(&map.time)?,
            q: cols(&map.q.0)?,
            qd: map.qd.as_ref().map(|(p, _)| cols(p)).transpose()?,
            input: map.input.as_ref().map(|(p, _)| cols(p)).transpose()?,
        })
    }

    /// The whole-row parse's plan: the columns in the order [`Cols::fill_parsed`] reads them
    /// (time, q, q̇, input); `None` if a column feeds two signals.
    fn plan(&self, width: usize) -> Option<RowPlan> {
        let mut cols = vec![self.t];
        for c in [Some(&self.q), self.qd.as_ref(), self.input.as_ref()]
            .into_iter()
            .flatten()
        {
            cols.extend(c.iter().map(|(c, _)| *c));
        }
        RowPlan::new(width, &cols)
    }

    /// The numbers of a record parsed whole by [`Cols::plan`] into `row`, in SI units: the
    /// same products as [`Cols::fill`].
    fn fill_parsed(&self, vals: &[f64], map: &ColumnMap, row: &mut Row) {
        let n = self.q.len();
        row.t = vals[0] * map.time_scale;
        let mut at = 1;
        for (o, v) in row.q.iter_mut().zip(&vals[at..at + n]) {
            *o = v * map.q.1;
        }
        at += n;
        if let (Some(_), Some((_, f))) = (&self.qd, &map.qd) {
            for (o, v) in row.qd.iter_mut().zip(&vals[at..at + n]) {
                *o = v * f;
            }
            at += n;
        }
        if self.input.is_some() {
            // `fill`'s factor 1.0 is exact: the same bits.
            row.input.copy_from_slice(&vals[at..at + n]);
        }
    }

    fn row(&self, map: &ColumnMap) -> Row {
        Row::sized(map.joints.len(), self.qd.is_some(), self.input.is_some())
    }

    /// The current record of `s` into `row`, in SI units.
    fn fill<R: Read>(
        &self,
        s: &CsvStream<R>,
        map: &ColumnMap,
        row: &mut Row,
    ) -> Result<(), LogError> {
        row.t = s.number(self.t, &map.time)? * map.time_scale;
        fill(s, &self.q, map.q.1, &mut row.q)?;
        if let (Some(c), Some((_, f))) = (&self.qd, &map.qd) {
            fill(s, c, *f, &mut row.qd)?;
        }
        if let Some(c) = &self.input {
            fill(s, c, 1.0, &mut row.input)?;
        }
        Ok(())
    }
}

/// A CSV with a column map read one sample at a time ([`crate::Samples`]): the log is never
/// held, whatever its length. The rows pass the checks a [`Table`]'s do (finite, time strictly
/// increasing, an exact repeat dropped and counted), and [`CsvSamples::select`] puts the joints
/// in a model's order by name, as [`Table::select`] does.
pub struct CsvSamples<R: Read> {
    s: CsvStream<R>,
    map: ColumnMap,
    cols: Cols,
    /// The whole-row parse's plan and its numbers ([`CsvStream::next_parsed`]).
    plan: Option<RowPlan>,
    vals: Vec<f64>,
    raw: Row,
    check: RowCheck,
    /// Output joint names and, per output joint, its column in `raw` (none: the map's order).
    joints: Vec<String>,
    order: Option<Vec<usize>>,
    out: Row,
}

impl CsvSamples<std::fs::File> {
    /// Opens the CSV at `path` with `map`; see [`CsvSamples::from_reader`].
    pub fn open(path: &Path, map: &ColumnMap) -> Result<Self, LogError> {
        let f = std::fs::File::open(path).map_err(|source| LogError::Io {
            file: path.to_path_buf(),
            source,
        })?;
        CsvSamples::from_reader(path, f, map)
    }
}

impl<R: Read> CsvSamples<R> {
    /// Reads the header of `reader` (named `name` in errors) and resolves `map`'s columns, as
    /// [`read_csv_from`] does.
    pub fn from_reader(name: &Path, reader: R, map: &ColumnMap) -> Result<Self, LogError> {
        let s = CsvStream::open(name, reader, None)?;
        let cols = Cols::resolve(name, &s, map)?;
        let raw = cols.row(map);
        let plan = cols.plan(s.width);
        Ok(CsvSamples {
            vals: vec![0.0; 1 + 3 * map.joints.len()],
            plan,
            s,
            check: RowCheck::new(name, &map.time, map.joints.clone()),
            joints: map.joints.clone(),
            order: None,
            out: raw.clone(),
            raw,
            cols,
            map: map.clone(),
        })
    }

    /// The same stream with the joints renamed by `names` (log name → model name) and put in
    /// the order of `order`, matched by name; a name of `order` the renamed log lacks is
    /// [`LogError::MissingJoint`].
    pub fn select(mut self, names: &crate::NameMap, order: &[&str]) -> Result<Self, LogError> {
        let renamed: Vec<&str> = self.map.joints.iter().map(|j| names.apply(j)).collect();
        let mut cols = Vec::with_capacity(order.len());
        for want in order {
            let c =
                renamed
                    .iter()
                    .position(|j| j == want)
                    .ok_or_else(|| LogError::MissingJoint {
                        file: self.s.file.clone(),
                        at: "header".into(),
                        joint: (*want).to_string(),
                        found: renamed.join(", "),
                    })?;
            cols.push(c);
        }
        self.joints = order.iter().map(|s| (*s).to_string()).collect();
        let n = order.len();
        self.out = Row::sized(n, !self.raw.qd.is_empty(), !self.raw.input.is_empty());
        self.order = Some(cols);
        Ok(self)
    }

    /// The next record into `raw`, parsed whole where the plan allows, else split and read
    /// field by field (the errors name the field); false at the end.
    fn read_record(&mut self) -> Result<bool, LogError> {
        let Some(plan) = &self.plan else {
            if !self.s.next()? {
                return Ok(false);
            }
            self.cols.fill(&self.s, &self.map, &mut self.raw)?;
            return Ok(true);
        };
        match self.s.next_parsed(plan, &mut self.vals)? {
            Record::End => return Ok(false),
            Record::Parsed => self.cols.fill_parsed(&self.vals, &self.map, &mut self.raw),
            Record::Split => self.cols.fill(&self.s, &self.map, &mut self.raw)?,
        }
        Ok(true)
    }

    /// `raw` into `out` in the selected order.
    fn permute(&mut self) {
        let (Some(order), Some(raw)) = (&self.order, self.check.last()) else {
            return;
        };
        let out = &mut self.out;
        out.t = raw.t;
        for (i, &c) in order.iter().enumerate() {
            out.q[i] = raw.q[c];
            if !raw.qd.is_empty() {
                out.qd[i] = raw.qd[c];
            }
            if !raw.input.is_empty() {
                out.input[i] = raw.input[c];
            }
        }
    }
}

impl<R: Read> crate::Samples for CsvSamples<R> {
    fn file(&self) -> &Path {
        &self.s.file
    }
    fn joints(&self) -> &[String] {
        &self.joints
    }
    fn has_qd(&self) -> bool {
        self.cols.qd.is_some()
    }
    fn input_kind(&self) -> Option<InputKind> {
        self.map.input.as_ref().map(|(_, k)| *k)
    }
    fn next_sample(&mut self) -> Result<Option<&Row>, LogError> {
        loop {
            if !self.read_record()? {
                return Ok(None);
            }
            let s = &self.s;
            if self.check.accept_swap(&|| s.at(), &mut self.raw)? {
                break;
            }
        }
        // The kept row is the check's last sample (`raw` now holds the one before, which
        // the next read overwrites whole).
        if self.order.is_none() {
            // In the map's order: the row as read, no copy.
            return Ok(self.check.last());
        }
        self.permute();
        Ok(Some(&self.out))
    }
    fn at(&self) -> String {
        self.s.at()
    }
    fn repeats_dropped(&self) -> usize {
        self.check.repeats
    }
}

fn fill<R: Read>(
    s: &CsvStream<R>,
    cols: &[(usize, String)],
    scale: f64,
    out: &mut [f64],
) -> Result<(), LogError> {
    for (o, (c, name)) in out.iter_mut().zip(cols) {
        *o = s.number(*c, name)? * scale;
    }
    Ok(())
}
