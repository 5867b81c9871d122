"""sweetspot.calibrate against the CLI's JSON and against a log made by the model itself."""

import csv
import math

import numpy as np
import pytest

import sweetspot
from conftest import ROOT

CONFIG = ROOT / "examples" / "dth_granite.toml"
LOG = ROOT / "examples" / "rop_log.csv"


def _log():
    with open(LOG) as f:
        rows = [r for r in csv.reader(line for line in f if not line.startswith("#"))]
    assert rows[0] == ["wob_n", "rop_m_per_h"]
    data = np.array(rows[1:], dtype=float)
    return data[:, 0], data[:, 1]


def test_calibrate_is_the_cli_json(cli):
    w, r = _log()
    got = sweetspot.calibrate(str(CONFIG), w, r)
    want = cli("calibrate", "--config", CONFIG, LOG, "--json")
    for key in ["params", "ci", "identifiable"]:
        assert got[key] == want[key], key
    assert got["sweet_spot"]["wob"] == want["sweet_spot"]["wob"]
    # Every key identifiable: the fitted configuration comes back, with the fitted numbers.
    assert got["fitted_toml"] is not None
    assert "stiffness_ref" in got["fitted_toml"]


def test_an_exact_log_gives_back_the_configuration_s_own_keys():
    # The model's own ROP curve at the configuration's values (wob at nominal inputs) is a
    # noiseless log: the fit must return those values.
    text = CONFIG.read_text()
    out = sweetspot.wob(text)
    w = np.array([p["wob"] for p in out["rows"]])
    r = np.array([p["rop"] for p in out["rows"]])
    fit = sweetspot.calibrate(text, w, r, fit=["interface.stiffness_ref", "interface.exponent"])
    assert math.isclose(fit["params"]["interface.stiffness_ref"], 4e9, rel_tol=1e-6)
    assert math.isclose(fit["params"]["interface.exponent"], 0.7, rel_tol=1e-6)


def test_bad_rows_raise_value_error_naming_them():
    w, r = _log()
    r = r.copy()
    r[3] = -1.0
    with pytest.raises(ValueError, match="rop_m_per_h"):
        sweetspot.calibrate(str(CONFIG), w, r)
    with pytest.raises(ValueError, match="rop_m_per_h"):
        sweetspot.calibrate(str(CONFIG), w, r[:-1])
    with pytest.raises(ValueError, match="no.such"):
        sweetspot.calibrate(str(CONFIG), *_log(), fit=["no.such"])
