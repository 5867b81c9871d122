"""The options main added after the package: objective, rock contact, step control, the stop
rule. Each against the CLI's JSON for the same inputs and against values derived by hand.

eta_frag (docs/model.md §6): in the closed form, eta_frag depends on kappa and lambda through
a = kappa (1 + lambda) alone, scaled by 1/(1 + lambda), and is largest at a* = 1: the optimum
is kappa* = 1/(1 + lambda) with eta_frag* = 4/(e^2 (1 + lambda)) for every lambda (no critical
ratio).

SI inputs (docs/model.md §1, §9): kappa = K m_h c^2/(E A)^2 with c = sqrt(E/rho), lambda =
Z/Z_r with Z = E A/c and Z_r = A_eff sqrt(E_r rho_r); A_eff = A_r for the column and
3.4 N a^2/((1 - nu) sqrt(2 (1 + nu))) for N buttons of radius a on a half-space.
"""

import math
import tomllib
import warnings

import numpy as np
import pytest

import sweetspot

E2 = math.e**2

SI = {
    "hammer_mass": 10.0,
    "impact_velocity": 8.0,
    "bit_modulus": 210e9,
    "bit_density": 7850.0,
    "bit_area": 3e-3,
    "rock_modulus": 60e9,
    "rock_density": 2700.0,
    "stiffness": 2e9,
}
SI_FLAGS = [
    "--hammer-mass", "10", "--impact-velocity", "8", "--bit-modulus", "210e9",
    "--bit-density", "7850", "--bit-area", "3e-3", "--rock-modulus", "60e9",
    "--rock-density", "2700", "--stiffness", "2e9",
]


def scaled(si, a_eff):
    c = math.sqrt(si["bit_modulus"] / si["bit_density"])
    ea = si["bit_modulus"] * si["bit_area"]
    kappa = si["stiffness"] * si["hammer_mass"] * c**2 / ea**2
    lam = (ea / c) / (a_eff * math.sqrt(si["rock_modulus"] * si["rock_density"]))
    return kappa, lam


# ------------------------------------------------------------------------------ objective


def test_ridge_eta_frag_is_the_cli_json_and_the_derived_optimum(cli):
    want = cli("ridge", "--objective", "eta_frag", "--lambda", "0:2:9", "--backend", "cpu",
               "--json")
    got = sweetspot.ridge("0:2:9", objective="eta_frag", backend="cpu")
    assert got == want
    assert got["objective"] == "eta_frag" and "lambda_critical" not in got
    assert got["critical_ratio"].startswith("none")
    for r in got["rows"]:
        lam = r["lambda"]
        assert r["interior"]
        assert r["kappa_opt"] == pytest.approx(1.0 / (1.0 + lam), rel=1e-5)
        assert r["eta_frag_max"] == pytest.approx(4.0 / (E2 * (1.0 + lam)), rel=1e-10)


def test_eta_frag_at_the_optimum_from_evaluate_and_point():
    lam = np.linspace(0.0, 3.0, 13)
    kstar = 1.0 / (1.0 + lam)
    v = sweetspot.evaluate(kstar, lam, "eta_frag").astype(np.float64)
    np.testing.assert_allclose(v, 4.0 / (E2 * (1.0 + lam)), rtol=2.0**-22)
    # Either side of a* = 1 it is lower.
    for f in (0.9, 1.1):
        assert np.all(sweetspot.evaluate(f * kstar, lam, "eta_frag") < v)
    p = sweetspot.point(1.0 / 1.5, 0.5)
    assert p["eta_frag"] == pytest.approx(4.0 / (E2 * 1.5), rel=1e-14)


def test_ridge_eta_keeps_its_critical_ratio_and_gamma(cli):
    want = cli("ridge", "--lambda", "0:0.6:4", "--backend", "cpu", "--json")
    got = sweetspot.ridge("0:0.6:4", objective="eta", backend="cpu")
    assert got == want and got["gamma"] == "inf"
    assert abs(got["lambda_critical"] - 0.5) < 0.01


def test_wob_and_mc_with_eta_frag_are_the_cli_json(cli, granite):
    want = cli("wob", "--config", granite, "--objective", "eta_frag", "--json")
    got = sweetspot.wob(granite, objective="eta_frag")
    assert got == want and got["objective"] == "eta_frag"
    # ROP comes from eta_frag: every row has it, and it is at most eta.
    for r in got["rows"]:
        assert 0.0 < r["eta_frag"] <= r["eta"]
    want = cli("mc", "--config", granite, "-n", "20000", "--seed", "5", "--objective",
               "eta_frag", "--backend", "cpu", "--json")
    got = sweetspot.mc(granite, 20000, seed=5, objective="eta_frag", backend="cpu")
    assert got == want and got["objective"] == "eta_frag"
    want = cli("mc", "--config", granite, "-n", "1000", "--sobol", "--bootstrap", "20",
               "--objective", "eta_frag", "--json")
    got = sweetspot.mc(granite, 1000, sobol=True, bootstrap=20, objective="eta_frag")
    assert got == want and got["quantity"] == "eta_frag"


def test_objective_from_the_configuration_and_overridden(granite):
    with open(granite, "rb") as f:
        cfg = tomllib.load(f)
    frag = dict(cfg, objective="eta_frag")
    assert sweetspot.wob(frag) == sweetspot.wob(cfg, objective="eta_frag")
    assert sweetspot.wob(frag, objective="eta") == sweetspot.wob(cfg)


def test_unknown_objective_is_a_value_error_naming_it(granite):
    with pytest.raises(ValueError, match="objective eta_rad"):
        sweetspot.ridge(objective="eta_rad")
    with pytest.raises(ValueError, match="objective frag"):
        sweetspot.wob(granite, objective="frag")
    with pytest.raises(ValueError, match="objective x"):
        sweetspot.mc(granite, 100, objective="x")


# ------------------------------------------------------------------------------ rock contact


def test_point_from_si_column_is_the_cli_json_and_the_derived_groups(cli):
    want = cli("point", *SI_FLAGS, "--rock-area", "6e-3", "--json")
    got = sweetspot.point(si=dict(SI, rock_area=6e-3))
    assert {k: v for k, v in got.items() if k != "waves"} == want
    kappa, lam = scaled(SI, 6e-3)
    assert got["kappa"] == pytest.approx(kappa, rel=1e-13)
    assert got["lambda"] == pytest.approx(lam, rel=1e-13)
    # The SI outputs: transmitted energy = eta x (m_h V0^2/2).
    assert got["impact_energy_j"] == pytest.approx(0.5 * 10.0 * 8.0**2, rel=1e-13)
    assert got["transmitted_energy_j"] == pytest.approx(got["eta"] * got["impact_energy_j"],
                                                        rel=1e-13)


def test_point_from_si_half_space_is_the_cli_json_and_lysmers_area(cli):
    hs = {"rock_contact": "half-space", "buttons": 8, "button_radius": 6e-3,
          "rock_poisson": 0.25}
    want = cli("point", *SI_FLAGS, "--rock-contact", "half-space", "--buttons", "8",
               "--button-radius", "6e-3", "--rock-poisson", "0.25", "--json")
    got = sweetspot.point(si=dict(SI, **hs))
    assert {k: v for k, v in got.items() if k != "waves"} == want
    nu = 0.25
    a_eff = 3.4 * 8 * 6e-3**2 / ((1 - nu) * math.sqrt(2 * (1 + nu)))
    assert got["rock_effective_area_m2"] == pytest.approx(a_eff, rel=1e-13)
    assert got["lambda"] == pytest.approx(scaled(SI, a_eff)[1], rel=1e-13)


def test_si_bit_length_gives_the_round_trip(cli):
    want = cli("point", *SI_FLAGS, "--rock-area", "6e-3", "--bit-length-m", "1.2",
               "--passes", "4", "--json")
    got = sweetspot.point(si=dict(SI, rock_area=6e-3, bit_length_m=1.2), passes=4)
    assert {k: v for k, v in got.items() if k != "waves"} == want
    # tau_b = 2 L_b/(c T*), T* = m_h c/(E A) (docs/model.md §8, §9.1).
    c = math.sqrt(210e9 / 7850)
    t_star = 10.0 * c / (210e9 * 3e-3)
    assert got["bit_round_trip"] == pytest.approx(2 * 1.2 / (c * t_star), rel=1e-13)
    assert len(got["passes"]) == 4


@pytest.mark.parametrize(
    "kwargs, words",
    [
        ({"si": dict(SI)}, ["--rock-area (missing)"]),
        ({"si": dict(SI, rock_area=6e-3, buttons=8)}, ["--buttons 8", "half-space"]),
        ({"si": dict(SI, rock_contact="half-space", buttons=8)}, ["--button-radius (missing)"]),
        ({"si": dict(SI, rock_contact="cone", rock_area=1.0)}, ["rock_contact cone"]),
        ({"si": dict(SI, rock_area=6e-3, rock_poisson=0.7, rock_contact="half-space",
                     buttons=8, button_radius=1e-3)}, ["--rock-poisson 0.7"]),
        ({"si": dict(SI, rock_area=-1.0)}, ["--rock-area -1", "greater than 0"]),
        ({"si": dict(SI, rock_area=6e-3), "kappa": 1.0}, ["--kappa", "not both"]),
        ({"si": {"hammer_mas": 1.0}}, ["si key 'hammer_mas'"]),
        ({"kappa": 1.0}, ["--lambda (missing)"]),
        ({"kappa": 1.0, "lam": 0.0, "si": {"bit_length_m": 1.0}}, ["--bit-length-m 1"]),
    ],
)
def test_si_bad_input_names_the_input(cli, kwargs, words):
    with pytest.raises(ValueError) as e:
        sweetspot.point(**kwargs)
    for w in words:
        assert w in str(e.value), str(e.value)


# ------------------------------------------------------------------------------ step control


def test_default_accuracy_tol_and_steps_are_the_cli_json(cli):
    base = ["--kappa", "2", "--lambda", "0.3", "--pulse", "halfsine:2", "--gamma", "3"]
    kw = {"kappa": 2.0, "lam": 0.3, "pulse": "halfsine:2", "gamma": 3.0}
    strip = lambda d: {k: v for k, v in d.items() if k != "waves"}  # noqa: E731
    default = sweetspot.point(**kw)
    assert strip(default) == cli("point", *base, "--json")
    assert strip(sweetspot.point(**kw, tol=1e-5)) == cli("point", *base, "--tol", "1e-5",
                                                         "--json")
    with warnings.catch_warnings():
        # The CLI warns that tol and accuracy are null with fixed steps.
        warnings.simplefilter("ignore", RuntimeWarning)
        fixed = sweetspot.point(**kw, steps=3000)
    assert strip(fixed) == cli("point", *base, "--steps", "3000", "--json")
    # The default asks 1e-6 of eta and says what it reached; a run on 3000 fixed steps (error
    # O(h^2), h = 1/1500 of the pulse) lands within that of it.
    assert default["tol"] == 1e-6 and default["accuracy"] <= 1e-6
    assert fixed["eta"] == pytest.approx(default["eta"], rel=3e-6)
    # evaluate uses the same step control per case.
    v = sweetspot.evaluate(2.0, 0.3, pulse="halfsine:2", gamma=3.0, backend="cpu")
    assert float(v) == pytest.approx(default["eta"], rel=2.0**-23)


@pytest.mark.parametrize(
    "kwargs, words",
    [
        ({"steps": 100, "tol": 1e-4, "solver": "transient"}, ["--steps 100", "--tol"]),
        ({"tol": 0.5, "solver": "transient"}, ["--tol 0.5"]),
        ({"tol": -1.0}, ["--tol -1"]),
        ({"passes": 3}, ["--passes 3", "--bit-length"]),
        ({"bit_length": 2.0, "residual_tol": 0.5}, ["--residual-tol 0.5"]),
    ],
)
def test_step_and_stop_options_are_checked(kwargs, words):
    with pytest.raises(ValueError) as e:
        sweetspot.point(1.0, 0.2, **kwargs)
    for w in words:
        assert w in str(e.value), str(e.value)


def test_steps_on_the_closed_form_warn():
    with pytest.warns(RuntimeWarning, match="steps has no effect"):
        sweetspot.point(1.0, 0.0, steps=10)


# ------------------------------------------------------------------------------ stop rule


def test_multiple_reflections_report_the_stop_and_balance(cli):
    want = cli("point", "--kappa", "1", "--lambda", "0.2", "--bit-length", "2", "--json")
    got = sweetspot.point(1.0, 0.2, bit_length=2.0)
    assert {k: v for k, v in got.items() if k != "waves"} == want
    assert got["stop"] == "settled"
    # Energy balance of the blow (docs/model.md §8), each term computed on its own: what
    # reached the rock, what went back into the hammer, what is still in the bit and the
    # sampling defect add up to the impact energy; the defect is O(h^2), small.
    assert abs(got["sampling_defect"]) < 1e-4
    total = got["eta_total"] + got["rebound"] + got["residual"] + got["sampling_defect"]
    assert total == pytest.approx(1.0, abs=1e-8)
    assert got["eta_total"] == pytest.approx(sum(got["passes"]), rel=1e-12)
    three = sweetspot.point(1.0, 0.2, bit_length=2.0, passes=3)
    assert three["stop"] == "passes" and len(three["passes"]) == 3
