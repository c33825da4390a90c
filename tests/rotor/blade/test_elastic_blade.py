"""The elastic blade inside the lead's rotor solvers (BladeModel interface)."""
import numpy as np
import pytest

from helicosim_rotor.fmi import fourier
from helicosim_rotor.kinematics import HubMotion
from helicosim_rotor.rotor import RotorModel

BASE = {"rotor.blades": 1, "rotor.radius": 5.0, "rotor.omega": 40.0, "rotor.root_cutout": 0.0,
        "rotor.root.hinge_offset": 0.25, "rotor.root.locked": "lag,pitch", "rotor.blade.chord": 0.35,
        "rotor.blade.twist": -0.1, "rotor.blade.lift_slope": 5.73, "rotor.blade.cd0": 0.0,
        "rotor.blade.mass_per_length": 7.0, "flight.theta0": 0.1, "flight.theta1c": 0.01,
        "flight.theta1s": -0.02, "flight.speed": 30.0, "flight.shaft_tilt": 0.05, "flight.density": 1.2,
        "flight.inflow.model": "fixed", "flight.inflow.ratio": 0.04, "flight.theta0_station": 0.75,
        "solver.harmonics": 4, "solver.steps_per_rev": 16}
STIFF = {"rotor.blade.model": "elastic", "rotor.blade.EI_flap": 1e9, "rotor.blade.EI_lag": 1e10,
         "rotor.blade.GJ": 1e9, "rotor.blade.EA": 1e11, "rotor.blade.elements": 2}


def test_stiff_elastic_blade_reproduces_rigid_flapping():
    """Articulated (flap free, lag and pitch locked) stiff elastic blade against the rigid blade
    in forward flight (mu = 0.15), both through the same periodic solver.

    Tolerance 0.5 % (issue 3) on beta0, beta1c, beta1s. Expected differences: blade
    flexibility ~1e-6 (first elastic flap mode ~ 2e4 rad/s vs 40 rad/s), and the
    quadrature of the aerodynamic integrand, whose |U_T| kink at the reverse-flow edge
    limits both models' Gauss rules (measured 4e-5 with 40 points per element against
    200 rigid points; measured here, 6 points per element against the rigid blade's 24:
    beta0 1.4e-5, beta1c 1.7e-4, beta1s 4e-5, thrust 2.4e-4)."""
    rig = RotorModel(dict(BASE, **{"rotor.blade.model": "rigid"})).solve_periodic()
    ela = RotorModel(dict(BASE, **STIFF)).solve_periodic()
    assert rig.success and ela.success
    br, be = (fourier.split(s.blade_quantity("flap")[0]) for s in (rig, ela))
    for k, (x, y) in enumerate(((br[0], be[0]), (br[1][0], be[1][0]), (br[2][0], be[2][0]))):
        assert y == pytest.approx(x, rel=5e-3), k
    # hub loads: thrust from the two models agree to the same order
    assert ela.thrust == pytest.approx(rig.thrust, rel=5e-3)


def test_jacobians_match_complex_step_of_residual():
    """ElasticBlade.jacobians (element-level complex step) against the per-DOF complex step of
    the residual the periodic solver would otherwise take: both exact to round-off, so they
    must agree to ~1e-12 relative. Free lag and pitch, offsets, Drees inflow, moving hub."""
    p = dict(dict(BASE, **STIFF), **{"rotor.blade.EI_flap": 1e5, "rotor.blade.EI_lag": 1e6, "rotor.blade.GJ": 1e5,
                               "rotor.blade.EA": 1e8, "rotor.root.locked": "", "rotor.root.lag_stiffness": 1e5,
                               "rotor.root.pitch_stiffness": 1e4, "rotor.blade.km2": 0.08,
                               "rotor.blade.cg_offset": 0.01, "rotor.blades": 2, "flight.inflow.model": "drees",
                               "rotor.blade.aero_points": 3, "solver.steps_per_rev": 8, "solver.harmonics": 3})
    m = RotorModel(p)
    b = m.blade
    psi = fourier.grid(m.nt)
    hub = HubMotion(*(0.01 * np.random.default_rng(k).standard_normal((m.nt, 3)) for k in range(6)))
    env = m.environment(psi / m.omega, hub, 0.05)
    rng = np.random.default_rng(0)
    q = 0.01 * rng.standard_normal((2, m.nt, b.ndof))
    qd, qdd = 0.1 * rng.standard_normal(q.shape), rng.standard_normal(q.shape)
    blocks, tblocks, dR, dT = b.jacobians(q, qd, qdd, env)
    for which in range(3):
        J = np.zeros(q.shape + (b.ndof,))
        T = np.zeros(q.shape)
        for j in range(b.ndof):
            args = [q.astype(complex), qd.astype(complex), qdd.astype(complex)]
            args[which][..., j] += 1e-30j
            R, th = b.residual(*args, env)
            J[..., :, j] = R.imag / 1e-30
            T[..., j] = th.imag / 1e-30
        assert np.max(np.abs(blocks[which] - J)) <= 1e-12 * np.max(np.abs(J))
        assert np.max(np.abs(tblocks[which] - T)) <= 1e-12 * max(np.max(np.abs(T)), 1e-300)
    env.lambda0 = 0.05 + 1e-30j
    R, th = b.residual(q, qd, qdd, env)
    assert np.max(np.abs(dR - R.imag / 1e-30)) <= 1e-12 * np.max(np.abs(R.imag / 1e-30))


def test_vacuum_hover_is_steady_state():
    """In vacuum with a still hub the periodic solution is the steady stretched state
    (no harmonics), and its observables are constant."""
    p = dict(dict(BASE, **STIFF), **{"flight.density": 0.0, "flight.speed": 0.0, "flight.theta1c": 0.0,
                               "flight.theta1s": 0.0, "rotor.blade.EI_flap": 1e5, "rotor.blade.EI_lag": 1e6,
                               "rotor.blade.GJ": 1e5, "rotor.blade.EA": 1e8})
    sol = RotorModel(p).solve_periodic()
    assert sol.success
    for name in ("flap", "tip_flap", "tip_lag"):
        mean, c, s = fourier.split(sol.blade_quantity(name)[0])
        assert np.max(np.abs(c)) + np.max(np.abs(s)) < 1e-10 * max(abs(mean), 1e-3)


def test_hub_loads_vacuum_centrifugal():
    """Hub loads of one blade in vacuum at its steady state: the radial pull on the hub equals
    the centrifugal force of the stretched blade, int m Omega^2 (a + x + u) dx, with u the
    model's own stretch at the nodes (its effect is ~1e-4 here), and no other load
    component (tolerance 1e-9 relative: both sides integrate the same polynomial exactly)."""
    p = dict(dict(BASE, **STIFF), **{"flight.density": 0.0, "rotor.blade.EA": 1e8, "rotor.blade.EI_flap": 1e5,
                                     "rotor.blade.EI_lag": 1e6, "rotor.blade.GJ": 1e5, "flight.theta0": 0.0,
                                     "flight.theta1c": 0.0, "flight.theta1s": 0.0, "rotor.blade.twist": 0.0,
                                     "flight.speed": 0.0})
    m = RotorModel(p)
    b = m.blade
    env = m.environment(np.zeros(1), HubMotion.still((1,)), 0.0)
    q = b.initial_guess(env)
    z = np.zeros_like(q)
    L = b.loads(q, z, z, env)
    st = b.st
    qf, _, _ = b.expand(q, z, z, env)
    # u at the Gauss points from the element interpolation (the u rows of Nk)
    u_g = np.einsum("egi,...ei->...eg", st.Nk[:, :, 0, :], st.gather(qf))
    ref = np.sum(st.wdet * 7.0 * 40.0**2 * (st.r_g + u_g), axis=(-2, -1))
    assert L.force[0, 0, 0] == pytest.approx(ref[0, 0], rel=1e-9)
    assert np.max(np.abs(L.force[0, 0, 1:])) < 1e-9 * ref[0, 0]
    assert np.max(np.abs(L.moment[0, 0])) < 1e-9 * ref[0, 0] * 5.0


def test_hub_moment_about_free_hinges_equals_hinge_residual():
    """Consistency of the hub loads with the equations: with the flap and lag hinges at the hub
    centre and no hinge springs, the blade's root-DOF residual is the hub moment about the hinge
    axis, R_beta = y . M_hub and R_zeta = z_2 . M_hub (z_2 = (-sin beta, 0, cos beta), the lag axis
    after flapping), for ANY state: both are the virtual work of the same inertial and aerodynamic
    forces under a rigid rotation of the blade about that axis. Checked at a random deformed,
    moving state in forward flight with a moving hub; the pitch-axis moment M_x (zero circulatory
    part about the quarter chord) is switched off by zero pitch rates. Tolerance 1e-9 relative:
    the same Gauss sums, different algebra."""
    p = dict(dict(BASE, **STIFF), **{"rotor.root.hinge_offset": 0.0, "rotor.root.attachment_offset": 0.4,
                                     "rotor.root.locked": "pitch", "rotor.blade.EI_flap": 1e5,
                                     "rotor.blade.EI_lag": 1e6, "rotor.blade.GJ": 1e5, "rotor.blade.EA": 1e8,
                                     "rotor.blade.km2": 0.08, "rotor.blade.km1": 0.01, "rotor.blade.cg_offset": 0.02,
                                     "flight.theta1c": 0.0, "flight.theta1s": 0.0, "rotor.blade.cd0": 0.01,
                                     "rotor.blade.elements": 3})
    m = RotorModel(p)
    b = m.blade
    rng = np.random.default_rng(5)
    S = 6
    hub = HubMotion(*(0.02 * rng.standard_normal((S, 3)) for _ in range(6)))
    env = m.environment(rng.uniform(0, 0.2, S), hub, 0.05)
    q = 0.02 * rng.standard_normal((1, S, b.ndof))
    qd = 0.3 * rng.standard_normal(q.shape)
    qdd = 3.0 * rng.standard_normal(q.shape)
    phi = [i for i, n in enumerate(b.dof_names) if n.startswith("phi")]
    qd[..., phi] = 0.0                       # no pitch rate: M_x = 0
    R, _ = b.residual(q, qd, qdd, env)
    M = b.loads(q, qd, qdd, env).moment
    beta = q[..., 0]
    z2 = np.stack([-np.sin(beta), 0 * beta, np.cos(beta)], -1)
    scale = np.max(np.abs(M))
    np.testing.assert_allclose(R[..., 0], M[..., 1], atol=1e-9 * scale)
    np.testing.assert_allclose(R[..., 1], np.sum(z2 * M, -1), atol=1e-9 * scale)
