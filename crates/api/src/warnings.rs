//! Warnings of a library call, collected for its result instead of printed: the library's
//! code calls [`warn`] (or the [`crate::warn!`] macro) and `crate::progress::run`
//! returns what the call collected.

use std::cell::RefCell;

thread_local! {
    static COLLECTED: RefCell<Vec<Vec<String>>> = const { RefCell::new(Vec::new()) };
}

/// Adds a warning to the current call's list (a leading `warning: ` is dropped: the front
/// end says how it shows warnings). Outside a call the warning has nowhere to go and is
/// dropped; every public function of the library runs inside one.
#[doc(hidden)]
pub fn warn(message: String) {
    let text = message
        .strip_prefix("warning: ")
        .map_or(message.clone(), str::to_string);
    COLLECTED.with(|c| {
        if let Some(list) = c.borrow_mut().last_mut() {
            if !list.contains(&text) {
                list.push(text);
            }
        }
    });
}

/// Runs `f`, returning its value and the warnings it gave (the library's calls do this
/// themselves; a front end uses it around parts of the library it calls directly).
pub fn collect<T>(f: impl FnOnce() -> T) -> (T, Vec<String>) {
    struct Pop;
    impl Drop for Pop {
        fn drop(&mut self) {
            COLLECTED.with(|c| c.borrow_mut().pop());
        }
    }
    COLLECTED.with(|c| c.borrow_mut().push(Vec::new()));
    let pop = Pop;
    let value = f();
    let list = COLLECTED.with(|c| c.borrow_mut().last_mut().map(std::mem::take));
    drop(pop);
    (value, list.unwrap_or_default())
}

/// A warning for the current call's result: `warn!("--beta {}: ...", num(b))`.
#[macro_export]
macro_rules! warn {
    ($($t:tt)*) => {
        $crate::warnings::warn(format!($($t)*))
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn warnings_belong_to_the_call_that_gave_them() {
        let (((), inner), outer) = collect(|| {
            warn("warning: outer".into());
            let inner = collect(|| warn("inner".into()));
            warn("outer".into());
            inner
        });
        assert_eq!(inner, ["inner"]);
        assert_eq!(outer, ["outer"], "a repeated warning is given once");
    }
}
