"""`cosim modes` entry point for blades (helicosim.modes_blade): table, summary JSON,
Campbell PNG, bad input."""
import json

import numpy as np

from helicosim.modes_blade import main
from blade_reference import flap_frequencies

TABLE1 = {"rotor.radius": 0.508, "rotor.omega": 0.0, "rotor.blades": 1, "rotor.root.hinge_offset": 0.0,
          "rotor.root.locked": ["flap", "lag", "pitch"], "rotor.blade.mass_per_length": 0.113,
          "rotor.blade.EI_flap": 2.446, "rotor.blade.EI_lag": 36.27, "rotor.blade.GJ": 10.0,
          "rotor.blade.EA": 1e9, "rotor.blade.elements": 10, "flight.density": 0.0}


def test_modes_summary_and_campbell(tmp_path, capsys):
    """One-blade hingeless rotor in vacuum at lambda = 0, 3, 6: the summary's first flap
    frequencies are Table 1's (0.1 %, as test_example1), sorted, typed, with per-rev values;
    three speeds make the fan diagram directly (fewer would trigger a 13-speed sweep)."""
    lam6 = 6 * np.sqrt(2.446 / (0.113 * 0.508**4))
    js, png = tmp_path / "m.json", tmp_path / "c.png"
    assert main(TABLE1, [0.0, lam6 / 2, lam6], str(js), str(png)) == 0
    out = capsys.readouterr().out
    assert "per rev" in out and "flap" in out
    d = json.loads(js.read_text())
    assert d["omega"] == [0.0, lam6 / 2, lam6]
    for modes, lam in zip(d["modes"], (0, 3, 6)):
        f = [m["frequency"] for m in modes]
        assert f == sorted(f)
        assert {m["type"] for m in modes} <= {"flap", "lag", "torsion", "axial"}
        flap = [m["frequency"] for m in modes if m["type"] == "flap"][:2]
        np.testing.assert_allclose(flap, flap_frequencies(lam, 2.446, 0.113, 0.508, 2), rtol=1e-3)
    assert d["modes"][0][0]["per_rev"] is None and d["modes"][2][0]["per_rev"] > 0
    assert png.stat().st_size > 1000


def test_modes_bad_input(capsys):
    assert main(dict(TABLE1, **{"rotor.blade.EI_lag": -1.0}), [0.0], None, None) == 2
    err = capsys.readouterr().err
    assert "rotor.blade.EI_lag" in err and len(err.strip().splitlines()) == 1
    assert main(dict(TABLE1, **{"rotor.root.locked": ["flap", "twist"]}), [0.0], None, None) == 2
    assert main(dict(TABLE1, **{"rotor.root.lag_hinge_offset": -0.1, "rotor.root.hinge_offset": 0.0}),
                [0.0], None, None) == 2


def test_shipped_scenario_blade_meets_its_frequency_targets(tmp_path):
    # `cosim modes scenarios/hover.toml` (issue 3, item 10): the AS350-class elastic blade's
    # rotating frequencies fall in the bands the README takes from the literature for
    # soft-in-plane Starflex-class rotors (first lag 0.6-0.7/rev, first flap 1.03-1.05/rev,
    # second flap 2.6-2.8/rev, first torsion 4-5/rev) and no mode within 5 % of 3/rev or 6/rev.
    import subprocess
    import sys
    from pathlib import Path
    repo = Path(__file__).resolve().parents[3]
    out = tmp_path / "modes.json"
    proc = subprocess.run([sys.executable, "-m", "helicosim.cli", "modes", str(repo / "scenarios" / "hover.toml"),
                           "--summary", str(out)], capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    modes = json.loads(out.read_text())["modes"][0]
    per_rev = {t: [m["per_rev"] for m in modes if m["type"] == t] for t in ("flap", "lag", "torsion")}
    assert 0.6 <= per_rev["lag"][0] <= 0.7
    assert 1.03 <= per_rev["flap"][0] <= 1.05 and 2.6 <= per_rev["flap"][1] <= 2.8
    assert 4.0 <= per_rev["torsion"][0] <= 5.0
    assert all(abs(m["per_rev"] - k) > 0.05 * k for m in modes for k in (3, 6))


def test_campbell_lines_follow_mode_shapes_through_a_crossing():
    # Two modes whose frequencies cross between two speeds: the frequency order swaps, the
    # shapes do not; each Campbell line must stay with its shape (MAC tracking), and a third,
    # well-separated mode keeps its own line.
    from types import SimpleNamespace
    from helicosim.modes_blade import track_modes
    e = np.eye(3)
    r0 = SimpleNamespace(frequencies=np.array([10.0, 12.0, 30.0]), types=["flap", "lag", "flap"],
                         shapes=np.stack([e[0], e[1] + 0.1 * e[2], e[2]], 1).astype(complex))
    r1 = SimpleNamespace(frequencies=np.array([11.0, 13.0, 31.0]), types=["lag", "flap", "flap"],
                         shapes=np.stack([e[1], e[0] + 0.05 * e[1], e[2]], 1).astype(complex))
    lines = track_modes([r0, r1])
    assert lines.tolist() == [[0, 1, 2], [1, 0, 2]]
