"""Self-describing FMUs (issue 10, section 4): every variable has a description, every Real
variable a unit declared in <UnitDefinitions> with the right SI base units, a
DefaultExperiment of one revolution in transient mode, the shipped hover as the rotor's
defaults, and both FMUs pass fmpy's validation."""
from __future__ import annotations

import math
from pathlib import Path

import pytest
from fmpy import read_model_description

from helicosim.build import build_fuselage
from helicosim_fmi import contract, metadata

REPO = Path(__file__).resolve().parents[1]
AS350 = REPO / "fmus" / "fuselage" / "airframes" / "as350-class.toml"
OMEGA = 40.42


@pytest.fixture(scope="module")
def fuselage_fmu(fmu_dir):
    return build_fuselage(AS350, fmu_dir)


def _check_metadata(path):
    md = read_model_description(str(path))
    units = {u.name: u for u in md.unitDefinitions}
    assert units, "no UnitDefinitions"
    for v in md.modelVariables:
        assert v.description, f"{v.name}: no description"
        if v.type == "Real":
            assert v.unit in units, f"{v.name}: unit {v.unit!r} not in UnitDefinitions"
    return md, {v.name: v for v in md.modelVariables}


def _base(md, name):
    u = {u.name: u for u in md.unitDefinitions}[name]
    b = u.baseUnit
    return {k: getattr(b, k) for k in ("kg", "m", "s", "rad") if getattr(b, k)}


def test_rotor_variables_have_descriptions_and_units(rotor_fmu):
    md, v = _check_metadata(rotor_fmu)
    # the slot descriptions say which blade, which quantity, which coefficient
    d = v["blade2.periodic.tip_flap.cos_3"].description
    assert "blade 2" in d and "flap deflection" in d and "at the tip" in d and "cos 3psi" in d
    assert v["blade2.periodic.tip_flap.cos_3"].unit == "m"
    assert v["hub.periodic.Mz.sin_1"].unit == "N.m" and "sin psi" in v["hub.periodic.Mz.sin_1"].description
    assert v["junction.acc.rx"].unit == "rad/s2" and v["junction.vel.y"].unit == "m/s"
    assert v["rotor.inertia.x_x"].unit == "kg" and v["rotor.inertia.x_rx"].unit == "kg.m" \
        and v["rotor.inertia.rz_rz"].unit == "kg.m2"
    assert v["rotor.root.lag_damping"].unit == "N.m.s/rad" and v["flight.density"].unit == "kg/m3"
    assert v["rotor.blade.cd0"].unit == "1"
    # base units, independent of the table: N = kg m s^-2, N.m.s/rad = kg m^2 s^-1 rad^-1
    assert _base(md, "N") == {"kg": 1, "m": 1, "s": -2}
    assert _base(md, "N.m.s/rad") == {"kg": 1, "m": 2, "s": -1, "rad": -1}
    assert _base(md, "1") == {}
    # the description of a parameter is its schema key's meaning
    from helicosim_rotor.parameters import BY_NAME
    assert v["rotor.radius"].description == BY_NAME["rotor.radius"].doc


def test_rotor_defaults_are_the_shipped_hover_and_one_transient_revolution(rotor_fmu):
    md, v = _check_metadata(rotor_fmu)
    ex = md.defaultExperiment
    assert float(ex.startTime) == 0.0
    assert float(ex.stopTime) == pytest.approx(2 * math.pi / OMEGA, rel=1e-12)
    assert float(ex.stepSize) == pytest.approx(2 * math.pi / OMEGA / 64, rel=1e-12)
    assert v["mode"].start == "transient"
    hover = _hover_rigid()
    for key in ("flight.theta0", "flight.theta1c", "flight.theta1s", "flight.theta0_station",
                "rotor.radius", "rotor.omega", "rotor.root.hinge_offset", "rotor.blade.chord"):
        assert float(v[key].start) == pytest.approx(hover[key], rel=1e-12), key
    assert v["rotor.blade.model"].start == hover["rotor.blade.model"]
    # no sentinel start values
    assert not [n for n, x in v.items() if x.start in ("-1", "-1.0")]
    # the periodic blade slots are locals: readable by name, not recorded by default
    assert v["blade1.periodic.flap.mean"].causality == "local"
    assert v["blade1.flap"].causality == "output" and v["hub.periodic.Fz.mean"].causality == "output"


def _hover_rigid():
    from helicosim.scenario import load_scenario
    return load_scenario(REPO / "scenarios" / "hover-rigid.toml").values


def test_rotor_default_experiment_flies_the_hover(rotor_fmu):
    # fmpy's default run (nothing set): one revolution in transient mode at the hover's
    # controls. Independent check: momentum theory in hover, T = 2 rho A (lambda_i Omega R)^2,
    # with the FMU's own lambda_i output; the blade-element thrust and the momentum thrust
    # agree where the uniform-inflow iteration converged (2 %: the transient start from rest
    # and the tip/root losses momentum theory leaves out).
    from fmpy import simulate_fmu
    res = simulate_fmu(str(rotor_fmu), output=["hub.Fz", "rotor.inflow_induced"])
    assert len(res) == 65
    fz = res["hub.Fz"][-1]
    lam = res["rotor.inflow_induced"][-1]
    R = 5.345
    momentum = 2 * 1.225 * math.pi * R ** 2 * (lam * OMEGA * R) ** 2
    assert 2.0e4 < fz < 3.0e4
    assert fz == pytest.approx(momentum, rel=0.02)


def test_fuselage_variables_have_descriptions_and_units(fuselage_fmu):
    md, v = _check_metadata(fuselage_fmu)
    assert v["mode"].start == "transient"
    assert float(md.defaultExperiment.stopTime) == pytest.approx(2 * math.pi / OMEGA, rel=1e-12)
    assert v["omega"].unit == "rad/s" and v["junction.mass.rx_rx"].unit == "kg.m2"
    assert v["hub.Fz"].unit == "N" and v["junction.periodic.z.cos_3"].unit == "m"
    stations = [n for n in v if n.startswith("station.") and n.endswith(".acc.z")]
    assert stations and all(v[n].unit == "m/s2" for n in stations)


def test_every_contract_name_is_described():
    names = list(contract.fuselage_required()) + contract.rotor_inertia_names() + contract.junction_mass_names()
    names += [contract.blade_periodic(8, q) + ".sin_16" for q in contract.BLADE_QUANTITIES]
    names += [f"blade1.{q}" for q in contract.BLADE_QUANTITIES] + list(contract.ROTOR_SCALARS)
    for n in names:
        d = contract.describe(n)
        assert d is not None and d[0], n
        metadata.fmi_unit(d[1])          # every unit has a definition
    assert contract.describe("blade9.flap") is None and contract.describe("hub.periodic.Fz.cos_17") is None


@pytest.mark.parametrize("which", [pytest.param("rotor", marks=pytest.mark.slow), "fuselage"])
def test_fmus_validate(which, rotor_fmu, fuselage_fmu):
    # fmpy's validation of modelDescription.xml (schema, unit references, model structure);
    # the rotor's 4,858 variables take ~17 s (fmpy's check is quadratic in their number)
    from fmpy.validation import validate_fmu
    problems = validate_fmu(str(rotor_fmu if which == "rotor" else fuselage_fmu))
    assert problems == []


def test_model_description_is_parsed_once_per_file_version(fuselage_fmu, tmp_path):
    """helicosim.fmu.read_description: the same object for the same file, the same contents
    as fmpy's own parse, and a new parse when the file changes (a rebuilt FMU in place)."""
    import os
    import shutil

    from helicosim import fmu as fmu_mod
    copy = tmp_path / "f.fmu"
    shutil.copy(fuselage_fmu, copy)
    a = fmu_mod.read_description(copy)
    assert fmu_mod.read_description(copy) is a
    direct = read_model_description(str(copy), validate=False)
    assert [(v.name, v.valueReference, v.causality) for v in a.modelVariables] == \
           [(v.name, v.valueReference, v.causality) for v in direct.modelVariables]
    st = copy.stat()
    os.utime(copy, ns=(st.st_atime_ns, st.st_mtime_ns + 10**9))
    b = fmu_mod.read_description(copy)
    assert b is not a and b.guid == a.guid
