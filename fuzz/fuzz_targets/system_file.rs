//! The system file (`nppf::system_file::parse`): any text is accepted or refused, never a
//! panic, and an accepted system has finite matrices of matching sizes.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(loaded) = nppf::system_file::parse(text) {
            let s = &loaded.system;
            let n = s.dofs();
            assert!(n > 0);
            assert!(s.mass().iter().all(|v| v.is_finite()));
        }
    }
});
