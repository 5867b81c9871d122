// The misfit kernel (docs/model.md §12) in f32, one (kappa, lambda) case of a grid per
// invocation. CPU twin: engine::misfit::misfit_case, same algorithm: run the time-stepped
// solver (solver.wgsl) over a uniform record of nodes k h driven by the measured incident
// wave, and at every node k of the compared range [lo, hi) add (f_r,model - y_s[k])^2 to the
// accumulator of each candidate shift s (f_r = f_t - f_i, node 0 untouched: f_r = -f_i);
// the result is the least accumulator and its shift index. (The twin's switch-free fast paths,
// engine::misfit::Stepper, are the solver's own formulas; here every step is solver.wgsl's.)
//
// Segments, as transient.wgsl: one dispatch advances every case of a chunk over the steps
// [k_begin, k_end) (MisfitParams, one per segment at a dynamic offset), the solver state and
// the accumulators kept in `state` in between. Loop budget on llvmpipe (transient.wgsl's
// header): per step at most 160 iterations of the solver plus `shifts` <= 64 of the
// accumulation, so a segment of 256 steps takes at most 256 x 224 + 3 x 64 = 57536 < 65535.
//
// Precision: the accumulators are Kahan-compensated f32 sums; the model's f_r carries the
// solver's f32 error (transient.wgsl). Measured against the f64 twin in tests/gpu.rs.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<uniform> tp: MisfitParams;
// The incident force at the nodes k h.
@group(0) @binding(2) var<storage, read> incident: array<f32>;
// shifts x n_nodes: the measured reflected wave for each candidate shift.
@group(0) @binding(3) var<storage, read> targets: array<f32>;
// Each case's state between segments: (f, p, p_max, regime), (compensation of f, 0, 0, 0),
// then the accumulators (sum, compensation), two per vec4.
@group(0) @binding(4) var<storage, read_write> state: array<vec4<f32>>;
// (misfit as f32 bits, shift index) per case.
@group(0) @binding(5) var<storage, read_write> out: array<vec2<u32>>;

// What one segment of a misfit job shares (layout.rs MisfitParams).
struct MisfitParams {
    // gamma (unused when rigid) and 1/gamma (0 for gamma = inf).
    gamma: f32,
    inv_gamma: f32,
    rigid: u32,
    n_nodes: u32,
    // The steps k_begin..k_end (node k-1 to node k) of this segment.
    k_begin: u32,
    k_end: u32,
    first: u32,
    last: u32,
    // Node spacing, candidate shifts (1..=64), compared nodes lo..hi.
    h: f32,
    shifts: u32,
    lo: u32,
    hi: u32,
}

const MAX_SHIFTS: u32 = 64u;

var<private> acc: array<vec2<f32>, 64>;

fn state_vec4() -> u32 {
    return 2u + (tp.shifts + 1u) / 2u;
}

// Adds the squared residuals of node k (model f_r = fr) to every shift's accumulator.
fn add(k: u32, fr: f32) {
    if (k < tp.lo || k >= tp.hi) {
        return;
    }
    for (var s = 0u; s < tp.shifts; s = s + 1u) {
        let r = fr - targets[s * tp.n_nodes + k];
        acc[s] = kahan(acc[s], r * r);
    }
}

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let local = gid.y * params.stride + gid.x;
    if (local >= params.count) {
        return;
    }
    let t = params.first_col + local;
    kappa = axis_value(params.kappa, t % params.kappa.n);
    lambda = axis_value(params.lambda, params.first_row + t / params.kappa.n);
    let ns = min(tp.shifts, MAX_SHIFTS);
    let at = local * state_vec4();
    if (tp.first != 0u) {
        st_f = 0.0;
        st_p = 0.0;
        st_pmax = 0.0;
        st_regime = R_LOADING;
        st_fc = vec2<f32>(0.0);
        for (var s = 0u; s < ns; s = s + 1u) {
            acc[s] = vec2<f32>(0.0);
        }
        add(0u, -incident[0]);
    } else {
        let v0 = state[at];
        st_f = v0.x;
        st_p = v0.y;
        st_pmax = v0.z;
        st_regime = u32(v0.w);
        st_fc = vec2<f32>(st_f, state[at + 1u].x);
        for (var s = 0u; s < ns; s = s + 1u) {
            let v = state[at + 2u + s / 2u];
            acc[s] = select(v.zw, v.xy, s % 2u == 0u);
        }
    }
    let h = tp.h;
    let k_end = min(tp.k_end, tp.n_nodes);
    for (var k = max(tp.k_begin, 1u); k < k_end; k = k + 1u) {
        let i0 = incident[k - 1u];
        let i1 = incident[k];
        step(f32(k - 1u) * h, h, i0, i1);
        // The force carried with its compensation (transient.wgsl's st_fc).
        let ft = st_f - select(0.0, st_fc.y, st_fc.x == st_f);
        add(k, ft - i1);
    }
    if (tp.last == 0u) {
        state[at] = vec4<f32>(st_f, st_p, st_pmax, f32(st_regime));
        state[at + 1u] = vec4<f32>(select(0.0, st_fc.y, st_fc.x == st_f), 0.0, 0.0, 0.0);
        for (var s = 0u; s < ns; s = s + 2u) {
            let b = select(vec2<f32>(0.0), acc[min(s + 1u, MAX_SHIFTS - 1u)], s + 1u < ns);
            state[at + 2u + s / 2u] = vec4<f32>(acc[s], b);
        }
        return;
    }
    // The least accumulator (a NaN never wins; none at all: +inf bits, shift 0).
    var best = 0.0;
    var arg = 0u;
    var found = false;
    for (var s = 0u; s < ns; s = s + 1u) {
        let a = acc[s].x;
        if (!is_nan_bits(a) && (!found || a < best)) {
            best = a;
            arg = s;
            found = true;
        }
    }
    out[local] = vec2<u32>(select(0x7f800000u, bitcast<u32>(best), found), arg);
}
