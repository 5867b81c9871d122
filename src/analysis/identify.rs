//! Model-based identification of the interface (docs/model.md §12): the kappa and lambda
//! (and gamma) whose model reflected wave, driven by the measured incident wave through the
//! time-stepped solver, best matches the measured reflected wave in the least-squares sense,
//!
//! `S(theta) = sum_k (f_r,model(tau_k; theta) - f_r,meas(tau_k + shift))^2`.
//!
//! 1. Brute force on the engine (the `misfit` kernel): every (kappa, lambda) of a grid (1024 x
//!    1024 by default) at the given gamma, on a coarse copy of the record (box-averaged to
//!    about [`COARSE_SAMPLES`] nodes, cut where both waves have died down) and every candidate
//!    shift of the reflected wave when alignment is searched. This finds the basin.
//! 2. Refinement on the full record: Levenberg-Marquardt in (ln kappa, lambda[, 1/gamma]
//!    [, shift]) with a finite-difference Jacobian, within bounds.
//! 3. Uncertainty: the Gauss-Newton covariance `s^2 (J^T J)^-1` at the optimum, with the
//!    residual variance `s^2 = S/(N - p)` (N compared samples, p parameters); 95% intervals
//!    `theta +- 1.96 sd`, mapped through exp for kappa and through 1/theta for gamma.
//! 4. With noise on the incident wave (`IncidentModel::Bootstrap`): the fit's bias and spread
//!    from a parametric bootstrap ([`bootstrap`]), the estimate corrected by that bias and the
//!    intervals from that spread.

// Index loops over nodes, cases and shifts, as the WGSL twin writes them.
#![allow(clippy::needless_range_loop)]

use std::time::Instant;

use rayon::prelude::*;

use super::denoise::{piece_penalty, segmented_linear};
use super::eiv::{self, Inner};
use super::lsq::{dot, inverse, normal_matrix, solve};
use super::record::{interp_uniform, Record};
use super::synth::SplitMix64;
use crate::engine::misfit::{reflected_uniform, MisfitJob, MisfitMap, MAX_SHIFTS};
use crate::engine::{Engine, EngineError, Grid};
use crate::model::Law;
use crate::numeric::student::{t975, Z975};
use crate::sample::Axis;

/// Default node count of the brute force's coarse record.
pub const COARSE_SAMPLES: usize = 96;
/// Default number of candidate shifts when alignment is searched.
pub const ALIGN_STEPS: usize = 17;
/// Default level of [`signal_range`].
pub const TRIM_LEVEL: f64 = 0.05;
/// Bounds of the refinement (the model's tested range, engine args KAPPA_RANGE/LAMBDA_MAX).
const LN_KAPPA_BOUNDS: (f64, f64) = (-13.815_510_557_964_274, 13.815_510_557_964_274);
const LAMBDA_BOUNDS: (f64, f64) = (0.0, 100.0);
/// Replicas of the parametric bootstrap ([`bootstrap`]), and the seed of their noise.
pub const BOOTSTRAP_REPLICAS: usize = 40;
const BOOTSTRAP_SEED: u64 = 0x5eed_0b00_7571_2a9e;
/// Levenberg-Marquardt limits.
const MAX_ITERATIONS: usize = 100;
const SSR_RTOL: f64 = 1e-12;

/// What to fit and how.
#[derive(Debug, Clone, PartialEq)]
pub struct FitOptions {
    /// The brute-force grid.
    pub kappa: Axis,
    pub lambda: Axis,
    /// gamma of the brute force, and of the fit unless `fit_gamma`.
    pub gamma: f64,
    pub fit_gamma: bool,
    /// Largest |shift| of the reflected wave searched (T*); 0: no alignment.
    pub align: f64,
    pub align_steps: usize,
    /// Node count of the coarse record.
    pub coarse: usize,
    /// Level of [`signal_range`] (0: fit the whole record).
    pub trim: f64,
    /// How the incident wave drives the model.
    pub incident: IncidentModel,
}

/// How the incident wave that drives the model is taken (docs/model.md §12). Each is the
/// measured wave itself when its noise is negligible.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum IncidentModel {
    /// The measured wave drives the model (output error); the bias its noise gives the fit,
    /// and the fit's spread under both noises, come from a parametric bootstrap
    /// ([`bootstrap`]): the estimate is corrected by that bias, the intervals are that spread.
    #[default]
    Bootstrap,
    /// Estimated jointly with the interface (errors in variables), weighted by the ratio of
    /// the two channels' noise levels.
    Joint,
    /// The measured wave as it is (output error: its noise is taken as signal).
    Measured,
}

impl IncidentModel {
    pub fn name(self) -> &'static str {
        match self {
            IncidentModel::Bootstrap => "bootstrap",
            IncidentModel::Joint => "joint",
            IncidentModel::Measured => "measured",
        }
    }
}

/// Incident noise below this fraction of the reflected one is taken as none.
const NEGLIGIBLE_NOISE: f64 = 1e-3;

/// The noise levels of the record (units of F*, [`eiv::noise_sd`]) and how the fit used them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Noise {
    pub incident: f64,
    pub reflected: f64,
    /// How the fit took the incident wave (`Measured` where its noise is negligible).
    pub model: IncidentModel,
    /// The bootstrap's replicas (0 without one; their time counts in the refinement's).
    pub replicas: usize,
}

/// The brute force's answer and its landscape.
#[derive(Debug, Clone)]
pub struct Brute {
    pub grid: Grid,
    pub map: MisfitMap,
    pub kappa: f64,
    pub lambda: f64,
    pub shift: f64,
    /// Nodes and span (T*) of the coarse record, and its step.
    pub samples: usize,
    pub span: f64,
    pub h: f64,
    pub seconds: f64,
}

/// A parameter's estimate, standard deviation (of the fitted coordinate) and 95% interval.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Estimate {
    pub value: f64,
    pub ci: [f64; 2],
}

#[derive(Debug, Clone)]
pub struct Fit {
    pub kappa: Estimate,
    pub lambda: Estimate,
    /// gamma (ci only when fitted).
    pub gamma: Estimate,
    pub gamma_fitted: bool,
    /// Shift of the reflected wave (T*), with ci when alignment was searched.
    pub shift: Estimate,
    pub shift_fitted: bool,
    /// Sum of squared residuals, their RMS (units of F*) and the samples compared.
    pub ssr: f64,
    pub residual: f64,
    pub samples: usize,
    /// Levenberg-Marquardt iterations and model evaluations.
    pub iterations: usize,
    pub evaluations: usize,
    pub brute: Brute,
    pub refine_seconds: f64,
    /// Model and measured (shifted) reflected waves at every node of the record (the measured
    /// one NaN where a shift reads outside the record), and the compared nodes.
    pub model: Vec<f64>,
    pub measured: Vec<f64>,
    pub compare: (usize, usize),
    /// The incident wave that drove the model (the joint estimate, or the measured wave),
    /// NaN outside the fitted part.
    pub incident: Vec<f64>,
    pub noise: Noise,
}

impl Fit {
    /// (P 16)'s large-kappa condition at the fitted interface (docs/model.md §12), the model
    /// driven by the incident wave of the fit.
    pub fn eq16_condition(&self, h: f64, threshold: f64) -> super::eq16::Condition {
        let x: Vec<f64> = self
            .incident
            .iter()
            .copied()
            .filter(|v| v.is_finite())
            .collect();
        let law = Law {
            kappa: self.kappa.value,
            lambda: self.lambda.value,
            gamma: self.gamma.value,
        };
        super::eq16::condition(law, h, &x, threshold)
    }
}

/// Errors of the fit that come from the options meeting the record.
#[derive(Debug, thiserror::Error)]
pub enum FitError {
    #[error("{0}")]
    Options(crate::InputError),
    #[error(transparent)]
    Engine(#[from] EngineError),
}

/// Centred moving average over `2 half + 1` samples (fewer at the ends).
fn box_filter(f: &[f64], half: usize) -> Vec<f64> {
    let n = f.len();
    let mut pre = vec![0.0; n + 1];
    for k in 0..n {
        pre[k + 1] = pre[k] + f[k];
    }
    (0..n)
        .map(|k| {
            let (a, b) = (k.saturating_sub(half), (k + half + 1).min(n));
            (pre[b] - pre[a]) / (b - a) as f64
        })
        .collect()
}

/// The parameter vector of the refinement.
#[derive(Debug, Clone, Copy)]
struct Layout {
    theta: Option<usize>,
    shift: Option<usize>,
}

impl Layout {
    fn law(&self, p: &[f64], gamma: f64) -> Law {
        Law {
            kappa: p[0].exp(),
            lambda: p[1],
            gamma: match self.theta {
                Some(i) if p[i] > 0.0 => 1.0 / p[i],
                Some(_) => f64::INFINITY,
                None => gamma,
            },
        }
    }

    fn bounds(&self, align: f64) -> Vec<(f64, f64)> {
        let mut b = vec![LN_KAPPA_BOUNDS, LAMBDA_BOUNDS];
        if self.theta.is_some() {
            b.push((0.0, 1.0));
        }
        if self.shift.is_some() {
            b.push((-align, align));
        }
        b
    }
}

/// The least-squares problem on the full record.
struct Problem<'a> {
    rec: &'a Record,
    h: f64,
    gamma: f64,
    layout: Layout,
    lo: usize,
    hi: usize,
    evaluations: usize,
    model: Vec<f64>,
    /// `1/rho^2` of the joint estimate of the incident wave, None: the measured one.
    joint: Option<f64>,
    /// The incident wave of the last evaluation.
    incident: Vec<f64>,
}

impl<'a> Problem<'a> {
    /// The problem on `rec` comparing the nodes `lo..hi`, with the joint estimate's weight
    /// `1/rho^2` or (None) the measured incident wave.
    fn new(
        rec: &'a Record,
        h: f64,
        gamma: f64,
        layout: Layout,
        (lo, hi): (usize, usize),
        joint: Option<f64>,
    ) -> Problem<'a> {
        Problem {
            rec,
            h,
            gamma,
            layout,
            lo,
            hi,
            evaluations: 0,
            model: vec![0.0; rec.len()],
            joint,
            incident: rec.fi.clone(),
        }
    }

    /// The measured reflected wave at node `k`, read at the shift `s`.
    fn target(&self, k: usize, s: f64) -> f64 {
        if s == 0.0 {
            self.rec.fr[k]
        } else {
            interp_uniform(&self.rec.fr, self.h, k as f64 * self.h + s)
        }
    }

    /// The reflected wave's residuals on the compared nodes, then (joint estimate) the
    /// incident wave's, weighted by `1/rho` (module eiv).
    fn residuals(&mut self, p: &[f64]) -> Vec<f64> {
        self.evaluations += 1;
        let law = self.layout.law(p, self.gamma);
        let s = self.layout.shift.map_or(0.0, |i| p[i]);
        let Some(w) = self.joint else {
            reflected_uniform(law, self.h, &self.rec.fi, &mut self.model);
            return (self.lo..self.hi)
                .map(|k| self.model[k] - self.target(k, s))
                .collect();
        };
        let n = self.rec.len();
        let yr: Vec<f64> = (0..n).map(|k| self.target(k, s)).collect();
        let inner = Inner {
            yi: &self.rec.fi,
            yr: &yr,
            compare: (self.lo, self.hi),
            w,
        };
        let (x, model) = inner.solve(law, self.h);
        let sw = w.sqrt();
        let r = (self.lo..self.hi)
            .map(|k| model[k] - yr[k])
            .chain((0..n).map(|k| sw * (x[k] - self.rec.fi[k])))
            .collect();
        self.model = model;
        self.incident = x;
        r
    }

    fn residual_count(&self) -> usize {
        self.hi - self.lo
            + if self.joint.is_some() {
                self.rec.len()
            } else {
                0
            }
    }

    /// Jacobian by central differences (one-sided at a bound), column-major.
    fn jacobian(&mut self, p: &[f64], bounds: &[(f64, f64)]) -> Vec<Vec<f64>> {
        let steps = [1e-5, 1e-5, 1e-5, 0.05 * self.h];
        let mut cols = Vec::with_capacity(p.len());
        for i in 0..p.len() {
            let d = if Some(i) == self.layout.shift {
                steps[3]
            } else {
                steps[i.min(2)]
            };
            let (mut a, mut b) = (p.to_vec(), p.to_vec());
            a[i] = (p[i] - d).max(bounds[i].0);
            b[i] = (p[i] + d).min(bounds[i].1);
            let span = b[i] - a[i];
            if span <= 0.0 {
                cols.push(vec![0.0; self.residual_count()]);
                continue;
            }
            let (ra, rb) = (self.residuals(&a), self.residuals(&b));
            cols.push(rb.iter().zip(&ra).map(|(x, y)| (x - y) / span).collect());
        }
        cols
    }
}

/// Levenberg-Marquardt from `p` (residuals `r`, sum of squares `ssr`) within `bounds`;
/// parameters marked in `fixed` stay where they are. Returns the iterations taken.
fn levenberg_marquardt(
    prob: &mut Problem,
    p: &mut Vec<f64>,
    r: &mut Vec<f64>,
    ssr: &mut f64,
    bounds: &[(f64, f64)],
    fixed: &[bool],
) -> usize {
    let len = p.len();
    let mut mu = 1e-3;
    let mut iterations = 0;
    while iterations < MAX_ITERATIONS {
        iterations += 1;
        let cols = prob.jacobian(p, bounds);
        let mut a = normal_matrix(&cols);
        let mut g: Vec<f64> = cols.iter().map(|c| -dot(c, r)).collect();
        // Active bounds: a parameter on its bound whose descent direction points outward is
        // held there (its row and column decoupled), so the others can still move.
        for i in 0..len {
            let out = fixed[i]
                || (p[i] <= bounds[i].0 && g[i] < 0.0)
                || (p[i] >= bounds[i].1 && g[i] > 0.0);
            if out {
                for j in 0..len {
                    a[i][j] = 0.0;
                    a[j][i] = 0.0;
                }
                a[i][i] = 1.0;
                g[i] = 0.0;
            }
        }
        let dmax = (0..len).map(|i| a[i][i]).fold(0.0, f64::max);
        let mut improved = None;
        while mu < 1e12 {
            let mut damped = a.clone();
            for (i, row) in damped.iter_mut().enumerate() {
                row[i] += mu * (a[i][i] + 1e-12 * dmax);
            }
            let Some(step) = solve(damped, g.clone()) else {
                mu *= 10.0;
                continue;
            };
            let mut q: Vec<f64> = p.iter().zip(&step).map(|(x, d)| x + d).collect();
            for (v, b) in q.iter_mut().zip(bounds) {
                *v = v.clamp(b.0, b.1);
            }
            let rq = prob.residuals(&q);
            let sq = dot(&rq, &rq);
            if sq < *ssr {
                improved = Some((q, rq, sq));
                mu = (mu * 0.3).max(1e-12);
                break;
            }
            mu *= 10.0;
        }
        match improved {
            Some((q, rq, sq)) => {
                let gain = *ssr - sq;
                (*p, *r, *ssr) = (q, rq, sq);
                if gain <= SSR_RTOL * *ssr {
                    break;
                }
            }
            None => break,
        }
    }

    iterations
}

/// The part of the record that holds the waves: from a little before the incident wave first
/// exceeds `level` of its peak to a margin after the last sample where either wave does (on
/// box-averaged copies, so that noise alone does not count). Before it the interface is
/// untouched, after it the waves are noise: neither tells anything about the interface, both
/// bias the fit through the noise on the incident wave that drives the model, and both cost
/// the solver a regime switch at almost every step.
pub fn signal_range(rec: &Record, level: f64, half: usize) -> (usize, usize) {
    let n = rec.len();
    if level <= 0.0 {
        return (0, n);
    }
    let (fi, fr) = (box_filter(&rec.fi, half), box_filter(&rec.fr, half));
    let peak = fi.iter().fold(0.0, |a: f64, v| a.max(v.abs()));
    let thr = level * peak;
    let first = (0..n).find(|&k| fi[k].abs() >= thr).unwrap_or(0);
    let last = (0..n)
        .rev()
        .find(|&k| fi[k].abs() >= thr || fr[k].abs() >= thr)
        .unwrap_or(n - 1);
    let lead = 2 * half + 2;
    let tail = 16usize.max((last - first.min(last)) / 10);
    (first.saturating_sub(lead), (last + 1 + tail).min(n))
}

/// The candidate shifts of the reflected wave: `count` of them evenly over
/// [-align, align] (one, zero, without alignment).
#[derive(Debug, Clone, Copy)]
struct Shifts {
    count: usize,
    align: f64,
}

impl Shifts {
    fn new(opts: &FitOptions) -> Shifts {
        let count = if opts.align > 0.0 {
            opts.align_steps.clamp(2, MAX_SHIFTS)
        } else {
            1
        };
        Shifts {
            count,
            align: opts.align,
        }
    }

    fn at(&self, j: usize) -> f64 {
        if self.count == 1 {
            0.0
        } else {
            -self.align + 2.0 * self.align * j as f64 / (self.count - 1) as f64
        }
    }

    /// The distance between neighbouring candidates (0 for one).
    fn spacing(&self) -> f64 {
        if self.count > 1 {
            2.0 * self.align / (self.count - 1) as f64
        } else {
            0.0
        }
    }
}

/// The decimation of the coarse record for `n` nodes: about `opts.coarse` nodes remain.
fn decimation(opts: &FitOptions, n: usize) -> usize {
    (n - 1).div_ceil(opts.coarse.max(2) - 1).max(1)
}

/// Brute force then refinement (module doc). `rec` must be uniform with step `h`; its times
/// are read as `k h` from its first sample.
pub fn fit(engine: &dyn Engine, full: &Record, h: f64, opts: &FitOptions) -> Result<Fit, FitError> {
    let (start, end) = signal_range(full, opts.trim, decimation(opts, full.len()) / 2);
    let rec = Record {
        t: full.t[start..end].to_vec(),
        fi: full.fi[start..end].to_vec(),
        fr: full.fr[start..end].to_vec(),
    };
    let (lo, hi) = compared_nodes(rec.len(), h, opts.align)?;
    let shifts = Shifts::new(opts);

    // 1. Brute force on a coarse, box-averaged copy.
    let brute = brute_force(engine, &rec, h, opts, shifts)?;

    // 2. Refinement on the full record.
    let t1 = Instant::now();
    let mut len = 2;
    let theta = opts.fit_gamma.then(|| {
        len += 1;
        len - 1
    });
    let shift = (opts.align > 0.0).then(|| {
        len += 1;
        len - 1
    });
    let layout = Layout { theta, shift };
    let noise = noise_of(full, opts.incident);
    let joint = (noise.model == IncidentModel::Joint).then(|| {
        let (si, sr) = (noise.incident, noise.reflected);
        (sr.max(NEGLIGIBLE_NOISE * si) / si).powi(2)
    });
    let mut prob = Problem::new(&rec, h, opts.gamma, layout, (lo, hi), joint);
    let (mut p, mut ssr, iterations) = refine(&mut prob, opts, &brute, shifts);

    // 3. Covariance at the optimum; 4. or the bootstrap's correction and spread.
    let samples = hi - lo;
    let mut noise = noise;
    let (sd, q) = if noise.model == IncidentModel::Bootstrap {
        let boot = bootstrap(&mut prob, &p, &noise, opts.align);
        noise.replicas = BOOTSTRAP_REPLICAS;
        p = boot.corrected;
        // The spread is estimated from the replicas: Student's quantile with B - 1 dof.
        (boot.sd, t975((BOOTSTRAP_REPLICAS - 1) as f64))
    } else {
        (
            gauss_newton_sd(&mut prob, &p, ssr, samples, opts.align),
            Z975,
        )
    };
    let (kappa, lambda, gamma, shift_est) = estimates(prob.layout, &p, &sd, q, opts.gamma);
    let s = shift_est.value;
    // Both waves on the whole record: the model where it was fitted, NaN elsewhere (and the
    // sum of squares at the corrected parameters after a bootstrap).
    let r = prob.residuals(&p);
    if noise.replicas > 0 {
        ssr = dot(&r, &r);
    }
    let nf = full.len();
    let mut model = vec![f64::NAN; nf];
    model[start..end].copy_from_slice(&prob.model);
    let mut incident = vec![f64::NAN; nf];
    incident[start..end].copy_from_slice(&prob.incident);
    Ok(Fit {
        kappa,
        lambda,
        gamma,
        gamma_fitted: theta.is_some(),
        shift: shift_est,
        shift_fitted: shift.is_some(),
        ssr,
        residual: (ssr / samples as f64).sqrt(),
        samples,
        iterations,
        evaluations: prob.evaluations,
        brute,
        refine_seconds: t1.elapsed().as_secs_f64(),
        model,
        measured: shifted_measured(full, h, s),
        compare: (start + lo, start + hi),
        incident,
        noise,
    })
}

/// The nodes `lo..hi` of an `n`-node record whose reading at any shift up to `align` stays
/// inside it; too few of them is an error of `--align`.
fn compared_nodes(n: usize, h: f64, align: f64) -> Result<(usize, usize), FitError> {
    let margin = (align / h).ceil() as usize;
    let (lo, hi) = (margin, n.saturating_sub(margin));
    if hi <= lo + super::record::MIN_SAMPLES {
        return Err(FitError::Options(crate::InputError::new(
            "--align",
            align.to_string(),
            format!(
                "leaves fewer than {} samples to compare in the {n} samples that hold the waves",
                super::record::MIN_SAMPLES
            ),
        )));
    }
    Ok((lo, hi))
}

/// Step 1: the misfit of every (kappa, lambda) of the options' grid and every candidate
/// shift, on the engine, over a coarse box-averaged copy of `rec`; its best case.
fn brute_force(
    engine: &dyn Engine,
    rec: &Record,
    h: f64,
    opts: &FitOptions,
    shifts: Shifts,
) -> Result<Brute, FitError> {
    let t0 = Instant::now();
    let n = rec.len();
    let m = decimation(opts, n);
    let half = m / 2;
    let (fi_s, fr_s) = (box_filter(&rec.fi, half), box_filter(&rec.fr, half));
    let nc = (n - 1) / m + 1;
    let hc = m as f64 * h;
    let fi_c: Vec<f64> = (0..nc).map(|j| fi_s[j * m]).collect();
    let mut targets = vec![0.0; shifts.count * nc];
    for j in 0..shifts.count {
        for k in 0..nc {
            targets[j * nc + k] = interp_uniform(&fr_s, h, k as f64 * hc + shifts.at(j));
        }
    }
    let margin_c = (opts.align / hc).ceil() as usize;
    let compare_c = (margin_c.min(nc), nc.saturating_sub(margin_c));
    let grid = Grid {
        kappa: opts.kappa,
        lambda: opts.lambda,
    };
    let job = MisfitJob {
        grid,
        gamma: opts.gamma,
        h: hc,
        incident: &fi_c,
        targets: &targets,
        shifts: shifts.count,
        compare: compare_c,
    };
    let map = engine.misfit(&job)?;
    let best = (0..map.misfit.len())
        .filter(|&i| map.misfit[i].is_finite())
        .min_by(|&a, &b| map.misfit[a].total_cmp(&map.misfit[b]));
    // No case with a finite misfit: the squared residuals overflow the map's f32 (or the
    // record holds non-finite values); a refinement from an arbitrary case would be silent.
    let Some(best) = best else {
        let peak = |f: &[f64]| f.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        return Err(FitError::Options(crate::InputError::new(
            "input",
            format!(
                "incident peak {}, reflected peak {}",
                crate::error::num(peak(&fi_c)),
                crate::error::num(peak(&targets))
            ),
            format!(
                "no case of the brute force has a finite misfit (squared residuals beyond {:e}): give the force scale (--force-unit N --force-scale NEWTONS)",
                f32::MAX
            ),
        )));
    };
    let case = crate::engine::Cases::Grid(grid).case(best);
    Ok(Brute {
        grid,
        kappa: case.kappa,
        lambda: case.lambda,
        shift: shifts.at(map.shift[best] as usize),
        map,
        samples: nc,
        span: (nc - 1) as f64 * hc,
        h: hc,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

/// The channels' noise levels on the whole record, and how the incident wave is taken: as
/// asked, or as measured where its noise is negligible.
fn noise_of(full: &Record, model: IncidentModel) -> Noise {
    let (si, sr) = (eiv::noise_sd(&full.fi), eiv::noise_sd(&full.fr));
    let noisy = si > NEGLIGIBLE_NOISE * sr && si > 0.0;
    Noise {
        incident: si,
        reflected: sr,
        model: if noisy {
            model
        } else {
            IncidentModel::Measured
        },
        replicas: 0,
    }
}

/// What [`bootstrap`] gives: the corrected parameters and the standard deviations of the
/// fitted coordinates.
struct Bootstrap {
    corrected: Vec<f64>,
    sd: Vec<f64>,
}

/// Step 4, the parametric bootstrap of the output-error fit (docs/model.md §12). The fit's
/// error has a part that the incident wave's noise drives through the model, a bias, which
/// the Gauss-Newton covariance does not see. The bootstrap measures it on records whose truth
/// is known: the incident wave taken as the noisy one's straight-piece fit `x`
/// ([`segmented_linear`], Schwarz penalty at the estimated noise), the reflected one as the
/// model's wave for `x` at the fit `p` (read back at its shift); each replica adds white
/// noise of the two estimated levels to both and is refitted by Levenberg-Marquardt from
/// `p`, as the record was. With `B` replicas `p*_b` the corrected fit is `2 p - mean(p*)`
/// and its standard deviation `sd(p*) sqrt(1 + 1/B)` (the mean's own error included), both
/// per fitted coordinate (ln kappa, lambda, 1/gamma, shift), held within the bounds.
fn bootstrap(prob: &mut Problem, p: &[f64], noise: &Noise, align: f64) -> Bootstrap {
    let (rec, h, n) = (prob.rec, prob.h, prob.rec.len());
    let x = segmented_linear(&rec.fi, piece_penalty(noise.incident, n));
    let law = prob.layout.law(p, prob.gamma);
    let mut model = vec![0.0; n];
    reflected_uniform(law, h, &x, &mut model);
    // The fit compares the model at node k with the measured wave at k h + shift.
    let s = prob.layout.shift.map_or(0.0, |i| p[i]);
    let fr: Vec<f64> = (0..n)
        .map(|k| interp_uniform(&model, h, k as f64 * h - s))
        .collect();
    let bounds = prob.layout.bounds(align);
    let free = vec![false; p.len()];
    let (layout, gamma, lo, hi) = (prob.layout, prob.gamma, prob.lo, prob.hi);
    let replicas: Vec<(Vec<f64>, usize)> = (0..BOOTSTRAP_REPLICAS as u64)
        .into_par_iter()
        .map(|b| {
            let mut rng = SplitMix64(BOOTSTRAP_SEED ^ b.wrapping_mul(0x9E37_79B9_7F4A_7C15));
            let mut replica = Record {
                t: rec.t.clone(),
                fi: x.clone(),
                fr: fr.clone(),
            };
            for k in 0..n {
                let (u, v) = rng.normal_pair();
                replica.fi[k] += noise.incident * u;
                replica.fr[k] += noise.reflected * v;
            }
            let mut q = Problem::new(&replica, h, gamma, layout, (lo, hi), None);
            let mut pb = p.to_vec();
            let mut r = q.residuals(&pb);
            let mut ssr = dot(&r, &r);
            levenberg_marquardt(&mut q, &mut pb, &mut r, &mut ssr, &bounds, &free);
            (pb, q.evaluations)
        })
        .collect();
    prob.evaluations += replicas.iter().map(|r| r.1).sum::<usize>();
    let m = replicas.len() as f64;
    let mut corrected = Vec::with_capacity(p.len());
    let mut sd = Vec::with_capacity(p.len());
    for i in 0..p.len() {
        let mean = replicas.iter().map(|r| r.0[i]).sum::<f64>() / m;
        let var = replicas
            .iter()
            .map(|r| (r.0[i] - mean).powi(2))
            .sum::<f64>()
            / (m - 1.0);
        corrected.push((2.0 * p[i] - mean).clamp(bounds[i].0, bounds[i].1));
        sd.push((var * (1.0 + 1.0 / m)).sqrt());
    }
    Bootstrap { corrected, sd }
}

/// Step 2: Levenberg-Marquardt from the brute force's answer (after a scan over 1/gamma when
/// gamma is fitted, and a scan of the shift when alignment is searched): the parameters, their
/// sum of squared residuals and the iterations taken.
fn refine(
    prob: &mut Problem,
    opts: &FitOptions,
    brute: &Brute,
    shifts: Shifts,
) -> (Vec<f64>, f64, usize) {
    let (theta, shift) = (prob.layout.theta, prob.layout.shift);
    let h = prob.h;
    let bounds = prob.layout.bounds(opts.align);
    let mut p = vec![brute.kappa.ln(), brute.lambda];
    if theta.is_some() {
        p.push(if opts.gamma.is_finite() {
            1.0 / opts.gamma
        } else {
            0.0
        });
    }
    if shift.is_some() {
        p.push(brute.shift);
    }
    for (v, b) in p.iter_mut().zip(&bounds) {
        *v = v.clamp(b.0, b.1);
    }
    let mut r = prob.residuals(&p);
    let mut ssr = dot(&r, &r);
    if let Some(i) = theta {
        // The brute force held gamma fixed: start from the best of a scan over 1/gamma.
        for th in [0.0, 0.01, 0.03, 0.1, 0.2, 0.35, 0.5, 0.7, 0.85, 1.0] {
            let mut q = p.clone();
            q[i] = th;
            let rq = prob.residuals(&q);
            let sq = dot(&rq, &rq);
            if sq < ssr {
                (p, r, ssr) = (q, rq, sq);
            }
        }
    }
    let free = vec![false; p.len()];
    let mut iterations = 0;
    if let Some(i) = shift {
        // The misfit is only piecewise smooth in the shift (the measured wave is linear
        // between samples), so the shift is scanned with (kappa, lambda[, gamma]) fitted at
        // each candidate before the joint fit: first every candidate of the brute force on
        // the full record (the coarse copy's samples are far wider than the candidates'
        // spacing, so its choice of shift is only a guess), then quarter steps around the
        // best of them.
        let spacing = shifts.spacing();
        let mut hold = free.clone();
        hold[i] = true;
        let mut best = (p.clone(), r.clone(), ssr);
        for j in 0..shifts.count {
            let mut q = p.clone();
            q[i] = shifts.at(j).clamp(bounds[i].0, bounds[i].1);
            let mut rq = prob.residuals(&q);
            let mut sq = dot(&rq, &rq);
            iterations += levenberg_marquardt(prob, &mut q, &mut rq, &mut sq, &bounds, &hold);
            if sq < best.2 {
                best = (q, rq, sq);
            }
        }
        let start = best.0.clone();
        let n_scan = ((3.0 * spacing) / (0.25 * h)).ceil() as i64;
        for j in -n_scan / 2..=n_scan / 2 {
            let mut q = start.clone();
            q[i] = (start[i] + j as f64 * 0.25 * h).clamp(bounds[i].0, bounds[i].1);
            let mut rq = prob.residuals(&q);
            let mut sq = dot(&rq, &rq);
            iterations += levenberg_marquardt(prob, &mut q, &mut rq, &mut sq, &bounds, &hold);
            if sq < best.2 {
                best = (q, rq, sq);
            }
        }
        (p, r, ssr) = best;
    }
    iterations += levenberg_marquardt(prob, &mut p, &mut r, &mut ssr, &bounds, &free);
    (p, ssr, iterations)
}

/// Step 3: the standard deviations of the fitted coordinates from the Gauss-Newton
/// covariance at the optimum `p`.
fn gauss_newton_sd(
    prob: &mut Problem,
    p: &[f64],
    ssr: f64,
    samples: usize,
    align: f64,
) -> Vec<f64> {
    let len = p.len();
    let bounds = prob.layout.bounds(align);
    let cols = prob.jacobian(p, &bounds);
    let a = normal_matrix(&cols);
    let dof = samples.saturating_sub(len).max(1);
    let s2 = ssr / dof as f64;
    match inverse(&a) {
        Some(inv) => (0..len).map(|i| (s2 * inv[i][i]).max(0.0).sqrt()).collect(),
        None => vec![f64::INFINITY; len],
    }
}

/// The estimates (kappa, lambda, gamma, shift) at `p` and their 95% intervals `+- q sd` from
/// the standard deviations `sd` of the fitted coordinates.
fn estimates(
    layout: Layout,
    p: &[f64],
    sd: &[f64],
    q: f64,
    gamma: f64,
) -> (Estimate, Estimate, Estimate, Estimate) {
    let kappa = Estimate {
        value: p[0].exp(),
        ci: [(p[0] - q * sd[0]).exp(), (p[0] + q * sd[0]).exp()],
    };
    let lambda = Estimate {
        value: p[1],
        ci: [(p[1] - q * sd[1]).max(0.0), p[1] + q * sd[1]],
    };
    let law = layout.law(p, gamma);
    let gamma = match layout.theta {
        Some(i) => {
            let (a, b) = (p[i] - q * sd[i], p[i] + q * sd[i]);
            // gamma = 1/theta, decreasing: the interval's ends swap; theta <= 0 is gamma = inf.
            let inv = |x: f64| if x > 0.0 { 1.0 / x } else { f64::INFINITY };
            Estimate {
                value: law.gamma,
                ci: [inv(b.min(1.0)), inv(a)],
            }
        }
        None => Estimate {
            value: law.gamma,
            ci: [law.gamma, law.gamma],
        },
    };
    let shift = match layout.shift {
        Some(i) => Estimate {
            value: p[i],
            ci: [p[i] - q * sd[i], p[i] + q * sd[i]],
        },
        None => Estimate {
            value: 0.0,
            ci: [0.0, 0.0],
        },
    };
    (kappa, lambda, gamma, shift)
}

/// The measured reflected wave at every node of the record read at the shift `s` (NaN where
/// that reads outside the record).
fn shifted_measured(full: &Record, h: f64, s: f64) -> Vec<f64> {
    let nf = full.len();
    (0..nf)
        .map(|k| {
            let x = k as f64 * h + s;
            if x < -1e-9 * h || x > (nf - 1) as f64 * h * (1.0 + 1e-12) {
                f64::NAN
            } else {
                interp_uniform(&full.fr, h, x)
            }
        })
        .collect()
}
