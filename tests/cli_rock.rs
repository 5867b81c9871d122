//! The rock contact and the objective from the outside: point's half-space flags, the
//! configuration keys, `--objective` on ridge, curve, wob and mc, and their bad inputs.

use assert_cmd::Command;
use serde_json::Value;
use sweetspot::model::closed_form;

fn bin() -> Command {
    Command::cargo_bin("sweetspot").unwrap()
}

fn json_of(out: &[u8]) -> Value {
    let text = std::str::from_utf8(out).unwrap();
    assert_eq!(text.trim().lines().count(), 1, "one JSON object: {text}");
    serde_json::from_str(text).unwrap()
}

/// The SI inputs of `point` without the rock's area.
const SI: [&str; 16] = [
    "--hammer-mass",
    "1.0",
    "--impact-velocity",
    "5",
    "--bit-modulus",
    "200e9",
    "--bit-density",
    "7800",
    "--bit-area",
    "1.2e-3",
    "--rock-modulus",
    "60e9",
    "--rock-density",
    "2707",
    "--stiffness",
    "2e9",
];

#[test]
fn point_half_space_lambda_is_z_over_n_dashpots() {
    let out = bin()
        .arg("point")
        .args(SI)
        .args([
            "--rock-contact",
            "half-space",
            "--buttons",
            "9",
            "--button-radius",
            "8e-3",
            "--rock-poisson",
            "0.2",
            "--json",
        ])
        .assert()
        .success();
    let j = json_of(&out.get_output().stdout);
    // Z = E A/c, C = 3.4 a^2 sqrt(G rho_r)/(1 - nu), G = E_r/(2 (1 + nu)) (docs/model.md §9.2).
    let z = 200e9 * 1.2e-3 / (200e9f64 / 7800.0).sqrt();
    let g = 60e9 / 2.4;
    let c = 3.4 * 8e-3 * 8e-3 * (g * 2707.0f64).sqrt() / 0.8;
    let want = z / (9.0 * c);
    let lambda = j["lambda"].as_f64().unwrap();
    assert!((lambda / want - 1.0).abs() < 1e-13, "{lambda} vs {want}");
    let area = j["rock_effective_area_m2"].as_f64().unwrap();
    assert!((area * (60e9f64 * 2707.0).sqrt() / (9.0 * c) - 1.0).abs() < 1e-13);
    // The column of that area gives the same lambda.
    let col = bin()
        .arg("point")
        .args(SI)
        .args(["--rock-area", &format!("{area:e}"), "--json"])
        .assert()
        .success();
    let jc = json_of(&col.get_output().stdout);
    assert!((jc["lambda"].as_f64().unwrap() / lambda - 1.0).abs() < 1e-13);
    assert!(jc.get("rock_effective_area_m2").is_none());
}

#[test]
fn point_bad_rock_flags_are_one_line_errors_naming_the_flag() {
    fn half<'a>(extra: &[&'a str]) -> Vec<&'a str> {
        let mut v = vec!["--rock-contact", "half-space"];
        v.extend_from_slice(extra);
        v
    }
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            half(&[
                "--buttons",
                "4",
                "--button-radius",
                "5e-3",
                "--rock-poisson",
                "0.5",
            ]),
            "--rock-poisson",
        ),
        (
            half(&[
                "--buttons",
                "4",
                "--button-radius",
                "5e-3",
                "--rock-poisson",
                "-1",
            ]),
            "--rock-poisson",
        ),
        (
            half(&[
                "--buttons",
                "4",
                "--button-radius",
                "0",
                "--rock-poisson",
                "0.2",
            ]),
            "--button-radius",
        ),
        (
            half(&[
                "--buttons",
                "0",
                "--button-radius",
                "5e-3",
                "--rock-poisson",
                "0.2",
            ]),
            "--buttons",
        ),
        (
            half(&[
                "--buttons",
                "2.5",
                "--button-radius",
                "5e-3",
                "--rock-poisson",
                "0.2",
            ]),
            "--buttons",
        ),
        (
            half(&["--buttons", "4", "--button-radius", "5e-3"]),
            "--rock-poisson",
        ),
        (
            half(&[
                "--buttons",
                "4",
                "--button-radius",
                "5e-3",
                "--rock-poisson",
                "0.2",
                "--rock-area",
                "1e-3",
            ]),
            "--rock-area",
        ),
        (vec!["--rock-area", "1e-3", "--buttons", "4"], "--buttons"),
        (vec!["--rock-contact", "sphere"], "--rock-contact"),
    ];
    for (flags, name) in cases {
        let out = bin().arg("point").args(SI).args(&flags).assert().code(2);
        let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
        let first = err.lines().next().unwrap_or("");
        assert!(first.contains(name), "{flags:?}: {err}");
        assert!(out.get_output().stdout.is_empty());
    }
}

const FIXED: &str = r#"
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
ROCK
specific_energy = 2.5e8
[interface]
law = "power"
stiffness_ref = 4e9
wob_ref = 8e3
exponent = 0.7
[wob]
range = "8e3:8e3:1"
"#;

fn write(dir: &std::path::Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

#[test]
fn wob_and_mc_with_eta_frag_give_rop_from_eta_frag_by_hand() {
    // One WOB, K = K_ref: kappa = K m_h/(rho E A^2), lambda = Z/(N C) for 6 buttons of 5 mm,
    // nu = 0.25; ROP = 3600 f eta_frag m_h V0^2/2/(SE A) (hole = bit).
    let dir = tempfile::tempdir().unwrap();
    let text = FIXED.replace(
        "ROCK",
        "contact = \"half-space\"\nbuttons = 6\nbutton_radius = 5e-3\npoisson = 0.25",
    );
    let kappa = 4e9 * 12.0 / (7850.0 * 210e9 * 4.5e-3 * 4.5e-3);
    let z = 210e9 * 4.5e-3 / (210e9f64 / 7850.0).sqrt();
    let dashpot = 3.4 * 25e-6 * (60e9 / 2.5 * 2650.0f64).sqrt() / 0.75;
    let lambda = z / (6.0 * dashpot);
    let case = closed_form(kappa, lambda);
    let rop = |eta: f64| 3600.0 * 25.0 * eta * 0.5 * 12.0 * 81.0 / (2.5e8 * 4.5e-3);
    let close = |a: f64, b: f64| (a / b - 1.0).abs() < 1e-12;
    for (config, flag) in [
        (write(dir.path(), "flag.toml", &text), true),
        (
            write(
                dir.path(),
                "key.toml",
                &format!("objective = \"eta_frag\"\n{text}"),
            ),
            false,
        ),
    ] {
        let mut cmd = bin();
        cmd.args(["wob", "--config", &config, "--json"]);
        if flag {
            cmd.args(["--objective", "eta_frag"]);
        }
        let j = json_of(&cmd.assert().success().get_output().stdout);
        assert_eq!(j["objective"], "eta_frag");
        let r = &j["rows"][0];
        assert!(close(r["kappa"].as_f64().unwrap(), kappa));
        assert!(close(r["lambda"].as_f64().unwrap(), lambda));
        assert!(close(r["eta_frag"].as_f64().unwrap(), case.eta_frag));
        assert!(close(r["eta"].as_f64().unwrap(), case.eta));
        assert!(close(r["rop"].as_f64().unwrap(), rop(case.eta_frag)));

        let mut cmd = bin();
        cmd.args([
            "mc",
            "--config",
            &config,
            "-n",
            "5000",
            "--backend",
            "cpu",
            "--json",
        ]);
        if flag {
            cmd.args(["--objective", "eta_frag"]);
        }
        let m = json_of(&cmd.assert().success().get_output().stdout);
        assert_eq!(m["objective"], "eta_frag");
        assert!(m.get("eta").is_none());
        assert!(close(
            m["eta_frag"]["mean"].as_f64().unwrap(),
            case.eta_frag
        ));
        assert!(close(
            m["rop"]["mean"].as_f64().unwrap(),
            rop(case.eta_frag)
        ));
    }
    // The paper's objective on the same rig.
    let config = write(dir.path(), "flag.toml", &text);
    let j = json_of(
        &bin()
            .args(["wob", "--config", &config, "--json"])
            .assert()
            .success()
            .get_output()
            .stdout,
    );
    assert!(j.get("objective").is_none());
    assert!(close(j["rows"][0]["rop"].as_f64().unwrap(), rop(case.eta)));
}

#[test]
fn an_explicit_column_gives_the_same_bytes_as_no_contact() {
    let dir = tempfile::tempdir().unwrap();
    let absent = write(
        dir.path(),
        "a.toml",
        &FIXED.replace("ROCK", "area = 7.5e-2"),
    );
    let column = write(
        dir.path(),
        "b.toml",
        &FIXED.replace("ROCK", "contact = \"column\"\narea = 7.5e-2"),
    );
    for args in [
        vec!["wob", "--json"],
        vec!["wob"],
        vec!["mc", "-n", "20000", "--backend", "cpu", "--json"],
    ] {
        let run = |c: &str| {
            bin()
                .args(&args)
                .args(["--config", c])
                .assert()
                .success()
                .get_output()
                .stdout
                .clone()
        };
        assert_eq!(run(&absent), run(&column), "{args:?}");
    }
}

#[test]
fn ridge_eta_frag_has_no_critical_ratio_and_its_ridge_is_one_over_one_plus_lambda() {
    let out = bin()
        .args([
            "ridge",
            "--objective",
            "eta_frag",
            "--lambda",
            "0:2:9",
            "--backend",
            "cpu",
            "--json",
        ])
        .assert()
        .success();
    let j = json_of(&out.get_output().stdout);
    assert!(j.get("lambda_critical").is_none(), "{j}");
    assert!(j["critical_ratio"].as_str().unwrap().starts_with("none"));
    let rows = j["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 9);
    for r in rows {
        let l = r["lambda"].as_f64().unwrap();
        let k = r["kappa_opt"].as_f64().unwrap();
        assert!((k * (1.0 + l) - 1.0).abs() < 1e-6, "lambda {l}: {k}");
        let m = r["eta_frag_max"].as_f64().unwrap();
        assert!((m * (1.0 + l) / (4.0 * (-2.0f64).exp()) - 1.0).abs() < 1e-12);
        assert_eq!(r["interior"], true);
    }
    // eta keeps its critical ratio near 1/2.
    let e = json_of(
        &bin()
            .args(["ridge", "--lambda", "0:1:3", "--backend", "cpu", "--json"])
            .assert()
            .success()
            .get_output()
            .stdout,
    );
    assert!((e["lambda_critical"].as_f64().unwrap() - 0.5).abs() < 1e-4);
}

#[test]
fn curve_objective_marks_its_optimum_and_sets_the_default_quantity() {
    let run = |args: &[&str]| {
        json_of(
            &bin()
                .args(["curve", "--lambda", "0.3", "--backend", "cpu", "--json"])
                .args(args)
                .assert()
                .success()
                .get_output()
                .stdout,
        )
    };
    let frag = run(&["--objective", "eta_frag"]);
    assert_eq!(frag["quantity"], "eta_frag");
    let o = &frag["curves"][0]["optimum"];
    let k = o["kappa"].as_f64().unwrap();
    assert!((k * 1.3 - 1.0).abs() < 1e-6, "{k}");
    // eta plotted, eta_frag's optimum marked: the marker is eta at kappa = 1/1.3.
    let mixed = run(&["--objective", "eta_frag", "--quantity", "eta"]);
    let o = &mixed["curves"][0]["optimum"];
    let v = o["value"].as_f64().unwrap();
    let want = closed_form(o["kappa"].as_f64().unwrap(), 0.3).eta;
    assert!((v - want).abs() < 1e-6, "{v} vs {want}");
    assert_eq!(run(&[])["quantity"], "eta");
}

#[test]
fn bad_objectives_are_refused_with_exit_code_2() {
    for args in [
        vec!["ridge", "--objective", "rop"],
        vec!["curve", "--objective", "eta_rad"],
    ] {
        let out = bin().args(&args).assert().code(2);
        let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
        assert!(err.contains("--objective"), "{err}");
    }
}

#[test]
fn shards_of_different_objectives_do_not_merge() {
    let dir = tempfile::tempdir().unwrap();
    let config = format!("{}/examples/dth_granite.toml", env!("CARGO_MANIFEST_DIR"));
    let shard = |i: &str, objective: &str, name: &str| {
        let path = dir.path().join(name);
        bin()
            .args(["mc", "--config", &config, "-n", "20000", "--backend", "cpu"])
            .args(["--shard", i, "--objective", objective, "-o"])
            .arg(&path)
            .assert()
            .success();
        path
    };
    let a = shard("1/2", "eta_frag", "a.json");
    let b = shard("2/2", "eta", "b.json");
    let c = shard("2/2", "eta_frag", "c.json");
    let out = bin().arg("merge").arg(&a).arg(&b).assert().code(2);
    let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
    assert!(err.contains("objective eta differs"), "{err}");
    let out = bin()
        .arg("merge")
        .arg(&a)
        .arg(&c)
        .arg("--json")
        .assert()
        .success();
    let j = json_of(&out.get_output().stdout);
    assert_eq!(j["objective"], "eta_frag");
    assert!(j["eta_frag"]["mean"].as_f64().unwrap() > 0.0);
}
