"""Independent check of the rigid rotor's hub loads and flap equation under hub motion.

The model writes each blade point's absolute acceleration in its rotating frame R1
with the transport terms of Xiong & Yu eq. (16) and Appendix E (a_h + w_a x r +
w x (w x r) + 2 w x r_dot + r_ddot) and integrates the free-body balance. This test
does NOT use that decomposition (nor any of the model's kinematics helpers): it
builds the INERTIAL position of every blade point in R0 (R0 treated as inertial),

    X_k(s, t) = d(t) + R_h(t) Rz(psi_k(t)) r(s, beta_k(t)),
    r = (e + s cos beta, 0, s sin beta),  psi_k = Omega t + 2 pi k / N_b,

with R_h(t) the Rodrigues matrix of the rotation vector phi(t) n about a FIXED unit
axis n (then the hub angular velocity is exactly phi_dot n, which is what the model
assumes, so the comparison is exact and not only first order), and differentiates X
twice in time NUMERICALLY (complex "pi/4" step, below). Then, with Gauss quadrature
over the blade span s in [0, R - e] (uniform mass per length m):

    per-blade hub force   F_k = - int m X_ddot ds                      (R0)
    moment about the hub  M_k = - int m (X - d) x X_ddot ds            (R0, moving hub centre)
    flap equation         R_k = int m X_ddot . dX/dbeta ds + K_beta beta + C_beta beta_dot

(vacuum: flight.density = 0, no gravity). dX/dbeta is taken by a classical complex step
on beta. The model is compared per blade in R1 (blade.loads, rotated with THIS file's
frame, not the model's), summed over blades in R0 (_loads_R0) and for the residual.

Second derivative by the complex pi/4 step (Lai & Crassidis 2008): with w = exp(i pi/4),
w^2 = i, w^4 = -1, w^6 = -i,

    Im[f(t + h w) + f(t - h w)] / h^2 = f'' - f^(6) h^4 / 360 + O(h^8),

because the odd Taylor terms cancel and the even ones of order 0 and 4 are real. The
truncation error relative to f'' is ~ (nu h)^4 / 360 for a signal of top frequency nu;
the round-off is not the eps/h^2 of a real central difference but ~ eps |f'| / (h |f''|)
~ eps / (nu h) (only the first-order imaginary parts cancel). With Omega h = 1e-3 and
nu <= ~6 Omega here: truncation <= 6^4 * 1e-12 / 360 ~ 4e-12, round-off ~ 2e-13 on X_ddot.
Measured (combined 4-blade case, Omega h = 1e-3, 4e-3, 1e-2, 3e-2): blade-force error
1.5e-12, 1.0e-11, 4.1e-10, 3.3e-8, i.e. the h^4 law above Omega h ~ 4e-3 and a round-off
floor of ~1e-12 below (the floor is a little above the X_ddot estimate because the
moment r x a cancels the large centripetal part). test_differentiator_accuracy checks
the differentiator against analytic second derivatives and against a halved step.

Tolerance of the load and residual comparisons: RTOL = 1e-10 of the per-blade scale of
each quantity (max over blades and instants of |F_k|, |M_k|, and of the largest term of
R_k). That is ~25x the differentiation error bound above plus round-off of the model's
and the reference's quadrature (~1e-15 relative, both rules are exact for the
degree <= 2 polynomials in s). A per-blade scale is used for the rotor sums too because
the sums cancel between blades (e.g. in-plane force with the hub still), which would
make a relative error of the sum meaningless; the per-blade comparisons in R1 are the
stringent ones. test_hub_motion_is_not_negligible guarantees that every hub-motion term
exercised here changes the loads by many orders of magnitude more than the tolerance
(a 1e-6 relative perturbation of hub.rot_rate, rot_acc, acc or rot gives errors of
5e-10 .. 1e-6, all detected). In vacuum the loads do not depend on hub.disp and hub.vel
(translation invariance; vel enters only the airflow), so those two inputs are not
exercised here; the frame check compares env.frame.E with this file's R_h Rz(psi_k).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pytest

from helicosim_rotor.kinematics import HubMotion
from helicosim_rotor.parameters import defaults
from helicosim_rotor.rotor import RotorModel

OMEGA = 40.0
RADIUS = 5.0
MPL = 7.5
H_T = 1e-3 / OMEGA            # time step of the complex pi/4 differentiator (see module doc)
W45 = np.exp(0.25j * np.pi)
RTOL = 1e-10
# instants: generic, not multiples of the blade passage
TIMES = np.array([0.0, 0.0123, 0.0377, 0.061, 0.0999, 0.1418, 0.2025])


# -- prescribed analytic signals ---------------------------------------------------------
@dataclass
class Signal:
    """f(t) = mean + sum_j a_j cos(nu_j t + p_j) + b_j sin(nu_j t + p_j); a_j, b_j scalars or (3,).

    value() accepts complex t (the numerical differentiator needs it); d1, d2 are the exact
    derivatives, used only as the model's inputs (vel, acc, qd, qdd) and to check the
    differentiator.
    """
    mean: object
    terms: list = field(default_factory=list)     # (nu, a, b, phase)

    def _sum(self, t, order):
        t = np.asarray(t)
        mean = np.asarray(self.mean, dtype=float)
        vec = mean.ndim == 1
        tt = t[..., None] if vec else t
        out = (mean * np.ones_like(tt)) if order == 0 else np.zeros_like(tt) * mean
        for nu, a, b, ph in self.terms:
            a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
            c, s = np.cos(nu * tt + ph), np.sin(nu * tt + ph)
            if order == 0:
                out = out + a * c + b * s
            elif order == 1:
                out = out + nu * (-a * s + b * c)
            else:
                out = out - nu ** 2 * (a * c + b * s)
        return out

    def value(self, t):
        return self._sum(t, 0)

    def d1(self, t):
        return self._sum(t, 1)

    def d2(self, t):
        return self._sum(t, 2)


def skew3(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def rot_about_axis(phi, n):
    """exp(phi [n]x) = I + sin(phi) N + (1 - cos phi) N^2 (n unit): analytic in complex phi."""
    N = skew3(n)
    phi = np.asarray(phi)[..., None, None]
    return np.eye(3) + np.sin(phi) * N + (1.0 - np.cos(phi)) * (N @ N)


def rot_z(psi):
    c, s = np.cos(psi), np.sin(psi)
    z, o = np.zeros_like(psi), np.ones_like(psi)
    return np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2)


@dataclass
class Case:
    name: str
    blades: int
    hinge: float
    disp: Signal                       # hub-centre displacement d(t), R0 [m]
    phi: Signal                        # hub rotation angle about the fixed axis n [rad]
    axis: np.ndarray
    betas: list                        # one Signal per blade: beta_k(t) [rad]
    k_beta: float = 0.0
    c_beta: float = 0.0


def harmonic_flap(nb, beta0, b1c, b1s, extra=0.0):
    """beta_k = beta0 + b1c cos psi_k + b1s sin psi_k (+ a blade-specific non-harmonic term)."""
    out = []
    for k in range(nb):
        ph = 2 * np.pi * k / nb
        terms = [(OMEGA, b1c, b1s, ph)]
        if extra:
            terms.append((2.7 * OMEGA, extra * (1 + 0.3 * k), -0.5 * extra, 0.4 * k))
        out.append(Signal(beta0, terms))
    return out


NO_DISP = Signal(np.zeros(3))
NO_ROT = Signal(0.0)
Z_AXIS = np.array([0.0, 0.0, 1.0])
TILTED = np.array([1.0, 2.0, 3.0]) / np.sqrt(14.0)

DISP_3D = Signal(np.array([0.01, -0.02, 0.015]), [
    (OMEGA, [0.02, -0.01, 0.03], [0.01, 0.025, -0.02], 0.0),
    (3 * OMEGA, [0.004, 0.006, -0.003], [-0.005, 0.002, 0.004], 0.3),
    (4 * OMEGA, [0.002, -0.003, 0.001], [0.001, 0.002, -0.0025], -0.7),
])
PHI = Signal(0.01, [(OMEGA, 0.02, -0.015, 0.0), (3 * OMEGA, 0.004, 0.003, 0.5)])

CASES = [
    Case("still, coning + 1/rev flap", 3, 0.2, NO_DISP, NO_ROT, Z_AXIS,
         harmonic_flap(3, 0.06, 0.02, -0.03)),
    Case("still, e = 0, spring + damper, non-harmonic flap", 4, 0.0, NO_DISP, NO_ROT, Z_AXIS,
         harmonic_flap(4, 0.05, -0.02, 0.01, extra=0.01), k_beta=2.0e4, c_beta=800.0),
    Case("hub translation 3D (0, 1, 3, 4/rev)", 3, 0.2, DISP_3D, NO_ROT, Z_AXIS,
         harmonic_flap(3, 0.06, 0.02, -0.03, extra=0.005)),
    Case("hub rotation about n = (1,2,3)/sqrt(14)", 3, 0.2, NO_DISP, PHI, TILTED,
         harmonic_flap(3, 0.06, 0.02, -0.03, extra=0.005)),
    Case("combined, 3 blades, e = 0.35", 3, 0.35, DISP_3D, PHI, TILTED,
         harmonic_flap(3, 0.07, -0.015, 0.025, extra=0.008), k_beta=5.0e3, c_beta=300.0),
    Case("combined, 4 blades, e = 0.25", 4, 0.25, DISP_3D, PHI, TILTED,
         harmonic_flap(4, 0.04, 0.03, 0.01, extra=0.01), k_beta=1.0e4, c_beta=500.0),
]


# -- the independent reference: inertial kinematics + numerical time differentiation --------
class Reference:
    def __init__(self, case: Case, n_gauss: int = 6):
        self.c = case
        L = RADIUS - case.hinge
        x, w = np.polynomial.legendre.leggauss(n_gauss)
        self.s, self.w = 0.5 * L * (x + 1.0), 0.5 * L * w

    def positions(self, k, t, beta=None):
        """X_k(s, t) in R0, shape t.shape + (n_gauss, 3); t (and beta) may be complex."""
        c = self.c
        psi = OMEGA * t + 2 * np.pi * k / c.blades
        b = c.betas[k].value(t) if beta is None else beta
        s = self.s
        r = np.stack([c.hinge + s * np.cos(b[..., None]), np.zeros(np.shape(b) + s.shape) + 0 * b[..., None],
                      s * np.sin(b[..., None])], -1)
        E = rot_about_axis(c.phi.value(t), c.axis) @ rot_z(psi)
        return c.disp.value(t)[..., None, :] + np.einsum("...ij,...sj->...si", E, r)

    def frame(self, k, t):
        c = self.c
        return rot_about_axis(c.phi.value(t), c.axis) @ rot_z(OMEGA * t + 2 * np.pi * k / c.blades)

    def blade(self, k, t):
        """(F_k, M_k) in R0 and the flap residual R_k for blade k at real instants t."""
        c = self.c
        X = self.positions(k, t)
        Xdd = second_derivative(lambda tc: self.positions(k, tc), t)
        hcs = 1e-30
        beta = c.betas[k].value(t)
        dXdb = self.positions(k, t, beta=beta + 1j * hcs).imag / hcs   # classical complex step
        mw = MPL * self.w[:, None]
        F = -np.sum(mw * Xdd, axis=-2)
        M = -np.sum(mw * np.cross(X - c.disp.value(t)[..., None, :], Xdd), axis=-2)
        Q = np.sum(MPL * self.w * np.sum(Xdd * dXdb, -1), axis=-1)
        spring, damper = c.k_beta * beta, c.c_beta * c.betas[k].d1(t)
        return F, M, Q + spring + damper, np.max(np.abs([Q, spring, damper]), axis=0)

    def hub(self, t):
        """HubMotion for the model: exact derivatives of the prescribed signals."""
        c = self.c
        n = c.axis
        return HubMotion(disp=c.disp.value(t), rot=c.phi.value(t)[..., None] * n,
                         vel=c.disp.d1(t), rot_rate=c.phi.d1(t)[..., None] * n,
                         acc=c.disp.d2(t), rot_acc=c.phi.d2(t)[..., None] * n)

    def flap_states(self, t):
        c = self.c
        q = np.stack([b.value(t) for b in c.betas])[..., None]
        qd = np.stack([b.d1(t) for b in c.betas])[..., None]
        qdd = np.stack([b.d2(t) for b in c.betas])[..., None]
        return q, qd, qdd


def second_derivative(f, t, h=H_T):
    """Complex pi/4 step: Im[f(t + h w) + f(t - h w)] / h^2, error -f^(6) h^4 / 360."""
    t = np.asarray(t, dtype=float)
    return (f(t + h * W45) + f(t - h * W45)).imag / h ** 2


def make_model(case: Case) -> RotorModel:
    p = defaults()
    p.update({"rotor.blades": case.blades, "rotor.radius": RADIUS, "rotor.omega": OMEGA,
              "rotor.root.hinge_offset": case.hinge, "rotor.root_cutout": 0.5,
              "rotor.blade.mass_per_length": MPL, "flight.density": 0.0, "flight.speed": 0.0,
              "rotor.root.flap_stiffness": case.k_beta, "rotor.root.flap_damping": case.c_beta,
              "rotor.root.locked": "lag,pitch", "rotor.blade.model": "rigid"})
    return RotorModel(p)


def compare(case: Case):
    """Relative errors of the model against the reference (dict of name -> float)."""
    ref = Reference(case)
    m = make_model(case)
    t = TIMES
    env = m.environment(t, ref.hub(t), 0.0)
    q, qd, qdd = ref.flap_states(t)
    loads = m.blade.loads(q, qd, qdd, env)
    R_model, _ = m.blade.residual(q, qd, qdd, env)
    total = m._loads_R0(q, qd, qdd, env)

    F, M, R, Rterms = zip(*(ref.blade(k, t) for k in range(case.blades)))
    F, M, R, Rterms = map(np.array, (F, M, R, Rterms))
    E = np.array([ref.frame(k, t) for k in range(case.blades)])
    Et = np.swapaxes(E, -1, -2)
    F1 = np.einsum("...ij,...j->...i", Et, F)        # R1 components with this file's frame
    M1 = np.einsum("...ij,...j->...i", Et, M)
    Fs, Ms = np.max(np.linalg.norm(F, axis=-1)), np.max(np.linalg.norm(M, axis=-1))
    Rs = np.max(Rterms)
    return {
        "frame E": np.max(np.abs(env.frame.E - E)),
        "blade force R1": np.max(np.abs(loads.force - F1)) / Fs,
        "blade moment R1": np.max(np.abs(loads.moment - M1)) / Ms,
        "hub force R0": np.max(np.abs(total[..., :3] - F.sum(0))) / Fs,
        "hub moment R0": np.max(np.abs(total[..., 3:] - M.sum(0))) / Ms,
        "flap residual": np.max(np.abs(R_model[..., 0] - R)) / Rs,
    }


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_hub_loads_and_flap_residual(case):
    err = compare(case)
    bad = {k: v for k, v in err.items() if not v <= RTOL}
    assert not bad, f"{case.name}: relative errors above {RTOL:g}: {bad} (all: {err})"


def test_differentiator_accuracy():
    """The pi/4 step against exact second derivatives and against a halved step.

    Analytic check on the prescribed signals (their d2 is exact), with the bound of the
    module docstring (~4e-12 truncation + round-off): 2e-11 relative to max |f''|.
    Halving the step must leave the blade-point accelerations unchanged to the same level
    (the h^4 error shrinks 16x, so the difference bounds the error at h itself).
    """
    t = TIMES
    for sig in (DISP_3D, PHI, CASES[-1].betas[2]):
        exact = sig.d2(t)
        num = second_derivative(sig.value, t)
        assert np.max(np.abs(num - exact)) <= 2e-11 * np.max(np.abs(exact))
    ref = Reference(CASES[-1])
    for k in range(CASES[-1].blades):
        f = lambda tc: ref.positions(k, tc)   # noqa: E731
        a1, a2 = second_derivative(f, t), second_derivative(f, t, H_T / 2)
        assert np.max(np.abs(a1 - a2)) <= 2e-11 * np.max(np.abs(a1))


def test_hub_motion_is_not_negligible():
    """Each hub-motion case changes the reference loads by >> RTOL (the test is not vacuous)."""
    t = TIMES
    for case in CASES[2:]:
        still = Case(case.name, case.blades, case.hinge, NO_DISP, NO_ROT, Z_AXIS, case.betas)
        a, b = Reference(case), Reference(still)
        for k in range(case.blades):
            Fa, Ma, Ra, Rs = a.blade(k, t)
            Fb, Mb, Rb, _ = b.blade(k, t)
            Fs = np.max(np.linalg.norm(Fa, axis=-1))
            Ms = np.max(np.linalg.norm(Ma, axis=-1))
            assert np.max(np.abs(Fa - Fb)) > 1e4 * RTOL * Fs
            assert np.max(np.abs(Ma - Mb)) > 1e4 * RTOL * Ms
            assert np.max(np.abs(Ra - Rb)) > 1e4 * RTOL * np.max(Rs)


if __name__ == "__main__":          # print the error table
    for c in CASES:
        print(c.name)
        for k, v in compare(c).items():
            print(f"    {k:18s} {v:.2e}")
