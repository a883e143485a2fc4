"""Shared fixtures: where the repository's worlds are, and the `dronesim`
command line to compare with (DRONESIM_CLI, else target/release/dronesim)."""

import os
import pathlib
import shutil
import subprocess

import pytest

ROOT = pathlib.Path(os.environ.get("DRONESIM_ROOT", pathlib.Path(__file__).resolve().parents[2]))
WORLDS = ROOT / "worlds"


def world(name: str) -> str:
    return str(WORLDS / name)


@pytest.fixture(scope="session")
def cli():
    """Path of the `dronesim` binary; the tests that compare with it are
    skipped (not passed) only when none is built."""
    path = os.environ.get("DRONESIM_CLI") or str(ROOT / "target" / "release" / "dronesim")
    if not os.path.exists(path):
        found = shutil.which("dronesim")
        if not found:
            pytest.skip("no dronesim CLI built (cargo build --release, or set DRONESIM_CLI)")
        path = found
    return path


def run_cli(cli: str, world_path: str, out: pathlib.Path) -> subprocess.CompletedProcess:
    return subprocess.run([cli, world_path, "--out", str(out), "--quiet"], capture_output=True, text=True)
