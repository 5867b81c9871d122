#!/usr/bin/env python3
"""Times sweetspot.grid (the Python package) against the CPU engine's own time for the same
grid and against the NumPy closed form.

    pip install ./python
    python3 benches/python/bench_binding.py [--side 2048] [--repeat 7] [--bin target/release/sweetspot]

1. Engine: `sweetspot bench --json --engines cpu --side N` (the closed_form row on the CPU
   engine, best of --repeat after a warm-up): the evaluation alone, from Rust.
2. Binding: sweetspot.grid("1e-2:1e2:N:log", "0:1:N", backend="cpu"), wall time of the call
   from Python (argument conversion, engine, array hand-over), best of --repeat after a
   warm-up. The result is checked against the NumPy closed form.
3. NumPy peer: benches/python/closed_form_ref.eta_numpy on the same axes (best of 3).
"""
import argparse
import json
import os
import subprocess
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from closed_form_ref import axes, eta_numpy  # noqa: E402

import sweetspot  # noqa: E402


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
    p.add_argument("--side", type=int, default=2048)
    p.add_argument("--repeat", type=int, default=7)
    p.add_argument("--bin", default="target/release/sweetspot")
    args = p.parse_args()
    n = args.side
    spec = (f"1e-2:1e2:{n}:log", f"0:1:{n}")

    out = subprocess.run(
        # Only the closed-form row matters: the others are kept small.
        [args.bin, "bench", "--json", "--engines", "cpu", "--side", str(n), "--repeat",
         str(args.repeat), "--map-side", "0", "--transient-side", "2", "--transient-steps", "10",
         "--mc-samples", "1000"],
        capture_output=True, text=True, check=True,
    )
    rows = json.loads(out.stdout)["results"]
    engine = next(r for r in rows if r["kernel"] == "closed_form" and r["backend"] == "cpu"
                  and r["measure"] == "end_to_end")
    t_engine = engine["seconds"]

    t_binding = best(lambda: sweetspot.grid(*spec, backend="cpu"), args.repeat)
    kappa, lam = axes(n, n)
    t_numpy = best(lambda: eta_numpy(kappa, lam), 3)
    diff = np.max(np.abs(sweetspot.grid(*spec, backend="cpu").astype(np.float64)
                         - eta_numpy(kappa, lam)))
    assert diff < 1e-6, f"sweetspot and numpy disagree by {diff}"

    cases = n * n
    print(f"{n} x {n} = {cases} cases, closed form, best of {args.repeat}")
    print(f"{'engine (sweetspot bench)':<28}{t_engine * 1e3:>10.1f} ms {cases / t_engine / 1e6:>9.1f} M cases/s")
    print(f"{'sweetspot.grid (Python)':<28}{t_binding * 1e3:>10.1f} ms {cases / t_binding / 1e6:>9.1f} M cases/s"
          f"   {t_binding / t_engine:.3f} x the engine")
    print(f"{'NumPy closed form':<28}{t_numpy * 1e3:>10.1f} ms {cases / t_numpy / 1e6:>9.1f} M cases/s"
          f"   {t_numpy / t_binding:.1f} x sweetspot.grid")


if __name__ == "__main__":
    main()
