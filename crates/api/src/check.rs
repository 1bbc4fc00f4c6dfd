//! Checks every command shares: flags that have no effect in a run, and how finely the
//! isola search probes a range.

use anyhow::Result;

/// Refuses flags that have no effect in this run: `flags` are the given flags that the
/// chosen options ignore, `why` says which option makes them unused (e.g. "without
/// --system"). Every command refuses such combinations the same way.
pub fn refuse_ignored(flags: &[&str], why: &str) -> Result<()> {
    match flags {
        [] => Ok(()),
        [one] => anyhow::bail!("{one}: has no effect {why}; drop it"),
        many => anyhow::bail!("{}: have no effect {why}; drop them", many.join(", ")),
    }
}

/// Widest spacing of the isola search's probe frequencies (in Ω) below which isolas as
/// narrow as the paper's are resolved.
const PROBE_SPACING: f64 = 0.05;

/// Warns (in the call's result) when `probes` frequencies over `omega` are too sparse to resolve an
/// isola as narrow as the paper's (spacing above `PROBE_SPACING`).
pub fn warn_isola_resolution(omega: [f64; 2], probes: usize) {
    let spacing = (omega[1] - omega[0]).abs() / (probes + 1) as f64;
    if spacing > PROBE_SPACING {
        crate::warn!(
            "warning: the isola search probes every {spacing:.3} in Omega over this range; an isola \
             narrower than that is missed (narrow the --omega range)"
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ignored_flags_are_named() {
        assert!(refuse_ignored(&[], "").is_ok());
        let e = refuse_ignored(&["--scale"], "without --system").unwrap_err();
        assert_eq!(
            e.to_string(),
            "--scale: has no effect without --system; drop it"
        );
        let e = refuse_ignored(&["--g", "--mu"], "with --system").unwrap_err();
        assert!(e.to_string().starts_with("--g, --mu: have no effect"));
    }
}
