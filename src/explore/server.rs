//! The HTTP side: a tiny_http server on a socket bound here (so a port in use is an input
//! error), a few worker threads taking requests from it, and the Host check every request
//! passes before anything else (a page on another site cannot reach this server through a
//! name that resolves to 127.0.0.1: DNS rebinding).

use std::io::Cursor;
use std::net::{IpAddr, SocketAddr, TcpListener};
use std::sync::Arc;

use tiny_http::{Header, Method, Request, Response, StatusCode};

use super::routes::{self, Reply, State};
use crate::InputError;

/// Threads answering requests (slow work computes on rayon's pool; these mostly wait).
const WORKERS: usize = 8;

/// How the server is started.
#[derive(Debug, Clone)]
pub struct Options {
    pub bind: IpAddr,
    pub port: u16,
    pub open: bool,
}

/// The page's address for a bound socket.
pub fn url(addr: SocketAddr) -> String {
    match addr.ip() {
        IpAddr::V6(ip) => format!("http://[{ip}]:{}/", addr.port()),
        IpAddr::V4(ip) => format!("http://{ip}:{}/", addr.port()),
    }
}

/// Binds, prints the URL and serves until the process is stopped.
pub fn serve(opts: &Options) -> crate::Result<()> {
    if !opts.bind.is_loopback() {
        errln!(
            "warning: --bind {}: the explorer is reachable from other machines on this network \
             and has no authentication (pages are served to the Host names localhost, \
             127.0.0.1, [::1] and {})",
            opts.bind,
            opts.bind
        );
    }
    let listener = TcpListener::bind((opts.bind, opts.port)).map_err(|e| {
        let reason = match e.kind() {
            std::io::ErrorKind::AddrInUse => {
                "is in use by another program: give another --port, or 0 for any free one"
                    .to_string()
            }
            std::io::ErrorKind::AddrNotAvailable => {
                format!("{} is not an address of this machine (--bind)", opts.bind)
            }
            std::io::ErrorKind::PermissionDenied => {
                "needs privileges to listen on (ports below 1024): give another --port".into()
            }
            _ => format!("cannot listen there ({e})"),
        };
        InputError::new("--port", opts.port, reason)
    })?;
    let addr = listener
        .local_addr()
        .map_err(|e| InputError::new("--port", opts.port, format!("no local address ({e})")))?;
    no_delay(&listener);
    let server = tiny_http::Server::from_listener(listener, None)
        .map_err(|e| InputError::new("--port", opts.port, format!("cannot serve ({e})")))?;
    let state = Arc::new(State::new(addr));
    // An unspecified address (0.0.0.0, ::) listens on every interface; this machine reaches
    // it on loopback.
    let page = if addr.ip().is_unspecified() {
        url(SocketAddr::new(IpAddr::from([127, 0, 0, 1]), addr.port()))
    } else {
        url(addr)
    };
    outln!(
        "sweetspot explore: {page} (engine: {}; Ctrl-C stops)",
        state.auto_engine()
    );
    use std::io::Write;
    let _ = std::io::stdout().flush();
    if opts.open {
        open_browser(&page);
    }
    let server = Arc::new(server);
    let workers: Vec<_> = (0..WORKERS)
        .map(|_| {
            let (server, state) = (server.clone(), state.clone());
            std::thread::spawn(move || loop {
                match server.recv() {
                    Ok(req) => handle(&state, req),
                    Err(e) => errln!("explore: {e}"),
                }
            })
        })
        .collect();
    for w in workers {
        let _ = w.join();
    }
    Ok(())
}

/// Starts the desktop's browser on `url` (a warning when there is none).
fn open_browser(url: &str) {
    let opener = if cfg!(target_os = "macos") {
        "open"
    } else if cfg!(windows) {
        "explorer"
    } else {
        "xdg-open"
    };
    if let Err(e) = std::process::Command::new(opener)
        .arg(url)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
    {
        errln!("warning: --open: {opener} failed ({e}); open {url} by hand");
    }
}

/// Whether `host` (a Host header) names this server: localhost, 127.0.0.1, [::1] or the bound
/// address, each with the bound port.
pub fn host_allowed(host: &str, addr: SocketAddr) -> bool {
    let port = addr.port();
    let bound = match addr.ip() {
        IpAddr::V6(ip) => format!("[{ip}]"),
        IpAddr::V4(ip) => ip.to_string(),
    };
    ["localhost", "127.0.0.1", "[::1]", bound.as_str()]
        .iter()
        .any(|name| host.eq_ignore_ascii_case(&format!("{name}:{port}")))
}

fn header(name: &str, value: &str) -> Header {
    Header::from_bytes(name.as_bytes(), value.as_bytes()).expect("ASCII header")
}

/// Sends every reply's segments as soon as they are written (TCP_NODELAY on the listening
/// socket, which the connections it accepts inherit). Without it, Nagle's rule holds each
/// small segment of a reply until the client acknowledges the one before, and a browser that
/// delays its acknowledgements turns a 1 MiB map into tens of milliseconds of waiting.
/// Best effort: a socket that refuses the option serves as before.
fn no_delay(listener: &TcpListener) {
    #[cfg(unix)]
    {
        use std::os::fd::AsRawFd;
        let one: libc::c_int = 1;
        // SAFETY: the descriptor is the listener's own open socket for the whole call, and the
        // option value is a c_int whose size is the length given.
        unsafe {
            libc::setsockopt(
                listener.as_raw_fd(),
                libc::IPPROTO_TCP,
                libc::TCP_NODELAY,
                (&one as *const libc::c_int).cast(),
                std::mem::size_of::<libc::c_int>() as libc::socklen_t,
            );
        }
    }
    #[cfg(not(unix))]
    let _ = listener;
}

/// Answers one request; a handler that panics answers 500 and leaves the server up.
fn handle(state: &State, req: Request) {
    let reply = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| route(state, &req)))
        .unwrap_or_else(|_| Reply::error(500, "internal error while answering this request"));
    let len = reply.body.len();
    let mut resp = Response::new(
        StatusCode(reply.status),
        Vec::new(),
        Cursor::new(reply.body),
        Some(len),
        None,
    )
    // The length is known: one identity body, not 8 KiB chunks of three writes each.
    .with_chunked_threshold(usize::MAX)
    .with_header(header("Content-Type", reply.content_type))
    .with_header(header("Cache-Control", "no-store"))
    .with_header(header("X-Content-Type-Options", "nosniff"))
    .with_header(header(
        "Content-Security-Policy",
        "default-src 'self'; img-src 'self' data: blob:; style-src 'self'; script-src 'self'; \
         connect-src 'self'; frame-ancestors 'none'",
    ));
    for (k, v) in &reply.headers {
        resp.add_header(header(k, v));
    }
    // A client that went away is not the server's failure.
    let _ = req.respond(resp);
}

fn route(state: &State, req: &Request) -> Reply {
    let host = req
        .headers()
        .iter()
        .find(|h| h.field.equiv("Host"))
        .map(|h| h.value.as_str().to_string());
    match host {
        Some(h) if host_allowed(&h, state.addr) => {}
        Some(h) => {
            return Reply::error(
                403,
                &format!("Host '{h}' is not this server's address (only localhost, 127.0.0.1, [::1] with its port)"),
            )
        }
        None => return Reply::error(400, "the request has no Host header"),
    }
    if !matches!(req.method(), Method::Get | Method::Head) {
        return Reply::error(
            405,
            &format!("method {} is not served (GET only)", req.method()),
        );
    }
    let (path, query) = req.url().split_once('?').unwrap_or((req.url(), ""));
    routes::answer(state, path, query)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_this_servers_names_pass_the_host_check() {
        let addr: SocketAddr = "127.0.0.1:8787".parse().unwrap();
        for ok in [
            "localhost:8787",
            "127.0.0.1:8787",
            "[::1]:8787",
            "LOCALHOST:8787",
        ] {
            assert!(host_allowed(ok, addr), "{ok}");
        }
        for bad in [
            "localhost",
            "localhost:8788",
            "evil.example:8787",
            "127.0.0.1.evil.example:8787",
            "127.0.0.2:8787",
            "",
        ] {
            assert!(!host_allowed(bad, addr), "{bad}");
        }
        let lan: SocketAddr = "192.168.1.5:9000".parse().unwrap();
        assert!(host_allowed("192.168.1.5:9000", lan));
        assert!(!host_allowed("192.168.1.6:9000", lan));
        let v6: SocketAddr = "[::1]:9000".parse().unwrap();
        assert_eq!(url(v6), "http://[::1]:9000/");
    }
}
