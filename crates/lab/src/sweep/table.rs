//! The sweep table: one CSV row per run — `index`, the grid keys, `seed`, `end`, then the
//! metrics — and each run's JSON (`ballplate run --json` with its index and grid values).
//! A run that did not complete keeps its `end` and leaves the metrics empty: numbers of a run
//! cut short would not compare with the rest.

use super::SweepPoint;
use super::journal::Entry;
use crate::run_result::{End, RunResult};
use std::fmt::Write as _;

/// The metric columns, after `index`, the grid keys, `seed` and `end`.
pub const METRICS: [&str; 11] = [
    "ise_x",
    "ise_y",
    "settling_x_avg_s",
    "settling_y_avg_s",
    "overshoot_x_pct",
    "overshoot_y_pct",
    "steady_error_x_mm",
    "steady_error_y_mm",
    "stalls",
    "stalled_s",
    "panel_dropouts",
];

/// `index`, the grid keys, `seed`, `end` and the metrics.
pub fn header(all: &[SweepPoint]) -> String {
    let mut h = String::from("index");
    for (k, _) in all.first().map_or(&[][..], |p| &p.values[..]) {
        let _ = write!(h, ",{k}");
    }
    h.push_str(",seed,end");
    for m in METRICS {
        let _ = write!(h, ",{m}");
    }
    h
}

/// A finished point as its table row and JSON (`Err`: the point could not run at all; its
/// reason is kept in the JSON).
pub fn entry(p: &SweepPoint, r: &Result<RunResult, String>) -> Entry {
    let mut csv = p.index.to_string();
    for (_, v) in &p.values {
        let _ = write!(csv, ",{}", v.replace(',', ";"));
    }
    let _ = write!(csv, ",{}", p.seed);
    let mut json = match r {
        Ok(r) => r.to_json(),
        Err(e) => serde_json::json!({"seed": p.seed, "end": "error", "error": e}),
    };
    json["index"] = p.index.into();
    json["values"] = p
        .values
        .iter()
        .map(|(k, val)| (k.clone(), serde_json::Value::String(val.clone())))
        .collect::<serde_json::Map<_, _>>()
        .into();
    let json = serde_json::to_string_pretty(&json).unwrap_or_default();
    let end = r.as_ref().map_or("error", |r| r.end.as_str()).to_string();
    match r {
        Ok(r) if r.end == End::Completed => {
            let m = &r.metrics;
            let opt = |v: Option<f64>| v.map_or(String::new(), |v| v.to_string());
            let _ = write!(
                csv,
                ",completed,{},{},{},{},{},{},{},{},{},{},{}",
                m.ise.x,
                m.ise.y,
                opt(m.settling_s.x.map(|s| s.avg)),
                opt(m.settling_s.y.map(|s| s.avg)),
                m.overshoot_pct.x,
                m.overshoot_pct.y,
                m.steady_error_mm.x,
                m.steady_error_mm.y,
                m.stalls,
                m.stalled_s,
                m.panel_dropouts
            );
        }
        Ok(r) => {
            let _ = write!(csv, ",{}{}", r.end.as_str(), ",".repeat(METRICS.len()));
        }
        Err(_) => {
            let _ = write!(csv, ",error{}", ",".repeat(METRICS.len()));
        }
    }
    Entry {
        index: p.index,
        end,
        csv,
        json,
    }
}

/// The whole table: the header and the rows in index order, each line ended.
pub fn table<'a>(header: &str, rows: impl IntoIterator<Item = &'a Entry>) -> String {
    let mut csv = format!("{header}\n");
    for e in rows {
        csv.push_str(&e.csv);
        csv.push('\n');
    }
    csv
}

/// A JSON array of already pretty-printed elements, laid out as `serde_json::to_string_pretty`
/// lays out the array (the elements are kept as text so a resumed sweep prints the very bytes
/// an uninterrupted one does).
pub fn pretty_array(items: &[&str]) -> String {
    if items.is_empty() {
        return "[]".into();
    }
    let body: Vec<String> = items
        .iter()
        .map(|s| {
            s.lines()
                .map(|l| format!("  {l}"))
                .collect::<Vec<_>>()
                .join("\n")
        })
        .collect();
    format!("[\n{}\n]", body.join(",\n"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn pretty_array_is_serde_jsons_layout() {
        let items = [
            json!({"a": 1.5, "b": {"c": [1, 2], "d": null}}),
            json!({"e": "x\ny", "f": []}),
        ];
        let texts: Vec<String> = items
            .iter()
            .map(|v| serde_json::to_string_pretty(v).unwrap())
            .collect();
        let refs: Vec<&str> = texts.iter().map(String::as_str).collect();
        assert_eq!(
            pretty_array(&refs),
            serde_json::to_string_pretty(&items).unwrap()
        );
        assert_eq!(pretty_array(&[]), "[]");
    }
}
