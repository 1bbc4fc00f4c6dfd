//! H-infinity tuning of the PPF controller.
//!
//! | module | what |
//! |---|---|
//! | [`design`] | everything above for one gain, normalised and dimensional (`nppf tune`) |
//! | [`lppf`] | the fixed-point method for the linear controller, eq. (7)-(20) |
//! | [`minimax`] | the exact minimax (H-infinity) tuning of the linear controller |
//! | [`nppf`] | the cubic coefficient beta of the nonlinear controller, eq. (21)-(37) |
//! | [`forcing`] | beta depending on delta (beyond the paper): the full HB minimax, isolas included |

pub mod design;
pub mod forcing;
pub mod lppf;
pub mod minimax;
pub mod nppf;
