"""Trim: Newton iteration on the rotor controls (docs/trim.md).

The free controls u (a subset of flight.theta0, flight.theta1c, flight.theta1s,
flight.shaft_tilt) are solved for so that the scaled target residuals r(u) vanish:

    r_thrust = (T - T*) / T_ref                 T: rotor.thrust (mean aerodynamic thrust)
    r_beta1c = beta_1c - beta_1c*   [rad]       blade-1 root flap, 1/rev cosine
    r_beta1s = beta_1s - beta_1s*   [rad]
    r_Mx     = (Mx - Mx*) / (T_ref R)           mean hub moments on the fuselage, R0
    r_My     = (My - My*) / (T_ref R)
    propulsive (free flight, 4 residuals), with alpha = flight.shaft_tilt (forward tilt):
    r_vertical   = (Fx sin(alpha) + Fz cos(alpha) - W) / W
    r_propulsive = (Fz sin(alpha) - Fx cos(alpha) - D) / W,   D = 1/2 rho V^2 f
    r_Mx = Mx / (W R),  r_My = My / (W R)

T_ref is the thrust target, else trim.weight, else the first evaluated thrust.

The step is Newton's, u <- u - J^-1 r, with J from forward differences of the periodic
rotor solve (one extra rotor doStep per free control, rolled back with fmi2Get/SetFMUstate,
at the junction motion of the current evaluation). J is kept and reused across iterations
(a chord iteration) and rebuilt when convergence slows: when, over the last REBUILD_WINDOW iterations since
J was built, the largest scaled residual fell by less than a factor SLOW per iteration. Steps are limited to
MAX_STEP rad per control.

`TrimNewton` holds the iteration; the periodic loop (coupling.PartitionIteration) calls
`measure` + `update` once per rotor evaluation, so in `coupled` the trim is solved together
with the partition iteration (one trim step per partition iteration, no outer loop).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from helicosim_fmi.contract import HUB_LOADS

CONTROLS = ("flight.theta0", "flight.theta1c", "flight.theta1s", "flight.shaft_tilt")
TARGETS = ("thrust", "beta1c", "beta1s", "Mx", "My")
PROPULSIVE = ("vertical", "propulsive", "Mx", "My")
FD_STEP = 1e-4      # rad: forward-difference step of the trim Jacobian
SLOW = 0.25         # rebuild J when |r| fell by less than this factor per step ...
REBUILD_WINDOW = 3  # ... over this many steps since it was built
MAX_STEP = 0.05     # rad: largest change of one control in one step


def check_trim_values(values: dict, err) -> None:
    """Cross-key rule of the [trim] table (scenario loader): exit 2 before any build."""
    free = values.get("trim.free")
    targets = [t for t in TARGETS if values.get(f"trim.targets.{t}") is not None]
    propulsive = bool(values.get("trim.targets.propulsive"))
    if free is None:
        if targets or propulsive:
            err("trim.free", "trim targets are given but no free controls (trim.free)")
        return
    if len(set(free)) != len(free):
        err("trim.free", f"a control is listed twice: {list(free)}")
    if propulsive:
        both = [t for t in ("Mx", "My") if t in targets]
        if both:
            err("trim.targets.propulsive", f"propulsive trim already sets {', '.join(both)} = 0; "
                "do not give them as targets too")
        if values.get("trim.weight") is None:
            err("trim.weight", "propulsive trim needs the weight the rotor carries (N)")
    n_targets = len(targets) + (4 if propulsive else 0)
    if n_targets != len(free):
        err("trim.targets", f"{n_targets} target(s) "
            f"({', '.join(targets + (['propulsive (4)'] if propulsive else [])) or 'none'}) "
            f"for {len(free)} free control(s) ({', '.join(free)}): the counts must be equal")


@dataclass
class TrimSpec:
    free: tuple[str, ...]
    targets: dict[str, float]       # residual name -> target value
    propulsive: bool
    tolerance: float
    max_iterations: int
    weight: float | None
    drag: float                     # N
    radius: float
    thrust_ref: float | None = None

    @classmethod
    def from_scenario(cls, scenario) -> "TrimSpec | None":
        v = scenario.values
        if v["trim.free"] is None:
            return None
        targets = {t: v[f"trim.targets.{t}"] for t in TARGETS if v[f"trim.targets.{t}"] is not None}
        propulsive = bool(v["trim.targets.propulsive"])
        if propulsive:
            targets = {"vertical": 0.0, "propulsive": 0.0, "Mx": 0.0, "My": 0.0, **targets}
        drag = 0.5 * v["flight.density"] * v["flight.speed"] ** 2 * v["trim.drag_area"]
        ref = v["trim.targets.thrust"] if v["trim.targets.thrust"] else v["trim.weight"]
        return cls(free=tuple(v["trim.free"]), targets=targets, propulsive=propulsive,
                   tolerance=v["trim.tolerance"], max_iterations=v["trim.max_iterations"],
                   weight=v["trim.weight"], drag=drag, radius=v["rotor.radius"],
                   thrust_ref=abs(ref) if ref else None)

    def measured(self, hub: np.ndarray, blade: dict, scalars: dict, controls: dict) -> dict[str, float]:
        """The quantities the targets name, from one rotor evaluation."""
        mean = {c: float(hub[i, 0]) for i, c in enumerate(HUB_LOADS)}
        out = {"thrust": float(scalars.get("rotor.thrust", mean["Fz"])),
               "Mx": mean["Mx"], "My": mean["My"]}
        flap = blade.get("flap")
        if flap is not None:
            n = (flap.shape[1] - 1) // 2
            out["beta1c"], out["beta1s"] = float(flap[0, 1]), float(flap[0, 1 + n])
        a = controls["flight.shaft_tilt"]
        out["vertical"] = mean["Fx"] * np.sin(a) + mean["Fz"] * np.cos(a)
        out["propulsive"] = mean["Fz"] * np.sin(a) - mean["Fx"] * np.cos(a)
        return out

    def residuals(self, m: dict[str, float]) -> dict[str, float]:
        if self.thrust_ref is None:
            self.thrust_ref = max(abs(m["thrust"]), 1.0)
        ref = self.thrust_ref
        out = {}
        for name, target in self.targets.items():
            if name == "vertical":
                out[name] = (m["vertical"] - self.weight) / self.weight
            elif name == "propulsive":
                out[name] = (m["propulsive"] - self.drag) / self.weight
            elif name in ("Mx", "My"):
                out[name] = (m[name] - target) / (ref * self.radius)
            elif name == "thrust":
                out[name] = (m[name] - target) / ref
            else:
                out[name] = m[name] - target
        return out


@dataclass
class TrimNewton:
    """Newton (chord) iteration on the free controls; see the module docstring."""

    spec: TrimSpec
    controls: dict[str, float]                  # all four controls, current values
    history: list[dict] = field(default_factory=list)
    jacobian: np.ndarray | None = None
    jacobian_builds: int = 0
    probes: int = 0
    _rebuild: bool = True
    _fresh: bool = False                        # J was built at the current iterate
    _built_at: int = 0                          # len(history) when J was last built

    @property
    def u(self) -> np.ndarray:
        return np.array([self.controls[k] for k in self.spec.free])

    def with_free(self, u) -> dict[str, float]:
        c = dict(self.controls)
        c.update({k: float(x) for k, x in zip(self.spec.free, u)})
        return c

    def vector(self, residuals: dict) -> np.ndarray:
        return np.array([residuals[k] for k in self.spec.targets])

    def converged(self, residuals: dict) -> bool:
        r = self.vector(residuals)
        return bool(np.all(np.isfinite(r)) and np.max(np.abs(r)) <= self.spec.tolerance)

    def record(self, residuals: dict, measured: dict) -> dict:
        r = self.vector(residuals)
        entry = {"iteration": len(self.history) + 1,
                 "controls": {k: self.controls[k] for k in CONTROLS},
                 "residuals": dict(residuals), "measured": {k: measured[k] for k in self.spec.targets
                                                            if k in measured},
                 "max_residual": float(np.max(np.abs(r))), "jacobian_built": False}
        self.history.append(entry)
        return entry

    def needs_jacobian(self) -> bool:
        if self.jacobian is None or self._rebuild:
            return True
        # slow: over the last REBUILD_WINDOW evaluations since J was built, the residual
        # fell by less than SLOW per iteration on average
        since = len(self.history) - self._built_at
        if since >= REBUILD_WINDOW:
            prev = self.history[-1 - REBUILD_WINDOW]["max_residual"]
            now = self.history[-1]["max_residual"]
            if now > SLOW ** REBUILD_WINDOW * prev:
                return True
        return False

    def build_jacobian(self, r0: np.ndarray, evaluate) -> None:
        """J[:, j] = (r(u + h e_j) - r(u)) / h; evaluate(controls) -> residual dict."""
        u = self.u
        J = np.empty((len(r0), len(u)))
        for j in range(len(u)):
            up = u.copy()
            up[j] += FD_STEP
            J[:, j] = (self.vector(evaluate(self.with_free(up))) - r0) / FD_STEP
            self.probes += 1
        self.jacobian = J
        self.jacobian_builds += 1
        self._rebuild = False
        self._built_at = len(self.history)
        if self.history:
            self.history[-1]["jacobian_built"] = True

    def proposal(self, r: np.ndarray, built_now: bool) -> np.ndarray:
        """u - J^-1 r (limited to MAX_STEP): the Newton update of the free controls, as the
        trim's part of the coupled fixed-point map (coupling.py)."""
        self._fresh = built_now
        try:
            du = -np.linalg.solve(self.jacobian, r)
        except np.linalg.LinAlgError:
            du = -np.linalg.lstsq(self.jacobian, r, rcond=None)[0]
        big = np.max(np.abs(du)) if du.size else 0.0
        if big > MAX_STEP:
            du *= MAX_STEP / big
        return self.u + du

    def set_free(self, u) -> dict[str, float]:
        self.controls = self.with_free(u)
        return self.controls

    def step(self, r: np.ndarray, built_now: bool) -> dict[str, float]:
        """The next controls (Newton step with the kept J, limited to MAX_STEP)."""
        self.controls = self.with_free(self.proposal(r, built_now))
        return self.controls

    def summary(self, converged: bool) -> dict:
        last = self.history[-1] if self.history else {"residuals": {}, "controls": self.controls}
        return {"converged": bool(converged), "iterations": len(self.history),
                "controls": {k: last["controls"][k] for k in self.spec.free},
                "residuals": dict(last["residuals"]),
                "targets": dict(self.spec.targets),
                "jacobian_builds": self.jacobian_builds, "probe_solves": self.probes,
                "residual_history": [h["max_residual"] for h in self.history]}
