//! Numbers in messages: about six significant digits, whichever crate writes the message.

/// A number with about six significant digits, in scientific notation when very large
/// or small.
pub fn num(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || (1e-3..1e5).contains(&a) {
        let digits = (5 - a.log10().floor().max(-3.0) as i32).max(0) as usize;
        let s = format!("{x:.digits$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        format!("{x:.5e}")
    }
}

#[cfg(test)]
mod tests {
    use super::num;

    #[test]
    fn six_significant_digits() {
        assert_eq!(num(1.0), "1");
        assert_eq!(num(0.0123456789), "0.0123457");
        assert_eq!(num(123456.7), "1.23457e5");
        assert_eq!(num(-2.5e-7), "-2.50000e-7");
        assert_eq!(num(1347362.9596942584), "1.34736e6");
    }
}
