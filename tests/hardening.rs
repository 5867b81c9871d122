//! Classes of failure a hostile user can provoke, each tested as a class: a closed stdout,
//! memory that grows with an input, output groups under errors and kills, outputs over
//! inputs, non-finite results, impossible statistics and messages that stay short.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn bin() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_sweetspot"))
}

fn cmd() -> Command {
    let mut c = Command::new(bin());
    c.env("XDG_RUNTIME_DIR", std::env::temp_dir());
    c
}

fn run(args: &[&str]) -> std::process::Output {
    cmd().args(args).output().unwrap()
}

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A bad-input refusal: exit 2, one line on stderr holding every needle.
fn refused(args: &[&str], needles: &[&str]) -> String {
    let o = run(args);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
    let last = e.lines().last().unwrap_or("").to_string();
    assert!(last.starts_with("error: "), "{args:?}: {e}");
    for n in needles {
        assert!(last.contains(n), "{args:?}: {last:?} lacks {n:?}");
    }
    assert!(!e.contains("panicked"), "{args:?}: {e}");
    last
}

fn files_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

// ---- 1. A closed stdout ends every printing command quietly --------------------------

#[test]
fn closed_stdout_ends_every_printing_command_quietly() {
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("rec.csv");
    let status = run(&[
        "synth",
        "--kappa",
        "0.5",
        "--lambda",
        "0.3",
        "--samples",
        "400",
        "-o",
        rec.to_str().unwrap(),
    ]);
    assert!(status.status.success());
    let cfg = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/dth_granite.toml");
    let commands: Vec<Vec<&str>> = vec![
        vec!["point", "--kappa", "1", "--lambda", "1"],
        vec!["point", "--kappa", "1", "--lambda", "1", "--json"],
        vec!["map", "--kappa", "0.1:10:20", "--lambda", "0:1:5"],
        vec!["curve", "--lambda", "0.1,0.5"],
        vec!["ridge", "--lambda", "0:1:50"],
        vec!["ridge", "--lambda", "0:1:50", "--json"],
        vec!["wob", "--config", cfg],
        vec!["mc", "--config", cfg, "-n", "2000"],
        vec!["mc", "--config", cfg, "-n", "500", "--sobol"],
        vec!["identify", rec.to_str().unwrap(), "--coarse", "8"],
        vec!["adapters"],
        vec!["--help"],
    ];
    for args in &commands {
        let mut child = cmd()
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // Close the reading end before the command prints anything.
        drop(child.stdout.take());
        let out = child.wait_with_output().unwrap();
        let e = stderr(&out);
        assert!(!e.contains("panicked"), "{args:?}: {e}");
        assert!(!e.contains("Broken pipe"), "{args:?}: {e}");
        assert_eq!(out.status.code(), Some(0), "{args:?}: {e}");
    }
}

#[test]
fn no_printing_macro_that_panics_on_a_closed_pipe() {
    // Every line goes through outln!/errln! (src/process.rs); std's print macros panic when
    // the pipe is closed.
    fn scan(dir: &Path, bad: &mut Vec<String>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                scan(&p, bad);
            } else if p.extension().is_some_and(|x| x == "rs") && !p.ends_with("process.rs") {
                let text = std::fs::read_to_string(&p).unwrap();
                for (i, line) in text.lines().enumerate() {
                    let code = line.split("//").next().unwrap_or("");
                    for m in ["println!", "print!(", "eprintln!", "eprint!("] {
                        if code.contains(m) {
                            bad.push(format!("{}:{}: {}", p.display(), i + 1, line.trim()));
                        }
                    }
                }
            }
        }
    }
    let mut bad = Vec::new();
    scan(&Path::new(env!("CARGO_MANIFEST_DIR")).join("src"), &mut bad);
    assert!(bad.is_empty(), "std print macros:\n{}", bad.join("\n"));
}

// ---- 3. Output groups: together or not at all ----------------------------------------

/// The npy's shape from its header.
fn npy_shape(bytes: &[u8]) -> Option<Vec<u64>> {
    let n = u16::from_le_bytes([*bytes.get(8)?, *bytes.get(9)?]) as usize;
    let header = std::str::from_utf8(bytes.get(10..10 + n)?).ok()?;
    let inner = header.split("'shape': (").nth(1)?.split(')').next()?;
    inner
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.parse().ok())
        .collect()
}

/// The group rule: the sidecar exists exactly when the npy does, and then the npy is whole
/// and has the sidecar's shape. Returns whether the pair is there.
fn pair_consistent(npy: &Path) -> bool {
    let json = npy.with_extension("json");
    assert_eq!(
        npy.exists(),
        json.exists(),
        "one of the pair without the other: {}",
        files_in(npy.parent().unwrap()).join(" ")
    );
    if !json.exists() {
        return false;
    }
    let meta: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&json).unwrap()).expect("sidecar is whole JSON");
    let shape: Vec<u64> = meta["shape"]
        .as_array()
        .expect("sidecar has a shape")
        .iter()
        .map(|v| v.as_u64().unwrap())
        .collect();
    let bytes = std::fs::read(npy).unwrap();
    assert_eq!(npy_shape(&bytes).as_deref(), Some(shape.as_slice()));
    let header = 10 + u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    assert_eq!(
        (bytes.len() - header) as u64,
        4 * shape.iter().product::<u64>(),
        "npy is not whole"
    );
    true
}

/// Small deterministic generator for the kill delays (no dependency, seeded by the clock).
fn delays(n: usize, max_ms: u64) -> Vec<u64> {
    let mut x = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos() as u64
        | 1;
    (0..n)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x % max_ms
        })
        .collect()
}

fn big_map(npy: &Path) -> Command {
    let mut c = cmd();
    c.args([
        "map",
        "--kappa",
        "1e-2:1e2:2500:log",
        "--lambda",
        "0:1:2500",
        "--backend",
        "cpu",
        "--data",
        npy.to_str().unwrap(),
    ])
    .stdout(Stdio::null())
    .stderr(Stdio::null());
    c
}

#[test]
fn kill_9_at_random_points_leaves_the_pair_whole_or_absent() {
    // Time one full run to spread the kills over it.
    let dir = tempfile::tempdir().unwrap();
    let npy = dir.path().join("m.npy");
    let t0 = std::time::Instant::now();
    assert!(big_map(&npy).status().unwrap().success());
    let full_ms = t0.elapsed().as_millis() as u64 + 50;
    assert!(pair_consistent(&npy));
    let mut seen = [0usize; 2];
    for d in delays(10, full_ms) {
        let dir = tempfile::tempdir().unwrap();
        let npy = dir.path().join("m.npy");
        let mut child = big_map(&npy).spawn().unwrap();
        std::thread::sleep(std::time::Duration::from_millis(d));
        let _ = child.kill(); // SIGKILL
        let _ = child.wait();
        seen[pair_consistent(&npy) as usize] += 1;
        // Only named temporaries may remain after SIGKILL.
        for f in files_in(dir.path()) {
            assert!(
                f == "m.npy"
                    || f == "m.json"
                    || (f.starts_with(".sweetspot-") && f.ends_with(".tmp")),
                "unexpected file {f}"
            );
        }
    }
    eprintln!(
        "killed runs: {} without the pair, {} with it",
        seen[0], seen[1]
    );
}

#[test]
fn sigterm_removes_the_temporaries_and_leaves_no_half_pair() {
    let dir = tempfile::tempdir().unwrap();
    let npy = dir.path().join("m.npy");
    let t0 = std::time::Instant::now();
    assert!(big_map(&npy).status().unwrap().success());
    let full_ms = t0.elapsed().as_millis() as u64 + 50;
    for d in delays(6, full_ms) {
        let dir = tempfile::tempdir().unwrap();
        let npy = dir.path().join("m.npy");
        let child = big_map(&npy).spawn().unwrap();
        std::thread::sleep(std::time::Duration::from_millis(d));
        let _ = Command::new("kill")
            .args(["-TERM", &child.id().to_string()])
            .status();
        let out = child.wait_with_output().unwrap();
        pair_consistent(&npy);
        let left: Vec<String> = files_in(dir.path())
            .into_iter()
            .filter(|f| f.ends_with(".tmp"))
            .collect();
        assert!(
            left.is_empty(),
            "temporaries left after SIGTERM: {left:?} ({:?})",
            out.status
        );
    }
}

#[test]
fn a_failure_inside_a_group_writes_none_of_it() {
    // The data would be fine, but the image cannot be scaled (eta_rad is 0 at lambda = 0):
    // neither the npy, its sidecar nor the image may appear.
    let dir = tempfile::tempdir().unwrap();
    let p = |f: &str| dir.path().join(f).to_str().unwrap().to_string();
    refused(
        &[
            "map",
            "--quantity",
            "eta_rad",
            "--kappa",
            "0.1:10:50",
            "--lambda",
            "0:0:1",
            "--log-color",
            "-o",
            &p("m.png"),
            "--data",
            &p("m.npy"),
        ],
        &["--log-color"],
    );
    assert_eq!(files_in(dir.path()), Vec::<String>::new());
}

#[test]
fn an_output_over_an_input_is_refused_and_the_input_kept() {
    let dir = tempfile::tempdir().unwrap();
    let p = |f: &str| dir.path().join(f).to_str().unwrap().to_string();
    assert!(run(&[
        "synth",
        "--kappa",
        "0.5",
        "--lambda",
        "0.3",
        "--samples",
        "400",
        "-o",
        &p("rec.csv")
    ])
    .status
    .success());
    let before = std::fs::read(p("rec.csv")).unwrap();
    // The same file under another spelling.
    let other = format!("{}/./rec.csv", dir.path().display());
    refused(
        &["identify", &p("rec.csv"), "--waves", &other],
        &["--waves"],
    );
    assert_eq!(std::fs::read(p("rec.csv")).unwrap(), before);
    // merge --data over one of its tiles.
    for (i, t) in ["1/2", "2/2"].iter().enumerate() {
        let o = run(&[
            "map",
            "--kappa",
            "0.1:10:8",
            "--lambda",
            "0:1:4",
            "--shard",
            t,
            "--data",
            &p(&format!("t{i}.npy")),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let tile = std::fs::read(p("t0.npy")).unwrap();
    refused(
        &["merge", &p("t0.npy"), &p("t1.npy"), "--data", &p("t0.npy")],
        &["--data"],
    );
    assert_eq!(std::fs::read(p("t0.npy")).unwrap(), tile);
    // A pulse CSV given as the output of synth.
    let pulse = format!("csv:{}", p("rec.csv"));
    refused(
        &[
            "synth",
            "--kappa",
            "0.5",
            "--lambda",
            "0.3",
            "--pulse",
            &pulse,
            "-o",
            &p("rec.csv"),
        ],
        &["--output"],
    );
    assert_eq!(std::fs::read(p("rec.csv")).unwrap(), before);
}

// ---- 1. Memory that grows with an input is checked first -----------------------------

fn example(replace: &[(&str, &str)], dir: &Path, name: &str) -> String {
    let mut text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/dth_granite.toml"
    ))
    .unwrap();
    for (a, b) in replace {
        assert!(text.contains(a), "{a}");
        text = text.replace(a, b);
    }
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

#[test]
fn counts_beyond_memory_are_refused_with_both_sizes() {
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("rec.csv");
    let rec = rec.to_str().unwrap();
    assert!(run(&[
        "synth",
        "--kappa",
        "0.5",
        "--lambda",
        "0.3",
        "--samples",
        "400",
        "-o",
        rec
    ])
    .status
    .success());
    let wide = example(&[("2e3:40e3:60", "2e3:40e3:1e11")], dir.path(), "wide.toml");
    let plain = example(&[], dir.path(), "plain.toml");
    for args in [
        vec!["ridge", "--lambda", "0:1:1e11"],
        vec!["map", "--kappa", "0.1:10:1e6", "--lambda", "0:1:1e6"],
        vec!["wob", "--config", &wide],
        vec!["wob", "--config", &wide, "--mc", "1e6"],
        vec![
            "identify",
            rec,
            "--kappa",
            "0.1:10:1e6:log",
            "--lambda",
            "0:1:1e6",
        ],
        vec!["mc", "--config", &plain, "-n", "1e12", "--sobol"],
        vec![
            "mc",
            "--config",
            &plain,
            "-n",
            "1e7",
            "--sobol",
            "--bootstrap",
            "10000",
        ],
    ] {
        let last = refused(&args, &["needs about", "available"]);
        // Both sizes in binary units.
        assert!(last.matches("iB").count() >= 2, "{args:?}: {last}");
    }
    // A count past the largest any option takes names the limit.
    refused(
        &["ridge", "--lambda", "0:1:1e13"],
        &["--lambda", "at most 1e12"],
    );
}

// ---- 2. Every value printed or written is finite, or refused -------------------------

fn point_json(k: &str, l: &str) -> serde_json::Value {
    let o = run(&["point", "--kappa", k, "--lambda", l, "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    serde_json::from_slice(&o.stdout).unwrap()
}

fn f(v: &serde_json::Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} is not a number: {v}"))
}

#[test]
fn extreme_kappa_and_lambda_follow_the_closed_forms_limits() {
    // kappa -> 0: eta = eta_frag -> 4 kappa, f_tmax -> 2 kappa, tau_p -> -ln(kappa (1+lambda)).
    for k in [1e-200f64, 1e-320] {
        let v = point_json(&format!("{k:e}"), "1");
        for key in ["eta", "eta_frag", "eta_rad", "eta_refl", "ft_max", "tau_p"] {
            f(&v, key);
        }
        assert!((f(&v, "eta") / (4.0 * k) - 1.0).abs() < 1e-9);
        assert!((f(&v, "ft_max") / (2.0 * k) - 1.0).abs() < 1e-9);
        assert!((f(&v, "tau_p") / -(2.0 * k).ln() - 1.0).abs() < 1e-9);
        assert_eq!(f(&v, "eta_refl"), 1.0);
    }
    // kappa -> inf: eta -> 4 lambda/(1+lambda)^2, f_tmax -> 2/(1+lambda).
    for (k, l) in [("1.7e308", 1.0f64), ("1e200", 0.25), ("1", 1e308)] {
        let v = point_json(k, &format!("{l:e}"));
        let want = 4.0 * (l / (1.0 + l)) / (1.0 + l);
        assert!((f(&v, "eta") / want - 1.0).abs() < 1e-9, "{k} {l}: {v}");
        assert!((f(&v, "ft_max") * (1.0 + l) / 2.0 - 1.0).abs() < 1e-9);
    }
}

fn npy_values(p: &Path) -> Vec<f32> {
    let bytes = std::fs::read(p).unwrap();
    let header = 10 + u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    bytes[header..]
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect()
}

#[test]
fn maps_at_the_ends_of_the_f64_range_are_finite_on_every_engine() {
    let dir = tempfile::tempdir().unwrap();
    let gpu_required = std::env::var("SWEETSPOT_REQUIRE_GPU").is_ok_and(|v| v == "1");
    for (kappa, eta_of) in [
        // 4 kappa underflows f32: 0 is the nearest f32 (and f32 has nothing smaller).
        ("1e-60:1e-40:64:log", None),
        ("1e300:1.7e308:64:log", Some(())),
    ] {
        for backend in ["cpu", "gpu"] {
            let npy = dir.path().join(format!("{backend}.npy"));
            let o = run(&[
                "map",
                "--kappa",
                kappa,
                "--lambda",
                "0:1:8",
                "--backend",
                backend,
                "--data",
                npy.to_str().unwrap(),
            ]);
            if backend == "gpu" && !o.status.success() && !gpu_required {
                eprintln!("skipped: no GPU adapter ({})", stderr(&o));
                continue;
            }
            assert!(o.status.success(), "{kappa} {backend}: {}", stderr(&o));
            let e = stderr(&o);
            assert!(!e.contains("min inf") && !e.contains("NaN"), "{e}");
            let v = npy_values(&npy);
            assert_eq!(v.len(), 64 * 8);
            for (i, &x) in v.iter().enumerate() {
                assert!(x.is_finite(), "{kappa} {backend}: value {i} is {x}");
                let l = (i / 64) as f64 / 7.0;
                match eta_of {
                    None => assert!(x.abs() < 1e-38, "{x}"),
                    Some(()) => {
                        let want = 4.0 * l / ((1.0 + l) * (1.0 + l));
                        assert!(
                            (x as f64 - want).abs() <= 1e-6,
                            "{kappa} {backend} {i}: {x} vs {want}"
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn overflowing_drilling_inputs_are_refused_with_the_key() {
    let dir = tempfile::tempdir().unwrap();
    // K = K_ref (wob/wob_ref)^700 underflows to 0 at the bottom of the range and overflows at
    // the top: refused, not NaN or 0.
    let steep = example(
        &[("exponent = 0.7", "exponent = 700")],
        dir.path(),
        "steep.toml",
    );
    refused(
        &["wob", "--config", &steep],
        &["[interface]", "wob = ", "K = "],
    );
    // A lognormal whose draws overflow: refused where it is read, with the key.
    let wild = example(&[("sigma = 0.25", "sigma = 800")], dir.path(), "wild.toml");
    for args in [
        vec!["mc", "--config", &wild, "-n", "1000"],
        vec!["wob", "--config", &wild],
    ] {
        refused(&args, &["rock.specific_energy", "sigma", "at most"]);
    }
    let wide = example(
        &[("mean = 60e9, std = 6e9", "mean = 60e9, std = 1e300")],
        dir.path(),
        "wide.toml",
    );
    refused(
        &["mc", "--config", &wide, "-n", "1000"],
        &["rock.modulus", "std"],
    );
}

// ---- 4. Statistics that cannot be impossible -----------------------------------------

#[test]
fn sobol_indices_of_an_output_that_does_not_vary_are_undefined() {
    // Only the specific energy is uncertain, and eta does not depend on it: the variance
    // of eta is exactly zero, so no index exists.
    let dir = tempfile::tempdir().unwrap();
    let flat = example(
        &[
            (
                "impact_velocity = { dist = \"normal\", mean = 9.0, std = 0.3 }",
                "impact_velocity = 9.0",
            ),
            (
                "modulus = { dist = \"normal\", mean = 60e9, std = 6e9 }",
                "modulus = 60e9",
            ),
            (
                "density = { dist = \"triangular\", lo = 2600.0, mode = 2650.0, hi = 2700.0 }",
                "density = 2650.0",
            ),
        ],
        dir.path(),
        "flat.toml",
    );
    let o = run(&["mc", "--config", &flat, "-n", "2000", "--sobol", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("undefined"), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v["undefined"].is_string(), "{v}");
    for i in v["inputs"].as_array().unwrap() {
        assert!(i["first"].is_null() && i["total"].is_null(), "{i}");
        assert!(i["undefined"].is_string());
    }
}

// ---- 5. Signals of trouble in data ---------------------------------------------------

#[test]
fn flipped_records_and_fits_on_the_box_edge_say_so() {
    let dir = tempfile::tempdir().unwrap();
    let p = |f: &str| dir.path().join(f).to_str().unwrap().to_string();
    assert!(run(&[
        "synth",
        "--kappa",
        "0.5",
        "--lambda",
        "0.3",
        "--samples",
        "600",
        "-o",
        &p("rec.csv")
    ])
    .status
    .success());
    // The true kappa 0.5 lies above this box: the fit ends on its high edge.
    let o = run(&[
        "identify",
        &p("rec.csv"),
        "--kappa",
        "0.01:0.1:64:log",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("edge of its search box"),
        "{}",
        stderr(&o)
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(
        v["at_box_edge"]
            .as_array()
            .unwrap()
            .iter()
            .any(|e| e == "kappa high"),
        "{v}"
    );
    // Inside the default box: no edge.
    let o = run(&["identify", &p("rec.csv"), "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["at_box_edge"], serde_json::json!([]), "{v}");
    // The same record with both forces negated (tension positive): a warning says so.
    let text = std::fs::read_to_string(p("rec.csv")).unwrap();
    let flipped: String = text
        .lines()
        .map(|l| match l.split(',').collect::<Vec<_>>()[..] {
            [t, fi, fr] if t.parse::<f64>().is_ok() => format!(
                "{t},{},{}\n",
                -fi.parse::<f64>().unwrap(),
                -fr.parse::<f64>().unwrap()
            ),
            _ => format!("{l}\n"),
        })
        .collect();
    std::fs::write(p("flip.csv"), flipped).unwrap();
    let o = run(&["identify", &p("flip.csv"), "--json"]);
    assert!(stderr(&o).contains("sign looks flipped"), "{}", stderr(&o));
    // A pulse CSV in tension is refused where it is read.
    std::fs::write(p("pulse.csv"), "t,f\n0,0\n1,2\n2,0\n").unwrap();
    let spec = format!("csv:{}", p("pulse.csv"));
    refused(
        &["point", "--kappa", "1", "--lambda", "0.5", "--pulse", &spec],
        &["flipped"],
    );
}

// ---- 6. Small things -----------------------------------------------------------------

#[test]
fn messages_stay_short_and_small_options_behave() {
    // Numbers in messages are short: no line of hundreds of digits.
    for args in [
        vec!["map", "--kappa", "1e-320:1e-300:4:log", "--lambda", "0:1:2"],
        vec!["map", "--kappa", "1e300:1.7e308:4:log", "--lambda", "0:1:2"],
        vec!["point", "--kappa", "1e-320", "--lambda", "-1e-300"],
        vec!["ridge", "--kappa-max", "1e300"],
    ] {
        let o = run(&args);
        for line in stderr(&o).lines() {
            assert!(line.len() < 240, "{args:?}: {} chars: {line}", line.len());
        }
    }
    let long = "x".repeat(5000);
    let o = run(&["map", "--kappa", &long, "--lambda", "0:1:2"]);
    assert!(stderr(&o).len() < 400, "{}", stderr(&o).len());
    // A count in a range may be written 1e2.
    let o = run(&[
        "map",
        "--kappa",
        "0.1:10:1e2",
        "--lambda",
        "0:1:3",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // --steps where the closed form runs: warned.
    let o = run(&["point", "--kappa", "1", "--lambda", "1", "--steps", "400"]);
    assert!(o.status.success());
    assert!(
        stderr(&o).contains("--steps has no effect"),
        "{}",
        stderr(&o)
    );
    // An unknown WGPU_BACKEND is named.
    let o = cmd()
        .args(["adapters"])
        .env("WGPU_BACKEND", "vulcan")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("WGPU_BACKEND vulcan"), "{}", stderr(&o));
    // mc takes --adapter like the other GPU commands.
    let cfg = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/dth_granite.toml");
    let o = run(&[
        "mc",
        "--config",
        cfg,
        "-n",
        "1000",
        "--backend",
        "cpu",
        "--adapter",
        "x",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = cmd()
        .args([
            "mc",
            "--config",
            cfg,
            "-n",
            "1000",
            "--backend",
            "gpu",
            "--adapter",
            "no-such-adapter",
        ])
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("--adapter no-such-adapter"),
        "{}",
        stderr(&o)
    );
}

// ---- 2b. Monte Carlo's vector lanes and the GPU's f32 solver at the extremes ---------

#[test]
fn monte_carlo_lanes_at_extreme_kappa_are_the_scalar_closed_form() {
    use sweetspot::engine::cpu::closed_form_objective_batch;
    use sweetspot::model::{closed_form, Objective};
    // Draws of kappa and lambda over the whole f64 range (the lanes hold a and 1+lambda
    // within 1e-150..1e150; beyond, the scalar kappa -> 0 and kappa -> inf forms).
    let kappas = [
        1e-320, 1e-300, 1e-200, 1e-151, 1e-3, 1.0, 1e151, 1e200, 1e300, 1.7e308,
    ];
    let lambdas = [0.0, 0.3, 1.0, 1e160, 1e308];
    let (mut k, mut l) = (Vec::new(), Vec::new());
    for &a in &kappas {
        for &b in &lambdas {
            k.push(a);
            l.push(b);
        }
    }
    for objective in Objective::ALL {
        let mut out = vec![f64::NAN; k.len()];
        closed_form_objective_batch(objective, &k, &l, &mut out);
        for i in 0..k.len() {
            let c = closed_form(k[i], l[i]);
            let want = objective.of(&c);
            assert!(
                out[i].is_finite(),
                "{objective:?} kappa {} lambda {}",
                k[i],
                l[i]
            );
            assert!((0.0..=1.0).contains(&out[i]));
            // The lanes agree with the scalar form to a few ulps where both hold; the two
            // are the same function beyond.
            assert!(
                (out[i] - want).abs() <= 1e-13 * want.abs().max(1e-300),
                "{objective:?} kappa {} lambda {}: {} vs {}",
                k[i],
                l[i],
                out[i],
                want
            );
        }
    }
    // The limits themselves (docs/model.md §4.1): eta -> 4 kappa as kappa -> 0 and
    // 4 lambda/(1+lambda)^2 as kappa -> inf.
    let mut out = [0.0; 2];
    closed_form_objective_batch(Objective::Eta, &[1e-200, 1e300], &[1.0, 1.0], &mut out);
    assert!((out[0] / 4e-200 - 1.0).abs() < 1e-9, "{}", out[0]);
    assert!((out[1] - 1.0).abs() < 1e-9, "{}", out[1]);
}

#[test]
fn stiffness_laws_whose_draws_overflow_are_refused_before_sampling() {
    // exponent lognormal (median 0.7, sigma 20): draws up to ~1e55, so K = 4e9 (wob/8e3)^p
    // is inf for some at any WOB above wob_ref and 0 for some below it. Decided from the
    // supports: exit 2, one line naming the key, no sample drawn.
    let dir = tempfile::tempdir().unwrap();
    let cfg = example(
        &[(
            "exponent = 0.7",
            "exponent = { dist = \"lognormal\", median = 0.7, sigma = 20 }",
        )],
        dir.path(),
        "x.toml",
    );
    let key = "interface.exponent";
    refused(
        &["mc", "--config", &cfg, "--wob", "2e4", "-n", "64"],
        &[key, "must stay below"],
    );
    refused(
        &["mc", "--config", &cfg, "--wob", "2e3", "-n", "64"],
        &[key, "K reaches 0"],
    );
    refused(
        &["mc", "--config", &cfg, "--at", "sweet-spot", "-n", "64"],
        &[key],
    );
    // wob refuses it on its nominal curve already (the lognormal's mean exponent is e^200).
    refused(
        &["wob", "--config", &cfg, "--mc", "64"],
        &["interface", "K "],
    );
    // At wob_ref the law is stiffness_ref for every draw: the run goes, nothing non-finite.
    let o = run(&["mc", "--config", &cfg, "-n", "256", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["nonfinite"], 0);
}

#[test]
fn monte_carlo_figures_say_how_many_samples_were_left_out() {
    // kappa overflows f64 for every draw (stiffness_ref 1e308: not a distribution, counted
    // rather than refused): the histogram's title says the samples were left out.
    let dir = tempfile::tempdir().unwrap();
    let cfg = example(
        &[("stiffness_ref = 4e9", "stiffness_ref = 1e308")],
        dir.path(),
        "x.toml",
    );
    let svg = dir.path().join("h.svg");
    let o = run(&[
        "mc",
        "--config",
        &cfg,
        "-n",
        "512",
        "-o",
        svg.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(
        text.contains("512 non-finite left out"),
        "title lacks the count"
    );
}

#[test]
fn monte_carlo_draws_of_extreme_kappa_are_finite_or_counted() {
    // The stiffness law scaled so that every draw has kappa near 1e-200: the run's eta is
    // the closed form's limit. Scaled so that kappa overflows f64: every sample is counted
    // as non-finite and said so, none averaged into a statistic.
    let dir = tempfile::tempdir().unwrap();
    for stiffness in ["4e-191", "1e308"] {
        let cfg = example(
            &[(
                "stiffness_ref = 4e9",
                &format!("stiffness_ref = {stiffness}"),
            )],
            dir.path(),
            "x.toml",
        );
        let o = run(&["mc", "--config", &cfg, "-n", "4096", "--json"]);
        let e = stderr(&o);
        assert!(o.status.success(), "{e}");
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let text = v.to_string();
        if stiffness == "1e308" {
            assert_eq!(v["nonfinite"], 4096, "{text}");
            assert!(
                e.contains("4096 of 4096 samples gave a non-finite output"),
                "{e}"
            );
            continue;
        }
        assert!(!text.contains("null"), "{text}");
        assert_eq!(v["nonfinite"], 0, "{text}");
        let mean = v["eta"]["mean"].as_f64().unwrap_or(f64::NAN);
        let kmean = v["kappa"]["mean"].as_f64().unwrap_or(f64::NAN);
        assert!(kmean > 0.0 && kmean < 1e-190, "{text}");
        // eta = 4 kappa (1 + O(kappa ln kappa)) sample by sample, so their means too.
        assert!((mean / (4.0 * kmean) - 1.0).abs() < 1e-6, "{mean} {kmean}");
    }
}

#[test]
fn gpu_time_stepped_maps_outside_f32_run_on_the_cpu() {
    let dir = tempfile::tempdir().unwrap();
    let gpu_required = std::env::var("SWEETSPOT_REQUIRE_GPU").is_ok_and(|v| v == "1");
    // The f32 solver's range is kappa and gamma kappa within 1e-12..1e12 (engine::gpu): a
    // soft interface's forces (of order kappa) or a stiff one's penetrations (1/kappa)
    // beyond it leave f32. Such maps run on the CPU, with a note, and equal its values.
    // (gamma above 1e16 is rigid unloading to f64 precision and runs as inf.)
    for (kappa, gamma) in [
        ("1e-60:1e-40:16:log", "3"),
        ("1e13:1e15:16:log", "3"),
        ("1e-2:1:16", "1e14"),
    ] {
        let mut values = Vec::new();
        for backend in ["cpu", "gpu"] {
            let npy = dir.path().join(format!("{backend}.npy"));
            let o = run(&[
                "map",
                "--kappa",
                kappa,
                "--lambda",
                "0:1:4",
                "--gamma",
                gamma,
                "--backend",
                backend,
                "--data",
                npy.to_str().unwrap(),
            ]);
            let e = stderr(&o);
            if backend == "gpu" && !o.status.success() && !gpu_required {
                eprintln!("skipped: no GPU adapter ({e})");
                continue;
            }
            assert!(o.status.success(), "{kappa} {backend}: {e}");
            if backend == "gpu" {
                assert!(e.contains("runs on the CPU"), "{kappa}: {e}");
            }
            let v = npy_values(&npy);
            assert!(v.iter().all(|x| x.is_finite()), "{kappa} {backend}");
            values.push(v);
        }
        if values.len() == 2 {
            assert_eq!(values[0], values[1], "{kappa}");
        }
    }
}

// ---- 1b. synth's sample count is a count, checked against memory ---------------------

#[test]
fn synth_samples_accept_counts_and_the_memory_check_decides() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r.csv");
    let out = out.to_str().unwrap();
    let base = ["synth", "--kappa", "1", "--lambda", "0.3", "-o", out];
    // 1e12 samples (as -n takes them) need about 64 TB: refused with both sizes, no file.
    let mut args = base.to_vec();
    args.extend(["--samples", "1e12"]);
    let last = refused(
        &args,
        &["--samples 1000000000000", "needs about", "available"],
    );
    assert!(last.matches("iB").count() >= 2, "{last}");
    assert!(!Path::new(out).exists());
    // Bad counts name the flag; 3e3 is a count.
    for bad in ["0", "15", "1.5", "-3", "nan", "inf", "", "1e13"] {
        let mut args = base.to_vec();
        args.extend(["--samples", bad]);
        refused(&args, &["--samples"]);
    }
    let mut args = base.to_vec();
    args.extend(["--samples", "3e3"]);
    let o = run(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(out).unwrap();
    assert_eq!(text.lines().count(), 3001);
}

// ---- 3b. Bits of every length: short ones converge to the mass-less link --------------

#[test]
fn short_bits_converge_to_the_mass_less_link_for_every_gamma() {
    use sweetspot::model::reflections::{
        short_bit_limit, short_bit_threshold, steps_per_trip, StopReason, TAU_B_SHORT,
    };
    use sweetspot::model::{reflections, BitRing, Law, Stop};
    let mut ring = BitRing::new();
    let settled = Stop::Settled(1e-6);
    for gamma in [1.0, 3.0, f64::INFINITY] {
        // The hammer's rebound error against the link at tau_b = 0.2 and 0.05, per kappa.
        let (mut far, mut near) = (Vec::new(), Vec::new());
        for kappa in [0.3, 1.0, 3.0] {
            let law = Law {
                kappa,
                lambda: 0.3,
                gamma,
            };
            let what = format!("kappa {kappa} gamma {gamma}");
            let lim = short_bit_limit(&law, 1e-6);
            // The link keeps nothing: the rock's share and the hammer's make the whole, and
            // the dissipated part is the interface's loop (docs/model.md §3) at the peak force.
            assert!(
                (lim.eta_total + lim.rebound - 1.0).abs() < 1e-9,
                "{what}: {lim:?}"
            );
            assert_eq!(lim.residual, 0.0);
            let loop_area = lim.ft_max * lim.ft_max / kappa * (1.0 - 1.0 / gamma);
            assert!((lim.eta_frag - loop_area).abs() < 1e-9, "{what}: {lim:?}");
            // Below the threshold the limit itself, for any round trip, at no cost.
            let below = short_bit_threshold(gamma);
            for tau_b in [1e-12, 1e-6, 0.5 * TAU_B_SHORT, 0.9 * below] {
                let r = reflections(&law, tau_b, steps_per_trip(tau_b, None), settled, &mut ring);
                assert_eq!(r.stop, StopReason::ShortBitLimit, "{what} {tau_b}");
                assert_eq!(r.eta_total, lim.eta_total, "{what} {tau_b}");
                assert_eq!(r.steps, 0);
            }
            // Above it the time-stepped runs settle, balance their energy, and never give
            // the rock more than the link delivers.
            for (tau_b, errs) in [(0.2, &mut far), (0.05, &mut near)] {
                let r = reflections(&law, tau_b, steps_per_trip(tau_b, None), settled, &mut ring);
                assert_eq!(r.stop, StopReason::Settled, "{what} {tau_b}: {r:?}");
                let sum = r.eta_total + r.rebound + r.residual + r.defect;
                assert!((sum - 1.0).abs() < 1e-9, "{what} {tau_b}: {r:?}");
                assert!(r.eta_total <= lim.eta_total + 1e-5, "{what} {tau_b}: {r:?}");
                errs.push((r.rebound - lim.rebound).abs());
            }
        }
        // As the bit gets lighter (mass tau_b/2) the hammer's rebound approaches the link's:
        // on average over kappa, and within a few percent of the impact energy at 0.05 for
        // finite gamma (whose elastic interface lets the bit ring, docs/model.md §8), within
        // 1e-5 for rigid unloading.
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        assert!(mean(&near) < mean(&far), "gamma {gamma}: {far:?} {near:?}");
        let bound = if gamma.is_finite() { 0.03 } else { 1e-5 };
        assert!(near.iter().all(|&e| e < bound), "gamma {gamma}: {near:?}");
    }
}
