"""Sensitivity of the periodic hub loads to the periodic junction motion (issue 12).

The partition iteration's rotor map is f_HF = R(x): junction-motion coefficients x in,
hub-load coefficients out (paper section 3 (b)). Its derivative along a direction s of x
follows from the periodic problem of eq. (30), Q(q; x) = 0 at the collocation instants
(with the inflow equation when lambda_0 is iterated), by the implicit function theorem:

    (dQ/dq) dq = -(dQ/dx) s,      df = (df/dq) dq + (df/dx) s,

where dQ/dq is the Newton matrix of eq. (31) at the solution (periodic.Linearization, built
once per solution: the solve's own last matrix may be a chord matrix of an earlier
iterate). dQ/dx and the hub-load
derivatives are forward differences of the blade residual and of the hub loads in the
hub motion (eq. (16): the junction motion enters through the hub's acceleration, rates
and rotation): one linear solve and two model evaluations per direction, far less than a
periodic solve. The rotor FMU offers it as fmi2GetDirectionalDerivative of the
hub.periodic.* outputs with respect to the junction.periodic.* inputs
(docs/coupling.md); the receptance quasi-Newton uses it as its rotor Jacobian.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import blade_symmetry
from .fmi import fourier
from .kinematics import HubMotion
from .periodic import Linearization

# size of the difference step: junction motion of this amplitude (m, rad) along the unit
# direction. Small against any blade motion (the forward difference's truncation error is
# O(h): measured 4e-8 .. 4e-5 relative against differences of converged periodic solves) and
# large against round-off (hub loads ~1e4 N, eps ~1e-16: ~1e-6 N/m absolute against
# derivatives of 1e3-1e6 N/m)
STEP = 1.0e-6
BATCH = 8           # seeds evaluated together (hover, 3 blades: 1 -> 8 cut the time by 30 %)


@dataclass
class SensitivityContext:
    """What a converged periodic solve leaves for its derivative (RotorModel.solve_periodic)."""
    problem: object           # periodic.PeriodicProblem of the solve (its residual closures)
    linearization: object     # periodic.Linearization: dQ/dq
    junction: np.ndarray      # (6, 2N+1) the solve's junction motion
    q: np.ndarray             # (ns, n_t, ndof) the solved blades' response
    lambda0: float
    solved_blades: int        # 1 with the one-blade reduction, else N_b
    exact: object = None      # the Newton matrix at q itself, built on first use
    all_blades: object = None  # the same solution with every blade solved (RotorModel)

    def __getstate__(self):
        # the residual closures do not pickle: a deserialized state has no derivative
        # until the next periodic doStep
        state = dict(self.__dict__)
        state["problem"] = None
        return state


def periodic_sensitivity(model, ctx: SensitivityContext, seeds: np.ndarray) -> np.ndarray:
    """d(hub-load coefficients)/d(junction coefficients) along each seed, at the solution of
    `ctx`: seeds (k, 6, 2N+1) -> (k, 6, 2N+1), the contract's HUB_LOADS order, R0.

    Forward differences from the solution (its residual and hub loads evaluated once), the
    seeds in batches of BATCH (the blade models are vectorized over leading sample axes; larger
    batches run slower per sample, measured), one linear solve per seed. With the one-blade
    reduction (ctx.solved_blades = 1) the seeds must keep to the blade-passage harmonics, like
    the solve."""
    if ctx.problem is None:
        raise RuntimeError("no periodic solution to differentiate (make a periodic doStep first)")
    seeds = np.asarray(seeds, dtype=float)
    out = np.zeros((seeds.shape[0], 6, 1 + 2 * model.N))
    problem, nb, ns = ctx.problem, model.nb, ctx.solved_blades
    amp = np.max(np.abs(seeds.reshape(seeds.shape[0], -1)), axis=1)
    live = np.flatnonzero(amp > 0.0)
    if ns != nb and not all(blade_symmetry.passage_harmonics_only(seeds[j], nb) for j in live):
        raise ValueError("the rotor was solved with the one-blade reduction: derivatives exist only "
                         "along blade-passage harmonics of the junction motion")
    psi = fourier.grid(model.nt)
    factor = float(nb // ns)
    qd, qdd = problem.rates(ctx.q)

    def hub(junctions):
        motions = [model.hub_from_coefficients(j, psi) for j in junctions]
        return HubMotion(*(np.stack([getattr(m, f) for m in motions]) for f in
                           ("disp", "rot", "vel", "rot_rate", "acc", "rot_acc")))

    def batch(a, k):        # (ns, n_t, ndof) -> (ns, k, n_t, ndof)
        return np.broadcast_to(a[:, None], (a.shape[0], k) + a.shape[1:])

    def rates(q):           # q' and q'' of (..., n_t, ndof)
        return (np.einsum("tu,...ui->...ti", problem.D1, q), np.einsum("tu,...ui->...ti", problem.D2, q))

    def momentum(thrust):   # the inflow equation's residual per batch entry
        scale = problem.thrust_scale
        CT = np.sum(np.mean(factor * np.real(thrust), axis=-1), axis=0) / scale if scale else 0.0 * thrust[0, ..., 0]
        return problem.momentum(ctx.lambda0, CT)

    def hub_loads(q, qd_, qdd_, env_) -> np.ndarray:
        """Samples (..., n_t, 6) summed over all blades."""
        one = model._loads_R0(q, qd_, qdd_, env_)
        if ns == nb:
            return one
        # one-blade reduction: with blade-passage hub motion, blade k's loads in R0 at t are
        # blade 1's at t + k T / N_b (same azimuth, same hub motion): N_b times cheaper
        shift = model.nt // nb
        return sum(np.roll(one, -i * shift, axis=-2) for i in range(nb))

    # the solution itself, a batch of one
    env0 = model.environment(psi[None] / model.omega, hub(ctx.junction[None]), ctx.lambda0, blades=ns)
    R0, thrust0 = model.blade.residual(batch(ctx.q, 1), batch(qd, 1), batch(qdd, 1), env0)
    g0 = momentum(thrust0) if problem.momentum is not None else None
    L0 = hub_loads(batch(ctx.q, 1), batch(qd, 1), batch(qdd, 1), env0)[0]
    if ctx.exact is None:
        # the solve's last matrix is taken some iterates before the solution, or is a chord
        # matrix of an earlier solve: relinearize once at the solution (measured: the solve's
        # own matrix gave 6e-4 relative error in forward flight, and hover-rigid took 4
        # coupling iterations instead of 3)
        ctx.exact = Linearization(problem, ctx.q, ctx.lambda0, "auto", 1e-8)
    dLdlam = None
    for start in range(0, live.size, BATCH):
        sel = live[start:start + BATCH]
        k = sel.size
        h = STEP / amp[sel]
        t = np.broadcast_to(psi / model.omega, (k, model.nt))
        env = model.environment(t, hub(ctx.junction[None] + h[:, None, None] * seeds[sel]), ctx.lambda0,
                                blades=ns)
        R, thrust = model.blade.residual(batch(ctx.q, k), batch(qd, k), batch(qdd, k), env)
        dR = (R - R0) / h[None, :, None, None]
        dg = (momentum(thrust) - g0) / h if g0 is not None else [None] * k
        dq = np.empty((ns, k) + ctx.q.shape[1:])
        dlam = np.zeros(k)
        for j in range(k):
            # dQ/dq dq = -dQ/dx s: Linearization.correction solves J dq = -R; the
            # derivative is a quasi-Newton model: 1e-6 is below the O(h) difference error
            dq[:, j], dlam[j] = ctx.exact.correction(problem, np.ascontiguousarray(dR[:, j]),
                                                             dg[j], 1e-6)
        q = batch(ctx.q, k) + h[None, :, None, None] * dq
        samples = (hub_loads(q, *rates(q), env) - L0[None]) / h[:, None, None]
        if np.any(dlam != 0.0):
            if dLdlam is None:      # the inflow's share: dL/dlambda_0 at the solution
                env_l = model.environment(psi[None] / model.omega, hub(ctx.junction[None]), ctx.lambda0 + STEP,
                                          blades=ns)
                dLdlam = (hub_loads(batch(ctx.q, 1), batch(qd, 1), batch(qdd, 1), env_l)[0] - L0) / STEP
            samples = samples + dLdlam[None] * dlam[:, None, None]
        out[sel] = fourier.from_samples(samples, model.N, axis=1)
    return out
