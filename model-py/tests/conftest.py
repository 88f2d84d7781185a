"""Shared fixtures: the repository's paths, the CLI binary the parity tests compare
with, and the models every test file uses."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path
from typing import Any, List

import pytest

import limb

ROOT = Path(__file__).resolve().parents[2]
FIXTURES = ROOT / "fixtures"


def limb_bin() -> str:
    """The `limb` binary: $LIMB_BIN, else target/debug/limb, else target/release/limb."""
    given = os.environ.get("LIMB_BIN")
    if given:
        return given
    for profile in ("debug", "release"):
        p = ROOT / "target" / profile / "limb"
        if p.exists():
            return str(p)
    found = shutil.which("limb")
    if found is None:
        pytest.fail("no limb binary: build it with `cargo build -p model-cli` or set LIMB_BIN")
    return found


def cli(*args: str, ok: tuple = (0,)) -> Any:
    """Runs `limb ARGS --json` and returns the parsed JSON."""
    r = subprocess.run([limb_bin(), *args], capture_output=True, text=True)
    assert r.returncode in ok, f"limb {' '.join(args)} exited {r.returncode}: {r.stderr}"
    return json.loads(r.stdout)


def cli_text(*args: str) -> "subprocess.CompletedProcess[str]":
    return subprocess.run([limb_bin(), *args], capture_output=True, text=True)


@pytest.fixture(scope="session")
def paper_leg() -> limb.Model:
    return limb.Model("paper-leg")


@pytest.fixture(scope="session")
def leg_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A model file outside the shipped ones: the paper leg's file, copied."""
    p = tmp_path_factory.mktemp("models") / "my-leg.toml"
    p.write_text((FIXTURES / "models" / "paper-leg.toml").read_text())
    return p


def same_bits(a: Any, b: Any, where: str = "") -> None:
    """a == b exactly: floats bit for bit (NaN only as None, as JSON has it), lists
    item by item, dicts on a's keys."""
    if isinstance(a, dict):
        for k in a:
            assert k in b, f"{where}.{k} missing"
            same_bits(a[k], b[k], f"{where}.{k}")
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b), f"{where}: {len(a)} items against {len(b)}"
        for i, (x, y) in enumerate(zip(a, b)):
            same_bits(x, y, f"{where}[{i}]")
    elif isinstance(a, float) or isinstance(b, float):
        assert float(a).hex() == float(b).hex(), f"{where}: {a!r} != {b!r}"
    else:
        assert a == b, f"{where}: {a!r} != {b!r}"


def column(values: Any) -> List[float]:
    return [float(v) for v in values]
