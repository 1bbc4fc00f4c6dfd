//! The Matrix Market reader (`nppf_engine::matrix_market::parse`): any text is accepted or
//! refused naming the line, never a panic or an abort (a size line of 10^9 rows is refused
//! before anything is allocated), and accepted entries lie inside the declared size.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(c) = nppf_engine::matrix_market::parse(text) {
            assert!(c.rows <= nppf_engine::matrix_market::MAX_DIM);
            assert!(c
                .entries
                .iter()
                .all(|&(i, j, v)| i < c.rows && j < c.cols && v.is_finite()));
        }
    }
});
