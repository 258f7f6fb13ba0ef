"""Shared fixtures: the CLI (`SWC_BIN`, else the repository's target/debug/swc), the
repository's specs, and the CLI's artifacts for them, made once per session in a temp dir."""

import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]


def swc_bin() -> str:
    b = os.environ.get("SWC_BIN") or str(REPO / "target" / "debug" / "swc")
    if not Path(b).exists():
        pytest.exit(f"the swc CLI is needed to compare with: {b} does not exist (set SWC_BIN)", 2)
    return b


def cli(*args, check=True):
    """Runs the CLI; returns the CompletedProcess (text)."""
    r = subprocess.run([swc_bin(), *map(str, args)], capture_output=True, text=True)
    if check and r.returncode != 0:
        raise AssertionError(f"swc {' '.join(map(str, args))} failed ({r.returncode}):\n{r.stderr}")
    return r


def spec(name: str) -> str:
    return str(REPO / name)


def read_csv(path):
    """A controller CSV as `swc synth -o ctrl.csv` writes it (docs/formats.md): the header,
    the states' coordinates (an (N, n) array) and the other columns, by name."""
    with open(path) as f:
        header = f.readline().rstrip("\n").split(",")
        rows = [line.rstrip("\n").split(",") for line in f]
    names = [h for h in header if h not in ("current_mode", "counter", "allowed", "steps")]
    n = len(names)
    coords = np.array([[float(v) for v in r[:n]] for r in rows], dtype=np.float64).reshape(-1, n)
    cols = {h: [r[j] for r in rows] for j, h in enumerate(header) if j >= n}
    return header, coords, cols


class Artifacts:
    """What the CLI wrote for one spec: `bin`, `csv` (and more on request), in `dir`."""

    def __init__(self, dir: Path, spec_path: str, outputs):
        self.dir = dir
        self.spec = spec_path
        self.paths = {o: dir / o for o in outputs}
        cli("synth", spec_path, *[a for o in outputs for a in ("-o", dir / o)])

    def __getitem__(self, name):
        return self.paths[name]


@pytest.fixture(scope="session")
def work(tmp_path_factory):
    return tmp_path_factory.mktemp("swc")


@pytest.fixture(scope="session")
def boost(work):
    return Artifacts(work, spec("specs/boost.sw"), ["boost.bin", "boost.csv", "boost.tree.json"])


@pytest.fixture(scope="session")
def dwell(work):
    return Artifacts(work, spec("specs/dwell.sw"), ["dwell.bin", "dwell.csv"])


@pytest.fixture(scope="session")
def reach(work):
    return Artifacts(
        work, spec("tests/cases/ok/reach_avoid.sw"), ["reach.bin", "reach.csv", "reach.tree.json"]
    )


@pytest.fixture(scope="session")
def pendulum(work):
    return Artifacts(work, spec("specs/pendulum.sw"), ["pendulum.bin", "pendulum.csv"])


def check_json(path):
    r = cli("check", "--json", path, check=False)
    return json.loads(r.stdout)
