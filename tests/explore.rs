//! `sweetspot explore` through its HTTP API, on loopback: status codes, bad parameters, the
//! Host check, cancellation by a newer request, a burst of concurrent requests, exports, and
//! the command's own errors (a port in use).

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use sweetspot::model::closed_form;

const BIN: &str = env!("CARGO_BIN_EXE_sweetspot");

/// A running explorer, stopped when dropped.
struct Server {
    child: Child,
    port: u16,
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn start(extra: &[&str]) -> Server {
    let mut child = Command::new(BIN)
        .args(["explore", "--port", "0"])
        .args(extra)
        .env("XDG_RUNTIME_DIR", std::env::temp_dir())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("start explore");
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let port = line
        .split("http://127.0.0.1:")
        .nth(1)
        .and_then(|r| r.split('/').next())
        .and_then(|p| p.parse().ok())
        .unwrap_or_else(|| panic!("no URL in {line:?}"));
    Server { child, port }
}

struct Resp {
    status: u16,
    headers: String,
    body: Vec<u8>,
}

impl Resp {
    fn text(&self) -> String {
        String::from_utf8_lossy(&self.body).into_owned()
    }

    fn json(&self) -> serde_json::Value {
        serde_json::from_slice(&self.body).unwrap_or_else(|e| panic!("{e}: {}", self.text()))
    }

    fn header(&self, name: &str) -> Option<String> {
        self.headers.lines().find_map(|l| {
            let (k, v) = l.split_once(':')?;
            k.eq_ignore_ascii_case(name).then(|| v.trim().to_string())
        })
    }
}

/// One request with `host` as the Host header (None: no Host header, HTTP/1.0).
fn raw(port: u16, method: &str, path: &str, host: Option<&str>) -> Resp {
    let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(120))).unwrap();
    let req = match host {
        Some(h) => format!("{method} {path} HTTP/1.1\r\nHost: {h}\r\nConnection: close\r\n\r\n"),
        None => format!("{method} {path} HTTP/1.0\r\n\r\n"),
    };
    s.write_all(req.as_bytes()).unwrap();
    let mut buf = Vec::new();
    s.read_to_end(&mut buf).unwrap();
    let split = buf
        .windows(4)
        .position(|w| w == b"\r\n\r\n")
        .expect("header end");
    let headers = String::from_utf8_lossy(&buf[..split]).into_owned();
    let status = headers[9..12].parse().unwrap();
    let mut body = buf[split + 4..].to_vec();
    if headers
        .to_ascii_lowercase()
        .contains("transfer-encoding: chunked")
    {
        body = unchunk(&body);
    }
    Resp {
        status,
        headers,
        body,
    }
}

fn unchunk(mut b: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    loop {
        let eol = b.windows(2).position(|w| w == b"\r\n").unwrap();
        let n = usize::from_str_radix(std::str::from_utf8(&b[..eol]).unwrap().trim(), 16).unwrap();
        if n == 0 {
            return out;
        }
        out.extend_from_slice(&b[eol + 2..eol + 2 + n]);
        b = &b[eol + 2 + n + 2..];
    }
}

fn get(port: u16, path: &str) -> Resp {
    raw(port, "GET", path, Some(&format!("127.0.0.1:{port}")))
}

fn f32s(b: &[u8]) -> Vec<f32> {
    b.chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect()
}

#[test]
fn serves_the_page_and_answers_unknown_paths_with_404() {
    let s = start(&[]);
    let page = get(s.port, "/");
    assert_eq!(page.status, 200);
    assert!(page.text().contains("app.js"));
    assert!(page
        .header("Content-Type")
        .unwrap()
        .starts_with("text/html"));
    for asset in ["/app.js", "/app.css"] {
        let r = get(s.port, asset);
        assert_eq!(r.status, 200, "{asset}");
        assert!(r.body.len() > 1000);
    }
    let r = get(s.port, "/etc/passwd");
    assert_eq!(r.status, 404);
    assert!(r.json()["error"].as_str().unwrap().contains("/etc/passwd"));
    let r = raw(
        s.port,
        "POST",
        "/api/map",
        Some(&format!("localhost:{}", s.port)),
    );
    assert_eq!(r.status, 405);
}

#[test]
fn the_map_is_the_closed_form_on_the_axes_points() {
    let s = start(&[]);
    let r = get(
        s.port,
        "/api/map?kappa=0.5:8:5:log&lambda=0:2:3&quantity=eta",
    );
    assert_eq!(r.status, 200, "{}", r.text());
    assert_eq!(r.header("X-Shape").as_deref(), Some("3 5"));
    let v = f32s(&r.body);
    assert_eq!(v.len(), 15);
    for (i, lambda) in [0.0, 1.0, 2.0].into_iter().enumerate() {
        for j in 0..5 {
            // Log axis: 0.5 * 16^(j/4), so kappa = 0.5, 1, 2, 4, 8.
            let kappa = 0.5 * 2f64.powi(j as i32);
            let want = closed_form(kappa, lambda).eta;
            let got = v[i * 5 + j] as f64;
            assert!(
                (got - want).abs() <= 1e-6 * want.abs() + 1e-7,
                "{kappa} {lambda}"
            );
        }
    }
    // lambda = 0: nothing radiates, all delivered energy is dissipated in the interface.
    let r = get(
        s.port,
        "/api/map?kappa=0.5:8:5:log&lambda=0:2:3&quantity=eta_rad",
    );
    assert!(f32s(&r.body)[..5].iter().all(|&x| x == 0.0));
}

#[test]
fn the_image_is_each_values_colour_index_on_the_maps_scale() {
    let s = start(&[]);
    for view in [
        "kappa=0.01:100:97:log&lambda=0:1:61&quantity=eta",
        "kappa=0.01:100:97:log&lambda=0.01:1:61:log&quantity=ft_max&log_color=1",
        "kappa=0.1:10:40&lambda=0:1:30&quantity=eta&range=0.5:0.7",
    ] {
        let map = get(s.port, &format!("/api/map?{view}"));
        let img = get(s.port, &format!("/api/image?{view}"));
        assert_eq!(img.status, 200, "{view}: {}", img.text());
        for h in ["X-Shape", "X-Scale", "X-Range", "X-Engine", "X-Solver"] {
            assert_eq!(img.header(h), map.header(h), "{view}: {h}");
        }
        assert_eq!(img.header("X-Nan").as_deref(), Some("0"));
        assert!(img
            .header("Server-Timing")
            .unwrap()
            .contains("compute;dur="));
        let v = f32s(&map.body);
        assert_eq!(img.body.len(), v.len(), "{view}: a byte per cell");
        let scale: Vec<f64> = img
            .header("X-Scale")
            .unwrap()
            .split(' ')
            .map(|x| x.parse().unwrap())
            .collect();
        let (lo, hi, log) = (scale[0], scale[1], scale[2] == 1.0);
        // 256 equal bins of the scale (of ln v on a log scale), clamped at both ends: bin
        // floor(256 t), t = (v - lo)/(hi - lo). A value within f32 rounding of a bin's edge
        // may fall on either side.
        let (mut first, mut last) = (false, false);
        for (k, (&x, &i)) in v.iter().zip(&img.body).enumerate() {
            let t = if log {
                ((x as f64).max(lo).ln() - lo.ln()) / (hi.ln() - lo.ln())
            } else {
                (x as f64 - lo) / (hi - lo)
            };
            let bin = (256.0 * t.clamp(0.0, 1.0)).floor().min(255.0);
            let edge = (256.0 * t - (256.0 * t).round()).abs() < 1e-3;
            assert!(
                i as f64 == bin || (edge && (i as f64 - bin).abs() <= 1.0),
                "{view}: cell {k}, value {x}: index {i}, bin {bin}"
            );
            first |= i == 0;
            last |= i == 255;
        }
        // A fitted scale runs from the smallest value to the largest: both end bins are used.
        assert!(view.contains("range=") || (first && last), "{view}");
    }
}

#[test]
fn a_newer_request_cancels_multiple_reflection_work() {
    let s = start(&[]);
    let port = s.port;
    // Multiple reflections run time-stepped in row chunks too; this view is minutes of work
    // on one core unless it stops at the next chunk boundary.
    let slow = std::thread::spawn(move || {
        let t = Instant::now();
        let r = get(
            port,
            "/api/image?kappa=0.1:10:128:log&lambda=0:1:512&bit_length=2&client=c1&gen=1",
        );
        (r.status, t.elapsed())
    });
    std::thread::sleep(Duration::from_millis(400));
    let newer = get(
        port,
        "/api/image?kappa=0.1:10:4:log&lambda=0:1:4&bit_length=2&client=c1&gen=2",
    );
    assert_eq!(newer.status, 200, "{}", newer.text());
    assert_eq!(newer.header("X-Solver").as_deref(), Some("time-stepped"));
    let (status, took) = slow.join().unwrap();
    assert_eq!(
        status, 409,
        "the older request is cancelled (after {took:?})"
    );
}

#[test]
fn bad_parameters_are_400_with_a_one_line_message_naming_the_key() {
    let s = start(&[]);
    for (query, needle) in [
        ("kappa=0:1:10", "--kappa"),
        ("kappa=1:2:abc", "--kappa"),
        ("lambda=-1:1:4", "--lambda"),
        ("gamma=0.2", "--gamma"),
        ("quantity=nope", "--quantity"),
        ("pulse=csv:%2Fetc%2Fpasswd", "reads no files"),
        ("pulse=rect:-1", "rect"),
        ("kappa=1:2:99999", "kappa"),
        ("contours=a,b", "--contours"),
        ("colour=red", "colour"),
        ("kappa=%ZZ", "%-escape"),
        ("client=a%20b&gen=1", "client"),
    ] {
        let r = get(s.port, &format!("/api/map?{query}"));
        assert_eq!(r.status, 400, "{query}: {}", r.text());
        let text = r.text();
        assert!(!text.trim_end().contains('\n'), "{query}: one line");
        let msg = r.json()["error"].as_str().unwrap().to_string();
        assert!(msg.contains(needle), "{query}: {msg}");
    }
    let r = get(s.port, "/api/export?format=exe");
    assert_eq!(r.status, 400);
    let r = get(s.port, "/api/point?kappa=1");
    assert_eq!(r.status, 400);
    assert!(r.json()["error"].as_str().unwrap().contains("--lambda"));
    // Still up and answering after them.
    assert_eq!(get(s.port, "/api/status").status, 200);
}

#[test]
fn only_this_servers_names_pass_the_host_check() {
    let s = start(&[]);
    let p = s.port;
    for host in [
        format!("localhost:{p}"),
        format!("127.0.0.1:{p}"),
        format!("[::1]:{p}"),
    ] {
        assert_eq!(
            raw(p, "GET", "/api/status", Some(&host)).status,
            200,
            "{host}"
        );
    }
    for host in [
        format!("evil.example:{p}"),
        format!("localhost.evil.example:{p}"),
        "localhost".to_string(),
        format!("localhost:{}", p.wrapping_add(1)),
    ] {
        let r = raw(p, "GET", "/", Some(&host));
        assert_eq!(r.status, 403, "{host}");
        assert!(r.json()["error"].as_str().unwrap().contains("Host"));
    }
    assert_eq!(raw(p, "GET", "/", None).status, 400);
}

#[test]
fn point_answers_what_point_json_prints_and_its_waves() {
    let s = start(&[]);
    for (args, query) in [
        (
            vec!["--kappa", "1.5", "--lambda", "0.4"],
            "kappa=1.5&lambda=0.4",
        ),
        (
            vec!["--kappa", "0.7", "--lambda", "0.2", "--gamma", "3"],
            "kappa=0.7&lambda=0.2&gamma=3",
        ),
    ] {
        let out = Command::new(BIN)
            .arg("point")
            .args(&args)
            .arg("--json")
            .output()
            .unwrap();
        let cli: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let api = get(s.port, &format!("/api/point?{query}")).json();
        for (k, v) in cli.as_object().unwrap() {
            assert_eq!(&api[k], v, "{query}: {k}");
        }
        let w = &api["waves"];
        let n = w["t"].as_array().unwrap().len();
        assert!(n > 100);
        for key in ["incident", "transmitted", "reflected"] {
            assert_eq!(w[key].as_array().unwrap().len(), n);
        }
    }
}

#[test]
fn a_newer_request_of_the_same_client_cancels_the_older() {
    let s = start(&[]);
    let port = s.port;
    // Time-stepped work in row chunks: the older request stops at a chunk boundary. It is
    // sized to take seconds (262 144 cases, stiff ones among them), far beyond the wait
    // below, on any machine this runs on; cancelled, it ends at the next chunk.
    let slow = std::thread::spawn(move || {
        let t = Instant::now();
        let r = get(
            port,
            "/api/map?kappa=0.01:1000:512:log&lambda=0:1:512&gamma=2&client=c1&gen=1",
        );
        (r.status, t.elapsed())
    });
    std::thread::sleep(Duration::from_millis(400));
    let newer = get(
        port,
        "/api/map?kappa=0.1:10:4:log&lambda=0:1:4&gamma=2&client=c1&gen=2",
    );
    assert_eq!(newer.status, 200, "{}", newer.text());
    let (status, _) = slow.join().unwrap();
    assert_eq!(status, 409, "the older request is cancelled");
    // A request older than the client's newest is refused at once; other clients are not.
    let stale = get(
        port,
        "/api/map?kappa=0.1:10:4:log&lambda=0:1:4&client=c1&gen=1",
    );
    assert_eq!(stale.status, 409);
    assert!(stale.json()["error"]
        .as_str()
        .unwrap()
        .contains("superseded"));
    let other = get(
        port,
        "/api/map?kappa=0.1:10:4:log&lambda=0:1:4&client=c2&gen=1",
    );
    assert_eq!(other.status, 200);
}

#[test]
fn a_burst_of_concurrent_requests_is_answered() {
    let s = start(&[]);
    let port = s.port;
    let threads: Vec<_> = (0..32)
        .map(|i| {
            std::thread::spawn(move || {
                let path = match i % 4 {
                    0 => format!("/api/map?kappa=0.01:100:{}:log&lambda=0:1:64", 64 + i),
                    1 => "/api/map?gamma=oops".to_string(),
                    2 => format!("/api/point?kappa={}&lambda=0.5", 0.1 + i as f64),
                    _ => "/api/ridge?kappa=0.01:100:64:log&lambda=0:1:64".to_string(),
                };
                (i, get(port, &path).status)
            })
        })
        .collect();
    for t in threads {
        let (i, status) = t.join().unwrap();
        assert_eq!(status, if i % 4 == 1 { 400 } else { 200 }, "request {i}");
    }
    assert_eq!(get(port, "/api/status").status, 200);
}

#[test]
fn exports_are_the_figure_and_the_data() {
    let s = start(&[]);
    let view = "kappa=0.01:100:64:log&lambda=0:1:32&contours=0.5";
    let png = get(s.port, &format!("/api/export?format=png&{view}"));
    assert_eq!(png.status, 200, "{}", png.text());
    assert_eq!(&png.body[..8], b"\x89PNG\r\n\x1a\n");
    assert!(png
        .header("Content-Disposition")
        .unwrap()
        .contains("sweetspot-eta.png"));
    let svg = get(s.port, &format!("/api/export?format=svg&{view}"));
    assert!(svg.text().contains("<svg"));
    let npy = get(s.port, &format!("/api/export?format=npy&{view}"));
    assert_eq!(&npy.body[..6], b"\x93NUMPY");
    let header_len = u16::from_le_bytes([npy.body[8], npy.body[9]]) as usize;
    assert!(String::from_utf8_lossy(&npy.body[10..10 + header_len]).contains("(32, 64)"));
    assert_eq!(npy.body.len(), 10 + header_len + 32 * 64 * 4);
    // The same values as the map.
    let map = get(s.port, &format!("/api/map?{view}"));
    assert_eq!(&npy.body[10 + header_len..], &map.body[..]);
}

#[test]
fn a_port_in_use_is_an_input_error() {
    let taken = TcpListener::bind("127.0.0.1:0").unwrap();
    let port = taken.local_addr().unwrap().port().to_string();
    let out = Command::new(BIN)
        .args(["explore", "--port", &port])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("--port") && err.contains("in use"), "{err}");
}

#[test]
fn binding_beyond_loopback_warns() {
    let mut child = Command::new(BIN)
        .args(["explore", "--port", "0", "--bind", "0.0.0.0"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let _ = child.kill();
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("warning: --bind 0.0.0.0"), "{err}");
    assert!(line.contains("http://127.0.0.1:"), "{line}");
}

#[test]
fn backend_gpu_serves_the_closed_form_on_an_adapter() {
    let s = start(&[]);
    let view = "kappa=0.05:20:48:log&lambda=0:3:24";
    let gpu = get(s.port, &format!("/api/map?{view}&backend=gpu"));
    if gpu.status == 400 && std::env::var("SWEETSPOT_REQUIRE_GPU").as_deref() != Ok("1") {
        eprintln!("skipped: no GPU adapter ({})", gpu.text());
        return;
    }
    assert_eq!(gpu.status, 200, "{}", gpu.text());
    assert!(!gpu.header("X-Engine").unwrap().starts_with("cpu"));
    let cpu = get(s.port, &format!("/api/map?{view}&backend=cpu"));
    // The f32 kernel against the CPU's f64 closed form: a few f32 roundings apart.
    for (g, c) in f32s(&gpu.body).iter().zip(f32s(&cpu.body)) {
        assert!((g - c).abs() <= 1e-5 * c.abs() + 1e-6, "{g} {c}");
    }
}

/// The ridge's points as (kappa, lambda).
fn ridge_points(port: u16, query: &str) -> Vec<(f64, f64)> {
    let r = get(port, &format!("/api/ridge?{query}"));
    assert_eq!(r.status, 200, "{}", r.text());
    let v: serde_json::Value = serde_json::from_slice(&r.body).unwrap();
    v["lines"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|l| l.as_array().unwrap().clone())
        .map(|p| (p[0].as_f64().unwrap(), p[1].as_f64().unwrap()))
        .collect()
}

#[test]
fn the_ridge_follows_the_objective_and_the_model() {
    let s = start(&[]);
    // eta_frag = g(a)/(1+lambda) with a = kappa(1+lambda) peaks at a = 1 (docs/model.md §6):
    // kappa* = 1/(1+lambda) on every row, for the closed form and for the time-stepped solver
    // of the same model alike.
    for solver in ["", "&solver=transient"] {
        let pts = ridge_points(
            s.port,
            &format!("kappa=0.05:20:2:log&lambda=0:1:2&objective=eta_frag{solver}"),
        );
        assert!(pts.len() >= 10, "{solver}: {} points", pts.len());
        for (k, l) in pts {
            let want = 1.0 / (1.0 + l);
            assert!(
                (k / want - 1.0).abs() < 1e-5,
                "{solver}: kappa {k} at lambda {l}"
            );
        }
    }
    // eta's own ridge (the paper's objective) parts from it as lambda grows: both peak at
    // kappa = 1 at lambda = 0, and at lambda = 0.3 eta's kappa* is 4.9 against 1/1.3 (§6).
    let eta = ridge_points(s.port, "kappa=0.05:20:2:log&lambda=0:0.3:2");
    let frag = ridge_points(
        s.port,
        "kappa=0.05:20:2:log&lambda=0:0.3:2&objective=eta_frag",
    );
    let (ke, le) = *eta.last().unwrap();
    let (kf, lf) = *frag.last().unwrap();
    assert_eq!((le, lf), (0.3, 0.3));
    assert!(
        ke > 4.0 && (kf * 1.3 - 1.0).abs() < 1e-5,
        "eta {ke}, eta_frag {kf}"
    );
    // Another impact profile has its own ridge: a half-sine's differs from the exp pulse's.
    let half = ridge_points(
        s.port,
        "kappa=0.05:20:2:log&lambda=0:0.5:2&pulse=halfsine:2",
    );
    let exp = ridge_points(s.port, "kappa=0.05:20:2:log&lambda=0:0.5:2");
    assert!(!half.is_empty());
    let (k, l) = half[0];
    let (ke, le) = exp[0];
    assert_eq!(l, le);
    assert!(
        (k / ke - 1.0).abs() > 1e-3,
        "halfsine {k} vs exp {ke} at lambda {l}"
    );
}
