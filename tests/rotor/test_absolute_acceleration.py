"""Absolute blade accelerations (tip_/mid_ flap|lag _acc_abs, docs/fmi-interface.md) against
numerical differentiation of the inertial position.

With the hub still, the inertial position of the observation point is X(t) = E(psi) r1(t)
(E: R1 -> R0, r1 the point's position in the rotating frame R1 from the point chain of
eq. 8). Its acceleration in R1 components is E^T d^2X/dt^2. The model computes it from the
rates of the chain plus the frame terms (Coriolis, centripetal: inertia._absolute); here it
is taken from positions only, by an 8th-order central difference in time over a prescribed
smooth motion of every degree of freedom. Tolerance 1e-8 of the centripetal scale
Omega^2 L: the difference formula's truncation error with h = 2 pi / (Omega 2000) is
~1e-20 relative (8th order), round-off (positions ~5 m, eps / h^2) ~1e-11 of the scale
(measured 3e-12 to 2e-11); the accelerations themselves are 2e-3 to 6e-2 of the scale."""
from __future__ import annotations

import numpy as np

from helicosim_rotor.blade.hinge_chain import point_kinematics
from helicosim_rotor.kinematics import HubMotion
from helicosim_rotor.parameters import KEYS
from helicosim_rotor.rotor import RotorModel
from helicosim.scenario import load_scenario

from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
C8 = np.array([1 / 280, -4 / 105, 1 / 5, -4 / 5, 0.0, 4 / 5, -1 / 5, 4 / 105, -1 / 280])   # d/dt
D8 = np.array([-1 / 560, 8 / 315, -1 / 5, 8 / 5, -205 / 72, 8 / 5, -1 / 5, 8 / 315, -1 / 560])  # d2/dt2


def test_absolute_acceleration_is_the_second_derivative_of_the_inertial_position():
    sc = load_scenario(ROOT / "scenarios" / "forward.toml", ["configuration=rigid-hub"])
    m = RotorModel({k.path: sc[k.path] for k in KEYS})
    b, st = m.blade, m.blade.st
    Om = m.omega
    rng = np.random.default_rng(1)
    n = b.ndof
    amp, ph = 0.02 * rng.standard_normal(n), rng.uniform(0, 2 * np.pi, n)
    q0 = 0.01 * rng.standard_normal(n)

    def motion(t):   # q, q', q'' of a smooth 1/rev + 2/rev motion, shape t.shape + (n,)
        a = Om * t[..., None]
        q = q0 + amp * np.sin(a + ph) + 0.5 * amp * np.cos(2 * a + ph)
        qd = Om * (amp * np.cos(a + ph) - amp * np.sin(2 * a + ph))
        qdd = -Om ** 2 * (amp * np.sin(a + ph) + 2 * amp * np.cos(2 * a + ph))
        return q, qd, qdd

    t0 = np.array([0.013, 0.07, 0.111])
    h = 2 * np.pi / Om / 2000
    tt = t0[:, None] + h * np.arange(-4, 5)[None, :]           # (3, 9) stencil times
    env = m.environment(tt, HubMotion.still(), 0.0, blades=1)
    q, qd, qdd = motion(tt[None])
    obs = b.observables(q, qd, qdd, env)
    E = env.frame.E                                            # (1, 3, 9, 3, 3), R1 -> R0
    for k, where in enumerate(("tip", "mid")):
        qf, qdf, qddf = (np.real(a) for a in b.expand(q, qd, qdd, env))
        jets = [np.einsum("ai,...i->...a", b.obs_N[k], st.gather(a)[..., b.obs_el[k], :])
                for a in (qf, qdf, qddf)]
        r0 = point_kinematics(*jets, b.obs_x[k], b.obs_theta[k], st.root.geometry)[0]
        r1, r1_rate = r0[0], r0[1]                             # (1, 3, 9, 3) in R1
        X = np.einsum("...ij,...j->...i", E, r1)               # inertial position
        acc = np.einsum("s,...sj->...j", D8, X) / h ** 2       # at the stencil centres
        acc_R1 = np.einsum("...ji,...j->...i", E[..., 4, :, :], acc)
        scale = Om ** 2 * st.length
        # the chain's own rate agrees with the differenced R1 positions too
        vel = np.einsum("s,...sj->...j", C8, r1) / h
        assert np.allclose(vel, r1_rate[..., 4, :], rtol=0, atol=1e-7 * Om * st.length)
        for axis, name in ((2, "flap"), (1, "lag")):
            model = obs[f"{where}_{name}_acc_abs"][..., 4]
            assert np.allclose(model, acc_R1[..., axis], rtol=0, atol=1e-8 * scale), (where, name)
        # and they differ from the relative accelerations by far more than the tolerance
        assert np.abs(obs[f"{where}_lag_acc_abs"][..., 4] - obs[f"{where}_lag_acc"][..., 4]).max() > 1e-3 * scale
