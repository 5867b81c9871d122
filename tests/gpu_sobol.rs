//! The Saltelli design's kernel (shaders/mc_sobol.wgsl) against its CPU twin
//! (engine::cpu::mc_sobol): the same vectors at one WOB, the sweet spot of each vector within
//! the f32 maximiser's bound of docs/model.md §11, `wob --mc`'s ROP curves, and Sobol indices
//! from both designs within the bound that the per-vector bounds give them. Run on an adapter (lavapipe here): these
//! tests fail, not skip, when there is none.
//!
//! Per-vector bound at one WOB (relative to each quantity's scale; the ROP's is f E, as in
//! tests/gpu_mc.rs): the evaluation in f32 is within SAMPLE_REL = 1e-5 of the f64 one at the
//! same inputs (tests/gpu_mc.rs), and the device's draws are within 64 EPS = 3.8e-6 of the
//! CPU's; the quantities are products of powers of the inputs whose exponents sum in
//! magnitude to 7 at most here (kappa: K m_h / (rho_b E_b A_b^2) is 6), 7 x 3.8e-6 < 3e-5, so
//! TOL = 4 SAMPLE_REL.

mod common;

use sweetspot::analysis::sobol::{sobol_outputs, SaltelliRow};
use sweetspot::config::Config;
use sweetspot::engine::cpu;
use sweetspot::engine::gpu::mc_sobol::{self as gs, SOBOL_SCAN, SOBOL_ZOOM};
use sweetspot::engine::gpu::{GpuEngine, GpuOptions};
use sweetspot::engine::sobol::{DesignPoint, RangeEnd, SobolDesign, SobolJob, Vectors};
use sweetspot::engine::{Engine, EngineError};
use sweetspot::model::Objective;
use sweetspot::sample::space::{Space, THRESHOLD};
use sweetspot::sample::Axis;

const SAMPLE_REL: f64 = 1e-5;
const TOL: f64 = 4.0 * SAMPLE_REL;

#[test]
fn rust_and_wgsl_sobol_structs_agree() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    let src: String = ["common", "closed_form", "monte_carlo", "mc_sobol"]
        .iter()
        .map(|f| std::fs::read_to_string(dir.join(format!("{f}.wgsl"))).unwrap() + "\n")
        .collect();
    let module = naga::front::wgsl::parse_str(&src).unwrap();
    common::assert_struct_layouts(&[module], gs::layouts());
}

fn gpu() -> &'static GpuEngine {
    static ENGINE: std::sync::OnceLock<GpuEngine> = std::sync::OnceLock::new();
    ENGINE.get_or_init(|| common::open_adapter(GpuOptions::default()))
}

fn config(text: &str) -> Config {
    Config::parse("t.toml", text).unwrap_or_else(|e| panic!("{e}"))
}

fn granite() -> Config {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/dth_granite.toml");
    config(&std::fs::read_to_string(path).unwrap())
}

/// examples/dth_granite.toml with an uncertain power law and threshold (per-sample K, and a
/// threshold that brings the ROP near 0 for some samples: a large f E / ROP).
fn uncertain_law() -> Config {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/dth_granite.toml");
    let text = std::fs::read_to_string(path)
        .unwrap()
        .replace(
            "stiffness_ref = 4e9",
            "stiffness_ref = { dist = \"lognormal\", median = 4e9, sigma = 0.4 }",
        )
        .replace(
            "exponent = 0.7",
            "exponent = { dist = \"triangular\", lo = 0.5, mode = 0.7, hi = 0.9 }",
        )
        .replace(
            "hole_area = 1.04e-2",
            "hole_area = 1.04e-2\nthreshold = { dist = \"uniform\", lo = 0.0, hi = 150.0 }",
        );
    config(&text)
}

fn job(c: &Config, wob: f64, range: Option<Axis>, at_spot: bool, vectors: Vectors) -> SobolJob {
    SobolJob {
        space: c.space(),
        wob,
        at_spot,
        range,
        seed: 11,
        objective: Objective::Eta,
        vectors,
        curve: Vec::new(),
    }
}

/// The vector `k` of sample `i` as the CPU draws it (A, B, AB^j).
fn vector(space: &Space, seed: u64, i: u64, k: usize) -> Vec<f64> {
    let key = sweetspot::sample::rng::seed_key(seed);
    let (mut a, mut b) = (space.base.clone(), space.base.clone());
    space.draw(key, i, 0, &mut a);
    space.draw(key, i, 1, &mut b);
    match k {
        0 => a,
        1 => b,
        _ => {
            let s = space.uncertain[k - 2].slot;
            a[s] = b[s];
            a
        }
    }
}

/// The ROP's scale f E (ROP = f (E - E_th)^+: its rounding is that of f E).
fn rop_scale(space: &Space, v: &[f64], rop: f64) -> f64 {
    rop + space.rig(v).rop_factor() * v[THRESHOLD]
}

/// Every quantity at the job's WOB within TOL of its scale.
fn check_fixed(j: &SobolJob, g: &SobolDesign, c: &SobolDesign) {
    assert_eq!(g.points.len(), c.points.len());
    assert_eq!((g.first, g.per_sample), (c.first, c.per_sample));
    let mut worst = 0f64;
    for (t, (dg, dc)) in g.points.iter().zip(&c.points).enumerate() {
        let (i, k) = (c.first + (t / c.per_sample) as u64, t % c.per_sample);
        let v = vector(&j.space, j.seed, i, k);
        for q in 0..5 {
            let s = if q == 4 {
                rop_scale(&j.space, &v, dc.q[4])
            } else {
                dc.q[q].abs()
            };
            let err = (dg.q[q] - dc.q[q]).abs() / s.max(f64::MIN_POSITIVE);
            worst = worst.max(err);
            assert!(
                err <= TOL,
                "sample {i} vector {k} quantity {q}: gpu {:e} cpu {:e} ({err:e})",
                dg.q[q],
                dc.q[q]
            );
        }
    }
    eprintln!("worst quantity error {worst:.2e} of scale (bound {TOL:e})");
}

#[test]
fn design_at_one_wob_matches_the_cpu_twin() {
    let g = gpu();
    for (name, c, wob) in [
        ("granite", granite(), 8e3),
        ("uncertain law", uncertain_law(), 1.5e4),
    ] {
        eprintln!("{name}");
        let j = job(&c, wob, None, false, Vectors::Saltelli);
        let (dg, dc) = (g.mc_sobol(&j, 0..300).unwrap(), cpu::mc_sobol(&j, 0..300));
        assert_eq!(dc.per_sample, j.space.uncertain.len() + 2);
        check_fixed(&j, &dg, &dc);
        // No search: no sweet spot.
        assert!(dg
            .points
            .iter()
            .all(|p| p.spot_wob.is_nan() && p.end.is_none()));
        // Past 2^32: the counter's high word, and the carry inside one dispatch.
        let r = (1u64 << 32) - 5..(1u64 << 32) + 5;
        check_fixed(
            &j,
            &g.mc_sobol(&j, r.clone()).unwrap(),
            &cpu::mc_sobol(&j, r),
        );
    }
}

#[test]
fn a_table_law_runs_at_one_wob_and_its_search_is_refused() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/dth_granite.toml");
    let text = std::fs::read_to_string(path).unwrap().replace(
        "law = \"power\"\nstiffness_ref = 4e9       # N/m at wob_ref\nwob_ref = 8e3             # N\nexponent = 0.7",
        "law = \"table\"\nwob_ref = 8e3\npoints = [[2e3, { dist = \"uniform\", lo = 1e9, hi = 2e9 }], [1e4, 5e9], [4e4, { dist = \"normal\", mean = 9e9, std = 1e9 }]]",
    );
    assert!(text.contains("law = \"table\""));
    let c = config(&text);
    let g = gpu();
    let j = job(&c, 6e3, None, false, Vectors::Saltelli);
    check_fixed(
        &j,
        &g.mc_sobol(&j, 0..200).unwrap(),
        &cpu::mc_sobol(&j, 0..200),
    );
    let range = c.wob_range.as_ref().map(|r| r.value);
    let j = job(&c, 6e3, range, false, Vectors::Saltelli);
    match g.mc_sobol(&j, 0..10) {
        Err(EngineError::Unsupported(why)) => assert!(why.contains("table"), "{why}"),
        other => panic!("{other:?}"),
    }
}

/// The device's sweet-spot bound for one vector (docs/model.md §11): with c the curvature
/// -(ln ROP)'' in ln(WOB) at the CPU's maximum and eps the device ROP's error relative to
/// the maximum, the ROP at the device's WOB is within delta = c h^2/8 + 2 (L + 2) eps of the
/// maximum (h the last zoom spacing, L the zoom levels), and its ln(WOB) within
/// sqrt(2 delta / c) of the maximiser's. (delta, location bound).
fn spot_bound(space: &Space, v: &[f64], axis: Axis, wob: f64) -> (f64, f64) {
    let lnr = |x: f64| space.point(v, x.exp(), Objective::Eta).rop.ln();
    let (x, h) = (wob.ln(), 1e-3);
    let c = -(lnr(x + h) + lnr(x - h) - 2.0 * lnr(x)) / (h * h);
    assert!(c > 0.0, "not a maximum: {c}");
    let rop = space.point(v, wob, Objective::Eta).rop;
    let eps = TOL * rop_scale(space, v, rop) / rop;
    let hl = (axis.hi.ln() - axis.lo.ln()) / (SOBOL_SCAN - 1) as f64 / 4f64.powi(SOBOL_ZOOM as i32);
    let delta = c * hl * hl / 8.0 + 2.0 * (SOBOL_ZOOM as f64 + 2.0) * eps;
    (delta, (2.0 * delta / c).sqrt())
}

/// Checks every sweet spot of the design against the CPU's: the ROP at the device's WOB
/// within delta of the maximum (at a range end the end is a point of every grid, so only
/// the noise term 2 (L + 2) eps remains), an interior one's ln(WOB) within its bound.
fn check_spots(j: &SobolJob, g: &SobolDesign, c: &SobolDesign) {
    let axis = j.range.unwrap();
    let levels = SOBOL_ZOOM as f64;
    let (mut interior, mut worst, mut ends_differ) = (0usize, 0f64, 0usize);
    let (mut widest, mut off_max) = (0f64, 0f64);
    for (t, (dg, dc)) in g.points.iter().zip(&c.points).enumerate() {
        let (i, k) = (c.first + (t / c.per_sample) as u64, t % c.per_sample);
        let v = vector(&j.space, j.seed, i, k);
        let best = j.space.point(&v, dc.spot_wob, Objective::Eta).rop;
        let at_gpu = j.space.point(&v, dg.spot_wob, Objective::Eta).rop;
        if best == 0.0 {
            // No WOB of the range drills (threshold above the energy): both keep the low end.
            assert_eq!(
                (dg.end, dc.end),
                (dc.end, Some(RangeEnd::Low)),
                "sample {i}"
            );
            continue;
        }
        let delta = if dc.end.is_some() {
            ends_differ += (dg.end != dc.end) as usize;
            2.0 * (levels + 2.0) * TOL * rop_scale(&j.space, &v, best) / best
        } else {
            interior += 1;
            let (delta, dx) = spot_bound(&j.space, &v, axis, dc.spot_wob);
            let off = (dg.spot_wob.ln() - dc.spot_wob.ln()).abs();
            worst = worst.max(off / dx);
            widest = widest.max(dx);
            off_max = off_max.max(off);
            assert!(
                off <= dx + 1e-9,
                "sample {i} vector {k}: ln WOB {off:e} off (bound {dx:e})"
            );
            delta
        };
        assert!(
            at_gpu >= best * (1.0 - delta),
            "sample {i} vector {k}: ROP {at_gpu:e} at the device's WOB {:e}, max {best:e} at {:e} (delta {delta:e})",
            dg.spot_wob,
            dc.spot_wob
        );
        if j.at_spot {
            // The ROP there: the device's error on top of the loss.
            let s = rop_scale(&j.space, &v, best);
            assert!(
                (dg.q[4] - best).abs() <= TOL * s + delta * best,
                "sample {i} vector {k}: ROP {:e} vs {best:e}",
                dg.q[4]
            );
        }
    }
    assert!(interior * 2 >= g.points.len(), "{interior} interior");
    eprintln!(
        "{interior} interior sweet spots; worst ln WOB offset {worst:.3} of its bound \
         (largest offset {off_max:.2e}, widest bound {widest:.2e}); {ends_differ} at a range end \
         on one side only"
    );
}

#[test]
fn sweet_spots_are_within_the_f32_maximisers_bound() {
    let g = gpu();
    for c in [granite(), uncertain_law()] {
        let range = c.wob_range.as_ref().map(|r| r.value);
        for at_spot in [false, true] {
            let j = job(&c, 8e3, range, at_spot, Vectors::Saltelli);
            let (dg, dc) = (g.mc_sobol(&j, 0..64).unwrap(), cpu::mc_sobol(&j, 0..64));
            check_spots(&j, &dg, &dc);
            if !at_spot {
                check_fixed(&j, &dg, &dc);
            }
        }
        // `mc --at sweet-spot`: A alone, the vectors 0 of the Saltelli design.
        let j = job(&c, f64::NAN, range, true, Vectors::A);
        let (dg, dc) = (g.mc_sobol(&j, 0..64).unwrap(), cpu::mc_sobol(&j, 0..64));
        assert_eq!(dc.per_sample, 1);
        check_spots(&j, &dg, &dc);
    }
}

/// A bound on the change of (S_j, ST_j) when every output moves by at most its `t` (first-
/// order perturbation kept exact: (d + e)^2 - d^2 <= 2|d| e + e^2), from the CPU's outputs.
fn index_bound(fa: &[f64], fb: &[f64], fab: &[f64], t: [&[f64]; 3]) -> (f64, f64) {
    let n = fa.len() as f64;
    let m = 2.0 * n;
    let mean = (fa.iter().sum::<f64>() + fb.iter().sum::<f64>()) / m;
    let tmean = (t[0].iter().sum::<f64>() + t[1].iter().sum::<f64>()) / m;
    let (mut v, mut dv) = (0.0, 0.0);
    for (x, e) in fa.iter().zip(t[0]).chain(fb.iter().zip(t[1])) {
        let (d, u) = (x - mean, e + tmean);
        v += d * d;
        dv += 2.0 * d.abs() * u + u * u;
    }
    let (v, dv) = (v / (m - 1.0), dv / (m - 1.0));
    let (mut f, mut df, mut tt, mut dt) = (0.0, 0.0, 0.0, 0.0);
    for i in 0..fa.len() {
        let (d, e) = (fb[i] - fab[i], t[1][i] + t[2][i]);
        f += d * d;
        df += 2.0 * d.abs() * e + e * e;
        let (d, e) = (fa[i] - fab[i], t[0][i] + t[2][i]);
        tt += d * d;
        dt += 2.0 * d.abs() * e + e * e;
    }
    let (f, df, tt, dt) = (f / m, df / m, tt / m, dt / m);
    assert!(dv < v, "the bound is no bound: {dv} vs {v}");
    ((df + f / v * dv) / (v - dv), (dt + tt / v * dv) / (v - dv))
}

#[test]
fn indices_from_both_designs_agree_within_the_per_vector_bounds() {
    let g = gpu();
    let c = granite();
    let range = c.wob_range.as_ref().map(|r| r.value);
    let n = 512u64;
    for at_spot in [false, true] {
        let j = job(&c, 8e3, range, at_spot, Vectors::Saltelli);
        let (dg, dc) = (g.mc_sobol(&j, 0..n).unwrap(), cpu::mc_sobol(&j, 0..n));
        check_spots(&j, &dg, &dc);
        // Per vector and output (eta, energy, rop): its value and its bound. The sweet-spot
        // WOB's own bound, sqrt(2 delta / c), is wider than its spread over these inputs: it
        // bounds no index, so that output is compared through check_spots alone.
        let outs = |p: &DesignPoint| [p.q[0], p.q[3], p.q[4]];
        let per = dc.per_sample;
        let mut tol = vec![[0f64; 3]; dc.points.len()];
        for (t, p) in dc.points.iter().enumerate() {
            let (i, k) = (t / per, t % per);
            let v = vector(&j.space, j.seed, i as u64, k);
            let rop_loss = if at_spot {
                spot_bound(&j.space, &v, range.unwrap(), p.spot_wob).0 * p.q[4]
            } else {
                0.0
            };
            // At the sweet spot eta and the energy move with the ROP's loss: f E' = ROP'.
            let f = j.space.rig(&v).rop_factor();
            let e_loss = rop_loss / f;
            let e0 = p.q[3] / p.q[0];
            tol[t] = [
                TOL * p.q[0].abs() + e_loss / e0,
                TOL * p.q[3].abs() + e_loss,
                TOL * rop_scale(&j.space, &v, p.q[4]) + rop_loss,
            ];
        }
        let rows = |d: &SobolDesign| -> Vec<SaltelliRow> {
            (0..n)
                .map(|i| {
                    let s = d.sample(i);
                    SaltelliRow {
                        a: outs(&s[0]).to_vec(),
                        b: outs(&s[1]).to_vec(),
                        ab: s[2..].iter().map(|p| outs(p).to_vec()).collect(),
                    }
                })
                .collect()
        };
        let (ig, ic) = (
            sobol_outputs(&rows(&dg), 3, 20, 3),
            sobol_outputs(&rows(&dc), 3, 20, 3),
        );
        for q in 0..3 {
            let col = |v: usize| -> (Vec<f64>, Vec<f64>) {
                (0..n as usize)
                    .map(|i| (outs(&dc.points[i * per + v])[q], tol[i * per + v][q]))
                    .unzip()
            };
            let ((fa, ta), (fb, tb)) = (col(0), col(1));
            for jn in 0..per - 2 {
                let (fab, tab) = col(2 + jn);
                let (bs, bt) = index_bound(&fa, &fb, &fab, [&ta, &tb, &tab]);
                let (sg, sc) = (&ig[q].2[jn], &ic[q].2[jn]);
                eprintln!(
                    "output {q} input {jn}: S {:.6} vs {:.6} (bound {bs:.1e}), ST {:.6} vs {:.6} (bound {bt:.1e})",
                    sg.first, sc.first, sg.total, sc.total
                );
                assert!((sg.first - sc.first).abs() <= bs, "output {q} input {jn}");
                assert!((sg.total - sc.total).abs() <= bt, "output {q} input {jn}");
            }
        }
    }
}

#[test]
fn wob_mc_curves_and_sweet_spots_match_the_cpu_twin() {
    // `wob --mc`: A alone with the range's WOBs as the curve; each ROP within TOL of its
    // scale f E at that WOB, and the sweet spots within their bound.
    let g = gpu();
    for c in [granite(), uncertain_law()] {
        let axis = c.wob_range.as_ref().map(|r| r.value).unwrap();
        let mut j = job(&c, f64::NAN, Some(axis), true, Vectors::A);
        j.curve = axis.values();
        let m = j.curve.len();
        let (dg, dc) = (g.mc_sobol(&j, 0..100).unwrap(), cpu::mc_sobol(&j, 0..100));
        assert_eq!(dc.curves.len(), 100 * m);
        assert_eq!(dg.curves.len(), dc.curves.len());
        check_spots(&j, &dg, &dc);
        for t in 0..100 {
            let v = vector(&j.space, j.seed, t as u64, 0);
            for (k, (&rg, &rc)) in dg.curve(t, m).iter().zip(dc.curve(t, m)).enumerate() {
                let s = rop_scale(&j.space, &v, rc);
                assert!(
                    (rg - rc).abs() <= TOL * s,
                    "sample {t} WOB {}: ROP {rg:e} vs {rc:e}",
                    j.curve[k]
                );
            }
        }
    }
}
