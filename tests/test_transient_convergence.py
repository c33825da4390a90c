"""Issue 10's convergence test: the transient march against the periodic answer, O(h^2).

Expected order (docs/interface-inertia.md, "Convergence to the periodic answer"): both
FMUs integrate with second-order schemes (generalized-alpha); the explicit coupling holds
the junction motion of t_k over the rotor's step to t_k+1, an input error of h * (d/dt
junction motion), so the coupled march is first order where the junction moves and keeps
the integrators' second order where it is steady. In hover the hub loads, and so the
junction motion, are steady; the blades' 1/rev flapping (cyclic pitch) and the steady hub
loads it makes (in-plane forces and hub moments through the hinge offset) carry the blade
integrator's O(h^2) error. The reference is the periodic partition iteration (harmonic
balance with collocation: another method, no time march, converged to 1e-12), whose own
error is spectral. Tested at 16 / 32 / 64 steps/rev (the rotor's own step set equal to the
coupling step: `solver.steps_per_rev`; otherwise the rotor sub-steps to its own step and
the error stops falling at that step's). Not slow-marked: CI runs both (about 6 s each,
plus the FMU builds).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

import helicosim
from helicosim.fmu import Fmu
from helicosim.scenario import load_scenario, rotor_parameters
from helicosim_fmi import fourier

REPO = Path(__file__).resolve().parents[1]
RIGID = ["rotor.blade.model=rigid", "rotor.root.locked=lag,pitch", "rotor.root.flap_stiffness=0"]
SCENARIO = REPO / "scenarios" / "hover-shaft-only.toml"
STEPS = (16, 32, 64)


def _orders(errs):
    e = np.asarray(errs)
    return np.log2(e[:-1] / e[1:])


def _periodic(sets, tmp_path, fmu_dir):
    p = helicosim.run(SCENARIO, RIGID + sets + ["coupling.tolerance=1e-12", "coupling.max_iterations=100"],
                      mcap=tmp_path / "periodic.mcap", fmu_dir=fmu_dir)
    assert p.converged, p.message
    return p


def test_rotor_alone_with_the_hub_held_converges_at_second_order(fmu_dir, rotor_fmu, tmp_path):
    # The rotor FMU alone in mode "transient" (no junction inputs: the hub at rest, as the
    # rigid-hub configuration), 8 revolutions from its quasi-static start, against the
    # rigid-hub periodic answer. Blade 1's (beta0, beta1c, beta1s) of the last revolution
    # and the mean thrust: measured errors 1.26e-4 / 3.20e-5 / 8.02e-6 rad (orders 1.98,
    # 2.00) and 0.0154 / 0.0038 / 0.00094 N of 23 914 N (2.03, 2.01); settled: the 7th to
    # 8th revolution change is below 1 % of the error. Asserted: orders within 1.8-2.2 (the
    # scheme's 2, with room for the next term at 16 steps/rev).
    p = _periodic(["configuration=rigid-hub"], tmp_path, fmu_dir)
    ref = np.asarray(p.blade["flap"])[0]
    n = (ref.shape[-1] - 1) // 2
    pick = [0, 1, 1 + n]
    s = load_scenario(SCENARIO, RIGID, purpose="run")
    revs = 8
    flap_err, fz_err = [], []
    for spr in STEPS:
        r = Fmu(rotor_fmu, role="rotor")
        r.set_parameters({"mode": "transient", **rotor_parameters(s), "solver.steps_per_rev": spr})
        r.initialize(0.0)
        h = 2 * np.pi / s["rotor.omega"] / spr
        fl, fz = [], []
        with r:
            for k in range(revs * spr):
                r.do_step(k * h, h)
                fl.append(r.get("blade1.flap"))
                fz.append(r.get("hub.Fz"))
        fl = np.asarray(fl)
        # the revolution's samples at psi_j = 2 pi j / spr (the step end k h is psi = 0 mod 2 pi)
        last, prev = (fourier.from_samples(np.roll(fl[len(fl) - (k + 1) * spr:len(fl) - k * spr], 1), n, axis=0)
                      for k in (0, 1))
        err = np.max(np.abs(last[pick] - ref[pick]))
        assert np.max(np.abs(last[pick] - prev[pick])) < 0.05 * err, (spr, err)
        flap_err.append(err)
        fz_err.append(abs(np.mean(fz[-spr:]) - p.hub_loads[2, 0]))
    for errs in (flap_err, fz_err):
        orders = _orders(errs)
        assert np.all((orders > 1.8) & (orders < 2.2)), (errs, orders)


def _damped_shaft(tmp_path):
    # shaft-only with stiffness-proportional damping beta = 0.04 s instead of 1.27e-4 s:
    # the shipped airframe's yaw mode (the rotor's 1105 kg m^2 polar inertia on the mast
    # torsion, about 0.54/rev, damping ratio about 0.5 %) still rings at 2.5 N m of torque
    # after 10 revolutions, more than the O(h^2) error at 64 steps/rev; with beta = 0.04 s
    # it has a damping ratio of about 0.44 and the march settles in 6 revolutions. The
    # periodic reference is of the same airframe.
    src = REPO / "fmus" / "fuselage" / "airframes" / "shaft-only.toml"
    text = src.read_text()
    assert "beta = 1.27e-4" in text
    dst = tmp_path / "shaft-only-damped.toml"
    dst.write_text(text.replace("beta = 1.27e-4", "beta = 0.04"))
    return dst


def test_coupled_transient_run_converges_at_second_order_in_hover(fmu_dir, rotor_fmu, tmp_path):
    # helicosim.run (cosim run) with coupling.mode = "transient", Gauss-Seidel, the
    # instantaneous inertia on the fuselage, its static start and rho_inf = 0.3, 7
    # revolutions, against the periodic partition iteration of the same scenario. The
    # steady hub loads of the last revolution (Fx, Fy, Mx, My: from the cyclic flapping):
    # measured errors Mx 5.39 / 1.37 / 0.345 N m of 108 N m (orders 1.97, 1.99), Fx 2.82 /
    # 0.690 / 0.171 N (2.03, 2.01); settled (6th to 7th revolution change below 10 % of the
    # error). Asserted: each load's orders within 1.7-2.3 (the integrators' 2; the junction
    # is steady, so the coupling's first-order lag does not act; the wider band than the
    # rotor alone's leaves room for the remaining start-up ringing at 64 steps/rev).
    af = _damped_shaft(tmp_path)
    sets = [f"fuselage.airframe={af}"]
    p = _periodic(sets + ["coupling.acceleration=iqn-ils"], tmp_path, fmu_dir)
    ref = p.hub_loads[:, 0]
    revs = 7
    errs = []
    for spr in STEPS:
        res = helicosim.run(SCENARIO, RIGID + sets + [
            "coupling.mode=transient", "coupling.interface_inertia=fuselage-instantaneous",
            f"transient.revolutions={revs}", f"transient.steps_per_rev={spr}", "transient.order=gauss-seidel",
            f"solver.steps_per_rev={spr}"], mcap=tmp_path / f"t{spr}.mcap", fmu_dir=fmu_dir)
        assert res.converged, res.message
        hub = res.coupling.transient.hub[1:]
        last, prev = (np.mean(hub[len(hub) - (k + 1) * spr:len(hub) - k * spr], axis=0) for k in (0, 1))
        assert np.allclose(last, res.hub_loads[:, 0], rtol=1e-12, atol=1e-9)
        e = np.abs(last - ref)
        assert np.all(np.abs(last - prev)[[0, 1, 3, 4]] < 0.1 * e[[0, 1, 3, 4]]), (spr, e, np.abs(last - prev))
        errs.append(e)
    errs = np.asarray(errs)
    for i in (0, 1, 3, 4):                 # Fx, Fy, Mx, My
        orders = _orders(errs[:, i])
        assert np.all((orders > 1.7) & (orders < 2.3)), (i, errs[:, i], orders)
