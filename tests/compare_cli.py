#!/usr/bin/env python3
"""Runs the same commands with two sweetspot binaries and compares what they produce.

    python3 tests/compare_cli.py OLD_BINARY NEW_BINARY

For a refactoring that must not change the command line (the JSON building moved into the
library for the Python package): the README's commands and variants that reach the objective,
the rock contact, the solver's step control and multiple reflections, plus bad input. Each
command runs in a fresh directory of its own; compared are the exit code, stdout, stderr and
every file written (.npy, .csv, .json, .png, .svg: byte for byte). Timings are the only thing
masked: JSON keys named "seconds" and the "N s" / "M samples/s" figures of the progress lines.
Exit status 1 and a diff for each difference.
"""

import difflib
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CONFIG = os.path.join(ROOT, "examples", "dth_granite.toml")

SI = (
    "--hammer-mass 10 --impact-velocity 8 --bit-modulus 210e9 --bit-density 7850 "
    "--bit-area 3e-3 --rock-modulus 60e9 --rock-density 2700 --stiffness 2e9"
)

COMMANDS = [
    # point (README), then the solver's variants
    "point --kappa 1 --lambda 0",
    "point --kappa 2.5 --lambda 0.2 --json",
    f"point {SI} --rock-area 6e-3",
    f"point {SI} --rock-area 6e-3 --json",
    f"point {SI} --rock-contact half-space --buttons 8 --button-radius 6e-3 --rock-poisson 0.25 --json",
    f"point {SI} --rock-contact half-space --buttons 8 --button-radius 6e-3 --rock-poisson 0.25",
    "point --kappa 2 --lambda 0.3 --gamma 3 --json",
    "point --kappa 2 --lambda 0.3 --pulse halfsine:2 --json",
    "point --kappa 2 --lambda 0.3 --pulse rect:2 --tol 1e-4 --json",
    "point --kappa 2 --lambda 0.3 --pulse rect:2 --steps 400 --json",
    "point --kappa 2 --lambda 0.3 --pulse rect:2 --steps 400",
    "point --kappa 1 --lambda 0 --steps 10",
    "point --kappa 1 --lambda 0.2 --bit-length 2 --json",
    "point --kappa 1 --lambda 0.2 --bit-length 2 --passes 3 --json",
    "point --kappa 1 --lambda 0.2 --bit-length 2 --passes 3",
    # map (README, .npy with its JSON sidecar)
    "map --kappa 1e-2:1e2:2048:log --lambda 0:1:2048 --quantity eta --data eta.npy",
    "map --kappa 1e-2:1e2:256:log --lambda 0:1:128 --quantity eta_frag -o eta.png --data m.npy",
    "map --kappa 1e-1:1e1:64:log --lambda 0:1:16 --gamma 3 --data t.npy",
    "map --kappa 1e-1:1e1:48:log --lambda 0:1:8 --pulse rect:2 --tol 1e-4 --data r.csv",
    # ridge (README) and its objective, transient
    "ridge --lambda 0:1:21",
    "ridge --lambda 0:0.5:6 --kappa-max 1e8 --json",
    "ridge --objective eta_frag --lambda 0:2:9",
    "ridge --objective eta_frag --lambda 0:2:9 --json",
    "ridge --lambda 0:1:3 --gamma 3 --json",
    # curve (README)
    "curve --lambda 0,0.1,0.3 -o eta.svg --data eta.csv",
    # wob (README) and its objective
    f"wob --config {CONFIG}",
    f"wob --config {CONFIG} --json",
    f"wob --config {CONFIG} --objective eta_frag",
    f"wob --config {CONFIG} --objective eta_frag --json",
    f"wob --config {CONFIG} --mc 2000 -o rop_bands.png --json",
    f"wob --config {CONFIG} --mc 500",
    # mc (README) and its objective, Sobol
    f"mc --config {CONFIG} -n 1e5 --seed 42 -o hist.png --json --backend cpu",
    f"mc --config {CONFIG} -n 1e5 --seed 42 --backend cpu",
    f"mc --config {CONFIG} -n 1e5 --seed 42 --objective eta_frag --json --backend cpu",
    f"mc --config {CONFIG} -n 1e5 --shard 1/2 -o part.json --json --backend cpu",
    f"mc --config {CONFIG} -n 4000 --sobol -o sobol.png",
    f"mc --config {CONFIG} -n 4000 --sobol --json",
    f"mc --config {CONFIG} -n 4000 --sobol --objective eta_frag --json",
    # synth and identify (README; a smaller brute-force grid)
    "synth --kappa 2 --lambda 0.3 --pulse rect:15 --noise 0.02 --seed 7 -o waves.csv --json",
    "synth --kappa 2 --lambda 0.3 --pulse rect:15 --noise 0.02 --seed 7 -o waves.csv",
    (
        "synth --kappa 2 --lambda 0.3 --pulse rect:15 --noise 0.02 --seed 7 -o waves.csv && "
        "{bin} identify waves.csv --kappa 1e-1:1e1:128:log --lambda 0:1:128 --waves fit.csv "
        "--plot fit.png --json --backend cpu"
    ),
    (
        "synth --kappa 2 --lambda 0.3 --pulse rect:15 --seed 7 -o waves.csv && "
        "{bin} identify waves.csv --kappa 1e-1:1e1:96:log --lambda 0:1:96 --backend cpu"
    ),
    (
        "synth --kappa 20 --lambda 0.3 --pulse rect:15 --seed 7 -o waves.csv && "
        "{bin} identify waves.csv --kappa 1e-1:1e1:64:log --lambda 0:1:64 --json --backend cpu"
    ),
    # bad input: one line, exit 2, nothing written
    "point --kappa -1 --lambda 0",
    "point --kappa 1 --lambda 0 --steps 10 --tol 1e-4 --solver transient",
    "point --kappa 1 --lambda 0 --tol 0.5",
    "point --kappa 1 --lambda 0 --passes 3",
    f"point {SI}",
    f"point {SI} --rock-area 6e-3 --buttons 8",
    "ridge --kappa-max 5",
    "ridge --kappa-min 1e5 --kappa-max 1e6",
    "ridge --pulse rect:0.5:8:4 --lambda 0:1:3",
    f"mc --config {CONFIG} -n 4000 --sobol --wob -5",
    "identify missing.csv",
    "synth --kappa 2 --lambda 0.3 --samples 3 -o waves.csv",
]

TIMING = [
    (re.compile(r"\b\d+(\.\d+)?(e-?\d+)? s\b"), "<T> s"),
    (re.compile(r"\b\d+(\.\d+)? M samples/s"), "<R> M samples/s"),
    (re.compile(r"\b\d+(\.\d+)? ms\b"), "<T> ms"),
]


def mask_json(v):
    if isinstance(v, dict):
        return {k: ("<T>" if k == "seconds" else mask_json(x)) for k, x in v.items()}
    if isinstance(v, list):
        return [mask_json(x) for x in v]
    return v


def mask_text(text):
    out = []
    for line in text.splitlines():
        s = line.strip()
        if s.startswith("{"):
            try:
                out.append(json.dumps(mask_json(json.loads(s)), sort_keys=True))
                continue
            except ValueError:
                pass
        for pat, rep in TIMING:
            line = pat.sub(rep, line)
        out.append(line)
    return out


def run(binary, command):
    d = tempfile.mkdtemp(prefix="compare-cli-")
    cmd = f"{binary} " + command.replace("{bin}", binary)
    p = subprocess.run(cmd, shell=True, cwd=d, capture_output=True, text=True)
    files = {}
    for base, _, names in os.walk(d):
        for n in names:
            path = os.path.join(base, n)
            rel = os.path.relpath(path, d)
            with open(path, "rb") as f:
                data = f.read()
            if rel.endswith(".json"):
                try:
                    data = json.dumps(mask_json(json.loads(data)), sort_keys=True).encode()
                except ValueError:
                    pass
            files[rel] = data
    shutil.rmtree(d)
    return p.returncode, mask_text(p.stdout), mask_text(p.stderr), files


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    old, new = (os.path.abspath(b) for b in sys.argv[1:])
    env_gpu = os.environ.get("SWEETSPOT_REQUIRE_GPU")
    if env_gpu:
        del os.environ["SWEETSPOT_REQUIRE_GPU"]
    bad = 0
    for c in COMMANDS:
        a, b = run(old, c), run(new, c)
        diffs = []
        if a[0] != b[0]:
            diffs.append(f"exit code {a[0]} -> {b[0]}")
        for name, x, y in (("stdout", a[1], b[1]), ("stderr", a[2], b[2])):
            if x != y:
                diffs.append(
                    "\n".join(difflib.unified_diff(x, y, f"old {name}", f"new {name}", lineterm=""))
                )
        for f in sorted(set(a[3]) | set(b[3])):
            if a[3].get(f) != b[3].get(f):
                what = "missing in new" if f not in b[3] else "missing in old" if f not in a[3] else "differs"
                diffs.append(f"file {f}: {what}")
        status = "same" if not diffs else "DIFFERENT"
        print(f"{status:9} (exit {b[0]}, {len(b[3])} files) {c}")
        for d in diffs:
            print("    " + d.replace("\n", "\n    "))
        bad += bool(diffs)
    print(f"{len(COMMANDS) - bad} of {len(COMMANDS)} commands give the same output")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
