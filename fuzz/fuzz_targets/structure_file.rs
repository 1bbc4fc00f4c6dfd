//! The structure file (`nppf_structure::file::parse`, beam or matrices): any text is
//! accepted or refused in one line, never a panic, and an accepted structure has finite
//! modes within the dense budget.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        match nppf_structure::file::parse(text, std::path::Path::new(".")) {
            Ok(s) => {
                assert!(s.dofs() > 0 && s.dofs() <= nppf_structure::file::MAX_DOFS);
                assert!(s.modes.omega.iter().all(|w| w.is_finite()));
            }
            Err(e) => assert_eq!(e.to_string().lines().count(), 1),
        }
    }
});
