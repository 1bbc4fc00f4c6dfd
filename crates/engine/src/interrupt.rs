//! Stopping a long computation from outside it (Ctrl-C in Python, a stale request of the
//! design page): an [`Interrupt`] token, installed for the current thread by
//! [`Interrupt::scope`] and polled by the engine's loops through [`check`] (every
//! continuation step, every point's stability, every block of time steps), which then
//! return [`EngineError::Interrupted`].
//!
//! The token is ambient rather than an option so that every solver, and every crate above
//! the engine, stops without a parameter threaded through each call. Parallel code carries
//! it into its workers: `let token = interrupt::current();` before the parallel loop and
//! `interrupt::within(&token, || ...)` inside it. Without a token installed, [`check`] is
//! one thread-local read and never fails.

use std::cell::RefCell;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use crate::EngineError;

/// A request to stop, shared by the computation and whoever may ask it to stop; cheap to
/// clone (one `Arc`).
#[derive(Debug, Clone, Default)]
pub struct Interrupt(Arc<AtomicBool>);

impl Interrupt {
    /// A token nobody has requested yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Asks every computation running under this token to stop at its next check.
    pub fn request(&self) {
        self.0.store(true, Ordering::Relaxed);
    }

    /// Whether [`Interrupt::request`] was called.
    pub fn is_requested(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }

    /// Runs `f` with this token installed for the current thread (the one installed before
    /// is restored afterwards, also when `f` panics).
    pub fn scope<T>(&self, f: impl FnOnce() -> T) -> T {
        within(&Some(self.clone()), f)
    }
}

thread_local! {
    static CURRENT: RefCell<Option<Interrupt>> = const { RefCell::new(None) };
}

/// The token installed for the current thread, to carry into worker threads.
pub fn current() -> Option<Interrupt> {
    CURRENT.with(|c| c.borrow().clone())
}

/// Runs `f` with `token` installed for the current thread (none: no token); the previous
/// one is restored afterwards.
pub fn within<T>(token: &Option<Interrupt>, f: impl FnOnce() -> T) -> T {
    struct Restore(Option<Interrupt>);
    impl Drop for Restore {
        fn drop(&mut self) {
            let previous = self.0.take();
            CURRENT.with(|c| *c.borrow_mut() = previous);
        }
    }
    let previous = CURRENT.with(|c| std::mem::replace(&mut *c.borrow_mut(), token.clone()));
    let _restore = Restore(previous);
    f()
}

/// Whether the current thread's token (if any) was requested.
pub fn requested() -> bool {
    CURRENT.with(|c| c.borrow().as_ref().is_some_and(Interrupt::is_requested))
}

/// `Err(EngineError::Interrupted)` once the current thread's token was requested.
pub fn check() -> Result<(), EngineError> {
    if requested() {
        Err(EngineError::Interrupted)
    } else {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_requested_token_fails_the_check_only_where_installed() {
        assert!(check().is_ok());
        let token = Interrupt::new();
        token.scope(|| assert!(check().is_ok()));
        token.request();
        token.scope(|| {
            assert_eq!(check(), Err(EngineError::Interrupted));
            // A nested scope without a token hides it; leaving restores it.
            within(&None, || assert!(check().is_ok()));
            assert!(requested());
        });
        assert!(check().is_ok(), "the token is gone after its scope");
    }

    #[test]
    fn workers_see_the_token_they_are_given() {
        let token = Interrupt::new();
        token.request();
        token.scope(|| {
            let carried = current();
            std::thread::scope(|s| {
                s.spawn(|| assert!(check().is_ok(), "a new thread has no token"));
                s.spawn(|| within(&carried, || assert!(check().is_err())));
            });
        });
    }
}
