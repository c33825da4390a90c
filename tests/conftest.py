"""Shared fixtures: FMUs built once per test session into a temporary folder."""
from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("fmus")


@pytest.fixture(scope="session")
def rotor_fmu(fmu_dir):
    from helicosim.build import build_rotor
    return build_rotor(fmu_dir)
