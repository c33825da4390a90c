"""Transient fixed-step coupling of the rotor and fuselage FMUs (docs/interface-inertia.md).

The stability limit found (rigid blades, hover): without the split the explicit coupling
diverges within 12 steps (the added-mass instability, issue 10); with the rotor's
instantaneous inertia on the fuselage and the fuselage's static start, Gauss-Seidel is
stable at 16-32 steps/rev (to 64 with the fuselage's numerical damping rho_inf = 0.3) and
Jacobi at 16-64 with rho_inf = 0.3, on the shaft-only airframe and on the as350-class one
with a trim controller faster than the model's lateral divergence; elastic blades are
beyond the limit with the rotor's default numerical damping and stable at 64 steps/rev
(Gauss-Seidel) with solver.rho_inf = 0.3. Checked against the periodic partition iteration of the same scenario
(another method: harmonic balance, no time march). Also: [[transient.events]] control
steps and ramps, and the second-order convergence of the settled march (slow).
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import helicosim
from helicosim import interface_inertia
from helicosim.build import build_fuselage
from helicosim.cli import main
from helicosim.fmu import Fmu
from helicosim.mcap_log import read_messages
from helicosim.scenario import load_scenario, rotor_parameters
from helicosim.transient_coupling import march

REPO = Path(__file__).resolve().parents[1]
RIGID = ["rotor.blade.model=rigid", "rotor.root.locked=lag,pitch", "rotor.root.flap_stiffness=0"]
SCENARIO = REPO / "scenarios" / "hover-shaft-only.toml"
SPR = 64


def coupled(fmu_dir, rotor_fmu, placement, spr=SPR, fus=None, sets=(), scenario=SCENARIO, base=RIGID):
    """(rotor, fuselage, M or None, h) initialized in mode transient; fus: more fuselage
    parameters (transient.rho_inf), sets: scenario overrides after `base`."""
    s = load_scenario(scenario, list(base) + list(sets), purpose="run")
    fus_path = build_fuselage(Path(s["fuselage.airframe"]), fmu_dir)
    r = Fmu(rotor_fmu, role="rotor")
    f = Fmu(fus_path, role="fuselage")
    params = {"mode": "transient", **rotor_parameters(s), "solver.steps_per_rev": spr}
    split = placement != "rotor"
    if split:
        params.update(interface_inertia.rotor_parameters(placement))
    r.set_parameters(params)
    r.initialize(0.0)
    M = interface_inertia.rotor_inertia(r) if split else None
    f.set_parameters({"mode": "transient", "omega": s["rotor.omega"], "harmonics": 8,
                      **(interface_inertia.fuselage_parameters(M) if split else {}), **(fus or {})})
    f.initialize(0.0)
    return r, f, M, 2 * np.pi / s["rotor.omega"] / spr


@pytest.mark.parametrize("order", ["jacobi", "gauss-seidel"])
def test_without_the_split_explicit_coupling_diverges(order, fmu_dir, rotor_fmu):
    r, f, M, h = coupled(fmu_dir, rotor_fmu, "rotor")
    with r, f:
        res = march(r, f, h, 20, order=order)
    # measured: diverged at step 11 (Jacobi) and 7 (Gauss-Seidel) from the fuselage's static
    # start (7 and 4-5 from rest)
    assert res.diverged and res.completed <= 12, res.message


def test_gauss_seidel_with_the_instantaneous_inertia_is_stable(fmu_dir, rotor_fmu, tmp_path):
    # 3 revolutions at 64 steps/rev: the start-up oscillation decays (peak-to-peak Fz of the
    # third revolution below half the first's; measured 36 -> 0.67 N from the fuselage's
    # static start, 7.6e3 -> 1.0e3 N from rest) and the mean thrust of the third is within
    # 2 % of the periodic answer (measured 2e-6 from the static start, 0.8 % from rest)
    r, f, M, h = coupled(fmu_dir, rotor_fmu, "fuselage-instantaneous")
    with r, f:
        res = march(r, f, h, 3 * SPR, order="gauss-seidel", inertia=M)
    assert not res.diverged and res.completed == 3 * SPR
    fz = res.hub[1:, 2]
    p2p = [np.ptp(fz[k * SPR:(k + 1) * SPR]) for k in range(3)]
    assert p2p[2] < 0.5 * p2p[0], p2p
    periodic = helicosim.run(SCENARIO, RIGID + ["coupling.acceleration=iqn-ils", "coupling.max_iterations=60"],
                             mcap=tmp_path / "p.mcap", fmu_dir=fmu_dir)
    assert periodic.converged
    assert abs(np.mean(fz[2 * SPR:]) - periodic.hub_loads[2, 0]) <= 0.02 * periodic.hub_loads[2, 0]
    # the azimuth output follows Omega t
    assert np.allclose(np.unwrap(res.azimuth[1:]), 40.42 * res.t[1:], atol=1e-9)


def test_rollback_iterations(fmu_dir, rotor_fmu):
    # fmi2SetFMUstate to the step start replays a step bit for bit (both FMUs), and a march
    # with 2 passes per step (each after the rollback) stays bounded over one revolution
    from helicosim.transient_coupling import _State
    r, f, M, h = coupled(fmu_dir, rotor_fmu, "fuselage-instantaneous")
    with r, f:
        march(r, f, h, 5, order="gauss-seidel", inertia=M)
        states = (_State(r), _State(f))
        for st in states:
            st.save()
        outs = []
        for _ in range(2):
            for st in states:
                st.restore()
            r.set_parameters({"junction.acc.z": 1.5, "junction.vel.z": 0.01})
            r.do_step(5 * h, h)
            f.set_parameters({"hub.Fz": 2.4e4})
            f.do_step(5 * h, h)
            outs.append((r.get("hub.Fz"), r.get("hub.Mz"), f.get("junction.acc.z"), f.get("junction.disp.rz")))
        assert outs[0] == outs[1]
    r, f, M, h = coupled(fmu_dir, rotor_fmu, "fuselage-instantaneous")
    with r, f:
        res = march(r, f, h, SPR, order="gauss-seidel", inertia=M, iterations=2)
    assert not res.diverged and res.completed == SPR
    assert 2.0e4 < np.mean(res.hub[1:, 2]) < 2.8e4


def test_cosim_run_transient(fmu_dir, tmp_path, capsys):
    sc = tmp_path / "t.toml"
    text = SCENARIO.read_text().replace('"../fmus/', f'"{REPO}/fmus/')
    sc.write_text(text + '\n')
    log, summ = tmp_path / "t.mcap", tmp_path / "t.json"
    sets = RIGID + ["coupling.mode=transient", "coupling.interface_inertia=fuselage-instantaneous",
                    "transient.revolutions=2", f"transient.steps_per_rev={SPR}", "transient.compare_periodic=true"]
    def argv_of(sets):
        out = ["run", sc, "--fmu-dir", fmu_dir, "--mcap", log, "--summary", summ]
        for s in sets:
            out += ["--set", s]
        return out
    argv = argv_of(sets)
    assert main([str(a) for a in argv]) == 0, capsys.readouterr()
    data = json.loads(summ.read_text())
    assert data["transient"]["steps_done"] == 2 * SPR and data["transient"]["order"] == "gauss-seidel"
    assert 2.0e4 < data["hub_loads"]["Fz"]["mean"] < 2.8e4
    assert data["transient"]["periodicity"] is not None
    # the comparison with the periodic answer: after 2 revolutions from rest the mean thrust
    # is within a few per cent (measured: Fz coefficients within 3 % of the largest)
    per = data["transient"]["periodic"]
    assert per["converged"] and per["hub_loads_difference"]["Fz"] < 0.1
    msgs = read_messages(log)
    az = [d for t, _, d in msgs if t == "/rotor/azimuth"]
    assert len(az) == 2 * SPR and [d["step"] for d in az] == list(range(1, 2 * SPR + 1))
    assert sum(1 for t, _, _ in msgs if t == "/rotor/hub_loads") == 2 * SPR
    assert [d for t, _, d in msgs if t == "/run/status"][-1]["status"] == "converged"
    # a diverging transient (no split) is not converged: exit 3
    argv2 = argv_of([s for s in sets if s not in ("coupling.interface_inertia=fuselage-instantaneous",
                                                  "transient.compare_periodic=true")])
    assert main([str(a) for a in argv2]) == 3
    assert [d for t, _, d in read_messages(log) if t == "/run/status"][-1]["status"] == "not-converged"


def test_transient_needs_a_fuselage(tmp_path, capsys):
    sc = tmp_path / "t.toml"
    sc.write_text('configuration = "rigid-hub"\n[coupling]\nmode = "transient"\n')
    assert main(["run", str(sc)]) == 2
    assert "coupling.mode" in capsys.readouterr().err


def _stable(r, f, M, h, spr, order, revs):
    """(stable, march result or None): the march completes `revs` revolutions and settles
    toward a periodic state: the change of the roll/pitch junction acceleration from one
    revolution to the next is smaller at the end than from the 2nd to the 3rd revolution
    (a growing coupling mode makes it grow; the start-up transient decays)."""
    from helicosim.errors import FmuError
    try:
        res = march(r, f, h, revs * spr, order=order, inertia=M)
    except FmuError:                 # the rotor's implicit step fails on the growing motion
        return False, None
    if res.diverged or res.completed < revs * spr:
        return False, res
    acc = res.junction[1:, 2, 3:5]
    d = [np.max(np.abs(acc[k * spr:(k + 1) * spr] - acc[(k - 1) * spr:k * spr])) for k in range(1, revs)]
    return bool(d[-1] < d[1]), res


# The stability table of docs/interface-inertia.md (rigid blades, hover, the instantaneous
# inertia on the fuselage, the fuselage's static start): Gauss-Seidel settles at 16-32
# steps/rev undamped and to 64 with the fuselage's numerical damping (rho_inf = 0.3);
# Jacobi needs rho_inf = 0.3 (16-64 steps/rev). 6 revolutions each. A stable march settles to the periodic answer's mean
# thrust (harmonic balance, another method) within 1e-4 (measured 1e-6: 23 913.7 N
# against 23 913.8 N).
@pytest.mark.parametrize("order, spr, rho, stable", [
    ("gauss-seidel", 16, 1.0, True),  # the coarsest step the rotor's collocation allows (7 harmonics)
    ("jacobi", 64, 1.0, False),       # Jacobi, average acceleration: the hub's roll/pitch rocking on
                                      # the mast (18/rev, 2 steps of delay) grows; fails in 3 revolutions
    ("jacobi", 64, 0.3, True),
    ("jacobi", 32, 0.3, True),
])
def test_stability_limit(order, spr, rho, stable, fmu_dir, rotor_fmu, periodic_fz):
    r, f, M, h = coupled(fmu_dir, rotor_fmu, "fuselage-instantaneous", spr=spr,
                         fus={"transient.rho_inf": rho})
    with r, f:
        ok, res = _stable(r, f, M, h, spr, order, 6)
    assert ok == stable
    if ok:
        assert abs(np.mean(res.hub[1 + 5 * spr:, 2]) - periodic_fz) < 1e-4 * periodic_fz


@pytest.fixture(scope="module")
def periodic_fz(fmu_dir, tmp_path_factory):
    p = helicosim.run(SCENARIO, RIGID + ["coupling.acceleration=iqn-ils", "coupling.max_iterations=60"],
                      mcap=tmp_path_factory.mktemp("p") / "p.mcap", fmu_dir=fmu_dir)
    assert p.converged
    return p.hub_loads[2, 0]


def _airframe_copy(tmp_path, trim_frequency):
    src = REPO / "fmus" / "fuselage" / "airframes" / "as350-class.toml"
    text = src.read_text()
    assert "trim_frequency = 0.3 " in text
    dst = tmp_path / "as350-class-trim.toml"
    dst.write_text(text.replace("trim_frequency = 0.3 ", f"trim_frequency = {trim_frequency} "))
    return dst


@pytest.mark.parametrize("order", ["gauss-seidel", "jacobi"])
def test_as350_class_is_stable(order, fmu_dir, rotor_fmu, tmp_path):
    # The free-free as350-class airframe as shipped: its trim controller (0.3 Hz, on the
    # revolution average of the rigid-body coordinates, docs/fuselage.md) holds the
    # airframe's rigid-body motion, and the explicit march at 64 steps/rev is stable in both
    # orders (fuselage rho_inf = 0.3); its mean thrust in the 6th revolution is within 3e-4
    # of the periodic answer (harmonic balance, another method; the controller does not act
    # on it). Measured 1.1e-4 (GS) and 1.2e-4 (Jacobi): the airframe's heave is still
    # settling with the controller's poles (about 3 1/s: e^-3 after 6 revolutions).
    # With 0.1 Hz it rolls away (the slow test below).
    r, f, M, h = coupled(fmu_dir, rotor_fmu, "fuselage-instantaneous", fus={"transient.rho_inf": 0.3},
                         scenario=REPO / "scenarios" / "hover.toml")
    with r, f:
        ok, res = _stable(r, f, M, h, SPR, order, 6)
    assert ok
    p = helicosim.run(REPO / "scenarios" / "hover.toml", RIGID + ["coupling.max_iterations=60"],
                      mcap=tmp_path / "p.mcap", fmu_dir=fmu_dir)
    assert p.converged
    assert abs(np.mean(res.hub[1 + 5 * SPR:, 2]) - p.hub_loads[2, 0]) < 3e-4 * p.hub_loads[2, 0]


@pytest.mark.slow
def test_as350_class_lateral_divergence_is_the_models_not_the_couplings(fmu_dir, rotor_fmu, tmp_path):
    # With a 0.1 Hz trim (the value shipped until December 2026) the explicit Gauss-Seidel
    # march and the same march with 3 passes per step (FMU-state rollback, nearly implicit
    # coupling) agree: the lateral velocity and roll rate grow alike (measured 1.6x per
    # revolution, -0.03 -> -0.33 m/s in 5 revolutions): a property of the coupled equations
    # (the thrust's follower tilt without the preload's load stiffness is a negative roll
    # stiffness, docs/fuselage.md, which a 0.1 Hz "pilot" cannot hold), not of the explicit
    # coupling. 2 revolutions; the junction velocities agree within 2 % of the explicit march's.
    out = []
    sets = [f"fuselage.airframe={_airframe_copy(tmp_path, 0.1)}"]
    for passes in (1, 3):
        r, f, M, h = coupled(fmu_dir, rotor_fmu, "fuselage-instantaneous", sets=sets,
                             scenario=REPO / "scenarios" / "hover.toml")
        with r, f:
            res = march(r, f, h, 2 * SPR, order="gauss-seidel", inertia=M, iterations=passes)
        assert not res.diverged
        out.append(res.junction[-1, 1])
    assert abs(out[0][1]) > 0.03                  # the lateral velocity grows (m/s)
    assert np.max(np.abs(out[0] - out[1])) < 0.02 * np.max(np.abs(out[0])), out


def test_elastic_blades_are_beyond_the_limit(fmu_dir, rotor_fmu):
    # With the rotor's default numerical damping (solver.rho_inf = 0.9) elastic blades (4
    # elements) on the shaft-only airframe fail within 0.1 s with the instantaneous split,
    # the fuselage's static start and numerical damping (rho_inf = 0.3); measured: 0.09 s
    # (GS, 64 steps/rev): a blade mode near omega h = 2 (the axial mode at 20/rev) that the
    # scheme leaves undamped grows with the hub's one-step lag (docs/interface-inertia.md)
    r, f, M, h = coupled(fmu_dir, rotor_fmu, "fuselage-instantaneous", fus={"transient.rho_inf": 0.3},
                         base=["rotor.blade.elements=4"])
    with r, f:
        ok, _ = _stable(r, f, M, h, SPR, "gauss-seidel", 1)
    assert not ok


def _rev_ptp(res, spr, rev, cols=(0, 3)):
    acc = res.junction[1:, 2]
    return np.array([np.ptp(acc[rev * spr:(rev + 1) * spr, c]) for c in cols])


def test_elastic_blades_with_the_rotors_numerical_damping_are_stable(fmu_dir, rotor_fmu):
    # The rotor's generalized-alpha with rho_inf = 0.3 (solver.rho_inf) damps the blade modes
    # near omega h = 2 (spectral radius 0.86 a step there, against 0.999 with 0.9), and the
    # explicit Gauss-Seidel march of elastic blades at 64 steps/rev is stable (the linearized
    # step map's spectral radius 0.998 at 0.41/rev; 1.26 at 20/rev with 0.9:
    # bench/bench_transient_linear.py). 2 revolutions (the default 0.9 fails at step 37):
    # the start-up motion of the hub decays (peak-to-peak junction x and roll acceleration
    # of the 2nd revolution below 0.9 of the 1st; measured 1.10 -> 0.76 m/s^2, 4.26 -> 0.85
    # rad/s^2; 12 revolutions in docs/interface-inertia.md)
    r, f, M, h = coupled(fmu_dir, rotor_fmu, "fuselage-instantaneous", fus={"transient.rho_inf": 0.3},
                         base=["rotor.blade.elements=4"], sets=["solver.rho_inf=0.3"])
    with r, f:
        res = march(r, f, h, 2 * SPR, order="gauss-seidel", inertia=M)
    assert not res.diverged and res.completed == 2 * SPR, res.message
    assert np.all(_rev_ptp(res, SPR, 1) < 0.9 * _rev_ptp(res, SPR, 0)), (_rev_ptp(res, SPR, 0), _rev_ptp(res, SPR, 1))


@pytest.mark.slow
def test_elastic_blades_transient_run_matches_the_periodic_answer(fmu_dir, tmp_path, capsys):
    # cosim run, elastic blades (4 elements), hover-shaft-only, Gauss-Seidel at 64 steps/rev,
    # solver.rho_inf = 0.3, 6 revolutions: the hub loads of the last revolution against the
    # periodic partition iteration of the same scenario (receptance quasi-Newton, another
    # method), relative to the largest periodic force / moment coefficient: within 1e-3
    # (measured after 12 revolutions: Fz 1.8e-5, Mz 4.4e-4; the shaft's slow yaw/lag motion
    # at 0.41/rev still rings). Jacobi at the same step diverges (the linearized map: 1.56 a
    # step at 13/rev), and that run exits 3 (not converged), not 1.
    sc = tmp_path / "t.toml"
    sc.write_text(SCENARIO.read_text().replace('"../fmus/', f'"{REPO}/fmus/') + "\n")
    summ = tmp_path / "t.json"
    sets = ["rotor.blade.elements=4", "solver.rho_inf=0.3", "coupling.mode=transient",
            "coupling.interface_inertia=fuselage-instantaneous", "transient.revolutions=6",
            f"transient.steps_per_rev={SPR}", "transient.compare_periodic=true"]
    argv = ["run", str(sc), "--fmu-dir", str(fmu_dir), "--mcap", str(tmp_path / "t.mcap"), "--summary", str(summ)]
    assert main(argv + [a for s in sets for a in ("--set", s)]) == 0, capsys.readouterr()
    per = json.loads(summ.read_text())["transient"]["periodic"]
    assert per["converged"]
    assert max(per["hub_loads_difference"].values()) < 1e-3, per
    jac = [s for s in sets if s != "transient.compare_periodic=true"] + ["transient.order=jacobi"]
    assert main(argv + [a for s in jac for a in ("--set", s)]) == 3
    assert "diverged at step" in capsys.readouterr().err


def test_collective_step_event(fmu_dir, tmp_path):
    # [[transient.events]]: theta0 0.15 -> 0.16 rad at the start of revolution 3 (a step).
    # Checked against the periodic partition iteration (harmonic balance, another method)
    # at both collectives: before the step the mean thrust of revolution 2 is within 2 % of
    # the periodic answer at 0.15, after it the mean of revolutions 7-8 within 2 % of the
    # answer at 0.16 (measured 1.4 % and 0.15 %: the march starts from rest and the
    # shaft's lightly damped yaw mode still rings; the periodic increment is 2.1 kN, 9 %),
    # and it rose. The event is in the MCAP log.
    sc = tmp_path / "ev.toml"
    sc.write_text(SCENARIO.read_text().replace('"../fmus/', f'"{REPO}/fmus/') + "\n"
                  "[[transient.events]]\ntime = 0.3109\nkey = \"flight.theta0\"\nvalue = 0.16\n")
    T = 2 * np.pi / 40.42
    res = helicosim.run(sc, RIGID + ["coupling.mode=transient", "coupling.interface_inertia=fuselage-instantaneous",
                                     "transient.revolutions=8", f"transient.steps_per_rev={SPR}",
                                     f"solver.steps_per_rev={SPR}"], mcap=tmp_path / "t.mcap", fmu_dir=fmu_dir)
    assert res.converged, res.message
    fz = res.coupling.transient.hub[1:, 2]
    before, after = np.mean(fz[SPR:2 * SPR]), np.mean(fz[6 * SPR:])
    per = {}
    for th in (0.15, 0.16):
        p = helicosim.run(SCENARIO, RIGID + ["coupling.acceleration=iqn-ils", "coupling.max_iterations=60",
                                             f"flight.theta0={th}"], mcap=tmp_path / f"p{th}.mcap", fmu_dir=fmu_dir)
        assert p.converged
        per[th] = p.hub_loads[2, 0]
    assert abs(before - per[0.15]) < 0.02 * per[0.15], (before, per)
    assert abs(after - per[0.16]) < 0.02 * per[0.16], (after, per)
    assert after > before
    ev = [(t, d) for tp, t, d in read_messages(tmp_path / "t.mcap") if tp == "/transient/events"]
    assert len(ev) == 1 and ev[0][1] == {"key": "flight.theta0", "value": 0.16}
    assert 2 * T <= ev[0][0] * 1e-9 < 2 * T + T / SPR


def test_collective_ramp_event(fmu_dir, rotor_fmu):
    # a ramp sets the control at every step of the ramp, to its value at the step's middle
    from helicosim.transient_coupling import control_events
    r, f, M, h = coupled(fmu_dir, rotor_fmu, "fuselage-instantaneous")
    seen = []
    with r, f:
        ev = control_events([{"time": 2 * h, "key": "flight.theta0", "value": 0.17, "ramp": 4 * h}], r, h,
                            on_set=lambda t, k, v: seen.append((round(t / h), v)))
        res = march(r, f, h, 10, order="gauss-seidel", inertia=M, events=ev)
        assert not res.diverged and r.get("flight.theta0") == pytest.approx(0.17, abs=1e-15)
    steps = [k for k, _ in seen]
    vals = [v for _, v in seen]
    assert steps == [2, 3, 4, 5, 6]
    assert np.allclose(vals, 0.15 + 0.02 * np.array([0.125, 0.375, 0.625, 0.875, 1.0]), atol=1e-12)


@pytest.mark.parametrize("row, problem", [
    ('time = 0.1\nkey = "flight.speed"\nvalue = 0.1', "transient.events[0].key: must be one of"),
    ('time = 0.1\nkey = "flight.theta0"\nvalue = "x"', "transient.events[0].value: must be a number"),
    ('time = -1.0\nkey = "flight.theta0"\nvalue = 0.1', "transient.events[0].time"),
    ('time = 0.1\nkey = "flight.theta0"\nvalue = 0.1\nramp = -1.0', "transient.events[0].ramp"),
    ('key = "flight.theta0"\nvalue = 0.1', "transient.events[0].time: missing"),
    ('time = 0.1\nkey = "flight.theta0"\nvalue = 0.1\nwhen = 2', "transient.events[0].when: unknown key"),
])
def test_bad_events_exit_2_before_building(row, problem, tmp_path, capsys):
    sc = tmp_path / "t.toml"
    sc.write_text(f'configuration = "coupled"\n[fuselage]\nairframe = "{REPO}/fmus/fuselage/airframes/shaft-only.toml"\n'
                  f'[coupling]\nmode = "transient"\n[[transient.events]]\n{row}\n')
    assert main(["run", str(sc), "--fmu-dir", str(tmp_path / "fmus")]) == 2
    err = capsys.readouterr().err
    assert problem in err and str(sc) in err, err
    assert not (tmp_path / "fmus").exists()


def test_events_need_the_transient_mode(tmp_path, capsys):
    sc = tmp_path / "t.toml"
    sc.write_text('configuration = "rigid-hub"\n[[transient.events]]\ntime = 0.1\nkey = "flight.theta0"\nvalue = 0.1\n')
    assert main(["run", str(sc)]) == 2
    assert "transient.events: control events need coupling.mode = 'transient'" in capsys.readouterr().err


@pytest.mark.slow
def test_settled_march_converges_to_the_periodic_answer_at_second_order(fmu_dir, rotor_fmu, tmp_path):
    # hover-shaft-only, rigid blades, Gauss-Seidel, the instantaneous split, fuselage
    # rho_inf = 0.3, 30 revolutions at 16 and 32 steps/rev. In hover the hub loads are
    # steady, so the coupling's one-step lag of the junction motion does not act on the
    # settled answer; the blades' 1/rev flapping (cyclic pitch) carries the blade
    # integrator's (generalized-alpha) second-order error. Against the periodic partition
    # iteration (harmonic balance, converged to 1e-12): the largest error of blade 1's
    # (beta0, beta1c, beta1s) falls by 2^p, observed p between 1.6 and 2.6 (measured 1.94:
    # 1.26e-4 and 3.28e-5 rad); the march has settled (rev-to-rev change below 1/5 of the
    # error; measured 1.6e-7 and 2.9e-6 rad). 64 steps/rev does not settle in 30
    # revolutions (docs/interface-inertia.md).
    from helicosim_fmi import fourier
    p = helicosim.run(SCENARIO, RIGID + ["coupling.acceleration=iqn-ils", "coupling.max_iterations=100",
                                         "coupling.tolerance=1e-12"], mcap=tmp_path / "p.mcap", fmu_dir=fmu_dir)
    assert p.converged
    ref = np.asarray(p.blade["flap"])[0]
    n = (ref.shape[-1] - 1) // 2
    errs = []
    for spr in (16, 32):
        r, f, M, h = coupled(fmu_dir, rotor_fmu, "fuselage-instantaneous", spr=spr, fus={"transient.rho_inf": 0.3})
        flap = []
        with r, f:
            march(r, f, h, 30 * spr, order="gauss-seidel", inertia=M, on_step=lambda *a: flap.append(r.get("blade1.flap")))
        fl = np.array(flap)
        last, prev = (fourier.from_samples(np.roll(fl[len(fl) - (k + 1) * spr:len(fl) - k * spr], 1), n, axis=0)
                      for k in (0, 1))
        pick = [0, 1, 1 + n]
        err = np.max(np.abs(last[pick] - ref[pick]))
        assert np.max(np.abs(last - prev)) < 0.2 * err, (spr, err, np.max(np.abs(last - prev)))
        errs.append(err)
    order = np.log2(errs[0] / errs[1])
    assert 1.6 < order < 2.6, (errs, order)


def test_fuselage_transient_parameters_only_those_the_fmu_has():
    # a third-party fuselage FMU without helicosim's optional transient parameters gets none
    from helicosim.scenario import load_scenario_data
    from helicosim.transient_coupling import fuselage_transient_parameters

    class Fake:
        def __init__(self, names):
            self.names = set(names)

        def has(self, name):
            return name in self.names

    sc = load_scenario_data('configuration = "rigid-hub"\n', ["transient.rho_inf=0.5"], cwd=REPO)
    assert fuselage_transient_parameters(sc, Fake({"transient.rho_inf"})) == {"transient.rho_inf": 0.5}
    assert fuselage_transient_parameters(sc, Fake(())) == {}
