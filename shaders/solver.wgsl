// The time-stepped solver of docs/model.md §7 in f32, shared by the kernels that run it
// (transient.wgsl, misfit.wgsl; each module is common.wgsl + solver.wgsl + the kernel,
// src/engine/gpu/pipelines.rs). CPU twin: model::transient::Solver. The algorithm, the loop
// budget per step and the precision are described at the top of transient.wgsl. The kernel
// declares `tp`, a uniform with the case-independent law: `gamma`, `inv_gamma`, `rigid`.

// model::interface::Regime.
const R_LOADING: u32 = 0u;
const R_ELASTIC: u32 = 1u;
const R_LOCKED: u32 = 2u;
const R_SEPARATED: u32 = 3u;

const MAX_SUBSTEPS: u32 = 8u;
const ROOT_ITERS: u32 = 64u;
const THIRD: f32 = 0.33333334;
const BIG: f32 = 3.0e38;

// The case's law (kappa, lambda) and the solver state (interface::Contact, transient::Tally).
var<private> kappa: f32;
var<private> lambda: f32;
var<private> st_f: f32;
// The Kahan compensation of f while it evolves smoothly, (the f it belongs to, compensation):
// f rounded every step would drift by up to ~eps/z over a relaxation time (measured: 6.8e-5
// of eta on the exp table's 24860 steps without it); the true force is f - compensation.
var<private> st_fc: vec2<f32>;
var<private> st_p: f32;
var<private> st_pmax: f32;
var<private> st_regime: u32;
// Kahan-compensated sums: (sum, compensation).
var<private> i_ii: vec2<f32>;
var<private> i_ti: vec2<f32>;
var<private> i_tt: vec2<f32>;
var<private> ft_max: f32;
var<private> tau_max: f32;

fn kahan(acc: vec2<f32>, x: f32) -> vec2<f32> {
    let y = x - acc.y;
    let t = acc.x + y;
    return vec2<f32>(t, (t - acc.x) - y);
}

fn near(a: f32, b: f32) -> bool {
    return abs(a - b) <= 4e-6 * (abs(a) + abs(b));
}

fn c_of() -> f32 {
    return 2.0 / (1.0 + lambda);
}

fn p_res(pm: f32) -> f32 {
    return pm * (1.0 - tp.inv_gamma);
}

// [phi_0..phi_4](z), z >= 0 (transient::phis). For z < 2 the series
// phi_4 = (1/4!) sum_j (-z)^j 4!/(j+4)!, nested as 1 - z/5 (1 - z/6 (1 - ...)) (15 terms: the
// first omitted one is below 2^15/19! ~ 3e-13, unrolled), then the backward recurrence
// phi_k = 1/k! - z phi_(k+1); above, e^-z and the forward recurrence.
struct Phi {
    p0: f32,
    p1: f32,
    p2: f32,
    p3: f32,
    p4: f32,
}

fn phis(z: f32) -> Phi {
    var p: Phi;
    if (z < 2.0) {
        // (Unrolled: no loop, see the segment note at the top.)
        var r = 1.0 - z / 19.0;
        r = 1.0 - z * r / 18.0;
        r = 1.0 - z * r / 17.0;
        r = 1.0 - z * r / 16.0;
        r = 1.0 - z * r / 15.0;
        r = 1.0 - z * r / 14.0;
        r = 1.0 - z * r / 13.0;
        r = 1.0 - z * r / 12.0;
        r = 1.0 - z * r / 11.0;
        r = 1.0 - z * r / 10.0;
        r = 1.0 - z * r / 9.0;
        r = 1.0 - z * r / 8.0;
        r = 1.0 - z * r / 7.0;
        r = 1.0 - z * r / 6.0;
        r = 1.0 - z * r / 5.0;
        p.p4 = r / 24.0;
        p.p3 = 1.0 / 6.0 - z * p.p4;
        p.p2 = 0.5 - z * p.p3;
        p.p1 = 1.0 - z * p.p2;
        p.p0 = 1.0 - z * p.p1;
    } else {
        p.p0 = exp(-z);
        p.p1 = (1.0 - p.p0) / z;
        p.p2 = (1.0 - p.p1) / z;
        p.p3 = (0.5 - p.p2) / z;
        p.p4 = (1.0 / 6.0 - p.p3) / z;
    }
    return p;
}

fn peak(f: f32, tau: f32) {
    if (-f > ft_max) {
        ft_max = -f;
        tau_max = tau;
    }
}

fn smooth_value(a: f32, f0: f32, d0: f32, g1: f32, s: f32) -> f32 {
    let z = a * s;
    let p = phis(z);
    return f0 + d0 * z * p.p1 + g1 * s * z * p.p2;
}

// One safeguarded Newton iteration of smooth_root on the bracket rt (lo, hi, s, done).
fn root_iter(a: f32, f0: f32, d0: f32, g0: f32, g1: f32, tgt: f32, below_at_lo: bool,
             rt: vec4<f32>) -> vec4<f32> {
    if (rt.w != 0.0) {
        return rt;
    }
    var lo = rt.x;
    var hi = rt.y;
    var s = rt.z;
    let v = smooth_value(a, f0, d0, g1, s) - tgt;
    if (v == 0.0) {
        // Exact: the root is s (returned through hi).
        return vec4<f32>(s, s, s, 1.0);
    }
    if ((v < 0.0) == below_at_lo) {
        lo = s;
    } else {
        hi = s;
    }
    // f' = a (g - f)
    let slope = a * (g0 + g1 * s - v - tgt);
    let newton = s - v / slope;
    if (slope != 0.0 && newton > lo && newton < hi) {
        s = newton;
    } else {
        s = 0.5 * (lo + hi);
    }
    let done = select(0.0, 1.0, hi - lo <= 2e-7 * max(hi, 1e-30));
    return vec4<f32>(lo, hi, s, done);
}

// First s in (0, hi] with f(s) = tgt (transient::smooth_root): ROOT_ITERS iterations at
// most, 4 per loop iteration (the loop budget, see the top).
fn smooth_root(a: f32, f0: f32, d0: f32, g0: f32, g1: f32, tgt: f32, hi_in: f32) -> f32 {
    let below_at_lo = smooth_value(a, f0, d0, g1, 0.0) < tgt;
    var rt = vec4<f32>(0.0, hi_in, 0.5 * hi_in, 0.0);
    for (var it = 0u; it < ROOT_ITERS; it = it + 4u) {
        rt = root_iter(a, f0, d0, g0, g1, tgt, below_at_lo, rt);
        rt = root_iter(a, f0, d0, g0, g1, tgt, below_at_lo, rt);
        rt = root_iter(a, f0, d0, g0, g1, tgt, below_at_lo, rt);
        rt = root_iter(a, f0, d0, g0, g1, tgt, below_at_lo, rt);
        if (rt.w != 0.0) {
            break;
        }
    }
    return rt.y;
}

// Smallest root in (0, h] of q0 + b x + qa x^2 crossing upwards (transient::first_rise_root);
// returns -1 for none.
fn first_rise_root(q0: f32, b: f32, qa: f32, h: f32) -> f32 {
    if (qa == 0.0) {
        if (b > 0.0) {
            let r = -q0 / b;
            if (r <= h) {
                return max(r, 0.0);
            }
        }
        return -1.0;
    }
    let disc = b * b - 4.0 * qa * q0;
    if (disc < 0.0) {
        return -1.0;
    }
    let sq = sqrt(disc);
    let sgn = select(-1.0, 1.0, b >= 0.0);
    let t = -0.5 * (b + sgn * sq);
    var r1 = t / qa;
    var r2 = BIG;
    if (t != 0.0) {
        r2 = q0 / t;
    }
    if (r1 > r2) {
        let x = r1;
        r1 = r2;
        r2 = x;
    }
    for (var i = 0u; i < 2u; i = i + 1u) {
        let r = select(r2, r1, i == 0u);
        if (r >= 0.0 && r <= h) {
            let x = min(r + 1e-5 * h, h);
            if (b + 2.0 * qa * r > 0.0 || q0 + b * x + qa * x * x > 0.0) {
                return r;
            }
        }
    }
    return -1.0;
}

// interface::Law::resolve: the regime that holds at this instant for f_i = fi, slope di.
fn resolve(fi: f32, di: f32) {
    let c = c_of();
    let g = c * fi;
    let g1 = c * di;
    let rigid = tp.rigid != 0u;
    for (var it = 0u; it < 4u; it = it + 1u) {
        let virgin = -kappa * st_pmax;
        // (An if chain, not a switch: `continue` inside a switch is not portable.)
        if (st_regime == R_LOADING) {
            // Loading needs dp/dtau >= 0, i.e. f_t >= g (and moving apart on a tie).
            if ((st_f < g && !near(st_f, g)) || (near(st_f, g) && g1 >= 0.0)) {
                st_pmax = max(st_pmax, -st_f / kappa);
                st_p = st_pmax;
                st_regime = select(R_ELASTIC, R_LOCKED, rigid);
                continue;
            }
            return;
        } else if (st_regime == R_ELASTIC) {
            // At f_t = 0 (p = p_res) with g >= 0 the bit leaves the rock.
            if (st_f >= 0.0 && (g > 0.0 || (g == 0.0 && g1 > 0.0))) {
                st_f = 0.0;
                st_p = p_res(st_pmax);
                st_regime = R_SEPARATED;
                continue;
            }
            if (st_f <= virgin && ((st_f > g && !near(st_f, g)) || (near(st_f, g) && g1 < 0.0))) {
                st_f = virgin;
                st_regime = R_LOADING;
                continue;
            }
            return;
        } else if (st_regime == R_LOCKED) {
            if (g > 0.0 || (g == 0.0 && g1 > 0.0)) {
                st_f = 0.0;
                st_p = st_pmax;
                st_regime = R_SEPARATED;
                continue;
            }
            if ((g < virgin && !near(g, virgin)) || (near(g, virgin) && g1 < 0.0)) {
                st_f = virgin;
                st_regime = R_LOADING;
                continue;
            }
            st_f = g;
            return;
        } else {
            // Separated: closing (dp/dtau = -2 f_i > 0) at the contact penetration.
            if (st_p >= p_res(st_pmax) && (fi < 0.0 || (fi == 0.0 && di < 0.0))) {
                st_p = p_res(st_pmax);
                st_f = 0.0;
                st_regime = select(R_ELASTIC, R_LOCKED, rigid);
                continue;
            }
            st_f = 0.0;
            return;
        }
    }
}

// transient::Solver::step over [tau0, tau0 + h], f_i linear from i0 to i1 (h > 0).
fn step(tau0: f32, h: f32, i0: f32, i1: f32) {
    let di = (i1 - i0) / h;
    let c = c_of();
    let one_l = 1.0 + lambda;
    let rigid = tp.rigid != 0u;
    // I_ii for the whole step: h (a^2 + ab + b^2)/3.
    let sq = (i0 * i0 + i0 * i1 + i1 * i1) * THIRD;
    i_ii = kahan(i_ii, h * sq);
    // Fast path: locked with g strictly inside [virgin, 0] over the whole step.
    if (st_regime == R_LOCKED) {
        let g0 = c * i0;
        let g1 = c * i1;
        let virgin = -kappa * st_pmax;
        if (g0 < 0.0 && g1 < 0.0 && g0 > virgin && g1 > virgin && !near(g0, virgin)) {
            i_tt = kahan(i_tt, h * (g0 * g0 + g0 * g1 + g1 * g1) * THIRD);
            i_ti = kahan(i_ti, c * h * sq);
            st_f = g1;
            return;
        }
    }
    var s = 0.0;
    // (rem = h - s > 0 holds on entry, h > 0; the test `rem <= 0: done` of the twin sits at
    // the end of the body, so that a step without a switch takes no loop iteration.)
    for (var sub = 0u; sub < MAX_SUBSTEPS; sub = sub + 1u) {
        let rem = h - s;
        let last = sub + 1u == MAX_SUBSTEPS;
        let fi = i0 + di * s;
        resolve(fi, di);
        let g0 = c * fi;
        let g1 = c * di;
        let virgin = -kappa * st_pmax;
        if (st_regime == R_LOADING || st_regime == R_ELASTIC) {
            let loading = st_regime == R_LOADING;
            let k = select(tp.gamma * kappa, kappa, loading);
            let a = k * one_l;
            let f0 = st_f;
            let fc0 = select(0.0, st_fc.y, st_fc.x == f0);
            let d0 = (g0 - f0) + fc0;
            var len = rem;
            var sw = false;
            if (!last) {
                if (loading) {
                    // Peak: g - f = 0 at s* = log1p(-a D0/g1)/a (D0 <= 0 < g1).
                    if (g1 > 0.0) {
                        let sp = log1p_(-a * d0 / g1) / a;
                        if (sp < rem) {
                            len = max(sp, 0.0);
                            sw = true;
                        }
                    }
                } else {
                    let zr = a * rem;
                    let pr = phis(zr);
                    let fend = f0 + d0 * zr * pr.p1 + g1 * rem * zr * pr.p2;
                    // Interior extremum (f = g), where D0 and g1 differ in sign.
                    let r = -a * d0 / g1;
                    var sm = BIG;
                    if (g1 != 0.0 && r > 0.0) {
                        sm = log1p_(r) / a;
                    }
                    let fm = g0 + g1 * sm;
                    var has = true;
                    var tgt = 0.0;
                    var hi = rem;
                    if (fend > 0.0) {
                        tgt = 0.0;
                    } else if (fend < virgin && !near(fend, virgin)) {
                        tgt = virgin;
                    } else if (sm < rem && fm > 0.0) {
                        hi = sm;
                    } else if (sm < rem && fm < virgin && !near(fm, virgin)) {
                        tgt = virgin;
                        hi = sm;
                    } else {
                        has = false;
                    }
                    if (has) {
                        len = smooth_root(a, f0, d0, g0, g1, tgt, hi);
                        sw = true;
                    }
                }
            }
            let z = a * len;
            let p = phis(z);
            let fk = kahan(vec2<f32>(f0, fc0), d0 * z * p.p1 + g1 * len * z * p.p2);
            var f1 = fk.x;
            let int_f = f0 * len + d0 * len * z * p.p2 + g1 * len * len * z * p.p3;
            let int_sf = f0 * len * len * 0.5
                + d0 * len * len * z * (p.p2 - p.p3)
                + g1 * len * len * len * z * (p.p3 - p.p4);
            let iti = fi * int_f + di * int_sf;
            let df_over_a = d0 * len * p.p1 + g1 * len * len * p.p2;
            i_ti = kahan(i_ti, iti);
            i_tt = kahan(i_tt, c * iti - 0.5 * (f0 + f1) * df_over_a);
            if (sw) {
                if (loading) {
                    f1 = g0 + g1 * len;
                } else if (f1 > 0.5 * virgin) {
                    f1 = 0.0;
                } else {
                    f1 = virgin;
                }
            }
            st_f = min(f1, 0.0);
            st_fc = vec2<f32>(st_f, select(0.0, fk.y, !sw && st_f == f1));
            if (loading) {
                st_pmax = max(st_pmax, -st_f / kappa);
            }
            peak(st_f, tau0 + s + len);
            s = s + len;
            if (sw) {
                if (loading) {
                    st_pmax = -st_f / kappa;
                    st_p = st_pmax;
                    st_regime = select(R_ELASTIC, R_LOCKED, rigid);
                } else if (st_f == 0.0) {
                    st_p = p_res(st_pmax);
                    st_regime = R_SEPARATED;
                } else {
                    st_regime = R_LOADING;
                }
            }
        } else if (st_regime == R_LOCKED) {
            // f = g; ends where g reaches 0 (rising) or the virgin curve (falling).
            var len = rem;
            var next = R_LOCKED;
            if (!last) {
                if (g1 > 0.0 && g0 + g1 * rem > 0.0) {
                    len = clamp(-g0 / g1, 0.0, rem);
                    next = R_SEPARATED;
                } else if (g1 < 0.0 && g0 + g1 * rem < virgin) {
                    len = clamp((virgin - g0) / g1, 0.0, rem);
                    next = R_LOADING;
                }
            }
            var ge = g0 + g1 * len;
            if (next == R_SEPARATED) {
                ge = 0.0;
            } else if (next == R_LOADING) {
                ge = virgin;
            }
            let fe = i0 + di * (s + len);
            // int g^2 and int g f_i, exact for linear g and f_i.
            i_tt = kahan(i_tt, len * (g0 * g0 + g0 * ge + ge * ge) * THIRD);
            i_ti = kahan(i_ti, c * len * (fi * fi + fi * fe + fe * fe) * THIRD);
            st_f = min(ge, 0.0);
            peak(st_f, tau0 + s + len);
            if (next != R_LOCKED) {
                st_regime = next;
                if (next == R_SEPARATED) {
                    st_f = 0.0;
                    st_p = st_pmax;
                }
            }
            s = s + len;
        } else {
            // Separated: p(s) = p0 - 2 (fi s + di s^2/2); contact again where q = p - p_res
            // returns to 0 while rising.
            let pr = p_res(st_pmax);
            let q0 = st_p - pr;
            let b = -2.0 * fi;
            let qa = -di;
            var len = rem;
            if (!last) {
                let r = first_rise_root(q0, b, qa, rem);
                if (r >= 0.0) {
                    len = r;
                }
            }
            if (len < rem) {
                st_p = pr;
            } else {
                st_p = q0 + b * len + qa * len * len + pr;
            }
            st_f = 0.0;
            s = s + len;
        }
        if (h - s <= 0.0) {
            break;
        }
    }
}

// log(1 + x) accurate for small x (WGSL has no log1p): log(u) (x/(u - 1)) with u = 1 + x
// rounded, the classic correction; exact 0 at x = 0.
fn log1p_(x: f32) -> f32 {
    let u = 1.0 + x;
    if (u == 1.0) {
        return x;
    }
    if (u > 2.0 || u < 0.5) {
        return log(u);
    }
    // For u near 1 WGSL's log has only absolute accuracy: the atanh series of
    // closed_form.wgsl's peak_time, ln(u) = 2 atanh(s), s = x/(2 + x).
    let sv = x / (2.0 + x);
    let s2 = sv * sv;
    return 2.0 * sv * (1.0 + s2 * (1.0 / 3.0 + s2 * (1.0 / 5.0 + s2 * (1.0 / 7.0
        + s2 * (1.0 / 9.0 + s2 * (1.0 / 11.0 + s2 * (1.0 / 13.0 + s2 * (1.0 / 15.0
        + s2 * (1.0 / 17.0 + s2 * (1.0 / 19.0 + s2 / 21.0))))))))));
}
