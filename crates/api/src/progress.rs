//! Progress of a long call, reported to whoever called ([`Progress`]): the CLI draws its
//! bars from it, Python and the design page stop a call through its [`Interrupt`].

pub use nppf_engine::interrupt::Interrupt;

/// What a computation reports while it runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Update<'a> {
    /// A stage begins (`continuation`, `design`, `sweep`); `measured` when it will report
    /// [`Update::Fraction`]s, else [`Update::Message`]s.
    Begin { stage: &'static str, measured: bool },
    /// The fraction of the stage done, in `[0, 1]`.
    Fraction(f64),
    /// Where the stage is (`Omega = 1.02`).
    Message(&'a str),
    /// The stage ended.
    End,
}

/// The caller's side of a long call. Both methods have do-nothing defaults.
pub trait Progress: Sync {
    /// Called as the computation advances (from one thread at a time).
    fn update(&self, _update: Update<'_>) {}
    /// A token the caller may request from another thread to stop the call; the call
    /// then returns [`crate::Error::Interrupted`] within one continuation step, one
    /// point's stability or one block of time steps.
    fn interrupt(&self) -> Option<&Interrupt> {
        None
    }
}

/// No progress shown, no way to stop: for tests and quick calls.
#[derive(Debug, Clone, Copy, Default)]
pub struct Silent;

impl Progress for Silent {}

/// One stage of a computation as the library's code reports it.
pub struct Stage<'a> {
    sink: &'a dyn Progress,
    open: bool,
}

impl<'a> Stage<'a> {
    fn new(sink: &'a dyn Progress, stage: &'static str, measured: bool) -> Self {
        sink.update(Update::Begin { stage, measured });
        Self { sink, open: true }
    }

    /// A stage of unknown length, reported by messages.
    pub fn spinner(sink: &'a dyn Progress, stage: &'static str) -> Self {
        Self::new(sink, stage, false)
    }

    /// A stage measured as a fraction done.
    pub fn bar(sink: &'a dyn Progress, stage: &'static str) -> Self {
        Self::new(sink, stage, true)
    }

    pub fn set_fraction(&mut self, fraction: f64) {
        self.sink.update(Update::Fraction(fraction.clamp(0.0, 1.0)));
    }

    pub fn set_message(&mut self, message: String) {
        self.sink.update(Update::Message(&message));
    }

    pub fn finish(mut self) {
        self.close();
    }

    fn close(&mut self) {
        if std::mem::take(&mut self.open) {
            self.sink.update(Update::End);
        }
    }
}

impl Drop for Stage<'_> {
    fn drop(&mut self) {
        self.close();
    }
}

/// Runs one library call: `f` under the caller's interrupt token (or a fresh one), its
/// error typed, with the warnings it gave ([`crate::warn!`]). A call whose token was
/// requested fails with [`crate::Error::Interrupted`] even when the stop surfaced as
/// another error on its way up.
pub(crate) fn run<T>(
    progress: &dyn Progress,
    f: impl FnOnce() -> anyhow::Result<T>,
) -> crate::Result<(T, Vec<String>)> {
    let fresh = Interrupt::new();
    let token = progress.interrupt().unwrap_or(&fresh);
    let (out, warnings) = crate::warnings::collect(|| token.scope(f));
    if token.is_requested() {
        return Err(crate::Error::Interrupted);
    }
    Ok((out?, warnings))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;

    struct Log(Mutex<Vec<String>>, Interrupt);

    impl Progress for Log {
        fn update(&self, u: Update<'_>) {
            self.0.lock().unwrap().push(format!("{u:?}"));
        }
        fn interrupt(&self) -> Option<&Interrupt> {
            Some(&self.1)
        }
    }

    #[test]
    fn stages_begin_and_end_once_and_a_request_stops_the_call() {
        let log = Log(Mutex::new(Vec::new()), Interrupt::new());
        let r = run(&log, || {
            let mut s = Stage::bar(&log, "design");
            s.set_fraction(2.0);
            s.finish();
            let _dropped = Stage::spinner(&log, "continuation");
            crate::warn!("warning: late");
            Ok(1)
        });
        assert_eq!(r, Ok((1, vec!["late".to_string()])));
        assert_eq!(
            *log.0.lock().unwrap(),
            [
                "Begin { stage: \"design\", measured: true }",
                "Fraction(1.0)",
                "End",
                "Begin { stage: \"continuation\", measured: false }",
                "End"
            ]
        );
        log.1.request();
        let r = run(&log, || {
            nppf_engine::interrupt::check()?;
            Ok(2)
        });
        assert_eq!(r, Err(crate::Error::Interrupted));
    }
}
