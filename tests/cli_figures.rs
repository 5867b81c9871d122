//! The figure commands from the outside: `map` (annotated, --bare, --range, --log-color,
//! --contours, SVG), `curve` and `paper`, and their refusals of bad input.

use assert_cmd::Command;
use sweetspot::model::closed_form;
use sweetspot::render::colormap::lut_index;
use sweetspot::render::{ColorScale, Colormap};
use tempfile::TempDir;

fn bin() -> Command {
    Command::cargo_bin("sweetspot").expect("the binary")
}

/// Runs and expects exit code 2 with one stderr line naming `flag`, and no file at `out`.
fn refused(args: &[&str], flag: &str, out: &std::path::Path) {
    let o = bin().args(args).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    let lines: Vec<&str> = err
        .lines()
        .filter(|l| !l.starts_with("engine:") && !l.starts_with("warning:"))
        .collect();
    assert_eq!(lines.len(), 1, "{args:?}: {err}");
    assert!(lines[0].contains(flag), "{args:?}: {err}");
    assert!(!out.exists(), "{args:?} left {}", out.display());
}

#[test]
fn bad_figure_flags_are_refused_naming_the_flag() {
    let d = TempDir::new().unwrap();
    let png = d.path().join("m.png");
    let p = png.to_str().unwrap();
    refused(&["map", "-o", p, "--range", "1:0"], "--range", &png);
    refused(&["map", "-o", p, "--range", "0:nan"], "--range", &png);
    refused(&["map", "-o", p, "--range", "abc"], "--range", &png);
    refused(&["map", "-o", p, "--contours", "abc"], "--contours", &png);
    refused(
        &["map", "-o", p, "--contours", "0.3,,0.5"],
        "--contours",
        &png,
    );
    refused(
        &["map", "-o", p, "--range", "0:1", "--log-color"],
        "--range",
        &png,
    );
    refused(
        &["map", "-o", p, "--range", "-1:1", "--log-color"],
        "--range",
        &png,
    );
    let svg = d.path().join("m.svg");
    refused(
        &["map", "-o", svg.to_str().unwrap(), "--bare"],
        "--output",
        &svg,
    );
    let txt = d.path().join("c.txt");
    refused(&["curve", "-o", txt.to_str().unwrap()], "--output", &txt);
    refused(&["curve", "-o", p, "--lambda", "-0.1"], "--lambda", &png);
    refused(&["curve", "-o", p, "--lambda", "0,x"], "--lambda", &png);
    refused(&["curve", "-o", p, "--kappa", "1:0:10"], "--kappa", &png);
    let f = d.path().join("file");
    std::fs::write(&f, "x").unwrap();
    refused(
        &["paper", "-o", f.to_str().unwrap()],
        "--output",
        &d.path().join("file/report.md"),
    );
    let nested = d.path().join("no/such");
    refused(
        &["paper", "-o", nested.to_str().unwrap()],
        "--output",
        &nested,
    );
}

#[test]
fn bare_map_is_the_grid_and_annotated_map_frames_it() {
    let d = TempDir::new().unwrap();
    let bare = d.path().join("bare.png");
    let ann = d.path().join("ann.png");
    let grid = ["--kappa", "1e-2:1e2:50:log", "--lambda", "0:1:30"];
    bin()
        .args(["map", "--bare", "-o", bare.to_str().unwrap()])
        .args(grid)
        .assert()
        .success();
    bin()
        .args(["map", "-o", ann.to_str().unwrap(), "--contours", "0.3,0.5"])
        .args(grid)
        .assert()
        .success();
    let b = image::open(&bare).unwrap();
    assert_eq!((b.width(), b.height()), (50, 30));
    let a = image::open(&ann).unwrap();
    assert!(
        a.width() > 480 && a.height() > 300,
        "{}x{}",
        a.width(),
        a.height()
    );
}

#[test]
fn fixed_range_and_log_colour_put_the_value_at_its_colour() {
    // With --range LO:HI the colour of a cell is the table entry of (v - LO)/(HI - LO); with
    // --log-color of ln(v/LO)/ln(HI/LO): computed here from the model, not from the program.
    let d = TempDir::new().unwrap();
    let lut = Colormap::Magma.lut();
    for (flags, scale) in [
        (
            vec!["--range", "0.2:0.9"],
            ColorScale {
                lo: 0.2,
                hi: 0.9,
                log: false,
            },
        ),
        (
            vec!["--range", "0.01:1", "--log-color"],
            ColorScale {
                lo: 0.01,
                hi: 1.0,
                log: true,
            },
        ),
    ] {
        let out = d.path().join("r.png");
        bin()
            .args([
                "map",
                "--bare",
                "--colormap",
                "magma",
                "-o",
                out.to_str().unwrap(),
            ])
            .args(["--kappa", "1e-2:1e2:5:log", "--lambda", "0:1:3"])
            .args(&flags)
            .assert()
            .success();
        let img = image::open(&out).unwrap().to_rgba8();
        for (col, kappa) in [(0, 1e-2), (2, 1.0), (4, 1e2)] {
            for (row_from_top, lambda) in [(0, 1.0), (1, 0.5), (2, 0.0)] {
                let v = closed_form(kappa, lambda).eta as f32;
                let want = lut[lut_index(scale.normalise(v))];
                assert_eq!(
                    img.get_pixel(col, row_from_top).0,
                    want,
                    "{flags:?} kappa {kappa} lambda {lambda}"
                );
            }
        }
    }
}

#[test]
fn svg_map_parses() {
    let d = TempDir::new().unwrap();
    let out = d.path().join("m.svg");
    bin()
        .args([
            "map",
            "-o",
            out.to_str().unwrap(),
            "--kappa",
            "1e-2:1e2:64:log",
            "--lambda",
            "0:1:32",
        ])
        .args(["--contours", "0.5", "--title", "η & <friends>"])
        .assert()
        .success();
    let text = std::fs::read_to_string(&out).unwrap();
    let doc = roxmltree::Document::parse(&text).expect("well-formed SVG");
    assert_eq!(doc.root_element().tag_name().name(), "svg");
    assert!(doc
        .descendants()
        .any(|n| n.attribute("aria-label") == Some("η & <friends>")));
    assert!(
        doc.descendants()
            .filter(|n| n.tag_name().name() == "polyline")
            .count()
            >= 2
    );
}

#[test]
fn curve_writes_figure_data_and_optima() {
    let d = TempDir::new().unwrap();
    let png = d.path().join("c.png");
    let svg = d.path().join("c.svg");
    let csv = d.path().join("c.csv");
    let o = bin()
        .args([
            "curve",
            "--lambda",
            "0,0.1,0.3",
            "--kappa",
            "1e-2:1e2:101:log",
            "--json",
        ])
        .args(["-o", png.to_str().unwrap(), "--data", csv.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success());
    let stdout = String::from_utf8(o.stdout).unwrap();
    assert_eq!(stdout.lines().count(), 1, "one JSON object");
    let j: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let c0 = &j["curves"][0]["optimum"];
    // lambda = 0: the optimum is kappa = 1, eta = 4 e^-2 (docs/model.md §5).
    assert!((c0["kappa"].as_f64().unwrap() - 1.0).abs() < 1e-5);
    assert!((c0["value"].as_f64().unwrap() - 4.0 * (-2.0f64).exp()).abs() < 1e-9);
    assert!(
        !String::from_utf8_lossy(&o.stderr).contains('\r'),
        "no progress when piped"
    );
    let img = image::open(&png).unwrap();
    assert!(img.width() > 600);
    let data = std::fs::read_to_string(&csv).unwrap();
    let mut lines = data.lines();
    assert_eq!(
        lines.next(),
        Some("kappa,eta_lambda_0,eta_lambda_0.1,eta_lambda_0.3")
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 101);
    assert_eq!(rows[0][0], 1e-2);
    for r in &rows {
        for (i, l) in [0.0, 0.1, 0.3].iter().enumerate() {
            assert!((r[i + 1] - closed_form(r[0], *l).eta).abs() < 1e-6);
        }
    }
    bin()
        .args([
            "curve",
            "--quantity",
            "ft_max",
            "--lambda",
            "0,1",
            "-o",
            svg.to_str().unwrap(),
        ])
        .assert()
        .success();
    roxmltree::Document::parse(&std::fs::read_to_string(&svg).unwrap()).expect("well-formed SVG");
}

#[test]
fn paper_writes_figures_and_a_report_whose_links_resolve() {
    let d = TempDir::new().unwrap();
    let dir = d.path().join("paper");
    let o = bin()
        .args([
            "paper",
            "-o",
            dir.to_str().unwrap(),
            "--resolution",
            "96",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["checks_hold"], true, "{j}");
    let lc = j["lambda_critical"].as_f64().unwrap();
    assert!(lc > 0.49 && lc < 0.5 + 1e-6, "{lc}");
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    let figs: Vec<&str> = j["figures"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap())
        .collect();
    assert!(figs.len() >= 11);
    for f in &figs {
        assert!(dir.join(f).is_file(), "{f}");
        assert!(!f.contains('/'), "relative to the report: {f}");
        assert!(md.contains(&format!("]({f})")), "report.md links {f}");
        assert!(
            html.contains(&format!("src=\"{f}\"")),
            "report.html shows {f}"
        );
    }
    // Every claim is a row with a verdict; the self-checks are met.
    let claims = j["claims"].as_array().unwrap();
    assert!(claims.len() >= 10);
    let verdicts = ["| holds |", "| contradicted |", "| not checkable here |"];
    let rows: usize = verdicts.iter().map(|v| md.matches(v).count()).sum();
    assert_eq!(rows, claims.len());
    for c in claims {
        for key in ["paper", "ours", "note"] {
            assert!(!c[key].as_str().unwrap().is_empty(), "{c}");
        }
    }
    // The paper's eta(1, 0) = 4 e^-2 is reproduced, and lambda_c tends to 1/2, not 0.3.
    let row = |id: &str| claims.iter().find(|c| c["id"] == id).unwrap();
    let eta = row("lambda0-optimum")["values"]["eta_1_0"]
        .as_f64()
        .unwrap();
    assert!((eta - 4.0 * (-2.0f64).exp()).abs() < 1e-12);
    assert_eq!(row("critical-ratio")["verdict"], "contradicted");
    // Each caption names the paper figure it redoes (report.md's figure section).
    let figures = md.split("## Figures").nth(1).unwrap();
    for section in figures.split("\n### ").skip(1) {
        assert!(section.contains("the paper's"), "{section}");
    }
    assert_eq!(figures.matches("\n### ").count(), figs.len());
    assert!(md.contains("| yes |"), "self-checks");
    roxmltree::Document::parse(&html.replace("<!DOCTYPE html>", ""))
        .expect("the HTML is well-formed");
}
