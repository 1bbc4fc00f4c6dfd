//! Numbers in messages and tables: about six significant digits ([`num`]), and long
//! numbers in an engine's message shortened ([`short_numbers`]).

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

/// `text` with every number written out in more than 16 characters (`{}` of an `f64`
/// prints 1e300 as 301 digits) replaced by [`num`]'s short form.
pub fn short_numbers(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(start) = rest.find(|c: char| c.is_ascii_digit()) {
        let (before, from) = rest.split_at(start);
        let len = from
            .find(|c: char| !(c.is_ascii_digit() || c == '.'))
            .unwrap_or(from.len());
        let token = from[..len].trim_end_matches('.');
        out.push_str(before);
        match token.parse::<f64>() {
            Ok(x) if token.len() > 16 => out.push_str(&num(x)),
            _ => out.push_str(token),
        }
        rest = &from[token.len()..];
    }
    out.push_str(rest);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn six_significant_digits_and_short_messages() {
        assert_eq!(num(1.0), "1");
        assert_eq!(num(0.0123456789), "0.0123457");
        assert_eq!(num(123456.7), "1.23457e5");
        assert_eq!(num(-2.5e-7), "-2.50000e-7");
        let long = format!("got {} here", 1e300);
        assert_eq!(short_numbers(&long), "got 1.00000e300 here");
        assert_eq!(short_numbers("row 12 of 3.25"), "row 12 of 3.25");
    }
}
