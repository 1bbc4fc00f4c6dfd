//! The one error type of the library: refused input (the key and why), a failed
//! computation, a failed file operation, or a stop on request. Every front end derives
//! what it shows from it: the CLI its message and exit code ([`Error::exit_code`]), Python
//! its exception class and `.key`, the design page its HTTP status.

use nppf_engine::EngineError;
use nppf_ppf::PpfError;
use nppf_testbed::TestbedError;

/// What went wrong in a library call.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// Input refused before or while computing: `key` names what the user wrote (a
    /// request field such as `max_step`, or a file's key such as `analysis.omega`, as the
    /// message names it: `--max-step`, `FILE: analysis.omega`), `message` is the whole
    /// line the CLI prints after `error: `.
    #[error("{message}")]
    Input { key: String, message: String },
    /// A computation that failed (no convergence, a singular solve, an unstable loop, a
    /// non-finite number in an output).
    #[error("{0}")]
    Computation(String),
    /// A file that could not be read or written (the path is in the message).
    #[error("{0}")]
    Io(String),
    /// Stopped on request (Ctrl-C, a cancelled request): no result, nothing wrong.
    #[error("interrupted")]
    Interrupted,
}

impl Error {
    /// Refused input whose message starts with the key it names (`--max-step: ...`,
    /// `analysis.omega: ...`, `FILE.toml: controller.g: ...`).
    pub fn input(message: impl Into<String>) -> Self {
        let message = message.into();
        Self::Input {
            key: key_of(&message),
            message,
        }
    }

    /// The process exit code the CLI ends with: 2 for refused input, 130 for an
    /// interrupt (as a shell reports SIGINT), 1 for everything else.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Input { .. } => 2,
            Self::Interrupted => 130,
            Self::Computation(_) | Self::Io(_) => 1,
        }
    }

    /// The request field or file key the error is about (`max_step` for `--max-step`), if
    /// it is refused input.
    pub fn key(&self) -> Option<&str> {
        match self {
            Self::Input { key, .. } => Some(key),
            _ => None,
        }
    }
}

/// The key a refusal's message starts with, in the request's spelling: `--max-step: ...`
/// gives `max_step`, `--g, --mu: ...` gives `g`, `case.toml: controller.g: ...` gives
/// `controller.g`, `analysis.omega: ...` gives `analysis.omega`; empty when the message
/// names none.
fn key_of(message: &str) -> String {
    let mut parts = message.split(": ");
    let mut first = parts.next().unwrap_or("");
    // A file's path before its key.
    let looks_like_file = |s: &str| {
        [".toml", ".mtx", ".csv", ".json"]
            .iter()
            .any(|e| s.ends_with(e))
            || s.contains('/')
    };
    if looks_like_file(first) {
        first = parts.next().unwrap_or("");
    }
    let first = first.split(", ").next().unwrap_or("");
    let key = first
        .strip_prefix("--")
        .map_or_else(|| first.to_string(), |flag| flag.replace('-', "_"));
    if key.is_empty() || key.contains(' ') {
        String::new()
    } else {
        key
    }
}

fn engine(e: &EngineError) -> Error {
    match e {
        EngineError::InvalidInput(m) => Error::input(m.clone()),
        EngineError::Interrupted => Error::Interrupted,
        // The message alone, which names what failed (`mass: the mass matrix is singular`).
        EngineError::Singular(m) | EngineError::Diverged(m) => Error::Computation(m.clone()),
    }
}

/// An engine error as an `anyhow` error that keeps its kind ([`Error::from`]): refused
/// input its message alone (so that it starts with the key), a failed solve a failure
/// (exit 1), an interrupt an interrupt, whatever context is added on the way up.
pub(crate) fn engine_anyhow(e: EngineError) -> anyhow::Error {
    anyhow::Error::new(Error::from(e))
}

impl From<EngineError> for Error {
    fn from(e: EngineError) -> Self {
        engine(&e)
    }
}

impl From<PpfError> for Error {
    fn from(e: PpfError) -> Self {
        Self::from(anyhow::Error::new(e))
    }
}

impl From<std::io::Error> for Error {
    fn from(e: std::io::Error) -> Self {
        Self::Io(e.to_string())
    }
}

/// The library's own code reports with `anyhow` (a refusal's message starts with its key,
/// the cause chain keeps the domain errors); at the boundary the chain decides the kind:
/// an interrupt anywhere is [`Error::Interrupted`], a failed solve, an unstable loop or an
/// I/O error a failure, everything else refused input.
impl From<anyhow::Error> for Error {
    fn from(e: anyhow::Error) -> Self {
        let message = crate::text::short_message(&format!("{e:#}"));
        let engine_kind = |e: &EngineError| match e {
            EngineError::Interrupted => Some(Error::Interrupted),
            EngineError::InvalidInput(_) => None,
            _ => Some(Error::Computation(message.clone())),
        };
        for c in e.chain() {
            // A typed error keeps its kind (and key), the message its context.
            if let Some(done) = c.downcast_ref::<Error>() {
                return match done {
                    Error::Input { key, .. } => Error::Input {
                        key: key.clone(),
                        message,
                    },
                    Error::Computation(_) => Error::Computation(message),
                    Error::Io(_) => Error::Io(message),
                    Error::Interrupted => Error::Interrupted,
                };
            }
            if let Some(k) = c.downcast_ref::<EngineError>().and_then(engine_kind) {
                return k;
            }
            let failed = match c.downcast_ref::<PpfError>() {
                Some(PpfError::NoConvergence { .. }) => true,
                Some(PpfError::Engine(e)) => match engine_kind(e) {
                    Some(k) => return k,
                    None => false,
                },
                _ => false,
            } || match c.downcast_ref::<TestbedError>() {
                Some(TestbedError::Unstable { .. }) => true,
                Some(TestbedError::Signal(e)) => match engine_kind(e) {
                    Some(k) => return k,
                    None => false,
                },
                Some(TestbedError::Design(PpfError::NoConvergence { .. })) => true,
                _ => false,
            };
            if failed {
                return Error::Computation(message);
            }
            if let Some(io) = c.downcast_ref::<std::io::Error>() {
                return if io.kind() == std::io::ErrorKind::InvalidData {
                    Error::Computation(message)
                } else {
                    Error::Io(message)
                };
            }
        }
        Error::input(message)
    }
}

/// The library's result.
pub type Result<T, E = Error> = std::result::Result<T, E>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_key_is_the_field_the_message_names() {
        assert_eq!(
            key_of("--max-step: must be from 1e-7 to 1, got 2"),
            "max_step"
        );
        assert_eq!(key_of("--g, --mu: have no effect with --system"), "g");
        assert_eq!(
            key_of("analysis.omega: the range [1, 1] is empty"),
            "analysis.omega"
        );
        assert_eq!(
            key_of("cases/a.toml: controller.g: must be in (0, 1)"),
            "controller.g"
        );
        assert_eq!(key_of("the output's omega is not finite"), "");
    }

    #[test]
    fn the_kind_follows_the_cause_and_sets_the_exit_code() {
        let refused = Error::from(anyhow::anyhow!("--delta: must be non-negative, got -1"));
        assert_eq!(refused.key(), Some("delta"));
        assert_eq!(refused.exit_code(), 2);
        let failed = Error::from(anyhow::Error::new(EngineError::Singular("J".into())));
        assert!(matches!(failed, Error::Computation(_)));
        assert_eq!(failed.exit_code(), 1);
        let stopped = Error::from(anyhow::Error::new(EngineError::Interrupted).context("frf"));
        assert_eq!(stopped, Error::Interrupted);
        assert_eq!(stopped.exit_code(), 130);
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "x.toml: no such file");
        assert_eq!(Error::from(anyhow::Error::new(io)).exit_code(), 1);
        // A typed error under a context keeps its kind and gains the context's words.
        let typed = anyhow::Error::new(Error::Computation("mass: did not converge".into()))
            .context("in s.toml");
        assert_eq!(
            Error::from(typed),
            Error::Computation("in s.toml: mass: did not converge".into())
        );
    }
}
