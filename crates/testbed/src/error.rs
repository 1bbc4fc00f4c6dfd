//! Errors of the test bed.

use nppf_engine::EngineError;
use nppf_ppf::PpfError;
use thiserror::Error;

/// Everything the test bed can refuse or fail at; each message is one line and starts
/// with the field or the step it is about.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum TestbedError {
    /// A parameter that is NaN or infinite.
    #[error("{field}: must be a finite number, got {value}")]
    NotFinite { field: String, value: f64 },
    /// A parameter outside its admissible range.
    #[error("{field}: must be {requirement}, got {value}")]
    OutOfRange {
        field: String,
        requirement: String,
        value: f64,
    },
    /// The compensator refused its parameters.
    #[error(transparent)]
    Controller(#[from] nppf_controller::Error),
    /// The tuning of section 2 refused the design (e.g. a gain outside the stable range).
    #[error(transparent)]
    Design(#[from] PpfError),
    /// The signal processing of the engine refused a record.
    #[error("analysis: {0}")]
    Signal(EngineError),
    /// A run longer than the bed records (see [`crate::MAX_SAMPLES`]) or than memory holds.
    #[error("duration: {samples} samples are more than the bed can record (at most {max})")]
    TooLong { samples: usize, max: usize },
    /// The simulated displacement left the finite numbers or exceeded
    /// `max_displacement`: the loop is unstable.
    #[error("simulation: |x| exceeds max_displacement at t = {time} s (unstable loop?)")]
    Unstable { time: f64 },
}

impl TestbedError {
    /// Checks that `value` is finite and satisfies `ok`, else names `field` and the
    /// `requirement`.
    pub(crate) fn check(
        field: &str,
        value: f64,
        requirement: &str,
        ok: impl Fn(f64) -> bool,
    ) -> Result<f64, TestbedError> {
        if !value.is_finite() {
            return Err(TestbedError::NotFinite {
                field: field.into(),
                value,
            });
        }
        if !ok(value) {
            return Err(TestbedError::OutOfRange {
                field: field.into(),
                requirement: requirement.into(),
                value,
            });
        }
        Ok(value)
    }

    /// Checks that `value` is finite and positive.
    pub(crate) fn positive(field: &str, value: f64) -> Result<f64, TestbedError> {
        Self::check(field, value, "positive", |v| v > 0.0)
    }

    /// Checks that `value` is finite and non-negative.
    pub(crate) fn non_negative(field: &str, value: f64) -> Result<f64, TestbedError> {
        Self::check(field, value, "non-negative", |v| v >= 0.0)
    }
}

impl From<EngineError> for TestbedError {
    /// Kept as a message, not as a source, so that error chains do not print it twice.
    fn from(e: EngineError) -> Self {
        Self::Signal(e)
    }
}
