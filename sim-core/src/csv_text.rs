//! Delimited text as data loggers and spreadsheets write it, shared by every file reader of
//! sim-core (experiments in [`crate::identify::data`], acceleration profiles in
//! [`crate::instrument::accelerometer`]).
//!
//! - A UTF-8 byte-order mark at the start is skipped ([`strip_bom`]).
//! - Lines end in LF or CRLF; [`Records`] numbers them from 1 as an editor does.
//! - Blank lines and lines whose first non-blank character is `#` are skipped; the comments are
//!   handed to the caller ([`Item::Comment`]) wherever they are.
//! - The separator is comma, semicolon or tab, detected from the first line that is neither
//!   blank nor a comment ([`Separator::detect`]): a semicolon wins over a tab, a tab over a
//!   comma, so `0,5;1,2` is semicolon-separated.
//! - With a semicolon or tab separator a decimal comma is accepted (`0,01` = 0.01); with a
//!   comma separator it cannot be told from a separator and is not ([`parse_number`]).
//! - Lines and fields are trimmed; a field in double quotes (blanks before the opening quote
//!   allowed) may contain the separator, `""` inside quotes is one quote, and a quote must
//!   close on its line with only blanks after it.
//!
//! The records are read by the [`csv`] crate, over the whole text with one reused record (no
//! allocation per row or field). What it reads differently from the rules above is checked on
//! the few lines that need it: lines starting or ending in blanks (blank and indented comment
//! lines, tabs trimmed from a tab-separated line), and, in a text with a double quote at all,
//! the lines with a quote (the crate accepts an unclosed quote, text after a closing quote and
//! quoted fields across lines, and reads a quote after a blank as text).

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

/// True when `text` has a CRLF line end.
pub fn has_crlf(text: &str) -> bool {
    text.contains("\r\n")
}

/// A line of a text read by [`Records::next`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Item<'a> {
    /// A comment line: the text after its `#`, the line trimmed.
    Comment(&'a str),
    /// A record starting on this line (1-based); its fields are [`Records::fields`].
    Record(usize),
}

/// A line that cannot be read: its number (1-based) and what is wrong with it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LineError {
    /// The line, 1-based.
    pub line: usize,
    /// What is wrong, e.g. "a quote is not closed".
    pub message: String,
}

/// The records of a text (without its byte-order mark, see [`strip_bom`]), read by the csv
/// crate with the separator of the first line that is neither blank nor a comment.
///
/// ```
/// use sim_core::csv_text::{Item, Records, Separator};
/// let mut r = Records::new("# name: run\ntime_s;x_mm\n0;1,5\n");
/// assert_eq!(r.next(), Some(Ok(Item::Comment(" name: run"))));
/// assert_eq!(r.next(), Some(Ok(Item::Record(2))));
/// assert_eq!(r.separator(), Some(Separator::Semicolon));
/// assert_eq!(r.next(), Some(Ok(Item::Record(3))));
/// assert_eq!(r.fields().collect::<Vec<_>>(), ["0", "1,5"]);
/// assert_eq!(r.next(), None);
/// ```
pub struct Records<'a> {
    text: &'a str,
    separator: Option<Separator>,
    quotes: bool,
    /// Reads `text[base..]`, whose first line is `base_line`.
    reader: Option<csv::Reader<&'a [u8]>>,
    base: usize,
    base_line: usize,
    /// The byte and the line where the next record or skipped line starts.
    at: usize,
    line: usize,
    record: csv::StringRecord,
    /// The record's first line read again on its own, when `record` is not what it says.
    alone: csv::StringRecord,
    use_alone: bool,
    /// Fields of a tab-separated line that are blanks trimmed from its start and end.
    front: usize,
    back: usize,
}

impl<'a> Records<'a> {
    /// A reader of `text`, positioned before its first line.
    pub fn new(text: &'a str) -> Self {
        Self {
            text,
            separator: None,
            quotes: text.contains('"'),
            reader: None,
            base: 0,
            base_line: 1,
            at: 0,
            line: 1,
            record: csv::StringRecord::new(),
            alone: csv::StringRecord::new(),
            use_alone: false,
            front: 0,
            back: 0,
        }
    }

    /// The separator, once the first record has been read.
    pub fn separator(&self) -> Option<Separator> {
        self.separator
    }

    /// The fields of the record last read, trimmed.
    pub fn fields(&self) -> Fields<'_> {
        let record = if self.use_alone {
            &self.alone
        } else {
            &self.record
        };
        Fields {
            record,
            next: self.front,
            end: record.len().saturating_sub(self.back).max(self.front),
        }
    }

    /// Reads on from byte `at`, the start of line `line`.
    fn restart(&mut self, at: usize, line: usize) {
        let sep = self.separator.unwrap_or(Separator::Comma);
        self.reader = Some(csv_reader(sep, &self.text.as_bytes()[at..]));
        (self.base, self.base_line, self.at, self.line) = (at, line, at, line);
    }
}

impl<'a> Iterator for Records<'a> {
    type Item = Result<Item<'a>, LineError>;

    /// The next comment line or record; blank lines are skipped. `None` at the end of the text.
    fn next(&mut self) -> Option<Result<Item<'a>, LineError>> {
        let text = self.text;
        let bytes = text.as_bytes();
        loop {
            let Some(sep) = self.separator else {
                // Before the first record: blank lines and comments, then the line whose
                // separator is that of the file.
                if self.at >= text.len() {
                    return None;
                }
                let (first, next) = line_at(text, self.at);
                let trimmed = first.trim();
                if trimmed.is_empty() || trimmed.starts_with('#') {
                    self.at = next;
                    self.line += 1;
                    match trimmed.strip_prefix('#') {
                        Some(comment) => return Some(Ok(Item::Comment(comment))),
                        None => continue,
                    }
                }
                self.separator = Some(Separator::detect(trimmed));
                self.restart(self.at, self.line);
                continue;
            };
            // The lines the reader skips before a record: empty ones and `#` comments.
            match bytes.get(self.at) {
                None => return None,
                Some(b'\n') => {
                    self.at += 1;
                    self.line += 1;
                    continue;
                }
                Some(b'#') => {
                    let (comment, next) = line_at(text, self.at);
                    self.at = next;
                    self.line += 1;
                    return Some(Ok(Item::Comment(&comment.trim()[1..])));
                }
                Some(_) => {}
            }
            let (start, line) = (self.at, self.line);
            let reader = self.reader.as_mut()?;
            match reader.read_record(&mut self.record) {
                Ok(true) => {}
                Ok(false) => {
                    self.at = text.len();
                    return None;
                }
                Err(e) => {
                    return Some(Err(LineError {
                        line,
                        message: e.to_string(),
                    }))
                }
            }
            let pos = reader.position();
            self.at = self.base + pos.byte() as usize;
            self.line = self.base_line + pos.line() as usize - 1;
            self.use_alone = false;
            self.front = 0;
            self.back = 0;
            let raw = &text[start..self.at];
            let quoted = self.quotes && raw.contains('"');
            if !quoted && !blank_edge(raw) {
                return Some(Ok(Item::Record(line)));
            }
            // A line that starts or ends in blanks, or has a quote.
            let first_end = raw.find('\n').unwrap_or(raw.len());
            let first = &raw[..first_end];
            let across = first_end + 1 < raw.len();
            if across {
                // A quote opened a field the reader ran on past the line: read on from the
                // next line, whatever this one is.
                self.restart(start + first_end + 1, line + 1);
            }
            let trimmed = first.trim();
            if trimmed.is_empty() {
                continue;
            }
            if let Some(comment) = trimmed.strip_prefix('#') {
                return Some(Ok(Item::Comment(comment)));
            }
            let fixed = if quoted {
                match check_quotes(first, sep.char()) {
                    Ok(fixed) => fixed,
                    Err(message) => return Some(Err(LineError { line, message })),
                }
            } else {
                None
            };
            let read = fixed.as_deref().unwrap_or(first);
            if fixed.is_some() || across {
                let mut alone = csv_reader(sep, read.as_bytes());
                match alone.read_record(&mut self.alone) {
                    Ok(_) => self.use_alone = true,
                    Err(e) => {
                        return Some(Err(LineError {
                            line,
                            message: e.to_string(),
                        }))
                    }
                }
            }
            if sep == Separator::Tab {
                // The line is trimmed before it is split: tabs at its ends separate nothing.
                let lead = &read[..read.len() - read.trim_start().len()];
                let trail = &read[read.trim_end().len()..];
                self.front = lead.matches('\t').count();
                self.back = trail.matches('\t').count();
            }
            return Some(Ok(Item::Record(line)));
        }
    }
}

/// The fields of a record, trimmed ([`Records::fields`]).
#[derive(Debug, Clone)]
pub struct Fields<'r> {
    record: &'r csv::StringRecord,
    next: usize,
    end: usize,
}

impl<'r> Iterator for Fields<'r> {
    type Item = &'r str;

    fn next(&mut self) -> Option<&'r str> {
        if self.next >= self.end {
            return None;
        }
        self.next += 1;
        self.record.get(self.next - 1).map(str::trim)
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let n = self.end - self.next;
        (n, Some(n))
    }
}

impl ExactSizeIterator for Fields<'_> {}

/// A csv reader of `input` as [`Records`] reads it: no header, any number of fields, `#`
/// comments, lines ending in `\n` (a `\r` before it is trimmed with the field).
fn csv_reader(sep: Separator, input: &[u8]) -> csv::Reader<&[u8]> {
    csv::ReaderBuilder::new()
        .delimiter(sep.char() as u8)
        .has_headers(false)
        .flexible(true)
        .comment(Some(b'#'))
        .terminator(csv::Terminator::Any(b'\n'))
        .from_reader(input)
}

/// The line starting at byte `at` without its `\n`, and the byte after it.
fn line_at(text: &str, at: usize) -> (&str, usize) {
    match text[at..].find('\n') {
        Some(n) => (&text[at..at + n], at + n + 1),
        None => (&text[at..], text.len()),
    }
}

/// True when the record `raw` (one line, with its `\n`) starts or ends in a blank or a
/// non-ASCII character (which may be a blank), a `\r` before the `\n` aside.
fn blank_edge(raw: &str) -> bool {
    let b = raw.as_bytes();
    let b = b.strip_suffix(b"\n").unwrap_or(b);
    let b = b.strip_suffix(b"\r").unwrap_or(b);
    let odd = |c: &u8| *c >= 0x80 || c.is_ascii_whitespace();
    b.first().is_none_or(odd) || b.last().is_none_or(odd)
}

/// Checks the quotes of `line` as the csv crate does not: a field whose first non-blank
/// character is a quote runs to the closing quote (`""` inside is a quote), which must be on
/// the line and followed by nothing but blanks before the separator. Returns the line without
/// the blanks before its opening quotes when it has any, for the crate reads a quote as one
/// only at the very start of a field.
fn check_quotes(line: &str, sep: char) -> Result<Option<String>, String> {
    let mut cut: Vec<std::ops::Range<usize>> = Vec::new();
    let mut chars = line.char_indices().peekable();
    'fields: loop {
        let start = chars.peek().map_or(line.len(), |&(i, _)| i);
        while chars
            .next_if(|&(_, c)| c != sep && c.is_whitespace())
            .is_some()
        {}
        match chars.next() {
            Some((q, '"')) => {
                if q > start {
                    cut.push(start..q);
                }
                loop {
                    match chars.next() {
                        None => return Err("a quote is not closed".into()),
                        Some((_, '"')) if chars.next_if(|&(_, c)| c == '"').is_none() => break,
                        Some(_) => {}
                    }
                }
                for (_, c) in chars.by_ref() {
                    if c == sep {
                        continue 'fields;
                    }
                    if !c.is_whitespace() {
                        return Err("text after a closing quote".into());
                    }
                }
                break;
            }
            Some((_, c)) if c == sep => {}
            Some(_) => {
                if !chars.by_ref().any(|(_, c)| c == sep) {
                    break;
                }
            }
            None => break,
        }
    }
    if cut.is_empty() {
        return Ok(None);
    }
    let mut fixed = String::with_capacity(line.len());
    let mut from = 0;
    for r in cut {
        fixed.push_str(&line[from..r.start]);
        from = r.end;
    }
    fixed.push_str(&line[from..]);
    Ok(Some(fixed))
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

    /// The fields of a text of one line, whose separator is `sep`.
    fn split(line: &str, sep: Separator) -> Result<Vec<String>, String> {
        let mut r = Records::new(line);
        match r.next() {
            Some(Ok(Item::Record(1))) => {}
            other => return Err(format!("{other:?}")),
        }
        assert_eq!(r.separator(), Some(sep), "{line:?}");
        let fields = r.fields().map(str::to_string).collect();
        assert_eq!(r.next(), None, "{line:?}");
        Ok(fields)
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

    /// The comments and records of `text` up to the first error.
    fn read(text: &str) -> Vec<Result<(usize, Vec<String>), String>> {
        let mut r = Records::new(text);
        let mut out = Vec::new();
        while let Some(item) = r.next() {
            match item {
                Ok(Item::Comment(c)) => out.push(Err(format!("#{c}"))),
                Ok(Item::Record(l)) => out.push(Ok((l, r.fields().map(str::to_string).collect()))),
                Err(e) => {
                    out.push(Err(format!("line {}: {}", e.line, e.message)));
                    break;
                }
            }
        }
        out
    }

    #[test]
    fn lines_are_numbered_trimmed_and_commented_as_written() {
        let rec = |l: usize, f: &[&str]| Ok((l, f.iter().map(|s| s.to_string()).collect()));
        let com = |c: &str| Err(c.to_string());
        // Tabs at the ends of a tab-separated line separate nothing; an indented comment with
        // a quote opening a field ends at its line; blanks and a CR are no line.
        let text = "# name: a\n\ntime\tx\t\n  # indented\t\"quote\n0\t1,5\t\r\n \t \r\n#last";
        assert_eq!(
            read(text),
            [
                com("# name: a"),
                rec(3, &["time", "x"]),
                com("# indented\t\"quote"),
                rec(5, &["0", "1,5"]),
                com("#last"),
            ]
        );
        assert_eq!(
            read("a,b\r\n\r\n \"x,y\" , \"\" \r\n#\r\n1,\"2\n3\"\n4,5\n"),
            [
                rec(1, &["a", "b"]),
                rec(3, &["x,y", ""]),
                com("#"),
                Err("line 5: a quote is not closed".into()),
            ]
        );
        assert_eq!(
            read("a;b\n1;\"x\"y\n"),
            [
                rec(1, &["a", "b"]),
                Err("line 2: text after a closing quote".into())
            ]
        );
        assert_eq!(read(""), []);
        assert_eq!(read("\n  \n# only\n"), [com("# only")]);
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
