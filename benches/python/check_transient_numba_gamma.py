"""Checks of the finite-gamma Numba twin (transient_numba_gamma.py) against derived facts and
against sweetspot: exits non-zero on the first failure.

- the energy balance: incident = eta + eta_refl, and the interface work (the time integral of
  -f_t dp) equals the loop area kappa p_max^2 (1 - 1/gamma)/2 once the interface has relaxed;
- a linear law (gamma = 1) dissipates nothing;
- gamma -> inf is rigid unloading: at gamma = 1e9 the twin meets the rigid twin
  (transient_numba.py) to O(1/gamma);
- second order in the step: each halving of 200, 400, 800 steps shrinks the error envelope
  over 16 stiffnesses (against 64x finer steps) at least 3.5x;
- with --binary: on equal steps the twin is sweetspot's solver (`point --steps N`) to rounding,
  and the twin converged (2^15 and 2^16 steps, extrapolated) meets `point` at its default
  accuracy (1e-6 on eta and ft_max, relative above 1e-2, absolute below). That last check is
  of sweetspot's step choice, not of the twin: it fails where sweetspot misses its accuracy.

Usage: python3 benches/python/check_transient_numba_gamma.py [--binary target/release/sweetspot]
"""
import argparse
import json
import os
import subprocess
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

from transient_common import profile  # noqa: E402
from transient_numba import one_case as rigid_case  # noqa: E402
from transient_numba_gamma import one_case  # noqa: E402

PULSES = ["exp", "texp", "halfsine:2"]
CASES = [(0.01, 0.0), (0.3, 0.7), (2.0, 0.3), (30.0, 1.0), (1000.0, 0.5)]
FAILED = []


def check(ok, what):
    if not ok:
        FAILED.append(what)
        print("FAIL", what)


def case(pulse, kappa, lam, gamma, steps):
    _, fi, h = profile(pulse, steps)
    eta, ft, refl, inc, work, frag = one_case(kappa, lam, gamma, fi, h)
    return dict(eta=eta, ft_max=ft, eta_refl=refl, incident=inc, interface_work=work,
                eta_frag=frag)


def converged(pulse, kappa, lam, gamma):
    """Richardson on 2^15 and 2^16 steps (second order)."""
    c = case(pulse, kappa, lam, gamma, 1 << 15)
    f = case(pulse, kappa, lam, gamma, 1 << 16)
    return {k: f[k] + (f[k] - c[k]) / 3.0 for k in f}


def rel(x, y):
    return abs(x - y) / max(abs(y), 1e-2)


def balance():
    for pulse in PULSES:
        for gamma in [1.0, 1.5, 3.0, 10.0, 1e3]:
            for kappa in [0.05, 1.0, 20.0, 1e5]:
                for lam in [0.0, 0.4, 3.0]:
                    t = case(pulse, kappa, lam, gamma, 300)
                    what = f"{pulse} kappa {kappa} lambda {lam} gamma {gamma}"
                    check(abs(t["incident"] - 1.0) < 1e-12, f"incident energy 1: {what}")
                    check(abs(t["incident"] - t["eta"] - t["eta_refl"]) < 1e-9,
                          f"energy balance: {what} {t}")
                    check(abs(t["interface_work"] - t["eta_frag"]) < 1e-9,
                          f"interface work = loop area: {what} {t}")
                    check(t["eta_frag"] >= 0.0 and t["eta_refl"] >= 0.0, f"signs: {what}")
                    if gamma == 1.0:
                        check(t["eta_frag"] == 0.0, f"linear law dissipates nothing: {what}")


def rigid_limit():
    for pulse in PULSES:
        _, fi, h = profile(pulse, 400)
        for kappa, lam in CASES:
            t = case(pulse, kappa, lam, 1e9, 400)
            r, rf = rigid_case(kappa, lam, fi, h)
            check(abs(t["eta"] - r) < 1e-7, f"gamma -> inf: {pulse} {kappa} {lam}: "
                  f"{t['eta']} vs rigid {r}")
            check(abs(t["ft_max"] - rf) < 1e-7, f"gamma -> inf, ft_max: {pulse} {kappa} {lam}")


def second_order():
    for pulse in PULSES:
        for lam, gamma in [(0.5, 3.0), (0.2, 1.0), (0.0, 10.0)]:
            ks = 0.5 * 4.0 ** (np.arange(16) / 15.0)
            refs = [case(pulse, k, lam, gamma, 200 * 64)["eta"] for k in ks]
            errs = [max(abs(case(pulse, k, lam, gamma, n)["eta"] - r) for k, r in zip(ks, refs))
                    for n in [200, 400, 800]]
            for a, b in zip(errs, errs[1:]):
                check(a / b >= 3.5, f"second order: {pulse} lambda {lam} gamma {gamma}: {errs}")


def against_sweetspot(binary):
    def point(pulse, kappa, lam, extra):
        out = subprocess.run([binary, "point", "--kappa", str(kappa), "--lambda", str(lam),
                              "--gamma", "3", "--pulse", pulse, "--json"] + extra,
                             check=True, capture_output=True, text=True).stdout
        return json.loads(out)

    for pulse in PULSES:
        for kappa, lam in CASES:
            what = f"{pulse} kappa {kappa} lambda {lam}"
            t = case(pulse, kappa, lam, 3.0, 400)
            r = point(pulse, kappa, lam, ["--steps", "400"])
            for k in ["eta", "ft_max", "eta_refl", "eta_frag"]:
                check(abs(t[k] - r[k]) < 1e-12, f"equal steps, {k}: {what}: {t[k]} {r[k]}")
            c = converged(pulse, kappa, lam, 3.0)
            r = point(pulse, kappa, lam, [])
            for k in ["eta", "ft_max"]:
                check(rel(r[k], c[k]) <= 1e-6, f"default accuracy, {k}: {what}: "
                      f"{r[k]} vs converged {c[k]}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--binary")
    a = ap.parse_args()
    balance()
    rigid_limit()
    second_order()
    if a.binary:
        against_sweetspot(a.binary)
    if FAILED:
        print(f"{len(FAILED)} checks failed")
        sys.exit(1)
    print("all checks passed")


if __name__ == "__main__":
    main()
