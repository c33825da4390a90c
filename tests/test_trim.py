"""Trim (docs/trim.md): targets met, the classical closed-form cyclic, coupled trim,
bad input (exit 2) and unreachable targets (exit 3)."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import helicosim
from helicosim.cli import main
from helicosim.errors import InputError
from helicosim.mcap_log import read_messages
from helicosim.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
FORWARD_RIGID = ROOT / "scenarios" / "forward-rigid.toml"
FREE3 = 'trim.free=["flight.theta0","flight.theta1c","flight.theta1s"]'
WIND_TUNNEL = [FREE3, "trim.targets.thrust=22000.0", "trim.targets.beta1c=0.0",
               "trim.targets.beta1s=0.0"]


def closed_form_cyclic(mu, lam, beta0, beta2c, beta2s, theta0_root, twist, kappa):
    """Rigid articulated blade, hinge offset 0, no root cutout, uniform inflow lambda
    (positive down through the disk, shaft axes), linear lift, small angles, reverse flow
    ignored (Johnson, Helicopter Theory / Rotorcraft Aeromechanics ch. 5). The flap
    equation beta'' + beta = gamma M_F with M_F = 1/2 int_0^1 r (u_T^2 theta - u_P u_T) dr,
    u_T = r + mu sin psi, u_P = lambda + r beta' + mu beta cos psi. With beta1c = beta1s = 0
    its 1/rev harmonics give (the coning beta0 and the 2/rev flapping beta2c, beta2s taken
    from the model, since they enter the 1/rev balance through mu beta cos psi and r beta'):

        cos psi: theta1c (1/4 + mu^2/8) + kappa theta1s / 3 = mu beta0 / 3 - mu beta2c / 6
        sin psi: theta1s (1/4 + 3 mu^2/8) - kappa theta1c / 3
                     = -(2 mu (theta0 / 3 + theta_tw / 4) - mu lambda / 2 + mu beta2s / 6)

    theta0 the pitch at r = 0. Without kappa and beta2 these are Johnson's
    theta1c = (4/3) mu beta0 / (1 + mu^2/2) and
    theta1s = -(8/3 mu theta0 + 2 mu theta_tw - 2 mu lambda) / (1 + 3/2 mu^2).
    kappa is the model's quasi-steady pitch-rate term (aero/quasi_steady.py: 3/4-chord
    downwash and the non-circulatory lift add k theta_dot to the normal velocity, k = 3/4 c
    for the quarter-chord pitch axis), kappa = k / R; it couples the two balances (here
    about 20 % of theta1c)."""
    A = np.array([[0.25 + mu ** 2 / 8, kappa / 3], [-kappa / 3, 0.25 + 3 * mu ** 2 / 8]])
    b = np.array([mu * beta0 / 3 - mu * beta2c / 6,
                  -(2 * mu * (theta0_root / 3 + twist / 4) - mu * lam / 2 + mu * beta2s / 6)])
    return np.linalg.solve(A, b)


@pytest.mark.parametrize("speed, tol", [(20.0, 5e-3), (54.7917, 1.5e-2)])
def test_wind_tunnel_trim_meets_targets_and_matches_the_closed_form_cyclic(fmu_dir, tmp_path,
                                                                           speed, tol):
    """Tolerance: the model keeps what the closed form drops. Reverse flow (|u_T| u_T in the
    model, u_T^2 in the theory, over r < -mu sin psi) changes the 1/rev moment by a part of
    order theta mu^4 / 24 against mu theta0 / 3, 0.1-0.3 % at mu = 0.25; one Gauss rule
    across the reverse-flow kink (issue 9 section 4) and the radial velocity in the
    section speed add fractions of a per cent. Measured: 0.1 % at mu = 0.09 and 0.3 / 0.6 %
    at mu = 0.25; the tolerances 0.5 % and 1.5 % leave a factor 2.5-3."""
    ov = ["configuration=rigid-hub", "rotor.root.hinge_offset=0.0", "rotor.root_cutout=0.0",
          "rotor.blade.cd0=0.0", f"flight.speed={speed}", "flight.shaft_tilt=0.0", *WIND_TUNNEL]
    r = helicosim.run(FORWARD_RIGID, ov, mcap=tmp_path / "t.mcap", summary=tmp_path / "t.json",
                      fmu_dir=fmu_dir)
    assert r.converged, r.message
    s = r.summary
    trim = s["trim"]
    assert trim["converged"] and trim["iterations"] <= 10
    # targets to 1e-6 (relative for the thrust, rad for the flapping)
    assert abs(s["thrust"] / 22000.0 - 1) < 1e-6
    flap = s["blade"]["flap"]
    assert abs(flap["cos"][0]) < 1e-6 and abs(flap["sin"][0]) < 1e-6
    assert set(trim["controls"]) == {"flight.theta0", "flight.theta1c", "flight.theta1s"}
    assert max(abs(v) for v in trim["residuals"].values()) <= 1e-6
    c = trim["controls"]
    sc = load_scenario(FORWARD_RIGID)
    twist = sc["rotor.blade.twist"]
    theta0_root = c["flight.theta0"] - twist * sc["flight.theta0_station"]
    kappa = 0.75 * sc["rotor.blade.chord"] / sc["rotor.radius"]
    t1c, t1s = closed_form_cyclic(s["mu"], s["inflow_ratio"], flap["mean"], flap["cos"][1],
                                  flap["sin"][1], theta0_root, twist, kappa)
    assert c["flight.theta1c"] == pytest.approx(t1c, rel=tol)
    assert c["flight.theta1s"] == pytest.approx(t1s, rel=tol)
    # forward flight needs forward cyclic: theta1s < 0 (Johnson's convention)
    assert c["flight.theta1s"] < 0 < c["flight.theta1c"]
    # the MCAP log has one /trim/iteration message per trim iteration
    msgs = [m for _, _, m in read_messages(tmp_path / "t.mcap", topics=["/trim/iteration"])]
    assert [m["iteration"] for m in msgs] == list(range(1, trim["iterations"] + 1))
    assert msgs[-1]["max_residual"] <= 1e-6


def test_coupled_trim_converges_with_the_partition_iteration(fmu_dir, tmp_path):
    """Forward flight, rigid blades, as350-class airframe: thrust and zero mean hub
    moments, trimmed together with the partition iteration (no outer loop)."""
    ov = [FREE3, "trim.targets.thrust=25000.0", "trim.targets.Mx=0.0", "trim.targets.My=0.0",
          "trim.max_iterations=60"]
    r = helicosim.run(FORWARD_RIGID, ov, mcap=tmp_path / "c.mcap", summary=tmp_path / "c.json",
                      fmu_dir=fmu_dir)
    assert r.converged, r.message
    s = json.loads((tmp_path / "c.json").read_text())
    assert s["trim"]["converged"] and s["configuration"] == "coupled"
    assert s["residual"] <= 1e-6
    assert abs(s["thrust"] / 25000.0 - 1) < 1e-6
    R = 5.345
    for m in ("Mx", "My"):
        assert abs(s["hub_loads"][m]["mean"]) < 1e-6 * 25000.0 * R
    # one trim step per partition iteration
    assert s["trim"]["iterations"] == s["iterations"]


def test_unchanged_controls_give_the_untrimmed_answer_and_the_fmu_rolls_back(rotor_fmu, tmp_path):
    """The trim controls are tunable; setting them to their values changes nothing bitwise,
    and a probe with other controls (get/set FMU state) leaves the next answer unchanged."""
    from helicosim.fmu import Fmu
    from helicosim.periodic_fmus import RotorPeriodic
    from helicosim.scenario import rotor_parameters

    sc = load_scenario(FORWARD_RIGID, ["configuration=rigid-hub"])
    f = Fmu(rotor_fmu, role="rotor")
    try:
        tunable = sorted(v.name for v in f.model_description.modelVariables if v.variability == "tunable")
        assert tunable == ["flight.shaft_tilt", "flight.theta0", "flight.theta1c", "flight.theta1s"]
        f.set_parameters({"mode": "periodic", **rotor_parameters(sc)})
        f.initialize(0.0)
        n = sc["solver.harmonics"]
        rot = RotorPeriodic(f, n, sc["rotor.blades"], sc["rotor.omega"])
        x = np.zeros((6, 2 * n + 1))
        a = rot.step(x)
        controls = {k: sc[k] for k in ("flight.theta0", "flight.theta1c", "flight.theta1s")}
        rot.set_controls(controls)
        b = rot.step(x)
        state = f.get_state()
        t = rot.t
        c1 = rot.step(x)
        f.set_state(state)
        rot.t = t
        probe, *_ = rot.probe(x, {**controls, "flight.theta1s": controls["flight.theta1s"] - 0.01})
        c2 = rot.step(x)
        f.free_state(state)
        assert np.array_equal(c1, c2)   # the probe left no trace
        assert np.allclose(a, b, rtol=0, atol=1e-8 * np.abs(a).max())   # warm start: solver tolerance
        assert np.abs(probe - b).max() > 10.0   # N: the probe's controls did change the loads
    finally:
        f.close()


@pytest.mark.parametrize("overrides, key, text", [
    ([FREE3, "trim.targets.thrust=2e4"], "trim.targets", "1 target(s) (thrust) for 3 free control(s)"),
    (['trim.free=["flight.theta2"]', "trim.targets.thrust=2e4"], "trim.free", "must be"),
    (["trim.targets.beta2c=0.0"], "trim.targets.beta2c", "unknown key"),
    (["trim.targets.thrust=2e4"], "trim.free", "no free controls"),
    (['trim.free=["flight.theta0","flight.theta0"]', "trim.targets.thrust=2e4",
      "trim.targets.beta1c=0.0"], "trim.free", "listed twice"),
    (['trim.free=["flight.theta0","flight.theta1c","flight.theta1s","flight.shaft_tilt"]',
      "trim.targets.propulsive=true"], "trim.weight", "needs the weight"),
])
def test_bad_trim_input_is_an_input_error(overrides, key, text):
    with pytest.raises(InputError) as exc:
        load_scenario(FORWARD_RIGID, overrides)
    assert exc.value.key == key and text in str(exc.value)


def test_bad_trim_input_exits_2(tmp_path, capsys):
    code = main(["run", str(FORWARD_RIGID), "--set", FREE3, "--set", "trim.targets.thrust=2e4",
                 "--mcap", str(tmp_path / "x.mcap")])
    err = capsys.readouterr().err
    assert code == 2 and "trim.targets" in err


def test_unreachable_target_exits_3_with_the_residual_history(fmu_dir, tmp_path, capsys):
    code = main(["run", str(FORWARD_RIGID), "--set", "configuration=rigid-hub",
                 *sum((["--set", o] for o in [FREE3, "trim.targets.thrust=1e6",
                                              "trim.targets.beta1c=0.0", "trim.targets.beta1s=0.0",
                                              "trim.max_iterations=4"]), []),
                 "--fmu-dir", str(fmu_dir), "--mcap", str(tmp_path / "u.mcap"),
                 "--summary", str(tmp_path / "u.json")])
    out, err = capsys.readouterr()
    assert code == 3, out + err
    assert "trim not converged after 4 iterations" in out + err
    s = json.loads((tmp_path / "u.json").read_text())
    assert s["converged"] is False and s["trim"]["converged"] is False
    assert len(s["trim"]["residual_history"]) == 4
    status = [m for _, _, m in read_messages(tmp_path / "u.mcap", topics=["/run/status"])][-1]
    assert status["status"] == "not-converged" and "trim residual history" in status["message"]


def test_free_flight_trim_balances_weight_and_drag(fmu_dir, tmp_path):
    """Propulsive trim (4 controls incl. the shaft tilt): the mean rotor force, resolved in
    the flight path axes (R0 z up the shaft, tilted forward by alpha), carries the weight
    and the flat-plate drag D = 1/2 rho V^2 f, and the mean hub moments vanish."""
    W, f = 22065.0, 1.0
    ov = ["configuration=rigid-hub",
          'trim.free=["flight.theta0","flight.theta1c","flight.theta1s","flight.shaft_tilt"]',
          "trim.targets.propulsive=true", f"trim.weight={W}", f"trim.drag_area={f}"]
    r = helicosim.run(FORWARD_RIGID, ov, mcap=tmp_path / "p.mcap", fmu_dir=fmu_dir)
    assert r.converged, r.message
    s = r.summary
    a = s["trim"]["controls"]["flight.shaft_tilt"]
    h = {k: v["mean"] for k, v in s["hub_loads"].items()}
    sc = load_scenario(FORWARD_RIGID)
    D = 0.5 * sc["flight.density"] * sc["flight.speed"] ** 2 * f
    up = h["Fz"] * np.cos(a) + h["Fx"] * np.sin(a)
    forward = h["Fz"] * np.sin(a) - h["Fx"] * np.cos(a)
    assert up == pytest.approx(W, rel=2e-6)
    assert forward == pytest.approx(D, abs=2e-6 * W)
    assert abs(h["Mx"]) < 2e-6 * W * sc["rotor.radius"] and abs(h["My"]) < 2e-6 * W * sc["rotor.radius"]
    # the disk tilts forward by about atan((D + H) / W), H = Fx the rotor's own drag
    assert a == pytest.approx(np.arctan((D + h["Fx"]) / W), rel=0.02)


@pytest.mark.slow
def test_forward_trimmed_scenario_converges_coupled(fmu_dir, tmp_path):
    """scenarios/forward-trimmed.toml: elastic blades, as350-class airframe, trimmed to the
    thrust of paper-forward.toml and zero mean hub moments (about 60 s)."""
    r = helicosim.run(ROOT / "scenarios" / "forward-trimmed.toml", mcap=tmp_path / "f.mcap",
                      fmu_dir=fmu_dir)
    assert r.converged, r.message
    s = r.summary
    assert s["configuration"] == "coupled" and s["trim"]["converged"]
    assert abs(s["thrust"] / 11500.0 - 1) < 1e-6
    for m in ("Mx", "My"):
        assert abs(s["hub_loads"][m]["mean"]) < 1e-6 * 11500.0 * 5.345
