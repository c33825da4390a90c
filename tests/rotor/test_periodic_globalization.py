"""Globalization of the periodic Newton iteration (continuation.py, issue 12).

The hingeless rotor of scenarios/hingeless-forward.toml (clamped at the axis, first flap
1.12/rev, stiff lag, theta0 = 8 deg, no cyclic) at mu = 0.4, with 4 elements and 24 steps/rev:
Newton's method from the stretched blade in vacuum diverges there (scaled residual 3.7e-2 at
the start, 1.8e10 at iteration 9; so on main: "periodic Newton iteration diverged"). The
continuation in the advance ratio (mu 0.2, then 0.4) converges. Its answer is checked against
answers it did not produce:
- the same case on another collocation grid (30 steps/rev, which Newton solves by itself from
  the cold start): a different discrete problem whose solution differs from the 24-step one
  only by the time-discretization error;
- (slow) the rotor's own transient time march (generalized-alpha, another discretization and
  another algorithm) from the quasi-static start, run to periodicity.
"""
from pathlib import Path

import numpy as np
import pytest

from helicosim.scenario import load_scenario, rotor_parameters
from helicosim_rotor import continuation
from helicosim_rotor.fmi import fourier
from helicosim_rotor.rotor import RotorModel

REPO = Path(__file__).resolve().parents[2]
OMEGA_R = 40.42 * 5.345
SMALL_MU04 = {"rotor.blade.elements": 4, "solver.steps_per_rev": 24,
              "flight.speed": 0.4 * OMEGA_R, "flight.shaft_tilt": 0.0}
OBSERVED = ("tip_flap", "tip_lag", "tip_twist")


def hingeless(**overrides) -> dict:
    p = {k: v for k, v in rotor_parameters(load_scenario(REPO / "scenarios" / "hingeless-forward.toml")).items()
         if v is not None}
    p.update(overrides)
    return p


def samples(sol, name, psi):
    return fourier.evaluate(sol.blade_quantity(name)[0], psi, 0)


@pytest.fixture(scope="module")
def mu04():
    m = RotorModel(hingeless(**SMALL_MU04))
    return m, m.solve_periodic()


def test_mu04_hingeless_diverges_by_itself_and_converges_by_continuation(mu04):
    m, sol = mu04
    assert sol.success, sol.message
    # the plain Newton solve (the first stage) failed, and the continuation took over
    assert sol.stages[0][:2] == (pytest.approx(0.4), False)
    assert sol.globalization.startswith("continuation mu ") and sol.globalization.endswith(">0.4")
    assert all(ok for _, ok, *_ in sol.stages[1:])
    # the answer is at the requested flight condition, which the model keeps
    assert m.mu == pytest.approx(0.4, rel=1e-12) and m.p["flight.speed"] == SMALL_MU04["flight.speed"]
    assert sol.mu == m.mu


def test_mu04_answer_agrees_with_another_collocation_grid(mu04):
    # 24 steps/rev (by continuation) against 30 (plain Newton from the cold start). Measured
    # against a 72-step reference: the 24-step answer is off by 4.1e-4 (tip flap), 5.6e-4 (tip
    # lag), 4.6e-3 (tip twist) of the response's peak-to-peak, the 30-step one by 3e-5, 8e-5,
    # 3e-4; hub loads 7.8e-4 and 8.5e-5 of the thrust. The spectral collocation converges only
    # algebraically here (the reverse-flow edge puts a kink in the loads). Bounds: 2.5 times the
    # measured 24-step error. A different periodic orbit (another branch, or an unconverged
    # iterate) would differ at order one: the tip flaps 2.2 m peak to peak.
    _, sol = mu04
    other = RotorModel(hingeless(**dict(SMALL_MU04, **{"solver.steps_per_rev": 30}))).solve_periodic()
    assert other.success, other.message
    psi = np.linspace(0.0, 2.0 * np.pi, 181)
    for name, bound in zip(OBSERVED, (1e-3, 1.5e-3, 1.2e-2)):
        a, b = samples(sol, name, psi), samples(other, name, psi)
        assert np.max(np.abs(a - b)) <= bound * np.ptp(b), name
    assert np.max(np.abs(sol.hub_loads - other.hub_loads)) <= 2e-3 * other.thrust
    assert sol.lambda_i == pytest.approx(other.lambda_i, rel=1e-3)


def test_a_solve_that_converges_by_itself_is_not_touched(monkeypatch):
    # mu = 0.3 (same small blade): Newton converges from the cold start, so the continuation
    # must not run (its iterates, and the shipped scenarios' numbers, stay those of Newton)
    def forbidden(*a, **k):
        raise AssertionError("continuation engaged on a case that converges by itself")
    monkeypatch.setattr(continuation, "in_advance_ratio", forbidden)
    sol = RotorModel(hingeless(**dict(SMALL_MU04, **{"flight.speed": 0.3 * OMEGA_R}))).solve_periodic()
    assert sol.success and sol.globalization == "newton" and sol.stages == []


def test_failure_after_continuation_is_one_line_and_keeps_the_warm_start():
    # two Newton iterations allowed: every stage fails; the message stays one line, names the
    # first failure and the continuation's, and the model is left at the requested condition
    m = RotorModel(hingeless(**dict(SMALL_MU04, **{"solver.newton_max_iterations": 2})))
    sol = m.solve_periodic()
    assert not sol.success
    assert "\n" not in sol.message and "Traceback" not in sol.message
    assert sol.message.startswith("periodic Newton iteration did not converge in 2 iterations")
    assert "continuation in the advance ratio (mu 0.2 failed, 0.1 failed" in sol.message
    assert sol.message.count("scaled residual") == 2
    assert sol.globalization.endswith("failed")
    assert m._warm is None and m.p["flight.speed"] == SMALL_MU04["flight.speed"]
    assert m.mu == pytest.approx(0.4, rel=1e-12)


def test_soft_inplane_mu04_high_collective_converges_and_agrees_across_grids():
    # Another corner: the soft in-plane articulated blade of scenarios/forward.toml, 2 elements,
    # mu = 0.4, theta0 = 12 deg, theta1c = 0.02, theta1s = -0.06. Newton diverges by itself at
    # mu 0.4 and at 0.2 (scaled residual 1e12-1e15 at iteration 4); the continuation goes
    # mu 0.1 > 0.3 > 0.4. Checked: 24 against 36 steps/rev (whose intermediate stages run on the
    # coarse grid). Measured against a 72-step
    # reference, the 24-step answer is off by 2.6e-4 (root flap), 1.1e-3 (root lag), 1.0e-3 (tip
    # flap), 1.9e-3 (tip lag), 6.6e-3 (tip twist) of the peak-to-peak, the hub loads by 4.1e-4 of
    # the thrust; the 36-step one by about half that. Bounds: 2.5 times the 24-step error.
    p = {k: v for k, v in rotor_parameters(load_scenario(REPO / "scenarios" / "forward.toml")).items()
         if v is not None}
    p.update({"rotor.blade.elements": 2, "solver.steps_per_rev": 24, "flight.speed": 0.4 * OMEGA_R,
              "flight.shaft_tilt": 0.0, "flight.theta0": np.radians(12.0), "flight.theta1c": 0.02,
              "flight.theta1s": -0.06})
    sol = RotorModel(p).solve_periodic()
    assert sol.success, sol.message
    assert sol.globalization.startswith("continuation mu ") and not sol.stages[0][1]
    other = RotorModel(dict(p, **{"solver.steps_per_rev": 36})).solve_periodic()
    assert other.success, other.message
    # with 36 steps the intermediate stages ran on 18 instants, the last on 36 (24 steps: all
    # on 24, since 12 would not resolve the 7 harmonics)
    assert [st[4] for st in other.stages] == [36] + [18] * (len(other.stages) - 2) + [36]
    assert {st[4] for st in sol.stages} == {24}
    psi = np.linspace(0.0, 2.0 * np.pi, 181)
    for name, bound in zip(("flap", "lag") + OBSERVED, (7e-4, 3e-3, 2.5e-3, 5e-3, 1.7e-2)):
        a, b = samples(sol, name, psi), samples(other, name, psi)
        assert np.max(np.abs(a - b)) <= bound * np.ptp(b), name
    assert np.max(np.abs(sol.hub_loads - other.hub_loads)) <= 1e-3 * other.thrust


def test_quasi_static_start_of_a_blade_clamped_at_the_axis():
    # transient_start.py: Newton from the undeformed hingeless blade lacks the centrifugal
    # stiffening and ran away (tip flap 83 m at the first step, |q| ~ 1e18 after 50 iterations);
    # retried from the stretched blade it must reach R(q, 0, 0) = 0 with a deflection of the
    # size of the static coning under the t0 loads (the periodic mean tip flap is 0.53 m)
    from helicosim_rotor.kinematics import HubMotion
    from helicosim_rotor.transient_start import quasi_static_equilibrium
    m = RotorModel(hingeless(**SMALL_MU04))
    env = m.environment(np.asarray(0.0), HubMotion.still(), m._initial_lambda())
    q = quasi_static_equilibrium(m.blade, env, m.nb)
    z = np.zeros_like(q)
    R, _ = m.blade.residual(q, z, z, env)
    assert np.max(np.abs(R / m.blade.residual_scale)) < 1e-9
    tip = m._observables(q, z, z, env)["tip_flap"]
    assert np.all((0.05 < tip) & (tip < 1.5)), tip


@pytest.mark.slow
def test_mu04_answer_agrees_with_the_transient_march_to_periodicity():
    # The rotor's generalized-alpha march (96 steps/rev: with 24 it diverges in the second
    # revolution) from the quasi-static start, 16 revolutions, against the periodic answer on a
    # 36-step grid (by continuation). Both use the same inflow lambda_0: the periodic solution's,
    # fixed in the march (with uniform inflow the march's Pitt-Peters lambda_0 follows the 3/rev
    # thrust, 0.0148-0.0164 at mu 0.3, while the periodic solver's is one constant), so both
    # discretize the same equations. Measured: the march's change over the last revolution
    # 2e-5 of the peak-to-peak (the transient decays by about 2 per rev); its difference to the
    # periodic answer 4.7e-3 (tip flap), 8.6e-3 (tip lag), 1.85e-2 (tip twist) of the
    # peak-to-peak: the time-discretization error of the second-order march at h = 1/96 rev
    # (phase error (omega h)^2 / 12: 9e-3 for the 5/rev content; the 36-step collocation is
    # within 3e-5 of a 72-step one). Bounds: about 2 times the measured differences; a
    # different orbit would differ at order one.
    from helicosim_rotor.kinematics import HubMotion
    per = RotorModel(hingeless(**dict(SMALL_MU04, **{"solver.steps_per_rev": 36})))
    sol = per.solve_periodic()
    assert sol.success, sol.message
    steps = 96
    m = RotorModel(hingeless(**dict(SMALL_MU04, **{"solver.steps_per_rev": steps,
                                                   "flight.inflow.model": "fixed",
                                                   "flight.inflow.ratio": sol.lambda_i})))
    m.start_transient(0.0)
    hub, h = HubMotion.still(), 2.0 * np.pi / (m.omega * steps)
    psi = 2.0 * np.pi * (np.arange(steps) + 1) / steps
    last = None
    for _ in range(16):
        rev = {name: [] for name in OBSERVED}
        for _ in range(steps):
            m.step_transient(m.transient["t"], h, hub)
            out = m.transient_outputs(hub)["observables"]
            for name in OBSERVED:
                rev[name].append(out[name][0])
        prev, last = last, {name: np.array(v) for name, v in rev.items()}
    for name, bound in zip(OBSERVED, TRANSIENT_BOUNDS):
        ref = samples(sol, name, psi)
        assert np.max(np.abs(last[name] - prev[name])) <= 1e-3 * np.ptp(ref), name     # periodic
        assert np.max(np.abs(last[name] - ref)) <= bound * np.ptp(ref), name


TRANSIENT_BOUNDS = (1e-2, 2e-2, 4e-2)


# -- the envelope matrix (slow) ------------------------------------------------------------------
# Every root type (articulated rigid blade, hingeless and soft in-plane elastic blades) at mu 0,
# 0.2 and 0.4, theta0 8 deg and 12 deg with cyclic (theta1c 0.02, theta1s -0.06), on coarse
# discretizations (4 elements, 24 steps/rev; the grid and element corners below): the periodic
# solve converges, whichever path it takes. The 8-66 to 32-element and 128-step cases are in
# bench/bench_envelope.py (minutes each on the 2-core machine).
ROOTS = {"articulated rigid": "forward-rigid", "hingeless": "hingeless-forward", "soft in-plane": "forward"}
PITCH = {"theta0 8": {"flight.theta0": np.radians(8.0)},
         "theta0 12 cyclic": {"flight.theta0": np.radians(12.0), "flight.theta1c": 0.02, "flight.theta1s": -0.06}}
ENVELOPE = [(root, mu, pitch, {}) for root in ROOTS for mu in (0.0, 0.2, 0.4) for pitch in PITCH]
ENVELOPE += [("hingeless", 0.4, "theta0 8", {"rotor.blade.elements": 8}),
             ("hingeless", 0.4, "theta0 12 cyclic", {"solver.steps_per_rev": 18}),
             ("soft in-plane", 0.4, "theta0 12 cyclic", {"solver.steps_per_rev": 48})]


@pytest.mark.slow
@pytest.mark.parametrize("root, mu, pitch, extra", ENVELOPE,
                         ids=[f"{r}-mu{m}-{p}-{'-'.join(f'{k}={v}' for k, v in e.items())}" for r, m, p, e in ENVELOPE])
def test_the_periodic_solve_converges_over_the_envelope(root, mu, pitch, extra):
    p = {k: v for k, v in rotor_parameters(load_scenario(REPO / "scenarios" / f"{ROOTS[root]}.toml")).items()
         if v is not None}
    p.update({"solver.steps_per_rev": 24, "flight.speed": mu * OMEGA_R, "flight.shaft_tilt": 0.0})
    if p.get("rotor.blade.model") == "elastic":
        p["rotor.blade.elements"] = 4
    p.update(PITCH[pitch])
    p.update(extra)
    sol = RotorModel(p).solve_periodic()
    assert sol.success, f"{sol.globalization}: {sol.message}"
    assert np.all(np.isfinite(sol.hub_loads)) and sol.thrust > 0.0
