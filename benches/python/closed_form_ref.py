"""The closed-form eta map of docs/model.md §4-5 in NumPy and in Numba: the same factored formula
as sweetspot's engine (one ln and one exp per case, e^{-a tau_p} = e^{-tau_p}/a), in f64.

    a = kappa (1 + lambda), tau_p = ln(a)/(a - 1), x = exp(-tau_p)
    eta = 4 x^2/((1+lambda)^2 kappa)
        + 2 lambda [ 2 kappa/((1+lambda)(a+1)) (1 - x^2 (1 + (3 + 1/a)/a)) + 2 x^2/(1+lambda)^2 ]
"""
import numpy as np

try:
    import numba
except ImportError:  # the NumPy half still runs
    numba = None


def axes(n_kappa, n_lambda):
    kappa = np.logspace(-2, 2, n_kappa)
    lam = np.linspace(0.0, 1.0, n_lambda)
    return kappa, lam


def eta_numpy(kappa, lam):
    k = kappa[None, :]
    l = lam[:, None]
    one_l = 1.0 + l
    a = k * one_l
    d = a - 1.0
    near = np.abs(d) < 1e-4
    with np.errstate(divide="ignore", invalid="ignore"):
        tp = np.where(near, 1.0 - d * (0.5 - d * (1.0 / 3.0 - d * 0.25)), np.log(a) / d)
    x2 = np.exp(-2.0 * tp)
    frag = 4.0 * x2 / (one_l * one_l * k)
    i1 = 2.0 * k / (one_l * (a + 1.0)) * (1.0 - x2 * (1.0 + (3.0 + 1.0 / a) / a))
    i2 = 2.0 * x2 / (one_l * one_l)
    return (frag + 2.0 * l * (i1 + i2)).astype(np.float32)


if numba is not None:

    @numba.njit(parallel=True, fastmath=True, cache=True)
    def eta_numba(kappa, lam):
        nl, nk = lam.size, kappa.size
        out = np.empty((nl, nk), dtype=np.float32)
        for i in numba.prange(nl):
            l = lam[i]
            one_l = 1.0 + l
            for j in range(nk):
                k = kappa[j]
                a = k * one_l
                d = a - 1.0
                if abs(d) < 1e-4:
                    tp = 1.0 - d * (0.5 - d * (1.0 / 3.0 - d * 0.25))
                else:
                    tp = np.log(a) / d
                x = np.exp(-tp)
                x2 = x * x
                frag = 4.0 * x2 / (one_l * one_l * k)
                i1 = 2.0 * k / (one_l * (a + 1.0)) * (1.0 - x2 * (1.0 + (3.0 + 1.0 / a) / a))
                i2 = 2.0 * x2 / (one_l * one_l)
                out[i, j] = frag + 2.0 * l * (i1 + i2)
        return out
else:
    eta_numba = None
