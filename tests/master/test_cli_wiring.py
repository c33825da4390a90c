"""`cosim build`, `modes`, `check` and the build/contract steps of `run`, wired to stand-in
modules (the real builder, contract check and model CLIs are tested by their owners)."""

from __future__ import annotations

import sys
import types

import pytest

from helicosim.cli import is_airframe_file, main
from helicosim.scenario import load_scenario, rotor_parameters


def fake_module(monkeypatch, name, **attrs):
    mod = types.ModuleType(name)
    for k, v in attrs.items():
        setattr(mod, k, v)
    monkeypatch.setitem(sys.modules, name, mod)
    parent, _, child = name.rpartition(".")
    if parent in sys.modules:   # `from . import child` reads the package attribute
        monkeypatch.setattr(sys.modules[parent], child, mod, raising=False)
    return mod


ELASTIC = '[rotor.blade]\nmodel = "elastic"\nEI_flap = 2.5e4\nEI_lag = 4e5\nGJ = 2.5e4\nEA = 1e8\n'



def run(argv, capsys):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_run_builds_through_helicosim_build_and_checks_the_contract(mocks, tmp_path, monkeypatch,
                                                                     capsys):
    calls = []
    airframe = tmp_path / "frame.toml"
    airframe.write_text("[junction]\nnode = 1\n")

    def build_rotor(outdir):
        calls.append(("rotor", outdir))
        return mocks["rotor"]

    def build_fuselage(airframe_toml, outdir):
        calls.append(("fuselage", airframe_toml, outdir))
        return mocks["fuselage"]

    fake_module(monkeypatch, "helicosim.build", build_rotor=build_rotor,
                build_fuselage=build_fuselage)
    checked = []
    fake_module(monkeypatch, "helicosim.contract",
                check_fuselage_fmu=lambda p: checked.append(p) or [])
    sc = tmp_path / "s.toml"
    sc.write_text('[flight]\ntheta0 = 0.1\n[fuselage]\nairframe = "frame.toml"\n')
    code, out, err = run(["run", sc, "--fmu-dir", tmp_path / "fmus", "--mcap", tmp_path / "r.mcap"],
                         capsys)
    assert code == 0, out + err
    assert calls[0] == ("rotor", tmp_path / "fmus")
    assert calls[1][0] == "fuselage" and calls[1][1] == airframe.resolve()
    assert checked == [mocks["fuselage"]]

    # a fuselage FMU that breaks the contract: exit 2, every problem listed
    fake_module(monkeypatch, "helicosim.contract", check_fuselage_fmu=lambda p: [
        "missing output junction.periodic.z.mean", "hub.periodic.Fz.mean is not an input"])
    code, out, err = run(["run", sc, "--fmu-dir", tmp_path / "fmus", "--mcap", tmp_path / "r2.mcap"],
                         capsys)
    assert code == 2
    assert "junction.periodic.z.mean" in err and "is not an input" in err


def test_check_lists_problems_or_reports(mocks, monkeypatch, capsys):
    fake_module(monkeypatch, "helicosim.contract", check_fuselage_fmu=lambda p: ["a is missing",
                                                                                  "b is renamed"])
    code, out, _ = run(["check", mocks["fuselage"]], capsys)
    assert code == 2 and "a is missing" in out and "b is renamed" in out
    fake_module(monkeypatch, "helicosim.contract", check_fuselage_fmu=lambda p: [])
    code, out, _ = run(["check", mocks["fuselage"]], capsys)
    assert code == 0 and "meets the fuselage junction contract" in out


def test_build_prints_the_paths(tmp_path, monkeypatch, capsys):
    fake_module(monkeypatch, "helicosim.build",
                build_rotor=lambda outdir: outdir / "rotor.fmu",
                build_fuselage=lambda a, outdir: outdir / f"fuselage-{a.stem}.fmu")
    a = tmp_path / "x.toml"
    a.write_text("")
    code, out, _ = run(["build", a, "-o", tmp_path / "o"], capsys)
    assert code == 0
    assert out.split() == [str(tmp_path / "o" / "rotor.fmu"), str(tmp_path / "o" / "fuselage-x.fmu")]
    code, _, err = run(["build", tmp_path / "missing.toml"], capsys)
    assert code == 2 and "missing.toml" in err


def test_modes_dispatches_scenarios_and_airframes(tmp_path, monkeypatch, capsys):
    got = {}
    fake_module(monkeypatch, "helicosim.modes_blade",
                main=lambda params, omegas, summary, campbell: got.update(
                    rotor=(params, omegas, summary, campbell)))
    fake_module(monkeypatch, "helicosim.modes_airframe",
                main=lambda path, summary, png: got.update(fuselage=(path, summary, png)) or 0)
    sc = tmp_path / "s.toml"
    sc.write_text('configuration = "rigid-hub"\n[rotor]\nomega = 30.0\n')
    code, _, err = run(["modes", sc], capsys)      # rigid blades have no FE modes
    assert code == 2 and "rotor.blade.model" in err and "s.toml" in err
    sc.write_text('configuration = "rigid-hub"\n[rotor]\nomega = 30.0\n' + ELASTIC)
    assert run(["modes", sc], capsys)[0] == 0
    params, omegas, summary, campbell = got["rotor"]
    assert params == rotor_parameters(load_scenario(sc, purpose="modes")) and omegas == [30.0]
    assert run(["modes", sc, "--omega", "0", "10", "--omega-range", "20", "40", "3",
                "--summary", "m.json", "--campbell", "c.png"], capsys)[0] == 0
    _, omegas, summary, campbell = got["rotor"]
    assert omegas == [0.0, 10.0, 20.0, 30.0, 40.0] and summary == "m.json" and campbell == "c.png"
    assert run(["modes", sc, "--omega", "-1"], capsys)[0] == 2

    frame = tmp_path / "frame.toml"
    frame.write_text('[[nodes]]\nid = 1\nxyz = [0, 0, 0]\n[junction]\nnode = 1\n')
    assert run(["modes", frame, "--summary", "f.json", "--png", "f.png"], capsys)[0] == 0
    assert got["fuselage"] == (frame, "f.json", "f.png")
    code, _, err = run(["modes", frame, "--omega", "3"], capsys)
    assert code == 2 and "airframe" in err


def test_airframe_rule():
    assert is_airframe_file({"nodes": [], "junction": {}})
    assert not is_airframe_file({})
    assert not is_airframe_file({"rotor": {}, "nodes": []})
    assert not is_airframe_file({"configuration": "coupled"})


def test_mock_fuselage_meets_the_real_junction_contract(mocks, capsys):
    # the mock runs above exercise `cosim run`'s contract check only if they comply
    pytest.importorskip("helicosim.contract")
    code, out, _ = run(["check", mocks["fuselage"]], capsys)
    assert code == 0, out
