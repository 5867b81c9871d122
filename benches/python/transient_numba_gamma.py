"""Parallel Numba twin of the time-stepped solver for a finite gamma (elastic unloading).

The same stepping as src/model/transient.rs (`Solver::step`, `Solver::tail`, `finish`) and the
interface law of src/model/interface.rs (`Law::resolve`) for 1 <= gamma < inf, docs/model.md
§3 and §7, on N equal steps of a rigid-hammer profile (transient_common.py). Per sub-step the
regime is resolved (loading / elastic / separated); loading (slope kappa) and elastic
unloading and reloading (slope gamma kappa, below the virgin curve) are advanced by the
exponential integrator, exact for the linear g = 2 f_i/(1+lambda) of the step:

    f(L) = f0 + D0 z phi_1 + g1 L z phi_2,   D0 = g0 - f0, z = A L, A = k (1+lambda),

with the exact integrals int f, int s f (hence int f f_i) and int f^2 = int f g - (f(L)^2 -
f0^2)/(2A). The switches are located inside the step as in the Rust solver: the peak of
loading (f = g) at s* = log1p(-A D0/g1)/A; the end of an elastic phase (f back to 0, or onto
the virgin curve -kappa p_max) by the same safeguarded Newton iteration on the bracket from
the end value and the interior extremum; the return to contact after a separation (the
quadratic penetration back at p_res = p_max (1 - 1/gamma)) by the stable quadratic formula.
After the last node an elastic force relaxes as f0 e^(-A s), whose f0^2/(2A) is added.
The phis of the full step are computed once per case and regime (one z = A h on the uniform
grid, the Rust `PhiCache`).

eta = 2 (kappa p_max^2 (1 - 1/gamma)/2 + lambda int f_t^2) and ft_max = max |f_t| come back.
Usage: python3 transient_numba_gamma.py [--pulse P] [--gamma G] [--side M] [--steps N]
       [--repeat R]; prints one JSON line.
"""
import argparse
import json
import math
import time

import numpy as np
from numba import get_num_threads, njit, prange

from transient_common import INV_FACT, SERIES_TERMS, grid, profile

LOADING, ELASTIC, SEPARATED = 0, 1, 3
MAX_SUBSTEPS = 8
ROOT_ITERS = 64


@njit(cache=True, inline="always")
def phis(z):
    """(phi_0, .., phi_4)(z), z >= 0: series and backward recurrence below 2, e^-z and the
    forward recurrence above (transient.rs `phis`)."""
    if z < 2.0:
        p4 = 0.0
        for j in range(SERIES_TERMS - 1, -1, -1):
            p4 = INV_FACT[j + 4] - z * p4
        p3 = 1.0 / 6.0 - z * p4
        p2 = 0.5 - z * p3
        p1 = 1.0 - z * p2
        p0 = 1.0 - z * p1
    else:
        p0 = math.exp(-z)
        p1 = (1.0 - p0) / z
        p2 = (1.0 - p1) / z
        p3 = (0.5 - p2) / z
        p4 = (1.0 / 6.0 - p3) / z
    return p0, p1, p2, p3, p4


@njit(cache=True, inline="always")
def near(a, b):
    return abs(a - b) <= 1e-12 * (abs(a) + abs(b))


@njit(cache=True, inline="always")
def smooth_value(a, f0, d0, g1, s):
    z = a * s
    p = phis(z)
    return f0 + d0 * z * p[1] + g1 * s * z * p[2]


@njit(cache=True)
def smooth_root(a, f0, d0, g0, g1, target, hi):
    """First s in (0, hi] with f(s) = target (safeguarded Newton, transient.rs)."""
    lo = 0.0
    below_at_lo = smooth_value(a, f0, d0, g1, lo) < target
    s = 0.5 * (lo + hi)
    for _ in range(ROOT_ITERS):
        v = smooth_value(a, f0, d0, g1, s) - target
        if v == 0.0:
            return s
        if (v < 0.0) == below_at_lo:
            lo = s
        else:
            hi = s
        slope = a * (g0 + g1 * s - v - target)  # f' = a (g - f)
        if slope != 0.0:
            newton = s - v / slope
        else:
            newton = lo
        if slope != 0.0 and newton > lo and newton < hi:
            s = newton
        else:
            s = 0.5 * (lo + hi)
        if hi - lo <= 1e-15 * max(hi, 1e-300):
            break
    return hi


@njit(cache=True)
def first_rise_root(q0, b, qa, h):
    """Smallest root in (0, h] where q0 + b x + qa x^2 crosses upwards; -1 if none."""
    if qa == 0.0:
        if b > 0.0:
            r = -q0 / b
            if r <= h:
                return max(r, 0.0)
        return -1.0
    disc = b * b - 4.0 * qa * q0
    if disc < 0.0:
        return -1.0
    sq = math.sqrt(disc)
    t = -0.5 * (b + math.copysign(sq, b))
    r1 = t / qa
    r2 = q0 / t if t != 0.0 else math.inf
    if r1 > r2:
        r1, r2 = r2, r1
    for r in (r1, r2):
        if 0.0 <= r <= h:
            x = min(r + 1e-9 * h, h)
            if b + 2.0 * qa * r > 0.0 or q0 + b * x + qa * x * x > 0.0:
                return r
    return -1.0


@njit(cache=True)
def one_case(kappa, lam, gamma, fi_nodes, h):
    """eta, ft_max, eta_refl, incident, interface work and eta_frag of one case (energies
    over the impact energy, as `Transient`), 1 <= gamma < inf."""
    c = 2.0 / (1.0 + lam)
    one_l = 1.0 + lam
    a_load = kappa * one_l
    a_el = gamma * kappa * one_l
    res = 1.0 - 1.0 / gamma  # p_res = p_max (1 - 1/gamma)
    full_load = phis(a_load * h)
    full_el = phis(a_el * h)
    f = 0.0
    p = 0.0
    pmax = 0.0
    regime = LOADING
    i_ii = 0.0
    i_ti = 0.0
    i_tt = 0.0
    ft_max = 0.0
    n = fi_nodes.shape[0] - 1
    for k in range(n):
        i0 = fi_nodes[k]
        i1 = fi_nodes[k + 1]
        di = (i1 - i0) / h
        i_ii += h * (i0 * i0 + i0 * i1 + i1 * i1) / 3.0
        s = 0.0
        for sub in range(MAX_SUBSTEPS):
            rem = h - s
            if rem <= 0.0:
                break
            last = sub == MAX_SUBSTEPS - 1
            fi = i0 + di * s
            g0 = c * fi
            g1 = c * di
            # Law::resolve: the regime that holds just after this instant.
            for _ in range(4):
                virgin = -kappa * pmax
                if regime == LOADING:
                    if (f < g0 and not near(f, g0)) or (near(f, g0) and g1 >= 0.0):
                        pmax = max(pmax, -f / kappa)
                        p = pmax
                        regime = ELASTIC
                        continue
                    break
                elif regime == ELASTIC:
                    if f >= 0.0 and (g0 > 0.0 or (g0 == 0.0 and g1 > 0.0)):
                        f = 0.0
                        p = pmax * res
                        regime = SEPARATED
                        continue
                    if f <= virgin and ((f > g0 and not near(f, g0))
                                        or (near(f, g0) and g1 < 0.0)):
                        f = virgin
                        regime = LOADING
                        continue
                    break
                else:
                    if p >= pmax * res and (fi < 0.0 or (fi == 0.0 and di < 0.0)):
                        p = pmax * res
                        f = 0.0
                        regime = ELASTIC
                        continue
                    f = 0.0
                    break
            virgin = -kappa * pmax
            if regime == SEPARATED:
                # p(s) = p0 - 2 (fi s + di s^2/2); contact again where p returns to p_res.
                p_res = pmax * res
                q0 = p - p_res
                b = -2.0 * fi
                qa = -di
                ln = rem
                if not last:
                    r = first_rise_root(q0, b, qa, rem)
                    if r >= 0.0:
                        ln = r
                if ln < rem:
                    p = p_res
                else:
                    p = q0 + b * ln + qa * ln * ln + p_res
                f = 0.0
                s += ln
                continue
            loading = regime == LOADING
            a = a_load if loading else a_el
            f0 = f
            d0 = g0 - f0
            ln = rem
            switch = False
            if not last:
                if loading:
                    # peak: g - f = 0 at s* = log1p(-A D0/g1)/A
                    if g1 > 0.0:
                        sp = math.log1p(-a * d0 / g1) / a
                        if sp < rem:
                            ln = max(sp, 0.0)
                            switch = True
                else:
                    zr = a * rem
                    pr = full_el if s == 0.0 else phis(zr)
                    fend = f0 + d0 * zr * pr[1] + g1 * rem * zr * pr[2]
                    # interior extremum (f = g) where D0 and g1 differ in sign
                    sm = math.inf
                    if g1 != 0.0:
                        r = -a * d0 / g1
                        if r > 0.0:
                            sm = math.log1p(r) / a
                    fm = g0 + g1 * sm if sm < math.inf else math.nan
                    target = math.nan
                    hi = rem
                    if fend > 0.0:
                        target = 0.0
                    elif fend < virgin and not near(fend, virgin):
                        target = virgin
                    elif sm < rem and fm > 0.0:
                        target = 0.0
                        hi = sm
                    elif sm < rem and fm < virgin and not near(fm, virgin):
                        target = virgin
                        hi = sm
                    if target == target:
                        ln = smooth_root(a, f0, d0, g0, g1, target, hi)
                        switch = True
            z = a * ln
            if ln == rem and s == 0.0:
                ph = full_load if loading else full_el
            else:
                ph = phis(z)
            f1 = f0 + d0 * z * ph[1] + g1 * ln * z * ph[2]
            int_f = f0 * ln + d0 * ln * z * ph[2] + g1 * ln * ln * z * ph[3]
            int_sf = (f0 * ln * ln * 0.5 + d0 * ln * ln * z * (ph[2] - ph[3])
                      + g1 * ln * ln * ln * z * (ph[3] - ph[4]))
            iti = fi * int_f + di * int_sf
            dfa = d0 * ln * ph[1] + g1 * ln * ln * ph[2]
            i_ti += iti
            # int f^2 = int f g - (f1^2 - f0^2)/(2A)
            i_tt += c * iti - 0.5 * (f0 + f1) * dfa
            if switch:
                # land exactly on the boundary the peak formula or the root found
                if loading:
                    f1 = g0 + g1 * ln
                elif f1 > 0.5 * virgin:
                    f1 = 0.0
                else:
                    f1 = virgin
            f = min(f1, 0.0)
            if loading:
                pmax = max(pmax, -f / kappa)
            if -f > ft_max:
                ft_max = -f
            s += ln
            if switch:
                if loading:
                    pmax = -f / kappa
                    p = pmax
                    regime = ELASTIC
                elif f == 0.0:
                    p = pmax * res
                    regime = SEPARATED
                else:
                    regime = LOADING
    # tail (f_i = 0 after the last node; Law::resolve(0, 0) turns loading elastic): an
    # elastic force relaxes as f0 e^(-A s), int f^2 = f0^2/(2A), int f f_i = 0
    if regime != SEPARATED:
        i_tt += f * f / (2.0 * a_el)
    frag = 0.5 * kappa * pmax * pmax * res
    return (2.0 * (frag + lam * i_tt), ft_max, 2.0 * (i_ii - 2.0 * i_ti + i_tt), 2.0 * i_ii,
            2.0 * (2.0 * i_ti - one_l * i_tt), 2.0 * frag)


@njit(parallel=True, cache=True)
def run(kappa, lam, gamma, fi_nodes, h, eta, ft_max):
    for i in prange(kappa.shape[0]):
        r = one_case(kappa[i], lam[i], gamma, fi_nodes, h)
        eta[i] = r[0]
        ft_max[i] = r[1]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--pulse", default="exp", choices=["exp", "texp", "halfsine:2"])
    ap.add_argument("--gamma", type=float, default=3.0)
    ap.add_argument("--side", type=int, default=256)
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    _, fi, h = profile(a.pulse, a.steps)
    kappa, lam = grid(a.side)
    eta = np.empty_like(kappa)
    ftm = np.empty_like(kappa)
    run(kappa[:8], lam[:8], a.gamma, fi, h, eta[:8], ftm[:8])  # compile
    best = math.inf
    for _ in range(a.repeat):
        t0 = time.perf_counter()
        run(kappa, lam, a.gamma, fi, h, eta, ftm)
        best = min(best, time.perf_counter() - t0)
    print(json.dumps({
        "kernel": "transient_numba_gamma", "pulse": a.pulse, "gamma": a.gamma,
        "threads": get_num_threads(), "n": int(kappa.size), "steps": a.steps,
        "seconds": best, "cases_per_s": kappa.size / best,
    }))


if __name__ == "__main__":
    main()
