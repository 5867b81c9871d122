//! The JSON objects that the commands print with `--json` and the Python binding returns as
//! dicts, built in one place so that both give the same values (and the CLI's output stays
//! as it was). Each function takes checked inputs; the checks that name a flag live with them.

use std::path::Path;

use rayon::prelude::*;
use serde_json::{json, Value};

use super::eq16::{eq16, Eq16};
use super::identify::{fit, Fit, FitError, FitOptions};
use super::record::Record;
use super::ridge::{lambda_critical, ridge_with, RidgeRow};
use super::sobol::{sobol_indices, SobolIndex};
use super::stats::quantile_sorted;
use super::sweetspot::maximise;
use super::synth::{synth, SynthSpec};
use crate::config::Config;
use crate::engine::mc::{McSummary, MC_QUANTITIES};
use crate::engine::{check_host_memory, Engine, Model};
use crate::model::{closed_form, reflections, transient, BitRing, Law, Physical, Steps, WobPoint};
use crate::sample::rng::seed_key;
use crate::sample::space::Space;
use crate::sample::Axis;
use crate::InputError;

// ---------------------------------------------------------------------------------------
// point

/// Every output for one case (`point --json`): the closed form, the one-pass time-stepped
/// solver with its step-error estimate, or the multiple-reflection solver (docs/model.md
/// §4, §7, §8), and with SI inputs their values in SI units.
pub fn point(kappa: f64, lambda: f64, physical: Option<&Physical>, model: &Model) -> Value {
    let law = Law {
        kappa,
        lambda,
        gamma: model.gamma,
    };
    let mut out;
    let (ft_max, eta) = if model.uses_closed_form() {
        let c = closed_form(kappa, lambda);
        out = json!({
            "kappa": kappa,
            "lambda": lambda,
            "eta": c.eta,
            "eta_frag": c.eta_frag,
            "eta_rad": c.eta_rad,
            "eta_refl": c.eta_refl,
            "ft_max": c.ft_max,
            "tau_p": c.tau_p,
            "solver": "closed",
        });
        (c.ft_max, c.eta)
    } else if let Some(bit) = model.bit {
        let d = reflections::steps_per_trip(bit.tau_b, bit.steps_per_trip);
        let mut ring = BitRing::new();
        let r = reflections::reflections(&law, bit.tau_b, d, bit.stop, &mut ring);
        out = json!({
            "kappa": kappa,
            "lambda": lambda,
            "gamma": model.gamma,
            "pulse": model.pulse.spec(),
            "bit_round_trip": bit.tau_b,
            "eta": r.eta_total,
            "eta_frag": r.eta_frag,
            "eta_rad": r.eta_rad,
            "ft_max": r.ft_max,
            "tau_p": r.tau_p,
            "passes": r.passes,
            "eta_total": r.eta_total,
            "rebound": r.rebound,
            "residual": r.residual,
            "sampling_defect": r.defect,
            "hammer_velocity": r.hammer_velocity,
            "separations": r.separations,
            "recontacts": r.recontacts,
            "steps_per_trip": r.steps_per_trip,
            "steps": r.steps,
            "solver": "transient",
        });
        (r.ft_max, r.eta_total)
    } else {
        let t = transient(&law, &model.pulse.incident(model.steps), None);
        // Error estimate for automatic steps: the same run with 4x the tolerance (2x the
        // steps' size; the error is O(h^2) or smaller, so the difference bounds it).
        let estimate = match model.steps {
            Steps::Auto { tol } => {
                let coarse = transient(
                    &law,
                    &model.pulse.incident(Steps::Auto { tol: 4.0 * tol }),
                    None,
                );
                Some((coarse.eta - t.eta).abs())
            }
            Steps::Fixed(_) => None,
        };
        out = json!({
            "kappa": kappa,
            "lambda": lambda,
            "gamma": model.gamma,
            "pulse": model.pulse.spec(),
            "eta": t.eta,
            "eta_frag": t.eta_frag,
            "eta_rad": t.eta_rad,
            "eta_refl": t.eta_refl,
            "ft_max": t.ft_max,
            "tau_p": t.tau_p,
            "incident": t.incident,
            "steps": t.steps,
            "error_estimate": estimate,
            "solver": "transient",
        });
        (t.ft_max, t.eta)
    };
    if let Some(p) = physical {
        let s = p.scaled();
        let peak_force = ft_max * s.force_scale;
        let si = json!({
            "time_scale_s": s.time_scale,
            "force_scale_n": s.force_scale,
            "bar_speed_m_per_s": s.bar_speed,
            "impact_energy_j": s.impact_energy,
            "transmitted_energy_j": eta * s.impact_energy,
            "peak_force_n": peak_force,
            "peak_time_s": out["tau_p"].as_f64().unwrap_or(f64::NAN) * s.time_scale,
            // Spring law on loading: the penetration at the peak force.
            "penetration_m": peak_force / p.stiffness,
        });
        if let (Some(o), Some(si)) = (out.as_object_mut(), si.as_object()) {
            o.extend(si.clone());
        }
    }
    out
}

/// The waves of one pass at the interface, in units of T* and F* (docs/model.md §2, §7):
/// the incident wave's nodes `t`, `f_i` there, the reflected wave `f_r = f_t - f_i` from the
/// time-stepped solver, and the transmitted force `f_t`.
#[derive(Debug, Clone, PartialEq)]
pub struct Waves {
    pub t: Vec<f64>,
    pub f_i: Vec<f64>,
    pub f_r: Vec<f64>,
    pub f_t: Vec<f64>,
}

/// The one-pass waves of a case under `model`; None with multiple reflections (whose waves
/// live in the bit's ring, one pass after another).
pub fn point_waves(kappa: f64, lambda: f64, model: &Model) -> Option<Waves> {
    if model.bit.is_some() {
        return None;
    }
    let law = Law {
        kappa,
        lambda,
        gamma: model.gamma,
    };
    let inc = model.pulse.incident(model.steps);
    let mut f_r = vec![0.0; inc.t.len()];
    transient(&law, &inc, Some(&mut f_r));
    let f_t = inc.f.iter().zip(&f_r).map(|(i, r)| i + r).collect();
    Some(Waves {
        t: inc.t,
        f_i: inc.f,
        f_r,
        f_t,
    })
}

// ---------------------------------------------------------------------------------------
// ridge

/// Tolerance on the critical impedance ratio.
const LAMBDA_TOL: f64 = 1e-6;

/// The ridge over `lambdas` and the critical impedance ratio (`ridge --json`).
#[derive(Debug, Clone, PartialEq)]
pub struct RidgeRun {
    pub rows: Vec<RidgeRow>,
    /// The critical ratio from the closed form's slope at kappa_max; None for the
    /// time-stepped solver, whose step error is larger than that slope there.
    pub lambda_critical: Option<f64>,
    pub kappa_max: f64,
    pub model: String,
}

/// The kappa search range of the ridge.
pub fn ridge_range(kappa_min: f64, kappa_max: f64) -> Result<(), InputError> {
    if !(10.0..=1e8).contains(&kappa_max) {
        return Err(InputError::new("--kappa-max", kappa_max, "must be between 10 and 1e8 (beyond 1e8 the slope of eta at kappa_max falls below f64 rounding)"));
    }
    if !(kappa_min > 0.0 && kappa_min.is_finite()) {
        return Err(InputError::new(
            "--kappa-min",
            kappa_min,
            "must be greater than 0",
        ));
    }
    if kappa_min >= kappa_max / 10.0 {
        return Err(InputError::new(
            "--kappa-min",
            kappa_min,
            "must be below --kappa-max / 10",
        ));
    }
    Ok(())
}

/// The ridge runs over lambda: one profile, not a sweep of its parameter.
/// `pulse` is the profile as the user gave it.
pub fn ridge_model(model: &Model, pulse: &str) -> Result<(), InputError> {
    if model.pulse_axis.is_some() {
        return Err(InputError::new(
            "--pulse",
            pulse,
            "ridge runs over lambda: give one value of the pulse parameter",
        ));
    }
    Ok(())
}

/// The optimum kappa for each lambda of `lambdas` on [kappa_min, kappa_max] (docs/model.md
/// §4); the range is checked first (errors name --kappa-min and --kappa-max).
pub fn ridge(
    engine: &dyn Engine,
    lambdas: Axis,
    kappa_min: f64,
    kappa_max: f64,
    model: &Model,
) -> crate::Result<RidgeRun> {
    ridge_range(kappa_min, kappa_max)?;
    ridge_model(model, &model.pulse.spec())?;
    let rows = ridge_with(engine, lambdas, kappa_min, kappa_max, model)?;
    let lambda_critical = model
        .uses_closed_form()
        .then(|| lambda_critical(kappa_max, LAMBDA_TOL));
    Ok(RidgeRun {
        rows,
        lambda_critical,
        kappa_max,
        model: model.describe(),
    })
}

impl RidgeRun {
    pub fn json(&self) -> Value {
        json!({ "rows": self.rows, "lambda_critical": self.lambda_critical, "kappa_max": self.kappa_max, "model": self.model })
    }
}

// ---------------------------------------------------------------------------------------
// wob

/// The Monte Carlo part of a WOB sweep: P10/P50/P90 of ROP at each WOB and the sorted
/// sweet-spot WOB of every sample.
#[derive(Debug, Clone, PartialEq)]
pub struct WobMc {
    pub n: u64,
    pub bands: Vec<[f64; 3]>,
    pub spots: Vec<f64>,
}

/// ROP against WOB for a configuration's nominal inputs, the sweet spot, and optionally the
/// Monte Carlo over its uncertain inputs (`wob --json`, docs/model.md §10, §11).
#[derive(Debug, Clone, PartialEq)]
pub struct WobRun {
    pub axis: Axis,
    pub rows: Vec<WobPoint>,
    pub spot: WobPoint,
    /// Whether the sweet spot lies inside the range (false: ROP is largest at its end).
    pub interior: bool,
    pub mc: Option<WobMc>,
    pub seed: u64,
    /// Whether the configuration has no uncertain input (the bands are then the nominal curve).
    pub nothing_uncertain: bool,
}

/// P10, P50, P90 of sorted values.
pub fn bands(v: &[f64]) -> [f64; 3] {
    [
        quantile_sorted(v, 0.1),
        quantile_sorted(v, 0.5),
        quantile_sorted(v, 0.9),
    ]
}

/// The WOB range of a configuration that the closed form describes.
pub fn wob_axis(config: &Config) -> Result<Axis, InputError> {
    config.closed_form_only()?;
    config.wob_range.as_ref().map(|r| r.value).ok_or_else(|| {
        InputError::new(
            format!("{}: wob.range", config.file),
            "(missing)",
            "the wob command needs a [wob] section with range = \"LO:HI:N\"",
        )
    })
}

/// The WOB sweep of `config` (which needs a [wob] range and the closed form), with `mc`
/// samples of its uncertain inputs when given (sample i is the same rock at every WOB).
pub fn wob(config: &Config, mc: Option<u64>, seed: u64) -> crate::Result<WobRun> {
    let axis = wob_axis(config)?;
    let space = config.space();
    let wobs = axis.values();
    // The nominal case: every distribution at its mean.
    let rows: Vec<WobPoint> = wobs.iter().map(|&w| space.point(&space.base, w)).collect();
    let spot = maximise(|w| space.point(&space.base, w), axis.lo, axis.hi);
    let mc = match mc {
        None => None,
        Some(n) => {
            if n == 0 {
                return Err(
                    InputError::new("--mc", n, "must be a whole number of at least 1").into(),
                );
            }
            check_host_memory(
                &format!("--mc {n} over {} WOB points", wobs.len()),
                n.saturating_mul(8 * (wobs.len() as u64 + 1)),
            )?;
            let key = seed_key(seed);
            let per: Vec<(Vec<f64>, f64)> = (0..n)
                .into_par_iter()
                .map(|i| {
                    let mut v = space.base.clone();
                    space.draw(key, i, 0, &mut v);
                    let rops = wobs.iter().map(|&w| space.point(&v, w).rop).collect();
                    (
                        rops,
                        maximise(|w| space.point(&v, w), axis.lo, axis.hi).point.wob,
                    )
                })
                .collect();
            let mut b = Vec::with_capacity(wobs.len());
            let mut col = vec![0.0; per.len()];
            for j in 0..wobs.len() {
                for (c, p) in col.iter_mut().zip(&per) {
                    *c = p.0[j];
                }
                col.sort_by(f64::total_cmp);
                b.push(bands(&col));
            }
            let mut spots: Vec<f64> = per.iter().map(|p| p.1).collect();
            spots.sort_by(f64::total_cmp);
            Some(WobMc { n, bands: b, spots })
        }
    };
    Ok(WobRun {
        axis,
        rows,
        spot: spot.point,
        interior: spot.interior,
        mc,
        seed,
        nothing_uncertain: space.uncertain.is_empty(),
    })
}

fn wob_row(p: &WobPoint) -> Value {
    json!({"wob": p.wob, "stiffness": p.stiffness, "kappa": p.kappa, "lambda": p.lambda, "eta": p.eta, "energy": p.energy, "rop": p.rop})
}

impl WobRun {
    pub fn json(&self) -> Value {
        let s = &self.spot;
        let sweet = json!({"wob": s.wob, "rop": s.rop, "eta": s.eta, "kappa": s.kappa});
        let mut out =
            json!({"rows": self.rows.iter().map(wob_row).collect::<Vec<_>>(), "sweet_spot": sweet});
        if let Some(m) = &self.mc {
            let mean = m.spots.iter().sum::<f64>() / m.spots.len() as f64;
            let q = bands(&m.spots);
            out["mc"] = json!({
                "n": m.n, "seed": self.seed,
                "bands": self.axis.values().iter().zip(&m.bands).map(|(w, q)| json!({"wob": w, "p10": q[0], "p50": q[1], "p90": q[2]})).collect::<Vec<_>>(),
                "sweet_spot_wob": {"mean": mean, "p10": q[0], "p50": q[1], "p90": q[2]},
            });
        }
        out
    }
}

// ---------------------------------------------------------------------------------------
// mc

/// The WOB of a Monte Carlo run: `wob` checked against the configuration, or its
/// interface.wob_ref.
pub fn mc_wob(config: &Config, wob: Option<f64>) -> Result<f64, InputError> {
    match wob {
        Some(w) => config.check_wob("--wob", w),
        None => config.wob_ref().ok_or_else(|| {
            InputError::new(
                "--wob",
                "(missing)",
                "law = \"table\" without interface.wob_ref: give --wob",
            )
        }),
    }
}

/// What a Monte Carlo report names besides the statistics.
pub struct McMeta {
    pub file: String,
    pub keys: Vec<String>,
    pub seed: u64,
    pub n: u64,
    pub wob: f64,
}

/// The run's JSON object (`mc --json`, the same from `merge` of its shards).
pub fn mc_json(meta: &McMeta, s: &McSummary) -> Value {
    let mut out = serde_json::Map::new();
    out.insert("n".into(), json!(meta.n));
    out.insert("seed".into(), json!(meta.seed));
    out.insert("wob".into(), json!(meta.wob));
    out.insert("nonfinite".into(), json!(s.nonfinite));
    out.insert("uncertain".into(), json!(meta.keys));
    for (q, name) in MC_QUANTITIES.iter().enumerate() {
        let st = s.stats(q);
        out.insert((*name).into(), json!({"mean": st.mean, "std": st.std, "p5": st.p5, "p10": st.p10, "p50": st.p50, "p90": st.p90, "p95": st.p95}));
    }
    Value::Object(out)
}

/// The Sobol indices of eta at one WOB (`mc --sobol`, docs/model.md §11).
#[derive(Debug, Clone, PartialEq)]
pub struct SobolRun {
    pub keys: Vec<String>,
    pub indices: Vec<SobolIndex>,
    pub mean: f64,
    pub variance: f64,
    pub n: u64,
    pub seed: u64,
    pub wob: f64,
    pub bootstrap: u32,
    /// Model evaluations made.
    pub evaluations: usize,
}

/// Saltelli sampling of `space` at `wob`: row i has A from stream 0 and B from stream 1
/// (sample/space.rs layout), and the indices by Jansen's estimators with `bootstrap`
/// resamples for their 95% intervals.
pub fn sobol(
    file: &str,
    space: &Space,
    wob: f64,
    n: u64,
    seed: u64,
    bootstrap: u32,
) -> crate::Result<SobolRun> {
    let d = space.uncertain.len();
    if d == 0 {
        return Err(InputError::new(
            "--sobol",
            file,
            "the configuration has no distributions: nothing is uncertain",
        )
        .into());
    }
    // f(A), f(B) and f(AB_j) for every row, plus a bootstrap index vector.
    check_host_memory(
        &format!("--sobol with -n {n} and {d} uncertain inputs"),
        n.saturating_mul(8 * (d as u64 + 3)),
    )?;
    let key = seed_key(seed);
    let rows: Vec<(f64, f64, Vec<f64>)> = (0..n)
        .into_par_iter()
        .map(|i| {
            let (mut a, mut b) = (space.base.clone(), space.base.clone());
            space.draw(key, i, 0, &mut a);
            space.draw(key, i, 1, &mut b);
            let eta = |v: &[f64]| space.point(v, wob).eta;
            let fab = space
                .uncertain
                .iter()
                .map(|u| {
                    let mut x = a.clone();
                    x[u.slot] = b[u.slot];
                    eta(&x)
                })
                .collect();
            (eta(&a), eta(&b), fab)
        })
        .collect();
    let fa: Vec<f64> = rows.iter().map(|r| r.0).collect();
    let fb: Vec<f64> = rows.iter().map(|r| r.1).collect();
    let fab: Vec<Vec<f64>> = (0..d)
        .map(|j| rows.iter().map(|r| r.2[j]).collect())
        .collect();
    drop(rows);
    let (mean, variance, indices) = sobol_indices(&fa, &fb, &fab, bootstrap, seed);
    Ok(SobolRun {
        keys: space.uncertain_keys(),
        indices,
        mean,
        variance,
        n,
        seed,
        wob,
        bootstrap,
        evaluations: n as usize * (d + 2),
    })
}

impl SobolRun {
    pub fn json(&self) -> Value {
        let inputs: Vec<_> = self
            .keys
            .iter()
            .zip(&self.indices)
            .map(|(k, i)| json!({"key": k, "first": i.first, "first_ci": i.first_ci, "total": i.total, "total_ci": i.total_ci}))
            .collect();
        json!({"quantity": "eta", "n": self.n, "seed": self.seed, "wob": self.wob, "bootstrap": self.bootstrap, "mean": self.mean, "variance": self.variance, "inputs": inputs})
    }
}

// ---------------------------------------------------------------------------------------
// identify

/// A fit of the interface to a record and the paper's estimate on the aligned waves
/// (docs/model.md §12).
pub struct Identified {
    /// The record on its uniform step, time from 0.
    pub rec: Record,
    pub step: f64,
    /// Whether the record had to be resampled to a uniform step.
    pub resampled: bool,
    pub fit: Fit,
    pub eq16: Eq16,
    /// The paper's pointwise estimate at every node (NaN where undefined).
    pub lambda_eq16: Vec<f64>,
    /// The compared time window, T*.
    pub window: (f64, f64),
}

/// Baseline removal and a time window before the fit, in units of T*, with the values as
/// the user gave them for messages.
#[derive(Debug, Clone, Default)]
pub struct Preparation {
    /// (length in T*, as given).
    pub baseline: Option<(f64, f64)>,
    /// ((T0, T1) in T*, as given).
    pub window: Option<((f64, f64), String)>,
}

/// The ranges the CLI's parsers enforce, for callers that build the options directly.
fn check_fit_options(opts: &FitOptions, eq16_threshold: f64) -> Result<(), InputError> {
    use crate::sample::axis::{check_value, Domain};
    if opts.gamma.is_nan() || opts.gamma < 1.0 {
        return Err(InputError::new(
            "--gamma",
            opts.gamma,
            "must be at least 1 (or inf)",
        ));
    }
    check_value("--align", opts.align, Domain::NonNegative)?;
    check_value("--trim", opts.trim, Domain::NonNegative)?;
    check_value("--eq16-threshold", eq16_threshold, Domain::NonNegative)?;
    if !(2..=64).contains(&opts.align_steps) {
        return Err(InputError::new(
            "--align-steps",
            opts.align_steps,
            "must be in 2..=64",
        ));
    }
    if !(8..=100_000).contains(&opts.coarse) {
        return Err(InputError::new(
            "--coarse",
            opts.coarse,
            "must be in 8..=100000",
        ));
    }
    Ok(())
}

/// A sample count as the CLI's parsers take it: at least 1, at most 1e12.
pub fn check_samples(flag: &str, n: u64) -> Result<u64, InputError> {
    if !(1..=1_000_000_000_000).contains(&n) {
        return Err(InputError::new(
            flag,
            n,
            "must be a whole number from 1 to 1e12",
        ));
    }
    Ok(n)
}

/// Fits `rec` on `engine` after `prep`; the paper's estimate uses `eq16_threshold`.
pub fn identify(
    engine: &dyn Engine,
    mut rec: Record,
    prep: &Preparation,
    opts: &FitOptions,
    eq16_threshold: f64,
) -> crate::Result<Identified> {
    check_fit_options(opts, eq16_threshold)?;
    if let Some((b, given)) = prep.baseline {
        rec.remove_baseline(b)
            .map_err(|r| InputError::new("--baseline", given, r))?;
    }
    if let Some(((a, b), given)) = &prep.window {
        rec.window(*a, *b)
            .map_err(|r| InputError::new("--window", given, r))?;
    }
    let (mut rec, h, resampled) = rec.uniform();
    let t_start = rec.t[0];
    rec.t.iter_mut().for_each(|t| *t -= t_start);
    let f = fit(engine, &rec, h, opts).map_err(|e| match e {
        FitError::Options(i) => crate::Error::Input(i),
        FitError::Engine(e) => crate::Error::Engine(e),
    })?;
    // The paper's estimate on the aligned waves (the measured reflected wave at the fitted
    // shift), where both are defined.
    let ok: Vec<usize> = (0..rec.len())
        .filter(|&k| f.measured[k].is_finite())
        .collect();
    let aligned = Record {
        t: ok.iter().map(|&k| rec.t[k]).collect(),
        fi: ok.iter().map(|&k| rec.fi[k]).collect(),
        fr: ok.iter().map(|&k| f.measured[k]).collect(),
    };
    let e16 = eq16(&aligned, eq16_threshold);
    let mut l16 = vec![f64::NAN; rec.len()];
    for (j, &k) in ok.iter().enumerate() {
        l16[k] = e16.pointwise[j];
    }
    let window = (rec.t[f.compare.0], rec.t[f.compare.1 - 1]);
    Ok(Identified {
        rec,
        step: h,
        resampled,
        fit: f,
        eq16: e16,
        lambda_eq16: l16,
        window,
    })
}

/// The files and SI scales an identification report names.
#[derive(Debug, Clone, Default)]
pub struct IdentifyContext<'a> {
    pub input: Option<&'a Path>,
    pub waves: Option<&'a Path>,
    pub plot: Option<&'a Path>,
    pub landscape: Option<&'a Path>,
    /// (E A, c, m_h) when the stiffness can be given in N/m.
    pub stiffness: Option<(f64, f64, f64)>,
    pub time_scale: Option<f64>,
    pub force_scale: Option<f64>,
}

/// A number, "inf" for +infinity, null otherwise.
fn num(v: f64) -> Value {
    if v.is_finite() {
        json!(v)
    } else if v > 0.0 {
        json!("inf")
    } else {
        Value::Null
    }
}

fn pair(v: [f64; 2]) -> Value {
    json!([num(v[0]), num(v[1])])
}

impl Identified {
    /// `identify --json`.
    pub fn json(&self, ctx: &IdentifyContext, engine: &str) -> Value {
        let f = &self.fit;
        let e16 = &self.eq16;
        let peak = self.rec.incident_peak();
        let mut out = json!({
            "kappa": f.kappa.value,
            "kappa_ci": pair(f.kappa.ci),
            "lambda": f.lambda.value,
            "lambda_ci": pair(f.lambda.ci),
            "gamma": num(f.gamma.value),
            "gamma_fitted": f.gamma_fitted,
            "residual": f.residual,
            "residual_relative": f.residual / peak,
            "samples": f.samples,
            "fit_window": [self.window.0, self.window.1],
            "lambda_eq16": e16.lambda,
            "lambda_eq16_phase": e16.phase,
            "lambda_eq16_samples": e16.samples,
            "brute_force": {
                "kappa": f.brute.kappa,
                "lambda": f.brute.lambda,
                "shift": f.brute.shift,
                "cases": f.brute.grid.len(),
                "coarse_samples": f.brute.samples,
                "seconds": f.brute.seconds,
                "engine": engine,
            },
            "refinement": {
                "iterations": f.iterations,
                "evaluations": f.evaluations,
                "seconds": f.refine_seconds,
            },
            "input": ctx.input,
            "waves": ctx.waves,
            "plot": ctx.plot,
            "landscape": ctx.landscape,
        });
        let Some(o) = out.as_object_mut() else {
            return out;
        };
        if f.gamma_fitted {
            o.insert("gamma_ci".into(), pair(f.gamma.ci));
        }
        if f.shift_fitted {
            o.insert("shift".into(), json!(f.shift.value));
            o.insert("shift_ci".into(), pair(f.shift.ci));
        }
        if let Some((ea, c, m)) = ctx.stiffness {
            // K = kappa (E A)^2/(m_h c^2) (docs/model.md §1).
            let k = |kappa: f64| kappa * ea * ea / (m * c * c);
            o.insert("stiffness_n_per_m".into(), json!(k(f.kappa.value)));
            o.insert(
                "stiffness_ci_n_per_m".into(),
                pair([k(f.kappa.ci[0]), k(f.kappa.ci[1])]),
            );
            // Z_r = Z/lambda, Z = E A/c.
            if f.lambda.value > 0.0 {
                o.insert(
                    "rock_impedance_kg_per_s".into(),
                    json!(ea / c / f.lambda.value),
                );
            }
        }
        if let Some(t) = ctx.time_scale {
            o.insert("time_scale_s".into(), json!(t));
        }
        if let Some(fs) = ctx.force_scale {
            o.insert("force_scale_n".into(), json!(fs));
        }
        out
    }
}

// ---------------------------------------------------------------------------------------
// synth

/// Synthetic waves and what `synth --json` says of them.
pub struct Synthesised {
    /// The noisy record (what is written or returned).
    pub noisy: Record,
    pub clean: Record,
    pub spec: SynthSpec,
}

/// The profile of a synthetic record: one profile, not a sweep.
pub fn synth_pulse(text: &str) -> Result<crate::model::Pulse, InputError> {
    let spec = crate::model::PulseSpec::parse(text, crate::model::pulse::TimeUnit::TStar, None)?;
    if spec.sweep.is_some() {
        return Err(InputError::new(
            "--pulse",
            text,
            "synth takes one profile, not a sweep",
        ));
    }
    Ok(spec.pulse)
}

/// Synthesises `spec` after checking it (errors name the flags of `synth`).
pub fn synthesise(spec: SynthSpec) -> Result<Synthesised, InputError> {
    use crate::sample::axis::{check_value, Domain};
    check_value("--kappa", spec.law.kappa, Domain::Positive)?;
    check_value("--lambda", spec.law.lambda, Domain::NonNegative)?;
    if spec.law.gamma.is_nan() || spec.law.gamma < 1.0 {
        return Err(InputError::new(
            "--gamma",
            spec.law.gamma,
            "must be a number >= 1 or inf",
        ));
    }
    if !(16..=100_000_000).contains(&spec.samples) {
        return Err(InputError::new(
            "--samples",
            spec.samples,
            "must be in 16..=100000000",
        ));
    }
    if !(spec.duration.is_finite() && spec.duration > 0.0) {
        return Err(InputError::new(
            "--duration",
            spec.duration,
            "must be greater than 0",
        ));
    }
    if !(spec.noise.is_finite() && spec.noise >= 0.0) {
        return Err(InputError::new(
            "--noise",
            spec.noise,
            "must not be negative",
        ));
    }
    if !(spec.pre.is_finite() && spec.pre >= 0.0) {
        return Err(InputError::new("--pre", spec.pre, "must not be negative"));
    }
    if spec.pre >= spec.duration {
        return Err(InputError::new(
            "--pre",
            spec.pre,
            format!("must be below --duration {}", spec.duration),
        ));
    }
    let (clean, noisy) = synth(&spec);
    Ok(Synthesised { noisy, clean, spec })
}

impl Synthesised {
    /// `synth --json`; `output` is the file written, if any.
    pub fn json(&self, output: Option<&Path>) -> Value {
        let s = &self.spec;
        let gamma = s.law.gamma;
        json!({
            "output": output,
            "kappa": s.law.kappa,
            "lambda": s.law.lambda,
            "gamma": if gamma.is_finite() { json!(gamma) } else { json!("inf") },
            "pulse": s.pulse.spec(),
            "samples": s.samples,
            "step": s.duration / (s.samples - 1) as f64,
            "noise_sigma": s.noise * self.clean.incident_peak(),
            "incident_peak": self.clean.incident_peak(),
            "seed": s.seed,
        })
    }
}
