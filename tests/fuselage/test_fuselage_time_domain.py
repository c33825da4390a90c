"""The periodic (harmonic-by-harmonic) answer equals the transient steady state
(issue 2 section 3; issue 4 "Time domain")."""
import numpy as np
import pytest

from fuselage_paths import AIRFRAMES
from helicosim_fuselage import FuselageModel, load_airframe, parse_airframe
from helicosim_fuselage.periodic import PeriodicSolver
from helicosim_fmi import fourier
from helicosim_fuselage.transient import NewmarkIntegrator

OMEGA = 40.42


MEAN = (300.0, -200.0, 2.0e4, 150.0, -400.0, 3000.0)


def hub_load_series(nh, seed=3, mean=MEAN):
    rng = np.random.default_rng(seed)
    fm = np.array(mean, dtype=float)
    fc = np.zeros((nh, 6))
    fs = np.zeros((nh, 6))
    for n in (1, 3, 6):        # 1/rev and the N_b/rev harmonics of a 3-blade rotor
        fc[n - 1] = rng.normal(size=6) * [800, 800, 1500, 300, 300, 300]
        fs[n - 1] = rng.normal(size=6) * [800, 800, 1500, 300, 300, 300]
    return fourier.join(fm, fc.T, fs.T)     # (6, 2N+1)


def transient_vs_periodic(model, revs, steps_per_rev, nh=6, rho_inf=1.0, start="rest", mean=MEAN):
    loads = hub_load_series(nh, mean=mean)
    per = PeriodicSolver(model, OMEGA, nh)
    disp = per.solve(loads)
    acc = fourier.derivative(disp, OMEGA, 2)
    mean = disp[:, 0]
    integ = NewmarkIntegrator(model, rho_inf)
    period = 2 * np.pi / OMEGA
    h = period / steps_per_rev
    f0 = model.B @ fourier.evaluate(loads, 0.0)
    integ.start_static(f0) if start == "static" else integ.start(f0)
    err_u, err_a, amp_u, amp_a = 0.0, 0.0, 0.0, 0.0
    nsteps = revs * steps_per_rev
    for i in range(1, nsteps + 1):
        t = i * h
        fl = fourier.evaluate(loads, OMEGA * t)
        integ.step(model.B @ fl, h, hub=fl)                        # load at the step end
        if i > nsteps - steps_per_rev:                             # last revolution
            psi = OMEGA * t
            u_p = fourier.evaluate(disp, psi)
            a_p = fourier.evaluate(acc, psi)
            u_t = model.out_rows @ integ.u
            a_t = model.out_rows @ integ.a
            err_u = max(err_u, np.abs(u_t - u_p).max())
            err_a = max(err_a, np.abs(a_t - a_p).max())
            amp_u = max(amp_u, np.abs(u_p - mean).max())
            amp_a = max(amp_a, np.abs(a_p).max())
    return err_u / amp_u, err_a / amp_a


def test_shaft_only_periodic_equals_transient_steady_state():
    model = FuselageModel(load_airframe(AIRFRAMES / "shaft-only.toml"))
    # Newmark average acceleration warps frequencies by (w h)^2 / 12: at 6/rev with 400
    # steps/rev, w h = 0.094 -> 7e-4; the response sensitivity near the 26.8 Hz mode
    # is < 3, so the steady state agrees within ~2e-3 of the oscillation amplitude.
    # 26 revolutions = 4 s: the slowest decay rate is zeta w = 2.8 1/s -> e^-11 = 2e-5.
    eu, ea = transient_vs_periodic(model, revs=26, steps_per_rev=400)
    assert eu < 3e-3 and ea < 3e-3
    # and the error is the time-step error: it drops ~4x when h is halved
    eu2, ea2 = transient_vs_periodic(model, revs=26, steps_per_rev=800)
    assert eu2 < eu / 3 and ea2 < ea / 3


FREE_PAIR = """
[airframe]
junction = "a"
trim_frequency = {trim}
[nodes]
a = [0.0, 0.0, 0.0]
b = [1.0, 0.5, -0.3]
[[masses]]
node = "a"
m = 60.0
inertia = [2.0, 2.0, 3.0]
[[masses]]
node = "b"
m = 300.0
inertia = [50.0, 80.0, 60.0]
[[springs]]
nodes = ["a", "b"]
k = [1e7, 2e7, 3e7, 1e6, 2e6, 3e6]
at = [0.2, 0.1, -0.1]
[damping]
model = "rayleigh"
alpha = 2.0
beta = 2e-4
"""


def test_free_free_periodic_equals_transient_steady_state():
    """Free-free: the zero harmonic is inertia relief in both solutions, and the rigid-body
    modes move under the harmonics (with the slow trim controller of model.py in both).
    A fast trim (2 Hz) only to let the transient settle in a short test: the equality
    holds for any trim frequency."""
    model = FuselageModel(parse_airframe(FREE_PAIR.format(trim=2.0)))
    assert model.free_free
    # tolerance as in the shaft-only test; the trim poles decay as t^2 exp(-12.6 t):
    # 20 revolutions = 3.1 s -> 1e-15
    eu, ea = transient_vs_periodic(model, revs=20, steps_per_rev=400)
    assert eu < 3e-3 and ea < 3e-3


def test_inertia_relief_mean():
    """Zero harmonic on a free-free airframe: K u = F - M R R^T F with R^T M u = 0.
    Check the two defining properties directly (not through the solver's algebra)."""
    model = FuselageModel(parse_airframe(FREE_PAIR.format(trim=0.1)))
    f = model.B @ np.array([100.0, -50.0, 2e4, 10.0, 300.0, -20.0])
    u = model.static(f)
    m, k, r = model.M, model.K, model.R
    # u carries no rigid-body motion (mean axes) ...
    assert np.abs(r.T @ (m @ u)).max() <= 1e-12 * np.abs(r.T @ (m @ np.abs(u))).max() + 1e-300
    # ... and the structure carries the load minus the d'Alembert (rigid-body) inertia
    resid = k @ u - (f - m @ r @ (r.T @ f))
    assert np.abs(resid).max() <= 1e-9 * np.abs(f).max()
    # the elastic junction deflection is a real (non-zero) answer
    assert np.abs(model.out_rows[:6] @ u).max() > 0


def test_as350_periodic_equals_transient_steady_state():
    """The free-free as350-class airframe with modal damping (2 %, 60 modes) and the trim
    controller: the periodic answer is the transient steady state. trim_frequency raised
    to 2 Hz so the transient settles in a short run (the equality holds for any value).
    Slowest decay: zeta w_1 = 0.02 x 107.8 = 2.2 1/s; 30 revolutions = 4.7 s -> e^-10."""
    text = (AIRFRAMES / "as350-class.toml").read_text().replace(
        "trim_frequency = 0.3", "trim_frequency = 2.0")
    model = FuselageModel(parse_airframe(text))
    eu, ea = transient_vs_periodic(model, revs=30, steps_per_rev=400)
    # time-step error as in the shaft-only test (modes at 17-30 Hz, 6/rev forcing)
    assert eu < 5e-3 and ea < 5e-3


def test_generalized_alpha_converges_to_the_periodic_answer_at_second_order():
    # transient.rho_inf < 1 (generalized-alpha, numerical damping of the step-to-step
    # oscillation of stiff DOFs) against the periodic solver (harmonic balance, another
    # method): the last revolution's error falls as h^2 (observed order between 1.8 and
    # 2.2 from 100 to 200 steps/rev; the scheme is second order), and at 200 steps/rev it
    # is below 5e-2 of the oscillation amplitude (measured 5.8e-3 displacement, 2.6e-2
    # acceleration: the numerical damping adds to the error constant of the average-
    # acceleration scheme, whose 400 steps/rev give 3e-3 above). 26 revolutions as above.
    model = FuselageModel(load_airframe(AIRFRAMES / "shaft-only.toml"))
    e100 = transient_vs_periodic(model, revs=26, steps_per_rev=100, rho_inf=0.3)
    e200 = transient_vs_periodic(model, revs=26, steps_per_rev=200, rho_inf=0.3)
    for a, b in zip(e100, e200):
        assert 1.8 < np.log2(a / b) < 2.2, (e100, e200)
    assert max(e200) < 5e-2, e200


def test_generalized_alpha_with_rho_1_is_the_average_acceleration_scheme():
    # rho_inf = 1 gives alpha_m = alpha_f = 1/2, gamma = 1/2, beta = 1/4: the generalized-alpha
    # step (_step_alpha) and the Newmark step give the same march (round-off)
    model = FuselageModel(load_airframe(AIRFRAMES / "as350-class.toml"))
    loads = hub_load_series(6)
    a, b = NewmarkIntegrator(model), NewmarkIntegrator(model)
    h = 2 * np.pi / OMEGA / 64
    for i in range(1, 40):
        f = model.B @ fourier.evaluate(loads, OMEGA * i * h)
        a.step(f, h)
        b.step(f, h) if i == 1 else b._step_alpha(f, h)
    scale = np.max(np.abs(a.u))
    assert np.max(np.abs(a.u - b.u)) < 1e-9 * scale and np.max(np.abs(a.a - b.a)) < 1e-9 * np.max(np.abs(a.a))


def test_static_start_holds_a_constant_load():
    # transient.start = "static": under a constant hub load the march stays at the static
    # deflection. Grounded (shaft-only): u = K^-1 f, checked against the closed form of the
    # two springs in series (mast 8.8e8 N/m, MGB mounts 5e7 N/m) for Fz; free-free
    # (as350-class): the inertia-relief deflection, and the rigid-body coordinates stay 0
    # (the trim integral balances the mean load: no drift), to round-off over 2 revolutions
    f6 = np.array([300.0, -200.0, 2.4e4, 150.0, -400.0, -8300.0])
    for name in ("shaft-only.toml", "as350-class.toml"):
        model = FuselageModel(load_airframe(AIRFRAMES / name))
        integ = NewmarkIntegrator(model, 0.3)
        f = model.B @ f6
        h = 2 * np.pi / OMEGA / 64
        u0 = model.static(f)
        for _ in range(128):
            integ.step(f, h, start="static")
        assert np.max(np.abs(integ.u - u0)) < 1e-9 * np.max(np.abs(u0)), name
        assert np.max(np.abs(model.out_rows @ integ.a)) < 1e-6, name
        if model.free_free:
            assert np.max(np.abs(model.R.T @ (model.M @ integ.u))) < 1e-9 * np.max(np.abs(u0))
        else:
            dz = (model.out_rows @ integ.u)[2]
            assert abs(dz - 2.4e4 * (1 / 8.8e8 + 1 / 5.0e7)) < 1e-6 * abs(dz), dz


# --------------------------------------------------------------------------------------
# The trim controller on the revolution average (model.py): out of every rotor harmonic


def _windowed(text):
    model = FuselageModel(parse_airframe(text))
    model.set_rotor_period(2 * np.pi / OMEGA)        # as the FMU does from its omega
    return model


def test_revolution_average_leaves_every_harmonic_free_free():
    """With the revolution average the periodic receptance at n Omega is the free airframe's
    own, (K - w^2 M + i w C_total)^-1, without any controller term: checked against a dense
    direct solve of the assembled matrices (another method than the sparse LU + Woodbury
    update of the model), and the same for two trim frequencies 35x apart. Tolerance 1e-9:
    round-off of the two solves on a condition number of about 1e5."""
    text = (AIRFRAMES / "as350-class.toml").read_text()
    slow = _windowed(text.replace("trim_frequency = 0.3", "trim_frequency = 0.01"))
    fast = _windowed(text)
    m = fast
    U, d = m.damping_lowrank()
    for n in (1, 3, 6):
        w = n * OMEGA
        assert m.trim_transfer(w) is None
        a = (m.K - w**2 * m.inertia() + 1j * w * m.C).toarray() + 1j * w * (U * d) @ U.T
        want = m.out_rows.toarray() @ np.linalg.solve(a, m.B.toarray() if hasattr(m.B, "toarray") else m.B)
        got = m.receptance(w)
        scale = np.abs(want).max()
        assert np.abs(got - want).max() <= 1e-9 * scale
        assert np.abs(slow.receptance(w) - got).max() <= 1e-12 * scale
    # between the harmonics the controller is there, and it is the averaged one
    w = 1.5 * OMEGA
    kp, kd, ki = m.trim_gains
    T = 2 * np.pi / OMEGA
    assert m.trim_transfer(w) == pytest.approx((kp + 1j * w * kd + ki / (1j * w))
                                               * (1 - np.exp(-1j * w * T)) / (1j * w * T), rel=1e-14)


def test_windowed_trim_transient_settles_on_the_free_free_periodic_answer():
    """The as350-class airframe with the averaged controller and the preload's load
    stiffness (model.load_stiffness, from the revolution-averaged input in the transient and
    the mean coefficient in the periodic solver): the transient's steady state is the
    periodic answer (harmonics free-free, mean inertia relief). The controller at 0.7 Hz
    instead of the shipped 0.3 Hz (the periodic answer does not depend on it) so that the
    transient settles in a short test: with the load stiffness below as a real stiffness of
    this test system (the loads do not turn with the hub), the integral action at 0.3 Hz has
    a pole at k_i / (k_p + K / I) = 0.23 1/s. Settling at 0.7 Hz: the controller's poles decay
    at about 3-4 1/s with the average's lag, the airframe's slowest mode at
    2.2 1/s (zeta w_1); 40 revolutions = 6.2 s -> e^-13. Started in static equilibrium with
    the first load (the FMU's default start): from rest the mean load would push the free
    body metres away before the integral catches up. Tolerance as the as350 test above (the
    average-acceleration scheme's (w h)^2 / 12). The loads here do not turn with the hub as
    a rotor's do, so the load stiffness is a real stiffness of this test system (on the light
    free pair above its moment part makes the rigid body flutter: not used here)."""
    model = _windowed((AIRFRAMES / "as350-class.toml").read_text().replace(
        "trim_frequency = 0.3", "trim_frequency = 0.7"))
    # the mean load along the line from the hub to the CG, as a hover thrust (no moment about
    # the CG, so the load stiffness is symmetric here)
    r = model.junction_arm
    mean = np.r_[2.0e4 * r / np.linalg.norm(r), 0.0, 0.0, 0.0]
    eu, ea = transient_vs_periodic(model, revs=40, steps_per_rev=400, start="static", mean=mean)
    assert eu < 5e-3 and ea < 5e-3


def test_windowed_trim_state_round_trips():
    """get_state / set_state carry the controller's history: a march restored mid-way repeats
    the same steps bitwise."""
    model = _windowed(FREE_PAIR.format(trim=0.3))
    loads = hub_load_series(6)
    h = 2 * np.pi / OMEGA / 32
    it = NewmarkIntegrator(model, 0.3)
    for i in range(40):
        it.step(model.B @ fourier.evaluate(loads, OMEGA * i * h), h, start="static")
    saved = it.get_state()
    ref = []
    for i in range(40, 60):
        it.step(model.B @ fourier.evaluate(loads, OMEGA * i * h), h)
        ref.append(it.u.copy())
    it.set_state(saved)
    for k, i in enumerate(range(40, 60)):
        it.step(model.B @ fourier.evaluate(loads, OMEGA * i * h), h)
        np.testing.assert_array_equal(it.u, ref[k])


def test_load_stiffness_cancels_the_follower_moment_of_a_rigid_rotation():
    """model.load_stiffness against the exact rigid rotation. A rotor's mean hub load F0, M0
    turns with the hub (the rotor FMU's derivative: dF/dtheta = theta x F0, dM/dtheta =
    theta x M0, measured on scenarios/hover-rigid.toml: dFx/dry = +Fz, dMy/drx = -Mz); the
    aircraft balances it with forces fixed in space and moments that turn with the body, so a
    rigid rotation theta about the CG changes the net moment about the CG by nothing:
    (R r) x (R F0) + R M0 - R M_cg = 0 exactly. The linear airframe sees the turned load at the
    undeformed hub, r x (theta x F0) + theta x M0, and its load stiffness must take exactly
    that away. Checked with cross products (not the matrix formula) for a forward-flight-like
    load, through the model's own rigid-body vectors and dual basis (generalized force of
    f = -D K D^T u on u = r rho is -K rho). Round-off tolerance."""
    model = _windowed((AIRFRAMES / "as350-class.toml").read_text())
    f0 = np.array([-850.0, 320.0, 2.39e4])
    m0 = np.array([410.0, -650.0, -8300.0])
    k = model.load_stiffness(np.r_[f0, m0])
    r = model.junction_arm
    for j in range(3):
        th = np.eye(3)[j]
        follower = np.cross(r, np.cross(th, f0)) + np.cross(th, m0)
        np.testing.assert_allclose(k[3:, 3 + j], follower, rtol=1e-12, atol=1e-9 * np.abs(f0).max())
    assert not k[:3].any() and not k[:, :3].any()      # forces: the tilt is physical, kept
    # through the FE matrices: u = rigid rotation about the CG
    rv = model._rigid_vectors(model.cg)[model.dof_ids]
    D = model.rigid_dual
    for j in range(3, 6):
        u = rv[:, j] * 1e-3
        f = -(D @ (k @ (D.T @ u)))
        np.testing.assert_allclose(rv.T @ f, -k[:, j] * 1e-3, rtol=1e-9, atol=1e-9 * np.abs(k).max() * 1e-3)
    # hover: the moment h T of the tilted thrust about the CG (h the hub's height above it)
    kh = model.load_stiffness(np.array([0, 0, 2.39e4, 0, 0, 0]))
    assert kh[3, 3] == pytest.approx(2.39e4 * r[2], rel=1e-12) and r[2] == pytest.approx(1.775, abs=1e-3)
    # grounded airframes and models without a rotor period: none
    assert FuselageModel(load_airframe(AIRFRAMES / "shaft-only.toml")).load_stiffness(np.r_[f0, m0]) is None
    assert FuselageModel(load_airframe(AIRFRAMES / "as350-class.toml")).load_stiffness(np.r_[f0, m0]) is None
