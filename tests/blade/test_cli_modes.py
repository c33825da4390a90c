"""`cosim modes` entry point: table, summary JSON, Campbell PNG, bad input."""
import json

import numpy as np

from helicosim_rotor.cli_modes import main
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
