//! Numbers in messages and tables: about six significant digits ([`num`]), and long
//! numbers in an engine's message shortened ([`short_numbers`]).

pub use nppf_engine::text::num;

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
    fn long_numbers_are_shortened() {
        let long = format!("got {} here", 1e300);
        assert_eq!(short_numbers(&long), "got 1.00000e300 here");
        assert_eq!(short_numbers("row 12 of 3.25"), "row 12 of 3.25");
    }
}
