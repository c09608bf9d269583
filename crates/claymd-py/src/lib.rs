//! The native part of the `claymd` Python package: configurations, runs and resumes. The
//! physics, the validation and every file are the `claymd` crate's; these functions only
//! convert between Python and it, so that a run from Python writes what `claymd run` writes.

use claymd::config::LoadedConfig;
use claymd::io::provenance::Provenance;
use claymd::protocol::{Driver, StopReason};
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

create_exception!(_claymd, ClaymdError, PyException, "An error of claymd (configuration, input file, run).");
create_exception!(
    _claymd,
    ConfigError,
    ClaymdError,
    "A configuration that does not parse or validate; `problems` lists every one as a dict with `key`, `value` and `allowed`."
);
create_exception!(
    _claymd,
    BlowUp,
    ClaymdError,
    "The run became unstable (a non-finite value or a particle that jumped); a checkpoint of the last good state is kept."
);

/// A claymd error as the Python exception of its kind.
fn py_err(py: Python<'_>, e: claymd::Error) -> PyErr {
    let message = e.to_string();
    match e {
        claymd::Error::ConfigInvalid { problems, .. } => {
            let err = ConfigError::new_err(message);
            let list = problems_list(py, problems.iter().map(|p| (p.path.as_str(), p.value.as_str(), p.allowed.as_str())));
            if let Ok(list) = list {
                let _ = err.value(py).setattr("problems", list);
            }
            err
        }
        claymd::Error::ConfigParse { message: m, .. } => {
            let err = ConfigError::new_err(message);
            if let Ok(list) = problems_list(py, [("", "", m.as_str())]) {
                let _ = err.value(py).setattr("problems", list);
            }
            err
        }
        claymd::Error::Unstable { .. } => BlowUp::new_err(message),
        _ => ClaymdError::new_err(message),
    }
}

/// `[{"key": …, "value": …, "allowed": …}, …]`
fn problems_list<'a>(py: Python<'_>, items: impl IntoIterator<Item = (&'a str, &'a str, &'a str)>) -> PyResult<PyObject> {
    let list = PyList::empty(py);
    for (key, value, allowed) in items {
        let d = PyDict::new(py);
        d.set_item("key", key)?;
        d.set_item("value", value)?;
        d.set_item("allowed", allowed)?;
        list.append(d)?;
    }
    Ok(list.into_any().unbind())
}

/// A Python value as a TOML value (bool, int, float, str, and lists or tuples of them).
fn toml_value(v: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return Ok(toml::Value::Integer(v.extract()?));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract()?));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        return Ok(toml::Value::Array(v.try_iter()?.map(|x| toml_value(&x?)).collect::<PyResult<_>>()?));
    }
    Err(PyTypeError::new_err(format!("a configuration value is a bool, int, float, str or a list of them, not {}", v.get_type().name()?)))
}

/// A run configuration: TOML text and the `set` overrides on top of it, checked by
/// `validate()` and by every function that runs it.
#[pyclass(module = "claymd")]
#[derive(Clone)]
struct Config {
    text: String,
    origin: String,
    base_dir: PathBuf,
    name: String,
    overrides: Vec<String>,
}

impl Config {
    fn loaded(&self) -> claymd::Result<LoadedConfig> {
        LoadedConfig::from_str(&self.text, &self.origin, &self.base_dir, &self.name, &self.overrides)
    }
}

#[pymethods]
impl Config {
    /// Read a configuration file (relative paths in it are taken from its folder).
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Config> {
        let text = std::fs::read_to_string(&path).map_err(|e| py_err(py, claymd::Error::io(&path, e)))?;
        Ok(Config {
            text,
            origin: path.display().to_string(),
            base_dir: path.parent().map(Path::to_path_buf).unwrap_or_default(),
            name: path.file_stem().and_then(|s| s.to_str()).unwrap_or("run").to_string(),
            overrides: Vec::new(),
        })
    }

    /// The built-in default experiment (what `claymd run` runs without a file).
    #[staticmethod]
    fn default() -> Config {
        Config {
            text: claymd::config::DEFAULT_CONFIG.to_string(),
            origin: "<built-in default>".into(),
            base_dir: PathBuf::from("."),
            name: "default".into(),
            overrides: Vec::new(),
        }
    }

    /// A configuration from TOML text; relative paths are taken from `base_dir`.
    #[staticmethod]
    #[pyo3(signature = (text, base_dir = PathBuf::from(".")))]
    fn from_toml(text: String, base_dir: PathBuf) -> Config {
        Config { text, origin: "<text>".into(), base_dir, name: "run".into(), overrides: Vec::new() }
    }

    /// Set a key by its dotted path, as `claymd run --set` does (`"friction.mu"`,
    /// `"stage[2].max_steps"`); checked by `validate()`.
    fn set(&mut self, key: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        if key.is_empty() || key.contains('=') {
            return Err(PyTypeError::new_err(format!("`{key}` is not a dotted key path")));
        }
        let v = toml_value(value)?;
        self.overrides.push(format!("{key}={v}"));
        Ok(())
    }

    /// Every problem of the configuration, each a dict with `key`, `value` and `allowed`
    /// (an empty list: it is valid). A file that does not parse raises `ConfigError`.
    fn validate(&self, py: Python<'_>) -> PyResult<PyObject> {
        match self.loaded() {
            Ok(lc) => match lc.check() {
                Ok(_) => problems_list(py, []),
                Err(e) => Err(py_err(py, e)),
            },
            Err(claymd::Error::ConfigInvalid { problems, .. }) => {
                problems_list(py, problems.iter().map(|p| (p.path.as_str(), p.value.as_str(), p.allowed.as_str())))
            }
            Err(e) => Err(py_err(py, e)),
        }
    }

    /// The fully resolved configuration (every default written out), as `run.toml` has it.
    fn to_toml(&self, py: Python<'_>) -> PyResult<String> {
        self.loaded().map(|lc| lc.resolved_toml()).map_err(|e| py_err(py, e))
    }

    fn __repr__(&self) -> String {
        format!("claymd.Config({}, {} override(s))", self.origin, self.overrides.len())
    }
}

/// What a finished (or stopped) run reports.
fn summary(py: Python<'_>, s: &claymd::protocol::RunSummary) -> PyResult<PyObject> {
    let d = PyDict::new(py);
    let reason = match s.reason {
        StopReason::Completed => "completed",
        StopReason::Interrupted => "interrupted",
        StopReason::BudgetSpent => "budget-spent",
    };
    d.set_item("reason", reason)?;
    d.set_item("step", s.step)?;
    d.set_item("steps_done", s.steps_done)?;
    d.set_item("wall_s", s.wall_s)?;
    d.set_item("message", s.message.clone())?;
    Ok(d.into_any().unbind())
}

/// Drive a run to its end with the GIL released. Every 16 steps (and at the last) the GIL is
/// taken to call `progress(step, total)` and to look for signals: Ctrl-C stops the run with
/// a checkpoint and raises `KeyboardInterrupt`, as the CLI stops on it.
fn drive(py: Python<'_>, mut d: Driver, threads: Option<usize>, progress: Option<PyObject>) -> PyResult<PyObject> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| ClaymdError::new_err(format!("cannot start {threads:?} worker threads: {e}")))?;
    let stop = AtomicBool::new(false);
    let mut raised: Option<PyErr> = None;
    let result = py.allow_threads(|| {
        pool.install(|| {
            d.run(&stop, &mut |step, total| {
                Python::with_gil(|py| {
                    if let Err(e) = py.check_signals() {
                        raised = Some(e);
                        stop.store(true, Ordering::Relaxed);
                        return;
                    }
                    if let Some(cb) = &progress {
                        if let Err(e) = cb.call1(py, (step, total)) {
                            raised = Some(e);
                            stop.store(true, Ordering::Relaxed);
                        }
                    }
                });
            })
        })
    });
    let s = result.map_err(|e| py_err(py, e))?;
    if let Some(e) = raised {
        // the run has written its checkpoint: Ctrl-C (KeyboardInterrupt) and a callback that
        // raised stop it there
        return Err(e);
    }
    summary(py, &s)
}

/// Start the run of `config` in the folder `output` and drive it to its end. Writes what
/// `claymd run` writes there (curves.csv, thermo.csv, the trajectories, checkpoint.bin;
/// the figures are `claymd plot`'s). Returns a dict: `reason` ("completed", "interrupted",
/// "budget-spent"), `step`, `steps_done`, `wall_s`, `message`.
#[pyfunction]
#[pyo3(signature = (config, output, threads = None, progress = None, force = false))]
fn run(
    py: Python<'_>,
    config: &Config,
    output: PathBuf,
    threads: Option<usize>,
    progress: Option<PyObject>,
    force: bool,
) -> PyResult<PyObject> {
    let lc = config.loaded().map_err(|e| py_err(py, e))?;
    let command_line = vec!["python".into(), "claymd.run".into(), config.origin.clone()];
    let prov = Provenance::now(None, command_line, lc.seeds(), threads.unwrap_or(0));
    let d = lc.start(&output, force, &prov).map_err(|e| py_err(py, e))?;
    drive(py, d, threads, progress)
}

/// Continue the run in the folder `output` from its checkpoint (`steps`: a new length of a
/// plain run), as `claymd resume` does.
#[pyfunction]
#[pyo3(signature = (output, steps = None, threads = None, progress = None))]
fn resume(py: Python<'_>, output: PathBuf, steps: Option<u64>, threads: Option<usize>, progress: Option<PyObject>) -> PyResult<PyObject> {
    let d = claymd::config::resume(&output, steps, &[]).map_err(|e| py_err(py, e))?;
    drive(py, d, threads, progress)
}

/// Whether the run in `output` has finished every target (or all its steps).
#[pyfunction]
fn run_complete(py: Python<'_>, output: PathBuf) -> PyResult<bool> {
    claymd::config::run_complete(&output).map_err(|e| py_err(py, e))
}

/// The native module.
#[pymodule]
fn _claymd(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<Config>()?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(resume, m)?)?;
    m.add_function(wrap_pyfunction!(run_complete, m)?)?;
    m.add("ClaymdError", m.py().get_type::<ClaymdError>())?;
    m.add("ConfigError", m.py().get_type::<ConfigError>())?;
    m.add("BlowUp", m.py().get_type::<BlowUp>())?;
    Ok(())
}
