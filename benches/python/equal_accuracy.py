"""sweetspot's time-stepped solver at its default accuracy against the parallel Numba twin
(transient_numba.py) at the same accuracy, in one run, and the ratio.

The twin covers the rigid hammer with rigid unloading (exp pulse, gamma = inf) on N equal
steps. Its step count comes from a convergence study: N = 100, 200, 400, ... until the
largest error of eta over a side-64 grid against the closed form (relative above 1e-2,
absolute below, as sweetspot states its accuracy) is at most the accuracy 1e-6. It is then
timed at that N on the benchmark grid. sweetspot's row is `accuracy_exp_rigid` of
`sweetspot bench` (the same case on the time-stepped solver, steps chosen per case to 1e-6,
docs/model.md §7), on the same grid.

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

from transient_common import closed_form_eta, grid, incident  # noqa: E402
from transient_numba import run as numba_run  # noqa: E402
from numba import get_num_threads  # noqa: E402

ACCURACY = 1e-6


def rel_error(eta, ref):
    return float(np.max(np.abs(eta - ref) / np.maximum(np.abs(ref), 1e-2)))


def numba_eta(kappa, lam, steps):
    _, fi, h = incident(steps)
    out = np.empty_like(kappa)
    numba_run(kappa, lam, fi, h, out)
    return out


def convergence_study(side=64):
    kappa, lam = grid(side)
    ref = closed_form_eta(kappa, lam)
    study = []
    steps = 100
    while True:
        err = rel_error(numba_eta(kappa, lam, steps), ref)
        study.append((steps, err))
        if err <= ACCURACY or steps >= 1 << 20:
            return steps, study
        steps *= 2


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--binary", default="target/release/sweetspot")
    ap.add_argument("--side", type=int, default=256)
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    steps, study = convergence_study()
    kappa, lam = grid(a.side)
    _, fi, h = incident(steps)
    out = np.empty_like(kappa)
    numba_run(kappa[:8], lam[:8], fi, h, out[:8])
    best = math.inf
    for _ in range(a.repeat):
        t0 = time.perf_counter()
        numba_run(kappa, lam, fi, h, out)
        best = min(best, time.perf_counter() - t0)
    numba_err = rel_error(out, closed_form_eta(kappa, lam))
    numba_rate = kappa.size / best
    res = subprocess.run([a.binary, "bench", "--json", "--side", "16", "--map-side", "0",
                          "--repeat", str(a.repeat), "--transient-side", str(a.side),
                          "--engines", "cpu"], check=True, capture_output=True, text=True)
    rows = json.loads(res.stdout.strip().splitlines()[-1])["results"]
    rust = {r["kernel"]: r for r in rows if r.get("accuracy") is not None}
    print("numba convergence study (steps, largest error of eta vs the closed form):")
    for n, e in study:
        print(f"  {n:>8} {e:.2e}")
    print(f"numba  exp, gamma = inf  {steps} steps  {numba_rate:10.0f} cases/s"
          f"  ({get_num_threads()} threads, error {numba_err:.1e} on the {a.side}^2 grid)")
    r = rust["accuracy_exp_rigid"]
    print(f"rust   exp, gamma = inf  default     {r['cases_per_s']:10.0f} cases/s"
          f"  ({r['device']}, accuracy {r['accuracy']:.0e})")
    print(f"rust / numba = {r['cases_per_s'] / numba_rate:.2f}")
    print("rust, default accuracy, no twin:")
    for k, r in rust.items():
        if k != "accuracy_exp_rigid":
            print(f"  {k:<22} gamma {r.get('gamma')}  n = {r['n']:>6}  {r['cases_per_s']:10.0f}"
                  " cases/s")


if __name__ == "__main__":
    main()
