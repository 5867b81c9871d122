"""Shared helpers: the repository root, the CLI binary and running it with --json."""

import json
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def cli_path() -> pathlib.Path:
    """The release binary the Rust build made (SWEETSPOT_BIN overrides)."""
    env = os.environ.get("SWEETSPOT_BIN")
    if env:
        return pathlib.Path(env)
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    return target / "release" / "sweetspot"


@pytest.fixture(scope="module")
def cli():
    """Runs `sweetspot ARGS --json` and returns the parsed object (stdout must be one line)."""
    exe = cli_path()
    if not exe.exists():
        pytest.fail(f"{exe} is missing: build it first (cargo build --release)")

    def run(*args, expect_ok=True):
        p = subprocess.run(
            [str(exe), *map(str, args)], capture_output=True, text=True, timeout=600
        )
        if expect_ok:
            assert p.returncode == 0, p.stderr
            return json.loads(p.stdout)
        return p

    return run


@pytest.fixture(scope="module")
def granite():
    return ROOT / "examples" / "dth_granite.toml"
