//! Delimited text as data loggers and spreadsheets write it, shared by every file reader of
//! sim-core (experiments in [`crate::identify::data`], acceleration profiles in
//! [`crate::accelerometer`]).
//!
//! - A UTF-8 byte-order mark at the start is skipped ([`strip_bom`]).
//! - Lines end in LF or CRLF ([`lines`] numbers them from 1).
//! - The separator is comma, semicolon or tab, detected from one line ([`Separator::detect`]):
//!   a semicolon wins over a tab, a tab over a comma, so `0,5;1,2` is semicolon-separated.
//! - With a semicolon or tab separator a decimal comma is accepted (`0,01` = 0.01); with a
//!   comma separator it cannot be told from a separator and is not.
//! - Fields are trimmed; a field in double quotes may contain the separator, and `""` inside
//!   quotes is one quote.
//!
//! Splitting is done here rather than by a general CSV reader because numeric logger files are
//! large (a 10 MB file has ~300k rows) and this runs in a Web Worker: one pass over each line,
//! no allocation per field in the unquoted case.

use serde::{Deserialize, Serialize};

/// The field separator of a file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Separator {
    /// `,`
    Comma,
    /// `;`
    Semicolon,
    /// A tab.
    Tab,
}

impl Separator {
    /// The separator of `line`: semicolon if it has one, else tab if it has one, else comma.
    pub fn detect(line: &str) -> Self {
        if line.contains(';') {
            Separator::Semicolon
        } else if line.contains('\t') {
            Separator::Tab
        } else {
            Separator::Comma
        }
    }

    /// The separator character.
    pub fn char(self) -> char {
        match self {
            Separator::Comma => ',',
            Separator::Semicolon => ';',
            Separator::Tab => '\t',
        }
    }

    /// Its name in a sentence: "comma", "semicolon", "tab".
    pub fn name(self) -> &'static str {
        match self {
            Separator::Comma => "comma",
            Separator::Semicolon => "semicolon",
            Separator::Tab => "tab",
        }
    }

    /// True when a decimal comma can be told from this separator (semicolon, tab).
    pub fn allows_decimal_comma(self) -> bool {
        !matches!(self, Separator::Comma)
    }
}

/// The text without a leading UTF-8 byte-order mark, and whether there was one.
pub fn strip_bom(text: &str) -> (&str, bool) {
    match text.strip_prefix('\u{feff}') {
        Some(rest) => (rest, true),
        None => (text, false),
    }
}

/// The lines of `text` with their 1-based numbers, LF or CRLF line ends removed.
pub fn lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.lines().enumerate().map(|(k, l)| (k + 1, l))
}

/// True when `text` has a CRLF line end.
pub fn has_crlf(text: &str) -> bool {
    text.contains("\r\n")
}

/// Splits `line` at `sep` into `out` (cleared first), each field trimmed and unquoted.
/// Returns `Err` with a message for an unterminated quote.
pub fn split_fields<'a>(
    line: &'a str,
    sep: Separator,
    out: &mut Vec<std::borrow::Cow<'a, str>>,
) -> Result<(), String> {
    out.clear();
    let sep = sep.char();
    if !line.contains('"') {
        out.extend(
            line.split(sep)
                .map(|f| std::borrow::Cow::Borrowed(f.trim())),
        );
        return Ok(());
    }
    // Quoted fields: a field whose first non-blank character is a quote runs to the closing
    // quote; "" inside is a literal quote.
    let mut chars = line.char_indices().peekable();
    loop {
        while let Some(&(_, c)) = chars.peek() {
            if c != sep && c.is_whitespace() {
                chars.next();
            } else {
                break;
            }
        }
        match chars.peek() {
            Some(&(_, '"')) => {
                chars.next();
                let mut field = String::new();
                let mut closed = false;
                while let Some((_, c)) = chars.next() {
                    if c == '"' {
                        if matches!(chars.peek(), Some(&(_, '"'))) {
                            chars.next();
                            field.push('"');
                        } else {
                            closed = true;
                            break;
                        }
                    } else {
                        field.push(c);
                    }
                }
                if !closed {
                    return Err("a quote is not closed".into());
                }
                // Only blanks may follow the closing quote before the separator.
                let mut ended = true;
                for (_, c) in chars.by_ref() {
                    if c == sep {
                        ended = false;
                        break;
                    }
                    if !c.is_whitespace() {
                        return Err("text after a closing quote".into());
                    }
                }
                out.push(std::borrow::Cow::Owned(field.trim().to_string()));
                if ended {
                    return Ok(());
                }
            }
            Some(&(start, _)) => {
                let mut end = line.len();
                let mut ended = true;
                for (i, c) in chars.by_ref() {
                    if c == sep {
                        end = i;
                        ended = false;
                        break;
                    }
                }
                out.push(std::borrow::Cow::Borrowed(line[start..end].trim()));
                if ended {
                    return Ok(());
                }
            }
            None => {
                out.push(std::borrow::Cow::Borrowed(""));
                return Ok(());
            }
        }
    }
}

/// Parses one numeric field. With `decimal_comma` allowed a single `,` is read as the decimal
/// point; `used_comma` is set when one was. Returns `None` for anything that is not a number
/// (thousands separators such as `1.234,5` included).
pub fn parse_number(field: &str, decimal_comma: bool, used_comma: &mut bool) -> Option<f64> {
    if let Ok(v) = field.parse::<f64>() {
        return Some(v);
    }
    if !decimal_comma || !field.contains(',') {
        return None;
    }
    // A decimal comma: the field with ',' read as '.', refusing anything with both or several.
    if field.contains('.') || field.matches(',').count() != 1 {
        return None;
    }
    let mut buf = [0u8; 64];
    let bytes = field.as_bytes();
    if bytes.len() > buf.len() {
        return field.replace(',', ".").parse::<f64>().ok().inspect(|_| {
            *used_comma = true;
        });
    }
    for (b, &c) in buf.iter_mut().zip(bytes) {
        *b = if c == b',' { b'.' } else { c };
    }
    let s = std::str::from_utf8(&buf[..bytes.len()]).ok()?;
    let v = s.parse::<f64>().ok()?;
    *used_comma = true;
    Some(v)
}

/// A value with `sig` significant digits for a sentence (trailing zeros trimmed, `−` for minus).
pub fn fmt_sig(v: f64, sig: usize) -> String {
    if !v.is_finite() {
        return v.to_string();
    }
    if v == 0.0 {
        return "0".into();
    }
    let magnitude = v.abs().log10().floor() as i64;
    let decimals = (sig as i64 - 1 - magnitude).clamp(0, 17) as usize;
    let mut s = format!("{v:.decimals$}");
    if s.contains('.') {
        s = s.trim_end_matches('0').trim_end_matches('.').to_string();
    }
    if s == "-0" {
        return "0".into();
    }
    s.replace('-', "−")
}

/// A count with thousands separators: 20000 → "20,000".
pub fn fmt_count(n: usize) -> String {
    let digits = n.to_string();
    let mut out = String::with_capacity(digits.len() + digits.len() / 3);
    for (k, c) in digits.chars().enumerate() {
        if k > 0 && (digits.len() - k).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

/// A duration for a sentence: µs below 1 ms, else seconds, `sig` significant digits.
pub fn fmt_seconds(v: f64, sig: usize) -> String {
    if v != 0.0 && v.abs() < 1e-3 {
        format!("{} µs", fmt_sig(v * 1e6, sig))
    } else {
        format!("{} s", fmt_sig(v, sig))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::borrow::Cow;

    fn split(line: &str, sep: Separator) -> Result<Vec<String>, String> {
        let mut v: Vec<Cow<str>> = Vec::new();
        split_fields(line, sep, &mut v)?;
        Ok(v.into_iter().map(|c| c.into_owned()).collect())
    }

    #[test]
    fn separators_are_detected_semicolon_first() {
        assert_eq!(Separator::detect("time_s,x_mm"), Separator::Comma);
        assert_eq!(Separator::detect("time_s;x_mm"), Separator::Semicolon);
        assert_eq!(Separator::detect("0,5;1,2"), Separator::Semicolon);
        assert_eq!(Separator::detect("0,5\t1,2"), Separator::Tab);
        assert_eq!(Separator::detect("time_s"), Separator::Comma);
    }

    #[test]
    fn fields_are_trimmed_and_unquoted() {
        assert_eq!(
            split(" a , b ,c", Separator::Comma).unwrap(),
            ["a", "b", "c"]
        );
        assert_eq!(split("a;;b", Separator::Semicolon).unwrap(), ["a", "", "b"]);
        assert_eq!(split("a\tb", Separator::Tab).unwrap(), ["a", "b"]);
        assert_eq!(
            split("\"time_s\", \"x,mm\" ,\"a\"\"b\"", Separator::Comma).unwrap(),
            ["time_s", "x,mm", "a\"b"]
        );
        assert_eq!(
            split("\"0,5\";1,5", Separator::Semicolon).unwrap(),
            ["0,5", "1,5"]
        );
        assert_eq!(split("a,\"b\"", Separator::Comma).unwrap(), ["a", "b"]);
        assert_eq!(split("\"b\",", Separator::Comma).unwrap(), ["b", ""]);
        assert!(split("\"open", Separator::Comma).is_err());
        assert!(split("\"a\"b,c", Separator::Comma).is_err());
    }

    #[test]
    fn numbers_with_decimal_commas_and_refusals() {
        let mut used = false;
        assert_eq!(parse_number("0.01", true, &mut used), Some(0.01));
        assert!(!used);
        assert_eq!(parse_number("0,01", false, &mut used), None);
        assert_eq!(parse_number("-1,5e-3", true, &mut used), Some(-1.5e-3));
        assert!(used);
        assert_eq!(parse_number("1.234,5", true, &mut used), None);
        assert_eq!(parse_number("1,2,3", true, &mut used), None);
        assert_eq!(parse_number("abc", true, &mut used), None);
        let long = format!("0,{}", "1".repeat(80));
        assert!(parse_number(&long, true, &mut used).is_some());
    }

    #[test]
    fn sentences_format_numbers() {
        assert_eq!(fmt_sig(-1000.0, 4), "−1000");
        assert_eq!(fmt_sig(0.0100000023, 4), "0.01");
        assert_eq!(fmt_sig(0.4123, 2), "0.41");
        assert_eq!(fmt_count(20000), "20,000");
        assert_eq!(fmt_count(300), "300");
        assert_eq!(fmt_count(1_234_567), "1,234,567");
        assert_eq!(fmt_seconds(2e-5, 3), "20 µs");
        assert_eq!(fmt_seconds(0.05, 3), "0.05 s");
        assert_eq!(strip_bom("\u{feff}a"), ("a", true));
        assert_eq!(strip_bom("a"), ("a", false));
    }
}
