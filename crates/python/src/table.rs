//! A run's trace as columns: the run CSV (`ballplate_record::csv::csv_text`, the bytes `--csv`
//! writes) read back column by column, so the table holds exactly the CSV's columns, units and
//! numbers (the CSV prints each f64 as the shortest text that reads back to the same value).

use ballplate_lab::trace::{CSV_HEADER, FAULT_COLUMN, TraceRow};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// One column: numbers (an empty field, a missing value, is NaN) or text.
enum Column {
    Numbers(Vec<f64>),
    Text(Vec<String>),
}

/// The trace's columns in CSV order as a dict {name: NumPy float64 array | list of str}.
pub fn columns<'py>(py: Python<'py>, rows: &[TraceRow]) -> PyResult<Bound<'py, PyDict>> {
    let text = ballplate_record::csv::csv_text(rows);
    let names: Vec<&str> = CSV_HEADER.split(',').collect();
    let mut cols: Vec<Column> = names
        .iter()
        .map(|n| {
            if *n == FAULT_COLUMN {
                Column::Text(Vec::with_capacity(rows.len()))
            } else {
                Column::Numbers(Vec::with_capacity(rows.len()))
            }
        })
        .collect();
    for line in text.lines().skip(1) {
        for (col, field) in cols.iter_mut().zip(line.split(',')) {
            match col {
                Column::Text(v) => v.push(field.to_string()),
                Column::Numbers(v) => v.push(if field.is_empty() {
                    f64::NAN
                } else {
                    field.parse().unwrap_or(f64::NAN)
                }),
            }
        }
    }
    let out = PyDict::new(py);
    for (name, col) in names.iter().zip(cols) {
        match col {
            Column::Numbers(v) => out.set_item(name, PyArray1::from_vec(py, v))?,
            Column::Text(v) => out.set_item(name, PyList::new(py, v)?)?,
        }
    }
    Ok(out)
}
