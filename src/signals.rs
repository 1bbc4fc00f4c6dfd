//! Ctrl-C (SIGINT), SIGTERM and SIGHUP: the first asks the running computation to stop
//! through the library's [`Interrupt`] token ([`token`], handed to every call by
//! [`crate::progress::Bars`]); the run then ends with exit code 130, its temporary files
//! and folders removed and nothing renamed into place ([`crate::output`] checks
//! [`requested`] before every rename). A second signal, for a loop that does not poll the
//! token, removes the temporaries at once and exits with 130.

use std::sync::OnceLock;

use nppf_api::Interrupt;

static TOKEN: OnceLock<Interrupt> = OnceLock::new();

/// The process's token (requested by the first signal).
pub fn token() -> &'static Interrupt {
    TOKEN.get_or_init(Interrupt::new)
}

/// Whether a signal asked the run to stop.
pub fn requested() -> bool {
    TOKEN.get().is_some_and(Interrupt::is_requested)
}

/// Installs the handler (once, at start-up). Without it (the handler could not be
/// installed) a signal ends the process as by default.
pub fn install() {
    let token = token().clone();
    let _ = ctrlc::set_handler(move || {
        if token.is_requested() {
            crate::output::remove_temporaries();
            std::process::exit(130);
        }
        token.request();
    });
}
