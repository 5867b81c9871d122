// Drives `sweetspot explore` in the system's headless Chromium (no browser is downloaded):
// the map draws, a control redraws it, the hover readout equals `sweetspot point --json`, a
// click opens the waves panel, the address round-trips the state, a bad value shows the
// server's message, the export is the figure. Screenshots and timings go to out/.
//
// node explore.test.mjs [path/to/sweetspot]   (default: ../../target/release/sweetspot)
import { spawn, execFileSync } from "node:child_process";
import { mkdtempSync, mkdirSync, rmSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { dirname, join, resolve } from "node:path";
import { fileURLToPath } from "node:url";
import { chromium } from "playwright-core";

const here = dirname(fileURLToPath(import.meta.url));
const bin = resolve(process.argv[2] || join(here, "../../target/release/sweetspot"));
const out = join(here, "out");
mkdirSync(out, { recursive: true });

let failures = 0;
function check(ok, what) {
  console.log(`${ok ? "ok  " : "FAIL"} ${what}`);
  if (!ok) failures++;
}

function startServer() {
  return new Promise((res, rej) => {
    const child = spawn(bin, ["explore", "--port", "0"], { stdio: ["ignore", "pipe", "inherit"] });
    let text = "";
    child.stdout.on("data", (b) => {
      text += b;
      const m = text.match(/http:\/\/[^\s]+\//);
      if (m) res({ child, url: m[0] });
    });
    child.on("exit", (code) => rej(new Error(`explore exited with ${code}`)));
    setTimeout(() => rej(new Error("explore printed no URL in 30 s")), 30000);
  });
}

// Distinct colours in the plot area of the map canvas (not blank: many).
async function plotColours(page) {
  return page.evaluate(() => {
    const c = document.getElementById("map");
    const dpr = window.devicePixelRatio || 1;
    const g = c.getContext("2d");
    const p = window.explore.plotRect();
    const px = g.getImageData((p.x + 2) * dpr, (p.y + 2) * dpr, (p.w - 4) * dpr, (p.h - 4) * dpr).data;
    const seen = new Set();
    let hash = 0;
    for (let i = 0; i < px.length; i += 4 * 7) {
      const v = (px[i] << 16) | (px[i + 1] << 8) | px[i + 2];
      seen.add(v);
      hash = (hash * 31 + v) >>> 0;
    }
    return { distinct: seen.size, hash };
  });
}

// Polls fn(arg) in the page until it is true (waitForFunction evaluates strings, which the
// page's Content-Security-Policy forbids).
async function until(page, fn, arg, timeout = 60000) {
  const end = Date.now() + timeout;
  while (!(await page.evaluate(fn, arg))) {
    if (Date.now() > end) throw new Error(`timed out waiting for ${fn}`);
    await page.waitForTimeout(20);
  }
}

async function waitDrawn(page, since) {
  await until(page,
    (n) => window.explore.drawCount > n && window.explore.data && !window.explore.data.coarse,
    since);
  // The last full-resolution request has completed when lastDrawMs is set after it.
  await page.waitForTimeout(150);
}

const { child, url } = await startServer();
const profile = mkdtempSync(join(tmpdir(), "sweetspot-chromium-"));
const context = await chromium.launchPersistentContext(profile, {
  executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
  headless: true,
  args: ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync"],
  viewport: { width: 1560, height: 900 },
});
const timings = {};
try {
  const page = context.pages()[0] || (await context.newPage());
  const errors = [];
  page.on("pageerror", (e) => errors.push(String(e)));

  // 1. The map draws: a 512 x 512 closed-form view, timed from request to drawn image.
  await page.goto(`${url}?kappa=0.01:100:512:log&lambda=0:1:512`);
  await until(page, () => window.explore.lastDrawMs !== null);
  const first = await plotColours(page);
  check(first.distinct > 40, `the map is drawn (${first.distinct} distinct colours in the plot)`);
  const ms = [], parts = [];
  const REDRAWS = 21;
  for (let k = 0; k < REDRAWS; k++) {
    const n = await page.evaluate(() => window.explore.drawCount);
    // Each redraw is a new view (lambda's upper end moves), so the server computes it: no
    // cached grid.
    await page.fill("#lambda_hi", String(1 + (k + 1) / 1000));
    await page.dispatchEvent("#lambda_hi", "change");
    await waitDrawn(page, n);
    ms.push(await page.evaluate(() => window.explore.lastDrawMs));
    parts.push(await page.evaluate(() => window.explore.lastTiming));
  }
  await page.fill("#lambda_hi", "1");
  await page.dispatchEvent("#lambda_hi", "change");
  await waitDrawn(page, await page.evaluate(() => window.explore.drawCount));
  const mid = (REDRAWS - 1) / 2;
  const median = (key) => parts.map((p) => p[key]).sort((a, b) => a - b)[mid];
  const keys = ["server_parse", "server_compute", "server_colour", "first_byte", "download", "headers", "body", "colour", "draw"];
  const medians = Object.fromEntries(keys.map((k) => [k, median(k)]));
  console.log(`  median parts (ms): ${keys.map((k) => `${k} ${Number(medians[k]).toFixed(1)}`).join(", ")}`);
  ms.sort((a, b) => a - b);
  timings.closed_form_512x512_ms = { redraws: REDRAWS, median: ms[mid], min: ms[0], max: ms[REDRAWS - 1], medians, parts };
  console.log(`512 x 512 closed form, request to drawn image over ${REDRAWS} redraws: median ${ms[mid].toFixed(1)} ms ` +
    `(min ${ms[0].toFixed(1)}, max ${ms[REDRAWS - 1].toFixed(1)})`);
  // Said, not checked: a shared or busy machine's timings are not the page's correctness.
  console.log(`  the 50 ms target is ${ms[mid] < 50 ? "met" : "missed"}`);
  await page.screenshot({ path: join(out, "map.png") });

  // 2. A control change redraws it.
  let n = await page.evaluate(() => window.explore.drawCount);
  const before = await plotColours(page);
  await page.selectOption("#quantity", "eta_rad");
  await waitDrawn(page, n);
  const after = await plotColours(page);
  const q = await page.evaluate(() => window.explore.data.quantity);
  check(q === "eta_rad" && after.hash !== before.hash, "changing the quantity redraws the map");
  n = await page.evaluate(() => window.explore.drawCount);
  await page.selectOption("#colormap", "magma");
  await until(page, (k) => window.explore.drawCount > k, n);
  check((await plotColours(page)).hash !== after.hash, "changing the colormap recolours it");

  // The objective control: the ridge becomes eta_frag's, kappa* = 1/(1 + lambda) on every row
  // (docs/model.md §6), and its legend says so.
  await page.selectOption("#objective", "eta_frag");
  await until(page, () => window.explore.ridge.length > 0 &&
    window.explore.ridgeKey && window.explore.ridgeKey.includes(":eta_frag:"));
  const worst = await page.evaluate(() => Math.max(...window.explore.ridge.flat().map(([k, l]) => Math.abs(k * (1 + l) - 1))));
  check(worst < 1e-5, `the eta_frag ridge lies on kappa = 1/(1 + lambda) (worst ${worst.toExponential(1)})`);
  await page.screenshot({ path: join(out, "objective.png") });
  await page.selectOption("#objective", "eta");
  await until(page, () => window.explore.ridgeKey && window.explore.ridgeKey.includes(":eta:"));

  // Contours at the levels typed.
  n = await page.evaluate(() => window.explore.drawCount);
  await page.fill("#contours", "0.2,0.5");
  await page.dispatchEvent("#contours", "change");
  await until(page, () => window.explore.contours.length === 2);
  const levels = await page.evaluate(() => window.explore.contours.map((c) => [c.level, c.lines.length]));
  check(levels[0][0] === 0.2 && levels.every(([, k]) => k > 0), `contours drawn at ${JSON.stringify(levels)} (level, lines)`);
  await page.screenshot({ path: join(out, "contours.png") });
  await page.fill("#contours", "");
  await page.dispatchEvent("#contours", "change");
  await until(page, () => window.explore.contours.length === 0);

  // 3. The hover readout equals `sweetspot point --json` for that case.
  const box = await page.locator("#map").boundingBox();
  const pr = await page.evaluate(() => window.explore.plotRect());
  const at = (fx, fy) => [box.x + pr.x + fx * pr.w, box.y + pr.y + fy * pr.h];
  await page.mouse.move(...at(0.37, 0.41));
  // The exact values are asked for on the first hover; the readout shows them on arrival.
  await until(page, () => document.getElementById("readout").dataset.value !== undefined);
  const ro = await page.evaluate(() => ({ ...document.getElementById("readout").dataset }));
  const pt = JSON.parse(execFileSync(bin, ["point", "--kappa", ro.kappa, "--lambda", ro.lambda, "--json"]));
  const v = Number(ro.value);
  check(Math.abs(v - pt.eta_rad) <= 1e-6 * Math.abs(pt.eta_rad) + 1e-7,
    `hover at kappa ${ro.kappa}, lambda ${ro.lambda}: ${v} equals point's eta_rad ${pt.eta_rad} (f32)`);

  // 4. A click pins the case and opens its waves.
  await page.mouse.click(...at(0.37, 0.41));
  await page.waitForSelector("#case:not([hidden])");
  await until(page, () => window.explore.point !== null);
  const p = await page.evaluate(() => window.explore.point);
  check(p.kappa === Number(ro.kappa) && p.waves.t.length > 100 && Math.abs(p.eta - pt.eta) < 1e-15,
    `the panel shows the pinned case (eta ${p.eta}) and ${p.waves.t.length} wave samples`);
  const wavesInk = await page.evaluate(() => {
    const c = document.getElementById("waves");
    const px = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
    let ink = 0;
    for (let i = 3; i < px.length; i += 4) if (px[i] > 0) ink++;
    return ink;
  });
  check(wavesInk > 2000, `the waves are drawn (${wavesInk} pixels)`);
  await page.screenshot({ path: join(out, "pinned.png") });

  // 5. The address round-trips the state.
  const shared = page.url();
  const state = await page.evaluate(() => JSON.stringify(window.explore.state));
  const page2 = await context.newPage();
  await page2.goto(shared);
  await until(page2, () => window.explore.lastDrawMs !== null && window.explore.point !== null);
  const state2 = await page2.evaluate(() => JSON.stringify(window.explore.state));
  check(state2 === state, `the address ${shared.slice(url.length)} restores the state`);
  check((await plotColours(page2)).hash === (await plotColours(page)).hash, "and draws the same map");
  await page2.close();

  // 6. A zoom redraws over a smaller range.
  n = await page.evaluate(() => window.explore.drawCount);
  await page.mouse.move(...at(0.5, 0.5));
  await page.mouse.wheel(0, -300);
  await waitDrawn(page, n);
  const zoomed = await page.evaluate(() => window.explore.state);
  check(Number(zoomed.kappa_hi) / Number(zoomed.kappa_lo) < 1e4, `the wheel zooms in (kappa ${zoomed.kappa_lo} to ${zoomed.kappa_hi})`);

  // 7. Multiple reflections (time-stepped): a coarse image first, then the full one.
  n = await page.evaluate(() => window.explore.drawCount);
  await page.fill("#bit_length", "2");
  await page.fill("#passes", "3");
  await page.selectOption("#n", "64"); // its change event reads all three
  await waitDrawn(page, n);
  const drawn = await page.evaluate(() => window.explore.levelsDrawn);
  const solver = await page.evaluate(() => window.explore.data.solver);
  check(JSON.stringify(drawn) === JSON.stringify(["32x32 coarse", "64x64"]) && solver === "time-stepped",
    `a multiple-reflection view is drawn coarse first, then refined (${drawn.join(", ")}; ${solver})`);
  await until(page, () => window.explore.point && Array.isArray(window.explore.point.passes));
  const passes = await page.evaluate(() => window.explore.point.passes.length);
  check(passes >= 1 && passes <= 3, `and the pinned case follows the model (${passes} passes of at most 3)`);
  await page.screenshot({ path: join(out, "reflections.png") });
  n = await page.evaluate(() => window.explore.drawCount);
  await page.fill("#bit_length", "");
  await page.fill("#passes", "");
  await page.selectOption("#n", "512");
  await waitDrawn(page, n);

  // 8. A bad value shows the server's message.
  await page.fill("#gamma", "0.5");
  await page.dispatchEvent("#gamma", "change");
  await page.waitForSelector("#error:not([hidden])");
  const shown = await page.textContent("#error");
  const direct = await page.evaluate(async () => (await (await fetch("/api/map?gamma=0.5")).json()).error);
  check(shown === direct && shown.includes("--gamma"), `a bad gamma shows the server's message: ${shown}`);
  await page.screenshot({ path: join(out, "error.png") });
  await page.fill("#gamma", "inf");
  await page.dispatchEvent("#gamma", "change");
  await page.waitForSelector("#error", { state: "hidden" });

  // 9. The export is the annotated figure as a PNG.
  const href = await page.getAttribute("#export_png", "href");
  const png = await page.evaluate(async (h) => {
    const r = await fetch(h);
    return { type: r.headers.get("Content-Type"), bytes: Array.from(new Uint8Array(await r.arrayBuffer())) };
  }, href);
  writeFileSync(join(out, "export.png"), Buffer.from(png.bytes));
  check(png.type === "image/png" && png.bytes[1] === 0x50 && png.bytes.length > 10000, `export PNG (${png.bytes.length} bytes)`);

  check(errors.length === 0, `no script errors${errors.length ? `: ${errors.join("; ")}` : ""}`);
} finally {
  await context.close();
  child.kill();
  rmSync(profile, { recursive: true, force: true });
  writeFileSync(join(out, "timings.json"), JSON.stringify(timings, null, 2));
}
if (failures) {
  console.log(`${failures} check(s) failed`);
  process.exit(1);
}
console.log("all browser checks passed");
