"""Parallel Numba twin of the CPU transient kernel, rigid-hammer pulse and gamma = inf.

The same stepping as src/model/transient.rs for that case: per step, the regime is resolved
(loading / locked / separated), loading is advanced by the exponential integrator with the
phi functions cached per case (one z = a h on the uniform grid), the peak is located inside the
step in closed form (log1p), the locked regime follows g = 2 f_i/(1+lambda) with its exits
(g = 0, g = virgin curve) located exactly, and the exact energy integrals are accumulated.
Usage: python3 transient_numba.py [--side M] [--steps N] [--repeat R]; prints one JSON line.
"""
import argparse
import json
import math
import os
import time

import numpy as np
from numba import njit, prange, get_num_threads

from transient_common import INV_FACT, SERIES_TERMS, closed_form_eta, grid, incident

LOADING, LOCKED, SEPARATED = 0, 2, 3


@njit(cache=True, fastmath=False)
def phis(z, out):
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
    out[0] = p0
    out[1] = p1
    out[2] = p2
    out[3] = p3
    out[4] = p4


@njit(cache=True, inline="always")
def near(a, b):
    return abs(a - b) <= 1e-12 * (abs(a) + abs(b))


@njit(cache=True)
def one_case(kappa, lam, fi_nodes, h):
    c = 2.0 / (1.0 + lam)
    one_l = 1.0 + lam
    a = kappa * one_l
    full = np.empty(5)
    phis(a * h, full)
    part = np.empty(5)
    f = 0.0
    p = 0.0
    pmax = 0.0
    regime = LOADING
    i_ii = 0.0
    i_ti = 0.0
    i_tt = 0.0
    n = fi_nodes.shape[0] - 1
    for k in range(n):
        i0 = fi_nodes[k]
        i1 = fi_nodes[k + 1]
        di = (i1 - i0) / h
        i_ii += h * (i0 * i0 + i0 * i1 + i1 * i1) / 3.0
        # fast path (as in the Rust kernel): locked over the whole step, no switch
        if regime == LOCKED:
            ga = c * i0
            gb = c * i1
            virgin = -kappa * pmax
            if ga < 0.0 and gb < 0.0 and ga > virgin and gb > virgin and not near(ga, virgin):
                i_tt += h * (ga * ga + ga * gb + gb * gb) / 3.0
                i_ti += c * h * (i0 * i0 + i0 * i1 + i1 * i1) / 3.0
                f = gb
                continue
        s = 0.0
        for sub in range(8):
            rem = h - s
            if rem <= 0.0:
                break
            last = sub == 7
            fi = i0 + di * s
            g0 = c * fi
            g1 = c * di
            # resolve (gamma = inf)
            for _ in range(4):
                virgin = -kappa * pmax
                if regime == LOADING:
                    if (f < g0 and not near(f, g0)) or (near(f, g0) and g1 >= 0.0):
                        pmax = max(pmax, -f / kappa)
                        p = pmax
                        regime = LOCKED
                        continue
                    break
                elif regime == LOCKED:
                    if g0 > 0.0 or (g0 == 0.0 and g1 > 0.0):
                        f = 0.0
                        p = pmax
                        regime = SEPARATED
                        continue
                    if (g0 < virgin and not near(g0, virgin)) or (near(g0, virgin) and g1 < 0.0):
                        f = virgin
                        regime = LOADING
                        continue
                    f = g0
                    break
                else:
                    if p >= pmax and (fi < 0.0 or (fi == 0.0 and di < 0.0)):
                        p = pmax
                        f = 0.0
                        regime = LOCKED
                        continue
                    f = 0.0
                    break
            virgin = -kappa * pmax
            if regime == LOADING:
                f0 = f
                d0 = g0 - f0
                ln = rem
                switch = False
                if (not last) and g1 > 0.0:
                    sp = math.log1p(-a * d0 / g1) / a
                    if sp < rem:
                        ln = max(sp, 0.0)
                        switch = True
                z = a * ln
                if ln == h:
                    ph = full
                else:
                    phis(z, part)
                    ph = part
                f1 = f0 + d0 * z * ph[1] + g1 * ln * z * ph[2]
                int_f = f0 * ln + d0 * ln * z * ph[2] + g1 * ln * ln * z * ph[3]
                int_sf = (f0 * ln * ln * 0.5 + d0 * ln * ln * z * (ph[2] - ph[3])
                          + g1 * ln * ln * ln * z * (ph[3] - ph[4]))
                iti = fi * int_f + di * int_sf
                dfa = d0 * ln * ph[1] + g1 * ln * ln * ph[2]
                i_ti += iti
                i_tt += c * iti - 0.5 * (f0 + f1) * dfa
                if switch:
                    f1 = g0 + g1 * ln
                f = min(f1, 0.0)
                pmax = max(pmax, -f / kappa)
                s += ln
                if switch:
                    pmax = -f / kappa
                    p = pmax
                    regime = LOCKED
            elif regime == LOCKED:
                ln = rem
                nxt = -1
                if not last:
                    if g1 > 0.0 and g0 + g1 * rem > 0.0:
                        ln = min(max(-g0 / g1, 0.0), rem)
                        nxt = SEPARATED
                    elif g1 < 0.0 and g0 + g1 * rem < virgin:
                        ln = min(max((virgin - g0) / g1, 0.0), rem)
                        nxt = LOADING
                if nxt == SEPARATED:
                    ge = 0.0
                elif nxt == LOADING:
                    ge = virgin
                else:
                    ge = g0 + g1 * ln
                fe = i0 + di * (s + ln)
                i_tt += ln * (g0 * g0 + g0 * ge + ge * ge) / 3.0
                i_ti += c * ln * (fi * fi + fi * fe + fe * fe) / 3.0
                f = min(ge, 0.0)
                if nxt >= 0:
                    regime = nxt
                    if nxt == SEPARATED:
                        f = 0.0
                        p = pmax
                s += ln
            else:
                # separated: p(s) = p - 2 (fi s + di s^2/2), contact where it reaches pmax
                q0 = p - pmax
                b = -2.0 * fi
                qa = -di
                ln = rem
                if not last:
                    r = -1.0
                    if qa == 0.0:
                        if b > 0.0:
                            r = -q0 / b
                    else:
                        disc = b * b - 4.0 * qa * q0
                        if disc >= 0.0:
                            sq = math.sqrt(disc)
                            t = -0.5 * (b + math.copysign(sq, b))
                            r1 = t / qa
                            r2 = q0 / t if t != 0.0 else math.inf
                            if r1 > r2:
                                r1, r2 = r2, r1
                            if 0.0 <= r1 <= rem and b + 2.0 * qa * r1 > 0.0:
                                r = r1
                            elif 0.0 <= r2 <= rem and b + 2.0 * qa * r2 > 0.0:
                                r = r2
                    if 0.0 <= r <= rem:
                        ln = r
                if ln < rem:
                    p = pmax
                else:
                    p = q0 + b * ln + qa * ln * ln + pmax
                f = 0.0
                s += ln
    # tail: gamma = inf -> locked or separated, nothing more
    frag = 0.5 * kappa * pmax * pmax
    rad = lam * i_tt
    # the peak force is on the virgin curve, at p_max: ft_max = kappa p_max
    return 2.0 * (frag + rad), kappa * pmax


@njit(parallel=True, cache=True)
def run(kappa, lam, fi_nodes, h, out):
    for i in prange(kappa.shape[0]):
        out[i] = one_case(kappa[i], lam[i], fi_nodes, h)[0]


@njit(parallel=True, cache=True)
def run_peak(kappa, lam, fi_nodes, h, out, ft_max):
    """As `run`, with ft_max as well."""
    for i in prange(kappa.shape[0]):
        out[i], ft_max[i] = one_case(kappa[i], lam[i], fi_nodes, h)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--side", type=int, default=256)
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    _, fi, h = incident(a.steps)
    kappa, lam = grid(a.side)
    out = np.empty_like(kappa)
    run(kappa[:8], lam[:8], fi, h, out[:8])  # compile
    best = math.inf
    for _ in range(a.repeat):
        t0 = time.perf_counter()
        run(kappa, lam, fi, h, out)
        best = min(best, time.perf_counter() - t0)
    err = float(np.max(np.abs(out - closed_form_eta(kappa, lam))))
    print(json.dumps({
        "kernel": "transient_numba", "threads": get_num_threads(), "n": int(kappa.size),
        "steps": a.steps, "seconds": best, "case_steps_per_s": kappa.size * a.steps / best,
        "max_abs_error_vs_closed_form": err,
    }))


if __name__ == "__main__":
    main()
