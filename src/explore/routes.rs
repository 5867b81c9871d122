//! What each path answers. Views are computed on the engine the request asks for (auto: the
//! one chosen at start), in row chunks between which a newer request of the same client
//! cancels the work; computed grids are kept in a small cache that contours and exports reuse.

use std::collections::{HashMap, VecDeque};
use std::net::SocketAddr;
use std::sync::{Arc, Mutex, OnceLock};
use std::time::Instant;

use clap::ValueEnum;
use serde_json::json;

use super::request::{self, BadRequest, Query, View};
use super::waves;
use crate::engine::{self, Backend, Batch, CasePoint, CpuEngine, Engine, EngineError};
use crate::figures::{self, map::MapFigureStyle};
use crate::render::{self, Colormap};

/// The page and its script and style, built into the binary.
const INDEX_HTML: &str = include_str!("../../assets/explore/index.html");
const APP_JS: &str = include_str!("../../assets/explore/app.js");
const APP_CSS: &str = include_str!("../../assets/explore/app.css");

/// Grids kept for contours and exports.
const CACHE_GRIDS: usize = 6;
/// Cases per chunk of time-stepped work (a cancelled request stops within one chunk).
const CHUNK_CASES: usize = 512;
/// Clients remembered for cancellation (the table is cleared beyond this).
const MAX_CLIENTS: usize = 4096;

/// An answer: status, type, body and extra headers.
pub struct Reply {
    pub status: u16,
    pub content_type: &'static str,
    pub body: Vec<u8>,
    pub headers: Vec<(String, String)>,
}

impl Reply {
    fn new(content_type: &'static str, body: impl Into<Vec<u8>>) -> Reply {
        Reply {
            status: 200,
            content_type,
            body: body.into(),
            headers: Vec::new(),
        }
    }

    fn json(v: &serde_json::Value) -> Reply {
        Reply::new("application/json", v.to_string())
    }

    /// `{"error": "..."}` on one line.
    pub fn error(status: u16, message: &str) -> Reply {
        let line = message.lines().next().unwrap_or("error");
        Reply {
            status,
            ..Reply::json(&json!({ "error": line }))
        }
    }

    fn header(mut self, k: &str, v: impl ToString) -> Reply {
        self.headers.push((k.to_string(), v.to_string()));
        self
    }
}

impl From<BadRequest> for Reply {
    fn from(e: BadRequest) -> Reply {
        Reply::error(400, &e.0)
    }
}

fn engine_error(e: EngineError) -> Reply {
    match e {
        EngineError::Device(_) => Reply::error(500, &e.to_string()),
        _ => Reply::error(400, &e.to_string()),
    }
}

/// A computed grid.
struct Computed {
    values: Arc<Vec<f32>>,
    engine: String,
    seconds: f64,
}

/// A cached grid: its key, its values and the engine that computed them.
type CacheEntry = (String, Arc<Vec<f32>>, String);

/// What the server keeps between requests.
pub struct State {
    pub addr: SocketAddr,
    cpu: Arc<dyn Engine>,
    auto: Arc<dyn Engine>,
    gpu: OnceLock<Result<Arc<dyn Engine>, String>>,
    /// The newest generation each client has sent.
    latest: Mutex<HashMap<String, u64>>,
    cache: Mutex<VecDeque<CacheEntry>>,
}

impl State {
    /// The state of a server on `addr`; `auto` requests get a discrete or integrated GPU when
    /// there is one, else the CPU engine (said on stderr).
    pub fn new(addr: SocketAddr) -> State {
        let auto: Arc<dyn Engine> =
            match engine::select::select_for(Backend::Auto, None, None, true) {
                Ok(e) => Arc::from(e),
                Err(e) => {
                    errln!("explore: {e}; the CPU engine serves every request");
                    Arc::new(CpuEngine)
                }
            };
        State {
            addr,
            cpu: Arc::new(CpuEngine),
            auto,
            gpu: OnceLock::new(),
            latest: Mutex::new(HashMap::new()),
            cache: Mutex::new(VecDeque::new()),
        }
    }

    pub fn auto_engine(&self) -> String {
        self.auto.describe()
    }

    /// The engine for a view: the CPU for work only it has a kernel for.
    fn engine(&self, view: &View) -> Result<Arc<dyn Engine>, Reply> {
        let backend = match engine::gpu::cpu_only_model(&view.model) {
            None => view.args.backend,
            Some(what) => engine::select::cpu_only_work(view.args.backend, what, false),
        };
        match backend {
            Backend::Cpu => Ok(self.cpu.clone()),
            Backend::Auto => Ok(self.auto.clone()),
            Backend::Gpu => self
                .gpu
                .get_or_init(|| {
                    engine::select::open_gpu(None)
                        .map(|(e, _)| Arc::new(e) as Arc<dyn Engine>)
                        .map_err(|e| e.to_string())
                })
                .clone()
                .map_err(|e| Reply::error(400, &format!("backend gpu: {e}"))),
        }
    }

    /// Registers the request's generation; an older one than the client's newest is refused.
    fn admit(&self, q: &Query) -> Result<Option<Ticket<'_>>, Reply> {
        let Some((client, gen)) = q.ticket().map_err(BadRequest::from)? else {
            return Ok(None);
        };
        let mut latest = self.latest.lock().unwrap_or_else(|e| e.into_inner());
        if latest.len() >= MAX_CLIENTS && !latest.contains_key(&client) {
            latest.clear();
        }
        let newest = latest.entry(client.clone()).or_insert(gen);
        if gen < *newest {
            return Err(superseded());
        }
        *newest = gen;
        Ok(Some(Ticket {
            state: self,
            client,
            gen,
        }))
    }

    fn cached(&self, key: &str) -> Option<(Arc<Vec<f32>>, String)> {
        let cache = self.cache.lock().unwrap_or_else(|e| e.into_inner());
        cache
            .iter()
            .find(|(k, _, _)| k == key)
            .map(|(_, v, e)| (v.clone(), e.clone()))
    }

    fn keep(&self, key: String, values: Arc<Vec<f32>>, engine: String) {
        let mut cache = self.cache.lock().unwrap_or_else(|e| e.into_inner());
        cache.retain(|(k, _, _)| *k != key);
        if cache.len() >= CACHE_GRIDS {
            cache.pop_front();
        }
        cache.push_back((key, values, engine));
    }

    /// The view's values (row-major, lambda rows), from the cache or computed.
    fn grid(&self, view: &View, ticket: Option<&Ticket>) -> Result<Computed, Reply> {
        let key = view.grid_key();
        if let Some((values, engine)) = self.cached(&key) {
            return Ok(Computed {
                values,
                engine,
                seconds: 0.0,
            });
        }
        let engine = self.engine(view)?;
        let (kappa, lambda, q) = (view.args.kappa, view.args.lambda, view.args.quantity);
        let t0 = Instant::now();
        let values = if view.model.uses_closed_form() {
            // The closed form of a whole view takes milliseconds: one batch.
            let batch = Batch::grid(kappa, lambda, q).with_model(view.model.clone());
            engine.evaluate(&batch).map_err(engine_error)?
        } else {
            // Row chunks at the full axes' points, checked for cancellation in between.
            let rows = (CHUNK_CASES / kappa.n).max(1);
            let kappas = kappa.values();
            let mut values = Vec::with_capacity(view.cases());
            for r0 in (0..lambda.n).step_by(rows) {
                if ticket.is_some_and(|t| t.superseded()) {
                    return Err(superseded());
                }
                let list: Vec<CasePoint> = (r0..(r0 + rows).min(lambda.n))
                    .flat_map(|r| {
                        let l = lambda.value(r);
                        kappas.iter().map(move |&k| CasePoint {
                            kappa: k,
                            lambda: l,
                        })
                    })
                    .collect();
                let batch = Batch::list(list, q).with_model(view.model.clone());
                values.extend(engine.evaluate(&batch).map_err(engine_error)?);
            }
            values
        };
        let values = Arc::new(values);
        self.keep(key, values.clone(), engine.describe());
        Ok(Computed {
            values,
            engine: engine.describe(),
            seconds: t0.elapsed().as_secs_f64(),
        })
    }
}

/// A request's place in its client's sequence.
struct Ticket<'a> {
    state: &'a State,
    client: String,
    gen: u64,
}

impl Ticket<'_> {
    /// Whether the client has sent a newer request since.
    fn superseded(&self) -> bool {
        let latest = self.state.latest.lock().unwrap_or_else(|e| e.into_inner());
        latest.get(&self.client).is_some_and(|&g| g > self.gen)
    }
}

fn superseded() -> Reply {
    Reply::error(409, "superseded by a newer request")
}

/// The answer to `path?query`.
pub fn answer(state: &State, path: &str, query: &str) -> Reply {
    let run = || -> Result<Reply, Reply> {
        let q = Query::parse(query).map_err(BadRequest::from)?;
        match path {
            "/" | "/index.html" => Ok(Reply::new("text/html; charset=utf-8", INDEX_HTML)),
            "/app.js" => Ok(Reply::new("text/javascript; charset=utf-8", APP_JS)),
            "/app.css" => Ok(Reply::new("text/css; charset=utf-8", APP_CSS)),
            "/api/status" => Ok(Reply::json(&json!({
                "program": concat!("sweetspot ", env!("CARGO_PKG_VERSION")),
                "engine": state.auto_engine(),
                "max_axis": request::MAX_AXIS,
                "max_stepped_cases": request::MAX_STEPPED_CASES,
            }))),
            "/api/lut" => Ok(luts()),
            "/api/map" => map(state, &q),
            "/api/image" => image(state, &q),
            "/api/ridge" => ridge(state, &q),
            "/api/contours" => contours(state, &q),
            "/api/point" => point(&q),
            "/api/export" => export(state, &q),
            _ => Err(Reply::error(404, &format!("no page at {path}"))),
        }
    };
    run().unwrap_or_else(|e| e)
}

/// Every colormap's 256 colours, keyed by name.
fn luts() -> Reply {
    let mut out = serde_json::Map::new();
    for c in Colormap::value_variants() {
        let name = c.to_possible_value().map(|p| p.get_name().to_string());
        let lut: Vec<[u8; 3]> = c.lut().iter().map(|p| [p[0], p[1], p[2]]).collect();
        out.insert(name.unwrap_or_default(), json!(lut));
    }
    Reply::json(&serde_json::Value::Object(out))
}

/// The view's values as little-endian f32 (row i is lambda[i], column j kappa[j]), with the
/// shape, the colour scale and the engine in headers. The page asks for these only to read
/// values out (hover); it draws from `/api/image`.
fn map(state: &State, q: &Query) -> Result<Reply, Reply> {
    let view = request::view(q)?;
    let ticket = state.admit(q)?;
    let c = state.grid(&view, ticket.as_ref())?;
    let scale = MapFigureStyle::from(&view.args.style)
        .scale(&c.values)
        .map_err(BadRequest::from)?;
    let body = le_bytes(&c.values);
    Ok(view_headers(
        Reply::new("application/octet-stream", body),
        &view,
        &c,
        scale,
    ))
}

/// The view as colour-table indices, one byte per cell in the values' order (row i is
/// lambda[i]): the index `map -o` colours the cell with (render::heatmap's rule), so the page
/// draws the same image from a quarter of `/api/map`'s bytes and recolours it with another
/// colormap without asking again. When some values are NaN (drawn grey), `X-Nan` counts them
/// and a bit mask of them (render::heatmap::nan_mask) follows the indices. `Server-Timing`
/// gives the stages in ms: parse (the query checked), compute (0 from the cache), colour.
fn image(state: &State, q: &Query) -> Result<Reply, Reply> {
    let start = Instant::now();
    let view = request::view(q)?;
    let ticket = state.admit(q)?;
    let parse = start.elapsed().as_secs_f64();
    let c = state.grid(&view, ticket.as_ref())?;
    let t0 = Instant::now();
    let scale = MapFigureStyle::from(&view.args.style)
        .scale(&c.values)
        .map_err(BadRequest::from)?;
    let mut body = render::heatmap::lut_indices(&c.values, scale);
    let mut nans = 0;
    if let Some(mask) = render::heatmap::nan_mask(&c.values) {
        nans = mask.iter().map(|b| b.count_ones()).sum();
        body.extend_from_slice(&mask);
    }
    let colour = t0.elapsed().as_secs_f64();
    let reply = Reply::new("application/octet-stream", body).header("X-Nan", nans);
    Ok(view_headers(reply, &view, &c, scale).header(
        "Server-Timing",
        format!(
            "parse;dur={:.3}, compute;dur={:.3}, colour;dur={:.3}",
            1e3 * parse,
            1e3 * c.seconds,
            1e3 * colour
        ),
    ))
}

/// The headers `/api/map` and `/api/image` share: shape, colour scale, finite range, engine,
/// solver and the computation's seconds (0 for a grid from the cache).
fn view_headers(reply: Reply, view: &View, c: &Computed, scale: render::ColorScale) -> Reply {
    let (min, max) = render::extremes::finite_range(&c.values, false);
    reply
        .header(
            "X-Shape",
            format!("{} {}", view.args.lambda.n, view.args.kappa.n),
        )
        .header(
            "X-Scale",
            format!("{} {} {}", scale.lo, scale.hi, scale.log as u8),
        )
        .header("X-Range", format!("{min} {max}"))
        .header("X-Engine", &c.engine)
        .header(
            "X-Solver",
            if view.model.uses_closed_form() {
                "closed form"
            } else {
                "time-stepped"
            },
        )
        .header("X-Seconds", format!("{:.6}", c.seconds))
}

/// Values as little-endian f32 bytes.
fn le_bytes(values: &[f32]) -> Vec<u8> {
    if cfg!(target_endian = "little") {
        bytemuck::cast_slice(values).to_vec()
    } else {
        values.iter().flat_map(|v| v.to_le_bytes()).collect()
    }
}

/// The optimum ridge of the view's objective under its model, as polylines of (kappa, lambda).
fn ridge(state: &State, q: &Query) -> Result<Reply, Reply> {
    let view = request::view(q)?;
    state.admit(q)?;
    let lines = match MapFigureStyle::from(&view.args.style).ridge {
        None => Vec::new(),
        Some(objective) => figures::map::model_ridge_lines(
            state.cpu.as_ref(),
            &view.args.kappa,
            &view.args.lambda,
            &view.model,
            objective,
        )
        .map_err(engine_error)?,
    };
    Ok(Reply::json(&json!({ "lines": lines })))
}

/// The view's contours at its `contours` levels.
fn contours(state: &State, q: &Query) -> Result<Reply, Reply> {
    let view = request::view(q)?;
    let ticket = state.admit(q)?;
    let Some(levels) = MapFigureStyle::from(&view.args.style).contours else {
        return Ok(Reply::json(&json!({ "contours": [] })));
    };
    let c = state.grid(&view, ticket.as_ref())?;
    let grid = figures::map::Grid {
        values: &c.values,
        kappa: view.args.kappa,
        lambda: view.args.lambda,
        quantity: view.args.quantity,
        model: &view.model,
    };
    let list: Vec<serde_json::Value> = figures::map::contour_lines(&grid, &levels)
        .into_iter()
        .map(|(level, lines)| json!({ "level": level, "lines": lines }))
        .collect();
    Ok(Reply::json(&json!({ "contours": list })))
}

/// One case: what `sweetspot point --json` prints, and its first pass's waves.
fn point(q: &Query) -> Result<Reply, Reply> {
    let (args, model) = request::case(q)?;
    let (mut out, _, _, warnings) =
        crate::analysis::report::point_case(args.kappa, args.lambda, &model);
    for w in &warnings {
        errln!("{w}");
    }
    out["waves"] = json!(waves::first_pass(args.kappa, args.lambda, &model));
    Ok(Reply::json(&out))
}

/// The view as the annotated figure `map -o` draws (png or svg), or its values as .npy.
fn export(state: &State, q: &Query) -> Result<Reply, Reply> {
    let format = q.get("format").unwrap_or("");
    if !matches!(format, "png" | "svg" | "npy") {
        return Err(Reply::error(
            400,
            &format!("format '{format}': must be png, svg or npy"),
        ));
    }
    let view = request::view(q)?;
    let c = state.grid(&view, None)?;
    let name = format!("sweetspot-{}.{format}", view.args.quantity.name());
    let disposition = format!("attachment; filename=\"{name}\"");
    if format == "npy" {
        let shape = [view.args.lambda.n as u64, view.args.kappa.n as u64];
        let mut body = render::output::npy_header(&shape);
        body.extend_from_slice(&le_bytes(&c.values));
        return Ok(
            Reply::new("application/octet-stream", body).header("Content-Disposition", disposition)
        );
    }
    let style = MapFigureStyle::from(&view.args.style);
    let scale = style.scale(&c.values).map_err(BadRequest::from)?;
    let engine = state.engine(&view)?;
    let grid = figures::map::Grid {
        values: &c.values,
        kappa: view.args.kappa,
        lambda: view.args.lambda,
        quantity: view.args.quantity,
        model: &view.model,
    };
    let scene = figures::map::figure(
        engine.as_ref(),
        &grid,
        &style,
        view.args.colormap.lut(),
        scale,
    )
    .map_err(engine_error)?;
    let reply = if format == "svg" {
        Reply::new("image/svg+xml", render::svg::to_svg(&scene))
    } else {
        let canvas = render::raster::rasterise(&scene);
        let raster = render::scene::Raster {
            width: canvas.width as u32,
            height: canvas.height as u32,
            rgba: Arc::new(canvas.px),
        };
        Reply::new("image/png", render::svg::png_bytes(&raster))
    };
    Ok(reply.header("Content-Disposition", disposition))
}
