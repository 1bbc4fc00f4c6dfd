//! The design file (`nppf_ppf::config::parse`): any text is accepted or refused with a
//! one-line message, never a panic, and an accepted design has finite, positive data.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        match nppf_ppf::config::parse(text) {
            Ok(setup) => {
                let p = &setup.plant;
                assert!(p.m1 > 0.0 && p.k_t() > 0.0 && p.k3 > 0.0 && p.m1.is_finite());
                assert!(setup.excitation.levels.iter().all(|f| f.is_finite() && *f > 0.0));
            }
            Err(e) => assert!(!e.to_string().contains('\n') || text.contains('\n')),
        }
    }
});
