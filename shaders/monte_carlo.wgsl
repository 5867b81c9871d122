// Monte Carlo over the uncertain inputs of a drilling configuration at one WOB (docs/model.md §10, §11),
// generated, evaluated and reduced on the device. Compiled as common.wgsl, closed_form.wgsl
// (for `closed_form`, docs/model.md §4-5) and this file (src/engine/gpu/pipelines.rs); only this
// file's entry points are used, so closed_form.wgsl's bindings 0..2 stay unbound.
// CPU twin: engine::cpu::monte_carlo / mc_block (f64), same algorithm:
//
// 1. Draw: sample i, uncertain input j takes lane j % 4 of
//    philox4x32_10([i_lo, i_hi, j / 4, 0], [seed_lo, seed_hi]) (sample/rng.rs, in u32 only),
//    mapped to (0, 1) and through the input's inverse CDF (sample/dist.rs).
// 2. The rig's groups kappa, lambda (P 11), the impact energy and the ROP factor, the
//    closed-form objective eta or eta_frag (P 12), energy = eta m_h V0^2/2 and
//    ROP = factor (energy - E_th)^+.
// 3. Reduce: one workgroup per block of MC_BLOCK = 4096 consecutive samples (engine::mc).
//    Each invocation sums (x - shift) and (x - shift)^2 of its 64 samples in f32, then a
//    shared-memory tree gives the block's sums, extremes and counts, written out for the host
//    to add in f64 into its exact accumulators, as the CPU adds its per-block f64 sums.
//    Sketch buckets and eta histogram bins are counted with atomics: in workgroup memory for
//    a window of MC_WINDOW buckets per quantity around the nominal value's bucket (most
//    samples; a same-address atomic in device memory would serialise the whole GPU), in
//    device memory outside it; the window is added to the device counts at the end.
//
// Accuracy (f32 against the CPU's f64): the uniforms are (x + 1/2) 2^-32 and their complement
// (~x + 1/2) 2^-32, each within 2^-24 relative, so both tails of every law are resolved (the
// CPU uses (x + 1/2) 2^-32 in f64); the inverse CDFs then agree to a few f32 ulps, and the
// quantities to the closed form's 5e-6 (closed_form.wgsl) — measured in tests/gpu_mc.rs.

const MC_BLOCK: u32 = 4096u;
const MC_WG: u32 = 64u;
const MC_PER_INVOCATION: u32 = 64u;
// Workgroup sketch window per quantity (buckets), and the sketch's layout (analysis::stats).
const MC_WINDOW: u32 = 512u;
const SKETCH_BUCKETS: u32 = 24578u;
// Top bits (exponent and 8 leading mantissa bits) of 2^-48 and 2^48 as f32 (bias 127).
const SKETCH_LO_TOP: u32 = 20224u;
const SKETCH_HI_TOP: u32 = 44800u;
const ETA_BINS: u32 = 1000u;
// Words per block in `blocks_out`: s1[5], s2[5], min[5], max[5], good, nonfinite.
const BLOCK_WORDS: u32 = 22u;
// Effective slots: the rig's 12 inputs, K_ref, WOB_ref, exponent, then the two table points
// around the WOB (src/engine/gpu/monte_carlo.rs maps the configuration's slots onto them).
const N_SLOTS: u32 = 17u;

const LAW_FIXED: u32 = 0u;
const LAW_POWER: u32 = 1u;
const LAW_TABLE: u32 = 2u;

const OBJECTIVE_ETA: u32 = 0u;
const OBJECTIVE_ETA_FRAG: u32 = 1u;

const D_UNIFORM: u32 = 0u;
const D_NORMAL: u32 = 1u;
const D_LOGNORMAL: u32 = 2u;
const D_TRIANGULAR: u32 = 3u;

struct McParams {
    // The quantities at the nominal inputs (eta, kappa, lambda, energy; rop).
    shift_a: vec4<f32>,
    // First bucket of each quantity's workgroup window.
    win_a: vec4<u32>,
    shift_e: f32,
    win_e: u32,
    key_lo: u32,
    key_hi: u32,
    // First block of this chunk, blocks in it, and the job's sample count n.
    first_block: u32,
    n_blocks: u32,
    n_lo: u32,
    n_hi: u32,
    // Workgroups per row of the 2D dispatch.
    groups_x: u32,
    n_inputs: u32,
    law: u32,
    hole_from_bit: u32,
    // K when the law is fixed; the WOB; the table's interpolation weight.
    stiffness: f32,
    wob: f32,
    table_t: f32,
    // The efficiency reduced and from which energy and ROP come (model::Objective).
    objective: u32,
}

// One uncertain input: its effective slot (N_SLOTS or more: not needed) and its law.
// Uniform: lo, hi - lo. Normal: mean, std, fa, 1 - fa, floor. Lognormal: median, sigma.
// Triangular: lo, hi, (mode - lo)/(hi - lo), (hi - lo)(mode - lo), (hi - lo)(hi - mode).
struct McInput {
    slot: u32,
    kind: u32,
    p0: f32,
    p1: f32,
    p2: f32,
    p3: f32,
    p4: f32,
    _pad0: u32,
}

@group(0) @binding(8) var<uniform> mp: McParams;
@group(0) @binding(9) var<storage, read> inputs: array<McInput>;
// The effective slots at the nominal inputs.
@group(0) @binding(10) var<storage, read> base: array<f32>;
@group(0) @binding(11) var<storage, read_write> blocks_out: array<u32>;
@group(0) @binding(12) var<storage, read_write> sketch: array<atomic<u32>>;
@group(0) @binding(13) var<storage, read_write> hist: array<atomic<u32>>;

var<workgroup> w_sketch: array<atomic<u32>, 2560>;
var<workgroup> w_hist: array<atomic<u32>, 1000>;
var<workgroup> w_red: array<f32, 320>;
var<workgroup> w_count: array<atomic<u32>, 2>;

// ---- Philox4x32-10 (sample/rng.rs): the 64-bit product from 16-bit halves.
fn mulhilo(a: u32, b: u32) -> vec2<u32> {
    let a0 = a & 0xffffu;
    let a1 = a >> 16u;
    let b0 = b & 0xffffu;
    let b1 = b >> 16u;
    let p00 = a0 * b0;
    let p01 = a0 * b1;
    let p10 = a1 * b0;
    let p11 = a1 * b1;
    let mid = (p00 >> 16u) + (p01 & 0xffffu) + (p10 & 0xffffu);
    let hi = p11 + (p01 >> 16u) + (p10 >> 16u) + (mid >> 16u);
    return vec2<u32>(hi, a * b);
}

fn philox4x32_10(ctr: vec4<u32>, key: vec2<u32>) -> vec4<u32> {
    var c = ctr;
    var k = key;
    for (var r = 0u; r < 10u; r++) {
        if (r > 0u) {
            k = k + vec2<u32>(0x9E3779B9u, 0xBB67AE85u);
        }
        let m0 = mulhilo(0xD2511F53u, c.x);
        let m1 = mulhilo(0xCD9E8D57u, c.z);
        c = vec4<u32>(m1.x ^ c.y ^ k.x, m1.y, m0.x ^ c.w ^ k.y, m0.y);
    }
    return c;
}

// ---- Inverse CDFs (sample/dist.rs), on u and its complement v = 1 - u.

// Acklam's inverse normal CDF at p, with q = 1 - p for the upper tail (sample/dist.rs).
// The central rational A(r) c / B(r), r = c^2, is evaluated in factored form,
// (a0/b0) c prod (r - ra_k)/(r - rb_k), from the real roots of A and B (all above the
// band's largest r = 0.2256, computed from the coefficients in f64): the same function,
// but Horner's form in f32 loses up to 3e-4 of z to the cancelling coefficients, the
// factored form about 8e-7 (measured against the f64 rational over the band).
fn normal_quantile(p: f32, q: f32) -> f32 {
    let p_low = 0.02425;
    if (p >= p_low && q >= p_low) {
        let c = p - 0.5;
        let r = c * c;
        return 0.7287017822933365 * c
            * ((r - 4.050984980934816) / (r - 1.6056499114419958))
            * ((r - 0.6353590484602254) / (r - 0.5095656108263417))
            * ((r - 0.3480025512811023) / (r - 0.3258703616431462))
            * ((r - 0.276853979144488) / (r - 0.2715739763408408))
            * ((r - 0.25463673320887575) / (r - 0.25351871021661615));
    }
    let lower = p < 0.5;
    let pt = select(q, p, lower);
    let sign = select(-1.0, 1.0, lower);
    let t = sqrt(-2.0 * log(pt));
    return sign * (((((-7.784894002430293e-03 * t - 3.223964580411365e-01) * t
        - 2.400758277161838e+00) * t - 2.549732539343734e+00) * t
        + 4.374664141464968e+00) * t + 2.938163982698783e+00)
        / ((((7.784695709041462e-03 * t + 3.224671290700398e-01) * t
        + 2.445134137142996e+00) * t + 3.754408661907416e+00) * t + 1.0);
}

fn quantile(d: McInput, x: u32) -> f32 {
    // (x + 1/2) 2^-32 and (~x + 1/2) 2^-32 = 1 - u: both strictly positive.
    let u = (f32(x) + 0.5) * 2.3283064365386963e-10;
    let v = (f32(~x) + 0.5) * 2.3283064365386963e-10;
    switch d.kind {
        case D_NORMAL: {
            // Truncated below: p = Fa + u (1 - Fa), 1 - p = (1 - Fa) v.
            let z = normal_quantile(d.p2 + u * d.p3, d.p3 * v);
            return max(d.p0 + d.p1 * z, d.p4);
        }
        case D_LOGNORMAL: {
            return d.p0 * exp(d.p1 * normal_quantile(u, v));
        }
        case D_TRIANGULAR: {
            if (u < d.p2) {
                return d.p0 + sqrt(u * d.p3);
            }
            return d.p1 - sqrt(v * d.p4);
        }
        default: {
            return d.p0 + u * d.p1;
        }
    }
}

// ---- One sample.

struct Sample {
    q: array<f32, 5>,
}

// The effective slots as named values (sample/space.rs order; k_lo, k_hi: the table's points
// around the WOB). Named fields, not an array, so that they stay in registers: an array
// indexed by the input's slot would live in local memory on most GPUs.
struct Slots {
    hammer_mass: f32,
    impact_velocity: f32,
    frequency: f32,
    bit_modulus: f32,
    bit_density: f32,
    bit_area: f32,
    rock_modulus: f32,
    rock_density: f32,
    rock_area: f32,
    specific_energy: f32,
    threshold: f32,
    hole_area: f32,
    stiffness_ref: f32,
    wob_ref: f32,
    exponent: f32,
    k_lo: f32,
    k_hi: f32,
}

// Slot `s` of `v` (s >= N_SLOTS: none). The slot is the same for every invocation.
fn set_slot(v: ptr<function, Slots>, s: u32, x: f32) {
    switch s {
        case 0u: { (*v).hammer_mass = x; }
        case 1u: { (*v).impact_velocity = x; }
        case 2u: { (*v).frequency = x; }
        case 3u: { (*v).bit_modulus = x; }
        case 4u: { (*v).bit_density = x; }
        case 5u: { (*v).bit_area = x; }
        case 6u: { (*v).rock_modulus = x; }
        case 7u: { (*v).rock_density = x; }
        case 8u: { (*v).rock_area = x; }
        case 9u: { (*v).specific_energy = x; }
        case 10u: { (*v).threshold = x; }
        case 11u: { (*v).hole_area = x; }
        case 12u: { (*v).stiffness_ref = x; }
        case 13u: { (*v).wob_ref = x; }
        case 14u: { (*v).exponent = x; }
        case 15u: { (*v).k_lo = x; }
        case 16u: { (*v).k_hi = x; }
        default: {}
    }
}

fn slot_value(v: Slots, s: u32) -> f32 {
    switch s {
        case 0u: { return v.hammer_mass; }
        case 1u: { return v.impact_velocity; }
        case 2u: { return v.frequency; }
        case 3u: { return v.bit_modulus; }
        case 4u: { return v.bit_density; }
        case 5u: { return v.bit_area; }
        case 6u: { return v.rock_modulus; }
        case 7u: { return v.rock_density; }
        case 8u: { return v.rock_area; }
        case 9u: { return v.specific_energy; }
        case 10u: { return v.threshold; }
        case 11u: { return v.hole_area; }
        case 12u: { return v.stiffness_ref; }
        case 13u: { return v.wob_ref; }
        case 14u: { return v.exponent; }
        case 15u: { return v.k_lo; }
        default: { return v.k_hi; }
    }
}

// Draws sample (i_lo, i_hi) of stream 0 into the uncertain slots of `v`.
fn draw(v: ptr<function, Slots>, i_lo: u32, i_hi: u32) {
    draw_stream(v, i_lo, i_hi, 0u);
}

// Draws sample (i_lo, i_hi) of stream `stream` (the counter's 4th word, Space::draw's
// `stream`: 0 for Saltelli's A, 1 for B) into the uncertain slots of `v`.
fn draw_stream(v: ptr<function, Slots>, i_lo: u32, i_hi: u32, stream: u32) {
    var words = vec4<u32>(0u);
    let key = vec2<u32>(mp.key_lo, mp.key_hi);
    for (var j = 0u; j < mp.n_inputs; j++) {
        if ((j & 3u) == 0u) {
            words = philox4x32_10(vec4<u32>(i_lo, i_hi, j >> 2u, stream), key);
        }
        let d = inputs[j];
        set_slot(v, d.slot, quantile(d, words[j & 3u]));
    }
}

// The five quantities of a slot vector at the job's WOB.
fn evaluate(v: Slots) -> Sample {
    return evaluate_at(v, mp.wob);
}

// The five quantities of a slot vector at `wob` (Rig::groups, impact_energy, rop_factor;
// P 11, 12); a fixed or table law's K is the job's (at mp.wob).
fn evaluate_at(v: Slots, wob: f32) -> Sample {
    var k = mp.stiffness;
    if (mp.law == LAW_POWER) {
        // K = K_ref (wob/wob_ref)^p
        k = v.stiffness_ref * pow(wob / v.wob_ref, v.exponent);
    } else if (mp.law == LAW_TABLE) {
        k = v.k_lo + mp.table_t * (v.k_hi - v.k_lo);
    }
    let hole = select(v.hole_area, v.bit_area, mp.hole_from_bit != 0u);
    // kappa = K m_h/(rho_b E_b A_b^2), lambda = A_b/A_r sqrt(E_b rho_b/(E_r rho_r)) (P 11)
    let kappa = k * v.hammer_mass / (v.bit_density * v.bit_modulus * v.bit_area * v.bit_area);
    let lambda = v.bit_area / v.rock_area
        * sqrt(v.bit_modulus * v.bit_density / (v.rock_modulus * v.rock_density));
    // The incident energy m_h V0^2/2 and the ROP factor 3600 f/(SE A_hole).
    let e0 = 0.5 * v.hammer_mass * v.impact_velocity * v.impact_velocity;
    let factor = 3600.0 * v.frequency / (v.specific_energy * hole);
    // The objective: eta = eta_frag + eta_rad (the paper's), or eta_frag alone (docs/model.md §6).
    let cf = closed_form(kappa, lambda);
    let eta = select(cf.eta, cf.eta_frag, mp.objective == OBJECTIVE_ETA_FRAG);
    let energy = eta * e0;
    var s: Sample;
    s.q = array<f32, 5>(eta, kappa, lambda, energy, factor * max(energy - v.threshold, 0.0));
    return s;
}

fn finite(x: f32) -> bool {
    return (bitcast<u32>(x) & 0x7fffffffu) < 0x7f800000u;
}

// The sketch bucket of a finite f32, equal to analysis::stats::sketch_bucket of the same
// value as f64: a positive normal f32 2^(e-127) (1 + m 2^-23) has f64 exponent field
// e - 127 + 1023 and the same leading mantissa bits, so the f64 index
// ((e + 896) << 8 | m >> 15) - ((1023 - 48) << 8) + 1 is (e << 8 | m >> 15) - ((127 - 48) << 8) + 1.
// Subnormals, zero and negatives fall below 2^-48: bucket 0, as on the CPU.
fn sketch_bucket(x: f32) -> u32 {
    let b = bitcast<u32>(x);
    if (b >= 0x80000000u) {
        return 0u;
    }
    let top = b >> 15u;
    if (top < SKETCH_LO_TOP) {
        return 0u;
    }
    if (top >= SKETCH_HI_TOP) {
        return SKETCH_BUCKETS - 1u;
    }
    return top - SKETCH_LO_TOP + 1u;
}

fn shift_of(q: u32) -> f32 {
    return select(mp.shift_a[min(q, 3u)], mp.shift_e, q == 4u);
}

fn win_of(q: u32) -> u32 {
    return select(mp.win_a[min(q, 3u)], mp.win_e, q == 4u);
}

fn base_slots() -> Slots {
    var v: Slots;
    for (var s = 0u; s < N_SLOTS; s++) {
        set_slot(&v, s, base[s]);
    }
    return v;
}

// Tree reduction of w_red (5 rows of MC_WG) into element 0 of each row: sums or extremes.
fn reduce_rows(lid: u32, op: u32) {
    for (var stride = MC_WG / 2u; stride > 0u; stride = stride / 2u) {
        workgroupBarrier();
        if (lid < stride) {
            for (var q = 0u; q < 5u; q++) {
                let a = w_red[q * MC_WG + lid];
                let b = w_red[q * MC_WG + lid + stride];
                var r = a + b;
                if (op == 1u) {
                    r = min(a, b);
                } else if (op == 2u) {
                    r = max(a, b);
                }
                w_red[q * MC_WG + lid] = r;
            }
        }
    }
    workgroupBarrier();
}

@compute @workgroup_size(64)
fn mc_main(@builtin(local_invocation_index) lid: u32, @builtin(workgroup_id) wg: vec3<u32>) {
    let local_block = wg.y * mp.groups_x + wg.x;
    if (local_block >= mp.n_blocks) {
        return;
    }
    for (var k = lid; k < 5u * MC_WINDOW; k += MC_WG) {
        atomicStore(&w_sketch[k], 0u);
    }
    for (var k = lid; k < ETA_BINS; k += MC_WG) {
        atomicStore(&w_hist[k], 0u);
    }
    if (lid < 2u) {
        atomicStore(&w_count[lid], 0u);
    }
    workgroupBarrier();

    let b = mp.first_block + local_block;
    // Sample index i = b 4096 + k as (lo, hi) words.
    let i_hi = b >> 20u;
    let lo_base = b << 12u;
    // The extremes start at +-f32::MAX (a compiler may assume no infinities); a block with
    // no finite sample reports them and the host ignores them (good = 0).
    let inf = 3.4028235e38;
    var s1 = array<f32, 5>(0.0, 0.0, 0.0, 0.0, 0.0);
    var s2 = array<f32, 5>(0.0, 0.0, 0.0, 0.0, 0.0);
    var lo = array<f32, 5>(inf, inf, inf, inf, inf);
    var hi = array<f32, 5>(-inf, -inf, -inf, -inf, -inf);
    var good = 0u;
    var bad = 0u;
    var v = base_slots();
    for (var r = 0u; r < MC_PER_INVOCATION; r++) {
        let i_lo = lo_base | (r * MC_WG + lid);
        if (i_hi > mp.n_hi || (i_hi == mp.n_hi && i_lo >= mp.n_lo)) {
            break;
        }
        draw(&v, i_lo, i_hi);
        let s = evaluate(v);
        if (!(finite(s.q[0]) && finite(s.q[1]) && finite(s.q[2]) && finite(s.q[3])
            && finite(s.q[4]))) {
            bad += 1u;
            continue;
        }
        good += 1u;
        for (var q = 0u; q < 5u; q++) {
            let x = s.q[q];
            let d = x - shift_of(q);
            s1[q] += d;
            s2[q] += d * d;
            lo[q] = min(lo[q], x);
            hi[q] = max(hi[q], x);
            let bk = sketch_bucket(x);
            let w = bk - win_of(q);
            if (w < MC_WINDOW) {
                atomicAdd(&w_sketch[q * MC_WINDOW + w], 1u);
            } else {
                atomicAdd(&sketch[q * SKETCH_BUCKETS + bk], 1u);
            }
        }
        // analysis::stats::Histogram::bin over [0, 1).
        let bin = min(u32(max(s.q[0] * f32(ETA_BINS), 0.0)), ETA_BINS - 1u);
        atomicAdd(&w_hist[bin], 1u);
    }
    atomicAdd(&w_count[0], good);
    atomicAdd(&w_count[1], bad);

    let out = local_block * BLOCK_WORDS;
    // s1, s2, min, max of the block: four tree reductions through w_red.
    for (var f = 0u; f < 4u; f++) {
        workgroupBarrier();
        for (var q = 0u; q < 5u; q++) {
            var x = s1[q];
            if (f == 1u) {
                x = s2[q];
            } else if (f == 2u) {
                x = lo[q];
            } else if (f == 3u) {
                x = hi[q];
            }
            w_red[q * MC_WG + lid] = x;
        }
        reduce_rows(lid, select(f - 1u, 0u, f < 2u));
        if (lid == 0u) {
            for (var q = 0u; q < 5u; q++) {
                blocks_out[out + f * 5u + q] = bitcast<u32>(w_red[q * MC_WG]);
            }
        }
    }
    workgroupBarrier();
    if (lid == 0u) {
        blocks_out[out + 20u] = atomicLoad(&w_count[0]);
        blocks_out[out + 21u] = atomicLoad(&w_count[1]);
    }
    for (var k = lid; k < 5u * MC_WINDOW; k += MC_WG) {
        let c = atomicLoad(&w_sketch[k]);
        if (c != 0u) {
            let q = k / MC_WINDOW;
            atomicAdd(&sketch[q * SKETCH_BUCKETS + win_of(q) + k % MC_WINDOW], c);
        }
    }
    for (var k = lid; k < ETA_BINS; k += MC_WG) {
        let c = atomicLoad(&w_hist[k]);
        if (c != 0u) {
            atomicAdd(&hist[k], c);
        }
    }
}

// Debug entry point: for samples first_block * 4096 + t, t < n_lo, the drawn effective slots
// and the five quantities (N_SLOTS + 5 = BLOCK_WORDS words per sample, as f32 bits).
@compute @workgroup_size(64)
fn mc_draws(@builtin(global_invocation_id) gid: vec3<u32>) {
    let t = gid.y * mp.groups_x * MC_WG + gid.x;
    if (t >= mp.n_lo) {
        return;
    }
    // The sample index as a 64-bit (lo, hi) pair: first_block 4096 + t.
    let lo_base = mp.first_block << 12u;
    let i_lo = lo_base + t;
    let i_hi = (mp.first_block >> 20u) + select(0u, 1u, i_lo < lo_base);
    var v = base_slots();
    draw(&v, i_lo, i_hi);
    let s = evaluate(v);
    let o = t * BLOCK_WORDS;
    for (var k = 0u; k < N_SLOTS; k++) {
        blocks_out[o + k] = bitcast<u32>(slot_value(v, k));
    }
    for (var q = 0u; q < 5u; q++) {
        blocks_out[o + N_SLOTS + q] = bitcast<u32>(s.q[q]);
    }
}
