//! `predgait._native`: predgait's library layer for Python (PyO3). The
//! Python package `predgait` (python/predgait) wraps these functions: they
//! take and return plain values and JSON text, which the wrapper turns into
//! dicts and numpy arrays. Errors raise `predgait.PredgaitError` (a
//! `RuntimeError`) with the message the CLI prints for the same input.

use predgait_ocp::setup::SimulationSettings;
use predgait_sim::executor::InProcess;
use predgait_sim::progress::Progress;
use predgait_sim::{Simulation, SolveSettings};
use pyo3::create_exception;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

create_exception!(_native, PredgaitError, PyRuntimeError, "An error of predgait: bad input, a file, IPOPT refusing the problem.");

fn err(message: impl ToString) -> PyErr {
    PredgaitError::new_err(message.to_string())
}

fn to_text(v: &Value) -> PyResult<String> {
    serde_json::to_string(v).map_err(err)
}

/// The model's contents as `predgait model inspect --json` prints them.
#[pyfunction]
fn inspect(path: &str) -> PyResult<String> {
    let path = Path::new(path);
    let model = predgait_model::load_model(path).map_err(err)?;
    to_text(&predgait_model::report::inspect_json(&model, path))
}

/// `predgait model eval --json`: the model at `state` (STATE.json's
/// contents as JSON text; None: OpenSim's default state), with PredSim's
/// limit torques when `limit_torques` is "predsim" ("none": the model's own
/// forces only).
#[pyfunction]
#[pyo3(signature = (path, state=None, limit_torques="none"))]
fn eval(path: &str, state: Option<&str>, limit_torques: &str) -> PyResult<String> {
    use predgait_model::report::{default_state, eval_json, state_from_json};
    let predsim = match limit_torques {
        "predsim" => true,
        "none" => false,
        other => return Err(err(format!("limit_torques: expected 'predsim' or 'none', found '{other}'"))),
    };
    let model = predgait_model::load_model(Path::new(path)).map_err(err)?;
    let muscles = predgait_model::muscle_set::MuscleSet::new(&model);
    let st = match state {
        Some(text) => {
            let v: Value = serde_json::from_str(text).map_err(|e| err(format!("state: invalid JSON: {e}")))?;
            state_from_json(&model, &muscles, &v, "state").map_err(err)?
        }
        None => default_state(&model, &muscles),
    };
    to_text(&eval_json(&model, &st, predsim).map_err(err)?)
}

/// Progress lines to a Python callable `callback(line)` (or nowhere).
struct PyProgress {
    callback: Option<Py<PyAny>>,
}

impl PyProgress {
    fn send(&self, line: &str) {
        if let Some(cb) = &self.callback {
            Python::with_gil(|py| {
                if let Err(e) = cb.call1(py, (line,)) {
                    // A failing callback does not stop the solve; Python shows why.
                    e.print(py);
                }
            });
        }
    }
}

impl Progress for PyProgress {
    fn note(&self, line: &str) {
        self.send(line)
    }
    fn output(&self, line: &str) {
        self.send(line)
    }
}

/// `predgait simulate` in this process: the settings of `config` (a
/// SIM.toml) or predgait's defaults, `speed`, `mesh`, `max_iter` over them;
/// `guesses` ("quasi-random", motion files, earlier solutions); the results
/// written into `out` (absent or empty, or replaced with `force`), `cycles`
/// gait cycles in the OpenSim files (SIM.toml's `output_cycles`), the
/// muscle-geometry surrogates shared through `surrogate_cache` (a folder;
/// default `out`'s .surrogates). Returns summary.json's text. The GIL is released while IPOPT runs.
#[pyfunction]
#[pyo3(signature = (model, out, config=None, speed=None, guesses=None, mesh=None, max_iter=None, force=false, progress=None, cycles=None, personalization=None, variant=None, jobs=None, surrogate_cache=None))]
#[allow(clippy::too_many_arguments)]
fn simulate(
    py: Python<'_>,
    model: &str,
    out: &str,
    config: Option<&str>,
    speed: Option<f64>,
    guesses: Option<Vec<String>>,
    mesh: Option<usize>,
    max_iter: Option<i32>,
    force: bool,
    progress: Option<Py<PyAny>>,
    cycles: Option<usize>,
    personalization: Option<&str>,
    variant: Option<&str>,
    jobs: Option<usize>,
    surrogate_cache: Option<&str>,
) -> PyResult<String> {
    let (mut settings, mut solve) = match config {
        Some(c) => predgait_sim::config::read_config(Path::new(c)).map_err(err)?,
        None => (SimulationSettings::default(), SolveSettings::default()),
    };
    // The ranges the CLI's argument parsers check.
    if let Some(v) = speed {
        if v.is_nan() || v <= 0.0 {
            return Err(err(format!("speed: expected a positive number, found {v}")));
        }
        settings.speed = predgait_sim::config::speed_limit(v).map_err(|e| err(format!("speed: {e}")))?;
    }
    if let Some(n) = mesh {
        if n < 2 {
            return Err(err(format!("mesh: expected an integer ≥ 2, found {n}")));
        }
        settings.mesh_intervals = n;
    }
    if let Some(k) = max_iter {
        if k < 0 {
            return Err(err(format!("max_iter: expected an integer ≥ 0, found {k}")));
        }
        solve.max_iter = k;
    }
    if let Some(n) = cycles {
        if n < 1 {
            return Err(err(format!("cycles: expected an integer ≥ 1, found {n}")));
        }
        settings.output_cycles = n;
    }
    // A personalized variant, as `--personalization FILE --variant V`.
    let personalization = match (personalization, variant) {
        (Some(file), Some(v)) => {
            predgait_sim::personalization::apply_personalization(Path::new(file), v, &mut settings).map_err(err)?;
            Some(predgait_sim::personalization::PersonalizationChoice { file: PathBuf::from(file), variant: v.to_string() })
        }
        (None, None) => None,
        _ => return Err(err("personalization and variant go together")),
    };
    let guesses = guesses.unwrap_or_else(|| vec!["quasi-random".into()]);
    let jobs = match jobs {
        Some(0) => return Err(err("jobs: expected an integer ≥ 1, found 0")),
        Some(j) => j,
        None => 1,
    };
    let quiet = progress.is_none();
    let sim = Simulation {
        model: PathBuf::from(model),
        settings,
        solve,
        guesses,
        out: PathBuf::from(out),
        jobs,
        personalization,
        quiet,
        force,
        surrogate_cache: surrogate_cache.map(PathBuf::from),
    };
    let progress = PyProgress { callback: progress };
    let summary = py.allow_threads(|| sim.run(&InProcess, &progress)).map_err(err)?;
    serde_json::to_string(&summary).map_err(err)
}

/// `predgait personalize PARTICIPANT.toml --out DIR`: the eight models and
/// personalization.json; returns {"files", "warnings", "notes"} as JSON.
#[pyfunction]
fn personalize(participant: &str, out: &str) -> PyResult<String> {
    use predgait_personalize::{personalize, read_participant, Options};
    let part = read_participant(Path::new(participant)).map_err(err)?;
    let p = personalize(&part, &Options::default()).map_err(err)?;
    let written = p.write(Path::new(out)).map_err(err)?;
    let files: Vec<String> = written.iter().map(|f| f.display().to_string()).collect();
    to_text(&json!({"files": files, "warnings": p.warnings, "notes": p.notes}))
}

/// `predgait stats spm-paired --json` on rows of observations.
#[pyfunction]
#[pyo3(signature = (a, b, alpha=0.05, two_tailed=true))]
fn spm_paired(a: Vec<Vec<f64>>, b: Vec<Vec<f64>>, alpha: f64, two_tailed: bool) -> PyResult<String> {
    let t = predgait_study::ttest_paired(&a, &b).map_err(err)?;
    let inf = t.inference(alpha, two_tailed).map_err(err)?;
    to_text(&inf.to_json())
}

/// `predgait stats shapley --json` on the eight models' values (JSON text).
#[pyfunction]
fn shapley(values: &str) -> PyResult<String> {
    let v: Value = serde_json::from_str(values).map_err(|e| err(format!("invalid JSON: {e}")))?;
    let m = predgait_study::EightModels::from_json(&v).map_err(err)?;
    to_text(&predgait_study::shapley(&m).to_json())
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("PredgaitError", m.py().get_type::<PredgaitError>())?;
    m.add_function(wrap_pyfunction!(inspect, m)?)?;
    m.add_function(wrap_pyfunction!(eval, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(personalize, m)?)?;
    m.add_function(wrap_pyfunction!(spm_paired, m)?)?;
    m.add_function(wrap_pyfunction!(shapley, m)?)?;
    Ok(())
}
