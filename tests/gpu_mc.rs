//! The GPU Monte Carlo kernel (shaders/monte_carlo.wgsl) against its CPU twin
//! (engine::cpu::monte_carlo): the same seed draws the same inputs, the statistics agree within
//! f32 rounding, and the result does not depend on the chunking.
//!
//! Tests on an adapter skip with a message when there is none, unless SWEETSPOT_REQUIRE_GPU=1,
//! under which they fail (CI runs them on lavapipe).
//!
//! Tolerances come from f32 rounding, not from the standard error (the samples are the same):
//! EPS = 2^-24 is the f32 unit roundoff. The kernel's uniforms are within 2 EPS (relative)
//! of the CPU's, each inverse CDF and each group of the rig adds a few roundings, and the f32
//! closed form is within 5e-6 relative of the f64 one (its own test in tests/gpu.rs), so a
//! sample's quantities are allowed SAMPLE_REL = 1e-5 (about 170 EPS) relative; its drawn inputs
//! DRAW_REL = 64 EPS of their scale (value, or the law's spread where the value is near 0).

use std::path::Path;
use std::sync::OnceLock;

mod common;

use sweetspot::analysis::stats::SKETCH_SUB_BITS;
use sweetspot::config::Config;
use sweetspot::engine::cpu;
use sweetspot::engine::gpu::monte_carlo::{self as gmc, N_SLOTS};
use sweetspot::engine::gpu::{DispatchLimits, GpuEngine, GpuOptions};
use sweetspot::engine::mc::{McJob, McSummary, MC_BLOCK};
use sweetspot::engine::Engine;
use sweetspot::model::Objective;
use sweetspot::sample::dist::Dist;
use sweetspot::sample::space::TABLE_K;

const EPS: f64 = 1.0 / 16_777_216.0;
const DRAW_REL: f64 = 64.0 * EPS;
const SAMPLE_REL: f64 = 1e-5;

// ---------------------------------------------------------------------------------------
// Without an adapter

#[test]
fn rust_and_wgsl_monte_carlo_structs_agree() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    let read = |f: &str| std::fs::read_to_string(dir.join(f)).unwrap();
    let src = format!(
        "{}\n{}\n{}",
        read("common.wgsl"),
        read("closed_form.wgsl"),
        read("monte_carlo.wgsl")
    );
    let module = naga::front::wgsl::parse_str(&src).unwrap();
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).unwrap();
    let modules = [module];
    for (name, h, size) in common::assert_struct_layouts(&modules, gmc::layouts()) {
        assert_eq!(layouter[h].size as usize, size, "{name}: layouter size");
    }
}

// ---------------------------------------------------------------------------------------
// Configurations

const RIG: &str = r#"
[hammer]
mass = 12.0
impact_velocity = { dist = "normal", mean = 9.0, std = 0.3 }
frequency = 25.0
[bit]
modulus = 210e9
density = 7850.0
area = 4.5e-3
[rock]
modulus = { dist = "normal", mean = 60e9, std = ROCK_STD }
density = { dist = "triangular", lo = 2600.0, mode = 2650.0, hi = 2700.0 }
area = { dist = "uniform", lo = 5e-2, hi = 1e-1 }
specific_energy = { dist = "lognormal", median = 2.5e8, sigma = 0.25 }
threshold = { dist = "uniform", lo = 50.0, hi = 250.0 }
hole_area = 1.04e-2
"#;

/// Every law, a normal truncated at 0 (E_r, standard deviation `rock_std`), a threshold that
/// zeroes the ROP of some samples, and an uncertain power law (per-sample K).
fn all_laws(rock_std: &str) -> String {
    let rig = RIG.replace("ROCK_STD", rock_std);
    format!(
        "{rig}[interface]\nlaw = \"power\"\nstiffness_ref = {{ dist = \"lognormal\", median = 4e9, sigma = 0.5 }}\n\
         wob_ref = 8e3\nexponent = {{ dist = \"triangular\", lo = 0.5, mode = 0.7, hi = 0.9 }}\n"
    )
}

/// A table law with uncertain K at every point.
fn table_law() -> String {
    let rig = RIG.replace("ROCK_STD", "20e9");
    format!(
        "{rig}[interface]\nlaw = \"table\"\nwob_ref = 8e3\npoints = [[2e3, {{ dist = \"uniform\", lo = 1e9, hi = 2e9 }}], \
         [6e3, {{ dist = \"normal\", mean = 3e9, std = 5e8 }}], [1e4, {{ dist = \"lognormal\", median = 5e9, sigma = 0.3 }}], \
         [2e4, 8e9]]\n"
    )
}

fn job(text: &str, wob: Option<f64>, n: u64, seed: u64) -> McJob {
    let c = Config::parse("t.toml", text).unwrap_or_else(|e| panic!("{e}"));
    let wob = wob.unwrap_or_else(|| c.wob_ref().unwrap());
    McJob::new(c.space(), wob, seed, n)
}

/// The `bench` job: examples/dth_granite.toml at WOB = 8 kN, seed 1 (cli/bench.rs).
fn bench_job(n: u64) -> McJob {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/dth_granite.toml");
    let text = std::fs::read_to_string(path).unwrap();
    job(&text, Some(8e3), n, 1)
}

// ---------------------------------------------------------------------------------------
// On an adapter

fn require_gpu() -> bool {
    std::env::var("SWEETSPOT_REQUIRE_GPU").is_ok_and(|v| v == "1")
}

fn open(opts: GpuOptions) -> Option<GpuEngine> {
    match GpuEngine::first_available(opts) {
        Ok(Some(e)) => Some(e),
        Ok(None) if require_gpu() => {
            panic!("SWEETSPOT_REQUIRE_GPU=1 but no adapter (install mesa-vulkan-drivers)")
        }
        Ok(None) => {
            eprintln!("skipped: no GPU adapter (SWEETSPOT_REQUIRE_GPU=1 makes this a failure)");
            None
        }
        Err(e) => panic!("opening the adapter failed: {e}"),
    }
}

fn gpu() -> Option<&'static GpuEngine> {
    static ENGINE: OnceLock<Option<GpuEngine>> = OnceLock::new();
    ENGINE.get_or_init(|| open(GpuOptions::default())).as_ref()
}

/// The spread of a law (for draws near 0, where a relative bound means nothing).
fn scale(d: &Dist) -> f64 {
    match *d {
        Dist::Uniform { lo, hi } | Dist::Triangular { lo, hi, .. } => hi - lo,
        Dist::Normal { std, .. } => std,
        Dist::Lognormal { median, .. } => median,
    }
}

/// Sample `first_block * 4096 + t` drawn on the device against Space::draw in f64: every
/// uncertain input, then the five quantities against Space::point of the CPU's draws.
fn check_draws(g: &GpuEngine, j: &McJob, first_block: u32, count: u32) {
    let dev = g.mc_draws(j, first_block, count).unwrap();
    assert_eq!(dev.len(), count as usize);
    let space = &j.space;
    let (mut worst_in, mut worst_q) = (0f64, 0f64);
    for (t, d) in dev.iter().enumerate() {
        let i = first_block as u64 * MC_BLOCK + t as u64;
        let mut v = space.base.clone();
        space.draw(j.key(), i, 0, &mut v);
        for u in &space.uncertain {
            // The kernel keeps the rig's slots and, for a table, the two points around the WOB.
            let eff = if u.slot < TABLE_K { Some(u.slot) } else { None };
            if let Some(s) = eff {
                assert!(s < N_SLOTS);
                let (want, got) = (v[u.slot], d.slots[s] as f64);
                let err = (got - want).abs() / want.abs().max(scale(&u.dist));
                worst_in = worst_in.max(err);
                assert!(
                    err <= DRAW_REL,
                    "sample {i} {}: gpu {got:e} cpu {want:e} ({err:e} of its scale)",
                    u.key
                );
            }
        }
        // The evaluation alone: the CPU's quantities at the device's inputs (the rig's and the
        // power law's slots; a table's K stay the CPU's, within f32 rounding of the device's).
        let mut vd = v.clone();
        for u in space.uncertain.iter().filter(|u| u.slot < TABLE_K) {
            vd[u.slot] = d.slots[u.slot] as f64;
        }
        let p = space.point(&vd, j.wob, j.objective);
        let want = [
            j.objective.pick(p.eta, p.eta_frag),
            p.kappa,
            p.lambda,
            p.energy,
            p.rop,
        ];
        // ROP = f (E - E_th)^+: its rounding is that of f E, not of the difference.
        let rop_scale =
            p.rop + space.rig(&vd).rop_factor() * vd[sweetspot::sample::space::THRESHOLD];
        for (q, (&got, &want)) in d.q.iter().zip(&want).enumerate() {
            let s = if q == 4 { rop_scale } else { want.abs() };
            let err = (got as f64 - want).abs() / s.max(f64::MIN_POSITIVE);
            worst_q = worst_q.max(err);
            assert!(
                err <= SAMPLE_REL,
                "sample {i} quantity {q}: gpu {got:e} cpu {want:e} ({err:e})"
            );
        }
    }
    eprintln!(
        "draws from block {first_block}: worst input error {worst_in:.2e} of scale, \
         worst quantity error {worst_q:.2e}"
    );
}

#[test]
fn same_seed_draws_the_same_inputs_on_gpu_and_cpu() {
    let Some(g) = gpu() else { return };
    for (name, text, wob) in [
        // mean/std = 1.5: 7% of the normal's mass is cut at 0.
        ("all laws", all_laws("40e9"), 1.2e4),
        ("table", table_law(), 8e3),
    ] {
        eprintln!("{name}");
        let j = job(&text, Some(wob), 1 << 40, 7);
        check_draws(g, &j, 0, 8192);
        // Past 2^32: the counter's high word is in use.
        check_draws(g, &j, (1 << 20) + 3, 4096);
    }
    check_draws(g, &bench_job(1 << 20), 17, 4096);
}

/// GPU statistics against the CPU's for the same samples.
fn compare(g: &GpuEngine, j: &McJob) -> (McSummary, McSummary) {
    let c = cpu::monte_carlo(j, 0..j.blocks());
    let d = g.monte_carlo(j, 0..j.blocks()).unwrap();
    assert_eq!(d.n + d.nonfinite, j.n);
    assert_eq!(d.n, c.n, "finite samples");
    assert_eq!(d.eta_hist.counts.iter().sum::<u64>(), d.n);
    // Bins differ only by samples within f32 rounding of a bin edge.
    let moved: u64 = d
        .eta_hist
        .counts
        .iter()
        .zip(&c.eta_hist.counts)
        .map(|(a, b)| a.abs_diff(*b))
        .sum();
    assert!(moved * 1000 <= j.n, "eta histogram: {moved} samples moved");
    let bucket = 2f64.powi(-(SKETCH_SUB_BITS as i32));
    for q in 0..5 {
        let (a, b) = (d.stats(q), c.stats(q));
        assert_eq!(d.quantities[q].sketch.total(), d.n);
        // Each sample within SAMPLE_REL of its magnitude, so the mean within SAMPLE_REL of
        // max |x|; the f32 sums add at most 70 EPS of sum |x - shift| (64 sequential adds, a
        // 6-level tree) per block.
        let big = b.max.abs().max(b.min.abs());
        eprintln!(
            "quantity {q}: mean gpu - cpu {:.1e} of max |x|, std {:.1e}, p50 {:.1e} relative",
            (a.mean - b.mean).abs() / big,
            (a.std - b.std).abs() / big,
            (a.p50 / b.p50 - 1.0).abs()
        );
        let tol_mean = SAMPLE_REL * big + 70.0 * EPS * (b.std + (b.mean - j.shift[q]).abs());
        assert!(
            (a.mean - b.mean).abs() <= tol_mean,
            "quantity {q}: mean gpu {} cpu {} (tol {tol_mean:e})",
            a.mean,
            b.mean
        );
        let tol_std = 2.0 * SAMPLE_REL * big + 70.0 * EPS * b.std;
        assert!(
            (a.std - b.std).abs() <= tol_std,
            "quantity {q}: std gpu {} cpu {} (tol {tol_std:e})",
            a.std,
            b.std
        );
        // The extremes come from the most extreme inputs, where a truncated normal's draw
        // cancels (above): within two sketch buckets, as the quantiles.
        for (x, y) in [(a.min, b.min), (a.max, b.max)] {
            let tol = 2.0 * bucket * y.abs() + SAMPLE_REL * big;
            assert!((x - y).abs() <= tol, "quantity {q}: extreme {x} vs {y}");
        }
        // Quantiles: the same rank lands in the same bucket or a neighbour (a sample
        // within f32 rounding of a bucket edge can cross it).
        for (x, y) in [
            (a.p5, b.p5),
            (a.p10, b.p10),
            (a.p50, b.p50),
            (a.p90, b.p90),
            (a.p95, b.p95),
        ] {
            let tol = 2.0 * bucket * y.abs() + SAMPLE_REL * big;
            assert!((x - y).abs() <= tol, "quantity {q}: quantile {x} vs {y}");
        }
    }
    (d, c)
}

#[test]
fn statistics_agree_with_the_cpu_for_the_bench_job() {
    let Some(g) = gpu() else { return };
    // A partial last block.
    let (d, _) = compare(g, &bench_job(300 * MC_BLOCK + 777));
    assert_eq!(d.nonfinite, 0);
}

#[test]
fn statistics_agree_with_the_cpu_for_every_law() {
    let Some(g) = gpu() else { return };
    // mean/std = 3 for E_r: samples within 1e-3 of the bound, where x = mean + std z cancels
    // and f32 keeps only about 6e-7 mean / x of x, are rarer than one in 1e5.
    compare(
        g,
        &job(&all_laws("20e9"), Some(1.2e4), 200 * MC_BLOCK + 5, 11),
    );
    // Inside the table (between its second and third points), on a point, and clamped.
    for wob in [8e3, 1e4, 1.5e3, 3e4] {
        compare(g, &job(&table_law(), Some(wob), 50 * MC_BLOCK + 1, 3));
    }
}

#[test]
fn half_space_and_eta_frag_agree_with_the_cpu() {
    // The rock on a half-space (fixed buttons: the effective area folded into the rock-area
    // slot), its modulus and density uncertain; the objective eta_frag on both twins.
    let Some(g) = gpu() else { return };
    let text = all_laws("20e9").replace(
        "area = { dist = \"uniform\", lo = 5e-2, hi = 1e-1 }\n",
        "contact = \"half-space\"\nbuttons = 12\nbutton_radius = 3e-2\npoisson = 0.25\n",
    );
    assert!(text.contains("half-space"));
    let c = Config::parse("t.toml", &text).unwrap_or_else(|e| panic!("{e}"));
    for objective in Objective::ALL {
        let j = McJob::with_objective(c.space(), 1.2e4, 5, 100 * MC_BLOCK + 3, objective);
        check_draws(g, &j, 0, 4096);
        compare(g, &j);
    }
}

#[test]
fn a_configuration_without_distributions_gives_its_point_value() {
    let Some(g) = gpu() else { return };
    let text = all_laws("20e9")
        .replace("{ dist = \"normal\", mean = 9.0, std = 0.3 }", "9.0")
        .replace("{ dist = \"normal\", mean = 60e9, std = 20e9 }", "60e9")
        .replace(
            "{ dist = \"triangular\", lo = 2600.0, mode = 2650.0, hi = 2700.0 }",
            "2650.0",
        )
        .replace("{ dist = \"uniform\", lo = 5e-2, hi = 1e-1 }", "7.5e-2")
        .replace(
            "{ dist = \"lognormal\", median = 2.5e8, sigma = 0.25 }",
            "2.5e8",
        )
        .replace("{ dist = \"uniform\", lo = 50.0, hi = 250.0 }", "100.0")
        .replace("{ dist = \"lognormal\", median = 4e9, sigma = 0.5 }", "4e9")
        .replace(
            "{ dist = \"triangular\", lo = 0.5, mode = 0.7, hi = 0.9 }",
            "0.7",
        );
    assert!(!text.contains("dist"));
    let j = job(&text, None, 10_000, 1);
    let s = g.monte_carlo(&j, 0..j.blocks()).unwrap();
    assert_eq!(s.n, 10_000);
    for q in 0..5 {
        let st = s.stats(q);
        // Every sample is the same f32 value x32: the sums are exactly n (x32 - s32), moved to
        // the f64 shift exactly, so the spread is 0 and the mean is x32, within SAMPLE_REL of
        // the point value.
        assert_eq!(st.std, 0.0, "quantity {q}");
        assert_eq!(st.min, st.max);
        assert_eq!(st.mean, st.min, "quantity {q}");
        assert!((st.mean - j.shift[q]).abs() <= SAMPLE_REL * j.shift[q].abs());
    }
}

#[test]
fn chunking_and_dispatch_shape_do_not_change_a_bit() {
    if gpu().is_none() {
        return;
    }
    let j = job(&all_laws("20e9"), Some(1.2e4), 37 * MC_BLOCK + 1000, 5);
    let reference = gpu().unwrap().monte_carlo(&j, 0..j.blocks()).unwrap();
    // (chunk blocks, workgroups per dimension, blocks between counter readings)
    for (chunk, dim, flush) in [
        (1u64, 65535u32, 1u64),
        (3, 2, 5),
        (7, 65535, 1 << 30),
        (16, 4, 16),
    ] {
        let g = open(GpuOptions {
            mc_chunk_blocks: chunk,
            mc_flush_blocks: flush,
            limits: Some(DispatchLimits {
                max_workgroups_per_dimension: dim,
                max_storage_buffer_binding_size: 1 << 30,
                max_buffer_size: 1 << 30,
                max_texture_dimension_2d: 8192,
            }),
            ..GpuOptions::default()
        })
        .unwrap();
        let s = g.monte_carlo(&j, 0..j.blocks()).unwrap();
        assert_eq!(
            s, reference,
            "chunks of {chunk} blocks, {dim} workgroups per dimension"
        );
    }
    // Split into shards and merged: the same statistics (exact merges).
    let g = gpu().unwrap();
    let mut merged = g.monte_carlo(&j, 0..10).unwrap();
    merged.merge(&g.monte_carlo(&j, 10..j.blocks()).unwrap());
    assert_eq!(merged.n, reference.n);
    assert_eq!(merged.eta_hist, reference.eta_hist);
    for q in 0..5 {
        assert_eq!(merged.stats(q), reference.stats(q));
        assert_eq!(merged.quantities[q].sketch, reference.quantities[q].sketch);
    }
}

#[test]
fn mc_command_runs_on_the_gpu_backend() {
    if gpu().is_none() {
        return;
    }
    let cfg = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/dth_granite.toml");
    let run = |backend: &str| {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_sweetspot"))
            .args(["mc", "--config"])
            .arg(&cfg)
            .args(["-n", "50000", "--seed", "9", "--backend", backend, "--json"])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let stderr = String::from_utf8_lossy(&out.stderr).to_string();
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        (v, stderr)
    };
    let (g, stderr) = run("gpu");
    assert!(stderr.contains("on gpu"), "{stderr}");
    let (c, _) = run("cpu");
    assert_eq!(g["n"], c["n"]);
    for q in ["eta", "kappa", "lambda", "energy", "rop"] {
        let (a, b) = (
            g[q]["mean"].as_f64().unwrap(),
            c[q]["mean"].as_f64().unwrap(),
        );
        assert!((a - b).abs() <= SAMPLE_REL * b.abs(), "{q}: {a} vs {b}");
    }
}
