//! [`ReportError`], the one error of this crate, and the `context`/`bail!` idiom its modules
//! use to say where an error happened (a scenario, a file, a field) while keeping its source.

use std::fmt::Display;

/// What went wrong running a scenario, checking an FMEA or writing the outputs.
///
/// A library crate's error is kept whole as this error's transparent source; [`Self::Context`]
/// adds where it happened. [`ReportError::line`] gives the one-line message of the CLI: each
/// context and cause, joined by ": ".
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A scenario file, an option or a result refused, with the reason.
    #[error("{0}")]
    Invalid(String),
    /// Where `source` happened (the scenario, the file, the step).
    #[error("{context}")]
    Context {
        /// Where.
        context: String,
        /// What.
        #[source]
        source: Box<ReportError>,
    },
    /// The plotting backend failed (plotters' error, as text: it borrows the drawing area).
    #[error("drawing the plot: {0}")]
    Plot(String),
    /// Reading or writing a file.
    #[error(transparent)]
    Io(#[from] std::io::Error),
    /// A JSON file or value.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    /// A CSV file or record.
    #[error(transparent)]
    Csv(#[from] csv::Error),
    /// From ftarm-kinematics.
    #[error(transparent)]
    Kinematics(#[from] ftarm_kinematics::KinematicsError),
    /// From ftarm-dynamics.
    #[error(transparent)]
    Dynamics(#[from] ftarm_dynamics::DynamicsError),
    /// From ftarm-control.
    #[error(transparent)]
    Control(#[from] ftarm_control::ControlError),
    /// From ftarm-fdi.
    #[error(transparent)]
    Fdi(#[from] ftarm_fdi::FdiError),
    /// From ftarm-log (a log refused: the file, the row or message, the field).
    #[error(transparent)]
    Log(#[from] ftarm_log::LogError),
    /// From ftarm-fmea.
    #[error(transparent)]
    Fmea(#[from] ftarm_fmea::FmeaError),
    /// From ftarm-accommodation.
    #[error(transparent)]
    Accommodation(#[from] ftarm_accommodation::AccommodationError),
    /// From ftarm-ident.
    #[error(transparent)]
    Ident(#[from] ftarm_ident::IdentError),
    /// A fault tree or FMECA error.
    #[error(transparent)]
    Fta(#[from] ftarm_fta::FtaError),
}

/// This crate's result.
pub type Result<T, E = ReportError> = std::result::Result<T, E>;

impl ReportError {
    /// The message on one line: this error and each of its sources, joined by ": " (what the
    /// CLI prints after `error: `). A source whose message the line already ends with is not
    /// said again: an error that embeds its source's message (`#[error("{0}")]` over a
    /// `#[from]`, or "…: {source}") also lists it as its source.
    pub fn line(&self) -> String {
        let mut line = self.to_string();
        let mut source = std::error::Error::source(self);
        while let Some(s) = source {
            let msg = s.to_string();
            if !line.ends_with(&msg) {
                line.push_str(": ");
                line.push_str(&msg);
            }
            source = s.source();
        }
        line.replace('\n', " ")
    }
}

/// Adds where an error happened: `.context("reading X")`, `.with_context(|| …)`, on a result
/// (the error becomes the source) or an option (`None` becomes the message).
pub(crate) trait Context<T> {
    /// With a fixed context.
    fn context<C: Display>(self, context: C) -> Result<T>;
    /// With a context built only on error.
    fn with_context<C: Display, F: FnOnce() -> C>(self, f: F) -> Result<T>;
}

impl<T, E: Into<ReportError>> Context<T> for std::result::Result<T, E> {
    fn context<C: Display>(self, context: C) -> Result<T> {
        self.with_context(|| context)
    }
    fn with_context<C: Display, F: FnOnce() -> C>(self, f: F) -> Result<T> {
        self.map_err(|e| ReportError::Context {
            context: f().to_string(),
            source: Box::new(e.into()),
        })
    }
}

impl<T> Context<T> for Option<T> {
    fn context<C: Display>(self, context: C) -> Result<T> {
        self.with_context(|| context)
    }
    fn with_context<C: Display, F: FnOnce() -> C>(self, f: F) -> Result<T> {
        self.ok_or_else(|| ReportError::Invalid(f().to_string()))
    }
}

/// Returns a [`ReportError::Invalid`] with the formatted message.
macro_rules! bail {
    ($($arg:tt)*) => {
        return Err($crate::error::ReportError::Invalid(format!($($arg)*)))
    };
}
pub(crate) use bail;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_line_joins_every_context_and_cause() {
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "no such file");
        let e = Err::<(), _>(io)
            .context("reading a.json")
            .with_context(|| "scenario a")
            .unwrap_err();
        assert_eq!(e.line(), "scenario a: reading a.json: no such file");
        assert!(std::error::Error::source(&e).is_some());
        let e = None::<()>.context("no robot").unwrap_err();
        assert_eq!(e.line(), "no robot");
    }

    /// An error that embeds its source's message in its own (as `#[error("{0}")]` over a
    /// `#[from]` does, or "…: {source}") says it once; a source it does not embed is still said.
    #[test]
    fn a_source_already_said_is_not_said_again() {
        let inner = ReportError::Invalid("target unreachable: 0.77 m".into());
        let e = ReportError::Context {
            context: "control: target unreachable: 0.77 m".into(),
            source: Box::new(inner),
        };
        let e = Err::<(), _>(e).context("simulation").unwrap_err();
        assert_eq!(e.line(), "simulation: control: target unreachable: 0.77 m");
        let e = Err::<(), _>(ReportError::Invalid("0.77 m".into()))
            .context("unreachable")
            .unwrap_err();
        assert_eq!(e.line(), "unreachable: 0.77 m");
    }
}
