// The time-stepped solver of docs/model.md §7 (one pass, any piecewise-linear incident wave,
// the full interface law) in f32, one case per invocation. CPU twin: engine::cpu::transient
// (model::transient::Solver, f64), same algorithm line for line: the exponential integrator
// with phi functions on each smooth sub-step, the regime switches located inside the step
// (closed-form peak, safeguarded Newton on the elastic branch, exact locked and separated
// ends), the analytic tail after the last node. The incident node table (t, f_i) is uploaded
// once per batch and shared by every case; when the grid's rows sweep the pulse parameter,
// each row has its own table, all of them packed one after the other in `nodes`.
//
// Segments: one dispatch advances every case of a chunk over the nodes [k_begin, k_end) of
// the table (TransientParams, one per segment at a dynamic offset); the state (Contact,
// Tally) is kept in registers inside a segment and in the `state` buffer between segments.
// Why: Mesa's llvmpipe (lavapipe) ends every loop of an invocation once 65535 loop
// iterations in total have run (gallivm's LP_MAX_TGSI_LOOP_ITERATIONS, one budget shared by
// all loops, inlined functions included), silently. A segment stays within that budget
// whatever the wave does: per step at most 1 (nodes) + 7 (sub-steps) + 8 x (3 (resolve) +
// 16 (root, unrolled 4x)) = 160 iterations, and the phi series is unrolled (no loop), so a
// segment of 256 nodes needs at most 40960 + 3 (tail). A plain step takes 1.
//
// Precision (f32 against the f64 twin): every sub-step is exact, so f32 rounding enters
// through the state carried from step to step (f, rounded each step, then damped by e^-z) and
// the running integrals (Kahan-compensated here). Measured in tests/gpu.rs: eta within 1e-4
// absolute of the f64 solver for every profile and regime; the worst figures are stated in
// BENCHMARKS.md. f64 (SHADER_F64) would run at 1/16..1/64 of the f32 rate on most GPUs and is
// missing on GL.
//
// Tolerances scaled from f64 to f32: `near` 1e-12 -> 4e-6 relative (the same ~30 ulp of
// slack relative to the format's epsilon, times the smaller exponent range of roundings a
// located switch accumulates), the root bracket 1e-15 -> 2e-7 relative.

@group(0) @binding(0) var<uniform> params: Params;
// (kappa, lambda) pairs of a list chunk; a 1-element placeholder for grids.
@group(0) @binding(1) var<storage, read> cases: array<vec2<f32>>;
@group(0) @binding(2) var<storage, read_write> out: array<f32>;
@group(0) @binding(3) var<uniform> tp: TransientParams;
// The incident wave's nodes (t, f_i), linear in between, zero after the last one.
@group(0) @binding(4) var<storage, read> nodes: array<vec2<f32>>;
// Each case's state between segments: STATE_VEC4 vec4.
@group(0) @binding(5) var<storage, read_write> state: array<vec4<f32>>;
// (first node, node count) of each table in `nodes`: one for a batch of one incident wave
// (every case reads it), one per grid row when the rows sweep the pulse parameter, or one per
// case of a list (the step doubling's levels, engine/gpu/ladder.rs).
@group(0) @binding(6) var<storage, read> tables: array<vec2<u32>>;

// What one segment of the batch shares (layout.rs TransientParams).
struct TransientParams {
    // gamma (unused when rigid) and 1/gamma (0 for gamma = inf).
    gamma: f32,
    inv_gamma: f32,
    rigid: u32,
    n_nodes: u32,
    // The steps k_begin..k_end (node k-1 to node k) of this segment.
    k_begin: u32,
    k_end: u32,
    // The first segment starts the interface untouched; the last runs the tail and writes
    // the quantity.
    first: u32,
    last: u32,
}

// (f, p, p_max, regime), (I_ii, I_ti) and (I_tt, ft_max, tau_max) with their Kahan
// compensations, (the compensation of f, unused x3).
const STATE_VEC4: u32 = 4u;

// The quantity code that writes all six quantities of a case, Q_ALL_WIDTH words from
// out[local * Q_ALL_WIDTH] (layout.rs Q_ALL).
const Q_ALL: u32 = 6u;
const Q_ALL_WIDTH: u32 = 6u;

// The solver (state, phi functions, resolve, step, log1p_) is in solver.wgsl.

// transient::Solver::tail: after the last node an elastic force relaxes as f0 e^(-a s).
fn tail() {
    resolve(0.0, 0.0);
    if (st_regime == R_ELASTIC) {
        let a = tp.gamma * kappa * (1.0 + lambda);
        i_tt = kahan(i_tt, st_f * st_f / (2.0 * a));
        st_f = 0.0;
        st_p = p_res(st_pmax);
    }
}

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let local = gid.y * params.stride + gid.x;
    if (local >= params.count) {
        return;
    }
    var row = 0u;
    if (params.mode == MODE_GRID) {
        let t = params.first_col + local;
        row = params.first_row + t / params.kappa.n;
        kappa = axis_value(params.kappa, t % params.kappa.n);
        lambda = axis_value(params.lambda, row);
    } else {
        let cs = cases[local];
        kappa = cs.x;
        lambda = cs.y;
        // A list's case i (first_col + local) reads table i, or the only one.
        row = params.first_col + local;
    }
    let at = local * STATE_VEC4;
    if (tp.first != 0u) {
        st_f = 0.0;
        st_p = 0.0;
        st_pmax = 0.0;
        st_regime = R_LOADING;
        st_fc = vec2<f32>(0.0);
        i_ii = vec2<f32>(0.0);
        i_ti = vec2<f32>(0.0);
        i_tt = vec2<f32>(0.0);
        ft_max = 0.0;
        tau_max = 0.0;
    } else {
        let v0 = state[at];
        let v1 = state[at + 1u];
        let v2 = state[at + 2u];
        st_f = v0.x;
        st_p = v0.y;
        st_pmax = v0.z;
        st_regime = u32(v0.w);
        st_fc = vec2<f32>(st_f, state[at + 3u].x);
        i_ii = v1.xy;
        i_ti = v1.zw;
        i_tt = v2.xy;
        ft_max = v2.z;
        tau_max = v2.w;
    }
    // This case's table; the segments cover the longest one (a shorter one ends early).
    let table = tables[min(row, arrayLength(&tables) - 1u)];
    let k_begin = max(tp.k_begin, 1u);
    let k_end = min(tp.k_end, table.y);
    if (k_begin < k_end) {
        var prev = nodes[table.x + k_begin - 1u];
        for (var k = k_begin; k < k_end; k = k + 1u) {
            let nd = nodes[table.x + k];
            let h = nd.x - prev.x;
            if (h > 0.0) {
                step(prev.x, h, prev.y, nd.y);
            } else {
                // A jump: the new regime at the new value.
                resolve(nd.y, 0.0);
            }
            prev = nd;
        }
    }
    if (tp.last == 0u) {
        state[at] = vec4<f32>(st_f, st_p, st_pmax, f32(st_regime));
        state[at + 1u] = vec4<f32>(i_ii, i_ti);
        state[at + 2u] = vec4<f32>(i_tt, ft_max, tau_max);
        state[at + 3u] = vec4<f32>(select(0.0, st_fc.y, st_fc.x == st_f), 0.0, 0.0, 0.0);
        return;
    }
    tail();
    // transient::transient: energies over the impact energy 1/2.
    let frag = 0.5 * kappa * st_pmax * st_pmax * (1.0 - tp.inv_gamma);
    let rad = lambda * i_tt.x;
    // Every quantity, in the order of their codes; an unknown code is eta.
    let v = array<f32, 6>(
        2.0 * (frag + rad),
        2.0 * frag,
        2.0 * rad,
        2.0 * (i_ii.x - 2.0 * i_ti.x + i_tt.x),
        ft_max,
        tau_max,
    );
    if (params.quantity == Q_ALL) {
        // All six (the step doubling's levels).
        let o = local * Q_ALL_WIDTH;
        for (var q = 0u; q < Q_ALL_WIDTH; q = q + 1u) {
            out[o + q] = v[q];
        }
        return;
    }
    out[local] = v[select(Q_ETA, params.quantity, params.quantity < Q_ALL_WIDTH)];
}
