"""Rotor FMU behaviour through FMI (fmpy): modes, rollback, validation, errors."""
import numpy as np
import pytest

from fmu_util import get_reals, open_fmu, set_reals
from helicosim_fmi.contract import slot_names as coefficient_names

HOVER_FIXED = {"flight.theta0": 0.15, "flight.theta1c": 0.01, "flight.theta1s": -0.02,
               "flight.theta0_station": 0.75, "flight.inflow.model": "fixed", "flight.inflow.ratio": 0.05}
FORWARD = {"flight.theta0": 0.1367, "flight.theta1c": -0.0968, "flight.theta1s": 0.013326,
           "flight.theta0_station": 0.75, "flight.speed": 54.7917, "flight.shaft_tilt": 0.169}
OMEGA = 40.42


def periodic_flap(rotor_fmu, params):
    inst = open_fmu(rotor_fmu, {"mode": "periodic", **params}, "rotor", "periodic")
    try:
        inst.do_step(0.0, 2 * np.pi / OMEGA)
        c = np.array(get_reals(inst, coefficient_names("blade1.periodic.flap")))
        hub = np.array(get_reals(inst, coefficient_names("hub.periodic.Fz")))
        return c, hub, inst.get("rotor.thrust")
    finally:
        inst.close()


def series(c, psi, N=16):
    n = np.arange(1, N + 1)
    return c[0] + np.cos(np.outer(psi, n)) @ c[1:N + 1] + np.sin(np.outer(psi, n)) @ c[N + 1:]


def run_transient(rotor_fmu, params, steps, revs, name="transient"):
    inst = open_fmu(rotor_fmu, {"mode": "transient", "solver.steps_per_rev": steps, **params}, "rotor", name)
    h = 2 * np.pi / (OMEGA * steps)
    t, flap, fz = 0.0, [], []
    try:
        for _ in range(steps * revs):
            inst.do_step(t, h)
            t += h
            flap.append(inst.get("blade1.flap"))
            fz.append(inst.get("hub.Fz"))
    finally:
        inst.close()
    psi = OMEGA * h * np.arange(1, steps * revs + 1)
    return psi[-steps:], np.array(flap[-steps:]), np.array(fz[-steps:])


def test_transient_converges_to_periodic(rotor_fmu):
    # Transient mode (generalized-alpha, second order) run long enough reaches the
    # periodic-mode answer; the remaining difference is the O(h^2) time-discretization
    # error, so halving the step must cut it about fourfold and at 128 steps/rev it is
    # below 2e-3 of the flap amplitude (phase error ~ (2 pi/128)^2/12 = 2e-4 per rad of
    # 1/rev response, plus the 3/rev content). The aerodynamic flap damping
    # (Lock number ~6, damping ratio ~0.38) kills the start-up transient within ~8 revs.
    c, _, _ = periodic_flap(rotor_fmu, HOVER_FIXED)
    errs = []
    for steps in (64, 128):
        psi, flap, _ = run_transient(rotor_fmu, HOVER_FIXED, steps, revs=8)
        ref = series(c, psi)
        errs.append(np.max(np.abs(flap - ref)) / np.max(np.abs(ref - c[0])))
    assert errs[1] < 2e-3, errs
    assert 3.0 < errs[0] / errs[1] < 5.0, errs


def test_transient_with_momentum_inflow_reaches_periodic_thrust(rotor_fmu):
    # With uniform inflow the transient uses Pitt-Peters dynamic inflow, whose equilibrium
    # is the momentum balance of the periodic solver; the mean thrust over the last rev
    # must match within the O(h^2) integration error (1e-3 at 128 steps/rev).
    params = {k: v for k, v in HOVER_FIXED.items() if not k.startswith("flight.inflow")}
    _, hub, thrust = periodic_flap(rotor_fmu, params)
    _, _, fz = run_transient(rotor_fmu, params, 128, revs=14)
    assert np.mean(fz) == pytest.approx(thrust, rel=1e-3)


def test_rollback_is_bitwise_identical(rotor_fmu):
    inst = open_fmu(rotor_fmu, {"mode": "transient", **FORWARD}, "rotor", "rollback")
    h = 2 * np.pi / (OMEGA * 64)
    try:
        for k in range(10):
            inst.do_step(k * h, h)
        state = inst.slave.getFMUstate()
        blob = inst.slave.serializeFMUstate(state)
        names = ["hub.Fx", "hub.Fy", "hub.Fz", "hub.Mx", "blade1.flap", "blade2.flap", "rotor.thrust"]

        def run():
            out = []
            for k in range(10, 30):
                set_reals(inst, {"junction.acc.z": 0.1 * np.sin(k)})
                inst.do_step(k * h, h)
                out.append(get_reals(inst, names))
            return np.array(out)

        first = run()
        inst.slave.setFMUstate(state)
        second = run()
        inst.slave.setFMUstate(inst.slave.deSerializeFMUstate(blob))
        third = run()
        assert np.array_equal(first, second) and np.array_equal(first, third)
        inst.slave.freeFMUstate(state)
    finally:
        inst.close()


def test_periodic_rollback_is_bitwise_identical(rotor_fmu):
    inst = open_fmu(rotor_fmu, {"mode": "periodic", **FORWARD}, "rotor", "rollback-periodic")
    T = 2 * np.pi / OMEGA
    names = coefficient_names("hub.periodic.Mx")
    try:
        inst.do_step(0.0, T)
        state = inst.slave.getFMUstate()
        set_reals(inst, {"junction.periodic.z.cos_3": 1e-4})
        inst.do_step(T, T)
        first = get_reals(inst, names)
        inst.slave.setFMUstate(state)
        set_reals(inst, {"junction.periodic.z.cos_3": 1e-4})
        inst.do_step(T, T)
        assert get_reals(inst, names) == first
    finally:
        inst.close()


def test_two_rotor_instances_in_one_process(rotor_fmu):
    # Two instances with different parameters keep separate state.
    a = open_fmu(rotor_fmu, {"mode": "periodic", **FORWARD}, "rotor", "a")
    b = open_fmu(rotor_fmu, {"mode": "periodic", **HOVER_FIXED}, "rotor", "b")
    try:
        T = 2 * np.pi / OMEGA
        a.do_step(0, T)
        b.do_step(0, T)
        ta, tb = a.get("rotor.thrust"), b.get("rotor.thrust")
    finally:
        a.close()
        b.close()
    _, _, ta_alone = periodic_flap(rotor_fmu, FORWARD)
    _, _, tb_alone = periodic_flap(rotor_fmu, HOVER_FIXED)
    assert ta == ta_alone and tb == tb_alone and ta != tb


def test_bad_parameter_is_logged_with_its_name(rotor_fmu):
    # fmpy only sees a status code; the FMU's own message must be in its log (which
    # helicosim.fmu.Fmu records in Fmu.log). The slave never raises through pythonfmu (that
    # corrupts the host's heap); the failure surfaces at the first doStep.
    inst = open_fmu(rotor_fmu, {"rotor.radius": -1.0}, "rotor", "bad")
    try:
        with pytest.raises(Exception):
            inst.do_step(0.0, 0.1)
    finally:
        inst.close()
    out = "\n".join(inst.log)
    assert "rotor.radius: must be > 0" in out, out


def test_fmpy_validate_is_clean(rotor_fmu):
    from fmpy.validation import validate_fmu
    assert validate_fmu(str(rotor_fmu)) == []
