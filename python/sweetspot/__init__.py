"""sweetspot: stress-wave energy transfer in percussive drilling, on NumPy arrays.

The functions run the sweetspot library's engines (the same as the ``sweetspot`` command
line: CPU with all cores, or a GPU through wgpu) with the GIL released; Ctrl-C interrupts a
long evaluation. Results are NumPy arrays (the engine's buffer, not copied) or plain dicts
with the keys of the command's ``--json`` output. Bad input raises ValueError with the
command line's message, naming the argument and the value.

    >>> import sweetspot
    >>> eta = sweetspot.grid("1e-2:1e2:512:log", "0:1:256")      # shape (256, 512), float32
    >>> float(sweetspot.evaluate(1.0, 0.0))                        # 4/e^2
    0.5413411...

The physics of every quantity is in the repository's docs/model.md.
"""

from __future__ import annotations

import json
import math
import os
import warnings as _warnings
from typing import Any, Dict, Optional, Sequence, Tuple, Union

import numpy as np

from . import _sweetspot as _ext

__all__ = [
    "QUANTITIES",
    "OBJECTIVES",
    "SI_KEYS",
    "evaluate",
    "grid",
    "axis",
    "point",
    "ridge",
    "wob",
    "calibrate",
    "mc",
    "identify",
    "synth",
    "__version__",
]

__version__: str = _ext.version()

#: The quantities the engines compute (docs/model.md §4, §5).
QUANTITIES: Tuple[str, ...] = ("eta", "eta_frag", "eta_rad", "eta_refl", "ft_max", "tau_p")

_D = _ext.DEFAULTS

ArrayLike = Union[float, int, Sequence[float], np.ndarray]
Config = Union[str, "os.PathLike[str]", Dict[str, Any]]


def _real_array(name: str, x: Any) -> np.ndarray:
    """`x` as a float64 array; ValueError naming `name` for anything but real numbers."""
    try:
        a = np.asarray(x)
    except (TypeError, ValueError) as e:
        raise ValueError(f"{name}: not an array of numbers ({e})") from None
    if a.dtype.kind not in "iuf":
        raise ValueError(
            f"{name} {a.dtype}: must be real numbers (float64, float32 or integers)"
        )
    return a.astype(np.float64, copy=False)


def _count(name: str, v: Any) -> int:
    """A whole number >= 0 for a count argument (the library checks its range)."""
    try:
        n = int(v)
    except (TypeError, ValueError, OverflowError):
        raise ValueError(f"{name} {v!r}: must be a whole number") from None
    if n != v or n < 0:
        raise ValueError(f"{name} {v!r}: must be a whole number, not negative")
    if n >= 2**64:
        raise ValueError(f"{name} {v!r}: too large")
    return n


def _axis_text(name: str, v: Any) -> Optional[str]:
    """`LO:HI:N[:log]` text, a single number as text, or None for an array."""
    if isinstance(v, str):
        return v
    if isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool):
        return repr(float(v))
    return None


#: What counts as useful energy (docs/model.md §6): the paper's eta (fragmentation plus
#: radiation) or eta_frag (the interface's loop alone).
OBJECTIVES: Tuple[str, ...] = ("eta", "eta_frag")


def _warn(messages) -> None:
    """Issues the library's warnings (what the command line prints on stderr)."""
    for m in messages:
        _warnings.warn(m, RuntimeWarning, stacklevel=3)


def _objective(v: Optional[str]) -> Optional[str]:
    return None if v is None else str(v)


def _model(pulse, gamma, bit_length, solver, steps, tol, passes, residual_tol):
    """The model keyword arguments in the order and types the extension takes."""
    return (
        str(pulse),
        float(gamma),
        None if bit_length is None else float(bit_length),
        str(solver),
        None if steps is None else min(_count("steps", steps), 2**32 - 1),
        None if tol is None else float(tol),
        None if passes is None else min(_count("passes", passes), 2**32 - 1),
        float(residual_tol),
    )


def evaluate(
    kappa: ArrayLike,
    lam: ArrayLike,
    quantity: str = "eta",
    pulse: str = "exp",
    gamma: float = math.inf,
    bit_length: Optional[float] = None,
    *,
    solver: str = "auto",
    steps: Optional[int] = None,
    tol: Optional[float] = None,
    passes: Optional[int] = None,
    residual_tol: float = 1e-6,
    backend: str = "auto",
) -> np.ndarray:
    """One quantity for arbitrary arrays of cases.

    `kappa` (scaled interface stiffness, > 0) and `lam` (bit/rock impedance ratio, >= 0) are
    scalars or arrays of any shape that broadcast against each other (float64, float32 or
    integers; computed in float64). The result is a float32 array of the broadcast shape.

    `quantity` is one of QUANTITIES. The model options are those of the command line (docs/
    model.md §2, §3, §7, §8): `pulse` ("exp", "rect:D", "texp", "halfsine:D", "stepped:R",
    "csv:FILE"), `gamma` (unloading over loading slope, >= 1 or inf), `bit_length` (the bit's
    round trip tau_b in T*: multiple reflections), `solver` ("auto", "closed", "transient").
    The time-stepped solver chooses its steps per case for eta and ft_max within 1e-6
    (relative, docs/model.md §7) unless `steps` (a fixed count; per round trip with a bit)
    or `tol` (node placement by the incident wave's interpolation defect, in (0, 1e-2]) is
    given, not both. `passes` and `residual_tol` set the multiple-reflection stop rule
    (docs/model.md §8). `backend` is "auto", "cpu" or "gpu", as ``--backend``; on a GPU the
    per-case steps hold eta and ft_max within 1e-5 (f32's limit, docs/model.md §7).
    """
    k = _real_array("kappa", kappa)
    l = _real_array("lam", lam)
    try:
        k, l = np.broadcast_arrays(k, l)
    except ValueError:
        raise ValueError(
            f"kappa shape {k.shape} and lam shape {l.shape}: do not broadcast together"
        ) from None
    shape = k.shape
    flat = _ext.evaluate(
        np.ascontiguousarray(k).reshape(-1),
        np.ascontiguousarray(l).reshape(-1),
        str(quantity),
        *_model(pulse, gamma, bit_length, solver, steps, tol, passes, residual_tol),
        str(backend),
    )
    return flat.reshape(shape)


def axis(spec: str, non_negative: bool = False, name: str = "axis") -> np.ndarray:
    """The points of an axis `LO:HI:N[:log]` (float64), exactly as the engines compute them."""
    return _ext.axis_values(str(spec), name, bool(non_negative))


def grid(
    kappa_axis: Union[str, ArrayLike] = "1e-2:1e2:1024:log",
    lam_axis: Union[str, ArrayLike] = "0:1:512",
    quantity: str = "eta",
    pulse: str = "exp",
    gamma: float = math.inf,
    bit_length: Optional[float] = None,
    *,
    solver: str = "auto",
    steps: Optional[int] = None,
    tol: Optional[float] = None,
    passes: Optional[int] = None,
    residual_tol: float = 1e-6,
    backend: str = "auto",
) -> np.ndarray:
    """One quantity over a (kappa, lambda) grid, shape (n_lambda, n_kappa) like ``map --data``.

    Each axis is the command line's `LO:HI:N[:log]` text (the engine generates the points, as
    ``map`` does) or a 1-D array of values. Row i is lam[i], column j is kappa[j]. With a
    swept pulse (e.g. pulse="rect:0.5:8:64") and one lambda value, the rows are the pulse
    parameter, as in ``map``. The options are those of `evaluate`.
    """
    model = _model(pulse, gamma, bit_length, solver, steps, tol, passes, residual_tol)
    kt, lt = _axis_text("kappa_axis", kappa_axis), _axis_text("lam_axis", lam_axis)
    if kt is not None and lt is not None:
        flat, rows, cols = _ext.grid(kt, lt, str(quantity), *model, str(backend))
        return flat.reshape(rows, cols)
    k = axis(kt, False, "kappa_axis") if kt is not None else _real_array("kappa_axis", kappa_axis)
    l = axis(lt, True, "lam_axis") if lt is not None else _real_array("lam_axis", lam_axis)
    for name, a in (("kappa_axis", k), ("lam_axis", l)):
        if a.ndim != 1:
            raise ValueError(f"{name} shape {a.shape}: must be one-dimensional")
    return evaluate(
        k[None, :],
        l[:, None],
        quantity,
        pulse,
        gamma,
        bit_length,
        solver=solver,
        steps=steps,
        tol=tol,
        passes=passes,
        residual_tol=residual_tol,
        backend=backend,
    )


#: The SI inputs of `point` (the command line's flags, with underscores): SI units throughout.
SI_KEYS: Tuple[str, ...] = (
    "hammer_mass",
    "impact_velocity",
    "bit_modulus",
    "bit_density",
    "bit_area",
    "rock_modulus",
    "rock_density",
    "rock_contact",
    "rock_area",
    "buttons",
    "button_radius",
    "rock_poisson",
    "stiffness",
    "bit_length_m",
)


def point(
    kappa: Optional[float] = None,
    lam: Optional[float] = None,
    pulse: str = "exp",
    gamma: float = math.inf,
    bit_length: Optional[float] = None,
    *,
    si: Optional[Dict[str, Any]] = None,
    solver: str = "auto",
    steps: Optional[int] = None,
    tol: Optional[float] = None,
    passes: Optional[int] = None,
    residual_tol: float = 1e-6,
) -> Dict[str, Any]:
    """Every output for one case: the dict that ``point --json`` prints, plus "waves".

    The options are those of `evaluate`. The time-stepped solver's dict has "tol" (the
    accuracy asked) and "accuracy" (its estimate); with `bit_length`, "passes", "stop" (why
    the reflections stopped) and the energy balance. "waves" holds the one-pass time
    histories at the interface as float64 arrays (units of T* and F*): "t" (the incident
    wave's nodes), "f_i", "f_r" (reflected) and "f_t" (transmitted, f_i + f_r); it is None
    with multiple reflections. What the command line warns about on stderr is issued as a
    RuntimeWarning.

    Instead of `kappa` and `lam`, `si` may give the SI inputs of ``point`` as a dict with the
    keys of SI_KEYS (docs/model.md §9): all nine of hammer_mass, impact_velocity,
    bit_modulus, bit_density, bit_area, rock_modulus, rock_density, stiffness and rock_area,
    or rock_contact="half-space" with buttons, button_radius and rock_poisson in place of
    rock_area (Lysmer's dashpots, §9.2); bit_length_m gives the bit's round trip. The dict
    then has the SI outputs too (time_scale_s, peak_force_n, penetration_m, ...).
    """
    si_values: Dict[str, float] = {}
    contact = None
    for key, v in (si or {}).items():
        if key not in SI_KEYS:
            raise ValueError(f"si key {key!r}: unknown (one of {', '.join(SI_KEYS)})")
        if key == "rock_contact":
            contact = str(v)
        else:
            si_values[key] = float(_real_array(f"si[{key!r}]", v))
    out, warns = _ext.point(
        None if kappa is None else float(kappa),
        None if lam is None else float(lam),
        *_model(pulse, gamma, bit_length, solver, steps, tol, passes, residual_tol),
        si_values,
        contact,
    )
    _warn(warns)
    return out


def ridge(
    lam: Union[str, float] = "0:1:21",
    kappa_min: float = 1e-6,
    kappa_max: float = 1e6,
    objective: str = "eta",
    pulse: str = "exp",
    gamma: float = math.inf,
    bit_length: Optional[float] = None,
    *,
    solver: str = "auto",
    steps: Optional[int] = None,
    tol: Optional[float] = None,
    passes: Optional[int] = None,
    residual_tol: float = 1e-6,
    backend: str = "auto",
) -> Dict[str, Any]:
    """The kappa that maximises the objective for each lambda, and the critical ratio.

    `lam` is `LO:HI:N[:log]` or one number; `objective` is "eta" or "eta_frag" (docs/
    model.md §6). Returns the dict of ``ridge --objective OBJECTIVE --json``: for eta, "rows"
    (lambda, kappa_opt, eta_max, interior), "lambda_critical" (None for the time-stepped
    solver), "kappa_max", "model" and "gamma"; for eta_frag, rows with "eta_frag_max" and
    "critical_ratio" (there is none: the optimum is interior for every lambda).
    """
    lt = _axis_text("lam", lam)
    if lt is None:
        raise ValueError(f"lam {lam!r}: give LO:HI:N[:log] or one number")
    return _ext.ridge(
        lt,
        float(kappa_min),
        float(kappa_max),
        str(objective),
        *_model(pulse, gamma, bit_length, solver, steps, tol, passes, residual_tol),
        str(backend),
    )


def _config(config: Config) -> Tuple[str, str]:
    """(text, kind): a dict as JSON, a path, or TOML text."""
    if isinstance(config, dict):
        try:
            return json.dumps(config, allow_nan=False), "json"
        except (TypeError, ValueError) as e:
            raise ValueError(f"config (dict): {e}") from None
    if isinstance(config, os.PathLike):
        return os.fspath(config), "path"
    if isinstance(config, str):
        if "\n" not in config and os.path.isfile(config):
            return config, "path"
        if "=" in config or "\n" in config:
            return config, "toml"
        return config, "path"
    raise TypeError(f"config: a path, TOML text or a dict, not {type(config).__name__}")


def calibrate(
    config: Config,
    wob_n,
    rop_m_per_h,
    weight=None,
    *,
    fit: Optional[Sequence[str]] = None,
    objective: Optional[str] = None,
) -> Dict[str, Any]:
    """The configuration's free keys fitted to a rig's ROP log (``calibrate --json``).

    `wob_n` (N) and `rop_m_per_h` (m/h) are the logged rows, with an optional relative
    `weight` (1/variance) per row; rows may come in any order and repeated WOBs are averaged,
    as the command line does. `fit` names the free keys by their configuration path (default
    for the power law: interface.stiffness_ref, interface.exponent, rock.specific_energy).
    Returns the dict of ``calibrate --json`` (params, ci, identifiable, residual, sweet_spot,
    ...) with ``fitted_toml``: the configuration's text with the fitted numbers, or None when a
    key is not identifiable (docs/model.md §10.1). Bad rows raise ValueError naming the row.
    """
    w = np.asarray(wob_n, dtype=np.float64).ravel()
    r = np.asarray(rop_m_per_h, dtype=np.float64).ravel()
    if w.shape != r.shape:
        raise ValueError(f"rop_m_per_h: {r.size} rows, wob_n has {w.size}")
    cols = [w, r]
    header = "wob_n,rop_m_per_h"
    if weight is not None:
        g = np.asarray(weight, dtype=np.float64).ravel()
        if g.shape != w.shape:
            raise ValueError(f"weight: {g.size} rows, wob_n has {w.size}")
        cols.append(g)
        header += ",weight"
    lines = [header] + [",".join(repr(float(v)) for v in row) for row in zip(*cols)]
    text, kind = _config(config)
    out, fitted = _ext.calibrate(
        text, kind, "\n".join(lines) + "\n", None if fit is None else list(fit), _objective(objective)
    )
    out["fitted_toml"] = fitted
    return out


def wob(
    config: Config,
    mc: Optional[int] = None,
    seed: int = 1,
    *,
    objective: Optional[str] = None,
) -> Dict[str, Any]:
    """ROP against weight on bit for a drilling configuration, and the sweet spot.

    `config` is a path to a TOML file, TOML text, or a dict with the keys of the TOML files
    (docs/config.md); it needs a [wob] range. With `mc` samples of the uncertain inputs, the
    P10/P50/P90 bands and the sweet-spot distribution are added. `objective` ("eta" or
    "eta_frag", docs/model.md §6; default: the configuration's, else eta) is what ROP and the
    sweet spot come from. Returns the dict of ``wob --json``; the command line's warnings
    (no interior sweet spot, nothing uncertain) are issued as RuntimeWarning.
    """
    text, kind = _config(config)
    out, warns = _ext.wob(
        text,
        kind,
        None if mc is None else _count("mc", mc),
        _count("seed", seed),
        _objective(objective),
    )
    _warn(warns)
    return out


def mc(
    config: Config,
    n: int = 1_000_000,
    seed: int = 1,
    sobol: bool = False,
    *,
    wob: Optional[float] = None,
    bootstrap: int = 200,
    backend: str = "auto",
    objective: Optional[str] = None,
    at: str = "wob",
) -> Dict[str, Any]:
    """Monte Carlo over a configuration's uncertain inputs at one WOB (default: wob_ref).

    With ``at="sweet-spot"`` (``mc --at sweet-spot``) each sample runs at its own sweet spot,
    searched over the configuration's [wob] range (so `wob` must be left out), and the dict
    gains "sweet_spot_wob": the percentiles of those WOBs with the samples censored at either
    end of the range counted apart (their percentiles are bounds); with `sobol` as well, the
    indices are those of the outputs at each sample's sweet spot.

    Returns the dict of ``mc --json`` (mean, std and percentiles of the objective's
    efficiency, kappa, lambda, energy, rop); with `sobol`, that of ``mc --sobol --json``
    (first-order and total indices with `bootstrap` resamples for their 95% intervals, None
    with the reason in "undefined" when the output does not vary). `objective` is "eta" or
    "eta_frag" (docs/model.md §6; default: the configuration's, else eta). Sample i depends
    only on (seed, i).
    """
    text, kind = _config(config)
    return _ext.mc(
        text,
        kind,
        _count("n", n),
        _count("seed", seed),
        bool(sobol),
        None if wob is None else float(wob),
        min(_count("bootstrap", bootstrap), 2**32 - 1),
        str(backend),
        _objective(objective),
        str(at),
    )


def identify(
    t: ArrayLike,
    f_i: ArrayLike,
    f_r: ArrayLike,
    *,
    kappa_axis: str = "1e-2:1e2:1024:log",
    lam_axis: str = "0:1.5:1024",
    gamma: float = math.inf,
    fit_gamma: bool = False,
    align: float = 0.0,
    align_steps: int = _D["align_steps"],
    coarse: int = _D["coarse"],
    trim: float = _D["trim"],
    eq16_threshold: float = _D["eq16_threshold"],
    baseline: Optional[float] = None,
    window: Optional[Tuple[float, float]] = None,
    backend: str = "auto",
    incident: str = "bootstrap",
) -> Dict[str, Any]:
    """Fit kappa and lambda (and gamma, a shift) to measured incident and reflected waves.

    `t`, `f_i`, `f_r` are 1-D arrays in units of T* and F* (the reflected wave already
    shifted to the interface). The options are those of ``identify`` (``incident``:
    "bootstrap" drives the model with the record's incident wave and removes the bias of its
    noise by a parametric bootstrap, whose spread gives the intervals; "measured" takes the
    wave as it is; "joint" estimates it with kappa and lambda; see identify --help). Returns the dict of
    ``identify --json``, where "waves" (the CLI's --waves file) holds the waves of the fit
    as float64 arrays: t, f_i, f_r (measured, at the fitted shift), f_r_model, residual and
    lambda_eq16 (the paper's pointwise estimate, NaN where undefined). Warnings on the
    record ("record_warnings") and a fit on the edge of its box ("at_box_edge") are also
    issued as RuntimeWarning.
    """
    cols = []
    for name, x in (("t", t), ("f_i", f_i), ("f_r", f_r)):
        a = _real_array(name, x)
        if a.ndim != 1:
            raise ValueError(f"{name} shape {a.shape}: must be one-dimensional")
        cols.append(np.ascontiguousarray(a))
    out, warns = _ext.identify(
        *cols,
        str(kappa_axis),
        str(lam_axis),
        float(gamma),
        bool(fit_gamma),
        float(align),
        _count("align_steps", align_steps),
        _count("coarse", coarse),
        float(trim),
        float(eq16_threshold),
        None if baseline is None else float(baseline),
        None if window is None else (float(window[0]), float(window[1])),
        str(backend),
        str(incident),
    )
    _warn(warns)
    return out


def synth(
    kappa: float,
    lam: float,
    gamma: float = math.inf,
    pulse: str = "exp",
    noise: float = 0.0,
    seed: int = 1,
    samples: int = 2000,
    duration: float = 10.0,
    pre: float = 0.5,
) -> Dict[str, Any]:
    """Synthetic measured waves for a known interface, with seeded noise.

    Returns the dict of ``synth --json`` ("output" is None) plus the record "t", "f_i",
    "f_r" as float64 arrays (units of T* and F*), the same numbers ``synth -o`` writes.
    """
    return _ext.synth(
        float(kappa),
        float(lam),
        float(gamma),
        str(pulse),
        float(noise),
        _count("seed", seed),
        _count("samples", samples),
        float(duration),
        float(pre),
    )
