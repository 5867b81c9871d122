"""NumPy twin of the CPU transient kernel, rigid-hammer pulse and gamma = inf: every case
stepped at once with masks.

The same stepping as src/model/transient.rs for this case: loading by the exponential
integrator (phi functions per case, z = a h), the peak located inside the step in closed form
(log1p), the rest of that step and the following ones locked (f = g) with the exact energy
integrals. For f_i = -exp(-tau) the locked force g = 2 f_i/(1+lambda) rises monotonically
towards 0 and never leaves [virgin, 0) inside the table, so these two regimes are all the cases
visit (the check against the closed form below would show it otherwise).
Usage: python3 transient_numpy.py [--side M] [--steps N] [--repeat R]; prints one JSON line.
"""
import argparse
import json
import math
import time

import numpy as np

from transient_common import INV_FACT, SERIES_TERMS, closed_form_eta, grid, incident


def phis(z):
    """phi_0..phi_4 of an array z >= 0: series below 2, recurrence above (as in Rust)."""
    small = z < 2.0
    zs = np.where(small, z, 0.0)
    p4 = np.zeros_like(z)
    for j in range(SERIES_TERMS - 1, -1, -1):
        p4 = INV_FACT[j + 4] - zs * p4
    p3 = 1.0 / 6.0 - zs * p4
    p2 = 0.5 - zs * p3
    p1 = 1.0 - zs * p2
    p0 = 1.0 - zs * p1
    zl = np.where(small, 1.0, z)
    q0 = np.exp(-zl)
    q1 = (1.0 - q0) / zl
    q2 = (1.0 - q1) / zl
    q3 = (0.5 - q2) / zl
    q4 = (1.0 / 6.0 - q3) / zl
    return [np.where(small, a, b) for a, b in ((p0, q0), (p1, q1), (p2, q2), (p3, q3), (p4, q4))]


def loading(f0, fi, di, ln, a, c, ph):
    """Exponential-integrator sub-step of length ln: f(ln) and the integrals (module doc of
    src/model/transient.rs)."""
    g0, g1 = c * fi, c * di
    d0 = g0 - f0
    z = a * ln
    f1 = f0 + d0 * z * ph[1] + g1 * ln * z * ph[2]
    int_f = f0 * ln + d0 * ln * z * ph[2] + g1 * ln * ln * z * ph[3]
    int_sf = (f0 * ln * ln * 0.5 + d0 * ln * ln * z * (ph[2] - ph[3])
              + g1 * ln ** 3 * z * (ph[3] - ph[4]))
    iti = fi * int_f + di * int_sf
    itt = c * iti - 0.5 * (f0 + f1) * (d0 * ln * ph[1] + g1 * ln * ln * ph[2])
    return f1, iti, itt


def run(kappa, lam, fi_nodes, h):
    c = 2.0 / (1.0 + lam)
    a = kappa * (1.0 + lam)
    full = phis(a * h)
    f = np.zeros_like(kappa)
    pmax = np.zeros_like(kappa)
    load = np.ones(kappa.shape, dtype=bool)
    i_ti = np.zeros_like(kappa)
    i_tt = np.zeros_like(kappa)
    for k in range(fi_nodes.shape[0] - 1):
        i0, i1 = fi_nodes[k], fi_nodes[k + 1]
        di = (i1 - i0) / h
        g0, g1 = c * i0, c * i1
        # Loading cases: the peak where f = g, s* = log1p(-a D0/g1')/a (g1' = c di > 0 here).
        d0 = g0 - f
        sp = np.log1p(np.maximum(-a * d0 / (c * di), 0.0)) / a
        ends = load & (sp < h)
        whole = load & ~ends
        if whole.any():
            f1, iti, itt = loading(f[whole], i0, di, h, a[whole], c[whole], [p[whole] for p in full])
            i_ti[whole] += iti
            i_tt[whole] += itt
            f[whole] = np.minimum(f1, 0.0)
        if ends.any():
            ln = np.maximum(sp[ends], 0.0)
            f1, iti, itt = loading(f[ends], i0, di, ln, a[ends], c[ends], phis(a[ends] * ln))
            i_ti[ends] += iti
            i_tt[ends] += itt
            # Land on the peak, f = g(s*), then locked for the rest of the step.
            fp = c[ends] * (i0 + di * ln)
            pmax[ends] = -fp / kappa[ends]
            rest = h - ln
            fe = i1
            fs = i0 + di * ln
            i_tt[ends] += rest * (fp * fp + fp * c[ends] * fe + (c[ends] * fe) ** 2) / 3.0
            i_ti[ends] += c[ends] * rest * (fs * fs + fs * fe + fe * fe) / 3.0
            f[ends] = c[ends] * fe
            load[ends] = False
        locked = ~load & ~ends
        if locked.any():
            ga, gb = g0[locked], g1[locked]
            i_tt[locked] += h * (ga * ga + ga * gb + gb * gb) / 3.0
            i_ti[locked] += c[locked] * h * (i0 * i0 + i0 * i1 + i1 * i1) / 3.0
            f[locked] = gb
        pmax[load] = np.maximum(pmax[load], -f[load] / kappa[load])
    return 2.0 * (0.5 * kappa * pmax * pmax + lam * i_tt)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--side", type=int, default=256)
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--repeat", type=int, default=1)
    a = ap.parse_args()
    _, fi, h = incident(a.steps)
    kappa, lam = grid(a.side)
    best = math.inf
    for _ in range(a.repeat):
        t0 = time.perf_counter()
        out = run(kappa, lam, fi, h)
        best = min(best, time.perf_counter() - t0)
    err = float(np.max(np.abs(out - closed_form_eta(kappa, lam))))
    print(json.dumps({
        "kernel": "transient_numpy", "n": int(kappa.size), "steps": a.steps, "seconds": best,
        "case_steps_per_s": kappa.size * a.steps / best, "max_abs_error_vs_closed_form": err,
    }))


if __name__ == "__main__":
    main()
