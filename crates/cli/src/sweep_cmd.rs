//! `ballplate sweep <sweep.toml> [--out DIR] [--jobs N] [--shard I/N] [--json]`: a grid of
//! scene variants and seeds, one summary row per run.

use crate::Failure;
use crate::output::write_atomically;
use crate::parallel;
use crate::run_cmd::run_json;
use ballplate_lab::overrides::Override;
use ballplate_lab::sweep::{SweepPoint, load};
use std::fmt::Write as _;
use std::path::Path;

/// Parses `I/N` with 0 ≤ I < N.
pub fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let (i, n) = s.split_once('/').ok_or("expected I/N, e.g. 0/4")?;
    let (i, n): (usize, usize) = (
        i.trim()
            .parse()
            .map_err(|_| format!("shard index {i:?} is not a number"))?,
        n.trim()
            .parse()
            .map_err(|_| format!("shard count {n:?} is not a number"))?,
    );
    if n == 0 || i >= n {
        return Err(format!("shard {i}/{n}: need 0 ≤ I < N"));
    }
    Ok((i, n))
}

pub fn run(
    path: &Path,
    out: &Path,
    jobs: Option<usize>,
    shard: (usize, usize),
    json: bool,
    plant: &[Override],
) -> Result<(), Failure> {
    let points = load(path, shard, plant).map_err(|e| Failure::input(e.0))?;
    std::fs::create_dir_all(out).map_err(|e| {
        Failure::input(format!(
            "{}: cannot create the output folder: {e}",
            out.display()
        ))
    })?;
    let results = parallel::map(&points, jobs, "runs", |p: &SweepPoint| {
        ballplate_lab::run(&p.scene, Some(p.seed))
    });
    let mut rows = Vec::new();
    for (p, r) in points.iter().zip(results) {
        let r =
            r.map_err(|e| Failure::input(format!("{}: run {}: {e}", path.display(), p.index)))?;
        rows.push((p, r));
    }

    let keys: Vec<&str> = points.first().map_or(Vec::new(), |p| {
        p.values.iter().map(|(k, _)| k.as_str()).collect()
    });
    let mut csv = String::from("index");
    for k in &keys {
        let _ = write!(csv, ",{k}");
    }
    csv.push_str(",seed,end,ise_x,ise_y,settling_x_avg_s,settling_y_avg_s,overshoot_x_pct,overshoot_y_pct,steady_error_x_mm,steady_error_y_mm,stalls,stalled_s,panel_dropouts\n");
    let opt = |v: Option<f64>| v.map_or(String::new(), |v| v.to_string());
    for (p, r) in &rows {
        let m = &r.metrics;
        let _ = write!(csv, "{}", p.index);
        for (_, v) in &p.values {
            let _ = write!(csv, ",{}", v.replace(',', ";"));
        }
        let _ = writeln!(
            csv,
            ",{},{},{},{},{},{},{},{},{},{},{},{},{}",
            p.seed,
            r.end.as_str(),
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
    let name = if shard.1 == 1 {
        "sweep.csv".to_string()
    } else {
        format!("sweep_{}_of_{}.csv", shard.0, shard.1)
    };
    let file = out.join(name);
    write_atomically(&file, csv.as_bytes())?;
    if json {
        let runs: Vec<_> = rows
            .iter()
            .map(|(p, r)| {
                let mut v = run_json(r);
                v["index"] = p.index.into();
                v["values"] = p
                    .values
                    .iter()
                    .map(|(k, val)| (k.clone(), serde_json::Value::String(val.clone())))
                    .collect::<serde_json::Map<_, _>>()
                    .into();
                v
            })
            .collect();
        println!(
            "{}",
            serde_json::to_string_pretty(&runs).unwrap_or_default()
        );
    } else {
        print!("{csv}");
        println!("{} runs written to {}", rows.len(), file.display());
    }
    Ok(())
}
