//! Python arguments to the library's inputs: a scene (a path or TOML text), `set` overrides
//! (a dict or `KEY=VALUE` strings, checked exactly as `--set`), a plant file (`--plant`).

use ballplate_lab::Scene;
use ballplate_lab::overrides::{self, Override};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use std::path::{Path, PathBuf};

/// A scene as given, kept as text so overrides (a reset's `set`, a randomised key) can be
/// applied to it again and checked as the scene file's own lines would be.
#[derive(Clone, Debug)]
pub struct SceneSource {
    /// The scene file's text.
    pub text: String,
    /// Names the scene in errors and gives its default name (`<scene>` for text).
    pub path: PathBuf,
    /// The plant file's keys, then `set`: applied to every scene built from this source.
    pub overrides: Vec<Override>,
}

impl SceneSource {
    /// The scene with the source's overrides and then `extra` applied, validated.
    pub fn scene(&self, extra: &[Override]) -> Result<Scene, String> {
        let mut all = self.overrides.clone();
        all.extend_from_slice(extra);
        overrides::parse_scene(&self.text, &self.path, &all).map_err(|e| e.0)
    }

    /// Prefixes an error of the library's run functions (which do not know the file) with
    /// the scene's name, as the command line does.
    pub fn context(&self, e: impl std::fmt::Display) -> String {
        format!("{}: {e}", self.path.display())
    }
}

/// Reads `scene` (a path, `os.PathLike`, or TOML text), `set` and `plant` into a source.
pub fn source(
    scene: &Bound<'_, PyAny>,
    set: Option<&Bound<'_, PyAny>>,
    plant: Option<PathBuf>,
) -> PyResult<SceneSource> {
    let (text, path) = scene_text(scene)?;
    Ok(SceneSource {
        text,
        path,
        overrides: lab_overrides(set, plant)?,
    })
}

/// The plant file's keys followed by `set` (so `set` wins), as the command line's `--plant`
/// and `--set` combine.
pub fn lab_overrides(
    set: Option<&Bound<'_, PyAny>>,
    plant: Option<PathBuf>,
) -> PyResult<Vec<Override>> {
    let mut all = match plant {
        Some(p) => overrides::load_plant_file(&p).map_err(|e| PyValueError::new_err(e.0))?,
        None => Vec::new(),
    };
    if let Some(set) = set {
        all.extend(overrides_of(set)?);
    }
    Ok(all)
}

/// A str that holds a line break or a `=` and is no file is scene text; anything else is a
/// path, read as `ballplate run` reads its argument.
fn scene_text(scene: &Bound<'_, PyAny>) -> PyResult<(String, PathBuf)> {
    let as_text = match scene.cast::<PyString>() {
        Ok(s) => {
            let s = s.to_cow()?.into_owned();
            if (s.contains('\n') || s.contains('=')) && !Path::new(&s).exists() {
                return Ok((s, PathBuf::from("<scene>")));
            }
            PathBuf::from(s)
        }
        Err(_) => scene.extract::<PathBuf>().map_err(|_| {
            PyValueError::new_err("scene must be a path or the text of a scene file (TOML)")
        })?,
    };
    let text = std::fs::read_to_string(&as_text).map_err(|e| {
        PyValueError::new_err(format!(
            "{}: cannot read the scene file: {e}",
            as_text.display()
        ))
    })?;
    Ok((text, as_text))
}

/// `set` as overrides: a dict {KEY: value} (Python numbers, bools, lists; a str is TOML value
/// text, as after `--set KEY=`), or one or more `"KEY=VALUE"` strings.
pub fn overrides_of(set: &Bound<'_, PyAny>) -> PyResult<Vec<Override>> {
    let bad = |m: String| PyValueError::new_err(m);
    if let Ok(d) = set.cast::<PyDict>() {
        let mut out = Vec::with_capacity(d.len());
        for (k, v) in d.iter() {
            let key: String = k
                .extract()
                .map_err(|_| bad("set: keys must be dotted scene keys (str)".into()))?;
            out.push(override_of(&key, &v)?);
        }
        return Ok(out);
    }
    if let Ok(s) = set.cast::<PyString>() {
        return Ok(vec![overrides::parse(&s.to_cow()?).map_err(bad)?]);
    }
    let mut out = Vec::new();
    for item in set.try_iter().map_err(|_| {
        bad("set must be a dict {KEY: value} or a list of \"KEY=VALUE\" strings".into())
    })? {
        let item = item?;
        let s: String = item
            .extract()
            .map_err(|_| bad("set: each item must be a \"KEY=VALUE\" string".into()))?;
        out.push(overrides::parse(&s).map_err(bad)?);
    }
    Ok(out)
}

/// One `key = value` override from a Python value.
pub fn override_of(key: &str, value: &Bound<'_, PyAny>) -> PyResult<Override> {
    if let Ok(s) = value.cast::<PyString>() {
        // Text is read as the command line reads it after `KEY=`.
        return overrides::parse(&format!("{key}={}", s.to_cow()?)).map_err(PyValueError::new_err);
    }
    // The key's own checks (a dotted name, a well-formed index) are the parser's.
    let mut o = overrides::parse(&format!("{key}=0")).map_err(PyValueError::new_err)?;
    o.value = toml_value(key, value)?;
    Ok(o)
}

/// A Python number, bool, str or list of them as a TOML value.
pub fn toml_value(key: &str, v: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        let i: i64 = v
            .extract()
            .map_err(|_| PyValueError::new_err(format!("key {key}: integer out of range")))?;
        return Ok(toml::Value::Integer(i));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if let Ok(s) = v.cast::<PyString>() {
        return Ok(toml::Value::String(s.to_cow()?.into_owned()));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let mut out = Vec::new();
        for item in v.try_iter()? {
            out.push(toml_value(key, &item?)?);
        }
        return Ok(toml::Value::Array(out));
    }
    // NumPy scalars and the like: whatever converts to a float.
    match v.extract::<f64>() {
        Ok(f) => Ok(toml::Value::Float(f)),
        Err(_) => Err(PyValueError::new_err(format!(
            "key {key}: {} is not a number, bool, string or list",
            v.get_type().name()?
        ))),
    }
}

/// `ballplate.check(scene, *, set=None, plant=None)`: validates the scene and designs its
/// controller, as `ballplate check` does; returns the scene as it runs (TOML, every default
/// spelled out). Bad input raises `ValueError` with the command line's message.
#[pyfunction]
#[pyo3(signature = (scene, *, set=None, plant=None))]
pub fn load_scene(
    py: Python<'_>,
    scene: &Bound<'_, PyAny>,
    set: Option<&Bound<'_, PyAny>>,
    plant: Option<PathBuf>,
) -> PyResult<String> {
    let src = source(scene, set, plant)?;
    py.detach(|| {
        let scene = src.scene(&[])?;
        ballplate_lab::controller::plan(&scene).map_err(|e| src.context(e))?;
        scene.to_toml().map_err(|e| e.0)
    })
    .map_err(PyValueError::new_err)
}
