"""The fuselage FMU (built by helicosim.build): fmpy validate, the contract's variables,
the FMU gives the package's answers, rollback and serialization are bitwise
deterministic, errors are logged."""
import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from fmu_util import get_reals, open_fmu, set_reals
from fuselage_paths import AIRFRAMES
from helicosim_fmi import fourier
from helicosim_fuselage import FuselageModel, load_airframe
from helicosim_fuselage.periodic import PeriodicSolver

OMEGA = 40.42
LOADS = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")
COMP = ("x", "y", "z", "rx", "ry", "rz")


def fuselage(path, mode, omega, harmonics):
    """The fuselage FMU instantiated and initialized with its three parameters."""
    return open_fmu(path, {"mode": mode, "omega": omega, "harmonics": harmonics}, role="fuselage")


def package_loads(vals, nh):
    """The hub-load coefficients (6, 2N+1) of `vals` (FMI names -> values)."""
    return np.array([[vals[f"hub.periodic.{L}.{s}"] for s in
                      ["mean"] + [f"cos_{n}" for n in range(1, nh + 1)] + [f"sin_{n}" for n in range(1, nh + 1)]]
                     for L in LOADS])


def test_validate_clean(shaft_only_fmu):
    assert validate_fmu(str(shaft_only_fmu)) == []


def test_contract_variables(shaft_only_fmu):
    md = read_model_description(str(shaft_only_fmu))
    v = {x.name: x for x in md.modelVariables}
    assert v["mode"].type == "String" and v["mode"].causality == "parameter"
    assert v["omega"].causality == "parameter" and v["harmonics"].type == "Integer"
    for L in LOADS:
        assert v[f"hub.{L}"].causality == "input"
        for s in ["mean"] + [f"cos_{n}" for n in range(1, 17)] + [f"sin_{n}" for n in range(1, 17)]:
            assert v[f"hub.periodic.{L}.{s}"].causality == "input"
    for c in COMP:
        for k in ("disp", "vel", "acc"):
            assert v[f"junction.{k}.{c}"].causality == "output"
        assert v[f"junction.periodic.{c}.sin_16"].causality == "output"
    assert v["station.hub.acc.z"].causality == "output"
    assert v["station.gearbox.periodic.ax.cos_3"].causality == "output"


def periodic_inputs(nh=8):
    rng = np.random.default_rng(7)
    vals = {}
    for L in LOADS:
        vals[f"hub.periodic.{L}.mean"] = rng.normal() * 1e3
        for n in range(1, nh + 1):
            vals[f"hub.periodic.{L}.cos_{n}"] = rng.normal() * 1e3
            vals[f"hub.periodic.{L}.sin_{n}"] = rng.normal() * 1e3
    return vals


def test_periodic_fmu_matches_package(shaft_only_fmu):
    nh = 8
    f = fuselage(shaft_only_fmu, "periodic", OMEGA, nh)
    try:
        vals = periodic_inputs(nh)
        # slots above N are ignored
        vals["hub.periodic.Fz.cos_12"] = 1e6
        set_reals(f, vals)
        f.do_step(0.0, 2 * np.pi / OMEGA)
        names = [f"junction.periodic.{c}.{s}" for c in COMP
                 for s in ["mean"] + [f"cos_{n}" for n in range(1, 17)] + [f"sin_{n}" for n in range(1, 17)]]
        got = np.array(get_reals(f, names)).reshape(6, 33)
    finally:
        f.close()
    model = FuselageModel(load_airframe(AIRFRAMES / "shaft-only.toml"))
    per = PeriodicSolver(model, OMEGA, nh)
    mean, cos, sin = fourier.split(per.solve(package_loads(vals, nh)))
    np.testing.assert_array_equal(got[:, 0], mean[:6])
    np.testing.assert_array_equal(got[:, 1:1 + nh], cos[:6])
    np.testing.assert_array_equal(got[:, 17:17 + nh], sin[:6])
    assert np.all(got[:, 1 + nh:17] == 0) and np.all(got[:, 17 + nh:] == 0)


TRANSIENT_OUT = [f"junction.{k}.{c}" for k in ("disp", "vel", "acc") for c in COMP] + \
    ["station.hub.acc.x", "station.gearbox.acc.z"]


def run_transient(f, t0, n, h, names=TRANSIENT_OUT):
    out = []
    for i in range(n):
        t = t0 + i * h
        psi = OMEGA * (t + h)
        set_reals(f, {"hub.Fz": 2e4 + 1500 * np.cos(3 * psi), "hub.Fx": 800 * np.sin(3 * psi),
                      "hub.My": 300 * np.cos(psi)})
        f.do_step(t, h)
        out.append(get_reals(f, names))
    return np.array(out)


def test_transient_rollback_bitwise(shaft_only_fmu):
    h = 2 * np.pi / OMEGA / 64
    f = fuselage(shaft_only_fmu, "transient", OMEGA, 16)
    try:
        run_transient(f, 0.0, 30, h)
        state = f.slave.getFMUstate()
        a = run_transient(f, 30 * h, 20, h)
        f.slave.setFMUstate(state)
        b = run_transient(f, 30 * h, 20, h)
        assert np.array_equal(a, b)            # bitwise
        # serialized state, restored after a different history
        ser = f.slave.serializeFMUstate(state)
        run_transient(f, 50 * h, 7, h)
        st2 = f.slave.deSerializeFMUstate(ser)
        f.slave.setFMUstate(st2)
        c = run_transient(f, 30 * h, 20, h)
        assert np.array_equal(a, c)
        f.slave.freeFMUstate(state)
        f.slave.freeFMUstate(st2)
    finally:
        f.close()


def test_periodic_rollback_bitwise(shaft_only_fmu):
    f = fuselage(shaft_only_fmu, "periodic", OMEGA, 8)
    try:
        vals = periodic_inputs(8)
        set_reals(f, vals)
        f.do_step(0.0, 0.1)
        state = f.slave.getFMUstate()
        set_reals(f, {"hub.periodic.Fz.cos_3": 5e3})
        f.do_step(0.1, 0.1)
        a = get_reals(f, ["junction.periodic.z.cos_3", "junction.disp.z", "station.hub.periodic.az.cos_3"])
        f.slave.setFMUstate(state)
        set_reals(f, {"hub.periodic.Fz.cos_3": 5e3})
        f.do_step(0.1, 0.1)
        b = get_reals(f, ["junction.periodic.z.cos_3", "junction.disp.z", "station.hub.periodic.az.cos_3"])
        assert a == b
        f.slave.freeFMUstate(state)
    finally:
        f.close()


def test_two_instances_in_one_process(shaft_only_fmu):
    fs = [fuselage(shaft_only_fmu, "periodic", OMEGA, 4) for _ in range(3)]
    try:
        for i, f in enumerate(fs):
            set_reals(f, {"hub.periodic.Fz.cos_3": 1000.0 * (i + 1)})
            f.do_step(0.0, 0.1)
        z = [f.get("junction.periodic.z.cos_3") for f in fs]
        assert z[1] == pytest.approx(2 * z[0], rel=1e-12) and z[2] == pytest.approx(3 * z[0], rel=1e-12)
    finally:
        for f in fs:
            f.close()


def test_bad_parameter_is_logged(shaft_only_fmu):
    f = fuselage(shaft_only_fmu, "sideways", OMEGA, 4)
    try:
        with pytest.raises(Exception, match="status 2"):   # fmi2Discard: a failed step
            f.slave.doStep(0.0, 0.1)                       # fmpy's own call: reports the status
        assert any("parameter mode must be 'periodic' or 'transient', got 'sideways'" in m for m in f.log)
    finally:
        f.close()


def test_as350_fmu_periodic_matches_package_and_transient_runs(as350_fmu):
    from helicosim.contract import check_fuselage_fmu
    assert check_fuselage_fmu(as350_fmu) == []
    nh = 8
    vals = periodic_inputs(nh)
    f = fuselage(as350_fmu, "periodic", OMEGA, nh)
    try:
        set_reals(f, vals)
        f.do_step(0.0, 2 * np.pi / OMEGA)
        got = np.array(get_reals(f, [f"junction.periodic.{c}.cos_3" for c in COMP]
                                 + ["station.pilot.periodic.az.cos_3", "station.tail_rotor.periodic.ay.sin_6"]))
    finally:
        f.close()
    model = FuselageModel(load_airframe(AIRFRAMES / "as350-class.toml"))
    model.set_rotor_period(2 * np.pi / OMEGA)        # the FMU's: one revolution at its omega
    per = PeriodicSolver(model, OMEGA, nh)
    disp = per.solve(package_loads(vals, nh))
    _, cos, _ = fourier.split(disp)
    _, ac, as_ = fourier.split(fourier.derivative(disp, OMEGA, 2))
    st = model.station_names
    want = np.concatenate([cos[:6, 2], [ac[6 + 3 * st.index("pilot") + 2, 2], as_[6 + 3 * st.index("tail_rotor") + 1, 5]]])
    np.testing.assert_array_equal(got, want)
    f = fuselage(as350_fmu, "transient", OMEGA, nh)
    try:
        out = run_transient(f, 0.0, 40, 2 * np.pi / OMEGA / 64,
                            TRANSIENT_OUT[:18] + ["station.pilot.acc.z", "station.tail_rotor.acc.y"])
        assert np.all(np.isfinite(out)) and np.abs(out).max() > 0
    finally:
        f.close()


@pytest.mark.slow
def test_as350_validate_clean(as350_fmu):
    assert validate_fmu(str(as350_fmu)) == []      # ~13 s: fmpy validate is quadratic


def test_fmu_transient_steady_state_equals_fmu_periodic(shaft_only_fmu):
    """End to end through fmpy: the transient FMU, run until steady, reproduces the
    periodic FMU's answer. 200 steps/rev, input sampled at the step end (second order):
    Newmark's error at 3/rev is ~(w h)^2/12 = 8e-4 amplified < 3x near the 26.8 Hz mode
    (4 s of run: the slowest decay is 2.8 1/s -> 1e-5)."""
    loads = {"Fz": (2e4, 1500.0, 0.0), "Fx": (0.0, 0.0, 800.0), "My": (0.0, 300.0, -200.0)}   # mean, cos_3, sin_3
    f = fuselage(shaft_only_fmu, "periodic", OMEGA, 3)
    try:
        vals = {}
        for L, (m, c, s) in loads.items():
            vals[f"hub.periodic.{L}.mean"], vals[f"hub.periodic.{L}.cos_3"], vals[f"hub.periodic.{L}.sin_3"] = m, c, s
        set_reals(f, vals)
        f.do_step(0.0, 1.0)
        per = np.array(get_reals(f, [f"junction.periodic.{c}.{k}" for c in COMP
                                     for k in ("mean", "cos_3", "sin_3")])).reshape(6, 3)
    finally:
        f.close()
    f = fuselage(shaft_only_fmu, "transient", OMEGA, 3)
    steps = 200
    h = 2 * np.pi / OMEGA / steps
    err, amp = 0.0, 0.0
    hub = f.real_group([f"hub.{L}" for L in loads])
    disp = f.real_group([f"junction.disp.{c}" for c in COMP])
    try:
        for i in range(26 * steps):
            psi = 3 * OMEGA * (i + 1) * h
            hub.set([m + c * np.cos(psi) + s * np.sin(psi) for m, c, s in loads.values()])
            f.do_step(i * h, h)
            if i >= 25 * steps:
                u = disp.get()
                up = per[:, 0] + per[:, 1] * np.cos(psi) + per[:, 2] * np.sin(psi)
                err = max(err, np.abs(u - up).max())
                amp = max(amp, np.abs(up - per[:, 0]).max())
    finally:
        f.close()
    assert err < 5e-3 * amp
