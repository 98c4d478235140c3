//! Samples one at a time: what a replay reads without holding the log.
//!
//! A [`Table`] holds every sample (about 0.55 GB for a 1-hour 1 kHz log of six joints with q,
//! q̇ and an input). A replay through a monitor needs only the current sample, so a reader
//! that can stream ([`crate::columns::CsvSamples`]) implements [`Samples`], and so does a
//! table already in memory ([`TableSamples`]). Every streamed sample passes the checks of a
//! table's rows: finite values, time strictly increasing, an exact repeat dropped and counted.

use std::path::Path;

use crate::error::LogError;
use crate::table::{InputKind, Row, Table};

/// A source of checked samples, one at a time, in a fixed joint order.
pub trait Samples {
    /// The log, named in errors.
    fn file(&self) -> &Path;
    /// Joint names, in the order of each sample's values.
    fn joints(&self) -> &[String];
    /// Whether the samples carry q̇.
    fn has_qd(&self) -> bool;
    /// The input's kind (and so its unit), if logged.
    fn input_kind(&self) -> Option<InputKind>;
    /// The next sample, or `None` at the end of the log. `q`, and `qd` and `input` where
    /// logged, have one value per joint; otherwise they are empty.
    fn next_sample(&mut self) -> Result<Option<&Row>, LogError>;
    /// Where the last sample came from ("line 12", "row 3"), for errors.
    fn at(&self) -> String;
    /// Exact repeats dropped so far.
    fn repeats_dropped(&self) -> usize;
}

/// A [`Table`] as [`Samples`] (each row copied into one reused [`Row`]).
#[derive(Debug)]
pub struct TableSamples<'a> {
    table: &'a Table,
    file: &'a Path,
    next: usize,
    row: Row,
}

impl<'a> TableSamples<'a> {
    /// The rows of `table`, read from `file` (named in errors).
    pub fn new(file: &'a Path, table: &'a Table) -> TableSamples<'a> {
        let row = Row::sized(
            table.n(),
            table.qd(0).is_some(),
            table.input_kind().is_some(),
        );
        TableSamples {
            table,
            file,
            next: 0,
            row,
        }
    }
}

impl Samples for TableSamples<'_> {
    fn file(&self) -> &Path {
        self.file
    }
    fn joints(&self) -> &[String] {
        self.table.joints()
    }
    fn has_qd(&self) -> bool {
        !self.row.qd.is_empty()
    }
    fn input_kind(&self) -> Option<InputKind> {
        self.table.input_kind()
    }
    fn next_sample(&mut self) -> Result<Option<&Row>, LogError> {
        let k = self.next;
        if k >= self.table.len() {
            return Ok(None);
        }
        self.row.t = self.table.time()[k];
        self.row.q.copy_from_slice(self.table.q(k));
        if let Some(v) = self.table.qd(k) {
            self.row.qd.copy_from_slice(v);
        }
        if let Some(v) = self.table.input(k) {
            self.row.input.copy_from_slice(v);
        }
        self.next += 1;
        Ok(Some(&self.row))
    }
    fn at(&self) -> String {
        format!("row {}", self.next.saturating_sub(1))
    }
    fn repeats_dropped(&self) -> usize {
        self.table.repeats_dropped()
    }
}

/// Any stream with its joints renamed by a [`crate::NameMap`] (log name → model name) and put
/// in a model's order, matched by name, as [`Table::select`] does for a table.
#[derive(Debug)]
pub struct Selected<S> {
    inner: S,
    joints: Vec<String>,
    /// Per output joint, its index in the inner stream's samples.
    order: Vec<usize>,
    out: Row,
}

impl<S: Samples> Selected<S> {
    /// `inner` with its joints renamed by `names` and ordered as `order`; a name of `order`
    /// the renamed stream lacks is [`LogError::MissingJoint`] (at its "header").
    pub fn new(inner: S, names: &crate::NameMap, order: &[&str]) -> Result<Self, LogError> {
        let renamed: Vec<&str> = inner.joints().iter().map(|j| names.apply(j)).collect();
        let mut cols = Vec::with_capacity(order.len());
        for want in order {
            let c =
                renamed
                    .iter()
                    .position(|j| j == want)
                    .ok_or_else(|| LogError::MissingJoint {
                        file: inner.file().to_path_buf(),
                        at: "header".into(),
                        joint: (*want).to_string(),
                        found: renamed.join(", "),
                    })?;
            cols.push(c);
        }
        let out = Row::sized(order.len(), inner.has_qd(), inner.input_kind().is_some());
        Ok(Selected {
            joints: order.iter().map(|s| (*s).to_string()).collect(),
            order: cols,
            out,
            inner,
        })
    }
}

impl<S: Samples> Samples for Selected<S> {
    fn file(&self) -> &Path {
        self.inner.file()
    }
    fn joints(&self) -> &[String] {
        &self.joints
    }
    fn has_qd(&self) -> bool {
        self.inner.has_qd()
    }
    fn input_kind(&self) -> Option<InputKind> {
        self.inner.input_kind()
    }
    fn next_sample(&mut self) -> Result<Option<&Row>, LogError> {
        let Some(raw) = self.inner.next_sample()? else {
            return Ok(None);
        };
        let out = &mut self.out;
        out.t = raw.t;
        for (i, &c) in self.order.iter().enumerate() {
            out.q[i] = raw.q[c];
            if !raw.qd.is_empty() {
                out.qd[i] = raw.qd[c];
            }
            if !raw.input.is_empty() {
                out.input[i] = raw.input[c];
            }
        }
        Ok(Some(&self.out))
    }
    fn at(&self) -> String {
        self.inner.at()
    }
    fn repeats_dropped(&self) -> usize {
        self.inner.repeats_dropped()
    }
}

impl<S: Samples + ?Sized> Samples for Box<S> {
    fn file(&self) -> &Path {
        (**self).file()
    }
    fn joints(&self) -> &[String] {
        (**self).joints()
    }
    fn has_qd(&self) -> bool {
        (**self).has_qd()
    }
    fn input_kind(&self) -> Option<InputKind> {
        (**self).input_kind()
    }
    fn next_sample(&mut self) -> Result<Option<&Row>, LogError> {
        (**self).next_sample()
    }
    fn at(&self) -> String {
        (**self).at()
    }
    fn repeats_dropped(&self) -> usize {
        (**self).repeats_dropped()
    }
}
