"""The derivative of the rotor's periodic map, d(hub loads)/d(junction motion)
(helicosim_rotor.hub_sensitivity, the rotor FMU's fmi2GetDirectionalDerivative).

Checked against an independent path: central differences of fully converged periodic
solves (RotorModel.solve_periodic at x +- h s, each a nonlinear Newton solve to the
rotor's tolerance), not against the linearization the derivative uses.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from helicosim.scenario import load_scenario, rotor_parameters
from helicosim_fmi import contract, fourier
from helicosim_rotor.parameters import validate
from helicosim_rotor.rotor import RotorModel

REPO = Path(__file__).resolve().parents[2]


def model(path, overrides=()):
    s = load_scenario(REPO / path, list(overrides), purpose="run")
    return RotorModel(validate({k: v for k, v in rotor_parameters(s).items() if v is not None}))


def passage_seeds(m, rng, k):
    mask = fourier.blade_passage_mask(m.N, m.nb)
    return rng.normal(size=(k, 6, 2 * m.N + 1)) * mask


def solve_difference(m, x0, seed, h):
    state = m.get_state()
    out = []
    for s in (1.0, -1.0):
        m.set_state(state)
        sol = m.solve_periodic(x0 + s * h * seed)
        assert sol.success, sol.message
        out.append(sol.hub_loads)
    m.set_state(state)
    m.solve_periodic(x0)
    return (out[0] - out[1]) / (2 * h)


CASES = [
    # rigid blades, hover and forward flight; the elastic blade small (4 elements, 24 steps)
    ("scenarios/hover-rigid.toml", [], 1e-5),
    ("scenarios/forward-rigid.toml", [], 1e-5),
    ("scenarios/hover.toml", ["rotor.blade.elements=4", "solver.steps_per_rev=24", "solver.harmonics=7"], 1e-4),
]


@pytest.mark.parametrize("path, overrides, tol", CASES)
def test_sensitivity_matches_differences_of_converged_solves(path, overrides, tol):
    # tolerance: the derivative's own forward differences (step 1e-6 m or rad) are O(h)
    # accurate, measured 4e-8 .. 4e-5 of the scale; the reference's central differences of
    # solves converged to 1e-13 are O(h^2) with h = 1e-5 (~1e-9); 1e-5 (rigid), 1e-4 (elastic:
    # its larger Krylov tolerance, 1e-6, and the GMRES path) bound both
    m = model(path, ["solver.newton_tolerance=1e-13", *overrides])
    rng = np.random.default_rng(11)
    x0 = passage_seeds(m, rng, 1)[0] * 1e-3
    assert m.solve_periodic(x0).success
    seeds = passage_seeds(m, rng, 2)
    J = m.hub_load_sensitivity(seeds)
    for s, d in zip(seeds, J):
        ref = solve_difference(m, x0, s, 1e-5)
        scale = np.max(np.abs(ref))
        assert np.max(np.abs(d - ref)) <= tol * scale


def test_batched_seeds_equal_single_seeds_and_zero_seed_is_zero():
    m = model("scenarios/forward-rigid.toml")
    m.solve_periodic(None)
    seeds = passage_seeds(m, np.random.default_rng(2), 5)
    seeds[3] = 0.0
    batch = m.hub_load_sensitivity(seeds)
    for s, b in zip(seeds, batch):
        np.testing.assert_allclose(m.hub_load_sensitivity(s), b, rtol=1e-12, atol=1e-9 * np.abs(batch).max())
    assert np.all(batch[3] == 0.0)


def test_non_passage_seed_after_a_one_blade_solve():
    # a 1/rev heave breaks the blades' symmetry: the derivative takes every blade (an all-blade
    # solve of the same solution), checked against differences of converged solves (which
    # solve every blade themselves); the model's state is left as it was
    m = model("scenarios/hover-rigid.toml", ["solver.newton_tolerance=1e-13"])
    x0 = np.zeros((6, 2 * m.N + 1))
    m.solve_periodic(x0)
    assert m._sensitivity.solved_blades == 1
    warm = m._warm[0].copy()
    seed = np.zeros_like(x0)
    seed[2, 1], seed[3, m.N + 2] = 1.0, 0.3          # 1/rev heave, 2/rev roll
    d = m.hub_load_sensitivity(seed)
    np.testing.assert_array_equal(m._warm[0], warm)
    ref = solve_difference(m, x0, seed, 1e-5)
    assert np.max(np.abs(d - ref)) <= 1e-5 * np.max(np.abs(ref))


def test_no_solution_no_derivative():
    m = model("scenarios/hover-rigid.toml")
    with pytest.raises(RuntimeError, match="periodic"):
        m.hub_load_sensitivity(np.zeros((6, 2 * m.N + 1)))


def test_fmu_directional_derivative_equals_the_model(rotor_fmu):
    # through FMI (the native loader's fmi2GetDirectionalDerivative, fmpy): the same numbers
    # as the model in this process, to round-off; modelDescription declares it
    from helicosim.fmu import Fmu
    from helicosim.periodic_fmus import RotorPeriodic
    from helicosim.receptance import active_index
    n, nb, omega = 7, 3, 40.42
    # every control stated: the FMU's own start values are the hover's, the schema's 0
    params = {"mode": "periodic", "rotor.blade.model": "rigid", "solver.harmonics": n, "rotor.blades": nb,
              "flight.theta0": 0.12, "flight.theta1c": 0.0, "flight.theta1s": 0.0,
              "flight.theta0_station": 0.75}
    with Fmu(rotor_fmu, role="rotor") as r:
        assert r.provides_directional_derivative
        r.set_parameters(params)
        r.initialize(0.0)
        rot = RotorPeriodic(r, n, nb, omega)
        rot.step(np.zeros((6, 2 * n + 1)))
        idx = active_index(n, fourier.blade_passage_mask(n, nb))
        J_fmi = rot.jacobian(idx)
        # a seed outside the blade-passage harmonics (1/rev x) is answered too
        vr = r.variables
        hub_vrs = [vr[nm].valueReference for nm in contract.hub_slot_names(n)]
        d_1rev = r.directional_derivative(hub_vrs, [vr[contract.junction_slot_names(n)[1]].valueReference], [1.0])
        # a known that is not a junction.periodic.* input: one-line fmi2Error
        from helicosim.errors import FmuError
        with pytest.raises(FmuError, match="only junction.periodic"):
            r.directional_derivative(hub_vrs[:1], [vr["flight.theta0"].valueReference], [1.0])
    m = RotorModel(validate({**{k: v for k, v in params.items() if k != "mode"}}))
    m.solve_periodic(np.zeros((6, 2 * n + 1)))
    seeds = np.zeros((idx.size, 6 * (2 * n + 1)))
    seeds[np.arange(idx.size), idx] = 1.0
    J_model = m.hub_load_sensitivity(seeds.reshape(-1, 6, 2 * n + 1)).reshape(idx.size, -1)[:, idx].T
    np.testing.assert_allclose(J_fmi, J_model, rtol=1e-10, atol=1e-10 * np.abs(J_model).max())
    e = np.zeros((6, 2 * n + 1))
    e[0, 1] = 1.0
    d_model = m.hub_load_sensitivity(e).ravel()
    np.testing.assert_allclose(d_1rev, d_model, rtol=1e-10, atol=1e-10 * np.abs(d_model).max())
