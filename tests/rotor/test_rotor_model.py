"""Rotor model checks against closed forms and independent calculations (in-process).

The FMU-level checks (modes, rollback, validation) are in test_rotor_fmu.py.
"""
import numpy as np
import pytest

from helicosim_rotor.fmi import contract, fourier
from helicosim_rotor.kinematics import HubMotion
from helicosim_fmi.errors import InputError
from helicosim_rotor.parameters import defaults
from helicosim_rotor.rotor import RotorModel

HOVER = {"flight.theta0": 0.15, "flight.theta1c": 0.2384e-2, "flight.theta1s": -0.3316e-2,
         "flight.theta0_station": 0.75}
FORWARD = {"flight.theta0": 0.1367, "flight.theta1c": -0.0968, "flight.theta1s": 0.013326,
           "flight.theta0_station": 0.75, "flight.speed": 54.7917, "flight.shaft_tilt": 0.169}


def params(*dicts, **kw):
    p = defaults()
    for d in dicts + (kw,):
        p.update(d)
    return p


def linearized_flap(model: RotorModel):
    """(K, C, M) of one blade's flap equation about beta = 0, hub still, by complex step."""
    env = model.environment(np.zeros(1), HubMotion.still((1,)), 0.0)
    z = np.zeros((model.nb, 1, 1), dtype=complex)
    out = []
    for which in range(3):
        args = [z.copy(), z.copy(), z.copy()]
        args[which] += 1e-30j
        R, _ = model.blade.residual(*args, env)
        out.append(np.imag(R[0, 0, 0]) / 1e-30)
    return out


@pytest.mark.parametrize("e_over_R", [0.0, 0.04, 0.1, 0.25])
def test_flap_frequency_with_hinge_offset(e_over_R):
    # Closed form for a uniform rigid blade from the hinge to the tip (Johnson ch. 5):
    # nu_beta^2 = 1 + (3/2) e/(1 - e). In vacuum the linearized flap equation is
    # I_beta beta'' + I_beta nu^2 Omega^2 beta = 0; tolerance 1e-12 because both sides
    # are exact (4-point Gauss integrates the polynomial inertia exactly).
    R = 5.0
    m = RotorModel(params({"rotor.radius": R, "rotor.root.hinge_offset": e_over_R * R,
                             "flight.density": 0.0, "rotor.root_cutout": 0.0}))
    K, C, M = linearized_flap(m)
    nu2 = K / (M * m.omega ** 2)
    assert nu2 == pytest.approx(1.0 + 1.5 * e_over_R / (1.0 - e_over_R), rel=1e-12)
    assert C == pytest.approx(0.0, abs=1e-9 * K)


def test_flap_frequency_with_spring():
    # nu^2 = 1 + 3e/(2(1-e)) + K_beta/(I_beta Omega^2), I_beta = m (R-e)^3/3
    R, e, mpl, k = 5.0, 0.3, 6.0, 2.0e4
    m = RotorModel(params({"rotor.radius": R, "rotor.root.hinge_offset": e, "flight.density": 0.0,
                             "rotor.blade.mass_per_length": mpl, "rotor.root.flap_stiffness": k,
                             "rotor.root_cutout": 0.0}))
    K, _, M = linearized_flap(m)
    I_beta = mpl * (R - e) ** 3 / 3
    expected = 1 + 1.5 * (e / R) / (1 - e / R) + k / (I_beta * m.omega ** 2)
    assert K / (M * m.omega ** 2) == pytest.approx(expected, rel=1e-12)
    assert M == pytest.approx(I_beta, rel=1e-12)


def test_aerodynamic_flap_damping_is_lock_number_over_8():
    # Classical result (Johnson ch. 5): in hover with e = 0 and no cutout, the aerodynamic
    # flap damping is gamma/8 (per rev) with gamma = rho a c R^4 / I_beta, exactly, for
    # the linear lift model (U_P = r beta' contributes a r^3 moment integral).
    R, c, a, rho, mpl = 5.0, 0.3, 6.0, 1.2, 8.0
    m = RotorModel(params({"rotor.radius": R, "rotor.root.hinge_offset": 0.0, "rotor.root_cutout": 0.0,
                             "rotor.blade.chord": c, "rotor.blade.lift_slope": a, "flight.density": rho,
                             "rotor.blade.mass_per_length": mpl, "rotor.blade.cd0": 0.0,
                             "flight.inflow.model": "fixed", "flight.inflow.ratio": 0.0}))
    K, C, M = linearized_flap(m)
    gamma = rho * a * c * R ** 4 / (mpl * R ** 3 / 3)
    assert C / (M * m.omega) == pytest.approx(gamma / 8, rel=1e-10)


def test_periodic_newton_converges_quadratically():
    # Quasi-linearization (eq. 31) with the exact linearization: e_{k+1} ~ C e_k^2.
    # Checked on forward flight, where reverse flow and the momentum inflow make the
    # problem genuinely nonlinear. solver.newton_jacobian = "fresh": a new linearization at
    # every iterate (the default "reuse" takes chord steps once the residual falls fast).
    m = RotorModel(params(FORWARD, {"solver.newton_jacobian": "fresh"}))
    sol = m.solve_periodic()
    e = sol.step_history
    assert sol.success and len(e) >= 3
    # every step once in the asymptotic range must at least square the error ratio:
    # log(e_{k+1}) / log(e_k) -> 2 for quadratic convergence (1 for linear)
    orders = [np.log(e[k + 1] / e[k]) / np.log(e[k] / e[k - 1]) for k in range(1, len(e) - 1)
              if e[k + 1] > 1e-14]
    assert orders and min(orders) > 1.7, (e, orders)


def test_hub_loads_filter_to_multiples_of_blade_count():
    # With identical blades and the hub still, the fixed-frame hub loads contain only
    # multiples of N_b per rev. Required: every other harmonic below 1e-8 of the thrust.
    for nb in (3, 4):
        m = RotorModel(params(FORWARD, {"rotor.blades": nb, "solver.harmonics": 2 * nb + 1}))
        sol = m.solve_periodic()
        T = sol.thrust
        for name, (mean, cos, sin) in zip(contract.HUB_LOADS, map(fourier.split, sol.hub_loads)):
            for n in range(1, m.N + 1):
                if n % nb:
                    assert abs(cos[n - 1]) < 1e-8 * T and abs(sin[n - 1]) < 1e-8 * T, (nb, name, n)
        # and the N_b/rev vibratory loads are really there (not trivially zero)
        _, cos, sin = fourier.split(sol.hub_load("Fz"))
        assert np.hypot(cos[nb - 1], sin[nb - 1]) > 1e-4 * T


def test_reverse_flow_gives_finite_loads():
    # mu = 0.5: a large reverse-flow circle on the retreating side; loads must stay finite
    # and of the order of the thrust (no sign blow-up).
    p = params(FORWARD, {"flight.speed": 0.5 * 40.42 * 5.345, "flight.shaft_tilt": 0.0,
                             "flight.theta1s": -0.05, "flight.theta1c": 0.0})
    model = RotorModel(p)
    sol = model.solve_periodic()
    assert sol.success
    assert sol.hub_loads.shape == (6, 2 * model.N + 1)
    assert np.all(np.isfinite(sol.hub_loads))
    assert 0 < sol.thrust < 1e5
    assert np.max(np.abs(sol.hub_samples[:, :3])) < 2 * abs(sol.thrust) + 1e4


def test_complex_step_tangent_matches_finite_differences():
    # The Newton blocks come from complex-step differentiation; check them against
    # central finite differences of the residual (rel. 1e-6: FD truncation ~h^2).
    m = RotorModel(params(FORWARD))
    t = np.linspace(0, 2 * np.pi / m.omega, 7)
    hub = HubMotion(*(np.full((7, 3), v) for v in (1e-3, 2e-3, 0.01, 0.02, 0.3, 0.5)))
    env = m.environment(t, hub, 0.05)
    rng = np.random.default_rng(1)
    q, qd, qdd = (rng.normal(scale=s, size=(m.nb, 7, 1)) for s in (0.05, 2.0, 80.0))
    for which, h in ((0, 1e-6), (1, 1e-4), (2, 1e-3)):
        args = [q.astype(complex), qd.astype(complex), qdd.astype(complex)]
        args[which] = args[which] + 1e-30j
        cs = np.imag(m.blade.residual(*args, env)[0]) / 1e-30
        plus = [q.copy(), qd.copy(), qdd.copy()]
        minus = [q.copy(), qd.copy(), qdd.copy()]
        plus[which] = plus[which] + h
        minus[which] = minus[which] - h
        fd = (m.blade.residual(*plus, env)[0] - m.blade.residual(*minus, env)[0]) / (2 * h)
        assert np.allclose(cs, fd, rtol=1e-6, atol=1e-6 * np.max(np.abs(cs)))


def test_fourier_helpers_round_trip():
    rng = np.random.default_rng(0)
    N, nt = 5, 24
    mean, cos, sin = rng.normal(), rng.normal(size=N), rng.normal(size=N)
    coeffs = fourier.join(mean, cos, sin)
    psi = fourier.grid(nt)
    x = fourier.evaluate(coeffs, psi)
    m2, c2, s2 = fourier.split(fourier.from_samples(x, N))
    assert np.allclose([m2], [mean]) and np.allclose(c2, cos) and np.allclose(s2, sin)
    # derivatives: spectral differentiation of the samples equals the analytic derivative
    D = fourier.differentiation_matrix(nt)
    assert np.allclose(D @ x, fourier.evaluate(coeffs, psi, 1))
    assert np.allclose(D @ D @ x, fourier.evaluate(coeffs, psi, 2))


def test_vacuum_rotor_has_no_thrust_and_no_inflow():
    p = params(HOVER, {"flight.density": 0.0})
    sol = RotorModel(p).solve_periodic()
    assert sol.success and sol.thrust == 0.0 and sol.lambda_i == 0.0


@pytest.mark.parametrize("key,value", [("rotor.radius", 0.0), ("rotor.radius", -1.0), ("rotor.omega", 0.0),
                                       ("rotor.blade.mass_per_length", 0.0), ("rotor.blades", 0),
                                       ("flight.density", -1.0), ("rotor.root.hinge_offset", 6.0),
                                       ("flight.theta0", float("nan")), ("rotor.root.locked", "flap,twist"),
                                       ("flight.inflow.model", "vortex")])
def test_bad_parameters_name_the_parameter(key, value):
    with pytest.raises(InputError) as exc:
        RotorModel(params({key: value}))
    assert key in str(exc.value)


def test_krylov_and_dense_linear_solves_agree(monkeypatch):
    # The matrix-free GMRES path (used for finite-element blades) must give the same
    # Newton iterates as the dense LU path, up to the inexact-Newton forcing (the Krylov
    # tolerance is 1e-2 of the residual, capped at 1e-4: the early corrections agree to
    # about that, the late ones closely) and the same converged response to round-off.
    import helicosim_rotor.rotor as rotor_module
    from helicosim_rotor import periodic
    out = {}
    for method in ("dense", "gmres"):
        monkeypatch.setattr(rotor_module, "solve_periodic",
                            lambda *a, _m=method, **k: periodic.solve_periodic(*a, linear_solver=_m, **k))
        out[method] = RotorModel(params(FORWARD)).solve_periodic()
    d, g = out["dense"], out["gmres"]
    assert abs(d.nit - g.nit) <= 1
    n = min(d.nit, g.nit) - 1
    assert np.allclose(d.step_history[:n], g.step_history[:n], rtol=1e-2)
    assert np.max(np.abs(d.hub_samples - g.hub_samples)) < 1e-9 * d.thrust
