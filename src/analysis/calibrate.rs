//! Calibration from a rig's ROP log (docs/model.md §10.1): the free numeric keys of a drilling
//! configuration whose ROP curve best matches measured `(WOB, ROP)` rows in the weighted
//! least-squares sense,
//!
//! `S(phi) = sum_i w_i (y_i - ROP(wob_i; theta(phi)))^2`,
//!
//! with `phi = ln theta` for a key whose starting value is positive (relative precision, and
//! positivity for free) and `phi = theta` otherwise. Levenberg-Marquardt (analysis::lsq) from
//! the configuration's values; the Gauss-Newton covariance `s^2 (J^T W J)^-1` with the residual
//! variance `s^2 = S/(N - p)`; 95% intervals `phi +- t_{0.975, N-p} sd`, mapped through exp. A
//! key is reported identifiable only when the normal matrix is well conditioned and its
//! interval is narrower than a stated factor ([`CONDITION_MAX`], [`RATIO_MAX`]).
//!
//! The model is the configuration itself: each trial value is written into the TOML text at
//! the key's place and the text parsed and evaluated as `wob` would, so any numeric key can be
//! free and the fitted configuration is the same text with the fitted numbers in it.

use std::ops::Range;
use std::time::Instant;

use serde_json::{json, Value as Json};

use super::lsq::{self, levenberg_marquardt, student_t_quantile, symmetric_eigen};
use super::sweetspot::{maximise, window_of, Window};
use crate::config::tree::{self, Kind, Node};
use crate::config::Config;
use crate::model::Objective;
use crate::InputError;

/// A key is "not identifiable" when the correlation form of `J^T W J` has a condition number
/// above this: the data determine some combination of the keys only to the precision of the
/// finite-difference Jacobian.
pub const CONDITION_MAX: f64 = 1e10;
/// ... or when its 95% interval spans more than this factor (`hi/lo`; for a key fitted on a
/// linear scale, the same relative half-width `ln(RATIO_MAX)/2`).
pub const RATIO_MAX: f64 = 1.5;
/// The search for a key on a log scale stays within this factor of its starting value.
pub const SEARCH_FACTOR: f64 = 1e6;
/// Points of the fitted curve and its band on the figure and in the JSON.
pub const CURVE_POINTS: usize = 160;

/// A number for a message or a table: four significant digits, plain where that is short.
pub fn short(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 || !v.is_finite() {
        format!("{v}")
    } else if (1e-3..1e6).contains(&a) {
        let d = (3 - a.log10().floor() as i32).max(0) as usize;
        let t = format!("{v:.d$}");
        if t.contains('.') {
            t.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            t
        }
    } else {
        let t = format!("{v:.3e}");
        let (m, e) = t.split_once('e').unwrap_or((&t, "0"));
        let m = if m.contains('.') {
            m.trim_end_matches('0').trim_end_matches('.')
        } else {
            m
        };
        format!("{m}e{e}")
    }
}

/// One averaged point of the log.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogPoint {
    /// Weight on bit, N.
    pub wob: f64,
    /// Measured ROP (the weighted mean of the rows at this WOB), m/h.
    pub rop: f64,
    /// Sum of the rows' weights.
    pub weight: f64,
    /// Rows averaged into it.
    pub count: usize,
}

/// A ROP log: `wob_n,rop_m_per_h[,weight]` rows, sorted by WOB, rows of equal WOB averaged.
#[derive(Debug, Clone, PartialEq)]
pub struct RopLog {
    pub points: Vec<LogPoint>,
    /// Rows read.
    pub rows: usize,
    /// `sum w (y - ybar)^2` over the rows that were averaged (part of the residual sum).
    pub within_ss: f64,
    /// Whether the rows came in increasing WOB.
    pub was_sorted: bool,
}

impl RopLog {
    /// Parses the text of a log named `name` (header required, columns in any order, blank
    /// lines and `#` comments skipped). Every error names the line, the column and the value.
    pub fn parse(name: &str, text: &str) -> Result<RopLog, InputError> {
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
        let Some((hno, header)) = lines.next() else {
            return Err(InputError::new(
                name,
                "(empty)",
                "expected a header wob_n,rop_m_per_h[,weight] and rows",
            ));
        };
        let cols: Vec<String> = header.split(',').map(|c| c.trim().to_lowercase()).collect();
        let find = |c: &str| cols.iter().position(|x| x == c);
        let (Some(iw), Some(ir)) = (find("wob_n"), find("rop_m_per_h")) else {
            return Err(InputError::new(
                format!("{name}:{}: header", hno + 1),
                header.trim(),
                "needs the columns wob_n and rop_m_per_h (and optionally weight)",
            ));
        };
        let iweight = find("weight");
        let mut raw: Vec<(f64, f64, f64)> = Vec::new();
        let mut was_sorted = true;
        for (no, line) in lines {
            let fields: Vec<&str> = line.split(',').map(str::trim).collect();
            let at = format!("{name}:{}:", no + 1);
            let get = |j: usize, col: &str| -> Result<f64, InputError> {
                let Some(s) = fields.get(j) else {
                    return Err(InputError::new(&at, col, "missing column"));
                };
                let v: f64 = s
                    .parse()
                    .map_err(|_| InputError::new(&at, format!("{col} = {s}"), "is not a number"))?;
                if !v.is_finite() {
                    return Err(InputError::new(
                        &at,
                        format!("{col} = {s}"),
                        "is not finite",
                    ));
                }
                Ok(v)
            };
            let w = get(iw, "wob_n")?;
            if w <= 0.0 {
                return Err(InputError::new(
                    &at,
                    format!("wob_n = {}", fields[iw]),
                    "must be > 0 (N)",
                ));
            }
            let r = get(ir, "rop_m_per_h")?;
            if r < 0.0 {
                return Err(InputError::new(
                    &at,
                    format!("rop_m_per_h = {}", fields[ir]),
                    "must be >= 0 (a rate of penetration, m/h)",
                ));
            }
            let weight = match iweight {
                Some(j) => {
                    let v = get(j, "weight")?;
                    if v <= 0.0 {
                        return Err(InputError::new(
                            &at,
                            format!("weight = {}", fields[j]),
                            "must be > 0 (a relative weight, 1/variance)",
                        ));
                    }
                    v
                }
                None => 1.0,
            };
            if raw.last().is_some_and(|p| w < p.0) {
                was_sorted = false;
            }
            raw.push((w, r, weight));
        }
        let rows = raw.len();
        raw.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut points: Vec<LogPoint> = Vec::new();
        let mut within_ss = 0.0;
        let mut i = 0;
        while i < raw.len() {
            let j = i + raw[i..].iter().take_while(|p| p.0 == raw[i].0).count();
            let group = &raw[i..j];
            let weight: f64 = group.iter().map(|p| p.2).sum();
            let mean = group.iter().map(|p| p.1 * p.2).sum::<f64>() / weight;
            within_ss += group
                .iter()
                .map(|p| p.2 * (p.1 - mean).powi(2))
                .sum::<f64>();
            points.push(LogPoint {
                wob: raw[i].0,
                rop: mean,
                weight,
                count: group.len(),
            });
            i = j;
        }
        Ok(RopLog {
            points,
            rows,
            within_ss,
            was_sorted,
        })
    }

    /// The WOBs at which more than one row was averaged, and how many.
    pub fn averaged(&self) -> Vec<(f64, usize)> {
        self.points
            .iter()
            .filter(|p| p.count > 1)
            .map(|p| (p.wob, p.count))
            .collect()
    }
}

/// A free key: where its value is written and how it is fitted.
#[derive(Debug, Clone, PartialEq)]
pub struct FreeKey {
    pub key: String,
    /// Byte span of its value in the configuration's text.
    pub span: Range<usize>,
    pub start: f64,
    /// Fitted as `ln theta` (start > 0).
    pub log: bool,
    /// Given as a distribution (replaced by the fitted number).
    pub was_distribution: bool,
}

/// The node at a dotted key `section.key`, `interface.points[2][1]`.
fn find_node<'a>(root: &'a Node, key: &str) -> Option<&'a Node> {
    let mut node = root;
    for seg in key.split('.') {
        let (name, idx) = match seg.find('[') {
            Some(i) => (&seg[..i], &seg[i..]),
            None => (seg, ""),
        };
        let Kind::Table(t) = &node.kind else {
            return None;
        };
        node = &t.iter().find(|(k, _)| k.get_ref() == name)?.1;
        let mut rest = idx;
        while let Some(r) = rest.strip_prefix('[') {
            let close = r.find(']')?;
            let i: usize = r[..close].parse().ok()?;
            let Kind::Array(a) = &node.kind else {
                return None;
            };
            node = a.get(i)?;
            rest = &r[close + 1..];
        }
        if !rest.is_empty() {
            return None;
        }
    }
    Some(node)
}

/// Resolves the `--fit` keys against a configuration: each must be in the text and numeric (a
/// number, or a distribution whose nominal value is fitted).
pub fn resolve_keys(
    config: &Config,
    text: &str,
    keys: &[String],
) -> Result<Vec<FreeKey>, InputError> {
    let root = tree::parse(text).map_err(|(m, _)| InputError::new(&config.file, "TOML", m))?;
    let mut out: Vec<FreeKey> = Vec::new();
    for key in keys {
        let bad = |reason: String| InputError::new("--fit", key, reason);
        if out.iter().any(|k| &k.key == key) {
            return Err(bad("is named twice".into()));
        }
        let Some(node) = find_node(&root, key) else {
            return Err(bad(format!(
                "is not in {} (name a numeric key as section.key, e.g. interface.stiffness_ref)",
                config.file
            )));
        };
        let slot = config.params.iter().find(|p| &p.key == key && p.line > 0);
        let (start, was_distribution) = match &node.kind {
            Kind::Int(i) => (*i as f64, false),
            Kind::Float(f) => (*f, false),
            Kind::Table(t) if t.iter().any(|(k, _)| k.get_ref() == "dist") => match slot {
                Some(p) => (p.value.nominal(), true),
                None => return Err(bad("is a distribution of a key that is not fitted".into())),
            },
            other => {
                return Err(bad(format!(
                    "is not numeric ({} in {})",
                    other.describe(),
                    config.file
                )))
            }
        };
        if !start.is_finite() {
            return Err(bad(format!("= {start} cannot be fitted (not finite)")));
        }
        out.push(FreeKey {
            key: key.clone(),
            span: node.span.clone(),
            start,
            log: start > 0.0,
            was_distribution,
        });
    }
    Ok(out)
}

/// The configuration's text with `values` written at the keys' places.
pub fn with_values(text: &str, keys: &[FreeKey], values: &[f64]) -> String {
    let mut order: Vec<usize> = (0..keys.len()).collect();
    order.sort_by_key(|&i| std::cmp::Reverse(keys[i].span.start));
    let mut s = text.to_string();
    for i in order {
        // `{:e}` is the shortest exponent form that reads back to the same f64 (valid TOML).
        s.replace_range(keys[i].span.clone(), &format!("{:e}", values[i]));
    }
    s
}

/// The ROP (m/h) of a configuration at each WOB, nominal inputs (every distribution at its
/// mean), as `wob` computes it (docs/model.md §10).
pub fn rop_curve(
    config: &Config,
    wobs: &[f64],
    objective: Objective,
) -> Result<Vec<f64>, InputError> {
    let space = config.space();
    Ok(wobs
        .iter()
        .map(|&w| space.point(&space.base, w, objective).rop)
        .collect())
}

/// A window's edges as `[lo, hi]` (N).
fn window_pair(w: Window) -> [f64; 2] {
    [w.lo, w.hi]
}

/// The sweet spot of the fitted configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct FittedSpot {
    pub wob: f64,
    pub rop: f64,
    pub interior: bool,
    /// WOB intervals where ROP is within 1% and 5% of its maximum (N).
    pub window_1pct: [f64; 2],
    pub window_5pct: [f64; 2],
    /// 95% interval of the sweet-spot WOB from the keys' covariance (delta method in ln WOB);
    /// None at an end of the range or without a covariance.
    pub wob_ci: Option<[f64; 2]>,
}

/// One fitted key.
#[derive(Debug, Clone, PartialEq)]
pub struct KeyFit {
    pub key: String,
    pub start: f64,
    pub value: f64,
    pub log: bool,
    /// Standard deviation of the fitted coordinate (of ln value on a log scale).
    pub sd: Option<f64>,
    pub ci: Option<[f64; 2]>,
    pub identifiable: bool,
    pub was_distribution: bool,
}

/// A point of the fitted curve with its 95% confidence band.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurvePoint {
    pub wob: f64,
    pub rop: f64,
    pub lo: f64,
    pub hi: f64,
}

/// Everything `calibrate` reports.
#[derive(Debug, Clone)]
pub struct Calibration {
    pub keys: Vec<KeyFit>,
    /// Correlation form of `J^T W J` and its condition number.
    pub correlation: Vec<Vec<f64>>,
    pub condition: f64,
    /// Why keys are not identifiable (empty: all are).
    pub reasons: Vec<String>,
    /// Weighted sum of squared residuals (the averaged rows' scatter included), residual
    /// standard deviation `s` (m/h at unit weight), degrees of freedom and the t quantile.
    pub ssr: f64,
    pub s: f64,
    pub dof: usize,
    pub t95: f64,
    pub log: RopLog,
    /// Fitted ROP at each log point.
    pub fitted: Vec<f64>,
    pub curve: Vec<CurvePoint>,
    pub spot: FittedSpot,
    /// WOB range of the curve and the sweet-spot search (N).
    pub range: (f64, f64),
    pub objective: Objective,
    /// The fitted configuration's TOML text.
    pub fitted_text: String,
    pub iterations: usize,
    pub evaluations: usize,
    pub seconds: f64,
}

impl Calibration {
    pub fn identifiable(&self) -> bool {
        self.reasons.is_empty()
    }
}

/// The model of the fit: parameters -> configuration -> ROP.
struct Model<'a> {
    file: &'a str,
    text: &'a str,
    keys: &'a [FreeKey],
    objective: Objective,
}

impl Model<'_> {
    fn theta(&self, phi: &[f64]) -> Vec<f64> {
        phi.iter()
            .zip(self.keys)
            .map(|(&p, k)| if k.log { p.exp() } else { p })
            .collect()
    }

    fn config(&self, phi: &[f64]) -> Option<Config> {
        Config::parse(
            self.file,
            &with_values(self.text, self.keys, &self.theta(phi)),
        )
        .ok()
    }

    /// ROP at `wobs`, None where the configuration refuses the values or a ROP is not finite.
    fn rop(&self, phi: &[f64], wobs: &[f64]) -> Option<Vec<f64>> {
        let c = self.config(phi)?;
        let r = rop_curve(&c, wobs, self.objective).ok()?;
        r.iter().all(|v| v.is_finite()).then_some(r)
    }

    fn spot(&self, phi: &[f64], (lo, hi): (f64, f64)) -> Option<super::SweetSpot> {
        let c = self.config(phi)?;
        let space = c.space();
        Some(maximise(
            |w| space.point(&space.base, w, self.objective),
            lo,
            hi,
        ))
    }
}

/// What to fit: the configuration (its parsed form, its text), the log, the free keys.
pub struct CalibrationInput<'a> {
    pub config: &'a Config,
    pub text: &'a str,
    pub log: &'a RopLog,
    /// The log's name for messages.
    pub log_name: &'a str,
    pub keys: &'a [String],
    pub objective: Option<Objective>,
}

/// The default free keys: the power law's `interface.stiffness_ref` and `interface.exponent`
/// and the ROP scale `rock.specific_energy` (docs/model.md §10.1).
pub fn default_keys(config: &Config) -> Result<Vec<String>, InputError> {
    match config.law {
        crate::sample::space::LawShape::Power => Ok(vec![
            "interface.stiffness_ref".into(),
            "interface.exponent".into(),
            "rock.specific_energy".into(),
        ]),
        _ => Err(InputError::new(
            "--fit",
            "(missing)",
            format!("{}: with law = \"table\" name the free keys, e.g. --fit rock.specific_energy,interface.points[1][1]", config.file),
        )),
    }
}

/// Fits the free keys to the log (module doc). Errors name the flag, key or row.
pub fn calibrate(input: &CalibrationInput) -> Result<Calibration, InputError> {
    let start_time = Instant::now();
    let config = input.config;
    let log = input.log;
    let objective = config.objective_or(input.objective);
    let keys = resolve_keys(config, input.text, input.keys)?;
    let p = keys.len();
    if p == 0 {
        return Err(InputError::new("--fit", "(empty)", "name at least one key"));
    }
    if log.rows <= p || log.points.len() < p {
        return Err(InputError::new(
            input.log_name,
            format!("{} rows at {} distinct WOBs", log.rows, log.points.len()),
            format!(
                "too few for {p} free parameters: need at least {} rows (one more than the parameters, for the residual variance) at {p} distinct WOBs",
                p + 1
            ),
        ));
    }
    // The table law is defined inside its points only.
    for pt in &log.points {
        config
            .check_wob(&format!("{}: wob_n", input.log_name), pt.wob)
            .map_err(|e| InputError::new(e.flag, e.value, e.reason))?;
    }
    let model = Model {
        file: &config.file,
        text: input.text,
        keys: &keys,
        objective,
    };
    let wobs: Vec<f64> = log.points.iter().map(|p| p.wob).collect();
    let phi0: Vec<f64> = keys
        .iter()
        .map(|k| if k.log { k.start.ln() } else { k.start })
        .collect();
    // The starting point must evaluate: the solver refusals name their key here.
    rop_curve(config, &wobs, objective)?;
    let sqrt_w: Vec<f64> = log.points.iter().map(|p| p.weight.sqrt()).collect();
    let ys: Vec<f64> = log.points.iter().map(|p| p.rop).collect();
    let mut residuals = |phi: &[f64]| -> Option<Vec<f64>> {
        let m = model.rop(phi, &wobs)?;
        Some(
            m.iter()
                .zip(&ys)
                .zip(&sqrt_w)
                .map(|((m, y), s)| s * (y - m))
                .collect(),
        )
    };
    let bounds: Vec<(f64, f64)> = keys
        .iter()
        .zip(&phi0)
        .map(|(k, &x)| {
            if k.log {
                (x - SEARCH_FACTOR.ln(), x + SEARCH_FACTOR.ln())
            } else {
                (f64::NEG_INFINITY, f64::INFINITY)
            }
        })
        .collect();
    let steps: Vec<f64> = keys
        .iter()
        .map(|k| {
            if k.log {
                1e-6
            } else {
                1e-6 * k.start.abs().max(1.0)
            }
        })
        .collect();
    let opt = levenberg_marquardt(&mut residuals, &phi0, &bounds, &steps).ok_or_else(|| {
        InputError::new(
            "--config",
            &config.file,
            "the ROP curve cannot be evaluated at the configuration's values",
        )
    })?;
    let phi = opt.p.clone();
    let theta = model.theta(&phi);
    let fitted = model.rop(&phi, &wobs).expect("evaluated by the fit");

    // Uncertainty (docs/model.md §10.1).
    let ssr = opt.ssr + log.within_ss;
    let dof = log.rows - p;
    let s2 = ssr / dof as f64;
    let t95 = student_t_quantile(0.975, dof as f64);
    let a = lsq::normal_matrix(&opt.jacobian);
    let dmax = (0..p).map(|i| a[i][i]).fold(0.0, f64::max);
    let mut reasons = Vec::new();
    let zero: Vec<bool> = (0..p)
        .map(|i| {
            a[i][i].partial_cmp(&(1e-24 * dmax)) != Some(std::cmp::Ordering::Greater) || dmax == 0.0
        })
        .collect();
    for (i, k) in keys.iter().enumerate() {
        if zero[i] {
            reasons.push(format!(
                "{}: the ROP at the logged WOBs does not depend on it",
                k.key
            ));
        } else if opt.on_bound[i]
            || (k.log && (phi[i] - bounds[i].0).min(bounds[i].1 - phi[i]) < 1e-9)
        {
            reasons.push(format!(
                "{}: the fit runs to the end of its search (a factor {} from its start)",
                k.key,
                crate::error::num(SEARCH_FACTOR)
            ));
        }
    }
    let live: Vec<usize> = (0..p).filter(|&i| !zero[i]).collect();
    let mut correlation = vec![vec![0.0; p]; p];
    for &i in &live {
        for &j in &live {
            correlation[i][j] = a[i][j] / (a[i][i] * a[j][j]).sqrt();
        }
    }
    let sub: Vec<Vec<f64>> = live
        .iter()
        .map(|&i| live.iter().map(|&j| correlation[i][j]).collect())
        .collect();
    let (ev, evec) = symmetric_eigen(&sub);
    let condition = match (ev.first(), ev.last()) {
        (Some(&l0), Some(&l1)) if l0 > 0.0 => l1 / l0,
        (Some(_), Some(_)) => f64::INFINITY,
        _ => f64::INFINITY,
    };
    let mut cov: Option<Vec<Vec<f64>>> = None;
    if live.len() == p {
        if condition > CONDITION_MAX {
            let names: Vec<&str> = (0..live.len())
                .filter(|&k| evec[k][0].abs() >= 0.25)
                .map(|k| keys[live[k]].key.as_str())
                .collect();
            reasons.push(format!(
                "{} move together: the data fix only a combination of them (condition number {} of the correlation form of J^T W J, above {})",
                names.join(", "),
                short(condition),
                short(CONDITION_MAX)
            ));
        } else {
            cov = lsq::inverse(&a).map(|inv| {
                inv.iter()
                    .map(|row| row.iter().map(|v| s2 * v).collect())
                    .collect()
            });
        }
    }
    let mut fits = Vec::with_capacity(p);
    for (i, k) in keys.iter().enumerate() {
        let sd = cov.as_ref().map(|c| c[i][i].max(0.0).sqrt());
        let ci = sd.map(|sd| {
            let h = t95 * sd;
            if k.log {
                [(phi[i] - h).exp(), (phi[i] + h).exp()]
            } else {
                [phi[i] - h, phi[i] + h]
            }
        });
        let narrow = match (sd, k.log) {
            (Some(sd), true) => (2.0 * t95 * sd).exp() <= RATIO_MAX,
            (Some(sd), false) => t95 * sd <= 0.5 * RATIO_MAX.ln() * phi[i].abs(),
            (None, _) => false,
        };
        if let (Some(c), false) = (ci, narrow) {
            let span = if k.log {
                format!("spans a factor {}", short(c[1] / c[0]))
            } else {
                format!(
                    "has a half-width {} of the value",
                    crate::error::sig((c[1] - c[0]) / 2.0 / phi[i].abs())
                )
            };
            reasons.push(format!(
                "{}: 95% interval {}..{} {span} (identifiable needs a factor {} at most)",
                k.key,
                short(c[0]),
                short(c[1]),
                short(RATIO_MAX)
            ));
        }
        fits.push(KeyFit {
            key: k.key.clone(),
            start: k.start,
            value: theta[i],
            log: k.log,
            sd,
            ci,
            identifiable: narrow && !zero[i] && !opt.on_bound[i],
            was_distribution: k.was_distribution,
        });
    }

    // The curve, its band and the sweet spot over the configuration's range and the log's.
    let (mut lo, mut hi) = (wobs[0], wobs[wobs.len() - 1]);
    if let Some(r) = &config.wob_range {
        lo = lo.min(r.value.lo);
        hi = hi.max(r.value.hi);
    }
    if hi <= lo {
        (lo, hi) = (lo / 2.0, hi * 2.0);
        if let crate::sample::space::LawShape::Table { wob } = &config.law {
            lo = lo.max(wob[0]);
            hi = hi.min(wob[wob.len() - 1]);
        }
    }
    let grid: Vec<f64> = (0..CURVE_POINTS)
        .map(|k| (lo.ln() + (hi / lo).ln() * k as f64 / (CURVE_POINTS - 1) as f64).exp())
        .collect();
    let mid = model.rop(&phi, &grid).expect("evaluated by the fit");
    // Delta method: var m(w) = g^T C g, g = dm/dphi by central differences.
    let grads: Option<Vec<Vec<f64>>> = cov.as_ref().and_then(|_| {
        (0..p)
            .map(|j| {
                let d = steps[j] * 10.0;
                let (mut a, mut b) = (phi.clone(), phi.clone());
                a[j] -= d;
                b[j] += d;
                let (ra, rb) = (model.rop(&a, &grid)?, model.rop(&b, &grid)?);
                Some(
                    rb.iter()
                        .zip(&ra)
                        .map(|(x, y)| (x - y) / (2.0 * d))
                        .collect(),
                )
            })
            .collect()
    });
    let curve = (0..grid.len())
        .map(|k| {
            let sd = match (&cov, &grads) {
                (Some(c), Some(g)) => {
                    let mut v = 0.0;
                    for i in 0..p {
                        for j in 0..p {
                            v += g[i][k] * c[i][j] * g[j][k];
                        }
                    }
                    v.max(0.0).sqrt()
                }
                _ => f64::NAN,
            };
            CurvePoint {
                wob: grid[k],
                rop: mid[k],
                lo: mid[k] - t95 * sd,
                hi: mid[k] + t95 * sd,
            }
        })
        .collect();
    let spot0 = model.spot(&phi, (lo, hi)).expect("evaluated by the fit");
    let fitted_config = model.config(&phi).expect("evaluated by the fit");
    let f =
        |w: f64| -> f64 { rop_curve(&fitted_config, &[w], objective).map_or(f64::NAN, |v| v[0]) };
    let at = (spot0.point.wob, spot0.point.rop);
    let wob_ci = match (&cov, spot0.interior) {
        (Some(c), true) => {
            let d = 1e-4;
            let g: Option<Vec<f64>> = (0..p)
                .map(|j| {
                    let (mut a, mut b) = (phi.clone(), phi.clone());
                    a[j] -= d;
                    b[j] += d;
                    let (sa, sb) = (model.spot(&a, (lo, hi))?, model.spot(&b, (lo, hi))?);
                    Some((sb.point.wob.ln() - sa.point.wob.ln()) / (2.0 * d))
                })
                .collect();
            g.map(|g| {
                let mut v = 0.0;
                for i in 0..p {
                    for j in 0..p {
                        v += g[i] * c[i][j] * g[j];
                    }
                }
                let h = t95 * v.max(0.0).sqrt();
                [(at.0.ln() - h).exp().max(lo), (at.0.ln() + h).exp().min(hi)]
            })
        }
        _ => None,
    };
    let spot = FittedSpot {
        wob: at.0,
        rop: at.1,
        interior: spot0.interior,
        window_1pct: window_pair(window_of(f, lo, hi, &spot0, 0.01)),
        window_5pct: window_pair(window_of(f, lo, hi, &spot0, 0.05)),
        wob_ci,
    };
    if !reasons.is_empty() {
        let side = if wobs[wobs.len() - 1] < spot.wob {
            Some("below")
        } else if wobs[0] > spot.wob {
            Some("above")
        } else {
            None
        };
        if let Some(side) = side {
            reasons.push(format!(
                "every logged WOB lies {side} the fitted sweet spot ({} N{}): a log on both sides of it separates the stiffness law from the ROP scale",
                short(spot.wob),
                if spot.interior { "" } else { ", at the end of the range" }
            ));
        }
    }
    let mut fitted_text = String::new();
    fitted_text.push_str(&format!(
        "# Calibrated to the ROP log {} ({} rows): {}.\n",
        input.log_name,
        log.rows,
        fits.iter()
            .map(|k| format!("{} = {}", k.key, short(k.value)))
            .collect::<Vec<_>>()
            .join(", ")
    ));
    fitted_text.push_str(&with_values(input.text, &keys, &theta));
    Ok(Calibration {
        keys: fits,
        correlation,
        condition,
        reasons,
        ssr,
        s: s2.sqrt(),
        dof,
        t95,
        log: log.clone(),
        fitted,
        curve,
        spot,
        range: (lo, hi),
        objective,
        fitted_text,
        iterations: opt.iterations,
        evaluations: opt.evaluations,
        seconds: start_time.elapsed().as_secs_f64(),
    })
}

impl Calibration {
    /// `calibrate --json`.
    pub fn json(&self) -> Json {
        let by_key = |f: &dyn Fn(&KeyFit) -> Json| -> Json {
            Json::Object(self.keys.iter().map(|k| (k.key.clone(), f(k))).collect())
        };
        let rows: Vec<Json> = self
            .log
            .points
            .iter()
            .zip(&self.fitted)
            .map(|(p, m)| {
                json!({"wob": p.wob, "rop": p.rop, "weight": p.weight, "count": p.count,
                       "fitted": m, "residual": p.rop - m})
            })
            .collect();
        let finite = |v: f64| if v.is_finite() { json!(v) } else { Json::Null };
        json!({
            "objective": self.objective.name(),
            "fit": self.keys.iter().map(|k| k.key.clone()).collect::<Vec<_>>(),
            "params": by_key(&|k| json!(k.value)),
            "start": by_key(&|k| json!(k.start)),
            "ci": by_key(&|k| k.ci.map_or(Json::Null, |c| json!(c))),
            "scale": by_key(&|k| json!(if k.log { "log" } else { "linear" })),
            "identifiable": by_key(&|k| json!(k.identifiable)),
            "identifiable_all": self.identifiable(),
            "not_identifiable": self.reasons,
            "condition": finite(self.condition),
            "correlation": self.correlation,
            "residual": {
                "ssr": self.ssr,
                "s": self.s,
                "dof": self.dof,
                "t95": self.t95,
                "rows": self.log.rows,
                "points": self.log.points.len(),
                "averaged": self.log.averaged().iter().map(|(w, n)| json!({"wob": w, "rows": n})).collect::<Vec<_>>(),
            },
            "sweet_spot": {
                "wob": self.spot.wob,
                "rop": self.spot.rop,
                "interior": self.spot.interior,
                "window_1pct": self.spot.window_1pct,
                "window_5pct": self.spot.window_5pct,
                "wob_ci": self.spot.wob_ci,
            },
            "range": [self.range.0, self.range.1],
            "rows": rows,
            "curve": self.curve.iter().map(|c| json!({"wob": c.wob, "rop": c.rop, "lo": finite(c.lo), "hi": finite(c.hi)})).collect::<Vec<_>>(),
            "iterations": self.iterations,
            "evaluations": self.evaluations,
            "seconds": self.seconds,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn duplicates_are_averaged_with_their_weights_and_scatter_kept() {
        let log = RopLog::parse(
            "log.csv",
            "rop_m_per_h,wob_n,weight\n2,20e3,1\n# comment\n1,10e3,1\n4,20e3,3\n",
        )
        .unwrap();
        assert!(!log.was_sorted);
        assert_eq!(log.rows, 3);
        assert_eq!(log.points.len(), 2);
        assert_eq!(log.points[0].wob, 10e3);
        // (2*1 + 4*3)/4 = 3.5; scatter 1*(1.5)^2 + 3*(0.5)^2 = 3.
        assert_eq!(log.points[1].rop, 3.5);
        assert_eq!(log.points[1].weight, 4.0);
        assert_eq!(log.within_ss, 3.0);
        assert_eq!(log.averaged(), vec![(20e3, 2)]);
    }

    #[test]
    fn bad_rows_are_named() {
        let e = |t: &str| RopLog::parse("log.csv", t).unwrap_err().to_string();
        assert_eq!(
            e("wob_n,rop_m_per_h\n1e4,2\n2e4,nan\n"),
            "log.csv:3: rop_m_per_h = nan: is not finite"
        );
        assert!(e("wob_n,rop_m_per_h\n1e4,-2\n")
            .starts_with("log.csv:2: rop_m_per_h = -2: must be >= 0"));
        assert!(e("wob,rop\n1,2\n").starts_with("log.csv:1: header wob,rop: needs"));
        assert!(e("wob_n,rop_m_per_h\n0,2\n").starts_with("log.csv:2: wob_n = 0: must be > 0"));
        assert!(e("wob_n,rop_m_per_h,weight\n1,2,0\n").starts_with("log.csv:2: weight = 0"));
        assert!(e("").starts_with("log.csv (empty)"));
    }

    #[test]
    fn keys_are_found_by_path_and_values_written_in_place() {
        let text = "[a]\nx = 1.5\ny = { dist = \"normal\", mean = 2.0, std = 0.1 }\nz = [[1, 2], [3, 4]]\n";
        let root = tree::parse(text).unwrap();
        assert!(matches!(find_node(&root, "a.x").unwrap().kind, Kind::Float(v) if v == 1.5));
        assert!(matches!(
            find_node(&root, "a.z[1][0]").unwrap().kind,
            Kind::Int(3)
        ));
        assert!(find_node(&root, "a.z[2][0]").is_none());
        assert!(find_node(&root, "a.w").is_none());
        let k = |key: &str| {
            let n = find_node(&root, key).unwrap();
            FreeKey {
                key: key.into(),
                span: n.span.clone(),
                start: 0.0,
                log: false,
                was_distribution: false,
            }
        };
        let s = with_values(text, &[k("a.y"), k("a.z[1][0]")], &[0.125, 3e9]);
        assert_eq!(s, "[a]\nx = 1.5\ny = 1.25e-1\nz = [[1, 2], [3e9, 4]]\n");
    }
}
