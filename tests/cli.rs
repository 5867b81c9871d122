//! The command line end to end: outputs, JSON keys, and every kind of bad input
//! (one line on stderr naming the flag and the value, exit code 2, no file left behind).

use assert_cmd::Command;
use std::path::Path;

fn sweetspot() -> Command {
    Command::cargo_bin("sweetspot").unwrap()
}

fn json_of(out: &[u8]) -> serde_json::Value {
    serde_json::from_slice(out).expect("stdout is one JSON object")
}

fn files_in(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect()
}

#[test]
fn point_json_has_every_key_and_the_known_value() {
    let out = sweetspot()
        .args(["point", "--kappa", "1", "--lambda", "0", "--json"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let v = json_of(&out.stdout);
    for key in [
        "eta", "eta_frag", "eta_rad", "eta_refl", "ft_max", "tau_p", "kappa", "lambda",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    let eta = v["eta"].as_f64().unwrap();
    assert!((eta - 4.0 * (-2.0f64).exp()).abs() < 1e-12);
}

#[test]
fn point_from_si_inputs_matches_the_groups_by_hand() {
    // m_h = 10 kg, V0 = 8 m/s, steel bit E = 210 GPa, rho = 7850, A = 3e-3 m^2,
    // granite E_r = 60 GPa, rho_r = 2700, A_r = 6e-3 m^2, K = 2e9 N/m.
    let (m, v0, e, rho, a, er, rr, ar, k) = (
        10.0f64, 8.0f64, 210e9f64, 7850.0f64, 3e-3, 60e9f64, 2700.0f64, 6e-3, 2e9,
    );
    let c = (e / rho).sqrt();
    let kappa = k * m * c * c / (e * a).powi(2);
    let lambda = (e * a / c) / (ar * (er * rr).sqrt());
    let out = sweetspot()
        .args([
            "point",
            "--json",
            "--hammer-mass",
            "10",
            "--impact-velocity",
            "8",
            "--bit-modulus",
            "210e9",
            "--bit-density",
            "7850",
            "--bit-area",
            "3e-3",
            "--rock-modulus",
            "60e9",
            "--rock-density",
            "2700",
            "--rock-area",
            "6e-3",
            "--stiffness",
            "2e9",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j = json_of(&out.stdout);
    let rel = |key: &str, want: f64| {
        let got = j[key].as_f64().unwrap();
        assert!(
            (got - want).abs() <= 1e-12 * want.abs(),
            "{key}: {got} vs {want}"
        );
    };
    rel("kappa", kappa);
    rel("lambda", lambda);
    rel("time_scale_s", m * c / (e * a));
    rel("force_scale_n", e * a * v0 / c);
    rel("impact_energy_j", 0.5 * m * v0 * v0);
    let eta = j["eta"].as_f64().unwrap();
    rel("transmitted_energy_j", eta * 0.5 * m * v0 * v0);
    let peak = j["ft_max"].as_f64().unwrap() * e * a * v0 / c;
    rel("peak_force_n", peak);
    rel("penetration_m", peak / k);
}

#[test]
fn map_writes_png_npy_json_and_reports() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("m.png");
    let npy = dir.path().join("m.npy");
    let out = sweetspot()
        .args([
            "map",
            "--bare",
            "--backend",
            "cpu",
            "--kappa",
            "1e-2:1e2:64:log",
            "--lambda",
            "0:1:32",
            "--json",
            "-o",
        ])
        .arg(&png)
        .arg("--data")
        .arg(&npy)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j = json_of(&out.stdout);
    assert_eq!(j["shape"], serde_json::json!([32, 64]));
    assert!(j["max"].as_f64().unwrap() > j["min"].as_f64().unwrap());
    let img = image::open(&png).unwrap();
    assert_eq!((img.width(), img.height()), (64, 32));
    // The npy header says float32 of shape (32, 64); the data is 32*64 values.
    let bytes = std::fs::read(&npy).unwrap();
    assert_eq!(&bytes[..6], b"\x93NUMPY");
    let header = String::from_utf8_lossy(&bytes[10..128]);
    assert!(
        header.contains("'descr': '<f4'") && header.contains("(32, 64"),
        "{header}"
    );
    let hlen = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    assert_eq!(bytes.len() - 10 - hlen, 32 * 64 * 4);
    // First value: kappa = 1e-2, lambda = 0 -> eta = 4 e^{-2 tau_p}/kappa with a = kappa.
    let v0 = f32::from_le_bytes(bytes[10 + hlen..14 + hlen].try_into().unwrap()) as f64;
    let tp = (1e-2f64).ln() / (1e-2 - 1.0);
    assert!((v0 - 4.0 * (-2.0 * tp).exp() / 1e-2).abs() < 1e-6);
    let meta: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("m.json")).unwrap()).unwrap();
    assert_eq!(meta["kappa"]["n"], 64);
    assert_eq!(meta["lambda"]["hi"], 1.0);
}

#[test]
fn map_csv_is_long_format() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("m.csv");
    sweetspot()
        .args([
            "map",
            "--backend",
            "cpu",
            "--kappa",
            "0.5:2:3",
            "--lambda",
            "0:0.5:2",
            "--quantity",
            "tau_p",
            "--data",
        ])
        .arg(&csv)
        .assert()
        .success();
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "kappa,lambda,tau_p");
    assert_eq!(lines.len(), 1 + 6);
    // Row 4 (1-based data row 4): kappa = 0.5, lambda = 0.5: a = 0.75, tau_p = ln(0.75)/(-0.25).
    let f: Vec<f64> = lines[4].split(',').map(|x| x.parse().unwrap()).collect();
    assert_eq!((f[0], f[1]), (0.5, 0.5));
    assert!((f[2] - (0.75f64).ln() / -0.25).abs() < 1e-6);
}

#[test]
fn map_pixels_carry_the_colour_of_their_value() {
    // lambda up, kappa right: pixel (x, y) is kappa[x], lambda[n-1-y], coloured through the
    // viridis table at min(floor(256 t), 255) with t scaled between the map's min and max.
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("m.png");
    sweetspot()
        .args([
            "map",
            "--bare",
            "--backend",
            "cpu",
            "--kappa",
            "0.1:10:5:log",
            "--lambda",
            "0:1:3",
            "-o",
        ])
        .arg(&png)
        .assert()
        .success();
    let img = image::open(&png).unwrap().to_rgba8();
    let kap = [0.1, 10f64.powf(-0.5), 1.0, 10f64.powf(0.5), 10.0];
    let lam = [0.0, 0.5, 1.0];
    let vals: Vec<Vec<f32>> = lam
        .iter()
        .map(|&l| {
            kap.iter()
                .map(|&k| sweetspot::model::closed_form(k, l).eta as f32)
                .collect()
        })
        .collect();
    let flat: Vec<f32> = vals.concat();
    let (lo, hi) = flat
        .iter()
        .fold((f32::MAX, f32::MIN), |(a, b), &v| (a.min(v), b.max(v)));
    let g = colorous::VIRIDIS;
    for (i, row) in vals.iter().enumerate() {
        for (x, &v) in row.iter().enumerate() {
            let t = ((v - lo) / (hi - lo)).clamp(0.0, 1.0);
            let idx = ((t * 256.0) as usize).min(255);
            let c = g.eval_continuous((idx as f64 + 0.5) / 256.0);
            let p = img.get_pixel(x as u32, (2 - i) as u32);
            assert_eq!(
                [p[0], p[1], p[2]],
                [c.r, c.g, c.b],
                "x={x} lambda={}",
                lam[i]
            );
        }
    }
}

#[test]
fn ridge_json_shape() {
    let out = sweetspot()
        .args(["ridge", "--backend", "cpu", "--lambda", "0:0.6:4", "--json"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let j = json_of(&out.stdout);
    let rows = j["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 4);
    for r in rows {
        for key in ["lambda", "kappa_opt", "eta_max", "interior"] {
            assert!(r.get(key).is_some());
        }
    }
    assert_eq!(rows[0]["interior"], true);
    assert_eq!(rows[3]["interior"], false);
    assert!((j["lambda_critical"].as_f64().unwrap() - 0.5).abs() < 1e-4);
}

#[test]
fn bench_json_rows() {
    let out = sweetspot()
        .args(["bench", "--side", "64", "--repeat", "1", "--json"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let j = json_of(&out.stdout);
    let r = &j["results"][0];
    assert_eq!(r["kernel"], "closed_form");
    assert_eq!(r["n"], 64 * 64);
    assert!(r["cases_per_s"].as_f64().unwrap() > 0.0);
}

/// Runs `args` in an empty folder; asserts exit 2, one line on stderr containing every
/// needle, and that no file was left behind.
fn bad(args: &[&str], needles: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let out = sweetspot()
        .current_dir(dir.path())
        .args(args)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    let lines: Vec<&str> = err.lines().filter(|l| !l.starts_with("warning:")).collect();
    assert_eq!(lines.len(), 1, "{args:?}: {err}");
    for n in needles {
        assert!(lines[0].contains(n), "{args:?}: {err} lacks {n}");
    }
    assert!(out.stdout.is_empty(), "{args:?}");
    assert!(
        files_in(dir.path()).is_empty(),
        "{args:?} left {:?}",
        files_in(dir.path())
    );
}

#[test]
fn bad_values_name_the_flag_and_value() {
    bad(
        &["point", "--kappa", "-1", "--lambda", "0"],
        &["--kappa", "-1"],
    );
    bad(
        &["point", "--kappa", "0", "--lambda", "0"],
        &["--kappa", "0"],
    );
    bad(
        &["point", "--kappa", "nan", "--lambda", "0"],
        &["--kappa", "nan"],
    );
    bad(
        &["point", "--kappa", "inf", "--lambda", "0"],
        &["--kappa", "inf"],
    );
    bad(
        &["point", "--kappa", "1", "--lambda", "-0.5"],
        &["--lambda", "-0.5"],
    );
    bad(
        &["point", "--kappa", "abc", "--lambda", "0"],
        &["--kappa", "abc"],
    );
    bad(&["point", "--kappa", "1"], &["--lambda"]);
    bad(&["point", "--hammer-mass", "10"], &["--impact-velocity"]);
    bad(&["point", "--hammer-mass", "-3"], &["--hammer-mass", "-3"]);
}

#[test]
fn bad_ranges_name_the_flag_and_value() {
    bad(
        &["map", "--lambda", "1:0:3", "-o", "m.png"],
        &["--lambda", "1:0:3", "reversed"],
    );
    bad(
        &["map", "--kappa", "1:2:0", "-o", "m.png"],
        &["--kappa", "1:2:0"],
    );
    bad(
        &["map", "--kappa", "1:1:5", "-o", "m.png"],
        &["--kappa", "1:1:5", "empty"],
    );
    bad(
        &["map", "--kappa", "0:1:5:log", "-o", "m.png"],
        &["--kappa", "0:1:5:log"],
    );
    bad(
        &["map", "--kappa", "1:nan:5", "-o", "m.png"],
        &["--kappa", "1:nan:5"],
    );
    bad(
        &["map", "--lambda", "0:1", "-o", "m.png"],
        &["--lambda", "0:1"],
    );
    bad(&["ridge", "--lambda", "-1:1:3"], &["--lambda", "-1:1:3"]);
    bad(&["ridge", "--kappa-max", "2"], &["--kappa-max", "2"]);
}

#[test]
fn impossible_grid_is_refused_with_both_numbers() {
    bad(
        &[
            "map",
            "--kappa",
            "1:2:1000000",
            "--lambda",
            "0:1:1000000",
            "-o",
            "m.png",
        ],
        &["--kappa", "--lambda", "GiB", "available"],
    );
}

#[test]
fn bad_quantity_and_outputs() {
    bad(
        &["map", "--quantity", "speed", "-o", "m.png"],
        &["--quantity", "speed"],
    );
    bad(
        &["map", "-o", "no/such/folder/m.png"],
        &["--output", "no/such/folder/m.png", "does not exist"],
    );
    bad(&["map", "-o", "m.jpg"], &["--output", "m.jpg", ".png"]);
    bad(&["map", "--data", "m.bin"], &["--data", "m.bin"]);
    bad(
        &["map", "--data", "no/such/m.npy"],
        &["--data", "no/such/m.npy"],
    );
}

#[test]
fn output_folder_that_is_a_file_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("f"), b"x").unwrap();
    let out = sweetspot()
        .current_dir(dir.path())
        .args(["map", "-o", "f/m.png"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(files_in(dir.path()), vec!["f".to_string()]);
}
