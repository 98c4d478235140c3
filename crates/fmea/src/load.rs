//! Reading an analysis from JSON or CSV, with errors that name the row and the field.
//!
//! # JSON
//!
//! ```json
//! {
//!   "system": "Robot manipulator 'Sirts'",
//!   "scale": "1-4",
//!   "critical_threshold": 8,
//!   "rows": [
//!     {"id": "motor-loss", "subsystem": "arm/actuators", "component": "Motor",
//!      "function": "Provides torque", "characteristics": "Direct current and permanent magnet",
//!      "failure_mode": "Loss of function", "causes": "Power supply off, short circuit, shaft break",
//!      "local_effect": "Stillness", "global_effect": "Unaccomplished task",
//!      "occurrence": 1, "severity": 2, "detection": 2, "assumed": false,
//!      "fault": {"kind": "torque_loss", "joint": 3}}
//!   ]
//! }
//! ```
//!
//! `system`, `scale` and `rows` are required, `critical_threshold` optional. In a row, `id`,
//! `subsystem`, `component`, `function`, `failure_mode`, `occurrence`, `severity` and
//! `detection` are required; `characteristics`, `causes`, `local_effect`, `global_effect`
//! default to empty, `assumed` to `false`, `fault` to none. Any other key is refused, except
//! the output-only keys a report adds ([`crate::export`]): per row `rank`, `critical`,
//! `action_priority` (ignored, recomputed) and `rpn` (checked against O·S·D), and at the top
//! `threshold_source`, `summaries` and `criticality_matrix` (ignored). So an exported report loads back as the
//! analysis it came from.
//!
//! # CSV
//!
//! Header comments carry the analysis-level fields, then one header line and one record per
//! row, with the JSON field names as columns; `fault` holds the link's JSON text:
//!
//! ```text
//! # system: Robot manipulator 'Sirts'
//! # scale: 1-4
//! # critical_threshold: 8
//! id,subsystem,component,function,failure_mode,occurrence,severity,detection
//! motor-loss,arm/actuators,Motor,Provides torque,Loss of function,1,2,2
//! ```
//!
//! Leading `#` lines of the form `# key: value` with a known key (`system`, `scale`,
//! `critical_threshold`) set that field; other leading `#` lines are comments. Cells are
//! trimmed. An empty `assumed` cell is `false`, an empty `fault` or `rpn` cell is absent.

use crate::analysis::{Analysis, ROW_FIELDS, Row, check_index, check_row, check_threshold};
use crate::error::{FmeaError, RowRef};
use crate::fault::FaultLink;
use crate::scale::Scale;
use serde_json::{Map, Value};
use std::collections::HashMap;
use std::path::Path;

/// Row keys written by reports; on input `rpn` is checked, the others ignored.
pub(crate) const DERIVED_ROW_FIELDS: [&str; 4] = ["rank", "rpn", "critical", "action_priority"];
/// Top-level keys written by reports; ignored on input.
pub(crate) const DERIVED_TOP_FIELDS: [&str; 3] =
    ["threshold_source", "summaries", "criticality_matrix"];
/// Top-level keys of an analysis.
const TOP_FIELDS: [&str; 4] = ["system", "scale", "critical_threshold", "rows"];

impl Analysis {
    /// Reads and validates a `.json` or `.csv` file (chosen by the extension).
    pub fn from_path(path: &Path) -> Result<Analysis, FmeaError> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        let read = || {
            std::fs::read_to_string(path).map_err(|error| FmeaError::Io {
                path: path.to_path_buf(),
                error,
            })
        };
        match ext.as_deref() {
            Some("json") => Analysis::from_json_str(&read()?),
            Some("csv") => Analysis::from_csv_str(&read()?),
            _ => Err(FmeaError::UnknownFormat {
                path: path.to_path_buf(),
            }),
        }
    }

    /// Parses and validates an analysis from JSON text (format in [`crate::load`]).
    pub fn from_json_str(text: &str) -> Result<Analysis, FmeaError> {
        let value: Value = serde_json::from_str(text).map_err(|e| FmeaError::Json {
            line: e.line(),
            column: e.column(),
            message: e.to_string(),
        })?;
        Analysis::from_json_value(&value)
    }

    /// Validates an analysis already parsed as a JSON value.
    pub fn from_json_value(value: &Value) -> Result<Analysis, FmeaError> {
        let top = value.as_object().ok_or_else(|| FmeaError::Json {
            line: 0,
            column: 0,
            message: format!("an analysis is a JSON object, found {}", kind_of(value)),
        })?;
        for key in top.keys() {
            if !TOP_FIELDS.contains(&key.as_str()) && !DERIVED_TOP_FIELDS.contains(&key.as_str()) {
                return Err(FmeaError::UnknownField {
                    row: None,
                    field: key.clone(),
                });
            }
        }
        let system = match top.get("system") {
            None => {
                return Err(FmeaError::MissingField {
                    row: None,
                    field: "system",
                });
            }
            Some(v) => text_value(None, "system", v)?,
        };
        if system.trim().is_empty() {
            return Err(FmeaError::EmptyField {
                row: None,
                field: "system",
            });
        }
        let scale = match top.get("scale") {
            None => {
                return Err(FmeaError::MissingField {
                    row: None,
                    field: "scale",
                });
            }
            Some(v) => parse_scale(&text_value(None, "scale", v)?)?,
        };
        let critical_threshold = match top.get("critical_threshold") {
            None | Some(Value::Null) => None,
            Some(v) => match v.as_i64() {
                Some(t) => Some(check_threshold(t, scale)?),
                None => {
                    return Err(FmeaError::InvalidField {
                        row: None,
                        field: "critical_threshold",
                        reason: format!("expected an integer RPN, found {v}"),
                    });
                }
            },
        };
        let rows = match top.get("rows") {
            None => {
                return Err(FmeaError::MissingField {
                    row: None,
                    field: "rows",
                });
            }
            Some(Value::Array(rows)) => rows,
            Some(v) => {
                return Err(FmeaError::InvalidField {
                    row: None,
                    field: "rows",
                    reason: format!("expected an array of rows, found {}", kind_of(v)),
                });
            }
        };
        let mut builder = Builder::new(scale);
        for (i, v) in rows.iter().enumerate() {
            builder.push(json_row(i + 1, v, scale)?)?;
        }
        builder.finish(system, critical_threshold)
    }

    /// Parses and validates an analysis from CSV text (format in [`crate::load`]).
    pub fn from_csv_str(text: &str) -> Result<Analysis, FmeaError> {
        // Spreadsheets often start UTF-8 files with a byte-order mark.
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let meta = csv_metadata(text)?;
        let header_lines = meta.header_lines;
        let csv_err = |e: csv::Error| FmeaError::Csv {
            line: e.position().map(|p| p.line() + header_lines),
            message: match e.kind() {
                csv::ErrorKind::UnequalLengths {
                    expected_len, len, ..
                } => format!("a record has {len} fields where the header has {expected_len}"),
                _ => e.to_string(),
            },
        };
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(true)
            .trim(csv::Trim::All)
            .from_reader(&text.as_bytes()[meta.consumed..]);
        let headers = reader.headers().map_err(csv_err)?.clone();
        let column = csv_columns(&headers, header_lines)?;
        let mut builder = Builder::new(meta.scale);
        for (i, record) in reader.records().enumerate() {
            let record = record.map_err(csv_err)?;
            builder.push(csv_row(i, &record, &column, meta.scale)?)?;
        }
        builder.finish(meta.system, meta.critical_threshold)
    }
}

/// The `#` lines heading a CSV analysis: its metadata, and how much of the text they take.
struct CsvMetadata {
    system: String,
    scale: Scale,
    critical_threshold: Option<u32>,
    /// Bytes of the `#` lines.
    consumed: usize,
    /// How many `#` lines (so that CSV errors name the file's line).
    header_lines: u64,
}

/// Reads the leading `#` lines (`# system: …`, `# scale: …`, `# critical_threshold: …`, and
/// comments).
fn csv_metadata(text: &str) -> Result<CsvMetadata, FmeaError> {
    // Leading `#` lines: metadata and comments.
    let mut system = None;
    let mut scale_text = None;
    let mut threshold_text = None;
    let mut consumed = 0usize;
    let mut header_lines = 0u64;
    for line in text.split_inclusive('\n') {
        let t = line.trim_start();
        let Some(comment) = t.strip_prefix('#') else {
            break;
        };
        consumed += line.len();
        header_lines += 1;
        if let Some((key, value)) = comment.split_once(':') {
            let value = value.trim().to_string();
            match key.trim() {
                "system" => system = Some(value),
                "scale" => scale_text = Some(value),
                "critical_threshold" => threshold_text = Some(value),
                _ => {}
            }
        }
    }
    let system = system.ok_or(FmeaError::MissingField {
        row: None,
        field: "system",
    })?;
    if system.is_empty() {
        return Err(FmeaError::EmptyField {
            row: None,
            field: "system",
        });
    }
    let scale = parse_scale(&scale_text.ok_or(FmeaError::MissingField {
        row: None,
        field: "scale",
    })?)?;
    let critical_threshold = match threshold_text.as_deref() {
        None | Some("") => None,
        Some(t) => match t.parse::<i64>() {
            Ok(v) => Some(check_threshold(v, scale)?),
            Err(_) => {
                return Err(FmeaError::InvalidField {
                    row: None,
                    field: "critical_threshold",
                    reason: format!("expected an integer RPN, found \"{t}\""),
                });
            }
        },
    };
    Ok(CsvMetadata {
        system,
        scale,
        critical_threshold,
        consumed,
        header_lines,
    })
}

/// The header's columns by name: each known, none twice, every required one present.
fn csv_columns(
    headers: &csv::StringRecord,
    header_lines: u64,
) -> Result<HashMap<&str, usize>, FmeaError> {
    let mut column: HashMap<&str, usize> = HashMap::new();
    for (i, name) in headers.iter().enumerate() {
        if !ROW_FIELDS.contains(&name) && !DERIVED_ROW_FIELDS.contains(&name) {
            return Err(FmeaError::UnknownField {
                row: None,
                field: name.to_string(),
            });
        }
        if column.insert(name, i).is_some() {
            return Err(FmeaError::Csv {
                line: Some(header_lines + 1),
                message: format!("column `{name}` appears twice"),
            });
        }
    }
    for required in REQUIRED {
        if !column.contains_key(required) {
            return Err(FmeaError::MissingField {
                row: None,
                field: required,
            });
        }
    }
    Ok(column)
}

/// Record `i` (0-based) of the CSV as a row, with the stated RPN, if any, checked.
fn csv_row(
    i: usize,
    record: &csv::StringRecord,
    column: &HashMap<&str, usize>,
    scale: Scale,
) -> Result<(RowRef, Row), FmeaError> {
    let cell = |name: &str| -> Option<&str> { column.get(name).and_then(|&c| record.get(c)) };
    let text = |name: &str| cell(name).unwrap_or("").to_string();
    let at = RowRef::new(
        i + 1,
        cell("id").filter(|s| !s.is_empty()).map(str::to_string),
    );
    let index = |field: &'static str| -> Result<u8, FmeaError> {
        let c = cell(field).unwrap_or("");
        match c.parse::<i64>() {
            Ok(v) => check_index(&at, field, v, scale),
            Err(_) => Err(FmeaError::NotAnInteger {
                row: at.clone(),
                field,
                text: if c.is_empty() {
                    "an empty cell".to_string()
                } else {
                    format!("\"{c}\"")
                },
            }),
        }
    };
    let occurrence = index("occurrence")?;
    let severity = index("severity")?;
    let detection = index("detection")?;
    let assumed = csv_assumed(cell("assumed").unwrap_or(""), &at)?;
    let fault =
        match cell("fault").unwrap_or("") {
            "" => None,
            json => Some(serde_json::from_str::<FaultLink>(json).map_err(|e| {
                FmeaError::BadFaultLink {
                    row: at.clone(),
                    reason: strip_position(&e),
                }
            })?),
        };
    let row = Row {
        id: text("id"),
        subsystem: text("subsystem"),
        component: text("component"),
        function: text("function"),
        characteristics: text("characteristics"),
        failure_mode: text("failure_mode"),
        causes: text("causes"),
        local_effect: text("local_effect"),
        global_effect: text("global_effect"),
        occurrence,
        severity,
        detection,
        assumed,
        fault,
    };
    match cell("rpn").unwrap_or("") {
        "" => {}
        c => match c.parse::<i64>() {
            Ok(stated) => check_rpn(&at, &row, stated)?,
            Err(_) => {
                return Err(FmeaError::NotAnInteger {
                    row: at,
                    field: "rpn",
                    text: format!("\"{c}\""),
                });
            }
        },
    }
    Ok((at, row))
}

/// Analyses deserialize through the same validating loader as [`Analysis::from_json_str`],
/// so an `Analysis` embedded in another file (a scenario) is checked just as strictly.
impl<'de> serde::Deserialize<'de> for Analysis {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let value = Value::deserialize(d)?;
        Analysis::from_json_value(&value).map_err(serde::de::Error::custom)
    }
}

/// Required row fields.
const REQUIRED: [&str; 8] = [
    "id",
    "subsystem",
    "component",
    "function",
    "failure_mode",
    "occurrence",
    "severity",
    "detection",
];

/// Collects checked rows and refuses duplicate ids.
struct Builder {
    scale: Scale,
    rows: Vec<Row>,
    first: HashMap<String, usize>,
}

impl Builder {
    fn new(scale: Scale) -> Self {
        Self {
            scale,
            rows: Vec::new(),
            first: HashMap::new(),
        }
    }

    fn push(&mut self, (at, row): (RowRef, Row)) -> Result<(), FmeaError> {
        check_row(&at, &row, self.scale)?;
        if let Some(&first_position) = self.first.get(&row.id) {
            return Err(FmeaError::DuplicateId {
                row: at,
                id: row.id,
                first_position,
            });
        }
        self.first.insert(row.id.clone(), at.position);
        self.rows.push(row);
        Ok(())
    }

    fn finish(
        self,
        system: String,
        critical_threshold: Option<u32>,
    ) -> Result<Analysis, FmeaError> {
        if self.rows.is_empty() {
            return Err(FmeaError::NoRows);
        }
        Ok(Analysis {
            system,
            scale: self.scale,
            critical_threshold,
            rows: self.rows,
        })
    }
}

fn parse_scale(text: &str) -> Result<Scale, FmeaError> {
    Scale::from_label(text).ok_or_else(|| FmeaError::InvalidField {
        row: None,
        field: "scale",
        reason: format!("\"{text}\" is not a known scale (\"1-4\" or \"1-10\")"),
    })
}

fn check_rpn(at: &RowRef, row: &Row, stated: i64) -> Result<(), FmeaError> {
    if stated != row.rpn() as i64 {
        return Err(FmeaError::RpnMismatch {
            row: at.clone(),
            stated,
            computed: row.rpn(),
        });
    }
    Ok(())
}

/// serde_json's message without its " at line L column C" suffix (meaningless for a value).
fn strip_position(e: &serde_json::Error) -> String {
    let s = e.to_string();
    match s.rfind(" at line ") {
        Some(i) => s[..i].to_string(),
        None => s,
    }
}

fn kind_of(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

fn text_value(row: Option<&RowRef>, field: &'static str, v: &Value) -> Result<String, FmeaError> {
    match v {
        Value::String(s) => Ok(s.clone()),
        other => Err(FmeaError::InvalidField {
            row: row.cloned(),
            field,
            reason: format!("expected text, found {} ({other})", kind_of(other)),
        }),
    }
}

/// One row of a JSON `rows` array, at 1-based `position`.
fn json_row(position: usize, v: &Value, scale: Scale) -> Result<(RowRef, Row), FmeaError> {
    let at = RowRef::new(position, None);
    let map: &Map<String, Value> = v.as_object().ok_or_else(|| FmeaError::InvalidField {
        row: Some(at.clone()),
        field: "rows",
        reason: format!("a row is a JSON object, found {}", kind_of(v)),
    })?;
    let at = RowRef::new(
        position,
        map.get("id")
            .and_then(Value::as_str)
            .filter(|s| !s.is_empty())
            .map(str::to_string),
    );
    check_json_keys(map, &at)?;
    let required_text = |field: &'static str| -> Result<String, FmeaError> {
        match map.get(field) {
            None => Err(FmeaError::MissingField {
                row: Some(at.clone()),
                field,
            }),
            Some(v) => text_value(Some(&at), field, v),
        }
    };
    let optional_text = |field: &'static str| -> Result<String, FmeaError> {
        match map.get(field) {
            None | Some(Value::Null) => Ok(String::new()),
            Some(v) => text_value(Some(&at), field, v),
        }
    };
    let index = |field: &'static str| -> Result<u8, FmeaError> {
        match map.get(field) {
            None => Err(FmeaError::MissingField {
                row: Some(at.clone()),
                field,
            }),
            Some(v) => match v.as_i64() {
                Some(i) => check_index(&at, field, i, scale),
                None => Err(FmeaError::NotAnInteger {
                    row: at.clone(),
                    field,
                    text: v.to_string(),
                }),
            },
        }
    };
    let id = required_text("id")?;
    let subsystem = required_text("subsystem")?;
    let component = required_text("component")?;
    let function = required_text("function")?;
    let characteristics = optional_text("characteristics")?;
    let failure_mode = required_text("failure_mode")?;
    let causes = optional_text("causes")?;
    let local_effect = optional_text("local_effect")?;
    let global_effect = optional_text("global_effect")?;
    let occurrence = index("occurrence")?;
    let severity = index("severity")?;
    let detection = index("detection")?;
    let (assumed, fault) = json_flags(map, &at)?;
    let row = Row {
        id,
        subsystem,
        component,
        function,
        characteristics,
        failure_mode,
        causes,
        local_effect,
        global_effect,
        occurrence,
        severity,
        detection,
        assumed,
        fault,
    };
    json_stated_rpn(map, &at, &row)?;
    Ok((at, row))
}

/// Every key of a JSON row is a row field (or a derived one, which is checked, not read).
fn check_json_keys(map: &Map<String, Value>, at: &RowRef) -> Result<(), FmeaError> {
    for key in map.keys() {
        if !ROW_FIELDS.contains(&key.as_str()) && !DERIVED_ROW_FIELDS.contains(&key.as_str()) {
            return Err(FmeaError::UnknownField {
                row: Some(at.clone()),
                field: key.clone(),
            });
        }
    }
    Ok(())
}

/// A CSV row's `assumed` cell: empty or `false`, or `true` (any case).
fn csv_assumed(text: &str, at: &RowRef) -> Result<bool, FmeaError> {
    match text.to_ascii_lowercase().as_str() {
        "" | "false" => Ok(false),
        "true" => Ok(true),
        other => Err(FmeaError::InvalidField {
            row: Some(at.clone()),
            field: "assumed",
            reason: format!("expected true or false, found \"{other}\""),
        }),
    }
}

/// A JSON row's `assumed` flag (false if absent) and its `fault` link, if any.
fn json_flags(
    map: &Map<String, Value>,
    at: &RowRef,
) -> Result<(bool, Option<FaultLink>), FmeaError> {
    let assumed = match map.get("assumed") {
        None | Some(Value::Null) => false,
        Some(Value::Bool(b)) => *b,
        Some(other) => {
            return Err(FmeaError::InvalidField {
                row: Some(at.clone()),
                field: "assumed",
                reason: format!("expected true or false, found {other}"),
            });
        }
    };
    let fault = match map.get("fault") {
        None | Some(Value::Null) => None,
        Some(v) => Some(serde_json::from_value::<FaultLink>(v.clone()).map_err(|e| {
            FmeaError::BadFaultLink {
                row: at.clone(),
                reason: strip_position(&e),
            }
        })?),
    };
    Ok((assumed, fault))
}

/// A JSON row's stated `rpn`, if any, checked against O·S·D.
fn json_stated_rpn(map: &Map<String, Value>, at: &RowRef, row: &Row) -> Result<(), FmeaError> {
    match map.get("rpn") {
        None | Some(Value::Null) => {}
        Some(v) => match v.as_i64() {
            Some(stated) => check_rpn(at, row, stated)?,
            None => {
                return Err(FmeaError::NotAnInteger {
                    row: at.clone(),
                    field: "rpn",
                    text: v.to_string(),
                });
            }
        },
    }
    Ok(())
}
