"""cosim build puts helicosim's FMI wrapper into the FMUs (fmus/native) and records the
Python environment; without a compiler it falls back to pythonfmu's loader."""
from __future__ import annotations

import json
import zipfile

import pytest

from helicosim import build


def test_rotor_fmu_carries_the_wrapper_and_its_python_env(rotor_fmu, fmu_dir):
    if build.loader() != "native":
        pytest.skip("no C compiler: pythonfmu's loader")
    name = build.model_identifier(rotor_fmu)
    wrapper = build.native_wrapper(fmu_dir / ".native")
    assert build.native_wrapper(fmu_dir / ".native") == wrapper          # cached
    with zipfile.ZipFile(rotor_fmu) as z:
        assert z.read(f"binaries/linux64/{name}.so") == wrapper.read_bytes()
        env = json.loads(z.read("resources/python_env.json"))
        script = z.read(f"resources/{name}.py").decode()
    assert env["requires"] == ["numpy", "scipy"] and env["site_packages"]
    assert env["executable"] and env["version"][:2] == list(__import__("sys").version_info[:2])
    assert "_helicosim_native_loader" in script   # pythonfmu's compensation only for its loader


def test_loader_choice(monkeypatch):
    monkeypatch.setenv(build.LOADER_ENV, "pythonfmu")
    assert build.loader() == "pythonfmu"
    monkeypatch.setenv(build.LOADER_ENV, "native")
    monkeypatch.setattr(build, "_compiler", lambda: None)
    assert build.loader() == "pythonfmu"
    monkeypatch.setenv(build.LOADER_ENV, "fortran")
    with pytest.raises(ValueError):
        build.loader()


def test_no_compiler_builds_with_pythonfmu_and_warns(monkeypatch, tmp_path):
    monkeypatch.delenv(build.LOADER_ENV, raising=False)
    monkeypatch.setattr(build, "_compiler", lambda: None)
    with pytest.warns(UserWarning, match="no C compiler"):
        fmu = build.build_rotor(tmp_path)
    with zipfile.ZipFile(fmu) as z:
        so = z.read(f"binaries/linux64/{build.model_identifier(fmu)}.so")
        assert b"pythonfmu" in so and "resources/python_env.json" in z.namelist()
