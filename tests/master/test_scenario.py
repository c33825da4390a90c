"""Scenario loading and bad input (issue 2, section 6 "Bad input"): exit 2, one line
naming the file and the key, no traceback."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import pytest

from master_testutil import REPO, subprocess_env
from helicosim.cli import main
from helicosim.errors import InputError
from helicosim.scenario import (KEYS, SCHEMA, key_reference_markdown, load_scenario,
                                rotor_parameters)

RIGID = 'configuration = "rigid-hub"\n'


def run_cli(argv, capsys):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def _one_line_error(err: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


BAD = [
    # (scenario text, --set list, key expected in the message, words expected)
    ("[rotor\nradius = 5\n", [], "line 1", "malformed TOML"),
    (RIGID + "[rotor]\nradiuss = 5.0\n", [], "rotor.radiuss", "unknown key"),
    (RIGID + "[rotorr]\nradius = 5.0\n", [], "rotorr", "unknown table"),
    (RIGID + '[rotor]\nradius = "big"\n', [], "rotor.radius", "must be a number"),
    (RIGID + "[rotor]\nblades = 2.5\n", [], "rotor.blades", "must be an integer"),
    (RIGID + "[rotor]\nradius = 0.0\n", [], "rotor.radius", "must be > 0"),
    (RIGID + "[rotor]\nradius = -5.345\n", [], "rotor.radius", "must be > 0"),
    (RIGID + "[rotor.blade]\nmass_per_length = 0.0\n", [], "rotor.blade.mass_per_length", "> 0"),
    (RIGID + "[rotor.blade]\nmass_per_length = -7.2\n", [], "rotor.blade.mass_per_length", "> 0"),
    (RIGID + "[rotor]\nomega = 0.0\n", [], "rotor.omega", "> 0"),
    (RIGID + "[rotor]\nomega = -40.42\n", [], "rotor.omega", ">= 0"),
    (RIGID + "[rotor]\nradius = nan\n", [], "rotor.radius", "finite"),
    (RIGID + "[flight]\ntheta0 = inf\n", [], "flight.theta0", "finite"),
    (RIGID + "[rotor]\nblades = 0\n", [], "rotor.blades", "[1, 8]"),
    (RIGID + "[flight]\ndensity = -1.0\n", [], "flight.density", ">= 0"),
    (RIGID + "[rotor.root]\nhinge_offset = 6.0\n", [], "rotor.root.hinge_offset", "less than"),
    (RIGID + '[rotor.root]\nlocked = ["pitch"]\n', [], "rotor.root.locked", "rigid blade"),
    (RIGID + '[rotor.root]\nlocked = ["lag", "pitch", "twist"]\n', [], "rotor.root.locked", "drawn from"),
    (RIGID + '[flight.inflow]\nmodel = "vortex"\n', [], "flight.inflow.model", "one of"),
    (RIGID + "[solver]\nharmonics = 5\n", [], "solver.harmonics", ">= 2*rotor.blades+1"),
    (RIGID + "[solver]\nsteps_per_rev = 10\n", [], "solver.steps_per_rev", "> 2*solver.harmonics"),
    ('configuration = "coupled"\n', [], "fuselage", "needs fuselage.airframe"),
    ('[fuselage]\nairframe = "no-such-airframe.toml"\n', [], "fuselage.airframe", "file not found"),
    ('configuration = "both"\n', [], "configuration", "one of"),
]


@pytest.mark.parametrize("text, sets, key, words", BAD)
def test_bad_input_exits_2_with_one_line(text, sets, key, words, write_scenario, capsys):
    path = write_scenario(text)
    code, _, err = run_cli(["run", str(path)] + [a for s in sets for a in ("--set", s)], capsys)
    assert code == 2
    line = _one_line_error(err)
    assert str(path) in line and key in line and words in line, line


@pytest.mark.parametrize("item, key, words", [
    ("rotor.radius=-1", "rotor.radius", "> 0"),
    ("rotor.radius=nan", "rotor.radius", "finite"),
    ("rotor.radiuss=1", "rotor.radiuss", "unknown key"),
    ("rotor.blades=three", "rotor.blades", "must be an integer"),
    ("rotor.radius", "rotor.radius", "KEY=VALUE"),
])
def test_bad_set_is_reported_as_from_set(item, key, words, write_scenario, capsys):
    path = write_scenario(RIGID)
    code, _, err = run_cli(["run", str(path), "--set", item], capsys)
    assert code == 2
    line = _one_line_error(err)
    assert line.startswith("error: --set: ") and key in line and words in line, line


def test_missing_scenario_file(tmp_path, capsys):
    path = tmp_path / "nope.toml"
    code, _, err = run_cli(["run", str(path)], capsys)
    assert code == 2
    line = _one_line_error(err)
    assert str(path) in line and "file not found" in line


def test_bad_input_in_a_real_process_has_no_traceback(write_scenario):
    path = write_scenario(RIGID + "[rotor]\nradius = -1.0\n")
    p = subprocess.run([sys.executable, "-m", "helicosim.cli", "run", str(path)],
                       capture_output=True, text=True, env=subprocess_env(), timeout=60)
    assert p.returncode == 2
    line = _one_line_error(p.stderr)
    assert f"{path}: rotor.radius: must be > 0" in line


def test_defaults_and_derived_defaults(write_scenario):
    s = load_scenario(write_scenario(RIGID), purpose="run")
    assert s["rotor.blades"] == 3 and s["solver.harmonics"] == 7  # max(2*3+1, 7)
    assert s["rotor.root_cutout"] == pytest.approx(0.2 * 5.345)
    assert s["rotor.root.locked"] == ("lag", "pitch")
    assert s["output.mcap"] == (Path.cwd() / "results" / "scenario.mcap").resolve()
    s4 = load_scenario(write_scenario(RIGID), ["rotor.blades=4"])
    assert s4["solver.harmonics"] == 9  # 2*4+1
    s7 = load_scenario(write_scenario(RIGID), ["rotor.blades=7"])
    assert s7["solver.harmonics"] == 15
    with pytest.raises(InputError, match="solver.harmonics"):
        load_scenario(write_scenario(RIGID), ["rotor.blades=8"])  # 17 > 16 slots


def test_set_parses_toml_values_and_falls_back_to_string(write_scenario):
    s = load_scenario(write_scenario(RIGID), ["flight.theta0=0.12", "rotor.blades=4",
                                              'rotor.root.locked=["flap","lag","pitch"]',
                                              "flight.inflow.model=fixed"])
    assert s["flight.theta0"] == 0.12 and s["rotor.blades"] == 4
    assert s["rotor.root.locked"] == ("flap", "lag", "pitch")
    assert s["flight.inflow.model"] == "fixed"


def test_paths_are_relative_to_the_scenario_folder(tmp_path):
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "frame.toml").write_text("")
    sc = tmp_path / "sub" / "s.toml"
    sc.write_text('[fuselage]\nairframe = "frame.toml"\n[output]\nsummary = "out/s.json"\n')
    s = load_scenario(sc)
    assert s["fuselage.airframe"] == (tmp_path / "sub" / "frame.toml").resolve()
    assert s["output.summary"] == (tmp_path / "sub" / "out" / "s.json").resolve()


def test_rigid_hub_needs_no_fuselage_and_modes_allows_zero_omega(write_scenario):
    load_scenario(write_scenario(RIGID))
    s = load_scenario(write_scenario("[rotor]\nomega = 0.0\n"), purpose="modes")
    assert s["rotor.omega"] == 0.0


def test_rotor_parameters_are_dotted_keys_with_contract_encoding(write_scenario):
    p = rotor_parameters(load_scenario(write_scenario(RIGID)))
    expected = {k.path for k in SCHEMA if k.path.split(".")[0] in ("rotor", "flight", "solver")}
    assert set(p) == expected
    assert p["rotor.root.locked"] == "lag,pitch"  # lists: comma-separated String
    assert p["solver.harmonics"] == 7 and isinstance(p["rotor.radius"], float)


def test_key_reference_lists_every_key_and_docs_are_in_sync():
    table = key_reference_markdown()
    for k in KEYS:
        assert f"| `{k}` |" in table
    doc = REPO / "docs" / "scenarios.md"
    assert table in doc.read_text(), "docs/scenarios.md: regenerate the key table " \
        "(python -m helicosim.scenario --update docs/scenarios.md)"


def test_every_key_has_unit_doc_and_valid_default():
    for k in SCHEMA:
        assert k.doc and isinstance(k.unit, str)
        if k.kind == "real" and not callable(k.default) and k.default is not None:
            assert math.isfinite(k.default)
