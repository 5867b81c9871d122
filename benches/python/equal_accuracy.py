"""sweetspot's time-stepped solver at its default accuracy against the parallel Numba twins
at the same accuracy, in one run, and the ratios.

The twins run N equal steps over the profile's support of the smooth profiles exp, texp and
halfsine:2: transient_numba.py for rigid unloading (gamma = inf), transient_numba_gamma.py for
elastic unloading (gamma = 3). Each twin's step count comes from a convergence study on a
side-64 grid: N on the ladder 100 * 2^(j/4) (steps of 19%), the smallest N at which the largest
error of eta and of ft_max over the grid (relative above 1e-2, absolute below, as sweetspot
states its accuracy) is at most the accuracy 1e-6, looked for by doubling and then by quarter
octaves below the first N that meets it. The reference is the twin itself at 2^15 and 2^16
steps extrapolated (Richardson, second order), whose error is far below 1e-6; for exp at
gamma = inf eta's reference is the closed form. The twin is then timed at that N on the
benchmark grid (side 256: 65 536 cases). sweetspot's rows are `accuracy_exp`, `accuracy_texp`,
`accuracy_halfsine` (gamma = 3) and `accuracy_exp_rigid`, `accuracy_texp_rigid`,
`accuracy_halfsine_rigid` (gamma = inf) of `sweetspot bench`: the same cases on the
time-stepped solver, steps chosen per case so that eta and ft_max are within 1e-6
(docs/model.md §7), on the same grid. The twins are given the one N that the study found with
the reference in hand; sweetspot chooses its steps per case from its own error estimate.
That estimate is not always conservative: the script also measures sweetspot's largest error
of eta and ft_max over the side-64 grid (`sweetspot map` against the same reference) and
times the twin held to that error instead of 1e-6. Timing: K rounds (default 2) of every twin
then `sweetspot bench`, the best rate of each row over the rounds (the machine is shared).

Usage: python3 benches/python/equal_accuracy.py [--binary target/release/sweetspot]
       [--side M] [--repeat R] [--rounds K]
"""
import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

from transient_common import closed_form_eta, grid, profile  # noqa: E402
from transient_numba import run_peak as rigid_run  # noqa: E402
from transient_numba_gamma import run as gamma_run  # noqa: E402
from numba import get_num_threads  # noqa: E402

ACCURACY = 1e-6
INF = math.inf
PROFILES = [("exp", INF, "accuracy_exp_rigid"), ("texp", INF, "accuracy_texp_rigid"),
            ("halfsine:2", INF, "accuracy_halfsine_rigid"),
            ("exp", 3.0, "accuracy_exp"), ("texp", 3.0, "accuracy_texp"),
            ("halfsine:2", 3.0, "accuracy_halfsine")]


def sweetspot_map(binary, pulse, gamma, quantity, side):
    """`quantity` of `sweetspot map` at the default accuracy on grid(side), in grid's order."""
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "m.csv")
        subprocess.run([binary, "map", "--quantity", quantity, "--data", path,
                        "--kappa", f"1e-2:1e2:{side}:log", "--lambda", f"0:1:{side}",
                        "--pulse", pulse, "--gamma", str(gamma), "--solver", "transient",
                        "--backend", "cpu"], check=True, capture_output=True)
        data = np.loadtxt(path, delimiter=",", skiprows=1)
    # long format kappa, lambda, value; grid() has lambda rows, kappa columns
    data = data[np.lexsort((data[:, 0], data[:, 1]))]
    kappa, lam = grid(side)
    assert np.allclose(data[:, 0], kappa, rtol=1e-6) and np.allclose(data[:, 1], lam)
    return data


def rel_error(got, ref):
    return float(np.max(np.abs(got - ref) / np.maximum(np.abs(ref), 1e-2)))


def twin(name, gamma, kappa, lam, steps):
    """eta and ft_max of the cases on `steps` equal steps."""
    _, fi, h = profile(name, steps)
    eta = np.empty_like(kappa)
    ft = np.empty_like(kappa)
    if gamma == INF:
        rigid_run(kappa, lam, fi, h, eta, ft)
    else:
        gamma_run(kappa, lam, gamma, fi, h, eta, ft)
    return eta, ft


def reference(name, gamma, kappa, lam):
    ce, cf = twin(name, gamma, kappa, lam, 1 << 15)
    fe, ff = twin(name, gamma, kappa, lam, 1 << 16)
    eta, ft = fe + (fe - ce) / 3.0, ff + (ff - cf) / 3.0
    if name == "exp" and gamma == INF:
        eta = closed_form_eta(kappa, lam)
    return eta, ft


def convergence_study(name, gamma, ref, targets, side=64):
    """The twin's step count for each accuracy of `targets` against `ref` (eta, ft_max on
    grid(side)), and the study."""
    kappa, lam = grid(side)
    ref_eta, ref_ft = ref
    study = {}

    def error(j):
        steps = int(round(100 * 2 ** (j / 4)))
        if steps not in study:
            eta, ft = twin(name, gamma, kappa, lam, steps)
            study[steps] = (rel_error(eta, ref_eta), rel_error(ft, ref_ft))
        return steps, max(study[steps])

    chosen = []
    for target in targets:
        j = 0
        while error(j)[1] > target and j < 40:
            j += 4
        while j > 0 and error(j - 1)[1] <= target:
            j -= 1
        chosen.append(error(j)[0])
    return chosen, sorted(study.items())


def achieved(binary, name, gamma, ref, side=64):
    """sweetspot's largest error of eta and ft_max over the side-64 grid at its default
    accuracy (`sweetspot map`, f32 values: 6e-8 relative)."""
    kappa, lam = grid(side)
    worst = 0.0
    for q, r in zip(["eta", "ft_max"], ref):
        m = sweetspot_map(binary, name, "inf" if gamma == INF else gamma, q, side)
        worst = max(worst, rel_error(m[:, 2], r))
    return worst


def timed_twin(name, gamma, steps, side, repeat):
    kappa, lam = grid(side)
    twin(name, gamma, kappa[:8], lam[:8], steps)  # compiled already; warm
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        twin(name, gamma, kappa, lam, steps)
        best = min(best, time.perf_counter() - t0)
    return kappa.size / best


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--binary", default="target/release/sweetspot")
    ap.add_argument("--side", type=int, default=256)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--rounds", type=int, default=2)
    a = ap.parse_args()
    t_start = time.perf_counter()
    load = [os.getloadavg()[0]]
    studies = []
    for name, gamma, row in PROFILES:
        kappa, lam = grid(64)
        ref = reference(name, gamma, kappa, lam)
        worst = achieved(a.binary, name, gamma, ref)
        (steps, steps_w), study = convergence_study(name, gamma, ref, [ACCURACY, worst])
        studies.append((name, gamma, row, steps, study, worst, steps_w))
    # Timing: --rounds rounds of (every twin, then `sweetspot bench`), the best rate of each
    # row over the rounds (the machine is shared: the best is the least disturbed).
    best = {}
    rust = {}
    for _ in range(a.rounds):
        for name, gamma, row, steps, study, worst, steps_w in studies:
            for n in (steps, steps_w):
                r = timed_twin(name, gamma, n, a.side, a.repeat)
                best[(name, gamma, n)] = max(best.get((name, gamma, n), 0.0), r)
        res = subprocess.run([a.binary, "bench", "--json", "--side", "16", "--map-side", "0",
                              "--repeat", str(a.repeat), "--transient-side", str(a.side),
                              "--engines", "cpu"], check=True, capture_output=True, text=True)
        rows = json.loads(res.stdout.strip().splitlines()[-1])["results"]
        for r in rows:
            if r.get("accuracy") is not None:
                k = r["kernel"]
                if k not in rust or r["cases_per_s"] > rust[k]["cases_per_s"]:
                    rust[k] = r
        load.append(os.getloadavg()[0])
    twins = [(name, gamma, row, steps, study, best[(name, gamma, steps)], worst, steps_w,
              best[(name, gamma, steps_w)])
             for name, gamma, row, steps, study, worst, steps_w in studies]
    for name, gamma, row, steps, study, rate, worst, steps_w, rate_w in twins:
        print(f"numba {name} gamma {gamma} convergence study (steps, largest error of eta and "
              "of ft_max vs the reference):")
        for n, (e, f) in study:
            mark = "  <- 1e-6" if n == steps else ""
            mark += "  <- sweetspot's largest error" if n == steps_w else ""
            print(f"  {n:>8} {e:.2e} {f:.2e}{mark}")
    print(f"{'profile':<11} {'gamma':>5} {'numba steps':>11} {'numba cases/s':>14}"
          f" {'rust cases/s':>13}  rust/numba  ({get_num_threads()} numba threads,"
          f" {a.side * a.side} cases)")
    for name, gamma, row, steps, study, rate, worst, steps_w, rate_w in twins:
        r = rust[row]
        print(f"{name:<11} {gamma:>5} {steps:>11} {rate:>14.0f} {r['cases_per_s']:>13.0f}"
              f"  {r['cases_per_s'] / rate:10.2f}")
    print("sweetspot's largest error over the side-64 grid (eta or ft_max), and the twin held to "
          "that error instead of 1e-6:")
    print(f"{'profile':<11} {'gamma':>5} {'rust error':>10} {'numba steps':>11}"
          f" {'numba cases/s':>14}  rust/numba")
    for name, gamma, row, steps, study, rate, worst, steps_w, rate_w in twins:
        r = rust[row]
        print(f"{name:<11} {gamma:>5} {worst:>10.2e} {steps_w:>11} {rate_w:>14.0f}"
              f"  {r['cases_per_s'] / rate_w:10.2f}")
    print("rust, default accuracy, no twin:")
    twinned = {row for _, _, row in PROFILES}
    for k, r in rust.items():
        if k not in twinned:
            print(f"  {k:<22} gamma {r.get('gamma')}  n = {r['n']:>6}  {r['cases_per_s']:10.0f}"
                  " cases/s")
    print(f"({time.perf_counter() - t_start:.0f} s; 1-minute load average at the start and "
          f"after each round: {', '.join(f'{x:.2f}' for x in load)})")


if __name__ == "__main__":
    main()
