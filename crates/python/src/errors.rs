//! One Python exception class per crate error, under a common base `ftarm.FtarmError`, each
//! carrying the crate's one-line message (the `Display` of its error, as the CLI prints it).

use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyValueError};
use pyo3::prelude::*;

create_exception!(
    ftarm,
    FtarmError,
    PyException,
    "Base class of every ftarm error."
);
create_exception!(
    ftarm,
    KinematicsError,
    FtarmError,
    "ftarm_kinematics::KinematicsError."
);
create_exception!(
    ftarm,
    DynamicsError,
    FtarmError,
    "ftarm_dynamics::DynamicsError."
);
create_exception!(
    ftarm,
    ControlError,
    FtarmError,
    "ftarm_control::ControlError."
);
create_exception!(ftarm, FdiError, FtarmError, "ftarm_fdi::FdiError.");
create_exception!(ftarm, FmeaError, FtarmError, "ftarm_fmea::FmeaError.");
create_exception!(
    ftarm,
    AccommodationError,
    FtarmError,
    "ftarm_accommodation::AccommodationError."
);
create_exception!(ftarm, LogError, FtarmError, "ftarm_log::LogError.");
create_exception!(ftarm, IdentError, FtarmError, "ftarm_ident::IdentError.");
create_exception!(ftarm, FtaError, FtarmError, "ftarm_fta::FtaError.");
create_exception!(
    ftarm,
    ReportError,
    FtarmError,
    "ftarm_report::ReportError (an output or a check of the report crate)."
);
create_exception!(
    ftarm,
    ShapeError,
    PyValueError,
    "An array argument of the wrong shape (names the argument and the shape expected)."
);

/// Converts a crate error into its Python exception, message unchanged.
pub trait IntoPy {
    /// The Python exception.
    fn py_err(self) -> PyErr;
}

macro_rules! map_err {
    ($rust:ty, $py:ty) => {
        impl IntoPy for $rust {
            fn py_err(self) -> PyErr {
                <$py>::new_err(self.to_string())
            }
        }
    };
}

map_err!(ftarm_dynamics::DynamicsError, DynamicsError);
map_err!(ftarm_control::ControlError, ControlError);
map_err!(ftarm_fdi::FdiError, FdiError);
map_err!(ftarm_fmea::FmeaError, FmeaError);
map_err!(ftarm_accommodation::AccommodationError, AccommodationError);
map_err!(ftarm_log::LogError, LogError);
map_err!(ftarm_ident::IdentError, IdentError);
map_err!(ftarm_fta::FtaError, FtaError);

impl IntoPy for ftarm_report::ReportError {
    /// The CLI's one line (every context and cause), as the exception of the crate the error
    /// came from (`ReportError` for the report crate's own).
    fn py_err(self) -> PyErr {
        use ftarm_report::ReportError as R;
        let msg = self.line();
        let mut e = &self;
        while let R::Context { source, .. } = e {
            e = source.as_ref();
        }
        match e {
            R::Kinematics(_) => KinematicsError::new_err(msg),
            R::Dynamics(_) => DynamicsError::new_err(msg),
            R::Control(_) => ControlError::new_err(msg),
            R::Fdi(_) => FdiError::new_err(msg),
            R::Log(_) => LogError::new_err(msg),
            R::Fmea(_) => FmeaError::new_err(msg),
            R::Accommodation(_) => AccommodationError::new_err(msg),
            R::Ident(_) => IdentError::new_err(msg),
            R::Fta(_) => FtaError::new_err(msg),
            _ => ReportError::new_err(msg),
        }
    }
}

impl IntoPy for ftarm_kinematics::KinematicsError {
    /// A non-converged IK also carries its best configuration as `best_q` (a list [rad]).
    fn py_err(self) -> PyErr {
        let best = match &self {
            ftarm_kinematics::KinematicsError::NotConverged { best_q, .. } => Some(best_q.clone()),
            _ => None,
        };
        let err = KinematicsError::new_err(self.to_string());
        if let Some(q) = best {
            Python::attach(|py| {
                let _ = err.value(py).setattr("best_q", q);
            });
        }
        err
    }
}

/// `?` on a crate result inside a `#[pyfunction]`.
pub trait OrRaise<T> {
    /// The value, or the crate error as its Python exception.
    fn or_raise(self) -> PyResult<T>;
}

impl<T, E: IntoPy> OrRaise<T> for Result<T, E> {
    fn or_raise(self) -> PyResult<T> {
        self.map_err(IntoPy::py_err)
    }
}

/// Registers the exception classes on the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("FtarmError", py.get_type::<FtarmError>())?;
    m.add("KinematicsError", py.get_type::<KinematicsError>())?;
    m.add("DynamicsError", py.get_type::<DynamicsError>())?;
    m.add("ControlError", py.get_type::<ControlError>())?;
    m.add("FdiError", py.get_type::<FdiError>())?;
    m.add("FmeaError", py.get_type::<FmeaError>())?;
    m.add("AccommodationError", py.get_type::<AccommodationError>())?;
    m.add("LogError", py.get_type::<LogError>())?;
    m.add("IdentError", py.get_type::<IdentError>())?;
    m.add("FtaError", py.get_type::<FtaError>())?;
    m.add("ReportError", py.get_type::<ReportError>())?;
    m.add("ShapeError", py.get_type::<ShapeError>())?;
    Ok(())
}
