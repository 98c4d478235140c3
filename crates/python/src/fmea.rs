//! FMEA (ftarm-fmea): load an analysis (JSON or CSV), rank it by RPN = O·S·D, as records.

use crate::convert::to_py;
use crate::errors::OrRaise;
use ftarm_fmea::{Analysis, ReportOptions};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

/// A validated FMEA: the system, the scale of the indices and one row per failure mode.
#[pyclass(frozen, module = "ftarm")]
pub struct Fmea {
    analysis: Analysis,
}

#[pymethods]
impl Fmea {
    /// Loads an analysis file (.json or .csv); FmeaError names the row and field on bad data.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        Ok(Self {
            analysis: Analysis::from_path(&path).or_raise()?,
        })
    }

    /// Parses an analysis given as JSON text.
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Self> {
        Ok(Self {
            analysis: Analysis::from_json_str(text).or_raise()?,
        })
    }

    /// The system analysed.
    #[getter]
    fn system(&self) -> String {
        self.analysis.system.clone()
    }

    /// The critical threshold in force (the analysis's, or its scale's default).
    #[getter]
    fn threshold(&self) -> u32 {
        self.analysis.threshold()
    }

    /// The rows in file order, as dicts (id, subsystem, component, …, occurrence, severity,
    /// detection) with their rpn.
    fn rows(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let list = pyo3::types::PyList::empty(py);
        for r in &self.analysis.rows {
            let d = to_py(py, r)?;
            d.bind(py).set_item("rpn", r.rpn())?;
            list.append(d)?;
        }
        Ok(list.into_any().unbind())
    }

    /// The rows ranked by decreasing RPN (ties: severity, then occurrence, then file order),
    /// as dicts with rank, rpn, critical (RPN > threshold) and action_priority (1–10 scales).
    #[pyo3(signature = (threshold=None))]
    fn rank(&self, py: Python<'_>, threshold: Option<u32>) -> PyResult<Py<PyAny>> {
        let report = self
            .analysis
            .report(&ReportOptions { threshold })
            .or_raise()?;
        to_py(py, &report.rows)
    }

    /// The summary of the ranked analysis: system, threshold, and the critical rows' ids.
    #[pyo3(signature = (threshold=None))]
    fn summary<'py>(
        &self,
        py: Python<'py>,
        threshold: Option<u32>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let report = self
            .analysis
            .report(&ReportOptions { threshold })
            .or_raise()?;
        let d = PyDict::new(py);
        d.set_item("system", &report.system)?;
        d.set_item("threshold", report.threshold)?;
        d.set_item(
            "critical",
            report
                .critical_rows()
                .map(|r| r.row.id.clone())
                .collect::<Vec<_>>(),
        )?;
        d.set_item("rows", report.rows.len())?;
        Ok(d)
    }

    fn __len__(&self) -> usize {
        self.analysis.rows.len()
    }
}
