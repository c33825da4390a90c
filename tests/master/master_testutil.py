"""Shared constants and helpers of the master tests (a uniquely named module: several
conftest.py files exist under tests/, so `import conftest` would be ambiguous)."""

from __future__ import annotations

import os
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
MASTER = REPO / "master"
HERE = Path(__file__).resolve().parent
for _p in (str(MASTER), str(HERE)):
    if _p not in sys.path:  # before `pip install -e .` exists
        sys.path.insert(0, _p)

# Mock gains: rotor hub = theta0*A + B*junction [N/m], fuselage junction = G*hub [m/N].
G = 1e-4
B_SLOW = 9000.0  # g*b = 0.9: plain iteration contracts by 0.9 per iteration (slow)
B_DIVERGENT = 15000.0  # g*b = 1.5: plain iteration diverges


def subprocess_env() -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(MASTER)] + [p for p in
                                          env.get("PYTHONPATH", "").split(os.pathsep) if p])
    env["PYTHONUNBUFFERED"] = "1"
    return env
