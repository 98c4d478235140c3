//! The one table every reader yields: time [s], and per joint q [rad], q̇ [rad/s] where
//! logged, and the input (torque [N·m], current [A] or voltage [V]) where logged.

use std::path::{Path, PathBuf};

use crate::error::LogError;

/// What the logged input is. Its unit is fixed by the kind (SI) and is always stated by the
/// user or by the format's own documentation, never guessed from the numbers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum InputKind {
    /// Joint torque [N·m].
    Torque,
    /// Motor current [A].
    Current,
    /// Motor voltage [V].
    Voltage,
}

impl InputKind {
    /// The SI unit the table holds this input in.
    pub fn unit(self) -> &'static str {
        match self {
            InputKind::Torque => "N·m",
            InputKind::Current => "A",
            InputKind::Voltage => "V",
        }
    }
}

/// Memory budget of a reader, checked before each sample is stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Budget {
    /// Most samples a table may hold.
    pub max_samples: usize,
}

impl Default for Budget {
    /// 4 M samples: a 1-hour log at 1 kHz with margin (about 0.6 GB at n = 6 with q, q̇ and
    /// an input).
    fn default() -> Self {
        Self {
            max_samples: 4_000_000,
        }
    }
}

/// A time-aligned log: one row per sample, strictly increasing in time.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    joints: Vec<String>,
    time: Vec<f64>,
    q: Vec<f64>,
    qd: Option<Vec<f64>>,
    input: Option<(InputKind, Vec<f64>)>,
    repeats_dropped: usize,
}

impl Table {
    /// Joint names, in the table's column order.
    pub fn joints(&self) -> &[String] {
        &self.joints
    }
    /// Number of joints n.
    pub fn n(&self) -> usize {
        self.joints.len()
    }
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.time.len()
    }
    /// True when the table holds no sample (readers never return one).
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }
    /// Sample times [s], strictly increasing.
    pub fn time(&self) -> &[f64] {
        &self.time
    }
    /// Joint positions of sample `k` [rad].
    pub fn q(&self, k: usize) -> &[f64] {
        let n = self.n();
        &self.q[k * n..(k + 1) * n]
    }
    /// Joint velocities of sample `k` [rad/s], if logged.
    pub fn qd(&self, k: usize) -> Option<&[f64]> {
        let n = self.n();
        self.qd.as_ref().map(|v| &v[k * n..(k + 1) * n])
    }
    /// The input's kind (and so its unit), if logged.
    pub fn input_kind(&self) -> Option<InputKind> {
        self.input.as_ref().map(|(k, _)| *k)
    }
    /// The input of sample `k` in the unit of [`Table::input_kind`], if logged.
    pub fn input(&self, k: usize) -> Option<&[f64]> {
        let n = self.n();
        self.input.as_ref().map(|(_, v)| &v[k * n..(k + 1) * n])
    }
    /// How many exact repeats of a sample (same stamp, same values) the reader dropped.
    pub fn repeats_dropped(&self) -> usize {
        self.repeats_dropped
    }
    /// Column index of joint `name`, if present.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j == name)
    }

    /// The same samples with the joints renamed by `map` (log name → model name; names not
    /// in the map are kept) and then put in the order of `order`, matched by name. A name of
    /// `order` that the renamed log lacks is [`LogError::MissingJoint`].
    pub fn select(
        &self,
        file: &Path,
        map: &crate::NameMap,
        order: &[&str],
    ) -> Result<Table, LogError> {
        let renamed: Vec<String> = self
            .joints
            .iter()
            .map(|j| map.apply(j).to_string())
            .collect();
        let mut cols = Vec::with_capacity(order.len());
        for want in order {
            match renamed.iter().position(|j| j == want) {
                Some(c) => cols.push(c),
                None => {
                    return Err(LogError::MissingJoint {
                        file: file.to_path_buf(),
                        at: "header".into(),
                        joint: (*want).to_string(),
                        found: renamed.join(", "),
                    });
                }
            }
        }
        let n = self.n();
        let pick = |v: &[f64]| -> Vec<f64> {
            v.chunks_exact(n)
                .flat_map(|row| cols.iter().map(move |&c| row[c]))
                .collect()
        };
        Ok(Table {
            joints: order.iter().map(|s| (*s).to_string()).collect(),
            time: self.time.clone(),
            q: pick(&self.q),
            qd: self.qd.as_deref().map(pick),
            input: self.input.as_ref().map(|(k, v)| (*k, pick(v))),
            repeats_dropped: self.repeats_dropped,
        })
    }
}

/// One sample as a reader hands it to [`Builder::push`]: `q` has n values, `qd` and `input`
/// have n values when the table has them and are empty otherwise.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Row {
    /// Time [s].
    pub t: f64,
    /// Joint positions [rad].
    pub q: Vec<f64>,
    /// Joint velocities [rad/s].
    pub qd: Vec<f64>,
    /// Input, in the unit of its kind.
    pub input: Vec<f64>,
}

impl Row {
    /// Copies `other` into this row, reusing its buffers (the derived `clone_from` would
    /// allocate a new row per sample).
    pub fn copy_from(&mut self, other: &Row) {
        self.t = other.t;
        self.q.clone_from(&other.q);
        self.qd.clone_from(&other.qd);
        self.input.clone_from(&other.input);
    }

    /// A row sized for `n` joints, with or without q̇ and input.
    pub fn sized(n: usize, qd: bool, input: bool) -> Row {
        Row {
            t: 0.0,
            q: vec![0.0; n],
            qd: if qd { vec![0.0; n] } else { Vec::new() },
            input: if input { vec![0.0; n] } else { Vec::new() },
        }
    }
}

/// Collects rows into a [`Table`], checking on each: finite values, time strictly increasing
/// (an exact repeat is dropped and counted; the same stamp with other values is an error),
/// and the budget before storing.
#[derive(Debug)]
pub struct Builder {
    budget: Budget,
    table: Table,
    check: RowCheck,
}

/// The checks every sample passes, stored in a [`Table`] or streamed
/// ([`crate::Samples`]): finite values, time strictly increasing, an exact repeat of the last
/// sample dropped and counted, the same stamp with other values refused.
#[derive(Debug, Clone)]
pub(crate) struct RowCheck {
    pub(crate) file: PathBuf,
    time_field: String,
    joints: Vec<String>,
    last: Option<Row>,
    pub(crate) repeats: usize,
}

impl RowCheck {
    pub(crate) fn new(file: &Path, time_field: &str, joints: Vec<String>) -> RowCheck {
        RowCheck {
            file: file.to_path_buf(),
            time_field: time_field.to_string(),
            joints,
            last: None,
            repeats: 0,
        }
    }

    /// `Ok(true)`: keep `row` (it becomes the last sample); `Ok(false)`: an exact repeat of
    /// the last sample, dropped and counted.
    pub(crate) fn accept(&mut self, at: &dyn Fn() -> String, row: &Row) -> Result<bool, LogError> {
        if !self.is_new(at, row)? {
            return Ok(false);
        }
        match &mut self.last {
            Some(last) => last.copy_from(row),
            None => self.last = Some(row.clone()),
        }
        Ok(true)
    }

    /// [`RowCheck::accept`], with a kept `row` swapped into the last sample instead of copied
    /// (no copy per sample): `row` then holds the sample before, for the caller to overwrite
    /// whole with the next one, and the kept sample is [`RowCheck::last`].
    pub(crate) fn accept_swap(
        &mut self,
        at: &dyn Fn() -> String,
        row: &mut Row,
    ) -> Result<bool, LogError> {
        if !self.is_new(at, row)? {
            return Ok(false);
        }
        match &mut self.last {
            Some(last) => std::mem::swap(last, row),
            None => self.last = Some(row.clone()),
        }
        Ok(true)
    }

    /// The last sample kept.
    pub(crate) fn last(&self) -> Option<&Row> {
        self.last.as_ref()
    }

    /// The checks of [`RowCheck::accept`]: `Ok(false)` for an exact repeat (counted).
    fn is_new(&mut self, at: &dyn Fn() -> String, row: &Row) -> Result<bool, LogError> {
        self.check_finite(at, row)?;
        if let Some(last) = &self.last {
            if row.t == last.t {
                if row == last {
                    self.repeats += 1;
                    return Ok(false);
                }
                return Err(LogError::DuplicateStamp {
                    file: self.file.clone(),
                    at: at(),
                    field: self.time_field.clone(),
                    time: row.t,
                });
            }
            if row.t < last.t {
                return Err(LogError::TimeBack {
                    file: self.file.clone(),
                    at: at(),
                    field: self.time_field.clone(),
                    previous: last.t,
                    time: row.t,
                });
            }
        }
        Ok(true)
    }

    fn check_finite(&self, at: &dyn Fn() -> String, row: &Row) -> Result<(), LogError> {
        let bad = |field: String, value: f64| LogError::NotFinite {
            file: self.file.clone(),
            at: at(),
            field,
            value,
        };
        if !row.t.is_finite() {
            return Err(bad(self.time_field.clone(), row.t));
        }
        for (name, vals) in [("q", &row.q), ("qd", &row.qd), ("input", &row.input)] {
            if let Some(j) = vals.iter().position(|v| !v.is_finite()) {
                return Err(bad(format!("{name}[{}]", self.joints[j]), vals[j]));
            }
        }
        Ok(())
    }
}

impl Builder {
    /// A builder for `joints`, with or without q̇, with an input of `input` kind or none.
    /// `time_field` names the time column or field in errors.
    pub fn new(
        file: &Path,
        time_field: &str,
        joints: Vec<String>,
        qd: bool,
        input: Option<InputKind>,
        budget: Budget,
    ) -> Builder {
        Builder {
            budget,
            check: RowCheck::new(file, time_field, joints.clone()),
            table: Table {
                joints,
                time: Vec::new(),
                q: Vec::new(),
                qd: qd.then(Vec::new),
                input: input.map(|k| (k, Vec::new())),
                repeats_dropped: 0,
            },
        }
    }

    /// Reserves room for `count` more samples when the count is known beforehand (a bag's
    /// message count), so that the table grows once instead of by doubling; a count over the
    /// budget reserves nothing (the budget check of [`Builder::push`] then refuses).
    pub fn reserve(&mut self, count: usize) {
        let t = &mut self.table;
        if t.time.len().saturating_add(count) > self.budget.max_samples {
            return;
        }
        let n = t.joints.len();
        t.time.reserve_exact(count);
        t.q.reserve_exact(count * n);
        if let Some(v) = t.qd.as_mut() {
            v.reserve_exact(count * n);
        }
        if let Some((_, v)) = t.input.as_mut() {
            v.reserve_exact(count * n);
        }
    }

    /// Appends `row`, read at `at` (e.g. "row 12"). Value checks name the field as
    /// `q[joint]`, `qd[joint]`, `input[joint]`.
    pub fn push(&mut self, at: &dyn Fn() -> String, row: &Row) -> Result<(), LogError> {
        if !self.check.accept(at, row)? {
            return Ok(());
        }
        if self.table.time.len() >= self.budget.max_samples {
            return Err(LogError::Budget {
                file: self.check.file.clone(),
                at: at(),
                limit: self.budget.max_samples,
            });
        }
        self.store(row);
        Ok(())
    }

    fn store(&mut self, row: &Row) {
        let t = &mut self.table;
        t.time.push(row.t);
        t.q.extend_from_slice(&row.q);
        if let Some(v) = t.qd.as_mut() {
            v.extend_from_slice(&row.qd);
        }
        if let Some((_, v)) = t.input.as_mut() {
            v.extend_from_slice(&row.input);
        }
    }

    /// The table, or [`LogError::Empty`] if no row was pushed.
    pub fn finish(mut self) -> Result<Table, LogError> {
        if self.table.time.is_empty() {
            return Err(LogError::Empty {
                file: self.check.file,
            });
        }
        self.table.repeats_dropped = self.check.repeats;
        Ok(self.table)
    }
}
