"""Closed-form checks of the mass-spring airframe (issue 2, section 3): frequencies of
1- and 2-DOF systems, the rigid arms of springs, and the harmonic response."""
import numpy as np
import pytest

from helicosim_fuselage import FuselageModel, parse_airframe
from helicosim_fuselage.modal import modal_analysis
from helicosim_fuselage.periodic import PeriodicSolver
from helicosim_fmi import fourier


def one_dof(k=4.0e6, m=100.0, c=500.0, inertia=(1.0, 1.0, 1.0)):
    big = 1e12   # other DOFs clamped by very stiff springs (far above the tested mode)
    return parse_airframe(f"""
[airframe]
junction = "hub"
[nodes]
hub = [0.0, 0.0, 0.0]
[[masses]]
node = "hub"
m = {m}
inertia = {list(inertia)}
[[springs]]
nodes = ["hub", "ground"]
k = [{big}, {big}, {k}, {big}, {big}, {big}]
c = [0.0, 0.0, {c}, 0.0, 0.0, 0.0]
""")


def test_single_dof_frequency():
    k, m = 4.0e6, 100.0
    res = modal_analysis(FuselageModel(one_dof(k, m)))
    # exact: omega = sqrt(k/m); eigensolver round-off only -> 1e-10
    assert res.frequencies[0] == pytest.approx(np.sqrt(k / m), rel=1e-10)
    assert not res.rigid.any()


def test_two_dof_chain_frequencies():
    # ground -k1- m1 -k2- m2 along z: m1 m2 l^2 - (m1 k2 + m2 (k1 + k2)) l + k1 k2 = 0
    m1, m2, k1, k2 = 120.0, 60.0, 5e7, 8.8e8
    # the other DOFs are clamped by stiff springs; LAPACK's absolute eigenvalue error is
    # ~ eps * lambda_max = 2e-16 * 1e11 -> 2e-5, i.e. 1e-10 of the tested 2.8e5
    big = 1e11
    af = parse_airframe(f"""
[airframe]
junction = "b"
[nodes]
a = [0.0, 0.0, -1.0]
b = [0.0, 0.0, 0.0]
[[masses]]
node = "a"
m = {m1}
inertia = [1.0, 1.0, 1.0]
[[masses]]
node = "b"
m = {m2}
inertia = [1.0, 1.0, 1.0]
[[springs]]
nodes = ["a", "ground"]
k = [{big}, {big}, {k1}, {big}, {big}, {big}]
[[springs]]
nodes = ["b", "a"]
k = [{big}, {big}, {k2}, {big}, {big}, {big}]
""")
    res = modal_analysis(FuselageModel(af))
    a, b, c = m1 * m2, -(m1 * k2 + m2 * (k1 + k2)), k1 * k2
    lam = np.sort(np.roots([a, b, c]))
    got = np.sort(res.frequencies**2)[:2]
    np.testing.assert_allclose(got, lam, rtol=1e-9)


def test_spring_rigid_arm_rocking():
    """Mass m (inertia I about y) at height h above a ground spring (k_x, k_ry) acting at
    the origin: u_spring = u - h theta, so V = k_x (u - h theta)^2 / 2 + k_r theta^2 / 2."""
    m, inertia, h, kx, kr = 50.0, 3.0, 0.8, 2e6, 4e5
    big = 1e11   # clamps the other DOFs (see test_two_dof_chain_frequencies for the tolerance)
    af = parse_airframe(f"""
[airframe]
junction = "n"
[nodes]
n = [0.0, 0.0, {h}]
[[masses]]
node = "n"
m = {m}
inertia = [1.0, {inertia}, 1.0]
[[springs]]
nodes = ["n", "ground"]
k = [{kx}, {big}, {big}, {big}, {kr}, {big}]
at = [0.0, 0.0, 0.0]
""")
    res = modal_analysis(FuselageModel(af))
    kk = np.array([[kx, -kx * h], [-kx * h, kx * h * h + kr]])
    mm = np.diag([m, inertia])
    lam = np.sort(np.linalg.eigvals(np.linalg.solve(mm, kk)).real)
    np.testing.assert_allclose(np.sort(res.frequencies**2)[:2], lam, rtol=1e-9)


def test_free_free_pair_has_six_rigid_modes_and_cg():
    # two masses joined by a spring acting off-centre: rotational invariance of the rigid arms
    af = parse_airframe("""
[airframe]
junction = "a"
[nodes]
a = [0.0, 0.0, 0.0]
b = [1.0, 0.5, -0.3]
[[masses]]
node = "a"
m = 10.0
inertia = [1.0, 2.0, 3.0]
[[masses]]
node = "b"
m = 30.0
inertia = [2.0, 1.0, 1.5]
[[springs]]
nodes = ["a", "b"]
k = [1e6, 2e6, 3e6, 1e5, 2e5, 3e5]
at = [0.2, 0.7, 0.4]
""")
    model = FuselageModel(af)
    assert model.free_free
    assert model.total_mass == pytest.approx(40.0, rel=1e-14)
    np.testing.assert_allclose(model.cg, [0.75, 0.375, -0.225], rtol=1e-13)
    res = modal_analysis(model)
    assert res.rigid.sum() == 6
    first_elastic = res.frequencies[~res.rigid][0]
    assert np.all(res.frequencies[res.rigid] <= 1e-6 * first_elastic)
    # rigid-body effective masses carry the total mass in each direction
    np.testing.assert_allclose(res.effective_mass[res.rigid][:, :3].sum(axis=0), 40.0, rtol=1e-10)


def test_harmonic_response_satisfies_the_equation_of_motion():
    """Independent check of the periodic solution: substitute the Fourier series back
    into m x'' + c x' + k x = F(t) at many times (derivatives analytic)."""
    k, m, c = 4.0e6, 100.0, 500.0
    model = FuselageModel(one_dof(k, m, c))
    omega, nh = 40.42, 8
    sol = PeriodicSolver(model, omega, nh)
    rng = np.random.default_rng(1)
    fm = np.zeros(6)
    fc = np.zeros((nh, 6))
    fs = np.zeros((nh, 6))
    fm[2] = 2e4
    fc[:, 2] = rng.normal(size=nh) * 1e3
    fs[:, 2] = rng.normal(size=nh) * 1e3
    loads = fourier.join(fm, fc.T, fs.T)
    disp = sol.solve(loads)
    vel = fourier.derivative(disp, omega, 1)
    acc = fourier.derivative(disp, omega, 2)
    for psi in np.linspace(0, 2 * np.pi, 37):
        x = fourier.evaluate(disp, psi)[2]
        v = fourier.evaluate(vel, psi)[2]
        a = fourier.evaluate(acc, psi)[2]
        f = fourier.evaluate(loads, psi)[2]
        # residual relative to the load amplitude; round-off level
        assert abs(m * a + c * v + k * x - f) <= 1e-9 * np.abs(fc).sum()
    # closed-form amplitude of harmonic 3
    n = 3
    h = 1.0 / (k - (n * omega)**2 * m + 1j * n * omega * c)
    u = h * (fc[n - 1, 2] - 1j * fs[n - 1, 2])
    _, cos, sin = fourier.split(disp)
    assert cos[2, n - 1] == pytest.approx(u.real, rel=1e-12)
    assert sin[2, n - 1] == pytest.approx(-u.imag, rel=1e-12)
