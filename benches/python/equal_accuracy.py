"""sweetspot's time-stepped solver at its default accuracy against the parallel Numba twin
(transient_numba.py) at the same accuracy, in one run, and the ratios.

The twin covers rigid unloading (gamma = inf) of the smooth profiles exp, texp and
halfsine:2 on N equal steps over the profile's support. Its step count comes from a
convergence study: N = 100, 200, 400, ... until the largest error of eta over a side-64 grid
(relative above 1e-2, absolute below, as sweetspot states its accuracy) is at most the
accuracy 1e-6. The reference is the closed form for exp and, for texp and halfsine:2, which
have none, the twin itself at 2^15 and 2^16 steps extrapolated (Richardson, second order),
whose error is far below 1e-6. The twin is then timed at that N on the benchmark grid.
sweetspot's rows are `accuracy_exp_rigid`, `accuracy_texp_rigid` and
`accuracy_halfsine_rigid` of `sweetspot bench` (the same cases on the time-stepped solver,
steps chosen per case so that eta and ft_max are within 1e-6, docs/model.md §7), on the same
grid. sweetspot's accuracy covers ft_max as well as eta; the twin's only eta.

Usage: python3 benches/python/equal_accuracy.py [--binary target/release/sweetspot]
       [--side M] [--repeat R]
"""
import argparse
import json
import math
import os
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

from transient_common import closed_form_eta, grid, profile  # noqa: E402
from transient_numba import run as numba_run  # noqa: E402
from numba import get_num_threads  # noqa: E402

ACCURACY = 1e-6
PROFILES = [("exp", "accuracy_exp_rigid"), ("texp", "accuracy_texp_rigid"),
            ("halfsine:2", "accuracy_halfsine_rigid")]


def rel_error(eta, ref):
    return float(np.max(np.abs(eta - ref) / np.maximum(np.abs(ref), 1e-2)))


def numba_eta(name, kappa, lam, steps):
    _, fi, h = profile(name, steps)
    out = np.empty_like(kappa)
    numba_run(kappa, lam, fi, h, out)
    return out


def reference(name, kappa, lam):
    if name == "exp":
        return closed_form_eta(kappa, lam)
    coarse = numba_eta(name, kappa, lam, 1 << 15)
    fine = numba_eta(name, kappa, lam, 1 << 16)
    return fine + (fine - coarse) / 3.0


def convergence_study(name, side=64):
    kappa, lam = grid(side)
    ref = reference(name, kappa, lam)
    study = []
    steps = 100
    while True:
        err = rel_error(numba_eta(name, kappa, lam, steps), ref)
        study.append((steps, err))
        if err <= ACCURACY or steps >= 1 << 20:
            return steps, study
        steps *= 2


def timed_numba(name, steps, side, repeat):
    kappa, lam = grid(side)
    _, fi, h = profile(name, steps)
    out = np.empty_like(kappa)
    numba_run(kappa[:8], lam[:8], fi, h, out[:8])
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        numba_run(kappa, lam, fi, h, out)
        best = min(best, time.perf_counter() - t0)
    return kappa.size / best


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--binary", default="target/release/sweetspot")
    ap.add_argument("--side", type=int, default=256)
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    twins = []
    for name, row in PROFILES:
        steps, study = convergence_study(name)
        rate = timed_numba(name, steps, a.side, a.repeat)
        twins.append((name, row, steps, study, rate))
    res = subprocess.run([a.binary, "bench", "--json", "--side", "16", "--map-side", "0",
                          "--repeat", str(a.repeat), "--transient-side", str(a.side),
                          "--engines", "cpu"], check=True, capture_output=True, text=True)
    rows = json.loads(res.stdout.strip().splitlines()[-1])["results"]
    rust = {r["kernel"]: r for r in rows if r.get("accuracy") is not None}
    for name, row, steps, study, rate in twins:
        print(f"numba {name} convergence study (steps, largest error of eta vs the reference):")
        for n, e in study:
            print(f"  {n:>8} {e:.2e}")
    print(f"{'profile':<11} {'numba steps':>11} {'numba cases/s':>14} {'rust cases/s':>13}"
          f"  rust/numba  ({get_num_threads()} numba threads)")
    for name, row, steps, study, rate in twins:
        r = rust[row]
        print(f"{name:<11} {steps:>11} {rate:>14.0f} {r['cases_per_s']:>13.0f}"
              f"  {r['cases_per_s'] / rate:10.2f}")
    print("rust, default accuracy, no twin:")
    twinned = {row for _, row in PROFILES}
    for k, r in rust.items():
        if k not in twinned:
            print(f"  {k:<22} gamma {r.get('gamma')}  n = {r['n']:>6}  {r['cases_per_s']:10.0f}"
                  " cases/s")


if __name__ == "__main__":
    main()
