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
