//! ftarm's Python package: PyO3 + numpy bindings over the library crates (python/ holds the
//! package, its stub and its tests; docs/python.md the name map to Pinocchio and the Robotics
//! Toolbox).
//!
//! The module is built by maturin (`maturin develop` in python/) and imported as
//! `ftarm._ftarm`, re-exported by `ftarm/__init__.py`. It has no Rust tests: the pytest suite
//! in python/tests checks it against the reference numbers the Rust tests use.

mod accommodation;
mod arrays;
mod control;
mod convert;
mod dynamics;
mod errors;
mod fdi;
mod fmea;
mod fta;
mod ident;
mod momentum;
mod robot;

use pyo3::prelude::*;

/// The native module `ftarm._ftarm`.
#[pymodule]
fn _ftarm(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    m.add_class::<robot::Robot>()?;
    m.add_class::<momentum::Monitor>()?;
    m.add_class::<fdi::VoltageMonitor>()?;
    m.add_class::<fta::FaultTree>()?;
    m.add_class::<fdi::Log>()?;
    m.add_class::<fmea::Fmea>()?;
    m.add_class::<accommodation::Supervisor>()?;
    let functions = [
        wrap_pyfunction!(dynamics::rnea, m)?,
        wrap_pyfunction!(dynamics::nle, m)?,
        wrap_pyfunction!(dynamics::gravity, m)?,
        wrap_pyfunction!(dynamics::crba, m)?,
        wrap_pyfunction!(dynamics::inertia, m)?,
        wrap_pyfunction!(dynamics::coriolis, m)?,
        wrap_pyfunction!(dynamics::aba, m)?,
        wrap_pyfunction!(dynamics::forward_dynamics, m)?,
        wrap_pyfunction!(dynamics::state_derivative, m)?,
        wrap_pyfunction!(dynamics::simulate, m)?,
        wrap_pyfunction!(control::linearise, m)?,
        wrap_pyfunction!(control::place, m)?,
        wrap_pyfunction!(control::place_observer, m)?,
        wrap_pyfunction!(control::lqr, m)?,
        wrap_pyfunction!(control::kalman, m)?,
        wrap_pyfunction!(fdi::read_rtde, m)?,
        wrap_pyfunction!(fdi::read_csv, m)?,
        wrap_pyfunction!(fdi::read_franka, m)?,
        wrap_pyfunction!(fdi::read_ros2, m)?,
        wrap_pyfunction!(fdi::replay_voltage, m)?,
        wrap_pyfunction!(momentum::replay, m)?,
        wrap_pyfunction!(ident::identify, m)?,
        wrap_pyfunction!(fdi::campaign, m)?,
        wrap_pyfunction!(accommodation::locked_ik, m)?,
    ];
    // `add_class`, `add_function` and `add` list each name in the module's `__all__`.
    for f in functions {
        m.add_function(f)?;
    }
    m.setattr("__version__", env!("CARGO_PKG_VERSION"))?;
    m.setattr("SIMD", dynamics::widest_simd())?;
    Ok(())
}
