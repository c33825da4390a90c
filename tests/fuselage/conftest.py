"""Fixtures of the fuselage tests (the session FMU folder `fmu_dir` comes from
tests/conftest.py)."""
import pytest

from fuselage_paths import AIRFRAMES


@pytest.fixture(scope="session")
def shaft_only_fmu(fmu_dir):
    from helicosim.build import build_fuselage
    return build_fuselage(AIRFRAMES / "shaft-only.toml", fmu_dir)


@pytest.fixture(scope="session")
def as350_fmu(fmu_dir):
    from helicosim.build import build_fuselage
    return build_fuselage(AIRFRAMES / "as350-class.toml", fmu_dir)
