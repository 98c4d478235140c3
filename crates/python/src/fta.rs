//! Fault tree analysis (ftarm-fta) on binary decision diagrams: a tree loaded from Open-PSA
//! MEF XML or ftarm's JSON form, its exact top-event probability, minimal cut sets (or prime
//! implicants), importance factors, Q(t), MTTF and a seeded Monte Carlo, as `ftarm fta` gives
//! them.

use crate::convert::to_py;
use crate::errors::{FtaError as PyFtaError, OrRaise};
use ftarm_fta::{Analysis, Budget, FtaError, Literal, Options, Products};
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::{Path, PathBuf};

/// The CLI's one line: errors about a file already name it, the others get the (first)
/// file's name in front.
fn with_name(name: &str, e: FtaError) -> PyErr {
    match e {
        FtaError::Io { .. }
        | FtaError::Xml { .. }
        | FtaError::Json { .. }
        | FtaError::Element { .. } => PyFtaError::new_err(e.to_string()),
        e => PyFtaError::new_err(format!("{name}: {e}")),
    }
}

fn options(
    top: Option<String>,
    mission_time: Option<f64>,
    max_bdd_nodes: Option<usize>,
) -> PyResult<Options> {
    let mut budget = Budget::default();
    if let Some(n) = max_bdd_nodes {
        budget.max_bdd_nodes = n;
    }
    let mission_time = match mission_time {
        Some(t) if !(t.is_finite() && t >= 0.0) => {
            return Err(PyFtaError::new_err(format!(
                "mission_time: {t} is not a finite time ≥ 0"
            )));
        }
        Some(t) => t,
        None => Options::default().mission_time,
    };
    Ok(Options {
        top,
        mission_time,
        budget,
        ..Options::default()
    })
}

/// A literal's name, `¬name` when negated (prime implicants of a non-coherent tree).
fn literal_name(a: &Analysis, l: &Literal) -> String {
    let n = a.event_name(l.event);
    if l.negated {
        format!("¬{n}")
    } else {
        n.to_string()
    }
}

/// A fault tree's top event compiled to its BDD (Bryant 1986; Rauzy 1993), with the analyses
/// on it. Probabilities are evaluated at the mission time (default 8760, one year in hours,
/// SCRAM's default).
///
/// SCRAM: `scram --probability --importance FILE`; XFTA: `compute probability`.
#[pyclass(module = "ftarm")]
pub struct FaultTree {
    analysis: Analysis,
    name: String,
    mcs: Option<Products>,
}

impl FaultTree {
    fn build(name: String, tree: ftarm_fta::FaultTree, opts: Options) -> PyResult<Self> {
        let analysis = Analysis::new(tree, opts).map_err(|e| with_name(&name, e))?;
        Ok(Self {
            analysis,
            name,
            mcs: None,
        })
    }

    /// The analysis and its minimal cut sets, computed once (a ZBDD).
    fn with_cut_sets(&mut self) -> PyResult<(&Analysis, &Products)> {
        if self.mcs.is_none() {
            self.mcs = Some(self.analysis.minimal_cut_sets().or_raise()?);
        }
        let p = self.mcs.as_ref().expect("just set");
        Ok((&self.analysis, p))
    }

    /// The products enumerated as lists of names, refused past `max_sets`.
    fn listed(&self, p: &Products, max_sets: usize) -> PyResult<Vec<Vec<String>>> {
        let n = p.count();
        if n > max_sets as u128 {
            return Err(PyFtaError::new_err(format!(
                "{}: {n} products, more than max_sets = {max_sets}: count them with \
                 cut_set_count() or raise max_sets",
                self.name
            )));
        }
        Ok(p.enumerate(max_sets)
            .or_raise()?
            .iter()
            .map(|s| s.iter().map(|l| literal_name(&self.analysis, l)).collect())
            .collect())
    }
}

#[pymethods]
impl FaultTree {
    /// Loads a fault tree: one file (`.json`: ftarm's JSON form, else Open-PSA MEF XML) or
    /// several MEF files making one model. `top`: the top gate (default the one gate no other
    /// uses); `mission_time` [h]; `max_bdd_nodes`: the BDD's node budget.
    #[staticmethod]
    #[pyo3(signature = (path, *, top=None, mission_time=None, max_bdd_nodes=None))]
    fn load(
        py: Python<'_>,
        path: &Bound<'_, PyAny>,
        top: Option<String>,
        mission_time: Option<f64>,
        max_bdd_nodes: Option<usize>,
    ) -> PyResult<Self> {
        let paths: Vec<PathBuf> = match path.extract::<PathBuf>() {
            Ok(p) => vec![p],
            Err(_) => path.extract()?,
        };
        let Some(first) = paths.first() else {
            return Err(PyFtaError::new_err("load: no file given".to_string()));
        };
        let name = first.display().to_string();
        let opts = options(top, mission_time, max_bdd_nodes)?;
        let tree = py
            .detach(|| {
                if paths.len() == 1 {
                    ftarm_fta::load_path(&paths[0], &opts.budget)
                } else {
                    let refs: Vec<&Path> = paths.iter().map(PathBuf::as_path).collect();
                    ftarm_fta::load_mef_files(&refs, &opts.budget)
                }
            })
            .map_err(|e| with_name(&name, e))?;
        Self::build(name, tree, opts)
    }

    /// A fault tree from text: `format` "mef" (Open-PSA XML) or "json" (ftarm's form);
    /// `name` names it in messages. Keywords as for `load`.
    #[staticmethod]
    #[pyo3(signature = (text, format="mef", *, name="tree", top=None, mission_time=None,
        max_bdd_nodes=None))]
    fn from_text(
        text: &str,
        format: &str,
        name: &str,
        top: Option<String>,
        mission_time: Option<f64>,
        max_bdd_nodes: Option<usize>,
    ) -> PyResult<Self> {
        let tree = match format {
            "mef" | "xml" => ftarm_fta::load_mef_str(name, text),
            "json" => ftarm_fta::load_json_str(name, text),
            o => {
                return Err(pyo3::exceptions::PyValueError::new_err(format!(
                    "format: expected 'mef' or 'json', got '{o}'"
                )));
            }
        }
        .map_err(|e| with_name(name, e))?;
        Self::build(
            name.to_string(),
            tree,
            options(top, mission_time, max_bdd_nodes)?,
        )
    }

    /// The exact top-event probability at the mission time (Shannon decomposition on the BDD).
    #[getter]
    fn probability(&self) -> f64 {
        self.analysis.probability()
    }

    /// The exact top-event probability at time `t` [h].
    fn probability_at(&self, t: f64) -> f64 {
        self.analysis.probability_at(t)
    }

    /// The model's name.
    #[getter]
    fn model(&self) -> String {
        self.analysis.tree().name.clone()
    }

    /// The top gate's name.
    #[getter]
    fn top(&self) -> String {
        self.analysis.top_name().to_string()
    }

    /// The mission time [h].
    #[getter]
    fn mission_time(&self) -> f64 {
        self.analysis.mission_time()
    }

    /// Whether the tree is coherent (no negation reaches the top).
    #[getter]
    fn coherent(&self) -> bool {
        self.analysis.is_coherent()
    }

    /// Nodes of the top event's BDD.
    #[getter]
    fn bdd_nodes(&self) -> usize {
        self.analysis.bdd_size()
    }

    /// The basic events under the top, in the BDD's variable order.
    #[getter]
    fn events(&self) -> Vec<String> {
        self.analysis
            .events_in_order()
            .iter()
            .map(|&e| self.analysis.event_name(e).to_string())
            .collect()
    }

    /// The minimal cut sets (Rauzy's minimal solutions on the BDD), each a sorted list of
    /// event names; refused when there are more than `max_sets` (count them instead).
    #[pyo3(signature = (max_sets=1000))]
    fn minimal_cut_sets(&mut self, max_sets: usize) -> PyResult<Vec<Vec<String>>> {
        self.with_cut_sets()?;
        let p = self.mcs.as_ref().expect("computed");
        self.listed(p, max_sets)
    }

    /// The prime implicants (a non-coherent tree's products; `¬name` for a negated event).
    #[pyo3(signature = (max_sets=1000))]
    fn prime_implicants(&mut self, max_sets: usize) -> PyResult<Vec<Vec<String>>> {
        let p = self.analysis.prime_implicants().or_raise()?;
        self.listed(&p, max_sets)
    }

    /// The number of minimal cut sets, counted on the ZBDD without enumeration.
    fn cut_set_count(&mut self) -> PyResult<u128> {
        Ok(self.with_cut_sets()?.1.count())
    }

    /// The number of minimal cut sets of each order 0, 1, 2, ….
    fn cut_sets_by_order(&mut self) -> PyResult<Vec<u128>> {
        Ok(self.with_cut_sets()?.1.distribution())
    }

    /// The rare-event approximation Σ P(C) over the minimal cut sets.
    fn rare_event(&mut self) -> PyResult<f64> {
        let (a, p) = self.with_cut_sets()?;
        Ok(a.rare_event(p))
    }

    /// The min-cut upper bound 1 − Π (1 − P(C)).
    fn mcub(&mut self) -> PyResult<f64> {
        let (a, p) = self.with_cut_sets()?;
        a.mcub(p).or_raise()
    }

    /// The importance factors of each basic event (records): event, probability, occurrence
    /// (in the minimal cut sets), birnbaum, criticality, fussell_vesely, diagnostic (P(x |
    /// top), SCRAM's DIF), raw, rrw.
    fn importance(&mut self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let (a, p) = self.with_cut_sets()?;
        to_py(py, &a.importance(Some(p)))
    }

    /// The unavailability Q(t) of the top event at each of `times` [h], (len(times),).
    fn unavailability<'py>(
        &self,
        py: Python<'py>,
        times: Vec<f64>,
    ) -> Bound<'py, numpy::PyArray1<f64>> {
        let q: Vec<f64> = self
            .analysis
            .unavailability(&times)
            .into_iter()
            .map(|(_, q)| q)
            .collect();
        q.into_pyarray(py)
    }

    /// The mean time to failure of the top event [h] (exponential events only).
    fn mttf(&self) -> PyResult<f64> {
        self.analysis.mttf().or_raise()
    }

    /// A seeded Monte Carlo of P(top) over the events' uncertainty distributions: trials,
    /// seed, mean, sigma, quantiles [(p, value)].
    #[pyo3(signature = (trials, seed=1))]
    fn monte_carlo(&self, py: Python<'_>, trials: usize, seed: u64) -> PyResult<Py<PyAny>> {
        let u = py
            .detach(|| self.analysis.monte_carlo(trials, seed))
            .or_raise()?;
        to_py(py, &u)
    }

    /// The headline figures as a dict: model, top, mission_time, coherent, bdd_nodes,
    /// probability, cut_sets (count), by_order, rare_event.
    fn summary<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let (a, p) = self.with_cut_sets()?;
        let d = PyDict::new(py);
        d.set_item("model", &a.tree().name)?;
        d.set_item("top", a.top_name())?;
        d.set_item("mission_time", a.mission_time())?;
        d.set_item("coherent", a.is_coherent())?;
        d.set_item("bdd_nodes", a.bdd_size())?;
        d.set_item("probability", a.probability())?;
        d.set_item("cut_sets", p.count())?;
        d.set_item("by_order", p.distribution())?;
        d.set_item("rare_event", a.rare_event(p))?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!(
            "FaultTree({}, top {}, P = {:.6e})",
            self.name,
            self.analysis.top_name(),
            self.analysis.probability()
        )
    }
}
