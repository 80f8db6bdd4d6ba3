//! The tests' CSV reader: every CSV the project writes (`log.csv`, the
//! studies' tables), read by the `csv` crate in the project's one dialect
//! (comma-separated, quoted fields, `\n` or `\r\n` line ends), so that a
//! quoted field with a comma, a quote or a line break reads back as written.

use std::path::Path;

/// A CSV as its header and rows of fields; every row as wide as the
/// header.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// The column names.
    pub header: Vec<String>,
    /// The rows, in order.
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// Parses CSV text; `name` names it in messages (a file's path).
    /// Panics, naming the line, on malformed CSV or a row whose width is
    /// not the header's.
    pub fn parse(text: &str, name: &str) -> Self {
        let mut reader = ::csv::ReaderBuilder::new()
            .has_headers(false)
            .from_reader(text.as_bytes());
        let mut records = reader.records();
        let header: Vec<String> = match records.next() {
            Some(Ok(r)) => r.iter().map(str::to_owned).collect(),
            Some(Err(e)) => panic!("{name}: {e}"),
            None => panic!("{name}: empty"),
        };
        let rows = records
            .map(|r| match r {
                Ok(r) => r.iter().map(str::to_owned).collect(),
                Err(e) => panic!("{name}: {e}"),
            })
            .collect();
        Self { header, rows }
    }

    /// Reads and parses the CSV file at `path` (as [`Table::parse`]).
    pub fn read(path: &Path) -> Self {
        let text =
            std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        Self::parse(&text, &path.display().to_string())
    }

    /// The index of the column `name`; panics if there is none.
    pub fn column(&self, name: &str) -> usize {
        self.header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name:?} in {:?}", self.header))
    }

    /// The rows as numbers; panics on a field that is not one (an empty
    /// field included).
    pub fn numbers(&self) -> Vec<Vec<f64>> {
        self.rows
            .iter()
            .enumerate()
            .map(|(i, r)| {
                r.iter()
                    .map(|v| {
                        v.parse()
                            .unwrap_or_else(|_| panic!("row {}: {v:?} is not a number", i + 1))
                    })
                    .collect()
            })
            .collect()
    }
}
