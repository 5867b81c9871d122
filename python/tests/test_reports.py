"""point, ridge, wob, mc, identify, synth: the CLI's --json objects, and derived checks."""

import math
import tomllib

import numpy as np
import pytest

import sweetspot


def without(d, *keys):
    return {k: v for k, v in d.items() if k not in keys}


@pytest.mark.parametrize(
    "args, kwargs",
    [
        (["--kappa", "1", "--lambda", "0"], {"kappa": 1.0, "lam": 0.0}),
        (["--kappa", "0.7", "--lambda", "0.3"], {"kappa": 0.7, "lam": 0.3}),
        (["--kappa", "2", "--lambda", "0.4", "--pulse", "rect:1", "--gamma", "3"],
         {"kappa": 2.0, "lam": 0.4, "pulse": "rect:1", "gamma": 3.0}),
        (["--kappa", "2", "--lambda", "0.4", "--solver", "transient", "--steps", "400"],
         {"kappa": 2.0, "lam": 0.4, "solver": "transient", "steps": 400}),
        (["--kappa", "1.5", "--lambda", "0.2", "--bit-length", "3"],
         {"kappa": 1.5, "lam": 0.2, "bit_length": 3.0}),
    ],
    ids=["closed-1-0", "closed", "rect-gamma", "transient-fixed", "reflections"],
)
def test_point_is_the_cli_json(cli, args, kwargs):
    want = cli("point", *args, "--json")
    got = sweetspot.point(**kwargs)
    assert without(got, "waves") == want


def test_point_closed_form_limit_and_balance():
    p = sweetspot.point(1.0, 0.0)
    assert p["eta"] == pytest.approx(4.0 / math.e**2, rel=1e-14)
    assert p["eta"] + p["eta_refl"] == pytest.approx(1.0, abs=1e-14)
    assert p["eta_frag"] + p["eta_rad"] == pytest.approx(p["eta"], abs=1e-14)
    # The symmetry point kappa = 1 at lambda = 0 has tau_p = 1 (docs/model.md §5).
    assert p["tau_p"] == pytest.approx(1.0, rel=1e-12)


def test_point_waves():
    p = sweetspot.point(2.0, 0.3, pulse="halfsine:2", gamma=2.0)
    w = p["waves"]
    t, fi, fr, ft = (w[k] for k in ("t", "f_i", "f_r", "f_t"))
    assert t.dtype == np.float64 and t.shape == fi.shape == fr.shape == ft.shape
    assert np.all(np.diff(t) >= 0)
    # The interface starts untouched: nothing is transmitted at the first node, so the
    # reflected wave is the incident one reversed there.
    assert ft[0] == 0.0 and fr[0] == -fi[0]
    np.testing.assert_array_equal(ft, fi + fr)
    # The peak transmitted force is reached at a node or between two (max over the nodes
    # is below it by at most the step's curvature).
    assert np.max(np.abs(ft)) <= p["ft_max"] * (1 + 1e-12)
    assert np.max(np.abs(ft)) == pytest.approx(p["ft_max"], rel=1e-3)
    assert sweetspot.point(1.0, 0.2, bit_length=2.0)["waves"] is None


def test_ridge_is_the_cli_json_and_derived(cli):
    want = cli("ridge", "--lambda", "0:0.6:7", "--backend", "cpu", "--json")
    got = sweetspot.ridge("0:0.6:7", backend="cpu")
    assert got == want
    # lambda = 0: eta(kappa, 0) is symmetric in ln(kappa), so the optimum is kappa = 1.
    r0 = got["rows"][0]
    assert r0["lambda"] == 0.0 and r0["interior"]
    assert r0["kappa_opt"] == pytest.approx(1.0, rel=1e-5)
    assert r0["eta_max"] == pytest.approx(4.0 / math.e**2, rel=1e-10)
    # The critical ratio tends to 1/2 as kappa_max grows (docs/model.md §5).
    assert abs(got["lambda_critical"] - 0.5) < 0.01
    assert [r["interior"] for r in got["rows"]] == [r["lambda"] < got["lambda_critical"]
                                                    for r in got["rows"]]


def test_ridge_bad_range():
    with pytest.raises(ValueError, match="--kappa-max 5"):
        sweetspot.ridge(kappa_max=5.0)
    with pytest.raises(ValueError, match="lam -1"):
        sweetspot.ridge("-1:1:3")


def test_wob_is_the_cli_json_for_path_text_and_dict(cli, granite):
    want = cli("wob", "--config", granite, "--json")
    assert sweetspot.wob(granite) == want
    assert sweetspot.wob(str(granite)) == want
    assert sweetspot.wob(granite.read_text()) == want
    with open(granite, "rb") as f:
        assert sweetspot.wob(tomllib.load(f)) == want
    # The sweet spot is the largest ROP of the sweep or between its points.
    rops = [r["rop"] for r in want["rows"]]
    assert want["sweet_spot"]["rop"] >= max(rops) * (1 - 1e-12)


def test_wob_monte_carlo_is_the_cli_json(cli, granite):
    want = cli("wob", "--config", granite, "--mc", "200", "--seed", "7", "--json")
    assert sweetspot.wob(granite, mc=200, seed=7) == want
    for b in want["mc"]["bands"]:
        assert b["p10"] <= b["p50"] <= b["p90"]


def test_mc_is_the_cli_json(cli, granite):
    want = cli("mc", "--config", granite, "-n", "20000", "--seed", "3", "--backend", "cpu",
               "--json")
    got = sweetspot.mc(granite, 20000, seed=3, backend="cpu")
    assert got == want
    e = got["eta"]
    assert 0.0 <= e["p5"] <= e["p50"] <= e["p95"] <= 1.0
    assert got["n"] == 20000 and got["nonfinite"] == 0


def test_mc_sobol_is_the_cli_json(cli, granite):
    want = cli("mc", "--config", granite, "-n", "2000", "--sobol", "--bootstrap", "20",
               "--json")
    got = sweetspot.mc(granite, 2000, sobol=True, bootstrap=20)
    assert got == want
    for i in got["inputs"]:
        # Jansen's estimators: total >= first up to sampling error.
        assert i["total"] >= i["first"] - 0.1


def test_config_errors(granite):
    text = granite.read_text()
    with pytest.raises(ValueError, match="config"):
        sweetspot.wob(text.replace('range = "2e3:40e3:60"', 'range = "40e3:2e3:60"'))
    with pytest.raises(ValueError, match="config"):
        sweetspot.wob("no/such/file.toml")
    with pytest.raises(ValueError):
        sweetspot.wob({"hammer": {"mass": -1.0}})
    with pytest.raises(ValueError, match="n 0"):
        sweetspot.mc(granite, 0)
    with pytest.raises(ValueError, match="n -5"):
        sweetspot.mc(granite, -5)
    with pytest.raises(TypeError):
        sweetspot.wob(42)


def test_synth_is_the_cli_json_and_file(cli, tmp_path):
    out = tmp_path / "w.csv"
    want = cli("synth", "--kappa", "1.3", "--lambda", "0.25", "--gamma", "2", "--noise",
               "0.01", "--seed", "5", "--samples", "600", "-o", out, "--json")
    got = sweetspot.synth(1.3, 0.25, gamma=2.0, noise=0.01, seed=5, samples=600)
    assert without(got, "t", "f_i", "f_r", "output") == without(want, "output")
    assert got["output"] is None
    rec = np.loadtxt(out, delimiter=",", skiprows=1)
    np.testing.assert_allclose(rec[:, 0], got["t"], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(rec[:, 1], got["f_i"], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(rec[:, 2], got["f_r"], rtol=1e-12, atol=1e-15)


def test_identify_recovers_a_synthetic_interface_and_matches_the_cli(cli, tmp_path):
    out = tmp_path / "w.csv"
    cli("synth", "--kappa", "1.3", "--lambda", "0.25", "--samples", "800", "-o", out, "--json")
    want = cli("identify", out, "--kappa", "0.1:10:64:log", "--lambda", "0:1:64",
               "--backend", "cpu", "--json")
    rec = np.loadtxt(out, delimiter=",", skiprows=1)
    got = sweetspot.identify(rec[:, 0], rec[:, 1], rec[:, 2], kappa_axis="0.1:10:64:log",
                             lam_axis="0:1:64", backend="cpu")
    timing = ("seconds",)
    # "waves" names the CLI's --waves file; here it holds the arrays.
    assert without(got, "waves", "input", "brute_force", "refinement") == without(
        want, "waves", "input", "brute_force", "refinement")
    assert without(got["brute_force"], *timing) == without(want["brute_force"], *timing)
    assert without(got["refinement"], *timing) == without(want["refinement"], *timing)
    # Noise-free waves of a known interface: the fit returns it.
    assert got["kappa"] == pytest.approx(1.3, rel=1e-4)
    assert got["lambda"] == pytest.approx(0.25, rel=1e-4)
    w = got["waves"]
    np.testing.assert_allclose(w["residual"], w["f_r_model"] - w["f_r"], atol=0)
    assert np.nanmax(np.abs(w["residual"])) < 1e-4


def test_identify_bad_input():
    with pytest.raises(ValueError, match="t, f_i, f_r"):
        sweetspot.identify([0.0, 1.0], [1.0, 0.0], [0.0, 0.0])
    t = np.linspace(0, 1, 50)
    with pytest.raises(ValueError, match="must be equal"):
        sweetspot.identify(t, np.ones(50), np.ones(49))
    with pytest.raises(ValueError, match="align-steps 1"):
        sweetspot.identify(t, np.ones(50), np.zeros(50), align_steps=1)
    with pytest.raises(ValueError, match="window"):
        sweetspot.identify(t, np.ones(50), np.zeros(50), window=(1.0, 0.5))
    with pytest.raises(ValueError, match="incident"):
        sweetspot.identify(t, np.ones(50), np.zeros(50), incident="denoised")


def test_identify_incident_measured_is_the_cli_json(cli, tmp_path):
    out = tmp_path / "w.csv"
    cli("synth", "--kappa", "2", "--lambda", "0.3", "--samples", "600", "--noise", "0.01",
        "-o", out, "--json")
    want = cli("identify", out, "--kappa", "0.1:10:48:log", "--lambda", "0:1:48",
               "--incident", "measured", "--backend", "cpu", "--json")
    rec = np.loadtxt(out, delimiter=",", skiprows=1)
    got = sweetspot.identify(rec[:, 0], rec[:, 1], rec[:, 2], kappa_axis="0.1:10:48:log",
                             lam_axis="0:1:48", backend="cpu", incident="measured")
    assert got["noise"]["incident_model"] == "measured"
    assert got["kappa"] == want["kappa"] and got["lambda"] == want["lambda"]
    assert got["noise"] == want["noise"]


def test_mc_at_sweet_spot_is_the_cli_json(cli, granite):
    want = cli("mc", "--config", granite, "-n", "500", "--seed", "5", "--at", "sweet-spot",
               "--json")
    got = sweetspot.mc(granite, 500, seed=5, at="sweet-spot")
    assert got == want
    s = got["sweet_spot_wob"]
    lo, hi = 2e3, 40e3
    assert s["n"] == 500 and s["interior"] + s["censored_low"] + s["censored_high"] == 500
    assert lo <= s["p10"] <= s["p50"] <= s["p90"] <= hi
    want = cli("mc", "--config", granite, "-n", "200", "--at", "sweet-spot", "--sobol",
               "--bootstrap", "20", "--json")
    assert sweetspot.mc(granite, 200, sobol=True, bootstrap=20, at="sweet-spot") == want


def test_mc_at_sweet_spot_ignores_what_only_scales_rop(granite):
    # ROP(W) = f E_blow eta(kappa(W), lambda) / (e_s A_hole): the impact velocity and the
    # specific energy scale it by a factor that does not depend on W, so with the rock's
    # constants fixed every sample has the nominal sweet spot, whatever their draws.
    cfg = tomllib.loads(granite.read_text())
    cfg["rock"]["modulus"] = 60e9
    cfg["rock"]["density"] = 2650.0
    nominal = sweetspot.wob(cfg)["sweet_spot"]["wob"]
    # The optimiser places a flat maximum to about sqrt(eps) (docs/model.md §10): 1e-7.
    s = sweetspot.mc(cfg, 300, seed=2, at="sweet-spot")["sweet_spot_wob"]
    assert s["censored_low"] == 0 and s["censored_high"] == 0
    for p in ("p10", "p50", "p90", "interior_mean"):
        assert s[p] == pytest.approx(nominal, rel=1e-7)
    # The rock's modulus moves lambda, and with it the sweet spot: the check can fail.
    cfg["rock"]["modulus"] = {"dist": "normal", "mean": 60e9, "std": 6e9}
    s = sweetspot.mc(cfg, 300, seed=2, at="sweet-spot")["sweet_spot_wob"]
    assert s["p90"] > s["p10"] * (1 + 1e-3)


def test_mc_at_sweet_spot_errors(granite):
    with pytest.raises(ValueError, match="wob 9000"):
        sweetspot.mc(granite, 100, wob=9e3, at="sweet-spot")
    with pytest.raises(ValueError, match="at middle"):
        sweetspot.mc(granite, 100, at="middle")
    cfg = tomllib.loads(granite.read_text())
    del cfg["wob"]
    with pytest.raises(ValueError, match="at sweet-spot.*range"):
        sweetspot.mc(cfg, 100, at="sweet-spot")
