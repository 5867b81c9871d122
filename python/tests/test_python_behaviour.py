"""Ctrl-C, the example script, stubs and docstrings."""

import inspect
import os
import pathlib
import signal
import subprocess
import sys
import textwrap

import pytest

import sweetspot

from conftest import ROOT


def test_ctrl_c_interrupts_a_long_evaluation():
    # About a minute of time-stepped cases; SIGINT after half a second must end it quickly.
    script = textwrap.dedent(
        """
        import time, sys, sweetspot
        print("ready", flush=True)
        t0 = time.perf_counter()
        try:
            sweetspot.grid("0.1:10:4000:log", "0:1:1000", pulse="halfsine:3", gamma=2.0,
                           backend="cpu")
            print("finished", time.perf_counter() - t0, flush=True)
        except KeyboardInterrupt:
            print("interrupted", time.perf_counter() - t0, flush=True)
        """
    )
    p = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "ready"
    import time

    time.sleep(1.0)
    sent = time.perf_counter()
    p.send_signal(signal.SIGINT)
    out, _ = p.communicate(timeout=60)
    waited = time.perf_counter() - sent
    assert out.split()[0] == "interrupted", out
    assert waited < 5.0, waited


def test_example_notebook_runs(tmp_path):
    p = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "notebook.py"), str(tmp_path)],
        capture_output=True, text=True, timeout=600,
    )
    assert p.returncode == 0, p.stderr
    assert "critical impedance ratio" in p.stdout
    assert "identify: kappa" in p.stdout


def test_every_function_has_a_docstring_and_the_package_is_typed():
    for name in sweetspot.__all__:
        obj = getattr(sweetspot, name)
        if callable(obj):
            assert inspect.getdoc(obj), name
    pkg = pathlib.Path(sweetspot.__file__).parent
    assert (pkg / "py.typed").exists()
    assert (pkg / "_sweetspot.pyi").exists()
