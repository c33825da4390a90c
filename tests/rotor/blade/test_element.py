"""Element-level checks: shape functions, tangents against finite differences, complex-step safety."""
import numpy as np

from helicosim_rotor.blade.hinge_chain import RootGeometry, point_kinematics, root_kinematics, section_kinematics
from helicosim_rotor.blade.section import BladeSections
from helicosim_rotor.blade.shape import interpolation_matrices, shape_functions
from helicosim_rotor.blade.strain_energy import elastic_forces
from helicosim_rotor.blade.structure import BladeStructure, FrameMotion, RootConfig
from helicosim_rotor.complex_step import elementwise_jacobian


def test_shape_functions_interpolate_nodes():
    # Lagrange sets: N_i(s_j) = delta_ij at their nodes (exact arithmetic, tolerance round-off)
    su = np.array([-1, -1 / 3, 1 / 3, 1])
    Nu = shape_functions(su)[0]
    np.testing.assert_allclose(Nu, np.eye(4), atol=1e-14)
    sp = np.array([-1, 0, 1])
    np.testing.assert_allclose(shape_functions(sp)[2], np.eye(3), atol=1e-14)
    # Hermite: values and d/ds slopes at the ends (slope columns are per le, dx/ds = le/2)
    _, _, _, _, H, dH, _ = shape_functions(np.array([-1.0, 1.0]))
    np.testing.assert_allclose(H, [[1, 0, 0, 0], [0, 0, 1, 0]], atol=1e-14)
    np.testing.assert_allclose(dH * 2, [[0, 1, 0, 0], [0, 0, 0, 1]], atol=1e-14)


def test_shape_function_derivatives_match_fd():
    s = np.linspace(-0.9, 0.9, 7)
    h = 1e-6
    f0, f1 = shape_functions(s - h), shape_functions(s + h)
    Nu, dNu, Nphi, dNphi, H, dH, d2H = shape_functions(s)
    for val, der in ((0, 1), (2, 3), (4, 5), (5, 6)):
        np.testing.assert_allclose((f1[val] - f0[val]) / (2 * h), shape_functions(s)[der], atol=1e-8)


def test_polynomial_reproduction():
    """Cubic u, quadratic phi and cubic v, w are reproduced exactly by the interpolation."""
    le = np.array([0.7])
    s = np.linspace(-1, 1, 5)
    Nk, B = interpolation_matrices(s, le)
    x0 = 0.3
    X = lambda ss: x0 + le[0] * (1 + ss) / 2  # noqa: E731
    u = lambda x: 1 + 2 * x - x**2 + 0.5 * x**3  # noqa: E731
    du = lambda x: 2 - 2 * x + 1.5 * x**2  # noqa: E731
    v = lambda x: 0.1 - x + 3 * x**3  # noqa: E731
    dv = lambda x: -1 + 9 * x**2  # noqa: E731
    d2v = lambda x: 18 * x  # noqa: E731
    ph = lambda x: 2 - x + 4 * x**2  # noqa: E731
    q = np.zeros(18)
    xa, xb = X(-1.0), X(1.0)
    q[[0, 12, 13, 6]] = u(np.array([xa, X(-1 / 3), X(1 / 3), xb]))
    q[[1, 2, 7, 8]] = [v(xa), dv(xa), v(xb), dv(xb)]
    q[[3, 4, 9, 10]] = [v(xa), dv(xa), v(xb), dv(xb)]
    q[[5, 14, 11]] = [ph(xa), ph(X(0.0)), ph(xb)]
    loc = Nk[0] @ q
    fld = B[0] @ q
    x = X(s)
    np.testing.assert_allclose(loc[:, 0], u(x), atol=1e-12)
    np.testing.assert_allclose(loc[:, 1], v(x), atol=1e-12)
    np.testing.assert_allclose(loc[:, 3], dv(x), atol=1e-12)
    np.testing.assert_allclose(loc[:, 5], ph(x), atol=1e-12)
    np.testing.assert_allclose(fld[:, 0], du(x), atol=1e-12)
    np.testing.assert_allclose(fld[:, 3], d2v(x), atol=1e-11)
    np.testing.assert_allclose(fld[:, 4], d2v(x), atol=1e-11)


def general_blade(elements=3):
    """Twisted, non-uniform blade with offsets, all root DOFs free, offset hinges, precone, presweep."""
    rows = [dict(r=0.3, mass_per_length=9.0, EI_flap=2e4, EI_lag=3e5, GJ=1.5e4, EA=2e7, km1=0.01, km2=0.08,
                 cg_offset=0.02, cg_offset_normal=0.004, tc_offset=-0.01, tc_offset_normal=0.002, chord=0.35,
                 twist=0.05),
            dict(r=5.0, mass_per_length=6.0, EI_flap=1e4, EI_lag=2e5, GJ=1e4, EA=1.5e7, km1=0.008, km2=0.07,
                 cg_offset=0.01, tc_offset=0.005, chord=0.3, twist=-0.15)]
    sec = BladeSections.table(rows, radius=5.0)
    geom = RootGeometry(b0=0.15, d0=0.05, a0=0.04, s0=0.06, precone=0.03, presweep=0.02)
    root = RootConfig(geometry=geom, locked=(), stiffness=(1e3, 2e3, 5e3), damping=(10.0, 20.0, 30.0))
    return BladeStructure(sec, 5.0, root, elements=elements)


def random_state(b, rng, amp=0.05):
    q = amp * rng.standard_normal(b.ndof)
    qd = 3 * amp * rng.standard_normal(b.ndof)
    qdd = 30 * amp * rng.standard_normal(b.ndof)
    return q, qd, qdd


def frame():
    return FrameMotion(omega=np.array([0.3, -0.2, 40.0]), alpha=np.array([1.5, -2.0, 0.7]),
                       acc=np.array([0.5, -1.0, 9.81]))


def test_elastic_tangent_matches_fd():
    """Analytic K^E (eq. 7) against central differences of Q^E.

    Central differences with h = 1e-6 have truncation error ~ h^2 |Q'''| and
    round-off ~ eps |Q| / h; relative agreement of 1e-6 of the matrix norm is
    well above both and far below any missing term (which would be O(1))."""
    rng = np.random.default_rng(1)
    b = general_blade()
    q, _, _ = random_state(b, rng, 0.1)
    qe = b.gather(q)
    _, K = elastic_forces(qe, b.B, b.wdet, b.sec)
    h = 1e-6
    Kfd = np.zeros_like(K)
    for j in range(18):
        dq = np.zeros(18)
        dq[j] = h
        Qp, _ = elastic_forces(qe + dq, b.B, b.wdet, b.sec, tangent=False)
        Qm, _ = elastic_forces(qe - dq, b.B, b.wdet, b.sec, tangent=False)
        Kfd[..., j] = (Qp - Qm) / (2 * h)
    scale = np.max(np.abs(K))
    assert np.max(np.abs(K - Kfd)) < 1e-6 * scale
    np.testing.assert_allclose(K, np.swapaxes(K, -1, -2), atol=1e-9 * scale)   # eq. 7: K_ij = K_ji
    # complex-step of the elastic force agrees with the analytic tangent (complex-safety)
    Kcs = elementwise_jacobian(lambda z: elastic_forces(z, b.B, b.wdet, b.sec, tangent=False)[0], qe)
    assert np.max(np.abs(K - Kcs)) < 1e-10 * scale


def test_global_tangents_match_fd():
    """K, C, M of the assembled blade (elastic + inertial + non-inertial + root springs)
    against central differences of the residual. Tolerance: 1e-6 of the matrix norm
    plus the round-off bound of central differences, 100 eps max|R| / h (the residual
    holds large, cancelling elastic and centrifugal terms). R is quadratic in qd and
    linear in qdd, so central differences are exact there for any step: C and M use
    h = 1e-2, which shrinks the round-off bound to ~1e-9 of their norms."""
    rng = np.random.default_rng(2)
    b = general_blade()
    q, qd, qdd = random_state(b, rng)
    fr = frame()
    K, C, M = b.tangents(q, qd, qdd, fr)
    Rmax = np.max(np.abs(b.residual(q, qd, qdd, fr, pitch_control=0.1)))
    for X, which, h in ((K, 0, 1e-6), (C, 1, 1e-2), (M, 2, 1e-2)):
        Xfd = np.zeros_like(X)
        for j in range(b.ndof):
            args_p = [q.copy(), qd.copy(), qdd.copy()]
            args_m = [q.copy(), qd.copy(), qdd.copy()]
            args_p[which][j] += h
            args_m[which][j] -= h
            Xfd[:, j] = (b.residual(*args_p, fr, pitch_control=0.1) - b.residual(*args_m, fr, pitch_control=0.1)) / (2 * h)
        tol = 1e-6 * np.max(np.abs(X)) + 100 * np.finfo(float).eps * Rmax / h
        assert np.max(np.abs(X - Xfd)) < tol, (which, np.max(np.abs(X - Xfd)), tol)


def test_residual_batched_and_complex():
    """Residual over a sample shape (blades x instants), complex input accepted."""
    rng = np.random.default_rng(3)
    b = general_blade(2)
    S = (3, 4)
    q = 0.05 * rng.standard_normal(S + (b.ndof,))
    om = np.broadcast_to([0.0, 0.0, 40.0], S + (3,))
    fr = FrameMotion(om)
    R = b.residual(q, 0 * q, 0 * q, fr)
    assert R.shape == S + (b.ndof,)
    np.testing.assert_allclose(R[1, 2], b.residual(q[1, 2], 0 * q[1, 2], 0 * q[1, 2], FrameMotion(om[1, 2])),
                               rtol=1e-12, atol=1e-9)
    Rc = b.residual(q + 1e-30j, 0 * q, 0 * q, fr)
    assert np.iscomplexobj(Rc)


def test_kinematics_fast_path_against_generic_jets_and_fd():
    """The sample-level hinge chain + point-level section kinematics (used everywhere) against
    (a) the generic all-point Taylor-jet implementation point_kinematics (same jets, other code
    path: agreement to round-off, 1e-12), and (b) central differences of the positions for the
    derivative vectors J (h = 1e-6: truncation ~1e-12, tolerance 1e-8)."""
    rng = np.random.default_rng(7)
    geom = RootGeometry(b0=0.2, d0=0.1, a0=0.05, s0=0.3, precone=0.04, presweep=-0.03)
    shape = (4, 2, 3)                       # samples x elements x points
    ev = 0.1 * rng.standard_normal(shape + (6,))
    ed = rng.standard_normal(shape + (6,))
    edd = 10 * rng.standard_normal(shape + (6,))
    rv = 0.2 * rng.standard_normal((4, 3))
    rd = rng.standard_normal((4, 3))
    rdd = 10 * rng.standard_normal((4, 3))
    x = rng.uniform(0, 4, shape[1:])
    th = rng.uniform(-0.3, 0.3, shape[1:])
    root = root_kinematics(rv, rd, rdd, geom)
    r0, ee, ex, J0, Je, Jx = section_kinematics(ev, ed, edd, x, th, root)
    bc = lambda a: np.broadcast_to(a[:, None, None, :], shape + (3,))  # noqa: E731
    sv = np.concatenate([ev, bc(rv)], -1)
    sd = np.concatenate([ed, bc(rd)], -1)
    sdd = np.concatenate([edd, bc(rdd)], -1)
    g0, ge, gx = point_kinematics(sv, sd, sdd, x, th, geom)
    for a, b in ((r0, g0), (ee, ge), (ex, gx)):
        for k in range(3):
            np.testing.assert_allclose(a[k], b[k], rtol=0, atol=1e-12 * (1 + np.max(np.abs(b[k]))))
    h = 1e-6
    for a in range(9):
        dp, dm = sv.copy(), sv.copy()
        dp[..., a] += h
        dm[..., a] -= h
        fp = point_kinematics(dp, 0 * sd, 0 * sd, x, th, geom)
        fm = point_kinematics(dm, 0 * sd, 0 * sd, x, th, geom)
        for J, i in ((J0, 0), (Je, 1), (Jx, 2)):
            np.testing.assert_allclose(J[..., a, :], (fp[i][0] - fm[i][0]) / (2 * h), atol=1e-8)
