//! `calibrate` (docs/model.md §10.1): known parameters recovered from synthetic ROP logs made
//! with the model (src/model/drilling.rs, not the configuration machinery under test) at known
//! values plus seeded noise; coverage of the 95% intervals over seeds; one-sided and exactly
//! confounded requests reported as not identifiable; every bad input one line, exit 2, no file.

use assert_cmd::Command;
use serde_json::Value;
use sweetspot::analysis::calibrate::{calibrate, Calibration, CalibrationInput, RopLog};
use sweetspot::config::Config;
use sweetspot::model::drilling::{wob_point, Rig, StiffnessLaw};

/// The starting configuration: the true rig, with stiffness_ref, exponent and specific_energy
/// off by factors 1.33, 0.875 and 1.14.
const START: &str = r#"
[hammer]
mass = 12.0
impact_velocity = 9.0
frequency = 25.0

[bit]
modulus = 210e9
density = 7850.0
area = 4.5e-3

[rock]
modulus = 60e9
density = 2650.0
area = 7.5e-2
specific_energy = 2.5e8
hole_area = 1.04e-2

[interface]
law = "power"
stiffness_ref = 4e9
wob_ref = 8e3
exponent = 0.7

[wob]
range = "2e3:60e3:40"
"#;

/// The truth.
const K_REF: f64 = 3e9;
const EXPONENT: f64 = 0.8;
const SE: f64 = 2.2e8;
/// Its sweet spot lies near 21.9 kN (`wob` on the true configuration).
fn truth_rop(wob: f64) -> f64 {
    let rig = Rig {
        hammer_mass: 12.0,
        impact_velocity: 9.0,
        frequency: 25.0,
        bit_modulus: 210e9,
        bit_density: 7850.0,
        bit_area: 4.5e-3,
        rock_modulus: 60e9,
        rock_density: 2650.0,
        rock_area: 7.5e-2,
        specific_energy: SE,
        threshold: 0.0,
        hole_area: 1.04e-2,
    };
    let law = StiffnessLaw::Power {
        stiffness_ref: K_REF,
        wob_ref: 8e3,
        exponent: EXPONENT,
    };
    wob_point(&rig, &law, wob).rop
}

/// Normal deviates from splitmix64 and Box-Muller (a generator of the test's own).
struct Noise(u64);
impl Noise {
    fn unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64 + 0.5 / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (u, v) = (self.unit(), self.unit());
        (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
    }
}

/// A log of `n` WOBs evenly spaced in ln WOB over [lo, hi], ROP plus normal noise `sigma`.
fn log_text(lo: f64, hi: f64, n: usize, sigma: f64, seed: u64) -> String {
    let mut noise = Noise(seed);
    let mut s = String::from("wob_n,rop_m_per_h\n");
    for i in 0..n {
        let w = lo * (hi / lo).powf(i as f64 / (n - 1) as f64);
        s.push_str(&format!(
            "{w:e},{:e}\n",
            truth_rop(w) + sigma * noise.normal()
        ));
    }
    s
}

fn fit(log: &str, keys: &[&str]) -> Calibration {
    let config = Config::parse("start.toml", START).unwrap();
    let log = RopLog::parse("log.csv", log).unwrap();
    let keys: Vec<String> = keys.iter().map(|k| k.to_string()).collect();
    calibrate(&CalibrationInput {
        config: &config,
        text: START,
        log: &log,
        log_name: "log.csv",
        keys: &keys,
        objective: None,
    })
    .unwrap()
}

const DEFAULT: [&str; 3] = [
    "interface.stiffness_ref",
    "interface.exponent",
    "rock.specific_energy",
];
const TRUTH: [f64; 3] = [K_REF, EXPONENT, SE];

#[test]
fn an_exact_log_gives_the_parameters_to_high_precision() {
    let c = fit(&log_text(2e3, 60e3, 30, 0.0, 1), &DEFAULT);
    assert!(c.identifiable(), "{:?}", c.reasons);
    for (k, t) in c.keys.iter().zip(TRUTH) {
        assert!(
            (k.value / t - 1.0).abs() < 1e-7,
            "{} = {} (truth {t})",
            k.key,
            k.value
        );
    }
    // The residual is rounding: the rows were written with 16-17 significant digits.
    assert!(c.s < 1e-9, "s = {}", c.s);
}

/// Over 40 noise seeds (0.2 m/h on ROPs of 9 to 13 m/h, 30 WOBs spanning the sweet spot), each
/// key's 95% interval holds the truth in at least 34 of 40 (the count is binomial(40, 0.95)
/// for exact intervals: mean 38, sd 1.4; 34 is 2.9 sd below).
#[test]
fn intervals_cover_the_truth_over_seeds() {
    let seeds = 40;
    let mut covered = [0; 3];
    let mut spot_covered = 0;
    for seed in 0..seeds {
        let c = fit(&log_text(2e3, 60e3, 30, 0.2, 1000 + seed), &DEFAULT);
        assert!(c.identifiable(), "seed {seed}: {:?}", c.reasons);
        if seed < 3 {
            eprintln!(
                "spanning seed {seed}: {:?}",
                c.keys
                    .iter()
                    .map(|k| k.ci.map(|c| c[1] / c[0]))
                    .collect::<Vec<_>>()
            );
        }
        for (i, (k, t)) in c.keys.iter().zip(TRUTH).enumerate() {
            let ci = k.ci.unwrap();
            assert!(ci[0] < k.value && k.value < ci[1]);
            if ci[0] <= t && t <= ci[1] {
                covered[i] += 1;
            }
        }
        // The true sweet spot: the largest truth_rop by golden section in ln WOB.
        let ci = c.spot.wob_ci.unwrap();
        if ci[0] <= TRUE_SPOT && TRUE_SPOT <= ci[1] {
            spot_covered += 1;
        }
    }
    eprintln!("coverage over {seeds} seeds: {covered:?} (keys), {spot_covered} (sweet spot)");
    for (i, n) in covered.iter().enumerate() {
        assert!(
            *n >= 34,
            "{}: {n}/{seeds} intervals hold the truth",
            DEFAULT[i]
        );
    }
    assert!(spot_covered >= 34, "sweet spot: {spot_covered}/{seeds}");
}

/// The true sweet spot, found here by golden section on `truth_rop` in ln WOB.
const TRUE_SPOT: f64 = 21_881.3;

#[test]
fn the_true_sweet_spot_is_where_the_test_says() {
    let (mut a, mut b) = (5e3f64.ln(), 60e3f64.ln());
    let g = (5f64.sqrt() - 1.0) / 2.0;
    for _ in 0..200 {
        let (c, d) = (b - g * (b - a), a + g * (b - a));
        if truth_rop(c.exp()) >= truth_rop(d.exp()) {
            b = d;
        } else {
            a = c;
        }
    }
    assert!(((0.5 * (a + b)).exp() / TRUE_SPOT - 1.0).abs() < 1e-4);
}

/// Data on one side of the optimum (2-9 kN, the sweet spot at 22 kN): ROP there follows
/// nearly a power of WOB, which fixes the product of a power of stiffness_ref with
/// 1/specific_energy and the exponent times a slope, not the three apart. Every seed must be
/// reported as not identifiable, with the one-sidedness named.
#[test]
fn a_one_sided_log_is_not_identifiable() {
    for seed in 0..5 {
        let c = fit(&log_text(2e3, 9e3, 20, 0.2, 77 + seed), &DEFAULT);
        assert!(!c.identifiable(), "seed {seed}: {:?}", c.keys);
        eprintln!(
            "one-sided seed {seed}: {:?}",
            c.keys
                .iter()
                .map(|k| k.ci.map(|c| c[1] / c[0]))
                .collect::<Vec<_>>()
        );
        assert!(
            !c.keys[0].identifiable,
            "seed {seed}: stiffness_ref {:?}",
            c.keys[0]
        );
        assert!(
            c.reasons
                .iter()
                .any(|r| r.contains("below the fitted sweet spot")),
            "{:?}",
            c.reasons
        );
    }
}

/// ROP is proportional to frequency/specific_energy (docs/model.md §10), so the two are
/// exactly confounded whatever the log: the correlation form of J^T W J is singular.
#[test]
fn exactly_confounded_keys_are_named() {
    let c = fit(
        &log_text(2e3, 60e3, 30, 0.2, 5),
        &["rock.specific_energy", "hammer.frequency"],
    );
    assert!(!c.identifiable());
    assert!(c.keys.iter().all(|k| !k.identifiable));
    assert!(
        c.reasons
            .iter()
            .any(|r| r.contains("rock.specific_energy, hammer.frequency move together")),
        "{:?}",
        c.reasons
    );
}

/// Two rows y + d and y - d at each WOB are, for the fit, one row y of weight 2: the same
/// parameters; the residual sum gains 2 d^2 per WOB (their scatter).
#[test]
fn duplicates_fit_as_their_weighted_mean() {
    let base = log_text(2e3, 60e3, 20, 0.2, 9);
    let rows: Vec<(f64, f64)> = base
        .lines()
        .skip(1)
        .map(|l| {
            let (w, r) = l.split_once(',').unwrap();
            (w.parse().unwrap(), r.parse().unwrap())
        })
        .collect();
    let d = 0.15;
    let mut doubled = String::from("wob_n,rop_m_per_h\n");
    // Reversed order too: the rows need not be sorted.
    for (w, r) in rows.iter().rev() {
        doubled.push_str(&format!("{w:e},{:e}\n{w:e},{:e}\n", r + d, r - d));
    }
    let mut weighted = String::from("wob_n,rop_m_per_h,weight\n");
    for (w, r) in &rows {
        weighted.push_str(&format!("{w:e},{r:e},2\n"));
    }
    let (a, b) = (fit(&doubled, &DEFAULT), fit(&weighted, &DEFAULT));
    assert_eq!(a.log.points.len(), 20);
    assert_eq!(a.log.rows, 40);
    for (x, y) in a.keys.iter().zip(&b.keys) {
        assert!(
            (x.value / y.value - 1.0).abs() < 1e-7,
            "{} {} vs {}",
            x.key,
            x.value,
            y.value
        );
    }
    let want = b.ssr + 2.0 * d * d * 20.0;
    assert!((a.ssr / want - 1.0).abs() < 1e-6, "{} vs {want}", a.ssr);
}

// ---------------------------------------------------------------------------------------
// The command.

fn bin() -> Command {
    Command::cargo_bin("sweetspot").unwrap()
}

fn example(name: &str) -> String {
    format!("{}/examples/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// The example log (50 rows) in under 5 s, its fitted configuration a valid one whose `wob`
/// sweet spot is calibrate's, and the JSON's fields.
#[test]
fn the_example_calibrates_and_its_fitted_config_runs() {
    let dir = tempfile::tempdir().unwrap();
    let toml = dir.path().join("fitted.toml");
    let png = dir.path().join("calibration.png");
    let t0 = std::time::Instant::now();
    let out = bin()
        .args([
            "calibrate",
            "--config",
            &example("dth_granite.toml"),
            &example("rop_log.csv"),
            "--json",
            "-o",
        ])
        .arg(&toml)
        .arg("--plot")
        .arg(&png)
        .assert()
        .success();
    let secs = t0.elapsed().as_secs_f64();
    assert!(secs < 5.0, "{secs} s");
    let j: Value = serde_json::from_slice(&out.get_output().stdout).unwrap();
    assert_eq!(j["residual"]["rows"], 50);
    assert_eq!(j["identifiable_all"], true);
    for (k, t) in DEFAULT.iter().zip(TRUTH) {
        let ci = j["ci"][k].as_array().unwrap();
        let (lo, hi) = (ci[0].as_f64().unwrap(), ci[1].as_f64().unwrap());
        assert!(lo <= t && t <= hi, "{k}: {lo}..{hi} vs {t}");
        assert!(j["params"][k].as_f64().is_some());
    }
    let stderr = String::from_utf8_lossy(&out.get_output().stderr).to_string();
    assert!(stderr.contains("averaged"), "{stderr}");
    assert!(png.exists());
    let fitted = std::fs::read_to_string(&toml).unwrap();
    assert!(Config::parse("fitted.toml", &fitted).is_ok());
    let w = bin()
        .args(["wob", "--json", "--config"])
        .arg(&toml)
        .assert()
        .success();
    let wj: Value = serde_json::from_slice(&w.get_output().stdout).unwrap();
    let (a, b) = (
        wj["sweet_spot"]["wob"].as_f64().unwrap(),
        j["sweet_spot"]["wob"].as_f64().unwrap(),
    );
    assert!((a / b - 1.0).abs() < 1e-6, "{a} vs {b}");
}

fn config_file(dir: &std::path::Path) -> std::path::PathBuf {
    let p = dir.join("start.toml");
    std::fs::write(&p, START).unwrap();
    p
}

/// Each bad input: exit 2, one line on stderr naming the row or key, no output file.
#[test]
fn bad_inputs_fail_in_one_line_without_output() {
    let good = log_text(2e3, 60e3, 10, 0.2, 3);
    let cases: Vec<(&str, String, Vec<&str>, &str)> = vec![
        (
            "few",
            "wob_n,rop_m_per_h\n1e4,10\n2e4,11\n3e4,12\n".into(),
            vec![],
            "3 rows at 3 distinct WOBs",
        ),
        (
            "nan",
            format!("{good}5e3,nan\n"),
            vec![],
            "log.csv:12: rop_m_per_h = nan: is not finite",
        ),
        (
            "neg",
            format!("{good}7e3,-1.5\n"),
            vec![],
            "log.csv:12: rop_m_per_h = -1.5: must be >= 0",
        ),
        ("header", "wob,rop\n1,2\n".into(), vec![], "header wob,rop"),
        (
            "law",
            good.clone(),
            vec!["--fit", "interface.law"],
            "--fit interface.law: is not numeric",
        ),
        (
            "missing",
            good.clone(),
            vec!["--fit", "rock.foo"],
            "--fit rock.foo: is not in",
        ),
        (
            "absent",
            good.clone(),
            vec!["--fit", "rock.threshold"],
            "--fit rock.threshold: is not in",
        ),
        (
            "range",
            good.clone(),
            vec!["--fit", "wob.range"],
            "--fit wob.range: is not numeric",
        ),
        (
            "twice",
            good.clone(),
            vec!["--fit", "interface.exponent,interface.exponent"],
            "is named twice",
        ),
    ];
    for (name, log, extra, want) in cases {
        let dir = tempfile::tempdir().unwrap();
        let cfg = config_file(dir.path());
        let lp = dir.path().join("log.csv");
        std::fs::write(&lp, &log).unwrap();
        let toml = dir.path().join("fitted.toml");
        let png = dir.path().join("fit.png");
        let out = bin()
            .current_dir(dir.path())
            .args([
                "calibrate",
                "--config",
                "start.toml",
                "log.csv",
                "-o",
                "fitted.toml",
                "--plot",
                "fit.png",
            ])
            .args(&extra)
            .assert()
            .code(2);
        let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
        assert_eq!(err.trim().lines().count(), 1, "{name}: {err}");
        assert!(err.contains(want), "{name}: {err}");
        assert!(!toml.exists() && !png.exists(), "{name}");
        let _ = cfg;
    }
}

/// Unsorted rows with a duplicate WOB: allowed, sorted and averaged, and said on stderr.
#[test]
fn unsorted_and_duplicate_rows_are_allowed_and_said() {
    let dir = tempfile::tempdir().unwrap();
    config_file(dir.path());
    let mut rows: Vec<String> = log_text(2e3, 60e3, 12, 0.2, 4)
        .lines()
        .skip(1)
        .map(String::from)
        .collect();
    rows.reverse();
    rows.push(rows[3].clone());
    std::fs::write(
        dir.path().join("log.csv"),
        format!("wob_n,rop_m_per_h\n{}\n", rows.join("\n")),
    )
    .unwrap();
    let out = bin()
        .current_dir(dir.path())
        .args(["calibrate", "--config", "start.toml", "log.csv"])
        .assert()
        .success();
    let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
    assert!(err.contains("sorted"), "{err}");
    assert!(err.contains("2 rows at wob_n ="), "{err}");
}

/// A one-sided log: the report printed, "not identifiable" said, exit 1, no fitted TOML.
#[test]
fn an_unidentifiable_request_writes_no_fitted_config() {
    let dir = tempfile::tempdir().unwrap();
    config_file(dir.path());
    std::fs::write(dir.path().join("log.csv"), log_text(2e3, 9e3, 20, 0.2, 11)).unwrap();
    let out = bin()
        .current_dir(dir.path())
        .args([
            "calibrate",
            "--config",
            "start.toml",
            "log.csv",
            "-o",
            "fitted.toml",
            "--json",
        ])
        .assert()
        .code(1);
    let j: Value = serde_json::from_slice(&out.get_output().stdout).unwrap();
    assert_eq!(j["identifiable_all"], false);
    assert_eq!(j["identifiable"]["interface.stiffness_ref"], false);
    let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
    assert!(err.contains("not identifiable"), "{err}");
    assert!(!dir.path().join("fitted.toml").exists());
}
