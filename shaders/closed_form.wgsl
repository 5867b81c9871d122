// The closed form of docs/model.md §4-5 (rigid hammer, gamma = inf) in f32, one case per
// invocation. CPU twin: engine::cpu::closed_form (model::closed_form, f64), same algorithm:
// peak time, peak force, and the factored loading-phase integral without 1/(a-1).
//
// Why f32 and not SHADER_F64 (decided by measurement, BENCHMARKS.md "GPU engine"): on
// lavapipe, over 300 000 fresh random cases per run (kappa 1e-6..1e6, lambda 0..100, a
// third of them within 1e-9..0.5 of a = 1), the largest relative error against the f64
// twin was about 5e-6 on eta and 3e-6 on ft_max (worst at kappa ~ 1e-6, where
// x = exp(-tau_p) with tau_p ~ 14 multiplies tau_p's rounding by 14): 20x inside the 1e-4
// target (tests/gpu.rs). f32 meets it, so f64, which most GPUs run at 1/16..1/64 of the
// f32 rate and GL lacks, is not used.

@group(0) @binding(0) var<uniform> params: Params;
// (kappa, lambda) pairs of a list chunk; a 1-element placeholder for grids.
@group(0) @binding(1) var<storage, read> cases: array<vec2<f32>>;
@group(0) @binding(2) var<storage, read_write> out: array<f32>;

// ln(a)/(a - 1), continuous through a = 1 (P 12).
//
// WGSL's log has only absolute accuracy (2^-21) on [0.5, 2], so near a = 1 the quotient
// would lose all relative accuracy. With s = (a-1)/(a+1) (exact numerator there):
// ln(a) = 2 atanh(s), so ln(a)/(a-1) = 2/(a+1) * atanh(s)/s and
// atanh(s)/s = sum_k s^(2k)/(2k+1). For |s| < 1/4 the terms up to s^12 leave a truncation
// below s^14/15 < 3e-10. Outside, |ln a| > ln(5/3) = 0.51, so log's error is < 1e-6 relative.
// (The f64 twin switches at |a-1| < 1e-4; f32 needs the wider band. lavapipe's log happens
// to be accurate near 1, so there only a = 1 itself (0/0) shows the difference; the band is
// for GPUs whose log meets just the WGSL bound.)
fn peak_time(a: f32) -> f32 {
    let s = (a - 1.0) / (a + 1.0);
    if (abs(s) < 0.25) {
        let s2 = s * s;
        let r = 1.0 + s2 * (1.0 / 3.0 + s2 * (1.0 / 5.0 + s2 * (1.0 / 7.0
            + s2 * (1.0 / 9.0 + s2 * (1.0 / 11.0 + s2 * (1.0 / 13.0))))));
        return 2.0 / (a + 1.0) * r;
    }
    return log(a) / (a - 1.0);
}

struct ClosedForm {
    tau_p: f32,
    ft_max: f32,
    eta_frag: f32,
    eta_rad: f32,
    eta: f32,
}

fn closed_form(kappa: f32, lambda: f32) -> ClosedForm {
    var c: ClosedForm;
    let a = kappa * (1.0 + lambda);
    let one_l = 1.0 + lambda;
    c.tau_p = peak_time(a);
    // x = exp(-tau_p); |f_tmax| = 2 x/(1+lambda) (P 12).
    let x = exp(-c.tau_p);
    c.ft_max = 2.0 * x / one_l;
    // Fragmentation: f_tmax^2/(2 kappa) over the incident energy 1/2 (docs/model.md §5).
    c.eta_frag = c.ft_max * c.ft_max / kappa;
    // I1 = 2 kappa/((1+lambda)(a+1)) (1 - x^2 (1 + (3 + 1/a)/a)), the factored loading
    // phase (model/closed_form.rs). Its bracket cancels for a -> 0 and a -> inf, but there
    // I1 is a vanishing share of eta (it is O(a ln a) of eta_frag for small a and O(ln(a)/a)
    // of I2 for large a), so its absolute error of a few ulp stays below 1e-6 of eta.
    let x2 = x * x;
    let i1 = 2.0 * kappa / (one_l * (a + 1.0)) * (1.0 - x2 * (1.0 + (3.0 + 1.0 / a) / a));
    // I2 = 2 exp(-2 tau_p)/(1+lambda)^2 (after the peak).
    let i2 = 2.0 * x2 / (one_l * one_l);
    c.eta_rad = 2.0 * lambda * (i1 + i2);
    c.eta = c.eta_frag + c.eta_rad;
    return c;
}

fn quantity_of(c: ClosedForm, q: u32) -> f32 {
    switch q {
        case Q_ETA_FRAG: { return c.eta_frag; }
        case Q_ETA_RAD: { return c.eta_rad; }
        // Absolute accuracy only where eta is close to 1.
        case Q_ETA_REFL: { return 1.0 - c.eta; }
        case Q_FT_MAX: { return c.ft_max; }
        case Q_TAU_P: { return c.tau_p; }
        default: { return c.eta; }
    }
}

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let local = gid.y * params.stride + gid.x;
    if (local >= params.count) {
        return;
    }
    var kappa: f32;
    var lambda: f32;
    if (params.mode == MODE_GRID) {
        // Cases generated from the axes: no per-case upload.
        let t = params.first_col + local;
        kappa = axis_value(params.kappa, t % params.kappa.n);
        lambda = axis_value(params.lambda, params.first_row + t / params.kappa.n);
    } else {
        let c = cases[local];
        kappa = c.x;
        lambda = c.y;
    }
    out[local] = quantity_of(closed_form(kappa, lambda), params.quantity);
}
