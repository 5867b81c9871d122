//! `sweetspot._sweetspot`: the Python binding of the sweetspot library. Each function turns
//! its arguments into the library's types, runs the library with the GIL released, and hands
//! the results back: engine buffers as NumPy arrays without a copy, reports as dicts built
//! from the same JSON values the CLI prints. Broadcasting, shapes and the choice of how a
//! configuration was given live in the Python package (python/sweetspot/__init__.py).

use std::collections::HashMap;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::Duration;

use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use pyo3::IntoPyObjectExt;
use serde_json::Value;

use sweetspot::analysis::identify::{FitOptions, IncidentModel};
use sweetspot::analysis::record::Record;
use sweetspot::analysis::report;
use sweetspot::analysis::synth::SynthSpec;
use sweetspot::config::Config;
use sweetspot::engine::mc::McJob;
use sweetspot::engine::{
    self, Backend, Batch, CasePoint, Engine, EngineError, Model, ModelOptions, Quantity,
    SolverChoice,
};
use sweetspot::model::{Law, Objective};
use sweetspot::sample::axis::{check_value, Axis, Domain};
use sweetspot::{Error, InputError};

/// The library's errors as Python exceptions: bad input (the CLI's exit code 2) is a
/// ValueError with the CLI's message, the rest a RuntimeError.
fn py_err(e: impl Into<Error>) -> PyErr {
    let e = e.into();
    if e.exit_code() == 2 {
        PyValueError::new_err(e.to_string())
    } else {
        PyRuntimeError::new_err(e.to_string())
    }
}

/// Runs `work` on a thread of its own with the GIL released, while this thread looks for
/// signals every 50 ms: on Ctrl-C it sets `cancel` (the engine stops between rows, chunks or
/// blocks), waits for the worker and raises the KeyboardInterrupt.
fn interruptible<T: Send>(
    py: Python<'_>,
    cancel: &AtomicBool,
    work: impl FnOnce() -> T + Send,
) -> PyResult<T> {
    let (value, signal) = py.detach(|| {
        std::thread::scope(|s| {
            let (tx, rx) = mpsc::channel();
            s.spawn(move || {
                let _ = tx.send(work());
            });
            let mut signal: Option<PyErr> = None;
            loop {
                match rx.recv_timeout(Duration::from_millis(50)) {
                    Ok(v) => return (Some(v), signal),
                    Err(mpsc::RecvTimeoutError::Timeout) => {
                        if signal.is_none() {
                            if let Err(e) = Python::attach(|py| py.check_signals()) {
                                cancel.store(true, Ordering::Relaxed);
                                signal = Some(e);
                            }
                        }
                    }
                    Err(mpsc::RecvTimeoutError::Disconnected) => return (None, signal),
                }
            }
        })
    });
    if let Some(e) = signal {
        return Err(e);
    }
    value.ok_or_else(|| PyRuntimeError::new_err("the engine's thread ended without a result"))
}

/// A JSON value as Python objects (integers stay int, null is None).
fn to_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => (*b).into_bound_py_any(py)?,
        Value::Number(n) => match (n.as_i64(), n.as_u64()) {
            (Some(i), _) => i.into_bound_py_any(py)?,
            (None, Some(u)) => u.into_bound_py_any(py)?,
            _ => n.as_f64().unwrap_or(f64::NAN).into_bound_py_any(py)?,
        },
        Value::String(s) => s.as_str().into_bound_py_any(py)?,
        Value::Array(a) => {
            let items: PyResult<Vec<_>> = a.iter().map(|x| to_py(py, x)).collect();
            PyList::new(py, items?)?.into_any()
        }
        Value::Object(o) => {
            let d = PyDict::new(py);
            for (k, x) in o {
                d.set_item(k, to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

fn dict<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyDict>> {
    Ok(to_py(py, v)?.cast_into::<PyDict>()?)
}

fn array(py: Python<'_>, v: Vec<f64>) -> Bound<'_, PyArray1<f64>> {
    v.into_pyarray(py)
}

fn parse_backend(name: &str) -> PyResult<Backend> {
    match name {
        "auto" => Ok(Backend::Auto),
        "cpu" => Ok(Backend::Cpu),
        "gpu" => Ok(Backend::Gpu),
        _ => Err(py_err(InputError::new(
            "backend",
            name,
            "unknown backend (one of auto, gpu, cpu)",
        ))),
    }
}

fn parse_solver(name: &str) -> PyResult<SolverChoice> {
    match name {
        "auto" => Ok(SolverChoice::Auto),
        "closed" => Ok(SolverChoice::Closed),
        "transient" => Ok(SolverChoice::Transient),
        _ => Err(py_err(InputError::new(
            "solver",
            name,
            "unknown solver (one of auto, closed, transient)",
        ))),
    }
}

/// An axis from `LO:HI:N[:log]` (or one number) for argument `name`.
fn axis(name: &str, text: &str, domain: Domain) -> PyResult<Axis> {
    Axis::parse(name, text, domain).map_err(py_err)
}

/// The model keyword arguments shared by evaluate, grid, point and ridge.
#[derive(Clone)]
struct ModelKw {
    pulse: String,
    gamma: f64,
    bit_length: Option<f64>,
    solver: String,
    steps: Option<u32>,
    tol: Option<f64>,
    passes: Option<u32>,
    residual_tol: f64,
}

/// `objective` by name (docs/model.md §6).
fn parse_objective(name: &str) -> PyResult<Objective> {
    match name {
        "eta" => Ok(Objective::Eta),
        "eta_frag" => Ok(Objective::EtaFrag),
        _ => Err(py_err(InputError::new(
            "objective",
            name,
            "unknown objective (one of eta, eta_frag)",
        ))),
    }
}

/// `objective` by name, or None for the configuration's own (else eta).
fn parse_objective_opt(name: Option<&str>) -> PyResult<Option<Objective>> {
    name.map(parse_objective).transpose()
}

/// The warnings of a run as a Python list of strings (the Python package issues them with
/// `warnings.warn`; the CLI prints them on stderr).
fn warning_list<'py>(py: Python<'py>, w: &[String]) -> PyResult<Bound<'py, PyList>> {
    PyList::new(
        py,
        w.iter().map(|s| s.strip_prefix("warning: ").unwrap_or(s)),
    )
}

impl ModelKw {
    fn model(&self) -> PyResult<(Model, sweetspot::sample::pulse_spec::PulseSpec)> {
        self.model_with(None, None)
    }

    /// The model with T* from SI inputs and the bit's round trip from its length in m.
    fn model_with(
        &self,
        si_time_scale: Option<f64>,
        tau_b: Option<f64>,
    ) -> PyResult<(Model, sweetspot::sample::pulse_spec::PulseSpec)> {
        let opts = ModelOptions {
            pulse: self.pulse.clone(),
            gamma: self.gamma,
            solver: parse_solver(&self.solver)?,
            steps: self.steps,
            tol: self.tol,
            bit_length: self.bit_length,
            passes: self.passes,
            residual_tol: self.residual_tol,
            ..ModelOptions::default()
        };
        opts.model(si_time_scale, tau_b).map_err(py_err)
    }
}

/// The engine for `backend` and the work in `batch` (as the CLI chooses it, without its
/// messages on stderr).
fn engine_for(
    backend_name: &str,
    model: &Model,
    closed_cases: Option<u64>,
) -> PyResult<Box<dyn Engine>> {
    let b = parse_backend(backend_name)?;
    let b = match engine::gpu::cpu_only_model(model) {
        None => b,
        Some(what) => engine::select::cpu_only_work(b, what, false),
    };
    engine::select::select_for(b, None, closed_cases, false).map_err(py_err)
}

/// Evaluates `batch` on the engine chosen by `backend`, interruptibly; the engine's buffer
/// becomes the array.
fn run_batch<'py>(
    py: Python<'py>,
    backend_name: &str,
    batch: Batch,
) -> PyResult<Bound<'py, PyArray1<f32>>> {
    let closed = batch.model.uses_closed_form().then_some(batch.len() as u64);
    let engine = engine_for(backend_name, &batch.model, closed)?;
    let cancel = AtomicBool::new(false);
    let values = interruptible(py, &cancel, || engine.evaluate_until(&batch, &cancel))?;
    match values {
        Ok(v) => Ok(PyArray1::from_vec(py, v)),
        Err(EngineError::Cancelled) => Err(PyRuntimeError::new_err("cancelled")),
        Err(e) => Err(py_err(e)),
    }
}

/// One quantity for the cases (kappa[i], lam[i]) of two equal-length float64 arrays.
#[pyfunction]
#[pyo3(signature = (kappa, lam, quantity, pulse, gamma, bit_length, solver, steps, tol, passes, residual_tol, backend))]
#[allow(clippy::too_many_arguments)]
fn evaluate<'py>(
    py: Python<'py>,
    kappa: PyReadonlyArray1<'py, f64>,
    lam: PyReadonlyArray1<'py, f64>,
    quantity: &str,
    pulse: String,
    gamma: f64,
    bit_length: Option<f64>,
    solver: String,
    steps: Option<u32>,
    tol: Option<f64>,
    passes: Option<u32>,
    residual_tol: f64,
    backend: &str,
) -> PyResult<Bound<'py, PyArray1<f32>>> {
    let q = Quantity::parse(quantity)
        .map_err(|e| py_err(InputError::new("quantity", e.value, e.reason)))?;
    let kw = ModelKw {
        pulse,
        gamma,
        bit_length,
        solver,
        steps,
        tol,
        passes,
        residual_tol,
    };
    let (model, spec) = kw.model()?;
    if spec.sweep.is_some() {
        return Err(py_err(InputError::new(
            "pulse",
            &kw.pulse,
            "evaluate takes one profile: sweep its parameter with grid",
        )));
    }
    let (k, l) = (kappa.as_slice()?, lam.as_slice()?);
    if k.len() != l.len() {
        return Err(py_err(InputError::new(
            "lam",
            l.len(),
            format!("cases: kappa has {}", k.len()),
        )));
    }
    let mut cases = Vec::with_capacity(k.len());
    for (&kappa, &lambda) in k.iter().zip(l) {
        check_value("kappa", kappa, Domain::Positive).map_err(py_err)?;
        check_value("lam", lambda, Domain::NonNegative).map_err(py_err)?;
        cases.push(CasePoint { kappa, lambda });
    }
    run_batch(py, backend, Batch::list(cases, q).with_model(model))
}

/// One quantity over the grid of two axes `LO:HI:N[:log]`, row-major (n_rows, n_kappa).
#[pyfunction]
#[pyo3(signature = (kappa_axis, lam_axis, quantity, pulse, gamma, bit_length, solver, steps, tol, passes, residual_tol, backend))]
#[allow(clippy::too_many_arguments)]
fn grid<'py>(
    py: Python<'py>,
    kappa_axis: &str,
    lam_axis: &str,
    quantity: &str,
    pulse: String,
    gamma: f64,
    bit_length: Option<f64>,
    solver: String,
    steps: Option<u32>,
    tol: Option<f64>,
    passes: Option<u32>,
    residual_tol: f64,
    backend: &str,
) -> PyResult<(Bound<'py, PyArray1<f32>>, usize, usize)> {
    let q = Quantity::parse(quantity)
        .map_err(|e| py_err(InputError::new("quantity", e.value, e.reason)))?;
    let kappa = axis("kappa_axis", kappa_axis, Domain::Positive)?;
    let lam = axis("lam_axis", lam_axis, Domain::NonNegative)?;
    let kw = ModelKw {
        pulse,
        gamma,
        bit_length,
        solver,
        steps,
        tol,
        passes,
        residual_tol,
    };
    let (mut model, _) = kw.model()?;
    let rows = Batch::map_rows(lam, &mut model).map_err(py_err)?;
    let cases = (kappa.n as u64).saturating_mul(rows.n as u64);
    engine::check_host_memory(
        &format!(
            "kappa_axis x lam_axis grid of {} x {} cases",
            kappa.n, rows.n
        ),
        cases.saturating_mul(4),
    )
    .map_err(py_err)?;
    let batch = Batch::grid(kappa, rows, q).with_model(model);
    Ok((run_batch(py, backend, batch)?, rows.n, kappa.n))
}

/// The axis values of `LO:HI:N[:log]`, as the engine computes them.
#[pyfunction]
#[pyo3(signature = (text, name, non_negative))]
fn axis_values<'py>(
    py: Python<'py>,
    text: &str,
    name: &str,
    non_negative: bool,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let domain = if non_negative {
        Domain::NonNegative
    } else {
        Domain::Positive
    };
    Ok(array(py, axis(name, text, domain)?.values()))
}

/// Every output for one case (`point --json`) and its one-pass waves.
#[pyfunction]
#[pyo3(signature = (kappa, lam, pulse, gamma, bit_length, solver, steps, tol, passes, residual_tol, si, rock_contact))]
#[allow(clippy::too_many_arguments)]
fn point<'py>(
    py: Python<'py>,
    kappa: Option<f64>,
    lam: Option<f64>,
    pulse: String,
    gamma: f64,
    bit_length: Option<f64>,
    solver: String,
    steps: Option<u32>,
    tol: Option<f64>,
    passes: Option<u32>,
    residual_tol: f64,
    si: HashMap<String, f64>,
    rock_contact: Option<String>,
) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyList>)> {
    if let Some(k) = kappa {
        check_value("kappa", k, Domain::Positive).map_err(py_err)?;
    }
    if let Some(l) = lam {
        check_value("lam", l, Domain::NonNegative).map_err(py_err)?;
    }
    let get = |key: &str| si.get(key).copied();
    let contact = match rock_contact.as_deref() {
        None => None,
        Some("column") => Some(report::ContactKind::Column),
        Some("half-space") => Some(report::ContactKind::HalfSpace),
        Some(other) => {
            return Err(py_err(InputError::new(
                "rock_contact",
                other,
                "unknown rock contact (one of column, half-space)",
            )))
        }
    };
    let inputs = report::SiInputs {
        hammer_mass: get("hammer_mass"),
        impact_velocity: get("impact_velocity"),
        bit_modulus: get("bit_modulus"),
        bit_density: get("bit_density"),
        bit_area: get("bit_area"),
        rock_modulus: get("rock_modulus"),
        rock_density: get("rock_density"),
        rock_contact: contact,
        rock_area: get("rock_area"),
        buttons: get("buttons"),
        button_radius: get("button_radius"),
        rock_poisson: get("rock_poisson"),
        stiffness: get("stiffness"),
        bit_length_m: get("bit_length_m"),
    };
    let case = report::point_inputs(kappa, lam, &inputs).map_err(py_err)?;
    let (kappa, lam, physical) = (case.kappa, case.lambda, case.physical);
    let time_scale = physical.map(|p| p.scaled().time_scale);
    let kw = ModelKw {
        pulse,
        gamma,
        bit_length,
        solver,
        steps,
        tol,
        passes,
        residual_tol,
    };
    let (model, spec) = kw.model_with(time_scale, case.tau_b)?;
    if spec.sweep.is_some() {
        return Err(py_err(InputError::new(
            "pulse",
            &kw.pulse,
            "point evaluates one case: give one parameter value (sweeps are for grid)",
        )));
    }
    let (run, waves) = py.detach(|| {
        (
            report::point(kappa, lam, physical.as_ref(), &model),
            report::point_waves(kappa, lam, &model),
        )
    });
    let d = dict(py, &run.json)?;
    match waves {
        Some(w) => {
            let wd = PyDict::new(py);
            wd.set_item("t", array(py, w.t))?;
            wd.set_item("f_i", array(py, w.f_i))?;
            wd.set_item("f_r", array(py, w.f_r))?;
            wd.set_item("f_t", array(py, w.f_t))?;
            d.set_item("waves", wd)?;
        }
        None => d.set_item("waves", py.None())?,
    }
    let mut warnings = run.warnings;
    if kw.steps.is_some() && model.uses_closed_form() {
        warnings.push("steps has no effect: this case runs on the closed form (give solver=\"transient\" to step it)".into());
    }
    Ok((d, warning_list(py, &warnings)?))
}

/// The optimum ridge and the critical impedance ratio (`ridge --json`).
#[pyfunction]
#[pyo3(signature = (lam_axis, kappa_min, kappa_max, objective, pulse, gamma, bit_length, solver, steps, tol, passes, residual_tol, backend))]
#[allow(clippy::too_many_arguments)]
fn ridge<'py>(
    py: Python<'py>,
    lam_axis: &str,
    kappa_min: f64,
    kappa_max: f64,
    objective: &str,
    pulse: String,
    gamma: f64,
    bit_length: Option<f64>,
    solver: String,
    steps: Option<u32>,
    tol: Option<f64>,
    passes: Option<u32>,
    residual_tol: f64,
    backend: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let lam = axis("lam", lam_axis, Domain::NonNegative)?;
    let objective = parse_objective(objective)?;
    report::ridge_range(kappa_min, kappa_max).map_err(py_err)?;
    report::ridge_memory(lam.n).map_err(py_err)?;
    let kw = ModelKw {
        pulse,
        gamma,
        bit_length,
        solver,
        steps,
        tol,
        passes,
        residual_tol,
    };
    let (model, _) = kw.model()?;
    report::ridge_model(&model, &kw.pulse).map_err(py_err)?;
    let engine = engine_for(backend, &model, None)?;
    let cancel = AtomicBool::new(false);
    let run = interruptible(py, &cancel, || {
        report::ridge(
            engine.as_ref(),
            lam,
            kappa_min,
            kappa_max,
            &model,
            objective,
        )
    })?
    .map_err(py_err)?;
    dict(py, &run.json())
}

/// A configuration given as a file path, TOML text or JSON text (from a dict).
fn load_config(config: &str, kind: &str) -> PyResult<Config> {
    let parsed = match kind {
        "path" => Config::load("config", Path::new(config)),
        "toml" => Config::parse("config", config),
        "json" => {
            let v: Value = serde_json::from_str(config)
                .map_err(|e| py_err(InputError::new("config", "(dict)", e.to_string())))?;
            let text = toml::to_string(&v).map_err(|e| {
                py_err(InputError::new(
                    "config",
                    "(dict)",
                    format!("cannot be written as TOML: {e}"),
                ))
            })?;
            Config::parse("config", &text)
        }
        _ => Err(InputError::new("config", kind, "unknown kind")),
    };
    parsed.map_err(py_err)
}

/// A configuration and its TOML text (what `calibrate` writes back with fitted numbers).
fn load_config_text(config: &str, kind: &str) -> PyResult<(Config, String)> {
    let text = match kind {
        "path" => std::fs::read_to_string(config).map_err(|e| {
            py_err(InputError::new(
                "config",
                config,
                format!("cannot be read ({e})"),
            ))
        })?,
        "toml" => config.to_string(),
        "json" => {
            let v: Value = serde_json::from_str(config)
                .map_err(|e| py_err(InputError::new("config", "(dict)", e.to_string())))?;
            toml::to_string(&v).map_err(|e| {
                py_err(InputError::new(
                    "config",
                    "(dict)",
                    format!("cannot be written as TOML: {e}"),
                ))
            })?
        }
        _ => return Err(py_err(InputError::new("config", kind, "unknown kind"))),
    };
    let name = if kind == "path" { config } else { "config" };
    let parsed = Config::parse(name, &text).map_err(py_err)?;
    Ok((parsed, text))
}

/// The configuration's keys fitted to a ROP log (`calibrate --json`), and the fitted TOML
/// (None where a key is not identifiable). `log` is the log's CSV text.
#[pyfunction]
#[pyo3(signature = (config, kind, log, fit, objective))]
fn calibrate<'py>(
    py: Python<'py>,
    config: &str,
    kind: &str,
    log: &str,
    fit: Option<Vec<String>>,
    objective: Option<&str>,
) -> PyResult<(Bound<'py, PyDict>, Option<String>)> {
    use sweetspot::analysis::calibrate::{calibrate, default_keys, CalibrationInput, RopLog};
    let objective = parse_objective_opt(objective)?;
    let (config, text) = load_config_text(config, kind)?;
    let log = RopLog::parse("log", log).map_err(py_err)?;
    let keys = match fit {
        Some(k) if !k.is_empty() => k.iter().map(|k| k.trim().to_string()).collect(),
        _ => default_keys(&config).map_err(py_err)?,
    };
    let cal = py
        .detach(|| {
            calibrate(&CalibrationInput {
                config: &config,
                text: &text,
                log: &log,
                log_name: "log",
                keys: &keys,
                objective,
            })
        })
        .map_err(py_err)?;
    let fitted = cal.identifiable().then(|| cal.fitted_text.clone());
    Ok((dict(py, &cal.json())?, fitted))
}

/// ROP against WOB and the sweet spot for a configuration (`wob --json`).
#[pyfunction]
#[pyo3(signature = (config, kind, mc, seed, objective))]
fn wob<'py>(
    py: Python<'py>,
    config: &str,
    kind: &str,
    mc: Option<u64>,
    seed: u64,
    objective: Option<&str>,
) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyList>)> {
    let objective = parse_objective_opt(objective)?;
    let config = load_config(config, kind)?;
    if let Some(n) = mc {
        report::check_samples("mc", n).map_err(py_err)?;
    }
    let cancel = AtomicBool::new(false);
    let run = interruptible(py, &cancel, || {
        report::wob(&sweetspot::engine::CpuEngine, &config, objective, mc, seed)
    })?
    .map_err(py_err)?;
    let mut warnings = Vec::new();
    if !run.interior {
        warnings.push(format!(
            "ROP is largest at the end of wob.range ({} N): no interior sweet spot in this range",
            run.spot.wob
        ));
    }
    if run.mc.is_some() && run.nothing_uncertain {
        warnings.push(
            "mc: the configuration has no distributions; the bands are the nominal curve".into(),
        );
    }
    Ok((dict(py, &run.json())?, warning_list(py, &warnings)?))
}

/// Monte Carlo statistics at one WOB or at each sample's sweet spot (`mc [--at sweet-spot]
/// --json`), or the Sobol indices (`mc --sobol --json`).
#[pyfunction]
#[pyo3(signature = (config, kind, n, seed, sobol, wob, bootstrap, backend, objective, at))]
#[allow(clippy::too_many_arguments)]
fn mc<'py>(
    py: Python<'py>,
    config: &str,
    kind: &str,
    n: u64,
    seed: u64,
    sobol: bool,
    wob: Option<f64>,
    bootstrap: u32,
    backend: &str,
    objective: Option<&str>,
    at: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let objective = parse_objective_opt(objective)?;
    let config = load_config(config, kind)?;
    let n = report::check_samples("n", n).map_err(py_err)?;
    // As `mc --at`: "sweet-spot" searches each sample's sweet spot over the [wob] range.
    let at_spot = match (at, wob) {
        ("wob", _) => None,
        ("sweet-spot", Some(w)) => {
            return Err(py_err(InputError::new(
                "wob",
                w,
                "excludes at=\"sweet-spot\" (each sample runs at its own sweet spot)",
            )))
        }
        ("sweet-spot", None) => Some(report::sweet_range(&config, "at").map_err(py_err)?),
        (other, _) => {
            return Err(py_err(InputError::new(
                "at",
                other,
                "must be \"wob\" or \"sweet-spot\"",
            )))
        }
    };
    let wob = match at_spot {
        Some(_) => f64::NAN,
        None => report::mc_wob(&config, wob).map_err(py_err)?,
    };
    let space = config.space();
    let objective = config.objective_or(objective);
    let cancel = AtomicBool::new(false);
    if sobol {
        if !(10..=10_000).contains(&bootstrap) {
            return Err(py_err(InputError::new(
                "bootstrap",
                bootstrap,
                "must be in 10..=10000",
            )));
        }
        // Every output, the sweet-spot WOB too when the configuration has a [wob] range (as
        // `mc --sobol`).
        let range = config.wob_range.as_ref().map(|r| r.value);
        let run = interruptible(py, &cancel, || {
            report::sobol(
                &sweetspot::engine::CpuEngine,
                &config.file,
                &space,
                wob,
                at_spot.is_some(),
                range,
                n,
                seed,
                bootstrap,
                objective,
            )
        })?
        .map_err(py_err)?;
        return dict(py, &run.json());
    }
    let b = parse_backend(backend)?;
    let keys = space.uncertain_keys();
    let (summary, spots) = match at_spot {
        Some(axis) => {
            let (summary, spots) = interruptible(py, &cancel, || {
                report::mc_at_sweet_spot(
                    &sweetspot::engine::CpuEngine,
                    &space,
                    axis,
                    n,
                    seed,
                    objective,
                )
            })?
            .map_err(py_err)?;
            (summary, Some(spots))
        }
        None => {
            let job = McJob::with_objective(space, wob, seed, n, objective);
            let samples = job.blocks() * engine::mc::MC_BLOCK;
            // Beyond the closed form (sample::space::Physics) the samples run on the CPU's
            // solvers: the GPU Monte Carlo kernel is the closed form.
            let b = if job.space.physics.is_some() {
                engine::Backend::Cpu
            } else {
                b
            };
            let engine =
                engine::select::select_for(b, None, Some(samples), false).map_err(py_err)?;
            let summary = interruptible(py, &cancel, || {
                engine.monte_carlo_until(&job, 0..job.blocks(), &cancel)
            })?
            .map_err(py_err)?;
            (summary, None)
        }
    };
    let meta = report::McMeta {
        file: config.file.clone(),
        keys,
        seed,
        n,
        wob,
        objective,
        spots,
    };
    dict(py, &report::mc_json(&meta, &summary))
}

/// Fits kappa, lambda (and gamma, a shift) to measured waves (`identify --json`), with the
/// waves of the fit.
#[pyfunction]
#[pyo3(signature = (t, f_i, f_r, kappa_axis, lam_axis, gamma, fit_gamma, align, align_steps, coarse, trim, eq16_threshold, baseline, window, backend, incident))]
#[allow(clippy::too_many_arguments)]
fn identify<'py>(
    py: Python<'py>,
    t: PyReadonlyArray1<'py, f64>,
    f_i: PyReadonlyArray1<'py, f64>,
    f_r: PyReadonlyArray1<'py, f64>,
    kappa_axis: &str,
    lam_axis: &str,
    gamma: f64,
    fit_gamma: bool,
    align: f64,
    align_steps: usize,
    coarse: usize,
    trim: f64,
    eq16_threshold: f64,
    baseline: Option<f64>,
    window: Option<(f64, f64)>,
    backend: &str,
    incident: &str,
) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyList>)> {
    // The incident wave that drives the model (docs/model.md §12), as `--incident`.
    let incident = match incident {
        "bootstrap" => IncidentModel::Bootstrap,
        "joint" => IncidentModel::Joint,
        "measured" => IncidentModel::Measured,
        other => {
            return Err(py_err(InputError::new(
                "incident",
                other,
                "must be 'bootstrap', 'joint' or 'measured'",
            )))
        }
    };
    let (t, f_i, f_r) = (
        t.as_slice()?.to_vec(),
        f_i.as_slice()?.to_vec(),
        f_r.as_slice()?.to_vec(),
    );
    let rec = Record::from_columns(t, f_i, f_r)
        .map_err(|r| py_err(InputError::new("t, f_i, f_r", "(arrays)", r)))?;
    if let Some((a, b)) = window {
        if !(a.is_finite() && b.is_finite() && b > a) {
            return Err(py_err(InputError::new(
                "window",
                format!("({a}, {b})"),
                "T1 must be above T0, both finite",
            )));
        }
    }
    if let Some(b) = baseline {
        check_value("baseline", b, Domain::Positive).map_err(py_err)?;
    }
    let prep = report::Preparation {
        baseline: baseline.map(|b| (b, b)),
        window: window.map(|(a, b)| ((a, b), format!("{a}:{b}"))),
    };
    let opts = FitOptions {
        kappa: axis("kappa_axis", kappa_axis, Domain::Positive)?,
        lambda: axis("lam_axis", lam_axis, Domain::NonNegative)?,
        gamma,
        fit_gamma,
        align,
        align_steps,
        coarse,
        trim,
        incident,
    };
    let engine = engine::select_with(parse_backend(backend)?, None, false).map_err(py_err)?;
    let cancel = AtomicBool::new(false);
    let id = interruptible(py, &cancel, || {
        report::identify(
            engine.as_ref(),
            rec,
            &prep,
            &opts,
            eq16_threshold,
            "f_i, f_r",
        )
    })?
    .map_err(py_err)?;
    let d = dict(
        py,
        &id.json(&report::IdentifyContext::default(), &engine.describe()),
    )?;
    let warnings: Vec<String> = id
        .record_warnings
        .iter()
        .chain(&id.edge_warnings)
        .cloned()
        .collect();
    let report::Identified {
        rec,
        fit: f,
        lambda_eq16,
        ..
    } = id;
    let residual: Vec<f64> = f
        .model
        .iter()
        .zip(&f.measured)
        .map(|(m, x)| m - x)
        .collect();
    let w = PyDict::new(py);
    w.set_item("t", array(py, rec.t))?;
    w.set_item("f_i", array(py, rec.fi))?;
    w.set_item("f_r", array(py, f.measured))?;
    w.set_item("f_r_model", array(py, f.model))?;
    w.set_item("residual", array(py, residual))?;
    w.set_item("lambda_eq16", array(py, lambda_eq16))?;
    d.set_item("waves", w)?;
    Ok((d, warning_list(py, &warnings)?))
}

/// Synthetic measured waves for a known interface (`synth --json` and the record itself).
#[pyfunction]
#[pyo3(signature = (kappa, lam, gamma, pulse, noise, seed, samples, duration, pre))]
#[allow(clippy::too_many_arguments)]
fn synth<'py>(
    py: Python<'py>,
    kappa: f64,
    lam: f64,
    gamma: f64,
    pulse: &str,
    noise: f64,
    seed: u64,
    samples: usize,
    duration: f64,
    pre: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let pulse = report::synth_pulse(pulse).map_err(py_err)?;
    let spec = SynthSpec {
        law: Law {
            kappa,
            lambda: lam,
            gamma,
        },
        pulse,
        samples,
        duration,
        pre,
        noise,
        seed,
    };
    let s = py.detach(|| report::synthesise(spec)).map_err(py_err)?;
    let d = dict(py, &s.json(None))?;
    d.set_item("t", array(py, s.noisy.t))?;
    d.set_item("f_i", array(py, s.noisy.fi))?;
    d.set_item("f_r", array(py, s.noisy.fr))?;
    Ok(d)
}

/// The library's version.
#[pyfunction]
fn version() -> &'static str {
    env!("CARGO_PKG_VERSION")
}

#[pymodule]
fn _sweetspot(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(grid, m)?)?;
    m.add_function(wrap_pyfunction!(axis_values, m)?)?;
    m.add_function(wrap_pyfunction!(point, m)?)?;
    m.add_function(wrap_pyfunction!(ridge, m)?)?;
    m.add_function(wrap_pyfunction!(wob, m)?)?;
    m.add_function(wrap_pyfunction!(calibrate, m)?)?;
    m.add_function(wrap_pyfunction!(mc, m)?)?;
    m.add_function(wrap_pyfunction!(identify, m)?)?;
    m.add_function(wrap_pyfunction!(synth, m)?)?;
    m.add_function(wrap_pyfunction!(version, m)?)?;
    // The library's defaults, for the Python signatures.
    let d = PyDict::new(m.py());
    d.set_item("accuracy", sweetspot::model::pulse::DEFAULT_ACCURACY)?;
    d.set_item("max_tol", sweetspot::model::pulse::MAX_TOL)?;
    d.set_item("align_steps", sweetspot::analysis::identify::ALIGN_STEPS)?;
    d.set_item("coarse", sweetspot::analysis::identify::COARSE_SAMPLES)?;
    d.set_item("trim", sweetspot::analysis::identify::TRIM_LEVEL)?;
    d.set_item("eq16_threshold", sweetspot::analysis::eq16::THRESHOLD)?;
    m.add("DEFAULTS", d)?;
    Ok(())
}
