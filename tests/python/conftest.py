"""Fixtures shared by the cross-checks."""

import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def built(env: str, package: str, artifact: str, example: bool = False) -> str:
    """A binary of the workspace: $`env` if set, else built here (debug)."""
    exe = os.environ.get(env)
    if exe:
        return exe
    args = ["cargo", "build", "-q", "-p", package] + (["--example", artifact] if example else [])
    subprocess.run(args, cwd=ROOT, check=True)
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    return str(target / "debug" / ("examples" if example else "") / artifact)


@pytest.fixture(scope="session")
def harness_exe():
    """The `harness` binary: $HARNESS_BIN, else built here (debug)."""
    return built("HARNESS_BIN", "harness", "harness")
