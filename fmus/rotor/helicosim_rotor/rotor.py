"""The rotor: N_b blades in their rotating frames, driven by hub motion.

Module structure after OpenFAST's framework: `RotorModel(params)` is init;
`solve_periodic(junction)` is the periodic "update states + calc outputs" of the
partition iteration (section 3 (b): for a given periodic hub motion, the
quasi-linearization yields the periodic rotor response and the periodic hub
force f_HF(t)); `start_transient` / `step_transient` / `transient_outputs` march
in time.

Blade k (k = 0..N_b-1 here, 1-based in all outputs) sits at psi_k = Omega t +
2 pi k / N_b. Its loads are summed in R0 through the frame orientation of eq. (1)
(with the hub rotation) to give the hub loads on the fuselage.

This module is the model (environment of the blades, hub motion, hub loads, the periodic
and transient drivers). The rest lives by concern: the one-blade reduction in
blade_symmetry.py, the quasi-static start of a transient in transient_start.py, the
state carried between solves in solver_state.py, the periodic Newton solver in
periodic.py (its linear solves in linear_solvers.py), the time march in transient.py.
Periodic quantities are Fourier coefficient arrays in the shared layout (fmi.fourier),
named by the junction contract (fmi.contract).
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from . import blade_symmetry, continuation, solver_state
from .aero.quasi_steady import Airfoil
from .blade.base import BladeEnvironment, Controls, RotorContext
from .blade.rigid import RigidBlade
from .fmi import contract, fourier
from .hub_sensitivity import SensitivityContext, periodic_sensitivity
from .inflow import InflowModel
from .kinematics import HubMotion, frame_kinematics
from .parameters import validate
from .periodic import PeriodicProblem, solve_periodic
from .transient import GeneralizedAlpha
from .transient_start import quasi_static_equilibrium


def build_blade(p: dict):
    model = p["rotor.blade.model"]
    locked = p["rotor.root.locked"]
    if model == "rigid":
        return RigidBlade(radius=p["rotor.radius"], hinge_offset=p["rotor.root.hinge_offset"],
                          mass_per_length=p["rotor.blade.mass_per_length"], chord=p["rotor.blade.chord"],
                          flap_stiffness=p["rotor.root.flap_stiffness"],
                          flap_damping=p["rotor.root.flap_damping"],
                          flap_locked="flap" in locked, root_cutout=p["rotor.root_cutout"])
    from .blade.elastic import ElasticBlade
    return ElasticBlade.from_parameters(p)       # bad input raises InputError


@dataclass
class PeriodicSolution:
    """One period of rotor response and hub loads (the periodic exchange).

    Periodic quantities are coefficient arrays in the shared Fourier layout
    [mean, cos_1..cos_N, sin_1..sin_N] (fmi.fourier)."""
    success: bool
    message: str
    nit: int
    step_history: list
    hub_loads: np.ndarray    # (6, 2N+1) in R0, contract.HUB_LOADS order
    blades: np.ndarray       # (N_b, len(contract.BLADE_QUANTITIES), 2N+1), functions of blade 1's azimuth
    thrust: float            # period-mean aerodynamic thrust [N]
    lambda_i: float          # mean induced inflow ratio
    lambda_total: float
    mu: float
    psi: np.ndarray          # collocation azimuths
    hub_samples: np.ndarray  # (n_t, 6) hub loads at the collocation azimuths
    njev: int = 0            # linearizations taken (nit minus the chord steps)
    # linear-solver stages that delivered the Newton corrections, in the order of first use
    # (linear_solvers.py): "dense", "averaged", "dense-lu", "banded-3", "sparse-lu"
    linear_path: tuple = ()
    linear_log: list = field(default_factory=list)   # (stage, relative residual, accepted) per blade solve
    debug: str = ""          # traceback of a solver failure, for a debug log (message is one line)
    # the nonlinear path (continuation.py): "newton" (converged, or failed, by itself) or
    # "continuation mu 0.2>0.4" (the advance ratios solved in turn); `stages` holds
    # (mu, success, nit, njev, n_t) of every Newton solve taken, the first failed one included
    globalization: str = "newton"
    stages: list = field(default_factory=list)

    def hub_load(self, name: str) -> np.ndarray:
        """Coefficients (2N+1,) of one hub load, name in contract.HUB_LOADS."""
        return self.hub_loads[contract.HUB_LOADS.index(name)]

    def blade_quantity(self, name: str) -> np.ndarray:
        """Coefficients (N_b, 2N+1) of one blade output, name in contract.BLADE_QUANTITIES."""
        return self.blades[:, contract.BLADE_QUANTITIES.index(name)]


class RotorModel:
    def __init__(self, params: dict):
        self.p = p = validate(params)
        self.nb = p["rotor.blades"]
        self.omega = p["rotor.omega"]
        self.R = p["rotor.radius"]
        self.N = p["solver.harmonics"]
        V, aF = p["flight.speed"], p["flight.shaft_tilt"]
        tip = self.omega * self.R
        self.mu = V * np.cos(aF) / tip
        mu_z = V * np.sin(aF) / tip
        inflow_model = p["flight.inflow.model"]
        fixed_ratio = p["flight.inflow.ratio"]
        if p["flight.density"] == 0.0 and inflow_model != "fixed":
            inflow_model, fixed_ratio = "fixed", 0.0      # vacuum: no thrust, no induced flow
        self.inflow = InflowModel(inflow_model, self.mu, mu_z, fixed_ratio)
        self.context = RotorContext(
            blades=self.nb, radius=self.R, omega=self.omega, density=p["flight.density"],
            root_cutout=p["rotor.root_cutout"],
            controls=Controls(p["flight.theta0"], p["flight.theta1c"], p["flight.theta1s"],
                              p["rotor.blade.twist"], p["flight.theta0_station"]),
            airfoil=Airfoil(p["rotor.blade.lift_slope"], p["rotor.blade.cd0"]),
            inflow=self.inflow,
            # air relative to the helicopter: x aft, down through a forward-tilted disk
            air_velocity_R0=np.array([V * np.cos(aF), 0.0, -V * np.sin(aF)]))
        self.blade = build_blade(p)
        # the transient march's blade: with solver.quasi_static = "axial", the axial DOFs
        # without relative-acceleration inertia (blade/quasi_static.py); the periodic mode
        # always uses self.blade
        self.transient_blade = self.blade
        if p.get("solver.quasi_static", "none") == "axial":
            from .blade.quasi_static import QuasiStaticBlade, axial_mask
            self.transient_blade = QuasiStaticBlade(self.blade, axial_mask(self.blade))
        self.nt = blade_symmetry.grid_size(p["solver.steps_per_rev"], self.nb)
        self._warm = None               # (q, lambda0) of the last periodic solution
        self._preconditioners = {}      # kept GMRES preconditioners, per number of solved blades
        self._linearization = {}        # last converged Linearization, per number of solved blades
        self.use_blade_symmetry = True  # solve one blade when the hub motion allows (solve_periodic)
        self.transient = None
        self._sensitivity = None        # hub_sensitivity.SensitivityContext of the last periodic solve

    CONTROL_KEYS = ("flight.theta0", "flight.theta1c", "flight.theta1s", "flight.shaft_tilt")

    def set_controls(self, **values) -> None:
        """Change the trim controls (keys of CONTROL_KEYS, dotted or short: theta0, theta1c,
        theta1s, shaft_tilt) between periodic solves. The warm start, the kept linearization
        and the preconditioners stay: the next solve starts from the last solution (trim,
        docs/trim.md). The flight quantities are rebuilt by the same expressions as in
        __init__, so an unchanged value gives a bitwise-identical model."""
        p = dict(self.p)
        for k, v in values.items():
            key = k if k.startswith("flight.") else "flight." + k
            if key not in self.CONTROL_KEYS:
                raise KeyError(f"not a control: {k}")
            p[key] = float(v)
        self.p = p
        V, aF = p["flight.speed"], p["flight.shaft_tilt"]
        tip = self.omega * self.R
        self.mu = V * np.cos(aF) / tip
        mu_z = V * np.sin(aF) / tip
        self.inflow = dataclasses.replace(self.inflow, mu=self.mu, mu_z=mu_z)
        self.context = dataclasses.replace(
            self.context, inflow=self.inflow,
            controls=dataclasses.replace(self.context.controls, theta0=p["flight.theta0"],
                                         theta1c=p["flight.theta1c"], theta1s=p["flight.theta1s"]),
            air_velocity_R0=np.array([V * np.cos(aF), 0.0, -V * np.sin(aF)]))

    def controls(self) -> dict:
        return {k: self.p[k] for k in self.CONTROL_KEYS}

    # -- environment ------------------------------------------------------------------
    def environment(self, t: np.ndarray, hub: HubMotion, lambda0, blades: int | None = None) -> BladeEnvironment:
        """Samples of shape (n,) + t.shape for the first n = blades (default N_b) blades;
        hub arrays broadcast to t.shape + (3,)."""
        t = np.asarray(t, dtype=float)
        nb = self.nb if blades is None else blades
        psi = self.omega * t[None, ...] + 2.0 * np.pi * np.arange(nb).reshape((-1,) + (1,) * t.ndim) / self.nb
        hub_b = HubMotion(*(np.broadcast_to(np.asarray(getattr(hub, f)), t.shape + (3,))[None, ...]
                            for f in ("disp", "rot", "vel", "rot_rate", "acc", "rot_acc")))
        frame = frame_kinematics(psi, self.omega, hub_b)
        air = np.einsum("...ji,j->...i", frame.E, self.context.air_velocity_R0)
        return BladeEnvironment(psi=psi, frame=frame, air=air, lambda0=lambda0, rotor=self.context)

    def hub_from_coefficients(self, junction: np.ndarray, psi: np.ndarray) -> HubMotion:
        """Hub motion at azimuths psi from junction coefficients (6, 1 + 2 N), contract.JUNCTION order."""
        w = self.omega
        d0 = fourier.evaluate(junction, psi, 0).T
        d1 = w * fourier.evaluate(junction, psi, 1).T
        d2 = w * w * fourier.evaluate(junction, psi, 2).T
        return HubMotion(d0[:, :3], d0[:, 3:], d1[:, :3], d1[:, 3:], d2[:, :3], d2[:, 3:])

    def _loads_R0(self, q, qd, qdd, env, blade=None) -> np.ndarray:
        """Hub loads summed over blades, R0, shape sample-shape-without-blades + (6,)."""
        L = (self.blade if blade is None else blade).loads(q, qd, qdd, env)
        E = env.frame.E
        F = np.einsum("...ij,...j->...i", E, L.force).sum(axis=0)
        M = np.einsum("...ij,...j->...i", E, L.moment).sum(axis=0)
        return np.concatenate([F, M], axis=-1)

    def _observables(self, q, qd, qdd, env, blade=None) -> dict:
        obs = (self.blade if blade is None else blade).observables(q, qd, qdd, env)
        shape = np.shape(env.psi)
        return {name: np.asarray(obs.get(name, np.zeros(shape)), dtype=float)
                for name in contract.BLADE_QUANTITIES}

    # -- periodic ---------------------------------------------------------------------
    def blade_symmetric(self, junction: np.ndarray) -> bool:
        """True when every blade sees the same motion shifted by 1/N_b rev (blade_symmetry.py)."""
        if not self.use_blade_symmetry or self.nb == 1:
            return self.nb == 1
        return blade_symmetry.passage_harmonics_only(junction, self.nb)

    def solve_periodic(self, junction: np.ndarray | None = None) -> PeriodicSolution:
        """Periodic response to junction motion coefficients (6, 1 + 2 N) (None: hub still).

        When the junction motion carries only blade-passage harmonics (what the master's
        default filter exchanges), only blade 1 is solved and the others are its shifts
        (blade_symmetry.py); otherwise all blades are solved together. When the Newton
        iteration fails (diverges or does not converge) in forward flight, the solve is
        repeated by continuation in the advance ratio (continuation.py); a solve that
        converges by itself is not touched."""
        sol = self._solve_periodic(junction)
        if continuation.applies(self, sol):
            sol = continuation.in_advance_ratio(self, junction, sol)
        return sol

    def _solve_periodic(self, junction: np.ndarray | None = None) -> PeriodicSolution:
        """One periodic Newton solve at the model's current flight condition."""
        nt, nb, n = self.nt, self.nb, self.blade.ndof
        psi = fourier.grid(nt)
        t = psi / self.omega
        if junction is None:
            junction = np.zeros((6, 1 + 2 * self.N))
        junction = np.asarray(junction, dtype=float)
        hub = self.hub_from_coefficients(junction, psi)
        env_real = self.environment(t, hub, 0.0)
        sym = self.blade_symmetric(junction)
        ns = 1 if sym else nb                  # blades actually solved
        factor = float(nb // ns)               # thrust of the solved blade(s) counted for all
        env_s = self.environment(t, hub, 0.0, blades=ns) if sym else env_real

        def blade_residual(q, qd, qdd, lambda0):
            env_s.lambda0 = lambda0
            R, thrust = self.blade.residual(q, qd, qdd, env_s)
            return R, factor * thrust

        momentum = self.inflow.momentum_residual if self.inflow.iterated else None
        scale = getattr(self.blade, "residual_scale", None)
        if scale is None:
            scale = self._default_residual_scale()
        jac = None
        if hasattr(self.blade, "jacobians"):
            def jac(q, qd, qdd, lambda0):
                env_s.lambda0 = lambda0
                blocks, tblocks, dR, dT = self.blade.jacobians(q, qd, qdd, env_s)
                return blocks, [factor * b for b in tblocks], dR, factor * dT
        problem = PeriodicProblem(ns, nt, n, self.omega, blade_residual, momentum,
                                  self.context.thrust_scale, scale, blade_jacobians=jac,
                                  preconditioners=self._preconditioners.setdefault(ns, {}))
        if self._warm is not None and self._warm[0].shape == (nb, nt, n):
            q0, lam0 = self._warm[0][:ns], self._warm[1]
        else:
            q0 = self.blade.initial_guess(env_s)
            lam0 = self._initial_lambda()
        reuse = self.p["solver.newton_jacobian"] == "reuse"
        res = solve_periodic(problem, q0, lam0, tol=self.p["solver.newton_tolerance"],
                             max_iter=self.p["solver.newton_max_iterations"], chord=reuse,
                             linearization=self._linearization.get(ns) if reuse else None)
        if reuse and res.success:
            # kept without its linear-solver closures (they hold this call's problem): plain
            # data, no reference cycles through the model
            self._linearization = {ns: res.linearization.rebound()}
        # what the derivative of this solve needs (hub_sensitivity.py); None after a failure
        self._sensitivity = (SensitivityContext(problem, res.linearization, junction.copy(), res.q.copy(),
                                                float(np.real(res.lambda0)), ns)
                             if res.success and res.linearization is not None else None)
        if sym and nb > 1:
            res.q, res.qd, res.qdd = (blade_symmetry.all_blades(a[0], nb) for a in (res.q, res.qd, res.qdd))
        if res.success:
            self._warm = (res.q.copy(), res.lambda0)
        env_real.lambda0 = res.lambda0
        hub_samples = self._loads_R0(res.q, res.qd, res.qdd, env_real)        # (nt, 6)
        _, thrust = self.blade.residual(res.q, res.qd, res.qdd, env_real)
        obs = self._observables(res.q, res.qd, res.qdd, env_real)             # name -> (nb, nt)
        samples = np.stack([obs[name] for name in contract.BLADE_QUANTITIES], axis=1)   # (nb, nq, nt)
        lam = float(np.real(res.lambda0))
        return PeriodicSolution(
            success=res.success, message=res.message, nit=res.nit, step_history=res.step_history,
            hub_loads=fourier.from_samples(hub_samples, self.N, axis=0),
            blades=fourier.from_samples(samples, self.N, axis=-1),
            thrust=float(np.sum(np.mean(np.real(thrust), axis=1))),
            lambda_i=lam, lambda_total=self.inflow.mu_z + lam, mu=self.mu, psi=psi, hub_samples=hub_samples,
            njev=res.njev, linear_path=res.linear_path, linear_log=res.linear_log, debug=res.debug)

    def _default_residual_scale(self):
        # a generalized force of the size of the centrifugal flap moment of 1 rad
        m = self.p["rotor.blade.mass_per_length"]
        return m * self.R ** 3 / 3.0 * self.omega ** 2

    def _initial_lambda(self) -> float:
        """Hover/Glauert momentum value for the blade-element thrust of an untwisted-equivalent rotor."""
        if not self.inflow.iterated:
            return self.inflow.fixed_ratio
        p = self.p
        sigma = self.nb * p["rotor.blade.chord"] / (np.pi * self.R)
        a = p["rotor.blade.lift_slope"]
        c = self.context.controls
        theta75 = c.theta0 + c.twist * (0.75 - c.theta0_station)
        lam = 0.05
        for _ in range(50):
            CT = 0.5 * sigma * a * (theta75 / 3.0 * (1 + 1.5 * self.mu ** 2) - (self.inflow.mu_z + lam) / 2.0)
            lam = 0.5 * lam + 0.5 * self.inflow.solve_momentum(CT)
        return float(lam)

    # -- transient --------------------------------------------------------------------
    def start_transient(self, t0: float = 0.0, rho_inf: float | None = None, hub: HubMotion | None = None):
        """Start at rest in the rotating frame, in quasi-static equilibrium at t0
        (transient_start.py); rho_inf None: the parameter solver.rho_inf."""
        if rho_inf is None:
            rho_inf = float(self.p.get("solver.rho_inf", 0.9))
        z = np.zeros((self.nb, self.blade.ndof))
        lam = self._initial_lambda()
        q = z.copy()
        if self.blade.ndof:
            env = self.environment(np.asarray(t0), hub or HubMotion.still(), lam)
            q = quasi_static_equilibrium(self.blade, env, self.nb)
        self.transient = {"t": float(t0), "q": q, "qd": z.copy(), "qdd": z.copy(), "a": z.copy(),
                          "lambda0": lam, "rho_inf": rho_inf}

    def step_transient(self, t: float, h: float, hub: HubMotion) -> None:
        """March from t to t + h with the hub motion held constant (zero-order hold)."""
        st = self.transient
        if st is None:
            self.start_transient(t, hub=hub)
            st = self.transient
        integrator = GeneralizedAlpha(st["rho_inf"])
        blade = self.transient_blade
        dt_max = 2.0 * np.pi / (self.omega * self.p["solver.steps_per_rev"])
        nsub = max(1, int(np.ceil(h / dt_max - 1e-9)))
        dt = h / nsub
        tt = t
        for _ in range(nsub):
            env = self.environment(np.asarray(tt + dt), hub, st["lambda0"])

            def residual(q, qd, qdd):
                R, _ = blade.residual(q, qd, qdd, env)
                return R

            jac = None
            if hasattr(blade, "jacobians"):
                def jac(q, qd, qdd):
                    return blade.jacobians(q, qd, qdd, env)[0]
            st["q"], st["qd"], st["qdd"], st["a"], _ = integrator.step(
                residual, st["q"], st["qd"], st["qdd"], st["a"], dt, tol=self.p["solver.newton_tolerance"],
                jacobians=jac)
            if self.inflow.iterated:
                # Pitt-Peters uniform dynamic inflow: (8/3pi)/Omega dlambda/dt = C_T - 2 V lambda,
                # whose equilibrium is the momentum balance of the periodic solver
                _, thrust = blade.residual(st["q"], st["qd"], st["qdd"], env)
                CT = float(np.sum(np.real(thrust))) / self.context.thrust_scale
                g = float(np.real(self.inflow.momentum_residual(st["lambda0"], CT)))
                st["lambda0"] -= dt * self.omega * (3.0 * np.pi / 8.0) * g
            tt += dt
        st["t"] = t + h

    def transient_outputs(self, hub: HubMotion) -> dict:
        st = self.transient
        env = self.environment(np.asarray(st["t"]), hub, st["lambda0"])
        blade = self.transient_blade
        loads = self._loads_R0(st["q"], st["qd"], st["qdd"], env, blade)
        _, thrust = blade.residual(st["q"], st["qd"], st["qdd"], env)
        obs = self._observables(st["q"], st["qd"], st["qdd"], env, blade)
        return {"loads": loads, "thrust": float(np.sum(np.real(thrust))), "lambda_i": float(st["lambda0"]),
                "observables": obs, "azimuth": float(np.mod(self.omega * st["t"], 2 * np.pi))}

    # -- state ------------------------------------------------------------------------
    def hub_load_sensitivity(self, seeds: np.ndarray) -> np.ndarray:
        """d(hub-load coefficients)/d(junction coefficients) along seeds (k, 6, 2N+1) (or one
        seed (6, 2N+1)), at the last periodic solution (hub_sensitivity.py); same shape."""
        ctx = self._sensitivity
        if ctx is None:
            raise RuntimeError("no converged periodic solution to differentiate (make a periodic doStep first)")
        seeds = np.asarray(seeds, dtype=float)
        one = seeds.ndim == 2
        seeds = seeds[None] if one else seeds
        if ctx.solved_blades != self.nb and not all(blade_symmetry.passage_harmonics_only(s, self.nb)
                                                    for s in seeds):
            ctx = self._all_blade_context(ctx)
        out = periodic_sensitivity(self, ctx, seeds)
        return out[0] if one else out

    def _all_blade_context(self, ctx: SensitivityContext) -> SensitivityContext:
        """The derivative context of the same solution with every blade solved: a seed that
        breaks the blades' symmetry needs every blade's response. Solved once (from the
        one-blade solution, so in one or two Newton iterations) and kept with `ctx`; the
        model's state is left as it was."""
        if getattr(ctx, "all_blades", None) is None:
            state = self.get_state()
            self.use_blade_symmetry = False
            try:
                sol = self.solve_periodic(ctx.junction)
                full = self._sensitivity
            finally:
                self.use_blade_symmetry = True
                self.set_state(state)
            if not sol.success or full is None:
                raise RuntimeError(f"the all-blade solve for the derivative failed: {sol.message}")
            ctx.all_blades = full
        return ctx.all_blades

    def get_state(self):
        """A snapshot of what carries from one solve to the next (solver_state.py), with the
        last solve's derivative context (immutable, shared)."""
        state = solver_state.snapshot(self)
        state["sensitivity"] = self._sensitivity
        return state

    def set_state(self, state):
        solver_state.restore(self, state)
        self._sensitivity = state.get("sensitivity")


__all__ = ["RotorModel", "PeriodicSolution", "build_blade"]
