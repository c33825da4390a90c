"""The periodic solver on elastic blades (periodic.py, linear_solvers.py, rotor.py): its linear-solver paths,
the one-blade reduction, chord steps, quadratic convergence and determinism.

Every check compares two different numerical paths to the same discrete periodic
solution, so the expected agreement is the Newton tolerance (1e-10 relative on the
correction), not the discretization error: the bounds below (1e-8 of the load or
deflection scale) leave two orders of margin for the conditioning of the system.
"""
from pathlib import Path

import numpy as np
import pytest

from helicosim.scenario import load_scenario, rotor_parameters
from helicosim_rotor import linear_solvers, periodic
from helicosim_rotor.fmi import contract, fourier
from helicosim_rotor.rotor import RotorModel

REPO = Path(__file__).resolve().parents[3]


def scenario_params(name: str, **overrides) -> dict:
    """Rotor FMU parameters of a shipped scenario, as the master passes them, plus overrides
    (keyword a__b__c for key a.b.c)."""
    # unset keys (None) are not passed: the FMU keeps its own "not given" default
    p = {k: v for k, v in rotor_parameters(load_scenario(REPO / "scenarios" / f"{name}.toml")).items()
         if v is not None}
    p.update({k.replace("__", "."): v for k, v in overrides.items()})
    return p


# AS350-class elastic blades in forward flight (mu ~ 0.24, reverse flow, soft lag), coarse
# so that each solve takes about a second
SMALL = {"rotor.blade.elements": 2, "solver.steps_per_rev": 24}
# junction motion with blade-passage harmonics only (3/rev and 6/rev, mean), like the
# master's filtered exchange: 1 mm / 1 mrad amplitudes (accelerations of g order)
JUNCTION = np.zeros((6, 15))
JUNCTION[:, 0] = [1e-3, -2e-3, 5e-3, 1e-3, 2e-3, 0.0]
JUNCTION[:, 3], JUNCTION[:, 7 + 3] = [1e-3, 0.0, 2e-4, 0.0, 1e-3, 0.0], [0.0, 5e-4, 0.0, 1e-3, 0.0, 1e-4]
JUNCTION[:, 6] = [1e-5, 0.0, 0.0, 0.0, 0.0, 2e-5]


def hub_vector(sol):
    return sol.hub_loads.ravel()


def tip_vector(sol):
    q = [contract.BLADE_QUANTITIES.index(n) for n in ("tip_flap", "tip_lag")]
    return sol.blades[:, q].ravel()


def agree(a, b, rel=1e-8):
    scale = max(np.max(np.abs(tip_vector(a))), 1e-300)
    assert np.max(np.abs(tip_vector(a) - tip_vector(b))) <= rel * scale
    assert np.max(np.abs(hub_vector(a) - hub_vector(b))) <= rel * a.thrust


def test_one_blade_reduction_equals_solving_all_blades():
    # With blade-passage junction motion, solving blade 1 and shifting it by 1/N_b rev must give
    # what solving all three blades together gives (the reduction is exact on the grid).
    p = scenario_params("forward", **SMALL)
    full = RotorModel(p)
    full.use_blade_symmetry = False
    a, b = RotorModel(p).solve_periodic(JUNCTION), full.solve_periodic(JUNCTION)
    assert a.success and b.success
    agree(a, b)
    # and the reduction is not used when the motion breaks the blade symmetry (1/rev)
    J1 = JUNCTION.copy()
    J1[0, 1] = 1e-4
    m = RotorModel(p)
    assert m.blade_symmetric(JUNCTION) and not m.blade_symmetric(J1)


@pytest.mark.parametrize("limits", [(0, 10**9), (0, 0)], ids=["dense-preconditioned", "banded"])
def test_krylov_paths_agree_with_the_direct_solve(monkeypatch, limits):
    # The GMRES paths used for large blade systems (dense LU or cyclic-banded harmonic-balance
    # preconditioner) reach the same periodic solution as the direct dense solve.
    p = scenario_params("forward", **SMALL)
    direct = RotorModel(p).solve_periodic(JUNCTION)
    monkeypatch.setattr(linear_solvers, "DIRECT_LIMIT", limits[0])
    monkeypatch.setattr(linear_solvers, "DENSE_LIMIT", limits[1])
    krylov = RotorModel(p).solve_periodic(JUNCTION)
    assert direct.success and krylov.success
    agree(direct, krylov)


def test_banded_preconditioner_is_exact_for_azimuth_independent_coefficients():
    # With constant blocks the harmonic-balance operator is block diagonal: the cyclic-banded
    # preconditioner (and the averaged one) must then invert the collocation operator exactly.
    rng = np.random.default_rng(1)
    nt, n = 12, 5
    pb = periodic.PeriodicProblem(1, nt, n, 40.0, None, None, 1.0)
    A, B, C = (np.broadcast_to(rng.standard_normal((n, n)) + 5 * np.eye(n), (nt, n, n)) for _ in range(3))
    J = pb.blade_jacobian(A, B, C)
    v = rng.standard_normal(nt * n)
    for M in (linear_solvers.banded_preconditioner(pb, A, B, C, 2), linear_solvers.averaged_preconditioner(pb, A, B, C)):
        assert np.max(np.abs(M(J @ v) - v)) < 1e-10 * np.max(np.abs(v))
    # with azimuthal variation up to 2/rev, bandwidth 2 is exact too (the cyclic corners included)
    psi = 2 * np.pi * np.arange(nt) / nt
    A2 = A + np.einsum("t,ij->tij", np.cos(2 * psi), rng.standard_normal((n, n)))
    B2 = B + np.einsum("t,ij->tij", np.sin(psi), rng.standard_normal((n, n)))
    J2 = pb.blade_jacobian(A2, B2, C)
    M = linear_solvers.banded_preconditioner(pb, A2, B2, C, 2)
    assert np.max(np.abs(M(J2 @ v) - v)) < 1e-9 * np.max(np.abs(v))


def test_chord_steps_reach_the_newton_answer():
    # solver.newton_jacobian = "reuse" (chord steps, a linearization kept across solves) and
    # "fresh" (Newton) converge to the same periodic solution, also on a warm re-solve with
    # changed hub motion; the reuse path takes fewer linearizations there.
    p = scenario_params("forward", **SMALL)
    fresh = RotorModel(dict(p, **{"solver.newton_jacobian": "fresh"}))
    reuse = RotorModel(dict(p, **{"solver.newton_jacobian": "reuse"}))
    for J in (np.zeros_like(JUNCTION), JUNCTION):
        a, b = fresh.solve_periodic(J), reuse.solve_periodic(J)
        assert a.success and b.success
        agree(a, b)
    assert b.njev < a.njev


def test_elastic_periodic_newton_converges_quadratically():
    # Quasi-linearization (eq. 31) with the exact element linearization on the elastic blade in
    # forward flight: log(e_{k+1}/e_k) / log(e_k/e_{k-1}) -> 2 (1 would be linear), once in the
    # asymptotic range (corrections below 1e-3: the root angles are ~0.1 rad, the tip
    # deflections ~0.1 m; the first steps, 0.18 to 2e-3, still move the lag and the inflow).
    p = scenario_params("forward", **SMALL, solver__newton_jacobian="fresh")
    sol = RotorModel(p).solve_periodic()
    e = sol.step_history
    assert sol.success and sol.njev == sol.nit
    orders = [np.log(e[k + 1] / e[k]) / np.log(e[k] / e[k - 1]) for k in range(1, len(e) - 1)
              if e[k + 1] > 1e-13 and e[k] < 1e-3]
    assert orders and min(orders) > 1.7, (e, orders)


def test_state_restore_repeats_a_solve_bit_for_bit():
    # FMU rollback: the kept linearization and preconditioners are part of the state, so a
    # solve after set_state repeats the first one exactly (not only to the tolerance).
    p = scenario_params("forward", **SMALL)
    m = RotorModel(p)
    m.solve_periodic()
    state = m.get_state()
    a = m.solve_periodic(JUNCTION)
    m.solve_periodic(2 * JUNCTION)          # moves the warm start and the kept linearization
    m.set_state(state)
    b = m.solve_periodic(JUNCTION)
    assert np.array_equal(hub_vector(a), hub_vector(b)) and np.array_equal(tip_vector(a), tip_vector(b))


def test_periodic_response_converges_with_the_mesh():
    # Mesh refinement of the periodic response (hover, still hub): successive differences of the
    # tip flap deflection (mean and 1/rev) for 4, 8, 16 elements fall at a rate p with
    # d(4,8)/d(8,16) = 2^p. The cubic Hermite bending field gives displacements at O(h^4) for
    # smooth loads; the aerodynamic loads start at the root cutout (1.069 m), inside an element,
    # and that kink limits the rate: measured 3.20 (mean) and 3.27 (1/rev) here, and 2.2-2.4 on the
    # pre-asymptotic 2-4-8 sequence. Required: p > 2.7, well above the first order a
    # consistent-but-wrong element would show.
    vals = []
    for n in (4, 8, 16):
        sol = RotorModel(scenario_params("hover", **{"rotor__blade__elements": n,
                                                     "solver__steps_per_rev": 18})).solve_periodic()
        m, c, s = fourier.split(sol.blade_quantity("tip_flap")[0])
        vals.append(np.array([m, np.hypot(c[0], s[0])]))
    d1, d2 = np.abs(vals[0] - vals[1]), np.abs(vals[1] - vals[2])
    rate = np.log2(d1 / d2)
    assert np.all(rate > 2.7), (vals, rate)


def test_transient_march_stays_on_the_periodic_orbit():
    # Started on the periodic solution (state at psi = 0), generalized-alpha time marching must
    # follow it, with a time-discretization error of second order: over one revolution of forward
    # flight (fixed inflow, so both solve the same equations) the tip flap and lag deflections
    # and the root lag differ from the periodic ones by e(h) ~ h^2 (required ratio for h/2 > 3,
    # 4 in the limit; measured 6.8e-3 -> 1.9e-3 of the response's peak-to-peak variation, 3.6),
    # and by less than 2 % of that variation at 96 steps/rev.
    from helicosim_rotor.kinematics import HubMotion
    fixed = {"flight__inflow__model": "fixed", "flight__inflow__ratio": 0.02}
    p = scenario_params("forward", **SMALL, **fixed, solver__steps_per_rev=48)
    per = RotorModel(p)
    sol = per.solve_periodic()
    q, lam = per._warm
    nt = per.nt
    D = fourier.differentiation_matrix(nt) * per.omega
    qd, qdd = np.einsum("tu,bui->bti", D, q), np.einsum("tu,bui->bti", D @ D, q)
    obs = ("tip_flap", "tip_lag", "lag")
    ref = {o: fourier.evaluate(sol.blade_quantity(o)[0], fourier.grid(nt), 0) for o in obs}
    errs = []
    for steps in (48, 96):
        m = RotorModel(dict(p, **{"solver.steps_per_rev": steps}))
        m.transient = {"t": 0.0, "q": q[:, 0].copy(), "qd": qd[:, 0].copy(), "qdd": qdd[:, 0].copy(),
                       "a": qdd[:, 0].copy(), "lambda0": lam, "rho_inf": 0.9}
        hub, h = HubMotion.still(), 2 * np.pi / (per.omega * steps)
        err = 0.0
        for k in range(steps):
            m.step_transient(k * h, h, hub)
            if (k + 1) % (steps // nt) == 0:
                j = ((k + 1) // (steps // nt)) % nt
                out = m.transient_outputs(hub)["observables"]
                err = max(err, max(abs(out[o][0] - ref[o][j]) / np.ptp(ref[o]) for o in obs))
        errs.append(err)
    assert errs[1] < 0.02 and errs[0] / errs[1] > 3.0, errs


# -- the linear-solver chain (issue 12) --------------------------------------------------------
# The hingeless rotor of scenarios/hingeless-forward.toml (clamped at the axis, first flap
# 1.12/rev, stiff lag) at mu = 0.3, theta0 = 8 deg: the azimuth-averaged preconditioner does not
# reach the Krylov tolerance there, so the chain must go on to its direct stage. Coarse (2
# elements, 24 steps) with the size limits lowered so that the large-system chain is used.
HINGELESS_SMALL = {"rotor.blade.elements": 2, "solver.steps_per_rev": 24}


def test_fallback_chain_ends_in_the_direct_solve_and_agrees_with_dense_lu(monkeypatch):
    import helicosim_rotor.rotor as rotor_module
    p = scenario_params("hingeless-forward", **HINGELESS_SMALL)
    monkeypatch.setattr(linear_solvers, "DIRECT_LIMIT", 0)
    monkeypatch.setattr(linear_solvers, "DENSE_LIMIT", 0)
    chained = RotorModel(p).solve_periodic()
    assert chained.success, chained.message
    assert chained.linear_path[-1] == linear_solvers.CHAIN_SPARSE[-1] == "sparse-lu"
    # the fallback was needed: an earlier stage was tried and did not reach the tolerance
    assert any(stage != "sparse-lu" and not ok for stage, _, ok in chained.linear_log)
    # an independent linear solver: the dense LU of every blade system, directly
    monkeypatch.setattr(rotor_module, "solve_periodic",
                        lambda *a, **k: periodic.solve_periodic(*a, linear_solver="dense", **k))
    dense = RotorModel(p).solve_periodic()
    assert dense.success and dense.linear_path == ("dense",)
    agree(chained, dense)


def test_sparse_factor_inverts_the_collocation_jacobian():
    # The sparse LU (DOF-major, hinge-like DOFs ordered last) is an exact solve of the
    # collocation Jacobian, also for an arrow pattern (DOF 0 coupled to all), and survives
    # pickling (FMU state) with the same answers.
    import pickle
    rng = np.random.default_rng(2)
    nt, n = 10, 9
    pb = periodic.PeriodicProblem(1, nt, n, 40.0, None, None, 1.0)
    band = np.abs(np.subtract.outer(np.arange(n), np.arange(n))) <= 2
    band[0, :] = band[:, 0] = True
    A, B, C = (rng.standard_normal((nt, n, n)) * band + 5 * np.eye(n) for _ in range(3))
    J = pb.blade_jacobian(A, B, C)
    v = rng.standard_normal(nt * n)
    f = linear_solvers.sparse_factor(pb, A, B, C)
    assert np.max(np.abs(f(J @ v) - v)) < 1e-10 * np.max(np.abs(v))
    g = pickle.loads(pickle.dumps(f))
    assert np.array_equal(g(J @ v), f(J @ v))


def test_linear_solver_failure_is_one_line_with_the_traceback_apart(monkeypatch):
    # A singular blade system (zero Jacobian): every stage of the chain fails; the Newton solve
    # returns unsuccessfully with a one-line message naming the stages and the residual, and
    # the traceback only in `debug`.
    monkeypatch.setattr(linear_solvers, "DIRECT_LIMIT", 0)
    monkeypatch.setattr(linear_solvers, "DENSE_LIMIT", 0)
    nt, n = 8, 3

    def residual(q, qd, qdd, lam):
        return np.ones_like(q) + 0 * q, np.zeros(q.shape[:2])

    pb = periodic.PeriodicProblem(1, nt, n, 40.0, residual, None, 1.0)
    res = periodic.solve_periodic(pb, np.zeros((1, nt, n)), 0.0)
    assert not res.success
    assert "\n" not in res.message and "Traceback" not in res.message
    assert "scaled residual 1.000e+00" in res.message
    for stage in linear_solvers.CHAIN_SPARSE:
        assert stage in res.message
    assert "Traceback" in res.debug


@pytest.mark.slow
@pytest.mark.parametrize("elements", [8, 16])
def test_hingeless_rotor_issue_case_agrees_with_dense_lu(monkeypatch, elements):
    # The issue's case itself (8 and 16 elements, 64 steps/rev): the chain converges, and to
    # the dense-LU answer.
    import helicosim_rotor.rotor as rotor_module
    p = scenario_params("hingeless-forward", rotor__blade__elements=elements)
    chained = RotorModel(p).solve_periodic()
    assert chained.success, chained.message
    monkeypatch.setattr(rotor_module, "solve_periodic",
                        lambda *a, **k: periodic.solve_periodic(*a, linear_solver="dense", **k))
    dense = RotorModel(p).solve_periodic()
    assert dense.success
    agree(chained, dense)


def test_blade_jacobian_is_the_collocation_formula_and_factorized_in_place():
    # J[(t, i), (u, j)] = A_t[i, j] delta_tu + B_t[i, j] D1[t, u] + C_t[i, j] D2[t, u], checked
    # entry by entry with plain loops (not the vectorized assembly); Fortran-ordered, so that
    # the dense LU factors it without a copy of its (n_t ndof)^2 entries (linear_solvers.small_pages)
    import scipy.linalg
    rng = np.random.default_rng(3)
    nt, n = 6, 4
    pb = periodic.PeriodicProblem(1, nt, n, 40.0, None, None, 1.0)
    A, B, C = (rng.standard_normal((nt, n, n)) for _ in range(3))
    J = pb.blade_jacobian(A, B, C)
    ref = np.zeros((nt * n, nt * n))
    for t in range(nt):
        for i in range(n):
            for u in range(nt):
                for j in range(n):
                    ref[t * n + i, u * n + j] = ((A[t, i, j] if t == u else 0.0)
                                                 + B[t, i, j] * pb.D1[t, u] + C[t, i, j] * pb.D2[t, u])
    assert np.max(np.abs(J - ref)) <= 1e-14 * np.max(np.abs(ref))
    assert J.flags.f_contiguous
    lu, _ = scipy.linalg.lu_factor(J, overwrite_a=True, check_finite=False)
    assert np.shares_memory(lu, J)


@pytest.mark.parametrize("host_setting", [True, False])
def test_small_pages_restores_the_host_processs_huge_page_hint(host_setting):
    # linear_solvers.small_pages turns numpy's huge-page hint off inside and gives the process
    # back its own setting, also when the block raises
    switch = linear_solvers._SET_MADVISE_HUGEPAGE
    if switch is None:
        pytest.skip("this numpy has no huge-page switch")
    before = switch(host_setting)
    try:
        with linear_solvers.small_pages():
            assert switch(False) is False          # off inside (the call returns the setting)
        assert switch(host_setting) is host_setting
        with pytest.raises(RuntimeError):
            with linear_solvers.small_pages():
                raise RuntimeError("inside")
        assert switch(host_setting) is host_setting
    finally:
        switch(before)
