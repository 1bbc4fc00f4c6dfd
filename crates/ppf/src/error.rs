//! Errors of the PPF model and its tuning.

use thiserror::Error;

/// Everything the PPF crate can refuse or fail at. Each message is one line and starts
/// with the field or the step it is about.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum PpfError {
    /// A parameter that is NaN or infinite.
    #[error("{field}: must be a finite number, got {}", nppf_engine::text::num(*value))]
    NotFinite { field: String, value: f64 },
    /// A parameter outside its admissible range, e.g. a non-positive mass.
    #[error("{field}: must be {requirement}, got {}", nppf_engine::text::num(*value))]
    OutOfRange {
        field: String,
        requirement: String,
        value: f64,
    },
    /// A configuration that is not valid TOML or does not match the expected keys.
    #[error("{0}")]
    Config(String),
    /// A numerical solve that did not converge.
    #[error("{step}: {reason}")]
    NoConvergence { step: String, reason: String },
    /// The engine refused an input or failed to solve.
    #[error(transparent)]
    Engine(#[from] nppf_engine::EngineError),
}

impl PpfError {
    /// Checks that `value` is finite and satisfies `ok`, else names `field` and the
    /// `requirement` in the error.
    pub fn check(
        field: &str,
        value: f64,
        requirement: &str,
        ok: impl Fn(f64) -> bool,
    ) -> Result<f64, PpfError> {
        if !value.is_finite() {
            return Err(PpfError::NotFinite {
                field: field.into(),
                value,
            });
        }
        if !ok(value) {
            return Err(PpfError::OutOfRange {
                field: field.into(),
                requirement: requirement.into(),
                value,
            });
        }
        Ok(value)
    }

    /// Checks that `value` is finite and strictly positive.
    pub fn positive(field: &str, value: f64) -> Result<f64, PpfError> {
        Self::check(field, value, "positive", |v| v > 0.0)
    }
}
