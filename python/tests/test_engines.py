"""evaluate and grid: against derived values, against the CLI's map, and their array rules.

Derived values (docs/model.md §4, §5): at lambda = 0 the closed form reduces to
eta = (4/kappa) exp(-2 tau_p) with tau_p = ln(kappa)/(kappa - 1), that is
eta(kappa, 0) = 4 kappa^(-(kappa + 1)/(kappa - 1)); at kappa = 1 (tau_p -> 1) it is 4/e^2, and
ln(eta/4) = -ln(kappa) (kappa + 1)/(kappa - 1) is unchanged by kappa -> 1/kappa. One pass
either transmits or reflects the blow's energy: eta + eta_refl = 1, eta = eta_frag + eta_rad.
"""

import math
import threading
import time

import numpy as np
import pytest

import sweetspot

# The engines round an f64 result to f32: half an ulp, 2^-24 relative, and a few f64
# roundings before it.
F32 = 2.0**-23


def eta_lambda0(kappa):
    kappa = np.asarray(kappa, dtype=np.float64)
    return 4.0 * kappa ** (-(kappa + 1.0) / (kappa - 1.0))


def test_eta_at_kappa_one_lambda_zero_is_four_over_e_squared():
    v = sweetspot.evaluate(1.0, 0.0)
    assert v.dtype == np.float32 and v.shape == ()
    assert abs(float(v) - 4.0 / math.e**2) <= F32 * 4.0 / math.e**2


def test_lambda_zero_matches_the_reduced_closed_form_and_its_symmetry():
    kappa = np.logspace(-3, 3, 601)
    kappa = kappa[np.abs(kappa - 1.0) > 1e-3]  # the reduced form divides by kappa - 1
    eta = sweetspot.evaluate(kappa, 0.0).astype(np.float64)
    np.testing.assert_allclose(eta, eta_lambda0(kappa), rtol=4 * F32)
    mirrored = sweetspot.evaluate(1.0 / kappa, 0.0).astype(np.float64)
    np.testing.assert_allclose(eta, mirrored, rtol=4 * F32)


@pytest.mark.parametrize(
    "model",
    [
        {},
        {"solver": "transient"},
        {"pulse": "rect:1"},
        {"pulse": "halfsine:2", "gamma": 3.0},
    ],
    ids=["closed", "transient-exp", "rect", "halfsine-gamma3"],
)
def test_one_pass_energy_balance(model):
    kappa = np.logspace(-2, 2, 33)[None, :]
    lam = np.linspace(0.0, 2.0, 9)[:, None]
    q = {name: sweetspot.evaluate(kappa, lam, name, **model).astype(np.float64)
         for name in ("eta", "eta_frag", "eta_rad", "eta_refl")}
    np.testing.assert_allclose(q["eta"] + q["eta_refl"], 1.0, atol=8 * F32)
    np.testing.assert_allclose(q["eta_frag"] + q["eta_rad"], q["eta"], atol=8 * F32)


@pytest.mark.parametrize(
    "model, flags",
    [({}, []), ({"pulse": "rect:1", "gamma": 3.0}, ["--pulse", "rect:1", "--gamma", "3"]),
     ({"bit_length": 2.0, "steps": 200, "passes": 3},
      ["--bit-length", "2", "--steps", "200", "--passes", "3"])],
    ids=["closed", "rect-gamma", "reflections"],
)
def test_evaluate_is_the_cli_point_to_f32_rounding(cli, model, flags):
    # The engines compute in f64 (the closed form in vector lanes, the same formula) and
    # round to f32: within half an f32 ulp of the CLI's f64 value, plus f64 rounding.
    cases = [(0.05, 0.1), (1.0, 0.2), (3.7, 0.45), (40.0, 1.3)]
    k = np.array([c[0] for c in cases])
    lam = np.array([c[1] for c in cases])
    for quantity in ("eta", "eta_frag", "eta_rad", "ft_max", "tau_p"):
        got = sweetspot.evaluate(k, lam, quantity, **model, backend="cpu")
        want = [cli("point", "--kappa", a, "--lambda", b, *flags, "--json")[quantity]
                for a, b in cases]
        np.testing.assert_allclose(got.astype(np.float64), want, rtol=F32, atol=0)


def test_grid_is_the_cli_map_bit_for_bit(cli, tmp_path):
    data = tmp_path / "eta.npy"
    cli("map", "--kappa", "1e-2:1e2:300:log", "--lambda", "0:1.5:120", "--backend", "cpu",
        "--data", data, "--json")
    want = np.load(data)
    got = sweetspot.grid("1e-2:1e2:300:log", "0:1.5:120", backend="cpu")
    assert got.shape == want.shape == (120, 300)
    assert got.dtype == np.float32
    np.testing.assert_array_equal(got, want)


@pytest.mark.parametrize("quantity", sweetspot.QUANTITIES)
def test_grid_every_quantity_matches_map(cli, tmp_path, quantity):
    data = tmp_path / f"{quantity}.npy"
    cli("map", "--kappa", "0.1:10:17:log", "--lambda", "0:1:5", "--quantity", quantity,
        "--backend", "cpu", "--data", data, "--json")
    np.testing.assert_array_equal(
        sweetspot.grid("0.1:10:17:log", "0:1:5", quantity, backend="cpu"), np.load(data))


def test_grid_transient_and_swept_pulse_match_map(cli, tmp_path):
    a = tmp_path / "a.npy"
    cli("map", "--kappa", "0.1:10:9:log", "--lambda", "0:1:4", "--pulse", "rect:1",
        "--gamma", "2", "--backend", "cpu", "--data", a, "--json")
    np.testing.assert_array_equal(
        sweetspot.grid("0.1:10:9:log", "0:1:4", pulse="rect:1", gamma=2.0, backend="cpu"),
        np.load(a))
    b = tmp_path / "b.npy"
    cli("map", "--kappa", "0.1:10:9:log", "--lambda", "0.2", "--pulse", "rect:0.5:4:6",
        "--backend", "cpu", "--data", b, "--json")
    got = sweetspot.grid("0.1:10:9:log", 0.2, pulse="rect:0.5:4:6", backend="cpu")
    assert got.shape == (6, 9)
    np.testing.assert_array_equal(got, np.load(b))


def test_grid_of_arrays_equals_grid_of_axes_and_evaluate():
    k = sweetspot.axis("1e-2:1e2:64:log")
    lam = sweetspot.axis("0:1:16", non_negative=True)
    np.testing.assert_allclose(k[[0, -1]], [1e-2, 1e2], rtol=1e-15)
    a = sweetspot.grid("1e-2:1e2:64:log", "0:1:16")
    b = sweetspot.grid(k, lam)
    c = sweetspot.evaluate(k[None, :], lam[:, None])
    assert a.shape == b.shape == c.shape == (16, 64)
    # The list path takes 1/(1 + lambda) per case, the grid once per row: equal to f32
    # rounding.
    np.testing.assert_allclose(b, a, rtol=2 * F32)
    np.testing.assert_array_equal(b, c)


def test_broadcasting_and_dtypes():
    k = np.array([0.5, 1.0, 2.0])
    lam = np.array([[0.0], [0.3]])
    out = sweetspot.evaluate(k, lam)
    assert out.shape == (2, 3) and out.dtype == np.float32
    for i in range(2):
        for j in range(3):
            assert out[i, j] == sweetspot.evaluate(k[j], lam[i, 0])
    # float32 and integer inputs are accepted and computed in float64.
    np.testing.assert_array_equal(sweetspot.evaluate(k.astype(np.float32), 0.0),
                                  sweetspot.evaluate(k.astype(np.float32).astype(np.float64), 0.0))
    assert sweetspot.evaluate(np.arange(1, 4), 0) .shape == (3,)
    # Lists, a non-contiguous view, an empty array.
    assert sweetspot.evaluate([1.0, 2.0], [0.0, 0.0]).shape == (2,)
    big = np.logspace(-1, 1, 20)
    np.testing.assert_array_equal(sweetspot.evaluate(big[::3], 0.1),
                                  sweetspot.evaluate(big[::3].copy(), 0.1))
    assert sweetspot.evaluate(np.zeros((0, 4)) + 1.0, 0.0).shape == (0, 4)


def test_result_is_the_engine_buffer_not_a_copy():
    flat = sweetspot._sweetspot.evaluate(
        np.array([1.0, 2.0]), np.array([0.0, 0.0]), "eta", "exp", math.inf, None, "auto",
        None, None, None, 1e-6, "cpu")
    # An array NumPy allocated would own its data; this one is a view of the Rust Vec.
    assert not flat.flags.owndata and flat.base is not None
    assert not isinstance(flat.base, np.ndarray)
    g = sweetspot.grid("1:2:4", "0:1:3")
    assert not g.flags.owndata and isinstance(g.base, np.ndarray) and not g.base.flags.owndata


@pytest.mark.parametrize(
    "call, words",
    [
        (lambda: sweetspot.evaluate([1.0, 2.0, 3.0], [0.0, 0.1]), ["kappa", "lam", "(3,)", "(2,)"]),
        (lambda: sweetspot.evaluate(float("nan"), 0.0), ["kappa NaN", "finite"]),
        (lambda: sweetspot.evaluate(-1.0, 0.0), ["kappa -1", "greater than 0"]),
        (lambda: sweetspot.evaluate(0.0, 0.0), ["kappa 0", "greater than 0"]),
        (lambda: sweetspot.evaluate(1.0, -0.5), ["lam -0.5", "negative"]),
        (lambda: sweetspot.evaluate(1.0, float("inf")), ["lam inf", "finite"]),
        (lambda: sweetspot.evaluate(1.0, 0.0, "etaa"), ["quantity etaa", "unknown quantity"]),
        (lambda: sweetspot.evaluate(1.0, 0.0, pulse="sawtooth"), ["pulse sawtooth"]),
        (lambda: sweetspot.evaluate(1.0, 0.0, gamma=0.5), ["gamma 0.5"]),
        (lambda: sweetspot.evaluate(1.0, 0.0, backend="tpu"), ["backend tpu"]),
        (lambda: sweetspot.evaluate(1.0, 0.0, solver="magic"), ["solver magic"]),
        (lambda: sweetspot.evaluate(["a"], 0.0), ["kappa", "real numbers"]),
        (lambda: sweetspot.evaluate(1j, 0.0), ["kappa complex"]),
        (lambda: sweetspot.grid("1:0.1:5", "0:1:3"), ["kappa_axis 1:0.1:5", "reversed"]),
        (lambda: sweetspot.grid("1:2:0", "0:1:3"), ["kappa_axis 1:2:0"]),
        (lambda: sweetspot.grid("1:2:3", "-1:1:3"), ["lam_axis -1:1:3"]),
        (lambda: sweetspot.grid(np.ones((2, 2)), "0:1:3"), ["kappa_axis", "one-dimensional"]),
        (lambda: sweetspot.grid("1:2:3", "0:1:3", pulse="rect:0.5:4:6"), ["--lambda", "one --lambda value"]),
        (lambda: sweetspot.evaluate(1.0, 0.0, steps=-3), ["steps -3"]),
    ],
)
def test_bad_input_raises_value_error_naming_argument_and_value(call, words):
    with pytest.raises(ValueError) as e:
        call()
    text = str(e.value)
    assert "\n" not in text
    for w in words:
        assert w in text, text


def test_error_text_is_the_cli_message(cli):
    p = cli("point", "--kappa", "1", "--lambda", "0", "--pulse", "rect:-1", expect_ok=False)
    assert p.returncode == 2
    with pytest.raises(ValueError) as e:
        sweetspot.point(1.0, 0.0, pulse="rect:-1")
    assert p.stderr.strip() == f"error: {e.value}"


def test_gil_is_released_while_the_engine_runs():
    # About a second of time-stepped cases on the engine's threads: with the GIL held the
    # loop below could not run meanwhile.
    done = threading.Event()
    result = {}

    def work():
        result["v"] = sweetspot.grid("0.1:10:400:log", "0:1:100", pulse="halfsine:3",
                                     gamma=2.0, backend="cpu")
        done.set()

    t = threading.Thread(target=work)
    start = time.perf_counter()
    t.start()
    spins = 0
    while not done.is_set():
        spins += 1
        time.sleep(0.001)
    t.join()
    elapsed = time.perf_counter() - start
    assert result["v"].shape == (100, 400)
    # A 1 ms sleep a loop: at least a fifth of the possible turns were taken.
    assert elapsed > 0.05, "the work was too short to tell"
    assert spins > 0.2 * elapsed / 0.001, (spins, elapsed)
