//! `sweetspot synth` and `sweetspot identify` from the command line.

use assert_cmd::Command;
use std::path::Path;

fn bin() -> Command {
    Command::cargo_bin("sweetspot").unwrap()
}

/// Small brute force for speed (the default 1024 x 1024 is exercised once below).
const SMALL: [&str; 6] = [
    "--kappa",
    "1e-2:1e2:256:log",
    "--lambda",
    "0:1.5:256",
    "--coarse",
    "64",
];

fn synth(dir: &Path, name: &str, extra: &[&str]) -> std::path::PathBuf {
    let p = dir.join(name);
    bin()
        .args([
            "synth", "--kappa", "2", "--lambda", "0.3", "--pulse", "rect:15",
        ])
        .args([
            "--duration",
            "20",
            "--pre",
            "1",
            "--noise",
            "0.01",
            "--seed",
            "9",
            "-o",
        ])
        .arg(&p)
        .args(extra)
        .assert()
        .success();
    p
}

fn json(out: &[u8]) -> serde_json::Value {
    let text = std::str::from_utf8(out).unwrap();
    assert_eq!(text.trim().lines().count(), 1, "one JSON object: {text}");
    serde_json::from_str(text).unwrap()
}

#[test]
fn synth_then_identify_recovers_the_interface_with_plots() {
    let dir = tempfile::tempdir().unwrap();
    let w = synth(dir.path(), "w.csv", &[]);
    let (plot, land, waves) = (
        dir.path().join("p.png"),
        dir.path().join("l.png"),
        dir.path().join("f.csv"),
    );
    let out = bin()
        .arg("identify")
        .arg(&w)
        .arg("--json")
        .arg("--plot")
        .arg(&plot)
        .arg("--landscape")
        .arg(&land)
        .arg("--waves")
        .arg(&waves)
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let v = json(&out);
    let (k, l) = (v["kappa"].as_f64().unwrap(), v["lambda"].as_f64().unwrap());
    assert!(
        (k / 2.0 - 1.0).abs() < 0.03 && (l / 0.3 - 1.0).abs() < 0.03,
        "{v}"
    );
    for key in ["kappa_ci", "lambda_ci"] {
        let ci = v[key].as_array().unwrap();
        let (a, b) = (ci[0].as_f64().unwrap(), ci[1].as_f64().unwrap());
        let x = v[&key[..key.len() - 3]].as_f64().unwrap();
        assert!(a < x && x < b, "{key}: {v}");
    }
    assert_eq!(v["gamma"], "inf");
    assert!(v["residual"].as_f64().unwrap() > 0.0);
    assert!(v["lambda_eq16"].as_f64().unwrap() > 0.0);
    // The default brute force: at least 1e6 candidates.
    assert!(v["brute_force"]["cases"].as_u64().unwrap() >= 1_000_000);
    // Both figures decode and are larger than their plot areas (axes, labels, legend and,
    // for the landscape, the colorbar around them: 1024 x 800 plot area for 1024^2 cases;
    // two stacked 760 px wide plots for the waves).
    let img = image::open(&land).unwrap();
    assert!(
        img.width() > 1024 && img.height() > 800,
        "{:?}",
        (img.width(), img.height())
    );
    let img = image::open(&plot).unwrap();
    assert!(
        img.width() > 760 && img.height() > 360 + 180,
        "{:?}",
        (img.width(), img.height())
    );
    let text = std::fs::read_to_string(&waves).unwrap();
    assert!(text.starts_with("t,f_i,f_r,f_r_model,residual,lambda_eq16\n"));
    assert_eq!(text.lines().count(), 2001);
}

#[test]
fn si_units_give_the_same_fit_and_the_stiffness_in_n_per_m() {
    // The same record in seconds and newtons with T* = m_h c/(E A) and F* = E A V0/c for a
    // 10 kg hammer at 8 m/s on a steel bit (E = 210 GPa, rho = 7850, A = 3e-3 m^2).
    let dir = tempfile::tempdir().unwrap();
    let w = synth(dir.path(), "w.csv", &[]);
    let (m, v0, e, rho, a) = (10.0f64, 8.0f64, 210e9f64, 7850.0f64, 3e-3f64);
    let c = (e / rho).sqrt();
    let (ts, fs) = (m * c / (e * a), e * a * v0 / c);
    let text = std::fs::read_to_string(&w).unwrap();
    let mut si = String::from("t,f_i,f_r\n");
    for line in text.lines().skip(1) {
        let x: Vec<f64> = line.split(',').map(|s| s.parse().unwrap()).collect();
        si += &format!("{:e},{:e},{:e}\n", x[0] * ts, x[1] * fs, x[2] * fs);
    }
    let wsi = dir.path().join("si.csv");
    std::fs::write(&wsi, si).unwrap();
    let run = |args: &[&str], file: &Path| {
        json(
            &bin()
                .arg("identify")
                .arg(file)
                .args(SMALL)
                .arg("--json")
                .args(args)
                .assert()
                .success()
                .get_output()
                .stdout,
        )
    };
    let base = run(&[], &w);
    let (ms, vs, es, rs, as_) = (
        m.to_string(),
        v0.to_string(),
        e.to_string(),
        rho.to_string(),
        a.to_string(),
    );
    let si = run(
        &[
            "--time-unit",
            "s",
            "--force-unit",
            "N",
            "--hammer-mass",
            &ms,
            "--impact-velocity",
            &vs,
            "--bit-modulus",
            &es,
            "--bit-density",
            &rs,
            "--bit-area",
            &as_,
        ],
        &wsi,
    );
    let scales = run(
        &[
            "--time-unit",
            "s",
            "--force-unit",
            "N",
            "--time-scale",
            &ts.to_string(),
            "--force-scale",
            &fs.to_string(),
        ],
        &wsi,
    );
    for out in [&si, &scales] {
        for key in ["kappa", "lambda"] {
            let (x, y) = (base[key].as_f64().unwrap(), out[key].as_f64().unwrap());
            assert!(
                (x - y).abs() < 1e-6 * x.abs().max(1e-3),
                "{key}: {x} vs {y}"
            );
        }
    }
    // K = kappa (E A)^2/(m_h c^2) (P 11).
    let k = si["kappa"].as_f64().unwrap() * (e * a).powi(2) / (m * c * c);
    let got = si["stiffness_n_per_m"].as_f64().unwrap();
    assert!((got / k - 1.0).abs() < 1e-12, "{got} vs {k}");
}

#[test]
fn alignment_finds_a_delay_and_baseline_removes_an_offset() {
    // Delay the reflected wave by d = 0.03 T* and add 0.01 to both waves: the fit reads the
    // measured reflected wave at tau + shift, so the shift found is +d; the pre-trigger mean
    // (the first 0.8 T*, all before the pulse) is the offset.
    let dir = tempfile::tempdir().unwrap();
    let w = synth(dir.path(), "w.csv", &[]);
    let text = std::fs::read_to_string(&w).unwrap();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|s| s.parse().unwrap()).collect())
        .collect();
    let d = 0.03;
    let t: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    let fr: Vec<f64> = rows.iter().map(|r| r[2]).collect();
    let mut out = String::from("t,f_i,f_r\n");
    for r in &rows {
        let delayed = sweetspot::analysis::record::interp(&t, &fr, r[0] - d);
        out += &format!("{:e},{:e},{:e}\n", r[0], r[1] + 0.01, delayed + 0.01);
    }
    let shifted = dir.path().join("shifted.csv");
    std::fs::write(&shifted, out).unwrap();
    let v = json(
        &bin()
            .arg("identify")
            .arg(&shifted)
            .args(SMALL)
            .args(["--json", "--align", "0.1", "--baseline", "0.8"])
            .assert()
            .success()
            .get_output()
            .stdout,
    );
    let s = v["shift"].as_f64().unwrap();
    assert!((s - d).abs() < 0.003, "shift {s}: {v}");
    let (k, l) = (v["kappa"].as_f64().unwrap(), v["lambda"].as_f64().unwrap());
    assert!(
        (k / 2.0 - 1.0).abs() < 0.03 && (l / 0.3 - 1.0).abs() < 0.03,
        "{v}"
    );
}

#[test]
fn bad_files_and_flags_give_one_line_and_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let good: String = std::iter::once("t,f_i,f_r".to_string())
        .chain((0..40).map(|k| format!("{},{},{}", k as f64 * 0.1, -1.0, 0.2)))
        .collect::<Vec<_>>()
        .join("\n");
    let cases = [
        (
            "missing.csv",
            good.replacen("t,f_i,f_r", "t,f_i", 1),
            "has no column f_r",
        ),
        (
            "order.csv",
            good.replacen("\n0.5,", "\n0.3,", 1),
            "does not increase",
        ),
        (
            "nan.csv",
            good.replacen("\n0.2,-1,", "\n0.2,NaN,", 1),
            "not finite",
        ),
        (
            // A reflected wave whose squared residuals leave f32 (and, far enough, f64).
            "loud.csv",
            good.replacen("\n0.2,-1,0.2", "\n0.2,-1,1e20", 1),
            "reflected peak is 1e20",
        ),
        (
            "short.csv",
            good.lines().take(6).collect::<Vec<_>>().join("\n"),
            "at least 16",
        ),
    ];
    for (name, body, want) in cases {
        let p = dir.path().join(name);
        std::fs::write(&p, body).unwrap();
        let waves = dir.path().join(format!("{name}.out.csv"));
        let out = bin()
            .arg("identify")
            .arg(&p)
            .arg("--waves")
            .arg(&waves)
            .assert()
            .code(2)
            .get_output()
            .clone();
        let err = String::from_utf8(out.stderr).unwrap();
        let line = err.lines().find(|l| l.starts_with("error:")).unwrap_or("");
        assert!(line.contains(name) && line.contains(want), "{name}: {err}");
        assert!(out.stdout.is_empty());
        assert!(!waves.exists(), "no output written on bad input");
    }
    let p = dir.path().join("good.csv");
    std::fs::write(&p, &good).unwrap();
    for (args, flag) in [
        (vec!["--time-unit", "s"], "--time-scale"),
        (vec!["--force-unit", "N"], "--force-scale"),
        (vec!["--window", "3:1"], "--window"),
        (vec!["--window", "0:0.5"], "--window"),
        (vec!["--gamma", "0.5"], "--gamma"),
        (vec!["--align", "2"], "--align"),
    ] {
        let out = bin()
            .arg("identify")
            .arg(&p)
            .args(&args)
            .assert()
            .code(2)
            .get_output()
            .clone();
        let err = String::from_utf8(out.stderr).unwrap();
        assert!(err.lines().any(|l| l.contains(flag)), "{args:?}: {err}");
    }
    let out = bin()
        .args([
            "synth", "--kappa", "1", "--lambda", "0.1", "--pulse", "gauss", "-o",
        ])
        .arg(dir.path().join("s.csv"))
        .assert()
        .code(2)
        .get_output()
        .clone();
    assert!(String::from_utf8(out.stderr).unwrap().contains("--pulse"));
}

#[test]
fn the_default_bootstrap_counts_both_noises_in_its_intervals() {
    // 1% noise on both waves: the incident wave's noise reaches the reflected one through the
    // model, so intervals that count both noises are wider than those of the output-error
    // fit, which count the reflected wave's only (docs/model.md §12).
    let dir = tempfile::tempdir().unwrap();
    let w = synth(dir.path(), "w.csv", &[]);
    let fit = |extra: &[&str]| {
        let out = bin()
            .arg("identify")
            .arg(&w)
            .args(SMALL)
            .args(["--backend", "cpu", "--json"])
            .args(extra)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        json(&out.stdout)
    };
    let (boot, plain) = (fit(&[]), fit(&["--incident", "measured"]));
    assert_eq!(boot["noise"]["incident_model"], "bootstrap");
    assert_eq!(boot["noise"]["bootstrap_replicas"], 40);
    assert_eq!(plain["noise"]["incident_model"], "measured");
    assert_eq!(plain["noise"]["bootstrap_replicas"], 0);
    let width = |v: &serde_json::Value, k: &str| {
        v[k][1].as_f64().unwrap().ln() - v[k][0].as_f64().unwrap().ln()
    };
    for k in ["kappa_ci", "lambda_ci"] {
        assert!(width(&boot, k) > width(&plain, k), "{k}: {boot} vs {plain}");
    }
    // Both hold the truth (kappa 2, lambda 0.3).
    for (k, truth) in [("kappa_ci", 2.0), ("lambda_ci", 0.3)] {
        let ci = &boot[k];
        assert!(
            ci[0].as_f64().unwrap() <= truth && truth <= ci[1].as_f64().unwrap(),
            "{k}: {ci}"
        );
    }
}

#[test]
fn a_shift_search_with_gamma_fitted_finds_the_truth_not_the_coarse_guess() {
    // An aligned record (true shift 0) with a finite gamma: the brute force's coarse copy
    // cannot tell shifts 0.006 T* apart, and a refinement that only looked near its guess
    // settled at shift 0.043 with kappa 2.23 and gamma 5.9, four times the truth's residual.
    let dir = tempfile::tempdir().unwrap();
    let w = dir.path().join("g.csv");
    bin()
        .args(["synth", "--kappa", "2", "--lambda", "0.3", "--gamma", "4"])
        .args(["--pulse", "rect:15", "--duration", "20", "--pre", "1"])
        .args(["--noise", "0.01", "--seed", "1", "-o"])
        .arg(&w)
        .assert()
        .success();
    let v = json(
        &bin()
            .arg("identify")
            .arg(&w)
            .args(["--kappa", "1e-2:1e2:256:log", "--lambda", "0:1.5:256"])
            .args(["--json", "--fit-gamma", "--align", "0.05"])
            .assert()
            .success()
            .get_output()
            .stdout,
    );
    let s = v["shift"].as_f64().unwrap();
    // Within a tenth of a sample (0.01 T*) of no shift.
    assert!(s.abs() < 1e-3, "shift {s}: {v}");
    // Each estimate within 1.5 half-widths of its 95% interval of the truth (about three
    // standard deviations: one seed's interval may miss by a little, a wrong basin by far).
    for (k, truth) in [("kappa", 2.0), ("lambda", 0.3), ("gamma", 4.0)] {
        let (est, ci) = (v[k].as_f64().unwrap(), &v[format!("{k}_ci")]);
        let half = 0.5 * (ci[1].as_f64().unwrap() - ci[0].as_f64().unwrap());
        assert!((est - truth).abs() <= 1.5 * half, "{k}: {est} {ci}: {v}");
    }
}
