//! The command line's engine choice: --backend auto|gpu|cpu, --adapter, WGPU_BACKEND and
//! WGPU_ADAPTER_NAME, and `adapters --json`.
//!
//! `WGPU_BACKEND=metal` leaves wgpu no backend on this platform (the build has Vulkan and GL
//! only), which is how "no adapter" is produced on a machine that has one.

use assert_cmd::Command;
use predicates::prelude::PredicateBooleanExt;
use predicates::str::contains;

fn sweetspot() -> Command {
    let mut c = Command::cargo_bin("sweetspot").unwrap();
    c.env_remove("WGPU_BACKEND").env_remove("WGPU_ADAPTER_NAME");
    c
}

const SMALL: [&str; 4] = ["--kappa", "1e-2:1e2:16:log", "--lambda", "0:1:8"];

#[test]
fn gpu_without_adapter_is_an_error_that_says_how_to_get_one() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("m.png");
    sweetspot()
        .env("WGPU_BACKEND", "metal")
        .arg("map")
        .args(SMALL)
        .args(["--backend", "gpu", "-o"])
        .arg(&png)
        .assert()
        .code(1)
        .stderr(contains("--backend gpu").and(contains("mesa-vulkan-drivers")));
    assert!(!png.exists(), "no output file on failure");
}

#[test]
fn auto_without_gpu_falls_back_to_cpu_and_says_why() {
    // One thread: 2048 x 2048 cases is above the small-job limit of 2.5 million per thread,
    // so auto looks for a GPU (and finds none on the Metal backend here).
    sweetspot()
        .env("WGPU_BACKEND", "metal")
        .env("RAYON_NUM_THREADS", "1")
        .arg("map")
        .args(["--kappa", "1e-2:1e2:2048:log", "--lambda", "0:1:2048"])
        .assert()
        .success()
        .stderr(contains("engine: cpu").and(contains("no GPU adapter")));
}

#[test]
fn auto_takes_the_cpu_for_a_small_job_without_looking_for_a_gpu() {
    sweetspot()
        .env("RAYON_NUM_THREADS", "1")
        .arg("map")
        .args(SMALL)
        .assert()
        .success()
        .stderr(contains("engine: cpu").and(contains("small job")));
    // An explicit backend is kept whatever the size.
    sweetspot()
        .env("WGPU_BACKEND", "metal")
        .arg("map")
        .args(SMALL)
        .args(["--backend", "gpu"])
        .assert()
        .code(1);
}

#[test]
fn unknown_adapter_name_is_an_error_naming_its_source() {
    sweetspot()
        .arg("map")
        .args(SMALL)
        .args(["--adapter", "no-such-adapter-0x5eed"])
        .assert()
        .code(1)
        .stderr(contains("--adapter no-such-adapter-0x5eed"));
    sweetspot()
        .env("WGPU_ADAPTER_NAME", "no-such-adapter-0x5eed")
        .arg("ridge")
        .args(["--lambda", "0:1:3"])
        .assert()
        .code(1)
        .stderr(contains("WGPU_ADAPTER_NAME no-such-adapter-0x5eed"));
}

#[test]
fn cpu_backend_ignores_adapters() {
    sweetspot()
        .env("WGPU_BACKEND", "metal")
        .arg("map")
        .args(SMALL)
        .args(["--backend", "cpu"])
        .assert()
        .success()
        .stderr(contains("engine: cpu"));
}

/// The first adapter's name, or None (skip) where there is none and none is required.
fn first_adapter() -> Option<String> {
    let out = sweetspot().args(["adapters", "--json"]).output().unwrap();
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    let list = v["adapters"].as_array().expect("adapters array");
    for a in list {
        for key in [
            "name",
            "backend",
            "device_type",
            "driver",
            "shader_f64",
            "timestamp_query",
        ] {
            assert!(!a[key].is_null(), "adapter without {key}: {a}");
        }
        assert!(
            a["limits"]["max_storage_buffer_binding_size"]
                .as_u64()
                .unwrap()
                > 0
        );
    }
    match list.first() {
        Some(a) => Some(a["name"].as_str().unwrap().to_string()),
        None if std::env::var("SWEETSPOT_REQUIRE_GPU").is_ok_and(|v| v == "1") => {
            panic!("SWEETSPOT_REQUIRE_GPU=1 but `sweetspot adapters` lists none")
        }
        None => {
            eprintln!("skipped: no GPU adapter");
            None
        }
    }
}

#[test]
fn named_adapter_is_taken_and_ridge_agrees_with_cpu() {
    let Some(name) = first_adapter() else { return };
    // Any unique part of the name, in another case, selects it (also under auto).
    let part = name.split_whitespace().next().unwrap().to_uppercase();
    let ridge = |backend: &str, adapter: Option<&str>| -> serde_json::Value {
        let mut c = sweetspot();
        c.args([
            "ridge",
            "--lambda",
            "0:0.4:5",
            "--json",
            "--backend",
            backend,
        ]);
        if let Some(a) = adapter {
            c.args(["--adapter", a]);
        }
        let out = c.output().unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        if adapter.is_some() {
            let err = String::from_utf8_lossy(&out.stderr).to_string();
            assert!(err.contains("engine: gpu") && err.contains(&name), "{err}");
        }
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let g = ridge("auto", Some(&part));
    let c = ridge("cpu", None);
    // The coarse scan only brackets the optimum; the refinement is f64 on the model, so
    // both engines land on the same maximiser to the refinement's tolerance (1e-6).
    for (a, b) in g["rows"]
        .as_array()
        .unwrap()
        .iter()
        .zip(c["rows"].as_array().unwrap())
    {
        let (ka, kb) = (
            a["kappa_opt"].as_f64().unwrap(),
            b["kappa_opt"].as_f64().unwrap(),
        );
        assert!((ka / kb - 1.0).abs() < 2e-6, "{a} vs {b}");
    }
}

#[test]
fn map_on_gpu_writes_png_and_npy() {
    let Some(_) = first_adapter() else { return };
    let dir = tempfile::tempdir().unwrap();
    let (png, npy) = (dir.path().join("m.png"), dir.path().join("m.npy"));
    sweetspot()
        .args(["map", "--bare"])
        .args([
            "--kappa",
            "1e-2:1e2:300:log",
            "--lambda",
            "0:1:70",
            "--backend",
            "gpu",
            "-o",
        ])
        .arg(&png)
        .arg("--data")
        .arg(&npy)
        .assert()
        .success()
        .stderr(contains("engine: gpu"));
    let img = image::open(&png).unwrap();
    assert_eq!((img.width(), img.height()), (300, 70));
    assert!(npy.exists());
}

/// The f32 values of a map's .npy file.
fn npy_values(path: &std::path::Path) -> Vec<f32> {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(&bytes[..6], b"\x93NUMPY");
    let hlen = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    bytes[10 + hlen..]
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
        .collect()
}

#[test]
fn transient_map_on_gpu_matches_the_cpu_engine() {
    let Some(_) = first_adapter() else { return };
    let dir = tempfile::tempdir().unwrap();
    let run = |backend: &str| {
        let (png, npy) = (
            dir.path().join(format!("{backend}.png")),
            dir.path().join(format!("{backend}.npy")),
        );
        let assert = sweetspot()
            .args([
                "map",
                "--bare",
                "--kappa",
                "1e-1:1e2:24:log",
                "--lambda",
                "0:1:5",
            ])
            .args([
                "--solver",
                "transient",
                "--pulse",
                "halfsine:2",
                "--gamma",
                "3",
            ])
            .args(["--backend", backend, "-o"])
            .arg(&png)
            .arg("--data")
            .arg(&npy)
            .assert()
            .success()
            .stderr(contains(format!("engine: {backend}")));
        let out = assert.get_output();
        let stderr = String::from_utf8_lossy(&out.stderr);
        let note =
            "the GPU's f32 kernel holds eta and ft_max to 1e-5 by step doubling (1e-6 asked)";
        assert_eq!(stderr.contains(note), backend == "gpu", "{stderr}");
        let meta: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(npy.with_extension("json")).unwrap())
                .unwrap();
        (npy_values(&npy), meta["accuracy"].as_f64())
    };
    let ((g, ga), (c, ca)) = (run("gpu"), run("cpu"));
    // The accuracy each engine's step doubling held, stated in the map's metadata.
    assert_eq!((ga, ca), (Some(1e-5), Some(1e-6)));
    assert_eq!(g.len(), 24 * 5);
    // Each within its accuracy of the exact values (relative above 1e-2).
    for (i, (a, b)) in g.iter().zip(&c).enumerate() {
        let d = (a - b).abs() as f64 / (b.abs() as f64).max(1e-2);
        assert!(d < 1.2e-5, "case {i}: gpu {a} cpu {b}");
    }
}

#[test]
fn multiple_reflections_on_gpu_are_an_error_naming_the_cpu_backend() {
    let Some(_) = first_adapter() else { return };
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("m.png");
    let out = sweetspot()
        .args(["map", "--kappa", "1e-1:1e1:4:log", "--lambda", "0:1:3"])
        .args(["--bit-length", "3", "--backend", "gpu", "-o"])
        .arg(&png)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    assert!(
        err.contains("--backend cpu") && err.contains("--bit-length"),
        "{err}"
    );
    assert!(!png.exists());
}

/// A map over a swept pulse parameter on the time-stepped solver runs on the GPU engine
/// (each row on its own wave) and names it; its values are the CPU engine's within the
/// time-stepped kernel's bound, 1e-4 absolute (shaders/transient.wgsl).
#[test]
fn swept_pulse_map_runs_on_gpu_and_matches_the_cpu_engine() {
    let Some(_) = first_adapter() else { return };
    let dir = tempfile::tempdir().unwrap();
    let run = |backend: &str| {
        let npy = dir.path().join(format!("{backend}.npy"));
        sweetspot()
            .args(["map", "--kappa", "1e-2:1e2:24:log", "--lambda", "0.3"])
            .args(["--pulse", "rect:0.5:4:6", "--solver", "transient"])
            .args(["--backend", backend, "--data"])
            .arg(&npy)
            .assert()
            .success()
            .stderr(contains(format!("engine: {backend}")).and(contains("no GPU kernel").not()));
        npy_values(&npy)
    };
    let (g, c) = (run("gpu"), run("cpu"));
    // auto looks for a GPU for it (none on the Metal backend here) instead of refusing.
    sweetspot()
        .env("WGPU_BACKEND", "metal")
        .args(["map", "--kappa", "1e-2:1e2:24:log", "--lambda", "0.3"])
        .args(["--pulse", "rect:0.5:4:6", "--solver", "transient"])
        .assert()
        .success()
        .stderr(
            contains("engine: cpu")
                .and(contains("no GPU adapter"))
                .and(contains("no GPU kernel").not()),
        );
    assert_eq!(g.len(), 24 * 6);
    for (i, (a, b)) in g.iter().zip(&c).enumerate() {
        assert!((a - b).abs() < 1e-4, "case {i}: gpu {a} cpu {b}");
    }
}
