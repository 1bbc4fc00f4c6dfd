//! Errors of the structure crate.

use thiserror::Error;

/// Everything the structure crate can refuse or fail at; each message is one line and
/// starts with the key path or the step it is about.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum StructureError {
    /// An input outside its admissible range, or a structure file that does not match.
    #[error("{0}")]
    InvalidInput(String),
    /// The designed controller destabilises the structure's linear closed loop: no
    /// response and no reduction exist to report (the message gives the pole and the gain
    /// limit).
    #[error("{0}")]
    Unstable(String),
    /// The engine refused an input or failed to solve.
    #[error(transparent)]
    Engine(#[from] nppf_engine::EngineError),
    /// The PPF tuning or SDOF prediction refused an input or failed.
    #[error(transparent)]
    Ppf(#[from] nppf_ppf::PpfError),
}

impl StructureError {
    pub(crate) fn invalid(m: impl Into<String>) -> Self {
        Self::InvalidInput(m.into())
    }
}

/// `value` finite and positive, else an error naming `key`.
pub(crate) fn positive(key: &str, value: f64) -> Result<f64, StructureError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(StructureError::invalid(format!(
            "{key}: must be a finite positive number, got {}",
            nppf_engine::text::num(value)
        )))
    }
}

/// `value` finite and non-negative, else an error naming `key`.
pub(crate) fn non_negative(key: &str, value: f64) -> Result<f64, StructureError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(StructureError::invalid(format!(
            "{key}: must be a finite non-negative number, got {}",
            nppf_engine::text::num(value)
        )))
    }
}

/// `value` in `[lo, hi]` (a physical range of the quantity, whose ends keep the matrices
/// it enters away from overflow and underflow), else an error naming `key`.
pub(crate) fn within(
    key: &str,
    value: f64,
    lo: f64,
    hi: f64,
    unit: &str,
) -> Result<f64, StructureError> {
    use nppf_engine::text::num;
    if value.is_finite() && (lo..=hi).contains(&value) {
        Ok(value)
    } else {
        Err(StructureError::invalid(format!(
            "{key}: must be from {} to {} {unit} (a physical beam; beyond, its matrices \
             lose their digits), got {}",
            num(lo),
            num(hi),
            num(value)
        )))
    }
}
