"""Parallel Numba twin of the Monte Carlo row of `sweetspot bench` (cli/bench.rs, mc_bench_job).

The same per-sample work as engine::mc_block: four uncertain inputs drawn by inversion
(impact velocity and rock modulus normal truncated above 0, rock density triangular, specific
energy lognormal; Acklam's inverse normal), the groups kappa and lambda (P 11), the closed-form
eta (docs/model.md §5), energy and ROP, then per block of 4096 samples the shifted sums and squares
of the five quantities, their extremes and a 1000-bin eta histogram over [0, 1], merged at the
end. Not the same random numbers: the four uniforms of sample i are a SplitMix64 hash of
(seed, i, input) instead of Philox4x32-10 (cheaper, so the comparison favours this twin), and
there are no quantile sketches (the Rust row keeps five of them).
Usage: python3 mc_numba.py [--samples N] [--repeat R]; prints one JSON line.
"""
import argparse
import json
import math
import time

import numpy as np
from numba import njit, prange, get_num_threads

BLOCK = 4096
BINS = 1000
M64 = (1 << 64) - 1

# Acklam's coefficients (src/sample/dist.rs).
A = np.array([-3.969683028665376e+01, 2.209460984245205e+02, -2.759285104469687e+02,
              1.38357751867269e+02, -3.066479806614716e+01, 2.506628277459239e+00])
B = np.array([-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
              6.680131188771972e+01, -1.328068155288572e+01])
C = np.array([-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
              -2.549732539343734e+00, 4.374664141464968e+00, 2.938163982698783e+00])
D = np.array([7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
              3.754408661907416e+00])
P_LOW = 0.02425

# The benchmark job (cli/bench.rs mc_bench_job), SI units.
HAMMER_MASS, FREQUENCY = 12.0, 25.0
V0_MEAN, V0_STD = 9.0, 0.3
BIT_E, BIT_RHO, BIT_A = 210e9, 7850.0, 4.5e-3
ROCK_E_MEAN, ROCK_E_STD = 60e9, 6e9
RHO_LO, RHO_MODE, RHO_HI = 2600.0, 2650.0, 2700.0
ROCK_A, HOLE_A = 7.5e-2, 1.04e-2
SE_MEDIAN, SE_SIGMA = 2.5e8, 0.25
STIFFNESS, THRESHOLD = 4e9, 0.0


def normal_cdf(x):
    return 0.5 * math.erfc(-x / math.sqrt(2.0))


@njit(cache=True, inline="always")
def mix(z):
    # SplitMix64 finaliser (Steele, Lea & Flood 2014), on uint64 with wrap-around.
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


@njit(cache=True, inline="always")
def uniform(seed, i, j):
    z = mix(seed + np.uint64(i) * np.uint64(4) + np.uint64(j) + np.uint64(0x9E3779B97F4A7C15))
    return ((z >> np.uint64(11)) + 0.5) * (1.0 / 9007199254740992.0)


@njit(cache=True, inline="always")
def norm_q(p):
    if P_LOW <= p <= 1.0 - P_LOW:
        q = p - 0.5
        r = q * q
        return ((((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
                / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0))
    if p < 0.5:
        pt, sign = p, 1.0
    else:
        pt, sign = 1.0 - p, -1.0
    q = math.sqrt(-2.0 * math.log(pt))
    return sign * ((((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
                   / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0))


@njit(cache=True, inline="always")
def eta_closed_form(kappa, lam):
    a = kappa * (1.0 + lam)
    d = a - 1.0
    if abs(d) < 1e-4:
        tau_p = 1.0 - d * (0.5 - d * (1.0 / 3.0 - d * 0.25))
    else:
        tau_p = math.log(a) / d
    x = math.exp(-tau_p)
    one_l = 1.0 + lam
    ft = 2.0 * x / one_l
    i1 = 2.0 * kappa / (one_l * (a + 1.0)) * (1.0 - x * x * (1.0 + (3.0 + 1.0 / a) / a))
    i2 = 2.0 * x * x / (one_l * one_l)
    return ft * ft / kappa + 2.0 * lam * (i1 + i2)


@njit(cache=True, parallel=True, fastmath=False)
def run(n, seed, fa_v, fa_e, shift, s1, s2, lo, hi, hist):
    # Contiguous runs of blocks, one per part (a few per thread), as in engine::cpu.
    nb = (n + BLOCK - 1) // BLOCK
    parts = s1.shape[0]
    fc = (RHO_MODE - RHO_LO) / (RHO_HI - RHO_LO)
    for p in prange(parts):
        q = np.empty(5)
        bs1 = np.empty(5)
        bs2 = np.empty(5)
        for b in range(nb * p // parts, nb * (p + 1) // parts):
            block_sample_loop(b, n, seed, fa_v, fa_e, fc, shift, q, bs1, bs2, lo[p], hi[p],
                              hist[p])
            for j in range(5):
                s1[p, j] += bs1[j]
                s2[p, j] += bs2[j]


@njit(cache=True, inline="always")
def block_sample_loop(b, n, seed, fa_v, fa_e, fc, shift, q, s1, s2, lo, hi, hist):
    s1[:] = 0.0
    s2[:] = 0.0
    end = min((b + 1) * BLOCK, n)
    for i in range(b * BLOCK, end):
        v0 = V0_MEAN + V0_STD * norm_q(fa_v + uniform(seed, i, 0) * (1.0 - fa_v))
        er = ROCK_E_MEAN + ROCK_E_STD * norm_q(fa_e + uniform(seed, i, 1) * (1.0 - fa_e))
        u = uniform(seed, i, 2)
        if u < fc:
            rr = RHO_LO + math.sqrt(u * (RHO_HI - RHO_LO) * (RHO_MODE - RHO_LO))
        else:
            rr = RHO_HI - math.sqrt((1.0 - u) * (RHO_HI - RHO_LO) * (RHO_HI - RHO_MODE))
        se = SE_MEDIAN * math.exp(SE_SIGMA * norm_q(uniform(seed, i, 3)))
        kappa = STIFFNESS * HAMMER_MASS / (BIT_RHO * BIT_E * BIT_A * BIT_A)
        lam = BIT_A / ROCK_A * math.sqrt(BIT_E * BIT_RHO / (er * rr))
        eta = eta_closed_form(kappa, lam)
        energy = eta * 0.5 * HAMMER_MASS * v0 * v0
        rop = 3600.0 * FREQUENCY / (se * HOLE_A) * max(energy - THRESHOLD, 0.0)
        q[0], q[1], q[2], q[3], q[4] = eta, kappa, lam, energy, rop
        for j in range(5):
            d = q[j] - shift[j]
            s1[j] += d
            s2[j] += d * d
            lo[j] = min(lo[j], q[j])
            hi[j] = max(hi[j], q[j])
        k = int(eta * BINS)
        hist[min(max(k, 0), BINS - 1)] += 1


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=float, default=1e7)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    n = int(args.samples)
    nb = (n + BLOCK - 1) // BLOCK
    parts = max(1, min(nb, 4 * get_num_threads()))
    fa_v = normal_cdf(-V0_MEAN / V0_STD)
    fa_e = normal_cdf(-ROCK_E_MEAN / ROCK_E_STD)
    kappa0 = STIFFNESS * HAMMER_MASS / (BIT_RHO * BIT_E * BIT_A * BIT_A)
    lam0 = BIT_A / ROCK_A * math.sqrt(BIT_E * BIT_RHO / (ROCK_E_MEAN * RHO_MODE))
    eta0 = eta_closed_form(kappa0, lam0)
    e0 = eta0 * 0.5 * HAMMER_MASS * V0_MEAN ** 2
    shift = np.array([eta0, kappa0, lam0, e0, 3600.0 * FREQUENCY / (SE_MEDIAN * HOLE_A) * e0])

    def once():
        s1 = np.zeros((parts, 5))
        s2 = np.zeros((parts, 5))
        lo = np.full((parts, 5), np.inf)
        hi = np.full((parts, 5), -np.inf)
        hist = np.zeros((parts, BINS), dtype=np.int64)
        t = time.perf_counter()
        run(n, np.uint64(1), fa_v, fa_e, shift, s1, s2, lo, hi, hist)
        # The merge: the parts' sums summed exactly (math.fsum), counts added.
        mean = shift + np.array([math.fsum(s1[:, j]) for j in range(5)]) / n
        counts = hist.sum(axis=0)
        dt = time.perf_counter() - t
        return dt, mean, counts

    once()  # compile and warm up
    best, mean, counts = min((once() for _ in range(args.repeat)), key=lambda r: r[0])
    assert counts.sum() == n
    print(json.dumps({
        "kernel": "mc", "impl": "numba", "threads": get_num_threads(), "n": n,
        "seconds": best, "samples_per_s": n / best, "eta_mean": mean[0],
    }))


if __name__ == "__main__":
    main()
