"""Fixtures for the master tests: mock FMUs (built once per session) and scenario writers."""

from __future__ import annotations

from pathlib import Path

import pytest

# helper modules of this folder: pytest puts the folder on sys.path (rootdir-relative import)
from master_testutil import B_DIVERGENT, B_SLOW, G
import mockfmu


@pytest.fixture(scope="session")
def mocks(tmp_path_factory):
    d = tmp_path_factory.mktemp("mockfmus")
    return {
        "rotor": mockfmu.build_rotor(d, b=B_SLOW),
        "rotor_divergent": mockfmu.build_rotor(d, b=B_DIVERGENT),
        "rotor_fail": mockfmu.build_rotor(d, b=B_SLOW, fail=True),
        "rotor_slow": mockfmu.build_rotor(d, b=B_SLOW, sleep=0.05),
        "rotor_newton_fail": mockfmu.build_rotor(d, b=B_SLOW, newton_converged=False),
        "fuselage": mockfmu.build_fuselage(d, g=G),
    }


@pytest.fixture
def write_scenario(tmp_path):
    def write(text: str, name: str = "scenario.toml") -> Path:
        p = tmp_path / name
        p.write_text(text)
        return p

    return write
