//! The analysis as data: system → subsystem → component → failure mode, with O, S, D
//! (§2 and Table 1 of the paper).

use crate::error::{FmeaError, RowRef};
use crate::fault::FaultLink;
use crate::scale::Scale;
use serde::Serialize;
use std::collections::HashMap;

/// One line of the analysis: a failure mode of a component, its causes and effects, and its
/// occurrence (O), severity (S) and detection (D) indices (Table 1's columns).
///
/// Rows are usually read from a file ([`Analysis::from_json_str`],
/// [`Analysis::from_csv_str`]); one built in code is checked by [`Analysis::validate`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Row {
    /// Identifier, unique within the analysis (`"motor-loss"`).
    pub id: String,
    /// Subsystem path, segments separated by `/` (`"controller"`, `"arm/actuators"`).
    pub subsystem: String,
    /// The component (`"Motor"`).
    pub component: String,
    /// What the component does (`"Provides torque"`).
    pub function: String,
    /// Its characteristics (`"Direct current and permanent magnet"`); may be empty.
    pub characteristics: String,
    /// How it fails (`"Loss of function"`).
    pub failure_mode: String,
    /// Why (`"Power supply off, short circuit, shaft break"`); may be empty.
    pub causes: String,
    /// Effect on the subsystem (Table 1: "Local effects (arm)"); may be empty.
    pub local_effect: String,
    /// Effect on the system (Table 1: "Global effects (robot)"); may be empty.
    pub global_effect: String,
    /// Occurrence index O (frequency), on the analysis's scale.
    pub occurrence: u8,
    /// Severity index S, on the analysis's scale.
    pub severity: u8,
    /// Detection index D (low = easily detected), on the analysis's scale.
    pub detection: u8,
    /// `true` when the row is not in the paper (its text and indices are the project's).
    pub assumed: bool,
    /// The dynamics fault model that represents this failure mode, when a simulation can.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fault: Option<FaultLink>,
}

impl Row {
    /// Risk Priority Number, RPN = O·S·D (§2: "the product of these three indices").
    pub fn rpn(&self) -> u32 {
        self.occurrence as u32 * self.severity as u32 * self.detection as u32
    }

    /// The subsystem path's segments (`["arm", "actuators"]`).
    pub fn subsystem_segments(&self) -> impl Iterator<Item = &str> {
        self.subsystem.split('/')
    }
}

/// A whole FMEA: the system, the scale its indices use, an optional critical threshold and
/// the rows, in file order.
///
/// The fields are public for building an analysis in code; call [`Analysis::validate`] on
/// it before use (the loaders do).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Analysis {
    /// The system analysed (`"Robot manipulator 'Sirts'"`).
    pub system: String,
    /// The scale of every O, S and D index.
    pub scale: Scale,
    /// RPN above which a row is critical; `None` uses [`Scale::default_threshold`].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub critical_threshold: Option<u32>,
    /// The rows, in file order (the last tie-break of the ranking).
    pub rows: Vec<Row>,
}

/// Names of the row fields, in file order.
pub(crate) const ROW_FIELDS: [&str; 14] = [
    "id",
    "subsystem",
    "component",
    "function",
    "characteristics",
    "failure_mode",
    "causes",
    "local_effect",
    "global_effect",
    "occurrence",
    "severity",
    "detection",
    "assumed",
    "fault",
];

/// Checks one index against the scale; `value` is what the file says.
pub(crate) fn check_index(
    row: &RowRef,
    field: &'static str,
    value: i64,
    scale: Scale,
) -> Result<u8, FmeaError> {
    if scale.contains(value) {
        Ok(value as u8)
    } else {
        Err(FmeaError::IndexOutOfScale {
            row: row.clone(),
            field,
            value,
            min: scale.min(),
            max: scale.max(),
        })
    }
}

/// Checks one row on its own: required texts non-empty, subsystem segments non-empty,
/// indices on the scale, fault link valid.
pub(crate) fn check_row(at: &RowRef, row: &Row, scale: Scale) -> Result<(), FmeaError> {
    for (field, text) in [
        ("id", &row.id),
        ("subsystem", &row.subsystem),
        ("component", &row.component),
        ("function", &row.function),
        ("failure_mode", &row.failure_mode),
    ] {
        if text.trim().is_empty() {
            return Err(FmeaError::EmptyField {
                row: Some(at.clone()),
                field,
            });
        }
    }
    if row.subsystem.split('/').any(|s| s.trim().is_empty()) {
        return Err(FmeaError::InvalidField {
            row: Some(at.clone()),
            field: "subsystem",
            reason: format!(
                "\"{}\" has an empty segment (write e.g. \"arm/actuators\")",
                row.subsystem
            ),
        });
    }
    for (field, value) in [
        ("occurrence", row.occurrence),
        ("severity", row.severity),
        ("detection", row.detection),
    ] {
        check_index(at, field, value as i64, scale)?;
    }
    if let Some(link) = &row.fault {
        link.check().map_err(|reason| FmeaError::BadFaultLink {
            row: at.clone(),
            reason,
        })?;
    }
    Ok(())
}

/// Checks a threshold against the scale's RPN range 0…max³.
pub(crate) fn check_threshold(threshold: i64, scale: Scale) -> Result<u32, FmeaError> {
    if (0..=scale.max_rpn() as i64).contains(&threshold) {
        Ok(threshold as u32)
    } else {
        Err(FmeaError::ThresholdOutOfRange {
            threshold,
            max_rpn: scale.max_rpn(),
            scale: scale.label(),
        })
    }
}

impl Analysis {
    /// The threshold in force: the analysis's own, or the scale's documented default
    /// ([`Scale::default_threshold`]).
    pub fn threshold(&self) -> u32 {
        self.critical_threshold
            .unwrap_or_else(|| self.scale.default_threshold())
    }

    /// Checks everything a loader checks, for an analysis built in code: a non-empty system
    /// name, at least one row, ids unique and non-empty, the required texts (id, subsystem,
    /// component, function, failure mode) non-empty, subsystem paths without empty segments,
    /// every index on the scale, every fault link valid, the threshold within 0…max³.
    ///
    /// The first problem found, in file order, is returned.
    pub fn validate(&self) -> Result<(), FmeaError> {
        if self.system.trim().is_empty() {
            return Err(FmeaError::EmptyField {
                row: None,
                field: "system",
            });
        }
        if let Some(t) = self.critical_threshold {
            check_threshold(t as i64, self.scale)?;
        }
        if self.rows.is_empty() {
            return Err(FmeaError::NoRows);
        }
        let mut seen: HashMap<&str, usize> = HashMap::new();
        for (i, row) in self.rows.iter().enumerate() {
            let at = RowRef::new(i + 1, Some(row.id.clone()).filter(|s| !s.is_empty()));
            check_row(&at, row, self.scale)?;
            if let Some(&first) = seen.get(row.id.as_str()) {
                return Err(FmeaError::DuplicateId {
                    row: at,
                    id: row.id.clone(),
                    first_position: first,
                });
            }
            seen.insert(&row.id, i + 1);
        }
        Ok(())
    }

    /// The rows that name a fault model, in file order, with their 0-based position.
    pub fn linked_rows(&self) -> impl Iterator<Item = (usize, &Row, &FaultLink)> {
        self.rows
            .iter()
            .enumerate()
            .filter_map(|(i, r)| r.fault.as_ref().map(|f| (i, r, f)))
    }

    /// Checks that every fault link names a joint of a robot with `joints` joints. The
    /// analysis alone cannot know the robot; the simulation calls this with its model.
    pub fn check_fault_joints(&self, joints: usize) -> Result<(), FmeaError> {
        for (i, row, link) in self.linked_rows() {
            if link.joint() >= joints {
                return Err(FmeaError::FaultJointOutOfRange {
                    row: RowRef::new(i + 1, Some(row.id.clone())),
                    joint: link.joint() + 1,
                    joints,
                });
            }
        }
        Ok(())
    }

    /// The row with identifier `id`.
    pub fn row(&self, id: &str) -> Option<&Row> {
        self.rows.iter().find(|r| r.id == id)
    }
}
