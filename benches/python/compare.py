#!/usr/bin/env python3
"""Runs the closed-form eta map in NumPy, Numba and sweetspot in one go and prints the ratios.

    python3 benches/python/compare.py [--side 4096] [--bin target/release/sweetspot]

1. Kernel: the eta map of side x side cases (kappa 1e-2..1e2 log, lambda 0..1), best of
   several runs after a warm-up, in cases/s; sweetspot's figure is `sweetspot bench --json`
   (closed_form, cpu). The results of NumPy and Numba are checked against each other.
2. End to end: `sweetspot map --kappa 1e-2:1e2:2048:log --lambda 0:1:2048 --data m.npy -o m.png`
   (the annotated figure, and with --bare the plain grid image) against NumPy + matplotlib
   doing the same (compute, np.save, imsave), wall time, best of 5 (3 for NumPy).
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from closed_form_ref import axes, eta_numba, eta_numpy  # noqa: E402


def best(f, repeat):
    f()
    t = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        t = min(t, time.perf_counter() - t0)
    return t


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--side", type=int, default=4096)
    p.add_argument("--repeat", type=int, default=5)
    p.add_argument("--bin", default="target/release/sweetspot")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    args = p.parse_args()
    n = args.side * args.side
    kappa, lam = axes(args.side, args.side)
    rows = {}

    # NumPy on a quarter of the grid (it is slow) and scaled per case.
    q = max(args.side // 4, 16)
    kq, lq = axes(args.side, q)
    t = best(lambda: eta_numpy(kq, lq), max(1, args.repeat // 2))
    rows["numpy"] = kq.size * lq.size / t
    if eta_numba is not None:
        t = best(lambda: eta_numba(kappa, lam), args.repeat)
        rows["numba"] = n / t
        diff = np.max(np.abs(eta_numba(kq, lq).astype(np.float64) - eta_numpy(kq, lq)))
        assert diff < 1e-6, f"numba and numpy disagree by {diff}"
    out = subprocess.run(
        # Only the closed-form rows matter here: the other rows are kept small.
        [args.bin, "bench", "--json", "--side", str(args.side), "--repeat", str(args.repeat),
         "--engines", "cpu", "--map-side", "0", "--mc-samples", "100000", "--transient-side", "8"],
        check=True, capture_output=True, text=True,
    ).stdout
    for r in json.loads(out)["results"]:
        if r["kernel"] == "closed_form":
            rows[f"sweetspot-{r['backend']}"] = r["cases_per_s"]

    # End to end at 2048 x 2048.
    e2e = {}
    with tempfile.TemporaryDirectory() as d:
        # The README's map command as a user types it (annotated figure, --backend auto), and
        # --bare: the plain grid image, as imsave writes it.
        cmd = [args.bin, "map", "--kappa", "1e-2:1e2:2048:log", "--lambda", "0:1:2048",
               "--data", os.path.join(d, "m.npy"), "-o", os.path.join(d, "m.png")]
        e2e["sweetspot"] = best(lambda: subprocess.run(cmd, check=True, capture_output=True), 5)
        bare = cmd[:2] + ["--bare"] + cmd[2:]
        e2e["sweetspot --bare"] = best(lambda: subprocess.run(bare, check=True, capture_output=True), 5)
        try:
            import matplotlib
            matplotlib.use("Agg")
            import matplotlib.pyplot as plt

            def numpy_e2e():
                k2, l2 = axes(2048, 2048)
                m = eta_numpy(k2, l2)
                np.save(os.path.join(d, "p.npy"), m)
                plt.imsave(os.path.join(d, "p.png"), m, origin="lower", cmap="viridis")

            e2e["numpy+matplotlib"] = best(numpy_e2e, 3)
        except ImportError:
            pass

    if args.json:
        print(json.dumps({"kernel_cases_per_s": rows, "map_2048_seconds": e2e}))
        return
    print(f"closed-form eta map, {args.side} x {args.side} cases, f64 (cases/s):")
    for k, v in rows.items():
        print(f"  {k:<16} {v / 1e6:10.1f} M/s")
    ours = rows.get("sweetspot-cpu")
    if ours:
        for k in ("numpy", "numba"):
            if k in rows:
                print(f"  sweetspot-cpu / {k:<6} {ours / rows[k]:8.2f}x")
    print("map 2048 x 2048 end to end (compute, .npy, .png), seconds:")
    for k, v in e2e.items():
        print(f"  {k:<18} {v:8.3f} s")
    if "numpy+matplotlib" in e2e:
        for k in ("sweetspot", "sweetspot --bare"):
            print(f"  numpy+matplotlib / {k:<16} {e2e['numpy+matplotlib'] / e2e[k]:8.2f}x")


if __name__ == "__main__":
    main()
