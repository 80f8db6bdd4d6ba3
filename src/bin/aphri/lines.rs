//! Input lines of the JSON-lines subcommands (`aphri control --stdio`,
//! `aphri inspect`): read as bytes with a length cap, then checked for UTF-8,
//! so that every line, good or bad, can be answered and the next one read.

use std::fmt;
use std::io::{self, BufRead};

use serde_json::{Value, json};

/// The longest line accepted, in bytes without the line end. A longer line
/// is read no further than this (the rest is discarded up to its `\n`) and
/// answered with [`LineError::TooLong`].
pub const MAX_LINE_BYTES: usize = 1 << 20;

/// Why a line is not a request.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum LineError {
    /// Empty or only whitespace.
    Blank,
    /// Longer than [`MAX_LINE_BYTES`].
    TooLong,
    /// Not UTF-8: the first bad byte is at this 0-based offset.
    NotUtf8 { byte: usize },
}

impl fmt::Display for LineError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Blank => write!(f, "blank line, expected one JSON object"),
            Self::TooLong => write!(f, "line longer than {MAX_LINE_BYTES} bytes"),
            Self::NotUtf8 { byte } => write!(f, "not UTF-8 (bad byte at offset {byte})"),
        }
    }
}

/// Reads lines one at a time into one reused buffer, numbering them from 1.
pub struct LineReader<R> {
    input: R,
    buffer: Vec<u8>,
    number: usize,
}

impl<R: BufRead> LineReader<R> {
    /// A reader of `input`.
    pub fn new(input: R) -> Self {
        Self {
            input,
            buffer: Vec::new(),
            number: 0,
        }
    }

    /// The next line's number and its text (without `\n` or `\r\n`), or
    /// why it cannot be a request; `None` at the end of the input. An `Err`
    /// is a failure to read the input itself.
    pub fn next_line(&mut self) -> io::Result<Option<(usize, Result<&str, LineError>)>> {
        self.buffer.clear();
        let cap = MAX_LINE_BYTES as u64 + 1;
        let n = io::Read::take(&mut self.input, cap).read_until(b'\n', &mut self.buffer)?;
        if n == 0 {
            return Ok(None);
        }
        self.number += 1;
        if self.buffer.last() == Some(&b'\n') {
            self.buffer.pop();
            if self.buffer.last() == Some(&b'\r') {
                self.buffer.pop();
            }
        } else if self.buffer.len() > MAX_LINE_BYTES {
            self.discard_rest()?;
            return Ok(Some((self.number, Err(LineError::TooLong))));
        }
        let line = match std::str::from_utf8(&self.buffer) {
            Ok(text) if text.trim().is_empty() => Err(LineError::Blank),
            Ok(text) => Ok(text),
            Err(e) => Err(LineError::NotUtf8 {
                byte: e.valid_up_to(),
            }),
        };
        Ok(Some((self.number, line)))
    }

    /// Skips the input up to and including the next `\n` (or to its end).
    fn discard_rest(&mut self) -> io::Result<()> {
        loop {
            let chunk = self.input.fill_buf()?;
            if chunk.is_empty() {
                return Ok(());
            }
            match chunk.iter().position(|&b| b == b'\n') {
                Some(i) => {
                    self.input.consume(i + 1);
                    return Ok(());
                }
                None => {
                    let n = chunk.len();
                    self.input.consume(n);
                }
            }
        }
    }
}

/// The answer to a bad line: `{"error": "line N: what", "line": N}`.
pub fn error_answer(number: usize, what: &dyn fmt::Display) -> Value {
    json!({ "error": format!("line {number}: {what}"), "line": number })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn all(input: &[u8]) -> Vec<(usize, Result<String, LineError>)> {
        let mut reader = LineReader::new(input);
        let mut lines = Vec::new();
        while let Some((n, line)) = reader.next_line().unwrap() {
            lines.push((n, line.map(str::to_owned)));
        }
        lines
    }

    #[test]
    fn every_line_is_returned_once_with_its_number() {
        let mut input = b"a\n\n  \r\nb\r\n\xff\xfe\n".to_vec();
        input.extend(std::iter::repeat_n(b'x', MAX_LINE_BYTES + 1));
        input.extend(b"\n");
        input.extend(std::iter::repeat_n(b'y', MAX_LINE_BYTES));
        input.extend(b"\nlast");
        let lines = all(&input);
        let kinds: Vec<_> = lines
            .iter()
            .map(|(n, l)| (*n, l.as_ref().map(|s| s.len()).map_err(Clone::clone)))
            .collect();
        assert_eq!(
            kinds,
            [
                (1, Ok(1)),
                (2, Err(LineError::Blank)),
                (3, Err(LineError::Blank)),
                (4, Ok(1)),
                (5, Err(LineError::NotUtf8 { byte: 0 })),
                (6, Err(LineError::TooLong)),
                (7, Ok(MAX_LINE_BYTES)),
                (8, Ok(4)),
            ]
        );
        assert_eq!(lines[3].1.as_deref(), Ok("b"), "\\r\\n ends a line");
    }

    #[test]
    fn an_over_long_last_line_ends_the_input() {
        let input = vec![b'z'; 3 * MAX_LINE_BYTES];
        assert_eq!(all(&input), [(1, Err(LineError::TooLong))]);
    }
}
