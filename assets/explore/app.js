// sweetspot explore: the page. It asks the server for the view as colour-table indices (one
// byte per cell, the index rule of src/render/heatmap.rs), colours them with the project's
// colormaps (the server's lookup tables), and draws axes, colorbar, ridge and contours. The
// exact values (f32) are asked for only when the pointer reads them out. The whole state lives
// in the address bar: the query string is the API's own (the same keys as the command line).
"use strict";

const $ = (id) => document.getElementById(id);
const QUANTITY = {
  eta: "η", eta_frag: "η_frag", eta_rad: "η_rad", eta_refl: "η_refl",
  ft_max: "|f_t,max|", tau_p: "τ_p",
};
const PARAM_DEFAULT = { rect: "2", halfsine: "2", stepped: "1" };

const DEFAULTS = {
  kappa_lo: "0.01", kappa_hi: "100", kappa_log: true, nk: 512,
  lambda_lo: "0", lambda_hi: "1", lambda_log: false, nl: 512,
  quantity: "eta", objective: "eta", colormap: "viridis", log_color: false, ridge: true, contours: "",
  pulse: "exp", param: "", gamma: "inf", bit_length: "", passes: "", backend: "auto",
  pin: null,
};

// --- state <-> query string ------------------------------------------------------------

function axisText(lo, hi, n, log) {
  return `${lo}:${hi}:${n}${log ? ":log" : ""}`;
}

function parseAxis(text, dflt) {
  const p = String(text).split(":");
  if (p.length < 3) return dflt;
  return { lo: p[0], hi: p[1], n: parseInt(p[2], 10) || dflt.n, log: p[3] === "log" };
}

function stateFromUrl() {
  const s = { ...DEFAULTS };
  const q = new URLSearchParams(location.search);
  if (q.has("kappa")) {
    const a = parseAxis(q.get("kappa"), { lo: s.kappa_lo, hi: s.kappa_hi, n: s.nk, log: s.kappa_log });
    Object.assign(s, { kappa_lo: a.lo, kappa_hi: a.hi, nk: a.n, kappa_log: a.log });
  }
  if (q.has("lambda")) {
    const a = parseAxis(q.get("lambda"), { lo: s.lambda_lo, hi: s.lambda_hi, n: s.nl, log: s.lambda_log });
    Object.assign(s, { lambda_lo: a.lo, lambda_hi: a.hi, nl: a.n, lambda_log: a.log });
  }
  for (const k of ["quantity", "objective", "colormap", "contours", "gamma", "bit_length", "passes", "backend"]) {
    if (q.has(k)) s[k] = q.get(k);
  }
  if (q.has("log_color")) s.log_color = q.get("log_color") === "1";
  if (q.has("no_ridge")) s.ridge = q.get("no_ridge") !== "1";
  if (q.has("pulse")) {
    const [name, ...rest] = q.get("pulse").split(":");
    s.pulse = name;
    s.param = rest.join(":");
  }
  if (q.has("pin")) {
    const [k, l] = q.get("pin").split(",").map(Number);
    if (Number.isFinite(k) && Number.isFinite(l)) s.pin = { kappa: k, lambda: l };
  }
  return s;
}

// The model's keys (shared by maps and pinned cases).
function modelQuery(s, q) {
  q.set("pulse", s.param !== "" ? `${s.pulse}:${s.param}` : s.pulse);
  if (s.gamma !== "inf") q.set("gamma", s.gamma);
  if (s.bit_length !== "") q.set("bit_length", s.bit_length);
  if (s.passes !== "") q.set("passes", s.passes);
  return q;
}

// The API query of the view at nk x nl points.
function viewQuery(s, nk = s.nk, nl = s.nl) {
  const q = new URLSearchParams();
  q.set("kappa", axisText(s.kappa_lo, s.kappa_hi, nk, s.kappa_log));
  q.set("lambda", axisText(s.lambda_lo, s.lambda_hi, nl, s.lambda_log));
  q.set("quantity", s.quantity);
  q.set("colormap", s.colormap);
  if (s.log_color) q.set("log_color", "1");
  if (!s.ridge) q.set("no_ridge", "1");
  if (s.objective !== "eta") q.set("objective", s.objective);
  if (s.contours.trim() !== "") q.set("contours", s.contours.trim());
  if (s.backend !== "auto") q.set("backend", s.backend);
  return modelQuery(s, q);
}

function urlQuery(s) {
  const q = viewQuery(s);
  if (s.pin) q.set("pin", `${s.pin.kappa},${s.pin.lambda}`);
  return q;
}

function closedForm(s) {
  return s.pulse === "exp" && s.gamma === "inf" && s.bit_length === "";
}

// --- axes ---------------------------------------------------------------------------------

// Axis::value of src/sample/axis.rs: endpoints exact, log spacing in ln.
function axisValue(a, i) {
  if (a.n <= 1 || i === 0) return a.lo;
  if (i === a.n - 1) return a.hi;
  const t = i / (a.n - 1);
  return a.log ? Math.exp(Math.log(a.lo) + t * (Math.log(a.hi) - Math.log(a.lo))) : a.lo + t * (a.hi - a.lo);
}

// Position in [0, 1] of v on the range (lo, hi), log or linear.
function frac(v, lo, hi, log) {
  return log ? (Math.log(v) - Math.log(lo)) / (Math.log(hi) - Math.log(lo)) : (v - lo) / (hi - lo);
}

function unfrac(t, lo, hi, log) {
  return log ? Math.exp(Math.log(lo) + t * (Math.log(hi) - Math.log(lo))) : lo + t * (hi - lo);
}

function niceStep(span, count) {
  const raw = span / count;
  const p = Math.pow(10, Math.floor(Math.log10(raw)));
  const m = raw / p;
  return (m < 1.5 ? 1 : m < 3.5 ? 2 : m < 7.5 ? 5 : 10) * p;
}

function ticks(lo, hi, log, count = 6) {
  if (!(hi > lo)) return [lo];
  if (log) {
    const a = Math.ceil(Math.log10(lo) - 1e-9), b = Math.floor(Math.log10(hi) + 1e-9);
    const out = [];
    if (b - a >= 1) {
      const stride = Math.max(1, Math.ceil((b - a + 1) / 8));
      for (let e = a; e <= b; e += stride) out.push(Math.pow(10, e));
      return out;
    }
    for (let e = a - 1; e <= b; e++) {
      for (const m of [1, 2, 5]) {
        const v = m * Math.pow(10, e);
        if (v >= lo * (1 - 1e-9) && v <= hi * (1 + 1e-9)) out.push(v);
      }
    }
    return out.length >= 2 ? out : ticks(lo, hi, false, count);
  }
  const step = niceStep(hi - lo, count);
  const out = [];
  for (let v = Math.ceil(lo / step - 1e-9) * step; v <= hi + step * 1e-9; v += step) {
    out.push(Math.abs(v) < step * 1e-9 ? 0 : v);
  }
  return out;
}

function fmt(v) {
  if (v === 0) return "0";
  const a = Math.abs(v);
  if (a >= 1e4 || a < 1e-3) {
    const [m, e] = v.toExponential(2).split("e");
    return `${parseFloat(m)}e${parseInt(e, 10)}`;
  }
  return String(parseFloat(v.toPrecision(4)));
}

// --- the app ------------------------------------------------------------------------------

const app = {
  state: stateFromUrl(),
  luts: null,
  data: null, // { index, nan, values (once read out), nk, nl, kappa, lambda, scale, ... }
  ridge: [],
  contours: [],
  gen: 0,
  client: Math.random().toString(36).slice(2, 12),
  abort: null,
  drawCount: 0,
  lastDrawMs: null, // request to drawn image of the last full-resolution view
  lastError: null,
  lastTiming: null,
  ridgeKey: null,
  point: null,
  hover: null, // the pointer's place on the map canvas, while it is over it
  levelsDrawn: [], // the images drawn for the newest request: "NKxNL" (+ " coarse")
};
window.explore = app;
app.plotRect = () => plotRect();

const canvas = $("map");
const ctx = canvas.getContext("2d");
const M = { left: 72, right: 150, top: 34, bottom: 56 }; // plot margins (CSS px)

function setupCanvas(c) {
  const dpr = window.devicePixelRatio || 1;
  const w = c.width, h = c.height;
  c.style.width = `${w}px`;
  c.style.height = `${h}px`;
  c.width = Math.round(w * dpr);
  c.height = Math.round(h * dpr);
  c.cssWidth = w;
  c.cssHeight = h;
  c.getContext("2d").setTransform(dpr, 0, 0, dpr, 0, 0);
}

function plotRect() {
  return { x: M.left, y: M.top, w: canvas.cssWidth - M.left - M.right, h: canvas.cssHeight - M.top - M.bottom };
}

// The current view's ranges as numbers.
function ranges(s = app.state) {
  return {
    klo: Number(s.kappa_lo), khi: Number(s.kappa_hi), klog: s.kappa_log,
    llo: Number(s.lambda_lo), lhi: Number(s.lambda_hi), llog: s.lambda_log,
  };
}

function showError(msg) {
  const e = $("error");
  app.lastError = msg;
  if (msg) {
    e.textContent = msg;
    e.hidden = false;
  } else {
    e.hidden = true;
    e.textContent = "";
  }
}

function setStatus(text) {
  $("status").textContent = text;
}

// The server's colour-table index of each cell through the colormap's table; NaN cells (the
// bits of d.nan) grey, as src/render/heatmap.rs draws them.
function colourImage(d) {
  const lut = packedLut(app.state.colormap);
  // The previous view's pixels and canvas are reused when the shape is the same (a new
  // ImageData, or a canvas given a width, is a fresh allocation).
  const old = d.image;
  const img = old && old.pixels && old.width === d.nk && old.height === d.nl ? old.pixels : new ImageData(d.nk, d.nl);
  const px = new Uint32Array(img.data.buffer);
  const { index, nan, nk, nl } = d;
  for (let r = 0; r < nl; r++) {
    const src = r * nk, dst = (nl - 1 - r) * nk; // row 0 (lambda lo) at the bottom
    for (let c = 0; c < nk; c++) px[dst + c] = lut[index[src + c]];
  }
  if (nan) {
    const grey = packRgb([128, 128, 128]);
    for (let k = 0; k < nk * nl; k++) {
      if ((nan[k >> 3] >> (k & 7)) & 1) px[(nl - 1 - Math.floor(k / nk)) * nk + (k % nk)] = grey;
    }
  }
  const off2 = old || document.createElement("canvas");
  if (off2.width !== nk) off2.width = nk;
  if (off2.height !== nl) off2.height = nl;
  off2.getContext("2d").putImageData(img, 0, 0);
  off2.pixels = img;
  d.image = off2;
}

// RGBA as one little-endian word (ImageData's byte order on every browser's platform).
function packRgb(c) {
  return ((255 << 24) | (c[2] << 16) | (c[1] << 8) | c[0]) >>> 0;
}

const packed = {};
function packedLut(name) {
  const key = app.luts[name] ? name : "viridis";
  if (!packed[key]) packed[key] = Uint32Array.from(app.luts[key], packRgb);
  return packed[key];
}

function toPx(k, l, r = ranges(), p = plotRect()) {
  return [
    p.x + frac(k, r.klo, r.khi, r.klog) * p.w,
    p.y + (1 - frac(l, r.llo, r.lhi, r.llog)) * p.h,
  ];
}

function polyline(pts, r, p) {
  ctx.beginPath();
  pts.forEach(([k, l], i) => {
    const [x, y] = toPx(k, l, r, p);
    if (i === 0) ctx.moveTo(x, y);
    else ctx.lineTo(x, y);
  });
  ctx.stroke();
}

function draw() {
  const r = ranges(), p = plotRect();
  const W = canvas.cssWidth, H = canvas.cssHeight;
  ctx.clearRect(0, 0, W, H);
  ctx.fillStyle = "#fff";
  ctx.fillRect(0, 0, W, H);
  const d = app.data;
  ctx.save();
  ctx.beginPath();
  ctx.rect(p.x, p.y, p.w, p.h);
  ctx.clip();
  ctx.fillStyle = "#e8e8e8";
  ctx.fillRect(p.x, p.y, p.w, p.h);
  if (d && d.image && d.kappa.log === r.klog && d.lambda.log === r.llog) {
    // The image where its cells lie in the current view (it moves with a pan or zoom
    // until the new values arrive). Cell centres are the grid's nodes.
    const hk = 0.5 / Math.max(d.nk - 1, 1), hl = 0.5 / Math.max(d.nl - 1, 1);
    const k0 = frac(unfrac(-hk, d.kappa.lo, d.kappa.hi, d.kappa.log), r.klo, r.khi, r.klog);
    const k1 = frac(unfrac(1 + hk, d.kappa.lo, d.kappa.hi, d.kappa.log), r.klo, r.khi, r.klog);
    const l0 = frac(unfrac(-hl, d.lambda.lo, d.lambda.hi, d.lambda.log), r.llo, r.lhi, r.llog);
    const l1 = frac(unfrac(1 + hl, d.lambda.lo, d.lambda.hi, d.lambda.log), r.llo, r.lhi, r.llog);
    ctx.imageSmoothingEnabled = false;
    ctx.drawImage(d.image, p.x + k0 * p.w, p.y + (1 - l1) * p.h, (k1 - k0) * p.w, (l1 - l0) * p.h);
  }
  ctx.lineJoin = "round";
  ctx.font = "11px system-ui, sans-serif";
  ctx.textAlign = "center";
  ctx.textBaseline = "middle";
  for (const c of app.contours) {
    ctx.strokeStyle = "rgba(255,255,255,0.9)";
    ctx.lineWidth = 1.2;
    for (const line of c.lines) polyline(line, r, p);
    // The level written at the middle of its longest line.
    const longest = c.lines.reduce((a, b) => (b.length > a.length ? b : a), []);
    if (longest.length > 4) {
      const [x, y] = toPx(...longest[Math.floor(longest.length / 2)], r, p);
      const label = fmt(c.level);
      const w = ctx.measureText(label).width + 6;
      ctx.fillStyle = "rgba(0,0,0,0.55)";
      ctx.fillRect(x - w / 2, y - 8, w, 16);
      ctx.fillStyle = "#fff";
      ctx.fillText(label, x, y);
    }
  }
  if (app.state.ridge && app.ridge.length) {
    ctx.setLineDash([7, 4]);
    ctx.strokeStyle = "#ff4d4d";
    ctx.lineWidth = 2;
    for (const line of app.ridge) polyline(line, r, p);
    ctx.setLineDash([]);
  }
  if (app.state.pin) {
    const [x, y] = toPx(app.state.pin.kappa, app.state.pin.lambda, r, p);
    ctx.strokeStyle = "#000";
    ctx.lineWidth = 2;
    ctx.beginPath();
    ctx.arc(x, y, 6, 0, 2 * Math.PI);
    ctx.stroke();
    ctx.strokeStyle = "#fff";
    ctx.lineWidth = 1;
    ctx.beginPath();
    ctx.arc(x, y, 6, 0, 2 * Math.PI);
    ctx.stroke();
  }
  ctx.restore();
  drawAxes(r, p);
  if (d) drawColorbar(d, p);
  if (app.state.ridge && app.ridge.length) {
    ctx.font = "12px system-ui, sans-serif";
    ctx.fillStyle = "#c00";
    ctx.textAlign = "right";
    ctx.textBaseline = "bottom";
    ctx.fillText(`– – optimum κ*(λ) of ${QUANTITY[app.state.objective] || "η"}`, p.x + p.w, p.y - 6);
  }
  app.drawCount++;
}

function drawAxes(r, p) {
  ctx.strokeStyle = "#333";
  ctx.lineWidth = 1;
  ctx.strokeRect(p.x + 0.5, p.y + 0.5, p.w, p.h);
  ctx.fillStyle = "#222";
  ctx.font = "12px system-ui, sans-serif";
  ctx.textAlign = "center";
  ctx.textBaseline = "top";
  for (const v of ticks(r.klo, r.khi, r.klog)) {
    const x = p.x + frac(v, r.klo, r.khi, r.klog) * p.w;
    ctx.beginPath(); ctx.moveTo(x, p.y + p.h); ctx.lineTo(x, p.y + p.h + 5); ctx.stroke();
    ctx.fillText(fmt(v), x, p.y + p.h + 7);
  }
  ctx.textAlign = "right";
  ctx.textBaseline = "middle";
  for (const v of ticks(r.llo, r.lhi, r.llog)) {
    const y = p.y + (1 - frac(v, r.llo, r.lhi, r.llog)) * p.h;
    ctx.beginPath(); ctx.moveTo(p.x - 5, y); ctx.lineTo(p.x, y); ctx.stroke();
    ctx.fillText(fmt(v), p.x - 7, y);
  }
  ctx.font = "14px system-ui, sans-serif";
  ctx.textAlign = "center";
  ctx.textBaseline = "bottom";
  ctx.fillText("κ  (scaled interface stiffness)", p.x + p.w / 2, p.y + p.h + 48);
  ctx.save();
  ctx.translate(18, p.y + p.h / 2);
  ctx.rotate(-Math.PI / 2);
  ctx.textBaseline = "middle";
  ctx.fillText("λ  (bit/rock impedance ratio)", 0, 0);
  ctx.restore();
  ctx.textAlign = "left";
  ctx.textBaseline = "bottom";
  ctx.font = "600 14px system-ui, sans-serif";
  const d = app.data;
  ctx.fillText(d ? `${QUANTITY[d.quantity]} — ${d.solver}` : "", p.x, p.y - 6);
}

// The colormap's 256 colours as a 1 x 256 image (top entry first), made once per colormap.
const barImages = {};
function barImage(name) {
  if (!barImages[name]) {
    const lut = packedLut(name);
    const img = new ImageData(1, 256);
    const px = new Uint32Array(img.data.buffer);
    for (let i = 0; i < 256; i++) px[i] = lut[255 - i];
    const c = document.createElement("canvas");
    c.width = 1;
    c.height = 256;
    c.getContext("2d").putImageData(img, 0, 0);
    barImages[name] = c;
  }
  return barImages[name];
}

function drawColorbar(d, p) {
  const x = p.x + p.w + 24, w = 18;
  // Entry k fills the k-th of 256 equal parts of the bar, bottom up (nearest, not blended).
  ctx.imageSmoothingEnabled = false;
  ctx.drawImage(barImage(app.luts[app.state.colormap] ? app.state.colormap : "viridis"), x, p.y, w, p.h);
  ctx.strokeStyle = "#333";
  ctx.strokeRect(x + 0.5, p.y + 0.5, w, p.h);
  const { lo, hi, log } = d.scale;
  ctx.fillStyle = "#222";
  ctx.font = "12px system-ui, sans-serif";
  ctx.textAlign = "left";
  ctx.textBaseline = "middle";
  if (hi > lo) {
    for (const v of ticks(lo, hi, log, 5)) {
      const y = p.y + (1 - frac(v, lo, hi, log)) * p.h;
      ctx.beginPath(); ctx.moveTo(x + w, y); ctx.lineTo(x + w + 4, y); ctx.stroke();
      ctx.fillText(fmt(v), x + w + 6, y);
    }
  }
  ctx.save();
  ctx.translate(x + w + 62, p.y + p.h / 2);
  ctx.rotate(-Math.PI / 2);
  ctx.textAlign = "center";
  ctx.font = "14px system-ui, sans-serif";
  ctx.fillText(QUANTITY[d.quantity], 0, 0);
  ctx.restore();
}

// --- requests -----------------------------------------------------------------------------

async function errorText(resp) {
  try {
    const j = await resp.json();
    return j.error || `HTTP ${resp.status}`;
  } catch {
    return `HTTP ${resp.status}`;
  }
}

function levels(s) {
  const n = Math.max(s.nk, s.nl);
  if (closedForm(s)) return [1];
  return [32, 128, n].filter((m, i, a) => m <= n && a.indexOf(m) === i).map((m) => m / n);
}

// The ridge depends on the ranges, the model and the objective (not on the quantity shown):
// asked again when they change, after the map's first image (so the two do not share the
// server's cores). A ridge of another model is not shown while the new one is computed.
function ridgeModel(s) {
  return `${s.pulse}:${s.param}:${s.gamma}:${s.bit_length}:${s.passes}:${s.objective}:${s.ridge}`;
}

function loadRidge(s, gen, opts) {
  const key = `${s.kappa_lo}:${s.kappa_hi}:${s.kappa_log}:${s.lambda_lo}:${s.lambda_hi}:${s.lambda_log}|${ridgeModel(s)}`;
  if (key === app.ridgeKey) return;
  if (!app.ridgeKey || app.ridgeKey.split("|")[1] !== ridgeModel(s)) app.ridge = [];
  fetch(`/api/ridge?${viewQuery(s, 2, 2)}`, opts)
    .then((r) => (r.ok ? r.json() : null))
    .then((j) => {
      if (gen !== app.gen || !j) return;
      app.ridge = j.lines;
      app.ridgeKey = key;
      draw();
    })
    .catch(() => {});
}

async function refresh() {
  const s = app.state;
  const gen = ++app.gen;
  if (app.abort) app.abort.abort();
  const abort = new AbortController();
  app.abort = abort;
  writeUrl();
  const tag = `client=${app.client}&gen=${gen}`;
  const opts = { signal: abort.signal };
  const full = viewQuery(s);
  app.levelsDrawn = [];
  try {
    for (const f of levels(s)) {
      const nk = Math.max(2, Math.round(s.nk * f)), nl = Math.max(2, Math.round(s.nl * f));
      const t0 = performance.now();
      setStatus(f < 1 ? `computing ${nk} × ${nl} (coarse)…` : `computing ${nk} × ${nl}…`);
      const query = viewQuery(s, nk, nl).toString();
      const resp = await fetch(`/api/image?${query}&${tag}`, opts);
      if (gen !== app.gen) return;
      if (!resp.ok) {
        const msg = await errorText(resp);
        if (resp.status !== 409) {
          showError(msg);
          setStatus("error");
        }
        return;
      }
      const t1 = performance.now();
      const buf = await resp.arrayBuffer();
      if (gen !== app.gen) return;
      const t2 = performance.now();
      const [rows, cols] = resp.headers.get("X-Shape").split(" ").map(Number);
      const [lo, hi, lg] = resp.headers.get("X-Scale").split(" ");
      const d = {
        index: new Uint8Array(buf, 0, rows * cols),
        nan: Number(resp.headers.get("X-Nan")) > 0 ? new Uint8Array(buf, rows * cols) : null,
        values: null, query, valuesGen: null, nk: cols, nl: rows,
        kappa: { lo: Number(s.kappa_lo), hi: Number(s.kappa_hi), n: cols, log: s.kappa_log },
        lambda: { lo: Number(s.lambda_lo), hi: Number(s.lambda_hi), n: rows, log: s.lambda_log },
        scale: { lo: Number(lo), hi: Number(hi), log: lg === "1" },
        engine: resp.headers.get("X-Engine"), solver: resp.headers.get("X-Solver"),
        quantity: s.quantity, coarse: f < 1,
      };
      if (f === 1) app.contours = [];
      if (app.data && app.data.image) d.image = app.data.image;
      colourImage(d);
      const t3 = performance.now();
      app.data = d;
      showError(null);
      draw();
      app.levelsDrawn.push(`${cols}x${rows}${f < 1 ? " coarse" : ""}`);
      const t4 = performance.now();
      const ms = t4 - t0;
      if (f === 1) {
        app.lastDrawMs = ms;
        app.lastTiming = { ...stages(resp, t0), headers: t1 - t0, body: t2 - t1, colour: t3 - t2, draw: t4 - t3, total: ms };
      }
      if (app.hover) readout(nodeAt(...app.hover));
      if (f === levels(s)[0]) loadRidge(s, gen, opts);
      setStatus(`${QUANTITY[d.quantity]} over ${cols} × ${rows} · ${d.solver} · ${d.engine} · ` +
        `${f < 1 ? "coarse, refining" : "drawn"} in ${ms.toFixed(0)} ms`);
    }
    if (s.contours.trim() !== "") {
      const resp = await fetch(`/api/contours?${full}&${tag}`, opts);
      if (gen !== app.gen) return;
      if (!resp.ok) {
        if (resp.status !== 409) showError(await errorText(resp));
        return;
      }
      app.contours = (await resp.json()).contours;
      draw();
    }
  } catch (e) {
    if (e.name !== "AbortError") {
      showError(`the server did not answer (${e.message})`);
      setStatus("no server");
    }
  }
}

// Where a request's time went: the server's stages (its Server-Timing header: the query's
// check, the computation and the colour indices, ms) and, from the browser's resource timing,
// the wait for the first byte (those stages included) and the body's arrival.
function stages(resp, t0) {
  const out = {};
  for (const part of (resp.headers.get("Server-Timing") || "").split(",")) {
    const m = part.trim().match(/^(\w+);dur=([\d.]+)/);
    if (m) out[`server_${m[1]}`] = Number(m[2]);
  }
  const e = performance.getEntriesByName(resp.url).pop();
  if (e && e.responseEnd > 0) {
    out.first_byte = e.responseStart - t0;
    out.download = e.responseEnd - e.responseStart;
  }
  performance.clearResourceTimings();
  return out;
}

// The exact values of the drawn view (f32, what `map --data` writes), for the readout: asked
// for when the pointer first moves over a view (the server keeps the grid it coloured), at
// most once per generation of requests; the readout updates when they arrive.
function wantValues(d) {
  if (d.values || d.valuesGen === app.gen) return;
  d.valuesGen = app.gen;
  const signal = app.abort ? app.abort.signal : undefined;
  fetch(`/api/map?${d.query}&client=${app.client}&gen=${app.gen}`, { signal })
    .then((r) => (r.ok ? r.arrayBuffer() : null))
    .then((buf) => {
      if (!buf || buf.byteLength !== 4 * d.nk * d.nl) return;
      d.values = new Float32Array(buf);
      if (app.data === d && app.hover) readout(nodeAt(...app.hover));
    })
    .catch(() => {});
}

let timer = null;
function schedule(delay = 60) {
  clearTimeout(timer);
  timer = setTimeout(refresh, delay);
}

function writeUrl() {
  history.replaceState(null, "", `?${urlQuery(app.state)}`);
  const full = viewQuery(app.state);
  for (const f of ["png", "svg", "npy"]) {
    $(`export_${f}`).href = `/api/export?format=${f}&${full}`;
    $(`export_${f}`).download = `sweetspot-${app.state.quantity}.${f}`;
  }
}

// --- the pinned case ----------------------------------------------------------------------

async function loadPoint() {
  const s = app.state;
  if (!s.pin) {
    $("case").hidden = true;
    return;
  }
  const q = modelQuery(s, new URLSearchParams());
  q.set("kappa", String(s.pin.kappa));
  q.set("lambda", String(s.pin.lambda));
  const resp = await fetch(`/api/point?${q}`);
  if (!resp.ok) {
    showError(await errorText(resp));
    return;
  }
  const p = await resp.json();
  app.point = p;
  $("case").hidden = false;
  const rows = [
    ["κ", p.kappa], ["λ", p.lambda], ["η transmitted", p.eta], ["η_frag interface", p.eta_frag],
    ["η_rad radiated", p.eta_rad], ["η_refl reflected", p.eta_refl], ["|f_t,max| / F*", p.ft_max],
    ["τ_p / T*", p.tau_p], ["rebound", p.rebound], ["left in the bit", p.residual],
    ["passes", Array.isArray(p.passes) ? String(p.passes.length) : undefined], ["solver", p.solver],
  ];
  const table = document.createElement("table");
  for (const [name, v] of rows) {
    if (v === undefined || v === null) continue;
    const tr = table.insertRow();
    tr.insertCell().textContent = name;
    const td = tr.insertCell();
    td.className = "v";
    td.textContent = typeof v === "number" ? v.toPrecision(7) : String(v);
  }
  $("case_numbers").replaceChildren(table);
  drawSplit(p);
  drawWaves(p.waves);
  $("waves_source").textContent = `waves: ${p.waves.source}`;
}

function drawSplit(p) {
  const c = $("split"), g = c.getContext("2d");
  const W = c.cssWidth, H = c.cssHeight;
  g.clearRect(0, 0, W, H);
  const parts = [
    ["interface", p.eta_frag, "#d95f02"],
    ["radiated", p.eta_rad, "#1b9e77"],
    ["not delivered", Math.max(0, 1 - p.eta_frag - p.eta_rad), "#9aa3b5"],
  ];
  const x0 = 8, w = W - 16, y = 6, h = 20;
  let x = x0;
  g.font = "12px system-ui, sans-serif";
  g.textBaseline = "middle";
  parts.forEach(([name, v, col], i) => {
    g.fillStyle = col;
    g.fillRect(x, y, v * w, h);
    x += v * w;
    const ly = y + h + 12 + i * 16;
    g.fillRect(x0, ly - 5, 10, 10);
    g.fillStyle = "#222";
    g.fillText(`${name}: ${(100 * v).toFixed(1)} % of the impact energy`, x0 + 16, ly);
  });
  g.strokeStyle = "#333";
  g.strokeRect(x0 + 0.5, y + 0.5, w, h);
}

function drawWaves(wv) {
  const c = $("waves"), g = c.getContext("2d");
  const W = c.cssWidth, H = c.cssHeight;
  const p = { x: 48, y: 24, w: W - 60, h: H - 64 };
  g.clearRect(0, 0, W, H);
  const all = [...wv.incident, ...wv.transmitted, ...wv.reflected];
  let lo = Math.min(...all), hi = Math.max(...all);
  if (!(hi > lo)) { lo -= 1; hi += 1; }
  const pad = 0.05 * (hi - lo);
  lo -= pad; hi += pad;
  const t0 = wv.t[0], t1 = wv.t[wv.t.length - 1] || 1;
  const X = (t) => p.x + ((t - t0) / (t1 - t0)) * p.w;
  const Y = (f) => p.y + (1 - (f - lo) / (hi - lo)) * p.h;
  g.strokeStyle = "#333";
  g.lineWidth = 1;
  g.strokeRect(p.x + 0.5, p.y + 0.5, p.w, p.h);
  g.font = "11px system-ui, sans-serif";
  g.fillStyle = "#222";
  g.textAlign = "center";
  g.textBaseline = "top";
  for (const v of ticks(t0, t1, false, 6)) g.fillText(fmt(v), X(v), p.y + p.h + 4);
  g.textAlign = "right";
  g.textBaseline = "middle";
  for (const v of ticks(lo, hi, false, 5)) {
    g.fillText(fmt(v), p.x - 4, Y(v));
    g.strokeStyle = "#eee";
    g.beginPath(); g.moveTo(p.x + 1, Y(v)); g.lineTo(p.x + p.w, Y(v)); g.stroke();
  }
  g.textAlign = "center";
  g.textBaseline = "bottom";
  g.font = "12px system-ui, sans-serif";
  g.fillText("τ = t / T*", p.x + p.w / 2, H - 4);
  const series = [
    ["incident f_i", wv.incident, "#1f4fb4"],
    ["transmitted f_t", wv.transmitted, "#d95f02"],
    ["reflected f_r", wv.reflected, "#1b9e77"],
  ];
  series.forEach(([name, f, col], i) => {
    g.strokeStyle = col;
    g.lineWidth = 1.6;
    g.beginPath();
    f.forEach((v, k) => (k ? g.lineTo(X(wv.t[k]), Y(v)) : g.moveTo(X(wv.t[k]), Y(v))));
    g.stroke();
    g.fillStyle = col;
    g.textAlign = "left";
    g.textBaseline = "middle";
    const lx = p.x - 40 + i * ((W - p.x + 40) / 3);
    g.fillRect(lx, 9, 14, 3);
    g.fillText(name, lx + 18, 11);
  });
  g.save();
  g.translate(11, p.y + p.h / 2);
  g.rotate(-Math.PI / 2);
  g.textAlign = "center";
  g.fillStyle = "#222";
  g.fillText("force / F*", 0, 0);
  g.restore();
}

// --- interaction --------------------------------------------------------------------------

// The grid node under a canvas point, from the drawn data.
function nodeAt(mx, my) {
  const d = app.data, r = ranges(), p = plotRect();
  if (!d || mx < p.x || mx > p.x + p.w || my < p.y || my > p.y + p.h) return null;
  const k = unfrac((mx - p.x) / p.w, r.klo, r.khi, r.klog);
  const l = unfrac(1 - (my - p.y) / p.h, r.llo, r.lhi, r.llog);
  const j = Math.round(frac(k, d.kappa.lo, d.kappa.hi, d.kappa.log) * (d.nk - 1));
  const i = Math.round(frac(l, d.lambda.lo, d.lambda.hi, d.lambda.log) * (d.nl - 1));
  if (!(j >= 0 && j < d.nk && i >= 0 && i < d.nl)) return null;
  if (!d.values) wantValues(d);
  const value = d.values ? d.values[i * d.nk + j] : undefined;
  return { i, j, kappa: axisValue(d.kappa, j), lambda: axisValue(d.lambda, i), value };
}

function readout(node) {
  const el = $("readout");
  if (!node) {
    el.textContent = "move over the map";
    delete el.dataset.kappa;
    delete el.dataset.lambda;
    delete el.dataset.value;
    return;
  }
  el.dataset.kappa = String(node.kappa);
  el.dataset.lambda = String(node.lambda);
  if (node.value === undefined) delete el.dataset.value;
  else el.dataset.value = String(node.value);
  const value = node.value === undefined ? "…" : node.value.toPrecision(7);
  el.textContent = `κ = ${node.kappa.toPrecision(6)}   λ = ${node.lambda.toPrecision(6)}   ` +
    `${QUANTITY[app.data.quantity]} = ${value}${app.data.coarse ? "  (coarse)" : ""}`;
}

function mouse(e) {
  const b = canvas.getBoundingClientRect();
  return [e.clientX - b.left, e.clientY - b.top];
}

// Sets the view's ranges from fractions of the current one (clamped to the model's range).
function setRange(axis, f0, f1) {
  const s = app.state, r = ranges();
  const [lo, hi, log] = axis === "kappa" ? [r.klo, r.khi, r.klog] : [r.llo, r.lhi, r.llog];
  let a = unfrac(f0, lo, hi, log), b = unfrac(f1, lo, hi, log);
  const [min, max] = axis === "kappa" ? [1e-6, 1e6] : [log ? 1e-6 : 0, 100];
  if (a < min) { b = log ? b * (min / a) : b + (min - a); a = min; }
  if (b > max) { a = log ? a * (max / b) : a - (b - max); b = max; }
  a = Math.max(a, min);
  if (!(b > a)) return;
  s[`${axis}_lo`] = String(parseFloat(a.toPrecision(6)));
  s[`${axis}_hi`] = String(parseFloat(b.toPrecision(6)));
}

let drag = null;
canvas.addEventListener("pointerdown", (e) => {
  const [x, y] = mouse(e);
  drag = { x, y, moved: false, start: { ...app.state } };
  canvas.setPointerCapture(e.pointerId);
});
canvas.addEventListener("pointermove", (e) => {
  const [x, y] = mouse(e);
  app.hover = [x, y];
  if (drag) {
    const dx = x - drag.x, dy = y - drag.y;
    if (Math.abs(dx) + Math.abs(dy) > 3) drag.moved = true;
    if (drag.moved) {
      const p = plotRect();
      Object.assign(app.state, drag.start);
      setRange("kappa", -dx / p.w, 1 - dx / p.w);
      setRange("lambda", dy / p.h, 1 + dy / p.h);
      syncControls();
      draw();
      schedule(40);
    }
  }
  readout(nodeAt(x, y));
});
canvas.addEventListener("pointerup", (e) => {
  const [x, y] = mouse(e);
  const wasClick = drag && !drag.moved;
  drag = null;
  if (wasClick) {
    const n = nodeAt(x, y);
    if (n) {
      app.state.pin = { kappa: n.kappa, lambda: n.lambda };
      writeUrl();
      draw();
      loadPoint();
    }
  }
});
canvas.addEventListener("pointerleave", () => {
  app.hover = null;
  readout(null);
});
canvas.addEventListener("wheel", (e) => {
  e.preventDefault();
  const [x, y] = mouse(e);
  const p = plotRect();
  const fx = (x - p.x) / p.w, fy = 1 - (y - p.y) / p.h;
  const z = Math.pow(1.0015, e.deltaY); // > 1 zooms out
  setRange("kappa", fx - fx * z, fx + (1 - fx) * z);
  setRange("lambda", fy - fy * z, fy + (1 - fy) * z);
  syncControls();
  draw();
  schedule(60);
}, { passive: false });

// --- controls -----------------------------------------------------------------------------

const TEXT = ["kappa_lo", "kappa_hi", "lambda_lo", "lambda_hi", "contours", "param", "gamma", "bit_length", "passes"];
const SELECT = ["quantity", "objective", "colormap", "pulse", "backend"];
const CHECK = ["kappa_log", "lambda_log", "log_color", "ridge"];

function syncControls() {
  const s = app.state;
  for (const k of TEXT.concat(SELECT)) $(k).value = s[k];
  for (const k of CHECK) $(k).checked = s[k];
  $("n").value = String(s.nk);
  $("param").disabled = !(s.pulse in PARAM_DEFAULT);
}

function readControls(changed) {
  const s = app.state;
  for (const k of TEXT) s[k] = $(k).value.trim();
  for (const k of SELECT) s[k] = $(k).value;
  for (const k of CHECK) s[k] = $(k).checked;
  s.nk = s.nl = Number($("n").value);
  if (changed === "pulse") s.param = PARAM_DEFAULT[s.pulse] || "";
  if (changed === "kappa_log" && s.kappa_log && !(Number(s.kappa_lo) > 0)) s.kappa_lo = "0.01";
  if (changed === "lambda_log" && s.lambda_log && !(Number(s.lambda_lo) > 0)) s.lambda_lo = "0.01";
  if (s.gamma === "") s.gamma = "inf";
}

$("controls").addEventListener("change", (e) => {
  const model = modelQuery(app.state, new URLSearchParams()).toString();
  readControls(e.target.id);
  syncControls();
  if (e.target.id === "colormap" && app.data) {
    // Colours only: no new values needed.
    colourImage(app.data);
    writeUrl();
    draw();
    return;
  }
  schedule(0);
  // The pinned case follows the model (whichever control's change event read it).
  if (app.state.pin && modelQuery(app.state, new URLSearchParams()).toString() !== model) loadPoint();
});
$("controls").addEventListener("submit", (e) => e.preventDefault());
$("unpin").addEventListener("click", () => {
  app.state.pin = null;
  $("case").hidden = true;
  writeUrl();
  draw();
});

async function start() {
  for (const id of ["map", "split", "waves"]) setupCanvas($(id));
  syncControls();
  const resp = await fetch("/api/lut");
  app.luts = await resp.json();
  draw();
  await refresh();
  if (app.state.pin) loadPoint();
}
start();
