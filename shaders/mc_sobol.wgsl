// A Saltelli design on the device (docs/model.md §11): for each sample i of a chunk, the
// vectors A_i, B_i and AB_i^j (A_i with uncertain input j taken from B_i), one invocation per
// vector, each evaluated at the job's WOB or at its own sweet spot over the WOB range.
// Compiled as common.wgsl, closed_form.wgsl, monte_carlo.wgsl (its draw, quantile and
// evaluate_at; its bindings 11..13 stay unbound) and this file (src/engine/gpu/pipelines.rs).
// CPU twin: engine::cpu::mc_sobol (f64), same algorithm except the maximiser's refinement:
//
// 1. Draw: A_i is stream 0 of the generator, B_i stream 1 (philox counter word 3, as
//    Space::draw's `stream`); AB_i^j takes input j's word from stream 1, the rest from 0.
// 2. With a range, the sweet spot: ROP at SOBOL_SCAN points evenly spaced in ln(WOB) over
//    [ln lo, ln hi] (the ends exact), then SOBOL_ZOOM levels of 8 more points, k h/4 for
//    k = +-1..4 around the best so far (h the previous spacing, clamped to the range); each
//    level keeps its centre on a tie. The CPU's golden section refines the bracket to 1e-9 in
//    f64 instead; in f32 the ROP's values cannot place a flat maximum better than the bound of
//    docs/model.md §11, which this grid reaches with 240 evaluations.
// 3. The vector's quantities at the job's WOB, or at its sweet spot (`at_spot`), and the
//    sweet spot's WOB and range end (0 inside, 1 low, 2 high); then its ROP at each WOB of
//    `curve` (`wob --mc`'s bands), if any.

const SOBOL_SCAN: u32 = 192u;
const SOBOL_ZOOM: u32 = 6u;
// u32 words per vector in `design_out`: q[5], the sweet-spot WOB, its range end, padding.
const SOBOL_WORDS: u32 = 8u;

struct SobolParams {
    // First sample of this dispatch as (lo, hi) words.
    first_lo: u32,
    first_hi: u32,
    // Vectors in this dispatch (samples x per_sample) and vectors per sample (d + 2, or 1).
    count: u32,
    per_sample: u32,
    // Workgroups per row of the 2D dispatch.
    groups_x: u32,
    // Evaluate at the sweet spot (1) or at mp.wob (0); search the range (1) or not (0).
    at_spot: u32,
    search: u32,
    _pad0: u32,
    // ln of the range's ends, and the ends themselves.
    ln_lo: f32,
    ln_hi: f32,
    wob_lo: f32,
    wob_hi: f32,
    // WOBs of the ROP curve (`curve`), written after each vector's SOBOL_WORDS words.
    curve_n: u32,
    _pad1: u32,
    _pad2: u32,
    _pad3: u32,
}

@group(0) @binding(14) var<uniform> sp: SobolParams;
@group(0) @binding(15) var<storage, read_write> design_out: array<u32>;
@group(0) @binding(16) var<storage, read> curve: array<f32>;

// Vector `vec` of sample (i_lo, i_hi): 0 = A (stream 0), 1 = B (stream 1), 2 + j = AB^j.
fn draw_vector(v: ptr<function, Slots>, i_lo: u32, i_hi: u32, vec: u32) {
    draw_stream(v, i_lo, i_hi, select(0u, 1u, vec == 1u));
    if (vec >= 2u) {
        // Input j of B: word j / 4 of stream 1, lane j % 4.
        let j = vec - 2u;
        let key = vec2<u32>(mp.key_lo, mp.key_hi);
        let words = philox4x32_10(vec4<u32>(i_lo, i_hi, j >> 2u, 1u), key);
        let d = inputs[j];
        set_slot(v, d.slot, quantile(d, words[j & 3u]));
    }
}

fn rop_at(v: Slots, x: f32) -> f32 {
    return evaluate_at(v, exp(x)).q[4];
}

// ln(WOB) of the largest ROP over [ln_lo, ln_hi] (step 2 above).
fn sweet_x(v: Slots) -> f32 {
    let a = sp.ln_lo;
    let b = sp.ln_hi;
    var h = (b - a) / f32(SOBOL_SCAN - 1u);
    var best_x = a;
    var best_r = -3.4028235e38;
    for (var i = 0u; i < SOBOL_SCAN; i++) {
        let x = select(a + h * f32(i), b, i == SOBOL_SCAN - 1u);
        let r = rop_at(v, x);
        if (r > best_r) {
            best_r = r;
            best_x = x;
        }
    }
    for (var l = 0u; l < SOBOL_ZOOM; l++) {
        let c = best_x;
        let step = 0.25 * h;
        for (var k = 1u; k <= 4u; k++) {
            for (var side = 0u; side < 2u; side++) {
                let off = select(-1.0, 1.0, side == 1u) * f32(k) * step;
                let x = clamp(c + off, a, b);
                let r = rop_at(v, x);
                if (r > best_r) {
                    best_r = r;
                    best_x = x;
                }
            }
        }
        h = step;
    }
    return best_x;
}

@compute @workgroup_size(64)
fn mc_sobol(@builtin(global_invocation_id) gid: vec3<u32>) {
    let t = gid.y * sp.groups_x * 64u + gid.x;
    if (t >= sp.count) {
        return;
    }
    let s = t / sp.per_sample;
    let vec = t - s * sp.per_sample;
    // Sample first + s as a 64-bit (lo, hi) pair.
    let i_lo = sp.first_lo + s;
    let i_hi = sp.first_hi + select(0u, 1u, i_lo < s);
    var v = base_slots();
    draw_vector(&v, i_lo, i_hi, vec);
    var wob = mp.wob;
    var spot = 0.0;
    var end = 0u;
    if (sp.search != 0u) {
        let x = sweet_x(v);
        spot = exp(x);
        if (x <= sp.ln_lo) {
            spot = sp.wob_lo;
            end = 1u;
        } else if (x >= sp.ln_hi) {
            spot = sp.wob_hi;
            end = 2u;
        }
        if (sp.at_spot != 0u) {
            wob = spot;
        }
    }
    let q = evaluate_at(v, wob);
    let o = t * (SOBOL_WORDS + sp.curve_n);
    for (var k = 0u; k < 5u; k++) {
        design_out[o + k] = bitcast<u32>(q.q[k]);
    }
    design_out[o + 5u] = bitcast<u32>(spot);
    design_out[o + 6u] = end;
    design_out[o + 7u] = 0u;
    for (var k = 0u; k < sp.curve_n; k++) {
        design_out[o + SOBOL_WORDS + k] = bitcast<u32>(evaluate_at(v, curve[k]).q[4]);
    }
}
