//! Progress on stderr for long runs: drawn only once a run has lasted a second, and only
//! when stderr is a terminal. Never panics: indicatif ignores errors writing to the
//! terminal (a closed or full stderr loses the bar, not the run).

use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// A progress indicator that stays hidden for the first second.
pub struct Progress {
    bar: ProgressBar,
    start: Instant,
    shown: bool,
}

impl Progress {
    fn new(bar: ProgressBar, template: &str, prefix: &'static str) -> Self {
        // The templates are constants; a bad one would only lose the styling.
        if let Ok(style) = ProgressStyle::with_template(template) {
            bar.set_style(style.progress_chars("=> "));
        }
        bar.set_prefix(prefix);
        Self {
            bar,
            start: Instant::now(),
            shown: false,
        }
    }

    /// A spinner with a message, for work of unknown length.
    pub fn spinner(prefix: &'static str) -> Self {
        Self::new(
            ProgressBar::hidden(),
            "{spinner} {prefix}: {msg} [{elapsed}]",
            prefix,
        )
    }

    /// A bar for work measured as a fraction done.
    pub fn bar(prefix: &'static str) -> Self {
        Self::new(
            ProgressBar::with_draw_target(Some(1000), ProgressDrawTarget::hidden()),
            "{prefix}: [{bar:40}] {percent}% ({elapsed}, eta {eta})",
            prefix,
        )
    }

    fn reveal(&mut self) {
        if !self.shown && self.start.elapsed() > Duration::from_secs(1) {
            self.bar.set_draw_target(ProgressDrawTarget::stderr());
            self.shown = true;
        }
    }

    /// Sets the fraction done, in `[0, 1]`.
    pub fn set_fraction(&mut self, fraction: f64) {
        self.reveal();
        self.bar
            .set_position((fraction.clamp(0.0, 1.0) * 1000.0) as u64);
    }

    /// Sets the spinner's message.
    pub fn set_message(&mut self, message: String) {
        self.reveal();
        self.bar.set_message(message);
        self.bar.tick();
    }

    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

/// The library's progress reports ([`nppf_api::Progress`]) drawn on stderr: a bar for a
/// measured stage, a spinner for the others, each hidden for its first second; the
/// process's signal token ([`crate::signals`]) stops the call.
#[derive(Default)]
pub struct Bars {
    current: std::sync::Mutex<Option<Progress>>,
}

impl nppf_api::Progress for Bars {
    fn update(&self, update: nppf_api::Update<'_>) {
        use nppf_api::Update;
        // A poisoned lock only loses the bar.
        let Ok(mut current) = self.current.lock() else {
            return;
        };
        match update {
            Update::Begin { stage, measured } => {
                if let Some(old) = current.take() {
                    old.finish();
                }
                *current = Some(if measured {
                    Progress::bar(stage)
                } else {
                    Progress::spinner(stage)
                });
            }
            Update::Fraction(f) => {
                if let Some(p) = current.as_mut() {
                    p.set_fraction(f);
                }
            }
            Update::Message(m) => {
                if let Some(p) = current.as_mut() {
                    p.set_message(m.to_string());
                }
            }
            Update::End => {
                if let Some(p) = current.take() {
                    p.finish();
                }
            }
        }
    }

    fn interrupt(&self) -> Option<&nppf_api::Interrupt> {
        Some(crate::signals::token())
    }
}
