//! Shared CSV plumbing of the text readers (UR RTDE, a CSV with a column map): the header
//! line, the delimiter, records with their line numbers, and numbers that name their field.

use std::collections::HashMap;
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};

use crate::error::{LogError, clip};

/// Longest header line read [bytes]: a hostile file without newline is not read whole.
const MAX_HEADER: u64 = 1 << 20;

/// A CSV stream after its header: column index by name, and records with their line.
pub(crate) struct CsvStream<R: Read> {
    pub file: PathBuf,
    pub columns: HashMap<String, usize>,
    pub width: usize,
    reader: csv::Reader<BufReader<R>>,
    record: csv::StringRecord,
    line: u64,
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
        let mut buf = BufReader::new(input);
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
        let reader = csv::ReaderBuilder::new()
            .delimiter(delimiter)
            .has_headers(false)
            .flexible(true)
            .comment(Some(b'#'))
            .from_reader(buf);
        Ok(CsvStream {
            file: file.to_path_buf(),
            columns,
            width,
            reader,
            record: csv::StringRecord::new(),
            line: 1,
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
        format!("line {}", self.line)
    }

    /// Reads the next record; false at the end. A short record is [`LogError::Truncated`].
    pub fn next(&mut self) -> Result<bool, LogError> {
        let more = self
            .reader
            .read_record(&mut self.record)
            .map_err(|source| LogError::Csv {
                file: self.file.clone(),
                at: format!("line {}", self.line + 1),
                source,
            })?;
        if !more {
            return Ok(false);
        }
        self.line = self
            .record
            .position()
            .map_or(self.line + 1, |p| p.line() + 1);
        let len = self.record.len();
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
        Ok(true)
    }

    /// Field `col` of the current record as a number; `name` is named in errors.
    pub fn number(&self, col: usize, name: &str) -> Result<f64, LogError> {
        let text = self.record.get(col).unwrap_or("").trim();
        let value: f64 = text.parse().map_err(|_| LogError::NotANumber {
            file: self.file.clone(),
            at: self.at(),
            field: name.to_string(),
            text: clip(text),
        })?;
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
