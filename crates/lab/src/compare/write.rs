//! A comparison's files, each written atomically: `runs.csv` (every run), the worst rig of
//! every ordered pair as a plant file (`worst_lawA_vs_lawB.toml`, what `--plant FILE` takes,
//! its header the command that reruns A's run on it), and `compare.json` (laws, rigs,
//! summaries, verdicts, file names).

use super::row::HEADER;
use super::run::Comparison;
use super::verdict::PairVerdict;
use crate::error::LabError;
use crate::files::write_file;
use serde_json::json;
use std::path::{Path, PathBuf};

/// The worst rig's file name of A against B.
pub fn worst_name(v: &PairVerdict) -> String {
    format!("worst_law{}_vs_law{}.toml", v.a, v.b)
}

/// The command that reruns law `law`'s run on the plant file `plant` with `seed`.
pub fn rerun_command(c: &Comparison, law: usize, plant: &Path, seed: u64) -> String {
    let mut cmd = format!(
        "ballplate run {} --plant {} --seed {seed}",
        c.scene.display(),
        plant.display()
    );
    for o in c.sets.iter().chain(&c.laws[law].overrides) {
        cmd.push_str(&format!(" --set '{o}'"));
    }
    cmd
}

fn worst_file(c: &Comparison, v: &PairVerdict, path: &Path) -> Option<String> {
    let w = v.worst.as_ref()?;
    let margin = w.margin.map_or("A did not complete, B did".into(), |m| {
        format!("ISE_A/ISE_B - 1 = {m:+.4}")
    });
    Some(format!(
        "# The worst rig for law {} (`{}`) against law {} (`{}`) on {} over {}:\n\
         # model {} draw {}, seed {}: {margin}, A {} ISE {:.1}, B {} ISE {:.1}.\n\
         # A's run: {}\n{}",
        v.a,
        c.laws[v.a].spec,
        v.b,
        c.laws[v.b].spec,
        c.scene.display(),
        c.rig_set.display(),
        w.model,
        w.draw,
        w.seed,
        w.a.end,
        w.a.ise[0] + w.a.ise[1],
        w.b.end,
        w.b.ise[0] + w.b.ise[1],
        rerun_command(c, v.a, path, w.seed),
        c.rigs[w.rig].plant_file
    ))
}

/// Every run as CSV.
pub fn runs_csv(c: &Comparison) -> String {
    let mut csv = format!("{HEADER}\n");
    for r in &c.rows {
        csv.push_str(&r.csv(&c.laws[r.law].spec));
        csv.push('\n');
    }
    csv
}

/// The comparison as `compare.json` holds it.
pub fn to_json(c: &Comparison, worst: &[Option<PathBuf>]) -> serde_json::Value {
    let verdicts: Vec<serde_json::Value> = c
        .verdicts
        .iter()
        .zip(worst)
        .map(|(v, f)| {
            let mut j = serde_json::to_value(v).unwrap_or_default();
            j["worst_file"] = f.as_ref().map(|f| f.display().to_string()).into();
            j["worst_command"] = match (&v.worst, f) {
                (Some(w), Some(f)) => rerun_command(c, v.a, f, w.seed).into(),
                _ => serde_json::Value::Null,
            };
            j
        })
        .collect();
    json!({
        "scene": c.scene.display().to_string(),
        "rig_set": c.rig_set.display().to_string(),
        "backend": c.backend,
        "seeds": c.seeds,
        "set": c.sets.iter().map(ToString::to_string).collect::<Vec<_>>(),
        "laws": c.laws.iter().enumerate().map(|(i, l)| json!({
            "law": i,
            "spec": l.spec,
            "keys": l.overrides.iter().map(ToString::to_string).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
        "rigs": c.rigs.iter().enumerate().map(|(i, r)| json!({
            "rig": i, "model": r.model_name, "draw": r.draw, "weight": r.weight, "values": r.values,
        })).collect::<Vec<_>>(),
        "method": {
            "beats": "A's run completes with a lower ISE (x + y) than B's, or completes where B's does not",
            "share_interval": "Wilson's 90 % score interval on Kish's effective number of cases",
            "margin": "ISE_A / ISE_B - 1 where both complete; weighted median and 5 %, 95 % quantiles",
            "sensitivity": "Spearman's rho of each drawn key with the margin, strongest first",
        },
        "summaries": c.summaries,
        "verdicts": verdicts,
    })
}

/// Writes every output into `out`; returns their paths (`compare.json`, `runs.csv`, the
/// worst rigs').
pub fn outputs(c: &Comparison, out: &Path) -> Result<Vec<PathBuf>, LabError> {
    let csv = out.join("runs.csv");
    write_file(&csv, runs_csv(c).as_bytes())?;
    let mut worst = Vec::new();
    for v in &c.verdicts {
        let path = out.join(worst_name(v));
        match worst_file(c, v, &path) {
            Some(text) => {
                write_file(&path, text.as_bytes())?;
                worst.push(Some(path));
            }
            None => worst.push(None),
        }
    }
    let json = out.join("compare.json");
    let text = serde_json::to_string_pretty(&to_json(c, &worst))
        .map_err(|e| LabError::other(format!("cannot write the comparison: {e}")))?;
    write_file(&json, format!("{text}\n").as_bytes())?;
    let mut files = vec![json, csv];
    files.extend(worst.into_iter().flatten());
    Ok(files)
}
