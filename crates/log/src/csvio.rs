//! Shared CSV plumbing of the text readers (UR RTDE, a CSV with a column map): the header
//! line, the delimiter, records with their line numbers, and numbers that name their field.
//!
//! **Why the records are split here, not by the `csv` crate.** A numeric log's lines hold no
//! quotes, and the replay of a 1-hour 1 kHz log splits 3.6 M of them: csv-core's general
//! state machine costs about 15 instructions a byte under callgrind (docs/fdi.md, "Replay
//! speed"), a split on the delimiter about 4. So a line without a `"` is split on the
//! delimiter as bytes (no UTF-8 check: a number is checked where it is parsed, and a column
//! the reader does not use is never looked at); a line with a quote goes to the `csv` crate,
//! which then also reports a broken quote. The rules are the `csv` crate's as this reader used
//! them before: lines end at `\n` (a `\r` before it is dropped), an empty line and a line
//! starting with `#` are skipped, a row with fewer fields than the header is
//! [`LogError::Truncated`], one with more is [`LogError::Shape`].

use std::collections::HashMap;
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};

use crate::error::{LogError, clip};

/// Longest header line read [bytes]: a hostile file without newline is not read whole.
const MAX_HEADER: u64 = 1 << 20;
/// Longest data line read [bytes], for the same reason.
const MAX_LINE: u64 = 1 << 20;

/// A CSV stream after its header: column index by name, and records with their line.
pub(crate) struct CsvStream<R: Read> {
    pub file: PathBuf,
    pub columns: HashMap<String, usize>,
    pub width: usize,
    delimiter: u8,
    reader: BufReader<R>,
    /// The current line (without its end), or the `csv` crate's fields of a quoted line.
    line: Vec<u8>,
    quoted: Option<csv::ByteRecord>,
    /// Field k of the current record is `line[fields[k].0..fields[k].1]` (or the quoted
    /// record's field k).
    fields: Vec<(usize, usize)>,
    line_no: u64,
}

/// `,` if the header has one, else `;` likewise, else a space (UR's record.py).
fn delimiter_of(header: &str) -> u8 {
    if header.contains(',') {
        b','
    } else if header.contains(';') {
        b';'
    } else if header.contains('\t') {
        b'\t'
    } else {
        b' '
    }
}

impl<R: Read> CsvStream<R> {
    /// Reads the header line of `input`; the delimiter is taken from it unless given.
    pub fn open(file: &Path, input: R, delimiter: Option<u8>) -> Result<Self, LogError> {
        let mut buf = BufReader::with_capacity(1 << 16, input);
        let mut header = String::new();
        let io = |source| LogError::Io {
            file: file.to_path_buf(),
            source,
        };
        (&mut buf)
            .take(MAX_HEADER)
            .read_line(&mut header)
            .map_err(io)?;
        if header.trim().is_empty() {
            return Err(LogError::Empty {
                file: file.to_path_buf(),
            });
        }
        let delimiter = delimiter.unwrap_or_else(|| delimiter_of(&header));
        let columns = header_columns(file, header.trim_end_matches(['\r', '\n']), delimiter)?;
        let width = header
            .trim_end_matches(['\r', '\n'])
            .split(delimiter as char)
            .count();
        Ok(CsvStream {
            file: file.to_path_buf(),
            columns,
            width,
            delimiter,
            reader: buf,
            line: Vec::with_capacity(256),
            quoted: None,
            fields: Vec::with_capacity(width + 1),
            line_no: 1,
        })
    }

    /// The column's index, or [`LogError::MissingColumn`].
    pub fn need(&self, name: &str) -> Result<usize, LogError> {
        self.columns
            .get(name)
            .copied()
            .ok_or_else(|| LogError::MissingColumn {
                file: self.file.clone(),
                column: name.to_string(),
            })
    }

    /// Where the current record is, as "line N".
    pub fn at(&self) -> String {
        format!("line {}", self.line_no)
    }

    /// Reads the next record; false at the end. A short record is [`LogError::Truncated`].
    pub fn next(&mut self) -> Result<bool, LogError> {
        if !self.next_line()? {
            return Ok(false);
        }
        self.split_record()?;
        Ok(true)
    }

    /// Reads the next record as [`CsvStream::next`] does, and parses it whole into `out` by
    /// `plan` when it can: a line without a quote, of the header's width, whose fields the
    /// plan reads are all plain decimals (crate::fastnum's fast path, the same bits as
    /// [`CsvStream::number`]) gives [`Record::Parsed`] in one pass over the line, without
    /// splitting it first. Any other record is split as [`CsvStream::next`] splits it
    /// ([`Record::Split`]: read its fields with [`CsvStream::number`], which then names the
    /// field in its error), so every error is the one the split gives.
    pub fn next_parsed(&mut self, plan: &RowPlan, out: &mut [f64]) -> Result<Record, LogError> {
        if !self.next_line()? {
            return Ok(Record::End);
        }
        if parse_row(&self.line, self.delimiter, &plan.slots, out) {
            self.fields.clear();
            return Ok(Record::Parsed);
        }
        self.split_record()?;
        Ok(Record::Split)
    }

    /// The next line that is not empty or a `#` comment into `line`; false at the end.
    fn next_line(&mut self) -> Result<bool, LogError> {
        loop {
            if !self.read_line()? {
                return Ok(false);
            }
            if !(self.line.is_empty() || self.line[0] == b'#') {
                return Ok(true);
            }
        }
    }

    /// The current line into `fields`, checked against the header's width.
    fn split_record(&mut self) -> Result<(), LogError> {
        if split(&self.line, self.delimiter, &mut self.fields) {
            self.split_quoted()?;
        }
        self.check_width()
    }

    /// The next line into `line`, without its `\n` and a `\r` before it; false at the end.
    fn read_line(&mut self) -> Result<bool, LogError> {
        self.line.clear();
        self.quoted = None;
        let n = (&mut self.reader)
            .take(MAX_LINE)
            .read_until(b'\n', &mut self.line)
            .map_err(|source| LogError::Io {
                file: self.file.clone(),
                source,
            })?;
        if n == 0 {
            return Ok(false);
        }
        self.line_no += 1;
        if self.line.last() == Some(&b'\n') {
            self.line.pop();
        } else if n as u64 == MAX_LINE {
            return Err(LogError::Shape {
                file: self.file.clone(),
                detail: format!("{}: longer than {MAX_LINE} bytes", self.at()),
            });
        }
        if self.line.last() == Some(&b'\r') {
            self.line.pop();
        }
        Ok(true)
    }

    /// A line with a quote, split by the `csv` crate.
    fn split_quoted(&mut self) -> Result<(), LogError> {
        let mut r = csv::ReaderBuilder::new()
            .delimiter(self.delimiter)
            .has_headers(false)
            .flexible(true)
            .from_reader(self.line.as_slice());
        let mut rec = csv::ByteRecord::new();
        r.read_byte_record(&mut rec)
            .map_err(|source| LogError::Csv {
                file: self.file.clone(),
                at: self.at(),
                source,
            })?;
        self.fields.clear();
        self.fields.extend(
            (0..rec.len())
                .filter_map(|k| rec.range(k))
                .map(|r| (r.start, r.end)),
        );
        self.quoted = Some(rec);
        Ok(())
    }

    /// The record has the header's width: fewer fields is [`LogError::Truncated`] naming the
    /// first one missing, more is [`LogError::Shape`].
    fn check_width(&self) -> Result<(), LogError> {
        let len = self.fields.len();
        if len < self.width {
            // The first field the row lacks, so that the line names it.
            let missing = self.columns.iter().find(|(_, c)| **c == len).map_or_else(
                || format!("field {}", len + 1),
                |(n, _)| format!("field `{n}`"),
            );
            return Err(LogError::Truncated {
                file: self.file.clone(),
                at: self.at(),
                detail: format!(
                    "{missing} missing: {len} fields where the header has {}",
                    self.width
                ),
            });
        }
        if len > self.width {
            return Err(LogError::Shape {
                file: self.file.clone(),
                detail: format!(
                    "{}: {len} fields where the header has {}",
                    self.at(),
                    self.width
                ),
            });
        }
        Ok(())
    }

    /// Field `col` of the current record, as bytes.
    fn field(&self, col: usize) -> &[u8] {
        let Some(&(a, b)) = self.fields.get(col) else {
            return b"";
        };
        match &self.quoted {
            Some(rec) => &rec.as_slice()[a..b],
            None => &self.line[a..b],
        }
    }

    /// Field `col` of the current record as a number; `name` is named in errors.
    #[inline]
    pub fn number(&self, col: usize, name: &str) -> Result<f64, LogError> {
        let text = self.field(col);
        let Some(value) = crate::fastnum::parse(text) else {
            return Err(self.not_a_number(text, name));
        };
        if !value.is_finite() {
            return Err(LogError::NotFinite {
                file: self.file.clone(),
                at: self.at(),
                field: name.to_string(),
                value,
            });
        }
        Ok(value)
    }

    #[cold]
    fn not_a_number(&self, text: &[u8], name: &str) -> LogError {
        LogError::NotANumber {
            file: self.file.clone(),
            at: self.at(),
            field: name.to_string(),
            text: clip(String::from_utf8_lossy(text).trim()),
        }
    }
}

/// What [`CsvStream::next_parsed`] read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Record {
    /// The end of the input.
    End,
    /// A record parsed whole: the plan's numbers are in `out`.
    Parsed,
    /// A record split into fields (and checked against the header's width), to be read with
    /// [`CsvStream::number`].
    Split,
}

/// Where the fields of a record go in a whole-row parse ([`CsvStream::next_parsed`]): per
/// header column, the index in `out` of its number, or [`RowPlan::SKIP`].
#[derive(Debug, Clone)]
pub(crate) struct RowPlan {
    slots: Vec<u32>,
}

impl RowPlan {
    /// A column the plan does not read.
    const SKIP: u32 = u32::MAX;

    /// The plan that puts column `cols[i]` into `out[i]`, for a header of `width` columns;
    /// `None` if a column is read twice or is not in the header (such a map is read by
    /// splitting, as before).
    pub(crate) fn new(width: usize, cols: &[usize]) -> Option<RowPlan> {
        let mut slots = vec![Self::SKIP; width];
        for (i, &c) in cols.iter().enumerate() {
            let slot = slots.get_mut(c)?;
            if *slot != Self::SKIP {
                return None;
            }
            *slot = u32::try_from(i).ok().filter(|&i| i != Self::SKIP)?;
        }
        (width > 0).then_some(RowPlan { slots })
    }
}

/// Parses `line` whole by `slots` (one per header column) into `out`: true if every field
/// the plan reads is a plain decimal ([`crate::fastnum::plain_prefix`]) ending at a
/// delimiter or at the line's end, no other field holds a `"`, and the line has exactly
/// `slots.len()` fields. False otherwise (`out` may then hold some of the numbers: the caller
/// splits the line instead and reads it again). One pass over the line: the digits are read
/// where they are found, not after a split.
fn parse_row(line: &[u8], delimiter: u8, slots: &[u32], out: &mut [f64]) -> bool {
    if matches!(delimiter, b'0'..=b'9' | b'+' | b'-' | b'.') || slots.is_empty() {
        // A delimiter a decimal may hold: only the split can tell the fields apart.
        return false;
    }
    let mut pos = 0;
    let last = slots.len() - 1;
    for (k, &slot) in slots.iter().enumerate() {
        let rest = &line[pos..];
        let len = if slot == RowPlan::SKIP {
            match rest.iter().position(|&c| c == delimiter || c == b'"') {
                Some(i) if rest[i] == b'"' => return false,
                Some(i) => i,
                None => rest.len(),
            }
        } else {
            let Some((v, len)) = crate::fastnum::plain_prefix(rest) else {
                return false;
            };
            let Some(o) = out.get_mut(slot as usize) else {
                return false;
            };
            *o = v;
            len
        };
        let end = pos + len;
        if k == last {
            return end == line.len();
        }
        if line.get(end) != Some(&delimiter) {
            return false;
        }
        pos = end + 1;
    }
    false
}

/// The bytes of `w` equal to zero, as their high bits (exact per byte: no borrow between
/// bytes, unlike the shorter `(x − 0x01…) & !x & 0x80…`).
#[inline]
fn zero_bytes(x: u64) -> u64 {
    const LOW7: u64 = 0x7f7f_7f7f_7f7f_7f7f;
    !(((x & LOW7).wrapping_add(LOW7)) | x | LOW7)
}

/// Splits `line` on `delimiter` into `fields` (byte ranges); true if it holds a `"` (then the
/// `csv` crate splits it instead). Eight bytes at a time: the delimiters' and quotes' positions
/// of a word by [`zero_bytes`], then one step per delimiter found, instead of a branch per byte.
fn split(line: &[u8], delimiter: u8, fields: &mut Vec<(usize, usize)>) -> bool {
    const ONES: u64 = 0x0101_0101_0101_0101;
    let (pd, pq) = (ONES * u64::from(delimiter), ONES * u64::from(b'"'));
    fields.clear();
    let mut start = 0;
    let mut quotes = 0;
    let mut chunks = line.chunks_exact(8);
    let mut base = 0;
    for c in &mut chunks {
        let w = u64::from_le_bytes(c.try_into().expect("8 bytes"));
        quotes |= zero_bytes(w ^ pq);
        let mut m = zero_bytes(w ^ pd);
        while m != 0 {
            let i = base + (m.trailing_zeros() / 8) as usize;
            fields.push((start, i));
            start = i + 1;
            m &= m - 1;
        }
        base += 8;
    }
    for (k, &c) in chunks.remainder().iter().enumerate() {
        if c == delimiter {
            fields.push((start, base + k));
            start = base + k + 1;
        } else if c == b'"' {
            quotes = 1;
        }
    }
    fields.push((start, line.len()));
    quotes != 0
}

/// Column name → index; an empty name (a trailing delimiter) is skipped, a repeated one is
/// [`LogError::UnknownColumn`] ("repeated").
fn header_columns(
    file: &Path,
    header: &str,
    delimiter: u8,
) -> Result<HashMap<String, usize>, LogError> {
    let mut columns = HashMap::new();
    for (i, name) in header.split(delimiter as char).enumerate() {
        let name = name.trim().trim_matches('"');
        if name.is_empty() {
            continue;
        }
        if columns.insert(name.to_string(), i).is_some() {
            return Err(LogError::UnknownColumn {
                file: file.to_path_buf(),
                column: name.to_string(),
                detail: "repeated",
            });
        }
    }
    Ok(columns)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The whole-row parse takes a line exactly when the split finds no quote, the header's
    /// width, and a plain decimal in every planned field, and then gives those fields' bits.
    #[test]
    fn whole_row_parse_agrees_with_split_then_number() {
        let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut next = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        let junk = b"-+.0123456789e \",;";
        let (mut fields, mut out) = (Vec::new(), vec![0.0; 8]);
        for _ in 0..50_000 {
            let d = [b',', b';', b' ', b'\t'][(next() % 4) as usize];
            let width = (next() % 6) as usize + 1;
            let mut text = Vec::new();
            for k in 0..(width + (next() % 3) as usize).saturating_sub(1) {
                if k > 0 {
                    text.push(d);
                }
                if next() % 4 == 0 {
                    text.extend(
                        (0..next() % 6).map(|_| junk[(next() % junk.len() as u64) as usize]),
                    );
                } else {
                    let digits = (next() % 17) as usize + 1;
                    let mut f = format!("{:0digits$}", next() % 10u64.pow(digits.min(19) as u32));
                    let point = (next() as usize) % (digits + 1);
                    if point < digits {
                        f.insert(point, '.');
                    }
                    if next() % 2 == 0 {
                        f.insert(0, '-');
                    }
                    text.extend(f.bytes());
                }
            }
            let cols: Vec<usize> = (0..width).filter(|_| next() % 3 != 0).collect();
            let plan = RowPlan::new(width, &cols).expect("distinct columns");
            let parsed = parse_row(&text, d, &plan.slots, &mut out);
            let quoted = split(&text, d, &mut fields);
            let values: Option<Vec<f64>> = cols
                .iter()
                .map(|&c| {
                    fields
                        .get(c)
                        .and_then(|&(a, b)| crate::fastnum::plain(&text[a..b]))
                })
                .collect();
            let want = !quoted && fields.len() == width && values.is_some();
            let line = String::from_utf8_lossy(&text);
            assert_eq!(parsed, want, "{line:?} plan {cols:?}");
            if let (true, Some(v)) = (parsed, values) {
                for (i, v) in v.iter().enumerate() {
                    assert_eq!(out[i].to_bits(), v.to_bits(), "{line:?}");
                }
            }
        }
    }

    /// The word-at-a-time split gives the byte-at-a-time one's fields and quote flag.
    #[test]
    fn split_agrees_with_a_plain_split() {
        let mut x: u64 = 0x2545_f491_4f6c_dd1d;
        let alphabet = b",; \t\"-.0123456789e";
        let mut fields = Vec::new();
        for len in 0..200 {
            for _ in 0..20 {
                let line: Vec<u8> = (0..len)
                    .map(|_| {
                        x ^= x << 13;
                        x ^= x >> 7;
                        x ^= x << 17;
                        alphabet[(x % alphabet.len() as u64) as usize]
                    })
                    .collect();
                for d in [b',', b';', b' ', b'\t'] {
                    let quoted = split(&line, d, &mut fields);
                    let mut want = Vec::new();
                    let mut start = 0;
                    for (i, &c) in line.iter().enumerate() {
                        if c == d {
                            want.push((start, i));
                            start = i + 1;
                        }
                    }
                    want.push((start, line.len()));
                    assert_eq!(quoted, line.contains(&b'"'), "{line:?}");
                    assert_eq!(fields, want, "{line:?}");
                }
            }
        }
    }
}
