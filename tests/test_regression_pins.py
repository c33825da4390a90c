"""The numbers do not move: `cosim run` of shipped scenarios against summaries stored
before the redesign (tests/regression/README.md), every number to 1e-12 of its quantity's
scale (a Fourier series' largest coefficient, a list's largest entry).

The runs are bitwise reproducible for a given BLAS thread count (measured: equal to the last
bit). Across thread counts the LU's round-off changes the Newton and coupling iteration
paths, and the converged answers move by up to about 3e-8 (measured with one thread against
two), inside the solvers' tolerances but far above a pin's. The pins were written with two
BLAS threads (this project's 2-core machines), so the runs here are subprocesses with two."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PINS = REPO / "tests" / "regression"
TOLERANCE = 1e-12

CASES = [
    ("hover-rigid.json", "scenarios/hover-rigid.toml", []),
    ("forward-rigid.json", "scenarios/forward-rigid.toml", []),
    ("hover-shaft-only-4el-24steps.json", "scenarios/hover-shaft-only.toml",
     ["rotor.blade.elements=4", "solver.steps_per_rev=24"]),
]


def differences(a, b, path="", scale=None):
    """(relative difference, where) of every number in two summaries."""
    if isinstance(a, dict):
        assert set(a) == set(b), f"{path}: keys differ: {sorted(set(a) ^ set(b))}"
        if {"mean", "cos", "sin"} <= set(a):
            scale = max(abs(v) for v in [a["mean"], *a["cos"], *a["sin"]]) or 1e-300
        for k in a:
            yield from differences(a[k], b[k], f"{path}.{k}", scale)
    elif isinstance(a, list):
        assert len(a) == len(b), f"{path}: lengths differ"
        if scale is None:
            scale = max([abs(x) for x in a if isinstance(x, (int, float))] or [1e-300]) or 1e-300
        for i, (x, y) in enumerate(zip(a, b)):
            yield from differences(x, y, f"{path}[{i}]", scale)
    elif isinstance(a, (int, float)) and not isinstance(a, bool):
        yield abs(a - b) / (scale if scale is not None else max(abs(a), abs(b), 1e-300)), path
    else:
        assert a == b, f"{path}: {a!r} != {b!r}"


def test_differences_can_fail():
    pin = json.loads((PINS / "hover-rigid.json").read_text())
    moved = json.loads(json.dumps(pin))
    moved["hub_loads"]["Fz"]["mean"] *= 1 + 1e-10
    assert max(differences(pin, moved))[0] > TOLERANCE


@pytest.mark.parametrize("pin, scenario, overrides", CASES, ids=[c[0] for c in CASES])
def test_summary_matches_the_pin(pin, scenario, overrides, tmp_path):
    out = tmp_path / "summary.json"
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "2", "OMP_NUM_THREADS": "2", "MKL_NUM_THREADS": "2"}
    cmd = [sys.executable, "-m", "helicosim.cli", "run", str(REPO / scenario), "--summary", str(out),
           "--mcap", str(tmp_path / "run.mcap"), "--fmu-dir", str(REPO / "build" / "fmus")]
    for o in overrides:
        cmd += ["--set", o]
    proc = subprocess.run(cmd, env=env, cwd=tmp_path, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    expected = json.loads((PINS / pin).read_text())
    worst, where = max(differences(expected, json.loads(out.read_text())))
    assert worst <= TOLERANCE, f"{pin}: {where} moved by {worst:.2e} of its scale"
