"""Type stubs of the compiled extension (python/rust/lib.rs). Use the package's functions
(sweetspot.evaluate, ...): they broadcast, reshape and fill in the defaults."""

from typing import Any, Dict, List, Optional, Tuple

import numpy as np
import numpy.typing as npt

DEFAULTS: Dict[str, Any]

def version() -> str: ...
def evaluate(
    kappa: npt.NDArray[np.float64],
    lam: npt.NDArray[np.float64],
    quantity: str,
    pulse: str,
    gamma: float,
    bit_length: Optional[float],
    solver: str,
    steps: Optional[int],
    tol: Optional[float],
    passes: Optional[int],
    residual_tol: float,
    backend: str,
) -> npt.NDArray[np.float32]: ...
def grid(
    kappa_axis: str,
    lam_axis: str,
    quantity: str,
    pulse: str,
    gamma: float,
    bit_length: Optional[float],
    solver: str,
    steps: Optional[int],
    tol: Optional[float],
    passes: Optional[int],
    residual_tol: float,
    backend: str,
) -> Tuple[npt.NDArray[np.float32], int, int]: ...
def axis_values(text: str, name: str, non_negative: bool) -> npt.NDArray[np.float64]: ...
def point(
    kappa: Optional[float],
    lam: Optional[float],
    pulse: str,
    gamma: float,
    bit_length: Optional[float],
    solver: str,
    steps: Optional[int],
    tol: Optional[float],
    passes: Optional[int],
    residual_tol: float,
    si: Dict[str, float],
    rock_contact: Optional[str],
) -> Tuple[Dict[str, Any], List[str]]: ...
def ridge(
    lam_axis: str,
    kappa_min: float,
    kappa_max: float,
    objective: str,
    pulse: str,
    gamma: float,
    bit_length: Optional[float],
    solver: str,
    steps: Optional[int],
    tol: Optional[float],
    passes: Optional[int],
    residual_tol: float,
    backend: str,
) -> Dict[str, Any]: ...
def calibrate(
    config: str, kind: str, log: str, fit: Optional[List[str]], objective: Optional[str]
) -> Tuple[Dict[str, Any], Optional[str]]: ...
def wob(
    config: str, kind: str, mc: Optional[int], seed: int, objective: Optional[str]
) -> Tuple[Dict[str, Any], List[str]]: ...
def mc(
    config: str,
    kind: str,
    n: int,
    seed: int,
    sobol: bool,
    wob: Optional[float],
    bootstrap: int,
    backend: str,
    objective: Optional[str],
    at: str,
) -> Dict[str, Any]: ...
def identify(
    t: npt.NDArray[np.float64],
    f_i: npt.NDArray[np.float64],
    f_r: npt.NDArray[np.float64],
    kappa_axis: str,
    lam_axis: str,
    gamma: float,
    fit_gamma: bool,
    align: float,
    align_steps: int,
    coarse: int,
    trim: float,
    eq16_threshold: float,
    baseline: Optional[float],
    window: Optional[Tuple[float, float]],
    backend: str,
    incident: str,
) -> Tuple[Dict[str, Any], List[str]]: ...
def synth(
    kappa: float,
    lam: float,
    gamma: float,
    pulse: str,
    noise: float,
    seed: int,
    samples: int,
    duration: float,
    pre: float,
) -> Dict[str, Any]: ...
