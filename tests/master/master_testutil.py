"""Shared constants and helpers of the master tests (a uniquely named module: several
conftest.py files exist under tests/, so `import conftest` would be ambiguous)."""

from __future__ import annotations

import os
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]

# Mock gains: rotor hub = theta0*A + B*junction [N/m], fuselage junction = G*hub [m/N].
G = 1e-4
B_SLOW = 9000.0  # g*b = 0.9: plain iteration contracts by 0.9 per iteration (slow)
B_DIVERGENT = 15000.0  # g*b = 1.5: plain iteration diverges


def subprocess_env() -> dict:
    """The environment of a `cosim` subprocess (the packages come from the installation)."""
    env = dict(os.environ)
    env["PYTHONUNBUFFERED"] = "1"
    return env
