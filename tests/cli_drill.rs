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
            good.replace("mass = 12.0", "length = 0.3\narea = 6e-3")
                .replace("area = 4.5e-3", "area = 4.5e-3\nlength = 1.0"),
            "bit.length = 1: multiple reflections with an elastic hammer",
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
