//! A CSV table read by column name: the run CSV and the sweep table are plain comma-separated
//! text without quoting (the writers replace commas inside values), so a split suffices.

use crate::PlotError;
use std::path::Path;

/// A CSV file's header and rows, every field as text.
pub struct Table {
    pub path: String,
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// Reads `path`; an unreadable or empty file, or a row of another width, is bad input.
    pub fn read(path: &Path) -> Result<Table, PlotError> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| PlotError::Input(format!("{name}: cannot read the CSV file: {e}")))?;
        let mut lines = text.lines().filter(|l| !l.trim().is_empty());
        let header: Vec<String> = lines
            .next()
            .ok_or_else(|| PlotError::Input(format!("{name}: empty file, expected a CSV header")))?
            .split(',')
            .map(|s| s.trim().to_owned())
            .collect();
        let mut rows = Vec::new();
        for (i, line) in lines.enumerate() {
            let row: Vec<String> = line.split(',').map(|s| s.trim().to_owned()).collect();
            if row.len() != header.len() {
                return Err(PlotError::Input(format!(
                    "{name}: line {}: {} fields where the header has {}",
                    i + 2,
                    row.len(),
                    header.len()
                )));
            }
            rows.push(row);
        }
        Ok(Table {
            path: name,
            header,
            rows,
        })
    }

    /// The index of column `name`, if the table has it.
    pub fn find(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }

    /// The index of column `name`; its absence means the file is of another schema.
    pub fn require(&self, name: &str, schema: &str) -> Result<usize, PlotError> {
        self.find(name).ok_or_else(|| {
            PlotError::Input(format!(
                "{}: no column {name:?}: expected {schema}",
                self.path
            ))
        })
    }

    /// Column `col` as numbers; an empty field is NaN, anything else that is not a number is
    /// bad input.
    pub fn numbers(&self, col: usize) -> Result<Vec<f64>, PlotError> {
        self.rows
            .iter()
            .enumerate()
            .map(|(i, r)| number(&r[col]).ok_or_else(|| self.not_a_number(i, col)))
            .collect()
    }

    fn not_a_number(&self, row: usize, col: usize) -> PlotError {
        PlotError::Input(format!(
            "{}: line {}: column {} is {:?}, expected a number",
            self.path,
            row + 2,
            self.header[col],
            self.rows[row][col]
        ))
    }
}

/// A field as a number: empty is NaN (a missing value), `true`/`false` are 1/0.
pub fn number(s: &str) -> Option<f64> {
    match s {
        "" => Some(f64::NAN),
        "true" => Some(1.0),
        "false" => Some(0.0),
        _ => s.parse().ok(),
    }
}
