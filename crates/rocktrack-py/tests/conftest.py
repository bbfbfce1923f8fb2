"""Shared fixtures: the `rocktrack` binary (the CLI the results must equal) and a synthetic
LAB sequence written by it."""

import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[3]


def _cli_path():
    env = os.environ.get("ROCKTRACK_BIN")
    if env:
        return Path(env)
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    for profile in ("debug", "release"):
        p = target / profile / "rocktrack"
        if p.exists():
            return p
    return None


@pytest.fixture(scope="session")
def cli():
    """Runs the `rocktrack` binary; returns the completed process (check=True)."""
    path = _cli_path()
    if path is None or not path.exists():
        pytest.fail(
            "the rocktrack binary was not found: set ROCKTRACK_BIN or build it with "
            "`cargo build -p rocktrack-cli` (cargo xtask ci does both)"
        )

    def run(*args, check=True, quiet=True):
        return subprocess.run(
            [str(path), *(["--quiet"] if quiet else []), *map(str, args)],
            check=check,
            capture_output=True,
            text=True,
        )

    return run


@pytest.fixture(scope="session")
def lab_dir(cli, tmp_path_factory):
    """`rocktrack synth --preset lab --frames 6 --seed 3` (a MOTChallenge folder)."""
    out = tmp_path_factory.mktemp("lab") / "lab6"
    cli("synth", "--preset", "lab", "--frames", 6, "--seed", 3, "-o", out)
    return out


@pytest.fixture(scope="session")
def lab_frames(lab_dir):
    import rocktrack

    return [rocktrack.read_image(p) for p in sorted((lab_dir / "img1").glob("*.png"))]


def import_motmetrics():
    """py-motmetrics 1.4.0 (its latest release) with NumPy 2: its IoU matrix still calls
    ``np.asfarray``, which NumPy 2.0 removed; give it the documented replacement."""
    if not hasattr(np, "asfarray"):
        np.asfarray = lambda a, dtype=np.float64: np.asarray(a, dtype=dtype)
    import motmetrics

    return motmetrics


def read_jsonl(path):
    return [json.loads(line) for line in Path(path).read_text().splitlines() if line.strip()]


def mot_rows(path):
    text = Path(path).read_text().strip()
    if not text:
        return np.empty((0, 7))
    return np.array([[float(v) for v in line.split(",")[:7]] for line in text.splitlines()])
