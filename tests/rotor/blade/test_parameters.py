"""The rotor's parameter schema (helicosim_rotor.parameters): derived defaults and section
tables give the blade their documented meaning, checked against the equivalent explicit
spelling (a different input path to the same blade)."""
from __future__ import annotations

import numpy as np
import pytest

from helicosim_fmi.errors import InputError
from helicosim_rotor.parameters import validate
from helicosim_rotor.rotor import RotorModel

BLADE = {"rotor.blade.model": "elastic", "rotor.blade.elements": 3, "rotor.root.locked": "",
         "rotor.blade.EI_flap": 2.5e4, "rotor.blade.EI_lag": 4.0e5, "rotor.blade.GJ": 2.5e4,
         "rotor.blade.EA": 1.0e8, "rotor.root.attachment_offset": 0.665,
         "rotor.root.lag_stiffness": 2.6e5, "rotor.root.pitch_stiffness": 1.5e4,
         "flight.theta0": 0.15, "flight.theta0_station": 0.75, "solver.steps_per_rev": 18,
         "solver.harmonics": 7}


def hub_loads(p):
    sol = RotorModel(p).solve_periodic()
    assert sol.success, sol.message
    return sol.hub_loads


def test_km_alone_means_a_thin_section():
    v = validate({**BLADE, "rotor.blade.km": 0.08})
    assert (v["rotor.blade.km1"], v["rotor.blade.km2"], v["rotor.blade.ka"]) == (0.0, 0.08, 0.08)
    np.testing.assert_array_equal(hub_loads({**BLADE, "rotor.blade.km": 0.08}),
                                  hub_loads({**BLADE, "rotor.blade.km1": 0.0, "rotor.blade.km2": 0.08}))


def test_inconsistent_radii_of_gyration_are_refused():
    with pytest.raises(InputError) as exc:
        validate({**BLADE, "rotor.blade.km": 0.08, "rotor.blade.km1": 0.01, "rotor.blade.km2": 0.01})
    assert exc.value.key == "rotor.blade.km"


def test_hinge_chain_defaults_follow_the_previous_hinge():
    v = validate({"rotor.root.hinge_offset": 0.3})
    assert v["rotor.root.lag_hinge_offset"] == v["rotor.root.pitch_bearing_offset"] == \
        v["rotor.root.attachment_offset"] == 0.3


def test_a_constant_section_table_is_the_uniform_blade():
    # rows give only some properties; the others come from the uniform keys (a table's
    # `twist` is the built-in angle at the station: the uniform linear twist, -0.2 r/R)
    uniform = {**BLADE, "rotor.blade.km1": 0.01, "rotor.blade.km2": 0.08}
    rows = [{"r": 0.0, "mass_per_length": 7.2, "twist": 0.0},
            {"r": 5.345, "EI_flap": 2.5e4, "twist": -0.2}]
    table = {**uniform, "rotor.blade.sections": rows}
    a, b = hub_loads(uniform), hub_loads(table)
    assert np.max(np.abs(a - b)) <= 1e-9 * np.max(np.abs(a))


def test_a_row_with_its_own_gyration_takes_none_from_the_uniform_keys():
    rows = [{"r": 1.0, "km": 0.05}, {"r": 5.0, "km1": 0.01, "km2": 0.08}]
    validate({**BLADE, "rotor.blade.km1": 0.02, "rotor.blade.km2": 0.1, "rotor.blade.sections": rows})
