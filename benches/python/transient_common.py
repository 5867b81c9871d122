"""Shared pieces of the Python twins of the CPU transient kernel (src/model/transient.rs).

The case set and stepping are those of `sweetspot bench`'s `transient` row: the rigid-hammer
pulse f_i = -exp(-tau) on N equal steps over [0, 40], normalised to energy 1/2 on its
piecewise-linear table, gamma = inf, a (kappa, lambda) grid of side M (kappa log-spaced
1e-2..1e2 along columns, lambda 0..1 along rows).
"""
import math

import numpy as np

EXP_END = 40.0
# 1/n! for n = 0..25
INV_FACT = np.array([1.0 / math.factorial(n) for n in range(26)])
SERIES_TERMS = 22


def incident(n):
    """Node times, forces (normalised to energy 1/2) and the step h of the exp pulse."""
    return profile("exp", n)


# Supports of the smooth profiles (docs/model.md §2): exp and texp are cut where their
# amplitude is negligible (4e-18 and below), halfsine:D ends at D.
SUPPORT = {"exp": EXP_END, "texp": 46.0, "halfsine:2": 2.0}


def profile(name, n):
    """Node times, forces (normalised to energy 1/2 on the piecewise-linear table) and the
    step h of `name` on n equal steps over its support."""
    end = SUPPORT[name]
    t = np.linspace(0.0, end, n + 1)
    if name == "exp":
        f = -np.exp(-t)
    elif name == "texp":
        f = -t * np.exp(-t)
    else:
        f = -np.sin(math.pi * t / end)
        f[-1] = 0.0
    a, b = f[:-1], f[1:]
    e = np.sum((t[1:] - t[:-1]) * (a * a + a * b + b * b) / 3.0)
    return t, f * math.sqrt(0.5 / e), end / n


def grid(m):
    kappa = np.exp(np.linspace(math.log(1e-2), math.log(1e2), m))
    lam = np.linspace(0.0, 1.0, m)
    K, L = np.meshgrid(kappa, lam)
    return K.ravel(), L.ravel()


def closed_form_eta(kappa, lam):
    """docs/model.md §5, for the check of both twins."""
    a = kappa * (1.0 + lam)
    d = a - 1.0
    tau_p = np.where(np.abs(d) < 1e-4, 1.0 - d * (0.5 - d * (1.0 / 3.0 - d * 0.25)),
                     np.log(a) / np.where(d == 0, 1.0, d))
    x = np.exp(-tau_p)
    one_l = 1.0 + lam
    ft = 2.0 * x / one_l
    i1 = 2.0 * kappa / (one_l * (a + 1.0)) * (1.0 - x * x * (1.0 + (3.0 + 1.0 / a) / a))
    i2 = 2.0 * x * x / (one_l * one_l)
    return ft * ft / kappa + 2.0 * lam * (i1 + i2)
