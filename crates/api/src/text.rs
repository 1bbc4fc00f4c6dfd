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

/// Longest word a message echoes whole: a value pasted into a key (a 5 MB string, a
/// matrix on one line) is cut to its start and its length.
const LONGEST_WORD: usize = 120;

/// `text` as a message prints it: long numbers shortened ([`short_numbers`]) and any word
/// (a run without whitespace) longer than 120 characters cut to its first 40 and its
/// length, so that a message stays a line whatever value it echoes.
pub fn short_message(text: &str) -> String {
    let text = short_numbers(text);
    let mut out = String::with_capacity(text.len().min(4096));
    let mut rest = text.as_str();
    while !rest.is_empty() {
        let end = rest.find(char::is_whitespace).unwrap_or(rest.len());
        let (word, after) = rest.split_at(end);
        let chars = word.chars().count();
        if chars > LONGEST_WORD {
            out.extend(word.chars().take(40));
            out.push_str(&format!("... ({chars} characters)"));
        } else {
            out.push_str(word);
        }
        let space = after
            .find(|c: char| !c.is_whitespace())
            .unwrap_or(after.len());
        out.push_str(&after[..space]);
        rest = &after[space..];
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_long_echoed_value_is_cut() {
        let huge = "x".repeat(5_000_000);
        let m = short_message(&format!(
            "solver: unknown variant `{huge}`, expected one of `full`"
        ));
        assert!(
            m.starts_with("solver: unknown variant `xxxx"),
            "{}",
            &m[..60]
        );
        assert!(
            m.ends_with("... (5000003 characters) expected one of `full`"),
            "{m}"
        );
        assert!(m.len() < 200);
        assert_eq!(short_message("a  b\tc"), "a  b\tc");
    }

    #[test]
    fn long_numbers_are_shortened() {
        let long = format!("got {} here", 1e300);
        assert_eq!(short_numbers(&long), "got 1.00000e300 here");
        assert_eq!(short_numbers("row 12 of 3.25"), "row 12 of 3.25");
    }
}
