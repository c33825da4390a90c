"""The periodic (harmonic-by-harmonic) answer equals the transient steady state
(issue 2 section 3; issue 4 "Time domain")."""
import numpy as np

from fuselage_paths import AIRFRAMES
from helicosim_fuselage import FuselageModel, load_airframe, parse_airframe
from helicosim_fuselage.periodic import PeriodicSolver
from helicosim_fmi import fourier
from helicosim_fuselage.transient import NewmarkIntegrator

OMEGA = 40.42


def hub_load_series(nh, seed=3):
    rng = np.random.default_rng(seed)
    fm = np.array([300.0, -200.0, 2.0e4, 150.0, -400.0, 3000.0])
    fc = np.zeros((nh, 6))
    fs = np.zeros((nh, 6))
    for n in (1, 3, 6):        # 1/rev and the N_b/rev harmonics of a 3-blade rotor
        fc[n - 1] = rng.normal(size=6) * [800, 800, 1500, 300, 300, 300]
        fs[n - 1] = rng.normal(size=6) * [800, 800, 1500, 300, 300, 300]
    return fourier.join(fm, fc.T, fs.T)     # (6, 2N+1)


def transient_vs_periodic(model, revs, steps_per_rev, nh=6):
    loads = hub_load_series(nh)
    per = PeriodicSolver(model, OMEGA, nh)
    disp = per.solve(loads)
    acc = fourier.derivative(disp, OMEGA, 2)
    mean = disp[:, 0]
    integ = NewmarkIntegrator(model)
    period = 2 * np.pi / OMEGA
    h = period / steps_per_rev
    integ.start(model.B @ fourier.evaluate(loads, 0.0))
    err_u, err_a, amp_u, amp_a = 0.0, 0.0, 0.0, 0.0
    nsteps = revs * steps_per_rev
    for i in range(1, nsteps + 1):
        t = i * h
        integ.step(model.B @ fourier.evaluate(loads, OMEGA * t), h)   # load at the step end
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
        "trim_frequency = 0.1", "trim_frequency = 2.0")
    model = FuselageModel(parse_airframe(text))
    eu, ea = transient_vs_periodic(model, revs=30, steps_per_rev=400)
    # time-step error as in the shaft-only test (modes at 17-30 Hz, 6/rev forcing)
    assert eu < 5e-3 and ea < 5e-3
