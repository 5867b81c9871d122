"""Runs the Rust `transient` bench row and its Numba and NumPy twins on the same cases and
steps in one go, and prints the rates and the ratios.

Usage: python3 benches/python/compare_transient.py [--binary target/release/sweetspot]
       [--side M] [--steps N]
"""
import argparse
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))


def run(cmd):
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--binary", default="target/release/sweetspot")
    ap.add_argument("--side", type=int, default=256)
    ap.add_argument("--steps", type=int, default=2000)
    a = ap.parse_args()
    rust = run([a.binary, "bench", "--json", "--side", "16", "--repeat", "3",
                "--transient-side", str(a.side), "--transient-steps", str(a.steps)])
    rows = {r["kernel"]: r for r in rust["results"]}
    py = [sys.executable]
    numba = run(py + [os.path.join(HERE, "transient_numba.py"), "--side", str(a.side),
                      "--steps", str(a.steps), "--repeat", "3"])
    numpy_side = max(16, a.side // 2)
    numpy = run(py + [os.path.join(HERE, "transient_numpy.py"), "--side", str(numpy_side),
                      "--steps", str(a.steps)])
    r = rows["transient"]["case_steps_per_s"]
    print(f"rust  transient (exp, gamma = inf) {r:.3e} case-steps/s")
    for k in ("transient_gamma3", "transient_halfsine"):
        print(f"rust  {k:<28} {rows[k]['case_steps_per_s']:.3e} case-steps/s")
    print(f"numba transient ({numba['threads']} threads)       {numba['case_steps_per_s']:.3e}"
          f" case-steps/s  (error vs closed form {numba['max_abs_error_vs_closed_form']:.1e})")
    print(f"numpy transient                    {numpy['case_steps_per_s']:.3e} case-steps/s"
          f"  (error vs closed form {numpy['max_abs_error_vs_closed_form']:.1e})")
    print(f"rust / numba = {r / numba['case_steps_per_s']:.2f}   "
          f"rust / numpy = {r / numpy['case_steps_per_s']:.1f}")


if __name__ == "__main__":
    main()
