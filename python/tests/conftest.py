"""Shared fixtures: every test runs from the repository root (scenario paths as on the command
line), and the CLI binaries the tests compare against come from the same checkout's cargo
build (`cargo test --release` builds them before scripts/test-python.sh runs; built here when
missing)."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "examples" / "python"))


@pytest.fixture(autouse=True)
def at_root(monkeypatch):
    monkeypatch.chdir(ROOT)


def _binary(relative, *build):
    path = ROOT / "target" / "release" / relative
    if not path.exists():
        subprocess.run(["cargo", "build", "--release", *build], cwd=ROOT, check=True)
    return str(path)


@pytest.fixture(scope="session")
def cli():
    """target/release/cosim."""
    return _binary("cosim", "--bin", "cosim")


@pytest.fixture(scope="session")
def ct_cli():
    """The Rust computed-torque example's binary (the CLI with `computed-torque` registered)."""
    return _binary(os.path.join("examples", "computed_torque"), "--example", "computed_torque")
