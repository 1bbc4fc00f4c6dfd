//! Errors of the engine.

use thiserror::Error;

/// Everything the engine can refuse or fail at.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum EngineError {
    /// An input that is not a valid system or option; the message names the field.
    #[error("invalid input: {0}")]
    InvalidInput(String),
    /// A linear system that could not be solved (singular to working precision).
    #[error("singular matrix: {0}")]
    Singular(String),
    /// A numerical process that diverged or produced non-finite values.
    #[error("diverged: {0}")]
    Diverged(String),
    /// Stopped on request ([`crate::interrupt`]): no result, and nothing wrong.
    #[error("interrupted")]
    Interrupted,
}
