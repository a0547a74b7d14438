"""Shared fixtures of the adl package's tests: the workspace root, the `adl` binary that
`cargo xtask test-python` built (ADL_BIN), and a model trained once on the example own data."""

import json
import os
import subprocess
from pathlib import Path

import pytest

import adl

ROOT = Path(os.environ.get("ADL_ROOT", Path(__file__).resolve().parents[3]))
OWN = ROOT / "scenes" / "own-data"


def adl_cli(*args: str, check: bool = True) -> subprocess.CompletedProcess[str]:
    """Run the `adl` binary (ADL_BIN) in the workspace root."""
    binary = os.environ.get("ADL_BIN", str(ROOT / "target" / "debug" / "adl"))
    r = subprocess.run([binary, *args], cwd=ROOT, capture_output=True, text=True)
    if check and r.returncode != 0:
        raise AssertionError(f"adl {' '.join(args)} failed: {r.stderr}")
    return r


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


@pytest.fixture(scope="session")
def own_model(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The README's model: `adl.train` on scenes/own-data/pairs.csv with its schema."""
    out = tmp_path_factory.mktemp("own") / "model"
    adl.train(OWN / "pairs.csv", out)
    return out


def load_json(path: Path) -> dict:
    return json.loads(path.read_text())
