//! The drilling commands from the outside: wob, mc (and --sobol), shards and merge.

use assert_cmd::Command;
use serde_json::Value;

fn bin() -> Command {
    Command::cargo_bin("sweetspot").unwrap()
}

fn example(name: &str) -> String {
    format!("{}/examples/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn json_of(out: &[u8]) -> Value {
    let text = std::str::from_utf8(out).unwrap();
    assert_eq!(text.trim().lines().count(), 1, "one JSON object: {text}");
    serde_json::from_str(text).unwrap()
}

#[test]
fn wob_json_has_the_rows_and_the_sweet_spot() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("rop.png");
    let out = bin()
        .args([
            "wob",
            "--config",
            &example("dth_granite.toml"),
            "--json",
            "-o",
        ])
        .arg(&png)
        .assert()
        .success();
    let j = json_of(&out.get_output().stdout);
    let rows = j["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 60);
    for k in [
        "wob",
        "stiffness",
        "kappa",
        "lambda",
        "eta",
        "energy",
        "rop",
    ] {
        assert!(rows[0][k].is_f64(), "{k}");
    }
    let s = &j["sweet_spot"];
    let best = rows
        .iter()
        .map(|r| r["rop"].as_f64().unwrap())
        .fold(0.0, f64::max);
    // The optimiser's maximum is at least the grid's best.
    assert!(s["rop"].as_f64().unwrap() >= best);
    for k in ["wob", "rop", "eta", "kappa"] {
        assert!(s[k].is_f64(), "{k}");
    }
    let img = image::open(&png).expect("a PNG");
    assert!(img.width() > 700 && img.height() > 400);
}

#[test]
fn wob_mc_reports_bands_in_order() {
    let out = bin()
        .args([
            "wob",
            "--config",
            &example("dth_granite.toml"),
            "--mc",
            "300",
            "--json",
        ])
        .assert()
        .success();
    let j = json_of(&out.get_output().stdout);
    for b in j["mc"]["bands"].as_array().unwrap() {
        let (a, m, c) = (
            b["p10"].as_f64().unwrap(),
            b["p50"].as_f64().unwrap(),
            b["p90"].as_f64().unwrap(),
        );
        assert!(a <= m && m <= c);
    }
    let s = &j["mc"]["sweet_spot_wob"];
    assert!(s["p10"].as_f64().unwrap() <= s["p90"].as_f64().unwrap());
}

#[test]
fn mc_json_has_every_quantity() {
    let out = bin()
        .args([
            "mc",
            "--config",
            &example("dth_granite.toml"),
            "-n",
            "2e4",
            "--seed",
            "3",
            "--json",
        ])
        .assert()
        .success();
    let j = json_of(&out.get_output().stdout);
    assert_eq!(j["n"], 20000);
    assert_eq!(j["seed"], 3);
    for q in ["eta", "kappa", "lambda", "energy", "rop"] {
        for k in ["mean", "std", "p5", "p10", "p50", "p90", "p95"] {
            assert!(j[q][k].is_f64(), "{q}.{k}");
        }
        let p: Vec<f64> = ["p5", "p10", "p50", "p90", "p95"]
            .iter()
            .map(|k| j[q][k].as_f64().unwrap())
            .collect();
        assert!(p.windows(2).all(|w| w[0] <= w[1]), "{q}: {p:?}");
    }
}

#[test]
fn sharded_mc_merges_into_the_unsharded_result() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = example("dth_granite.toml");
    let full = bin()
        .args([
            "mc", "--config", &cfg, "-n", "50000", "--seed", "5", "--json",
        ])
        .assert()
        .success();
    let mut parts = Vec::new();
    for i in 1..=3 {
        let p = dir.path().join(format!("part{i}.json"));
        bin()
            .args([
                "mc",
                "--config",
                &cfg,
                "-n",
                "50000",
                "--seed",
                "5",
                "--shard",
                &format!("{i}/3"),
                "-o",
            ])
            .arg(&p)
            .assert()
            .success();
        parts.push(p);
    }
    parts.swap(0, 2);
    let merged = bin()
        .arg("merge")
        .args(&parts)
        .arg("--json")
        .assert()
        .success();
    assert_eq!(full.get_output().stdout, merged.get_output().stdout);
    // A missing part is refused.
    bin()
        .arg("merge")
        .args(&parts[..2])
        .assert()
        .code(2)
        .stderr(predicates::str::contains("missing"));
}

#[test]
fn sharded_map_merges_into_the_unsharded_array() {
    let dir = tempfile::tempdir().unwrap();
    let axes = ["--kappa", "1e-2:1e2:64:log", "--lambda", "0:1:33"];
    let full = dir.path().join("full.npy");
    bin()
        .arg("map")
        .args(axes)
        .arg("--data")
        .arg(&full)
        .assert()
        .success();
    let mut tiles = Vec::new();
    for i in 1..=4 {
        let t = dir.path().join(format!("t{i}.npy"));
        bin()
            .arg("map")
            .args(axes)
            .args(["--shard", &format!("{i}/4"), "--data"])
            .arg(&t)
            .assert()
            .success();
        tiles.push(t);
    }
    let merged = dir.path().join("merged.npy");
    bin()
        .arg("merge")
        .args(&tiles)
        .arg("--data")
        .arg(&merged)
        .assert()
        .success();
    assert_eq!(
        std::fs::read(&full).unwrap(),
        std::fs::read(&merged).unwrap()
    );
    assert_eq!(
        std::fs::read(full.with_extension("json")).unwrap(),
        std::fs::read(merged.with_extension("json")).unwrap()
    );
}

#[test]
fn sobol_names_each_uncertain_input() {
    let out = bin()
        .args([
            "mc",
            "--config",
            &example("dth_granite.toml"),
            "-n",
            "4000",
            "--sobol",
            "--bootstrap",
            "50",
            "--json",
        ])
        .assert()
        .success();
    let j = json_of(&out.get_output().stdout);
    let inputs = j["inputs"].as_array().unwrap();
    assert_eq!(inputs.len(), 4);
    // eta does not depend on the impact velocity or the specific energy (docs/model.md §1: the linear
    // model is scale-invariant in amplitude; SE only enters the ROP): total index exactly 0.
    for i in inputs {
        let k = i["key"].as_str().unwrap();
        if k == "hammer.impact_velocity" || k == "rock.specific_energy" {
            assert_eq!(i["total"].as_f64().unwrap(), 0.0, "{k}");
        }
    }
}

#[test]
fn bad_configurations_fail_with_one_line_naming_key_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let good = std::fs::read_to_string(example("dth_granite.toml")).unwrap();
    let cases = [
        (
            good.replace("mass = 12.0", "mass = -12.0"),
            "hammer.mass = -12.0: must be greater than 0",
        ),
        (
            good.replace("frequency = 25.0", "frequency = 25.0\nfreq = 3"),
            "hammer.freq: unknown key",
        ),
        (
            good.replace("exponent = 0.7", "exponent = \"0.7\""),
            "interface.exponent = \"0.7\": expected a number",
        ),
        (
            good.replace("mass = 12.0", "mass = 12.0\nlength = 0.3\narea = 6e-3"),
            "hammer.mass = 12.0: give either mass (a rigid hammer) or length and area",
        ),
        (
            good.replace("area = 4.5e-3", "area = 4.5e-3\nlength = 1.0")
                + "\n[pulse]\nspec = \"rect:2\"\n",
            "bit.length = 1: multiple reflections need the hammer that makes the pulse",
        ),
        (
            good.replace("mass = 12.0", "length = 0.3"),
            "hammer.area (missing): required with an elastic hammer",
        ),
    ];
    for (i, (text, want)) in cases.iter().enumerate() {
        let path = dir.path().join(format!("bad{i}.toml"));
        std::fs::write(&path, text).unwrap();
        let png = dir.path().join(format!("bad{i}.png"));
        let out = bin()
            .args(["wob", "--config"])
            .arg(&path)
            .arg("-o")
            .arg(&png)
            .assert()
            .code(2);
        let err = String::from_utf8(out.get_output().stderr.clone()).unwrap();
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(err.contains(want), "{err}");
        assert!(err.contains(&format!("bad{i}.toml:")), "{err}");
        assert!(!png.exists());
    }
    bin()
        .args(["mc", "--config", "no-such-file.toml"])
        .assert()
        .code(2)
        .stderr(predicates::str::contains("--config"));
    bin()
        .args(["mc", "--config", &example("dth_granite.toml"), "-n", "0"])
        .assert()
        .code(2);
    bin()
        .args([
            "mc",
            "--config",
            &example("dth_granite.toml"),
            "--shard",
            "4/3",
        ])
        .assert()
        .code(2);
}

/// The texts of an SVG figure (each text group's aria-label).
fn svg_labels(path: &std::path::Path) -> Vec<String> {
    let text = std::fs::read_to_string(path).unwrap();
    let doc = roxmltree::Document::parse(&text).expect("well-formed SVG");
    doc.descendants()
        .filter_map(|n| n.attribute("aria-label").map(str::to_string))
        .collect()
}

#[test]
fn drilling_figures_are_labelled_in_png_and_svg() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = example("dth_granite.toml");
    let svg = dir.path().join("rop.svg");
    bin()
        .args(["wob", "--config", &cfg, "--mc", "200", "-o"])
        .arg(&svg)
        .assert()
        .success();
    let labels = svg_labels(&svg);
    for want in [
        "Rate of penetration against weight on bit (dth_granite)",
        "weight on bit WOB (kN)",
        "rate of penetration ROP (m/h)",
        "P10 to P90 of ROP",
        "P50 of ROP",
        "Sweet-spot WOB over 200 samples",
        "samples per bin",
    ] {
        assert!(labels.iter().any(|l| l == want), "{want} in {labels:?}");
    }
    assert!(labels.iter().any(|l| l.starts_with("sweet spot ")));

    let png = dir.path().join("hist.png");
    bin()
        .args(["mc", "--config", &cfg, "-n", "2e4", "-o"])
        .arg(&png)
        .assert()
        .success();
    let img = image::open(&png).expect("a PNG");
    assert!(img.width() > 700 && img.height() > 600);
    let hsvg = dir.path().join("hist.svg");
    bin()
        .args(["mc", "--config", &cfg, "-n", "2e4", "-o"])
        .arg(&hsvg)
        .assert()
        .success();
    let labels = svg_labels(&hsvg);
    for want in ["transmission efficiency η", "rate of penetration ROP (m/h)"] {
        assert!(labels.iter().any(|l| l == want), "{want} in {labels:?}");
    }
    for stat in ["mean ", "P10 ", "P50 ", "P90 "] {
        assert_eq!(
            labels.iter().filter(|l| l.starts_with(stat)).count(),
            2,
            "{stat} on both histograms: {labels:?}"
        );
    }

    let ssvg = dir.path().join("sobol.svg");
    bin()
        .args([
            "mc",
            "--config",
            &cfg,
            "-n",
            "2000",
            "--sobol",
            "--bootstrap",
            "20",
            "-o",
        ])
        .arg(&ssvg)
        .assert()
        .success();
    let labels = svg_labels(&ssvg);
    for want in [
        "hammer.impact_velocity",
        "rock.modulus",
        "rock.density",
        "rock.specific_energy",
        "95 % bootstrap interval",
        "uncertain input",
    ] {
        assert!(labels.iter().any(|l| l == want), "{want} in {labels:?}");
    }
}

/// The window's definition: every row inside `window_1pct` (5pct) has ROP at least 0.99
/// (0.95) of the sweet spot's, every row outside less; the 1% window lies inside the 5% one.
#[test]
fn wob_windows_hold_the_rows_within_1_and_5_percent_of_the_maximum() {
    let out = bin()
        .args(["wob", "--config", &example("dth_granite.toml"), "--json"])
        .assert()
        .success();
    let j = json_of(&out.get_output().stdout);
    let s = &j["sweet_spot"];
    let top = s["rop"].as_f64().unwrap();
    let w = |k: &str| -> [f64; 2] {
        let a = s[k].as_array().unwrap();
        [a[0].as_f64().unwrap(), a[1].as_f64().unwrap()]
    };
    let (w1, w5) = (w("window_1pct"), w("window_5pct"));
    assert!(w5[0] <= w1[0] && w1[0] < s["wob"].as_f64().unwrap());
    assert!(s["wob"].as_f64().unwrap() < w1[1] && w1[1] <= w5[1]);
    // dth_granite: ROP falls by less than 5% up to the top of the range, 40 kN.
    assert_eq!(
        s["window_5pct_at_range_end"],
        serde_json::json!([false, true])
    );
    assert_eq!(
        s["window_1pct_at_range_end"],
        serde_json::json!([false, false])
    );
    assert_eq!(w5[1], 40e3);
    for (win, frac) in [(w1, 0.01), (w5, 0.05)] {
        for r in j["rows"].as_array().unwrap() {
            let (x, rop) = (r["wob"].as_f64().unwrap(), r["rop"].as_f64().unwrap());
            let inside = x >= win[0] && x <= win[1];
            assert_eq!(
                inside,
                rop >= (1.0 - frac) * top,
                "{frac}: wob {x}, rop {rop}"
            );
        }
    }
}

/// A WOB range that ends below every sample's optimum (dth_granite's sweet spots lie near
/// 13-25 kN): every sample is censored at the high end, every percentile is a lower bound,
/// no interior mean.
#[test]
fn wob_mc_below_the_optimum_censors_every_sample_high() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("cut.toml");
    let text = std::fs::read_to_string(example("dth_granite.toml"))
        .unwrap()
        .replace("range = \"2e3:40e3:60\"", "range = \"1e3:6e3:20\"");
    std::fs::write(&cfg, text).unwrap();
    let png = dir.path().join("cut.png");
    let out = bin()
        .args(["wob", "--mc", "300", "--json", "--config"])
        .arg(&cfg)
        .arg("-o")
        .arg(&png)
        .assert()
        .success();
    let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
    assert!(
        err.contains("0 of 300 samples lies at the low end")
            && err.contains("of 300 at the high end"),
        "{err}"
    );
    let j = json_of(&out.get_output().stdout);
    let s = &j["mc"]["sweet_spot_wob"];
    assert_eq!(s["censored_high"], 300);
    assert_eq!(s["censored_low"], 0);
    assert_eq!(s["interior"], 0);
    assert!(s["interior_mean"].is_null());
    for p in ["p10", "p50", "p90"] {
        assert_eq!(s[p].as_f64().unwrap(), 6e3, "{p}");
        assert_eq!(s[format!("{p}_bound")], "lower_bound");
    }
    // The same range shifted above the optimum: all censored low, upper bounds.
    let text = std::fs::read_to_string(&cfg)
        .unwrap()
        .replace("range = \"1e3:6e3:20\"", "range = \"60e3:200e3:20\"");
    std::fs::write(&cfg, text).unwrap();
    let out = bin()
        .args(["wob", "--mc", "300", "--json", "--config"])
        .arg(&cfg)
        .assert()
        .success();
    let j = json_of(&out.get_output().stdout);
    let s = &j["mc"]["sweet_spot_wob"];
    assert_eq!(s["censored_low"], 300);
    for p in ["p10", "p50", "p90"] {
        assert_eq!(s[format!("{p}_bound")], "upper_bound");
    }
    assert!(image::open(&png).is_ok());
}

/// dth_granite with the uncertain inputs replaced as given.
fn granite_with(dir: &std::path::Path, edits: &[(&str, &str)]) -> std::path::PathBuf {
    let mut text = std::fs::read_to_string(example("dth_granite.toml")).unwrap();
    for (a, b) in edits {
        assert!(text.contains(a), "{a}");
        text = text.replace(a, b);
    }
    let p = dir.join("edited.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn output<'a>(j: &'a Value, q: &str) -> &'a Value {
    j["outputs"]
        .as_array()
        .unwrap()
        .iter()
        .find(|o| o["quantity"] == q)
        .unwrap_or_else(|| panic!("no output {q}: {j}"))
}

fn index(o: &Value, key: &str) -> (f64, [f64; 2], f64, [f64; 2]) {
    let i = o["inputs"]
        .as_array()
        .unwrap()
        .iter()
        .find(|i| i["key"] == key)
        .unwrap();
    let ci = |k: &str| [i[k][0].as_f64().unwrap(), i[k][1].as_f64().unwrap()];
    (
        i["first"].as_f64().unwrap(),
        ci("first_ci"),
        i["total"].as_f64().unwrap(),
        ci("total_ci"),
    )
}

/// Within 4 bootstrap standard errors (the 95% interval spans about 2 x 1.96) plus `slack`.
fn near(est: f64, ci: [f64; 2], want: f64, slack: f64) -> bool {
    (est - want).abs() <= 4.0 * (ci[1] - ci[0]) / 3.92 + slack
}

/// Only the hammer's velocity v ~ U(8, 10) and the specific energy SE ~ U(2e8, 3e8) vary, so
/// eta is fixed: the energy per blow is proportional to v^2 (its index of v is 1, of SE
/// exactly 0), ROP to v^2/SE, a product of independent factors g = v^2 and h = 1/SE with
/// V = E[g^2] E[h^2] - E[g]^2 E[h]^2, S_v = Var(g) E[h]^2/V, S_SE = E[g]^2 Var(h)/V,
/// ST_v = 1 - S_SE, ST_SE = 1 - S_v; neither moves the sweet spot (kappa and lambda do not
/// depend on them), so the sweet-spot WOB's indices are undefined.
#[test]
fn sobol_indices_of_energy_and_rop_match_a_product_of_independent_factors() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = granite_with(
        dir.path(),
        &[
            (
                "impact_velocity = { dist = \"normal\", mean = 9.0, std = 0.3 }",
                "impact_velocity = { dist = \"uniform\", lo = 8.0, hi = 10.0 }",
            ),
            (
                "modulus = { dist = \"normal\", mean = 60e9, std = 6e9 }",
                "modulus = 60e9",
            ),
            (
                "density = { dist = \"triangular\", lo = 2600.0, mode = 2650.0, hi = 2700.0 }",
                "density = 2650.0",
            ),
            (
                "specific_energy = { dist = \"lognormal\", median = 2.5e8, sigma = 0.25 }",
                "specific_energy = { dist = \"uniform\", lo = 2e8, hi = 3e8 }",
            ),
        ],
    );
    let out = bin()
        .args([
            "mc",
            "-n",
            "8000",
            "--sobol",
            "--bootstrap",
            "100",
            "--json",
            "--config",
        ])
        .arg(&cfg)
        .assert()
        .success();
    let j = json_of(&out.get_output().stdout);
    let (a, b, c, d) = (8.0f64, 10.0f64, 2e8f64, 3e8f64);
    let eg = (b.powi(3) - a.powi(3)) / (3.0 * (b - a));
    let eg2 = (b.powi(5) - a.powi(5)) / (5.0 * (b - a));
    let eh = (d / c).ln() / (d - c);
    let eh2 = 1.0 / (c * d);
    let v = eg2 * eh2 - eg * eg * eh * eh;
    let s_v = (eg2 - eg * eg) * eh * eh / v;
    let s_se = eg * eg * (eh2 - eh * eh) / v;
    let rop = output(&j, "rop");
    let (f, fci, t, tci) = index(rop, "hammer.impact_velocity");
    assert!(
        near(f, fci, s_v, 0.01) && near(t, tci, 1.0 - s_se, 0.01),
        "v: {f} {t} vs {s_v}"
    );
    let (f, fci, t, tci) = index(rop, "rock.specific_energy");
    assert!(
        near(f, fci, s_se, 0.01) && near(t, tci, 1.0 - s_v, 0.01),
        "SE: {f} {t} vs {s_se}"
    );
    let energy = output(&j, "energy");
    let (f, fci, t, tci) = index(energy, "hammer.impact_velocity");
    assert!(
        near(f, fci, 1.0, 1e-9) && near(t, tci, 1.0, 1e-9),
        "{f} {t}"
    );
    assert_eq!(index(energy, "rock.specific_energy").2, 0.0);
    assert!(output(&j, "eta")["undefined"].is_string());
    assert!(output(&j, "sweet_spot_wob")["undefined"].is_string());
    // The top level keeps the efficiency's indices.
    assert_eq!(j["quantity"], "eta");
}

/// With the rock's modulus the only uncertain input that changes kappa or lambda, the
/// sweet-spot WOB depends on it alone: first-order and total index 1, the others 0 (the
/// velocity and the specific energy scale ROP without moving its maximum).
#[test]
fn the_sweet_spot_wob_depends_on_the_one_input_that_moves_lambda() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = granite_with(
        dir.path(),
        &[(
            "density = { dist = \"triangular\", lo = 2600.0, mode = 2650.0, hi = 2700.0 }",
            "density = 2650.0",
        )],
    );
    for at in ["wob", "sweet-spot"] {
        let out = bin()
            .args([
                "mc",
                "-n",
                "3000",
                "--sobol",
                "--bootstrap",
                "100",
                "--json",
                "--at",
                at,
                "--config",
            ])
            .arg(&cfg)
            .assert()
            .success();
        let j = json_of(&out.get_output().stdout);
        let w = output(&j, "sweet_spot_wob");
        assert_eq!(w["censored_low"], 0);
        assert_eq!(w["censored_high"], 0);
        let (f, fci, t, tci) = index(w, "rock.modulus");
        assert!(
            near(f, fci, 1.0, 1e-3) && near(t, tci, 1.0, 1e-3),
            "{f} {fci:?} {t} {tci:?}"
        );
        for k in ["hammer.impact_velocity", "rock.specific_energy"] {
            let (f, fci, t, _) = index(w, k);
            assert!(t.abs() < 1e-9, "{k}: total {t}");
            assert!(near(f, fci, 0.0, 1e-3), "{k}: first {f} {fci:?}");
        }
        // At each sample's own sweet spot eta depends on the modulus alone too.
        if at == "sweet-spot" {
            assert_eq!(j["at"], "sweet-spot");
            assert!(j["wob"].is_null());
            let (_, _, t, _) = index(output(&j, "eta"), "hammer.impact_velocity");
            assert!(t.abs() < 1e-9);
        }
    }
}

/// `mc --at sweet-spot` draws the samples `wob --mc` draws (same seed, same stream), so the
/// sweet-spot WOBs are the same; each sample's ROP there is the largest over the range, at
/// least its ROP at any fixed WOB in it, so the mean ROP is too.
#[test]
fn mc_at_the_sweet_spot_agrees_with_wob_mc_and_beats_a_fixed_wob() {
    let cfg = example("dth_granite.toml");
    let run = |args: &[&str]| {
        let out = bin().args(args).assert().success();
        json_of(&out.get_output().stdout)
    };
    let spot = run(&[
        "mc",
        "--config",
        &cfg,
        "-n",
        "400",
        "--seed",
        "9",
        "--at",
        "sweet-spot",
        "--json",
    ]);
    let wob = run(&[
        "wob", "--config", &cfg, "--mc", "400", "--seed", "9", "--json",
    ]);
    assert_eq!(spot["sweet_spot_wob"], wob["mc"]["sweet_spot_wob"]);
    for w in ["2000", "8000", "40000"] {
        let fixed = run(&[
            "mc", "--config", &cfg, "-n", "400", "--seed", "9", "--wob", w, "--json",
        ]);
        assert!(spot["rop"]["mean"].as_f64().unwrap() >= fixed["rop"]["mean"].as_f64().unwrap());
    }
}

#[test]
fn at_sweet_spot_refuses_what_it_cannot_do() {
    let cfg = example("dth_granite.toml");
    let dir = tempfile::tempdir().unwrap();
    let no_range = granite_with(dir.path(), &[("[wob]\nrange = \"2e3:40e3:60\"", "")]);
    let no_range = no_range.to_str().unwrap();
    for (args, want) in [
        (
            vec!["--config", &cfg, "--at", "sweet-spot", "--wob", "9000"],
            "--wob",
        ),
        (
            vec![
                "--config",
                &cfg,
                "--at",
                "sweet-spot",
                "--shard",
                "1/2",
                "-o",
                "x.json",
            ],
            "--shard",
        ),
        (
            vec!["--config", &cfg, "--at", "sweet-spot", "-o", "x.json"],
            "--output",
        ),
    ] {
        let out = bin()
            .arg("mc")
            .args(&args)
            .args(["-n", "100"])
            .assert()
            .code(2);
        let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(err.contains(want), "{args:?}: {err}");
    }
    for extra in [&[][..], &["--sobol"][..]] {
        let out = bin()
            .args([
                "mc",
                "--config",
                no_range,
                "-n",
                "100",
                "--at",
                "sweet-spot",
            ])
            .args(extra)
            .assert()
            .code(2);
        let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
        assert!(err.contains("--at") && err.contains("[wob]"), "{err}");
    }
}

#[test]
fn sobol_and_sweet_spot_runs_take_the_gpu_and_say_so() {
    // --backend gpu: the Saltelli design and the per-sample sweet spots run on the kernel
    // mc_sobol, and stderr names the engine (no note that it runs on the CPU). The means of
    // the fixed-WOB outputs agree with the CPU's within the per-vector f32 bound (a mean of
    // values each within 4e-5 relative of the CPU's, tests/gpu_sobol.rs, is within 4e-5 of
    // its mean).
    let cfg = example("dth_granite.toml");
    for extra in [
        &["--sobol", "--bootstrap", "10"][..],
        &["--sobol", "--bootstrap", "10", "--at", "sweet-spot"][..],
        &["--at", "sweet-spot"][..],
    ] {
        let run = |backend: &str| {
            bin()
                .args([
                    "mc",
                    "--config",
                    &cfg,
                    "-n",
                    "200",
                    "--json",
                    "--backend",
                    backend,
                ])
                .args(extra)
                .assert()
                .success()
                .get_output()
                .clone()
        };
        let (gpu, cpu) = (run("gpu"), run("cpu"));
        let note = String::from_utf8_lossy(&gpu.stderr).to_string();
        assert!(note.contains("on gpu: "), "{extra:?}: {note}");
        assert!(!note.contains("runs on the CPU"), "{extra:?}: {note}");
        let cnote = String::from_utf8_lossy(&cpu.stderr).to_string();
        assert!(cnote.contains("on the CPU"), "{extra:?}: {cnote}");
        let (g, c) = (json_of(&gpu.stdout), json_of(&cpu.stdout));
        let means: Vec<(f64, f64)> = if extra[0] == "--sobol" {
            let (go, co) = (
                g["outputs"].as_array().unwrap(),
                c["outputs"].as_array().unwrap(),
            );
            assert_eq!(go.len(), co.len());
            go.iter()
                .zip(co)
                .filter(|(o, _)| o["quantity"] != "sweet_spot_wob")
                .map(|(a, b)| (a["mean"].as_f64().unwrap(), b["mean"].as_f64().unwrap()))
                .collect()
        } else {
            ["eta", "energy"]
                .iter()
                .map(|q| {
                    (
                        g[q]["mean"].as_f64().unwrap(),
                        c[q]["mean"].as_f64().unwrap(),
                    )
                })
                .collect()
        };
        assert!(!means.is_empty());
        for (a, b) in means {
            assert!((a - b).abs() <= 4e-5 * b.abs(), "{extra:?}: {a} vs {b}");
        }
    }
}

#[test]
fn wob_mc_takes_the_gpu_and_says_so() {
    // --backend gpu: the bands and sweet spots of `wob --mc` on the kernel mc_sobol. Each band
    // is an order statistic of ROPs each within 4e-5 of f E (tests/gpu_sobol.rs), and f E is
    // at most ROP + f E_th; with E_th = 0 here a percentile moves by at most 4e-5 of itself.
    let cfg = example("dth_granite.toml");
    let run = |backend: &str| {
        bin()
            .args([
                "wob",
                "--config",
                &cfg,
                "--mc",
                "200",
                "--json",
                "--backend",
                backend,
            ])
            .assert()
            .success()
            .get_output()
            .clone()
    };
    let (gpu, cpu) = (run("gpu"), run("cpu"));
    let note = String::from_utf8_lossy(&gpu.stderr).to_string();
    assert!(
        note.contains("wob --mc: 200 samples") && note.contains("on gpu: "),
        "{note}"
    );
    let (g, c) = (json_of(&gpu.stdout), json_of(&cpu.stdout));
    let (gb, cb) = (
        g["mc"]["bands"].as_array().unwrap(),
        c["mc"]["bands"].as_array().unwrap(),
    );
    assert_eq!(gb.len(), cb.len());
    assert!(!gb.is_empty());
    for (a, b) in gb.iter().zip(cb) {
        assert_eq!(a["wob"], b["wob"]);
        for p in ["p10", "p50", "p90"] {
            let (x, y) = (a[p].as_f64().unwrap(), b[p].as_f64().unwrap());
            assert!(
                (x - y).abs() <= 4e-5 * y.abs(),
                "{p} at {}: {x} vs {y}",
                a["wob"]
            );
        }
    }
}

#[test]
fn work_without_a_gpu_kernel_says_it_runs_on_the_cpu() {
    // A finite gamma needs the time-stepped solver, which mc_sobol does not have: --backend
    // gpu is told so, and the numbers are those of the CPU run.
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(example("dth_granite.toml"))
        .unwrap()
        .replace("exponent = 0.7", "exponent = 0.7\ngamma = 3.0");
    let cfg = dir.path().join("gamma.toml");
    std::fs::write(&cfg, text).unwrap();
    let cfg = cfg.to_str().unwrap();
    for extra in [
        &["--sobol", "--bootstrap", "10"][..],
        &["--at", "sweet-spot"][..],
    ] {
        let run = |backend: &str| {
            bin()
                .args([
                    "mc",
                    "--config",
                    cfg,
                    "-n",
                    "8",
                    "--json",
                    "--backend",
                    backend,
                ])
                .args(extra)
                .assert()
                .success()
                .get_output()
                .clone()
        };
        let (gpu, cpu) = (run("gpu"), run("cpu"));
        let note = String::from_utf8_lossy(&gpu.stderr).to_string();
        assert!(
            note.contains("interface.gamma") && note.contains("runs on the CPU engine"),
            "{extra:?}: {note}"
        );
        assert_eq!(json_of(&gpu.stdout), json_of(&cpu.stdout), "{extra:?}");
    }
}
