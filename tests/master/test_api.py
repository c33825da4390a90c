"""helicosim.run, the Python API beside `cosim run`: same numbers as the command, scenario
as path, TOML text or dict, a result object, and bad input rejected before any FMU is built."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import helicosim
from helicosim.errors import InputError

REPO = Path(__file__).resolve().parents[2]
FMUS = REPO / "build" / "fmus"
HOVER_RIGID = REPO / "scenarios" / "hover-rigid.toml"


def test_run_returns_the_numbers_cosim_run_writes(tmp_path):
    res = helicosim.run(HOVER_RIGID, ["configuration=\"rigid-hub\""], mcap=tmp_path / "api.mcap",
                        fmu_dir=FMUS)
    out = tmp_path / "cli.json"
    proc = subprocess.run([sys.executable, "-m", "helicosim.cli", "run", str(HOVER_RIGID), "--set",
                           'configuration="rigid-hub"', "--summary", str(out), "--mcap",
                           str(tmp_path / "cli.mcap"), "--fmu-dir", str(FMUS)],
                          capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert res.converged and res.success and res.status == "converged" and res.nit == res.iterations == 1
    assert json.loads(out.read_text()) == json.loads(json.dumps(res.summary))
    assert res.hub_loads.shape == (6, 2 * res.scenario["solver.harmonics"] + 1)
    assert res.summary["hub_loads"]["Fz"]["mean"] == res.hub_loads[2, 0]
    assert res.scalars["rotor.thrust"] > 0 and res.mcap == tmp_path / "api.mcap" and res.mcap.is_file()


def test_scenario_as_text_and_as_dict_give_the_same_result(tmp_path):
    text = ('configuration = "rigid-hub"\n[flight]\ntheta0 = 0.12\n'
            '[solver]\nsteps_per_rev = 36\n')
    a = helicosim.run(text, mcap=tmp_path / "a.mcap", fmu_dir=FMUS)
    b = helicosim.run({"configuration": "rigid-hub", "flight": {"theta0": 0.12},
                       "solver.steps_per_rev": 36}, mcap=tmp_path / "b.mcap", fmu_dir=FMUS)
    assert a.converged and b.converged
    np.testing.assert_array_equal(a.hub_loads, b.hub_loads)
    assert a.scenario["flight.theta0"] == 0.12


def test_progress_reports_start_and_iterations(tmp_path):
    events = []
    res = helicosim.run(HOVER_RIGID, ["coupling.max_iterations=2"], progress=lambda e, d: events.append((e, d)),
                        mcap=tmp_path / "p.mcap", fmu_dir=FMUS)
    assert events[0][0] == "start" and events[0][1]["acceleration"] == "receptance-qn"
    its = [d for e, d in events if e == "iteration"]
    assert [d["iteration"] for d in its] == [1, 2]
    assert not res.converged and res.status == "not-converged" and len(res.residual_history) == 2


@pytest.mark.parametrize("text, key", [
    ('configuration = "rigid-hub"\n[rotor.blade]\nmodel = "elastic"\n', "rotor.blade.EI_flap"),
    ('configuration = "rigid-hub"\n[rotor.root]\nlocked = []\nattachment_offset = 0.1\n'
     '[rotor.blade]\nmodel = "elastic"\nEI_flap = 2.5e4\nEI_lag = 4e5\nGJ = 2.5e4\nEA = 1e8\n',
     "rotor.root.attachment_offset"),
    ('configuration = "rigid-hub"\n[rotor.blade]\nmodel = "elastic"\nEI_flap = 2.5e4\nEI_lag = 4e5\n'
     'GJ = 2.5e4\nEA = 1e8\n[[rotor.blade.sections]]\nr = 2.0\n[[rotor.blade.sections]]\nr = 1.0\n',
     "rotor.blade.sections"),
])
def test_bad_elastic_blades_fail_before_any_build(text, key, tmp_path):
    with pytest.raises(InputError) as exc:
        helicosim.run(text, mcap=tmp_path / "x.mcap", fmu_dir=tmp_path / "fmus")
    assert exc.value.key.startswith(key) and exc.value.file == "<string>"
    assert not (tmp_path / "fmus").exists() and not (tmp_path / "x.mcap").exists()
