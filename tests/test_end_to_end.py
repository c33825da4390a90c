"""End to end: `cosim run` couples the rotor and fuselage FMUs (the product path).

These run the real FMUs through the real master in a subprocess, as a user would.
"""
from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
SCENARIOS = REPO / "scenarios"

STIFF_HEAVY = """
# a rigid, immovable airframe: 1e7 kg on 1e14 N/m springs (junction motion ~1e-10 m)
[airframe]
name = "stiff-heavy"
junction = "hub"
[nodes]
hub = [0.0, 0.0, 0.0]
[[masses]]
node = "hub"
m = 1.0e7
inertia = [1.0e7, 1.0e7, 1.0e7]
[[springs]]
nodes = ["hub", "ground"]
k = [1.0e14, 1.0e14, 1.0e14, 1.0e14, 1.0e14, 1.0e14]
"""


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    """One working folder for the module, so the FMUs are built once and reused."""
    return tmp_path_factory.mktemp("e2e")


def cosim(workdir, *args, timeout=600):
    cmd = [sys.executable, "-m", "helicosim.cli", *map(str, args)]
    proc = subprocess.run(cmd, cwd=workdir, capture_output=True, text=True, timeout=timeout,
                          env={**os.environ, "PYTHONUNBUFFERED": "1"})
    return proc


def harmonics(summary, name):
    h = summary["hub_loads"][name]
    return np.r_[h["mean"], h["cos"], h["sin"]]


def test_readme_main_command_runs(workdir):
    # README: `cosim run scenarios/hover.toml` (here from a scratch folder)
    proc = cosim(workdir, "run", SCENARIOS / "hover.toml", "--summary", "hover.json")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    s = json.loads((workdir / "hover.json").read_text())
    assert s["converged"] is True and s["configuration"] == "coupled"
    assert s["thrust"] > 1.5e4            # an AS350-class rotor at theta_.75 = 0.15 rad
    assert (workdir / "results" / "hover.mcap").is_file()


@pytest.mark.parametrize("scenario", ["hover", "forward"])
def test_stiff_heavy_airframe_reproduces_rigid_hub(workdir, scenario):
    # A very stiff, very heavy airframe barely moves, so the coupled hub loads must equal the
    # rigid-hub ones; 1e-6 of the thrust is far above the ~1e-8 the residual motion causes
    # and far below any physical coupling effect (the shaft-only airframe changes the
    # N_b/rev loads by per cent).
    (workdir / "stiff.toml").write_text(STIFF_HEAVY)
    text = (SCENARIOS / f"{scenario}.toml").read_text()
    text, n = re.subn(r'(?m)^airframe = ".*"', 'airframe = "stiff.toml"', text)
    assert n == 1
    (workdir / f"{scenario}-stiff.toml").write_text(text)
    a = cosim(workdir, "run", f"{scenario}-stiff.toml", "--summary", "coupled.json")
    assert a.returncode == 0, a.stdout + a.stderr
    b = cosim(workdir, "run", f"{scenario}-stiff.toml", "--set", "configuration=rigid-hub",
              "--summary", "rigid.json")
    assert b.returncode == 0, b.stdout + b.stderr
    sa = json.loads((workdir / "coupled.json").read_text())
    sb = json.loads((workdir / "rigid.json").read_text())
    T = sb["thrust"]
    for name in ("Fx", "Fy", "Fz", "Mx", "My", "Mz"):
        assert np.max(np.abs(harmonics(sa, name) - harmonics(sb, name))) < 1e-6 * T, name


@pytest.mark.parametrize("blades", [3, 4])
def test_coupled_hub_loads_filter_to_blade_passage_harmonics(workdir, blades):
    # Identical blades: the hub loads on the airframe contain only multiples of N_b per rev,
    # also when the airframe moves; every other harmonic below 1e-8 of the thrust.
    # Run WITHOUT the master's blade-passage projection (coupling.filter = "none"), so this
    # checks the physics, not the filter (rigid blades: the filter is the master's, the check
    # does not need the elastic blade's cost on 3-4 separately solved blades). The coupled map amplifies round-off in the
    # non-N_b harmonics, so the coupling tolerance is tightened to 1e-8 (at the default
    # 1e-6 they reach ~2e-8 of the thrust after 20 iterations).
    N = 2 * blades + 1
    proc = cosim(workdir, "run", SCENARIOS / "hover-rigid.toml", "--set", f"rotor.blades={blades}",
                 "--set", f"solver.harmonics={N}", "--set", "coupling.filter=none",
                 "--set", "coupling.tolerance=1e-8", "--set", "coupling.max_iterations=80",
                 "--summary", f"filter{blades}.json")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    s = json.loads((workdir / f"filter{blades}.json").read_text())
    T = s["thrust"]
    for name, h in s["hub_loads"].items():
        for n in range(1, N + 1):
            if n % blades:
                assert abs(h["cos"][n - 1]) < 1e-8 * T and abs(h["sin"][n - 1]) < 1e-8 * T, (name, n)
    # the junction really moves at N_b/rev (so the check is not trivial)
    x = s["junction"]["x"]
    assert np.hypot(x["cos"][blades - 1], x["sin"][blades - 1]) > 1e-9


def test_blade_passage_filter_does_not_change_the_answer(workdir):
    # The projection only removes round-off: the converged blade-passage hub loads with and
    # without it agree to the coupling tolerance (1e-8 here) times the load scale.
    runs = {}
    for flt in ("blade-passage", "none"):
        proc = cosim(workdir, "run", SCENARIOS / "hover-rigid.toml", "--set", f"coupling.filter={flt}",
                     "--set", "coupling.tolerance=1e-8", "--set", "coupling.max_iterations=80",
                     "--summary", f"flt-{flt}.json")
        assert proc.returncode == 0, proc.stdout + proc.stderr
        runs[flt] = json.loads((workdir / f"flt-{flt}.json").read_text())
    T = runs["none"]["thrust"]
    for name in ("Fx", "Fy", "Fz", "Mx", "My", "Mz"):
        a, b = harmonics(runs["blade-passage"], name), harmonics(runs["none"], name)
        assert np.max(np.abs(a - b)) < 1e-6 * T, name
    # never more iterations (IQN-ILS needs fewer: half the unknowns to learn; the receptance
    # quasi-Newton, with the rotor's own Jacobian, the same)
    assert runs["blade-passage"]["iterations"] <= runs["none"]["iterations"]


@pytest.mark.parametrize("scenario", ["hover-shaft-only", "forward-shaft-only"])
def test_elastic_blades_run_coupled_with_the_shaft_only_airframe(workdir, scenario):
    # Issue 3 end to end: the finite-element blades (8 elements, soft in-plane root) coupled
    # with the shaft-only airframe converge; the blade outputs of the contract are present.
    proc = cosim(workdir, "run", SCENARIOS / f"{scenario}.toml", "--summary", f"{scenario}.json",
                 timeout=1800)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    s = json.loads((workdir / f"{scenario}.json").read_text())
    assert s["converged"] is True and s["thrust"] > 1.5e4
    for q in ("flap", "lag", "pitch", "tip_flap", "tip_lag", "mid_flap", "mid_lag", "tip_flap_acc",
              "tip_lag_acc", "mid_flap_acc", "mid_lag_acc", "tip_twist"):
        assert q in s["blade"], q
    # soft in-plane: a steady lag angle of the order of the torque over the lag stiffness
    assert 1e-3 < s["blade"]["lag"]["mean"] < 0.1


def test_run_and_check_refuse_a_fuselage_fmu_with_a_renamed_junction_variable(workdir, tmp_path):
    # A fuselage FMU made elsewhere that renames one junction output: `cosim check` and
    # `cosim run` both refuse it (exit 2) and name the variable; the run starts no coupling.
    import zipfile
    from helicosim.build import build_fuselage
    good = build_fuselage(REPO / "fmus" / "fuselage" / "airframes" / "shaft-only.toml", workdir / "build" / "fmus")
    bad = tmp_path / "renamed.fmu"
    with zipfile.ZipFile(good) as zin, zipfile.ZipFile(bad, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "modelDescription.xml":
                text, n = re.subn(r'name="junction\.periodic\.x\.cos_3"', 'name="junction.periodic.x.c3"',
                                  data.decode(), count=1)
                assert n == 1
                data = text.encode()
            zout.writestr(item, data)
    check = cosim(workdir, "check", bad)
    assert check.returncode == 2 and "junction.periodic.x.cos_3" in check.stdout + check.stderr
    text = (SCENARIOS / "hover.toml").read_text()
    text, n = re.subn(r'(?m)^airframe = ".*"', f'fmu = "{bad}"', text)
    assert n == 1
    (tmp_path / "s.toml").write_text(text)
    run = cosim(workdir, "run", tmp_path / "s.toml", "--summary", tmp_path / "s.json")
    assert run.returncode == 2 and "junction.periodic.x.cos_3" in run.stdout + run.stderr
    assert "iteration   1" not in run.stdout
