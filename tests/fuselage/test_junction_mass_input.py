"""The fuselage's time-varying junction mass (junction.mass_input.*, junction.mass_from_input;
docs/interface-inertia.md, forward flight): the rank-6 Woodbury update of the factorized
Newmark step matrix against a dense direct solve, and a march with the mass as an input
against the same march with that mass as the (refactorized) junction.mass.* parameter."""
import numpy as np
import pytest

from fuselage_paths import AIRFRAMES
from helicosim_fuselage import FuselageModel, load_airframe
from helicosim_fuselage.transient import NewmarkIntegrator

OMEGA = 40.42
H = 2 * np.pi / OMEGA / 32


def _spd6(rng, scale):
    a = rng.normal(size=(6, 6))
    return scale * (a @ a.T / 6 + np.eye(6))


def _model(name, base):
    m = FuselageModel(load_airframe(AIRFRAMES / f"{name}.toml"))
    if m.free_free:
        m.set_rotor_period(2 * np.pi / OMEGA)
    m.set_junction_mass(base)
    return m


@pytest.mark.parametrize("name", ["shaft-only", "as350-class"])
@pytest.mark.parametrize("rho_inf", [1.0, 0.3])
def test_woodbury_update_matches_a_dense_solve(name, rho_inf):
    """(A + g1 B D B^T) x = b with A = K + g1 (M + B M0 B^T) + g2 C (+ the rank-r trim and
    modal-damping terms) assembled dense and solved by LAPACK: the update's answer agrees to
    1e-10 relative (measured 3e-16 and 1e-15: rounding, conditions 1e3 and 5e4; without the update
    the answers differ by 0.3 and 0.05, so a wrong
    sign, gain or missing term is O(1))."""
    rng = np.random.default_rng(1)
    base = _spd6(rng, 5.0)
    m = _model(name, base)
    it = NewmarkIntegrator(m, rho_inf)
    D = _spd6(rng, 3.0) - base                 # input minus parameter: indefinite
    D = 0.5 * (D + D.T)
    it.mass_delta = D
    rhs = rng.normal(size=m.n)
    x = it._solve(H, rhs)
    g1, g2 = it._gains(H)
    A = (m.K + g1 * m.inertia() + g2 * m.C).toarray()
    u, s = m.lowrank_terms(None, g2)
    if u is not None:
        A = A + u @ s @ u.T
    A = A + g1 * m.B @ D @ m.B.T
    ref = np.linalg.solve(A, rhs)
    assert np.max(np.abs(x - ref)) <= 1e-10 * np.max(np.abs(ref))


@pytest.mark.parametrize("name", ["shaft-only", "as350-class"])
def test_march_with_mass_input_equals_march_with_that_mass_as_parameter(name):
    """Twenty steps with a constant input mass M1 on a factorized M0 (the Woodbury route) and
    with M1 set as the junction mass itself (refactorized): the same march to 1e-9 of the
    motion (rounding, accumulated over the steps; the physics is identical)."""
    rng = np.random.default_rng(2)
    M0, M1 = _spd6(rng, 4.0), _spd6(rng, 9.0)
    a, b = _model(name, M0), _model(name, M1)
    ia, ib = NewmarkIntegrator(a, 0.3), NewmarkIntegrator(b, 0.3)
    ia.mass_delta = M1 - M0
    f = np.array([300.0, -200.0, 2.0e4, 150.0, -400.0, 3000.0])
    for k in range(20):
        fk = f * (1 + 0.3 * np.sin(3 * OMEGA * k * H))
        ia.step(a.B @ fk, H, start="static", hub=fk)
        ib.step(b.B @ fk, H, start="static", hub=fk)
    ua, ub = a.out_rows @ ia.u, b.out_rows @ ib.u
    assert np.max(np.abs(ua - ub)) <= 1e-9 * np.max(np.abs(ub))
    aa, ab = a.out_rows @ ia.a, b.out_rows @ ib.a
    assert np.max(np.abs(aa - ab)) <= 1e-9 * np.max(np.abs(ab))
