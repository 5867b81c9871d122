//! The model options on the command line: --pulse, --gamma, --solver, --steps, --bit-length,
//! --passes (point, map, ridge).

use assert_cmd::Command;
use serde_json::Value;

fn sweetspot() -> Command {
    Command::cargo_bin("sweetspot").expect("binary")
}

fn json(args: &[&str]) -> Value {
    let out = sweetspot().args(args).arg("--json").output().expect("run");
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("one JSON object on stdout")
}

fn f(v: &Value, key: &str) -> f64 {
    v[key].as_f64().unwrap_or_else(|| panic!("{key} in {v}"))
}

/// Exit code 2 and one line on stderr that names the flag and the value.
fn rejects(args: &[&str], flag: &str, value: &str) {
    let out = sweetspot().args(args).output().expect("run");
    assert_eq!(out.status.code(), Some(2), "{args:?}");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
    assert!(err.contains(flag) && err.contains(value), "{args:?}: {err}");
    assert!(out.stdout.is_empty());
}

#[test]
fn transient_point_equals_the_closed_form_for_the_rigid_hammer() {
    for (k, l) in [("0.5", "0"), ("1", "0.3"), ("40", "1.5")] {
        let c = json(&["point", "--kappa", k, "--lambda", l]);
        let t = json(&[
            "point",
            "--kappa",
            k,
            "--lambda",
            l,
            "--solver",
            "transient",
        ]);
        assert_eq!(c["solver"], "closed");
        assert_eq!(t["solver"], "transient");
        // The default accuracy, stated on the output: eta and ft_max within 1e-6 relative
        // (absolute below 1e-2) of the closed form.
        assert_eq!(f(&t, "tol"), 1e-6);
        for key in ["eta", "ft_max"] {
            let (want, got) = (f(&c, key), f(&t, key));
            assert!(
                (want - got).abs() <= 1e-6 * want.abs().max(1e-2),
                "{key} at kappa {k}: {got} vs {want}"
            );
        }
        assert!(f(&t, "accuracy") <= 1e-6);
    }
}

#[test]
fn multiple_passes_report_the_energy_ledger() {
    let v = json(&[
        "point",
        "--kappa",
        "2",
        "--lambda",
        "0.2",
        "--gamma",
        "3",
        "--bit-length",
        "4",
        "--passes",
        "5",
    ]);
    let passes = v["passes"].as_array().expect("passes");
    assert_eq!(passes.len(), 5);
    let sum: f64 = passes.iter().map(|p| p.as_f64().unwrap()).sum();
    assert!((sum - f(&v, "eta_total")).abs() < 1e-12);
    let total =
        f(&v, "eta_total") + f(&v, "rebound") + f(&v, "residual") + f(&v, "sampling_defect");
    assert!((total - 1.0).abs() < 1e-9, "{v}");
    // Until the bit is empty (the default stop).
    let v = json(&[
        "point",
        "--kappa",
        "0.5",
        "--lambda",
        "1",
        "--bit-length",
        "2",
    ]);
    assert!(f(&v, "residual") < 1e-6);
}

#[test]
fn a_settled_run_says_why_it_stopped_and_lists_only_its_passes() {
    // kappa 1, lambda 0.2, tau_b 20: the hammer rebounds after the second pass and the bit
    // leaves the rock ringing; nothing more can reach the rock (docs/model.md §8).
    let v = json(&[
        "point",
        "--kappa",
        "1",
        "--lambda",
        "0.2",
        "--bit-length",
        "20",
    ]);
    assert_eq!(v["stop"], "settled", "{v}");
    let passes = v["passes"].as_array().expect("passes");
    assert!(!passes.is_empty() && passes.len() < 10, "{v}");
    assert_eq!(
        passes.len() as f64 * f(&v, "steps_per_trip"),
        f(&v, "steps")
    );
    assert!(passes.iter().all(|p| p.as_f64().unwrap() > 0.0), "{v}");
    // gamma = inf is the string "inf" in every JSON output, a number otherwise.
    assert_eq!(v["gamma"], "inf");
    let c = json(&["point", "--kappa", "1", "--lambda", "0.2"]);
    assert_eq!(c["gamma"], "inf");
    let g = json(&[
        "point",
        "--kappa",
        "1",
        "--lambda",
        "0.2",
        "--gamma",
        "3",
        "--bit-length",
        "2",
        "--passes",
        "2",
    ]);
    assert_eq!(g["gamma"], 3.0);
    assert_eq!(g["stop"], "passes");
}

#[test]
fn bits_of_every_length_run_in_bounded_time() {
    // A round trip far longer than the pulse: pass 1 is the single pass (4 e^-2 at kappa 1,
    // lambda 0), not a step-size artefact.
    let v = json(&[
        "point",
        "--kappa",
        "1",
        "--lambda",
        "0",
        "--bit-length",
        "1e10",
        "--passes",
        "1",
    ]);
    assert!((f(&v, "eta") - 4.0 * (-2f64).exp()).abs() < 1e-6, "{v}");
    assert_eq!(f(&v, "round_trip_run"), 100.0);
    // Far shorter: the mass-less link; with rigid unloading everything reaches the rock.
    let v = json(&[
        "point",
        "--kappa",
        "1",
        "--lambda",
        "0.3",
        "--bit-length",
        "1e-6",
    ]);
    assert_eq!(v["stop"], "short_bit_limit", "{v}");
    assert!(
        (f(&v, "eta") - 1.0).abs() < 1e-12 && f(&v, "rebound") == 0.0,
        "{v}"
    );
    // Rigid rock, elastic unloading: the hammer leaves with v = -1/sqrt(gamma).
    let v = json(&[
        "point",
        "--kappa",
        "2",
        "--lambda",
        "0",
        "--gamma",
        "4",
        "--bit-length",
        "1e-9",
    ]);
    assert!(
        (f(&v, "hammer_velocity") + 0.5).abs() < 1e-9 && (f(&v, "eta") - 0.75).abs() < 1e-9,
        "{v}"
    );
    // --passes on a short bit runs the passes themselves.
    let v = json(&[
        "point",
        "--kappa",
        "1",
        "--lambda",
        "0.3",
        "--bit-length",
        "1e-6",
        "--passes",
        "3",
    ]);
    assert_eq!(v["stop"], "passes");
    assert_eq!(v["passes"].as_array().map(|p| p.len()), Some(3));
}

#[test]
fn bit_length_in_metres_is_converted_with_the_si_scales() {
    // tau_b = 2 L_b/(c T*) from the reported c and T*.
    let v = json(&[
        "point",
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
        "--bit-length-m",
        "1.2",
        "--passes",
        "2",
    ]);
    let tau_b = 2.0 * 1.2 / (f(&v, "bar_speed_m_per_s") * f(&v, "time_scale_s"));
    assert!((f(&v, "bit_round_trip") - tau_b).abs() < 1e-12 * tau_b);
    // The same run in the dimensionless form: the same passes.
    let d = json(&[
        "point",
        "--kappa",
        &f(&v, "kappa").to_string(),
        "--lambda",
        &f(&v, "lambda").to_string(),
        "--bit-length",
        &tau_b.to_string(),
        "--passes",
        "2",
    ]);
    for key in ["eta_total", "rebound", "residual"] {
        assert!((f(&v, key) - f(&d, key)).abs() < 1e-9, "{key}: {v} {d}");
    }
}

#[test]
fn every_profile_runs_and_keeps_the_balance() {
    for p in [
        "exp",
        "rect:2",
        "texp",
        "halfsine:1.5",
        "stepped:3",
        "stepped:0.5",
    ] {
        for g in ["inf", "2"] {
            let v = json(&[
                "point",
                "--kappa",
                "1.5",
                "--lambda",
                "0.25",
                "--pulse",
                p,
                "--gamma",
                g,
                "--solver",
                "transient",
            ]);
            let lhs = f(&v, "eta") + f(&v, "eta_refl");
            assert!((lhs - f(&v, "incident")).abs() < 1e-9, "{p} {g}: {v}");
        }
    }
}

#[test]
fn a_measured_wave_from_csv_is_solved_exactly() {
    // A triangle sampled at its three corners is the piecewise-linear wave itself: the same
    // answer as the same triangle with extra samples on its edges.
    let dir = tempfile::tempdir().unwrap();
    let coarse = dir.path().join("coarse.csv");
    let fine = dir.path().join("fine.csv");
    std::fs::write(&coarse, "t,f\n0,0\n1,-2\n3,0\n").unwrap();
    std::fs::write(&fine, "t,f\n0,0\n0.5,-1\n1,-2\n2,-1\n3,0\n").unwrap();
    let run = |p: &std::path::Path, extra: &[&str]| {
        let spec = format!("csv:{}", p.display());
        let mut a = vec![
            "point", "--kappa", "3", "--lambda", "0.4", "--gamma", "5", "--pulse", &spec,
        ];
        a.extend_from_slice(extra);
        json(&a)
    };
    let (a, b) = (run(&coarse, &[]), run(&fine, &[]));
    assert!((f(&a, "eta") - f(&b, "eta")).abs() < 1e-13);
    // In seconds with T* = 1 s: the same wave.
    let v = run(&coarse, &["--time-unit", "s", "--time-scale", "1"]);
    assert!((f(&v, "eta") - f(&a, "eta")).abs() < 1e-13);
}

#[test]
fn bad_model_options_are_refused_naming_the_flag() {
    let base = ["point", "--kappa", "1", "--lambda", "0.3"];
    let with = |extra: &[&'static str]| -> Vec<&'static str> {
        let mut v = base.to_vec();
        v.extend_from_slice(extra);
        v
    };
    for bad in [
        "gauss",
        "rect",
        "rect:-1",
        "rect:0",
        "rect:x",
        "exp:3",
        "halfsine:2:1:4",
        "csv:",
        "csv:/no/such/file.csv",
        "stepped:1e9",
        "rect:1:2:3",
    ] {
        rejects(&with(&["--pulse", bad]), "--pulse", bad);
    }
    rejects(&with(&["--gamma", "0.5"]), "--gamma", "0.5");
    rejects(&with(&["--gamma", "x"]), "--gamma", "x");
    rejects(
        &with(&["--pulse", "rect:2", "--solver", "closed"]),
        "--solver",
        "closed",
    );
    rejects(&with(&["--passes", "3"]), "--passes", "3");
    rejects(
        &with(&["--pulse", "rect:2", "--bit-length", "3"]),
        "--pulse",
        "rect:2",
    );
    rejects(&with(&["--bit-length", "-1"]), "--bit-length", "-1");
    // A bad csv names the line.
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.csv");
    std::fs::write(&bad, "t,f\n0,-1\n1,-2\n0.5,-1\n").unwrap();
    let spec = format!("csv:{}", bad.display());
    let out = sweetspot()
        .args(base)
        .args(["--pulse", &spec])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("line 4"));
}

#[test]
fn map_sweeps_the_pulse_parameter_along_its_rows() {
    let dir = tempfile::tempdir().unwrap();
    let npy = dir.path().join("d.npy");
    let v = json(&[
        "map",
        "--kappa",
        "0.1:10:8:log",
        "--lambda",
        "0.2",
        "--pulse",
        "rect:0.5:4:5",
        "--gamma",
        "3",
        "--backend",
        "cpu",
        "--data",
        npy.to_str().unwrap(),
    ]);
    assert_eq!(v["shape"], serde_json::json!([5, 8]));
    assert_eq!(v["rows"], "D");
    let meta: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("d.json")).unwrap()).unwrap();
    assert_eq!(meta["rows"], "D");
    // Row 2 is D = 0.5 + 2 (4 - 0.5)/4 = 2.25; its last column kappa = 10 equals a point run.
    let bytes = std::fs::read(&npy).unwrap();
    let data: Vec<f32> = bytes[bytes.len() - 40 * 4..]
        .chunks(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    let p = json(&[
        "point",
        "--kappa",
        "10",
        "--lambda",
        "0.2",
        "--pulse",
        "rect:2.25",
        "--gamma",
        "3",
    ]);
    assert!((data[2 * 8 + 7] as f64 - f(&p, "eta")).abs() < 1e-6);
    // A sweep with a lambda range is refused before anything is written.
    let png = dir.path().join("x.png");
    rejects(
        &[
            "map",
            "--kappa",
            "0.1:10:8:log",
            "--lambda",
            "0:1:3",
            "--pulse",
            "rect:0.5:4:5",
            "-o",
            png.to_str().unwrap(),
        ],
        "--lambda",
        "0:1:3",
    );
    assert!(!png.exists());
}

#[test]
fn ridge_runs_on_the_transient_model() {
    // For the rigid hammer with gamma = inf the transient ridge is the closed form's.
    let args = [
        "ridge",
        "--lambda",
        "0:0.3:2",
        "--kappa-max",
        "1e3",
        "--backend",
        "cpu",
    ];
    let c = json(&args);
    let mut a = args.to_vec();
    a.extend(["--solver", "transient"]);
    let t = json(&a);
    assert!(t["lambda_critical"].is_null());
    for i in 0..2 {
        let (a, b) = (&c["rows"][i], &t["rows"][i]);
        assert!((f(a, "eta_max") - f(b, "eta_max")).abs() < 1e-7);
        assert!((f(a, "kappa_opt") / f(b, "kappa_opt") - 1.0).abs() < 1e-3);
    }
}

#[test]
fn step_flags_reject_bad_values_in_one_line() {
    let base = [
        "point",
        "--kappa",
        "1",
        "--lambda",
        "0.2",
        "--solver",
        "transient",
    ];
    let with = |extra: &[&'static str]| -> Vec<&'static str> { [&base[..], extra].concat() };
    rejects(&with(&["--tol", "0.02"]), "--tol", "0.02");
    rejects(&with(&["--tol", "0"]), "--tol", "0");
    rejects(&with(&["--tol=-1e-6"]), "--tol", "-1e-6");
    rejects(
        &with(&["--steps", "100", "--tol", "1e-6"]),
        "--steps",
        "100",
    );
    // A table that would not fit in memory: refused before anything is allocated.
    rejects(
        &with(&["--pulse", "halfsine:2", "--tol", "1e-300"]),
        "--tol",
        "1e-300",
    );
    rejects(&with(&["--steps", "4000000000"]), "--steps", "4000000000");
}

#[test]
fn the_default_accuracy_is_on_the_output_and_met() {
    // halfsine:2 at gamma = 3: the reference is the same solver at 100x the default's
    // steps (second order: 1e-4 of the default's error).
    let args = ["point", "--kappa", "30", "--lambda", "0.3", "--gamma", "3"];
    let args = [
        &args[..],
        &["--solver", "transient", "--pulse", "halfsine:2"],
    ]
    .concat();
    let d = json(&args);
    assert_eq!(f(&d, "tol"), 1e-6);
    assert!(f(&d, "accuracy") <= 1e-6);
    let fine = json(&[&args[..], &["--steps", "400000"]].concat());
    assert!(fine["accuracy"].is_null() && fine["tol"].is_null());
    for key in ["eta", "ft_max"] {
        let (want, got) = (f(&fine, key), f(&d, key));
        assert!(
            (want - got).abs() <= 1e-6 * want.abs().max(1e-2),
            "{key}: {got} vs {want}"
        );
    }
}

/// `--pulse stepped:Z` with `--bit-length` runs the elastic hammer, a bar at the top of the
/// bit (docs/model.md §8): on a long bit pass 1 is the single pass over stepped:Z, the
/// ledger closes, a stiff heavy bar (Z = 1000) is the rigid hammer, and `map` sweeping Z
/// along its rows gives the points. A profile no hammer makes stays refused (above).
#[test]
fn a_stepped_pulse_with_a_bit_length_runs_the_elastic_hammer() {
    let one = json(&[
        "point",
        "--kappa",
        "1",
        "--lambda",
        "0.3",
        "--pulse",
        "stepped:3",
    ]);
    let first = json(&[
        "point",
        "--kappa",
        "1",
        "--lambda",
        "0.3",
        "--pulse",
        "stepped:3",
        "--bit-length",
        "30",
        "--passes",
        "1",
        "--steps",
        "30000",
    ]);
    let p1 = first["passes"][0].as_f64().unwrap();
    assert!((p1 - f(&one, "eta")).abs() < 1e-6, "{p1} {one}");
    let v = json(&[
        "point",
        "--kappa",
        "1",
        "--lambda",
        "0.3",
        "--pulse",
        "stepped:3",
        "--bit-length",
        "4",
    ]);
    let sum = f(&v, "eta_total") + f(&v, "rebound") + f(&v, "residual") + f(&v, "sampling_defect");
    assert!((sum - 1.0).abs() < 1e-9, "{v}");
    assert!(f(&v, "eta_total") > p1 + 1e-3, "later passes deliver: {v}");
    let fixed = [
        "--kappa",
        "1",
        "--lambda",
        "0.3",
        "--bit-length",
        "4",
        "--passes",
        "8",
        "--steps",
        "4000",
    ];
    let rigid = json(&[&["point"][..], &fixed].concat());
    let bar = json(&[&["point", "--pulse", "stepped:1000"][..], &fixed].concat());
    assert!(
        (f(&rigid, "eta_total") - f(&bar, "eta_total")).abs() < 1e-5,
        "{rigid} {bar}"
    );
    let dir = tempfile::tempdir().unwrap();
    let npy = dir.path().join("d.npy");
    let m = json(&[
        "map",
        "--kappa",
        "0.5:2:3",
        "--lambda",
        "0.3",
        "--pulse",
        "stepped:1:3:3",
        "--bit-length",
        "4",
        "--backend",
        "cpu",
        "--data",
        npy.to_str().unwrap(),
    ]);
    assert_eq!(m["shape"], serde_json::json!([3, 3]));
    let bytes = std::fs::read(&npy).unwrap();
    let data: Vec<f32> = bytes[bytes.len() - 9 * 4..]
        .chunks(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    // Row 2 is Z = 3, column 1 kappa = 1.25: the point above at kappa 1.25.
    let p = json(&[
        "point",
        "--kappa",
        "1.25",
        "--lambda",
        "0.3",
        "--pulse",
        "stepped:3",
        "--bit-length",
        "4",
    ]);
    assert!(
        (data[2 * 3 + 1] as f64 - f(&p, "eta")).abs() < 1e-6,
        "{data:?} {p}"
    );
}

/// A map of multiple reflections says how many cases ended above the accuracy asked, and its
/// JSON states the largest accuracy reached: the largest of the cases' own `accuracy`
/// (`point --json`), here over a soft interface, whose levels stall, and a stiff one.
#[test]
fn a_map_of_multiple_reflections_states_the_accuracy_its_cases_reached() {
    let dir = tempfile::tempdir().unwrap();
    let npy = dir.path().join("m.npy");
    // (The axes' ends are their values exactly.)
    let (kappas, lambdas) = (["0.02", "100"], ["0", "0.7"]);
    let out = sweetspot()
        .args(["map", "--kappa", "0.02:100:2:log", "--lambda", "0:0.7:2"])
        .args(["--bit-length", "4", "--backend", "cpu", "--data"])
        .arg(&npy)
        .output()
        .unwrap();
    assert!(out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    let meta: Value =
        serde_json::from_str(&std::fs::read_to_string(npy.with_extension("json")).unwrap())
            .unwrap();
    let mut worst = 0.0f64;
    let mut short = 0;
    for k in kappas {
        for l in lambdas {
            let p = json(&["point", "--kappa", k, "--lambda", l, "--bit-length", "4"]);
            let a = p["accuracy"].as_f64().unwrap();
            worst = worst.max(a);
            short += usize::from(a > 1e-6);
        }
    }
    assert!(short > 0, "a soft interface stalls");
    assert_eq!(meta["accuracy"].as_f64(), Some(worst), "{meta}");
    let line = format!("{short} of 4 cases reached an accuracy of only up to {worst:.1e}");
    assert!(stderr.contains(&line), "{stderr}");
}

#[test]
fn a_long_free_flight_prints_its_passes_as_runs() {
    // A soft interface whose bit drifts back to the rock for 10^5 round trips, most of them
    // in free flight (docs/model.md §8): the text output lists a run of equal passes once,
    // as `v xN`, and the runs add up to the passes counted.
    let args = [
        "point",
        "--kappa",
        "0.01",
        "--lambda",
        "0.6595744680851063",
        "--bit-length",
        "4",
    ];
    let v = json(&args);
    assert_eq!(v["stop"], "settled", "{v}");
    let n = v["passes"].as_array().expect("passes").len();
    assert!(n > 10_000, "{n} passes");
    let out = sweetspot().args(args).assert().success();
    let text = String::from_utf8(out.get_output().stdout.clone()).unwrap();
    let mut lines = text.lines();
    let head = lines.next().unwrap();
    assert!(
        head.contains(&n.to_string()) && head.contains("v xN"),
        "{head}"
    );
    let list = lines.next().unwrap();
    assert!(list.len() < 2_000, "{} characters", list.len());
    let mut counted = 0;
    let words: Vec<&str> = list.split_whitespace().collect();
    for (i, w) in words.iter().enumerate() {
        match w.strip_prefix('x') {
            // `v xN` counts N for v, which was counted once already.
            Some(k) => counted += k.parse::<usize>().unwrap() - 1,
            None => {
                assert!(w.parse::<f64>().is_ok(), "{w} at {i}");
                counted += 1;
            }
        }
    }
    assert_eq!(counted, n);
}
