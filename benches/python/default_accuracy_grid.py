"""sweetspot's default accuracy over a whole grid: eta and ft_max of `sweetspot map` (the
time-stepped solver at its default step choice, docs/model.md §7) against the converged Numba
twins (transient_numba.py for gamma = inf, transient_numba_gamma.py for finite gamma: 2^15 and
2^16 equal steps, Richardson-extrapolated) on the grid of equal_accuracy.py, for exp, texp and
halfsine:2. Prints the largest error of each (relative above 1e-2, absolute below) and exits
non-zero where one exceeds the accuracy 1e-6 (plus the 6e-8 of the map's f32 values).

Usage: python3 benches/python/default_accuracy_grid.py [--binary target/release/sweetspot]
       [--side M] [--gamma G ...]
"""
import argparse
import math
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

from equal_accuracy import reference, sweetspot_map  # noqa: E402
from transient_common import grid  # noqa: E402

ACCURACY = 1e-6
F32 = 6e-8


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--binary", default="target/release/sweetspot")
    ap.add_argument("--side", type=int, default=64)
    ap.add_argument("--gamma", type=float, nargs="*", default=[math.inf, 3.0])
    a = ap.parse_args()
    kappa, lam = grid(a.side)
    bad = 0
    for gamma in a.gamma:
        for pulse in ["exp", "texp", "halfsine:2"]:
            ref = dict(zip(["eta", "ft_max"], reference(pulse, gamma, kappa, lam)))
            line = f"{pulse:<11} gamma {gamma:<4}"
            for q in ["eta", "ft_max"]:
                m = sweetspot_map(a.binary, pulse, "inf" if gamma == math.inf else gamma, q,
                                  a.side)
                err = np.abs(m[:, 2] - ref[q]) / np.maximum(np.abs(ref[q]), 1e-2)
                i = int(np.argmax(err))
                line += (f"  {q} {err[i]:.2e} (kappa {kappa[i]:.3g}, lambda {lam[i]:.3g})")
                bad += err[i] > ACCURACY + F32
            print(line)
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
