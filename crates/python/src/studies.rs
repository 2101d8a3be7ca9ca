//! `ballplate.replay`, `ballplate.sweep` and `ballplate.calibrate`: the command line's
//! `replay`, `sweep` and `calibrate` verbs, each one call of the library function the command
//! calls (`ballplate_lab::replay::replay`, `ballplate_lab::sweep::run_sweep`,
//! `ballplate_calibrate::calibrate_until`), with the GIL released and Ctrl-C raising
//! `KeyboardInterrupt`. Results come back as the objects the command's `--json` prints (the
//! Python package wraps them with DataFrames). Also the three steps of a sweep that a
//! distributed runner (Ray, `ballplate.ray`) needs: the expanded points, one point's run, and
//! the table written from the runs.

use crate::args::lab_overrides;
use crate::run::{Run, json_to_py, with_signals};
use ballplate_calibrate::{self as calibrate, Calibration, report::Report};
use ballplate_lab::overrides::Override;
use ballplate_lab::replay::{Replay as LabReplay, ReplayOptions, ReplayRun, prepare, replay};
use ballplate_lab::sweep::journal::{Entry, build_id};
use ballplate_lab::sweep::table::{entry, header, table};
use ballplate_lab::sweep::{SweepOptions, SweepPoint, manifest, run_preset, run_sweep};
use ballplate_lab::{ErrorKind, LabError, Scene};
use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// A library error as the Python exception for its kind: bad input `ValueError`, a stop
/// `KeyboardInterrupt` (saying what was kept), the rest `RuntimeError`; the command line's
/// message in each.
pub fn py_err(e: LabError) -> PyErr {
    match e.kind {
        ErrorKind::Input => PyValueError::new_err(e.message),
        ErrorKind::Interrupted => PyKeyboardInterrupt::new_err(e.message),
        ErrorKind::Other => PyRuntimeError::new_err(e.message),
    }
}

/// The build of this extension (the hash of its file), for the sweep journal: a journal
/// written by another build (other physics) is refused, as `ballplate sweep` refuses one.
pub fn this_extension(py: Python<'_>) -> PyResult<String> {
    let file: PathBuf = py
        .import("ballplate._ballplate")?
        .getattr("__file__")?
        .extract()?;
    Ok(build_id(&file))
}

/// A shard as `"I/N"` or `(I, N)`, checked as `--shard` is.
fn shard_of(shard: Option<&Bound<'_, PyAny>>) -> PyResult<(usize, usize)> {
    let Some(s) = shard else {
        return Ok((0, 1));
    };
    let text = match s.extract::<String>() {
        Ok(t) => t,
        Err(_) => {
            let (i, n): (usize, usize) = s.extract().map_err(|_| {
                PyValueError::new_err("shard must be \"I/N\" or a pair (I, N) of counts")
            })?;
            format!("{i}/{n}")
        }
    };
    ballplate_lab::sweep::parse_shard(&text)
        .map_err(|e| PyValueError::new_err(format!("shard: {e}")))
}

/// A finished replay: the nine figures' runs, the verdicts and the scores.
#[pyclass(module = "ballplate._ballplate", frozen)]
pub struct Replay {
    replay: LabReplay,
    out: Option<PathBuf>,
    overrides: Vec<Override>,
}

#[pymethods]
impl Replay {
    /// The object `ballplate replay --json` prints (`out`: where the files went, or None).
    fn to_json<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(
            py,
            &self.replay.to_json(self.out.as_deref(), &self.overrides),
        )
    }

    /// The figures' runs in figure order, each a `Run` (metrics, table, save).
    #[getter]
    fn runs(&self) -> Vec<Run> {
        self.replay
            .runs
            .iter()
            .map(|r| Run {
                scene: r.scene.clone(),
                result: r.result.clone(),
            })
            .collect()
    }

    /// The figures' scene stems (`fig05_mpc3`, …), in the order of `runs`.
    #[getter]
    fn stems(&self) -> Vec<String> {
        self.replay.runs.iter().map(|r| r.stem.clone()).collect()
    }

    fn __repr__(&self) -> String {
        let s = &self.replay.scores;
        format!(
            "Replay(runs={}, spearman_ise={}, settling_pattern={}/{}, claims={}/{})",
            self.replay.runs.len(),
            match s.spearman {
                Ok(r) => format!("{r:.3}"),
                Err(why) => format!("undefined ({})", why.as_str()),
            },
            s.pattern_right,
            s.pattern_of,
            s.claims_hold,
            self.replay.verdicts.len()
        )
    }
}

/// `ballplate.replay(*, out=None, scenes=None, jobs=None, set=None, plant=None)`: see the
/// Python package.
#[pyfunction(name = "replay")]
#[pyo3(signature = (*, out=None, scenes=None, jobs=None, set=None, plant=None))]
pub fn replay_paper(
    py: Python<'_>,
    out: Option<PathBuf>,
    scenes: Option<PathBuf>,
    jobs: Option<usize>,
    set: Option<&Bound<'_, PyAny>>,
    plant: Option<PathBuf>,
) -> PyResult<Replay> {
    let overrides = lab_overrides(set, plant)?;
    // Bad scenes and controller keys are refused before the output folder is touched.
    py.detach(|| {
        prepare(scenes.as_deref(), &overrides)?;
        out.as_deref()
            .map_or(Ok(()), ballplate_lab::files::ready_dir)
    })
    .map_err(py_err)?;
    let write = |r: &ReplayRun| -> Result<(), LabError> {
        let Some(out) = &out else { return Ok(()) };
        let rrd = out.join(format!("{}.rrd", r.stem));
        let csv = out.join(format!("{}.csv", r.stem));
        ballplate_record::write_run_files(&r.scene, &r.result, Some(&rrd), Some(&csv))
            .map_err(|e| LabError::other(e.to_string()))
    };
    let done = with_signals(py, |stop| {
        replay(&ReplayOptions {
            scenes: scenes.as_deref(),
            overrides: &overrides,
            jobs,
            out: out.as_deref(),
            stop: Some(stop),
            on_run: &write,
            progress: &|_, _| {},
        })
    })?
    .map_err(py_err)?;
    Ok(Replay {
        replay: done,
        out,
        overrides,
    })
}

/// `ballplate.sweep(sweep, *, out="out", jobs=None, shard=None, set=None, plant=None)`: runs
/// the sweep file as `ballplate sweep` does (journal, resume, table and manifest in `out`)
/// and returns {"file", "table" (the CSV's text), "runs" (each run's JSON, as `--json`
/// prints), "early", "notices"}.
#[pyfunction]
#[pyo3(signature = (sweep, *, out=PathBuf::from("out"), jobs=None, shard=None, set=None, plant=None))]
pub fn sweep<'py>(
    py: Python<'py>,
    sweep: PathBuf,
    out: PathBuf,
    jobs: Option<usize>,
    shard: Option<&Bound<'py, PyAny>>,
    set: Option<&Bound<'py, PyAny>>,
    plant: Option<PathBuf>,
) -> PyResult<Bound<'py, PyDict>> {
    let shard = shard_of(shard)?;
    let overrides = lab_overrides(set, plant)?;
    let build = this_extension(py)?;
    let notices = std::sync::Mutex::new(Vec::<String>::new());
    let notice = |line: &str| {
        if let Ok(mut n) = notices.lock() {
            n.push(line.to_string());
        }
    };
    let outcome = with_signals(py, |stop| {
        run_sweep(
            &sweep,
            &out,
            &SweepOptions {
                jobs,
                shard,
                overrides: &overrides,
                stop: Some(stop),
                build,
                progress: &|_, _| {},
                notice: &notice,
                run_point: &run_preset,
            },
        )
    })?
    .map_err(py_err)?;
    let d = PyDict::new(py);
    d.set_item("file", outcome.file)?;
    d.set_item("table", outcome.table)?;
    d.set_item("runs", entries_json(py, &outcome.entries)?)?;
    d.set_item("early", outcome.early)?;
    d.set_item("notices", notices.into_inner().unwrap_or_default())?;
    Ok(d)
}

/// The runs' JSON as Python objects.
fn entries_json<'py>(py: Python<'py>, entries: &[Entry]) -> PyResult<Vec<Bound<'py, PyAny>>> {
    let json = py.import("json")?;
    entries
        .iter()
        .map(|e| json.call_method1("loads", (e.json.as_str(),)))
        .collect()
}

/// `ballplate._ballplate.sweep_points(sweep, *, shard=None, set=None, plant=None)`: the sweep
/// expanded and validated as `ballplate sweep` expands it, for a runner that runs the points
/// elsewhere: {"header", "hash", "total" (points of the whole grid), "shard" (I, N), "points"
/// (the shard's, each {"index", "values", "seed", "scene": the point's scene as TOML})}.
/// Bad input raises `ValueError` before anything runs.
#[pyfunction]
#[pyo3(signature = (sweep, *, shard=None, set=None, plant=None))]
pub fn sweep_points<'py>(
    py: Python<'py>,
    sweep: PathBuf,
    shard: Option<&Bound<'py, PyAny>>,
    set: Option<&Bound<'py, PyAny>>,
    plant: Option<PathBuf>,
) -> PyResult<Bound<'py, PyDict>> {
    let shard = shard_of(shard)?;
    let overrides = lab_overrides(set, plant)?;
    let (all, head, hash) = py
        .detach(|| -> Result<_, LabError> {
            let all = ballplate_lab::sweep::load(&sweep, (0, 1), &overrides)?;
            let head = header(&all);
            let hash = manifest::sweep_hash(&all, &head)?;
            Ok((all, head, hash))
        })
        .map_err(py_err)?;
    let points = all
        .iter()
        .filter(|p| p.index % shard.1 == shard.0)
        .map(|p| {
            let d = PyDict::new(py);
            d.set_item("index", p.index)?;
            d.set_item("values", p.values.clone())?;
            d.set_item("seed", p.seed)?;
            d.set_item(
                "scene",
                p.scene.to_toml().map_err(|e| PyValueError::new_err(e.0))?,
            )?;
            Ok(d)
        })
        .collect::<PyResult<Vec<_>>>()?;
    let d = PyDict::new(py);
    d.set_item("header", head)?;
    d.set_item("hash", hash)?;
    d.set_item("total", all.len())?;
    d.set_item("shard", shard)?;
    d.set_item("points", points)?;
    Ok(d)
}

/// `ballplate._ballplate.sweep_point(point)`: runs one point of [`sweep_points`] with the
/// sweep's point runner (the scene's preset, `ballplate_lab::sweep::run_preset`) and returns
/// its table entry {"index", "end", "csv" (the row), "json"}, as `ballplate sweep` journals it.
#[pyfunction]
pub fn sweep_point<'py>(
    py: Python<'py>,
    point: &Bound<'py, PyDict>,
) -> PyResult<Bound<'py, PyDict>> {
    let item = |k: &str| {
        point
            .get_item(k)?
            .ok_or_else(|| PyValueError::new_err(format!("point: no {k:?}")))
    };
    let text: String = item("scene")?.extract()?;
    let scene =
        Scene::parse(&text, Path::new("<sweep point>")).map_err(|e| PyValueError::new_err(e.0))?;
    let p = SweepPoint {
        index: item("index")?.extract()?,
        values: item("values")?.extract()?,
        seed: item("seed")?.extract()?,
        scene,
    };
    let e = with_signals(py, |stop| {
        let r = run_preset(&p, Some(stop));
        (
            r.as_ref()
                .is_ok_and(|r| r.end == ballplate_lab::End::Interrupted),
            entry(&p, &r),
        )
    })?;
    if e.0 {
        return Err(PyKeyboardInterrupt::new_err("sweep point stopped"));
    }
    entry_dict(py, &e.1)
}

fn entry_dict<'py>(py: Python<'py>, e: &Entry) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("index", e.index)?;
    d.set_item("end", &e.end)?;
    d.set_item("csv", &e.csv)?;
    d.set_item("json", &e.json)?;
    Ok(d)
}

/// `ballplate._ballplate.sweep_table(plan, entries, out=None)`: the table of a sweep from its
/// plan ([`sweep_points`]) and every point's entry ([`sweep_point`]), written with the table
/// writer `ballplate sweep` uses; with `out`, also `OUT/sweep.csv` (or the shard's) and its
/// manifest, so `ballplate sweep-merge` takes it. Returns {"file" (or None), "table", "runs",
/// "early"}.
#[pyfunction]
#[pyo3(signature = (plan, entries, out=None))]
pub fn sweep_table<'py>(
    py: Python<'py>,
    plan: &Bound<'py, PyDict>,
    entries: Vec<Bound<'py, PyDict>>,
    out: Option<PathBuf>,
) -> PyResult<Bound<'py, PyDict>> {
    let get = |d: &Bound<'py, PyDict>, k: &str| {
        d.get_item(k)?
            .ok_or_else(|| PyValueError::new_err(format!("no {k:?}")))
    };
    let head: String = get(plan, "header")?.extract()?;
    let hash: String = get(plan, "hash")?.extract()?;
    let total: usize = get(plan, "total")?.extract()?;
    let shard: (usize, usize) = get(plan, "shard")?.extract()?;
    let mut rows = entries
        .iter()
        .map(|e| {
            Ok(Entry {
                index: get(e, "index")?.extract()?,
                end: get(e, "end")?.extract()?,
                csv: get(e, "csv")?.extract()?,
                json: get(e, "json")?.extract()?,
            })
        })
        .collect::<PyResult<Vec<_>>>()?;
    rows.sort_by_key(|e| e.index);
    let points: usize = get(plan, "points")?.len()?;
    if rows.len() != points || rows.windows(2).any(|w| w[0].index == w[1].index) {
        return Err(PyValueError::new_err(format!(
            "{} entries for the {points} points of the shard",
            rows.len()
        )));
    }
    let csv = table(&head, &rows);
    let file = match &out {
        Some(dir) => Some(
            py.detach(|| {
                ballplate_lab::files::ready_dir(dir)?;
                manifest::write_table(dir, &hash, shard, total, rows.len(), &csv)
            })
            .map_err(py_err)?,
        ),
        None => None,
    };
    let d = PyDict::new(py);
    d.set_item("file", file)?;
    d.set_item("table", csv)?;
    d.set_item("runs", entries_json(py, &rows)?)?;
    d.set_item(
        "early",
        rows.iter()
            .filter(|e| e.end != ballplate_lab::End::Completed.as_str())
            .count(),
    )?;
    Ok(d)
}

/// `ballplate.calibrate(calibration, *, out="out/calibration", jobs=None, seed=0, at=None,
/// set=None, plant=None, fresh=False)`: fits the calibration file as `ballplate calibrate`
/// does (or, with `at`, reports at a plant file's values), writes `plant.toml`, `report.md`
/// and `report.json` into `out` (unless `out` is None) and returns {"json": the object
/// `calibrate --json` prints, "markdown": the text of `report.md`}. With `out`, it keeps the
/// journal there and goes on from an interrupted calibration's, as the command does (`fresh`
/// starts over).
#[pyfunction(name = "calibrate")]
#[pyo3(signature = (calibration, *, out=Some(PathBuf::from("out/calibration")), jobs=None, seed=0, at=None, set=None, plant=None, fresh=false))]
#[allow(clippy::too_many_arguments)]
pub fn calibrate_plant<'py>(
    py: Python<'py>,
    calibration: PathBuf,
    out: Option<PathBuf>,
    jobs: Option<usize>,
    seed: u64,
    at: Option<PathBuf>,
    set: Option<&Bound<'py, PyAny>>,
    plant: Option<PathBuf>,
    fresh: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let base = lab_overrides(set, plant)?;
    let cal = py
        .detach(|| Calibration::load(&calibration, &base))
        .map_err(|e| PyValueError::new_err(e.0))?;
    let values = match &at {
        Some(p) => Some(calibrate::values_in_plant_file(&cal, p).map_err(PyValueError::new_err)?),
        None => None,
    };
    // Refuse an unusable output folder before any physics runs.
    let journal = match &out {
        Some(dir) => {
            py.detach(|| ballplate_lab::files::ready_dir(dir))
                .map_err(py_err)?;
            calibrate::Journal::open_in(
                dir,
                &cal,
                seed,
                values.as_deref(),
                this_extension(py)?,
                fresh,
            )
            .map_err(PyValueError::new_err)?
        }
        None => calibrate::Journal::in_memory(),
    };
    let started = Instant::now();
    let fit = with_signals(py, |stop| match values {
        Some(v) => calibrate::assess_until(&cal, v, jobs, &|_| {}, Some(stop), &journal),
        None => calibrate::calibrate_until(&cal, seed, jobs, &|_| {}, Some(stop), &journal),
    })?
    .map_err(|e| PyRuntimeError::new_err(format!("{}: {e}", calibration.display())))?;
    let wall_s = started.elapsed().as_secs_f64();
    let obj = py
        .detach(|| -> Result<serde_json::Value, LabError> {
            let report = Report::new(&cal, &fit).map_err(LabError::other)?;
            if let Some(dir) = &out {
                report.write(dir)?;
            }
            journal.remove().map_err(LabError::other)?;
            let mut obj = report.to_json()?;
            obj["wall_s"] = serde_json::json!(wall_s);
            obj["out"] = serde_json::json!(out.as_ref().map(|o| o.display().to_string()));
            Ok(serde_json::json!({"json": obj, "markdown": report.to_markdown()}))
        })
        .map_err(py_err)?;
    json_to_py(py, &obj)
}
