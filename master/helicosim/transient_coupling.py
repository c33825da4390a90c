"""Fixed-step transient co-simulation of the rotor and fuselage FMUs (docs/interface-inertia.md).

Both FMUs in mode "transient"; the master exchanges the instantaneous junction motion
(junction.disp|vel|acc.<c>, fuselage -> rotor) and hub loads (hub.<L>, rotor -> fuselage)
at every communication point t_k = k h, as a third-party master would:

- jacobi: both FMUs step from t_k to t_k+1 with the other's outputs at t_k;
- gauss-seidel: the rotor steps with the junction motion at t_k, then the fuselage with
  the rotor's new hub loads at t_k+1;
- iterations > 1: the step is repeated with the latest exchanged values, each FMU rolled
  back to t_k (fmi2GetFMUstate / fmi2SetFMUstate); iterations = 1 is explicit coupling.

The rotor's inertia placement is the periodic run's (interface_inertia.py): with
"fuselage" the fuselage carries M_rr at the junction and the rotor's hub loads exclude
-M_rr a_junction, which is what makes explicit coupling stable (the added-mass
instability of displacement-in/load-out partitioning goes). The master reaches the
models only through FMI.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from helicosim_fmi import contract

from .fmu import Fmu

ORDERS = ("jacobi", "gauss-seidel")


@dataclass
class TransientResult:
    t: np.ndarray                  # (steps + 1,) communication points
    hub: np.ndarray                # (steps + 1, 6) hub loads on the fuselage (physical), R0
    junction: np.ndarray           # (steps + 1, 3, 6) junction disp, vel, acc
    azimuth: np.ndarray            # (steps + 1,) blade 1 azimuth [rad]
    completed: int                 # steps done
    diverged: bool = False
    message: str = ""
    extra: dict = field(default_factory=dict)


class _State:
    """fmi2GetFMUstate / fmi2SetFMUstate of one FMU (one saved state, reused)."""

    def __init__(self, fmu: Fmu):
        self.fmu = fmu
        self.state = None

    def save(self):
        s = self.fmu.slave
        if self.state is not None:
            self.fmu._call("fmi2FreeFMUstate", s.freeFMUstate, self.state)
        self.state = self.fmu._call("fmi2GetFMUstate", s.getFMUstate)

    def restore(self):
        self.fmu._call("fmi2SetFMUstate", self.fmu.slave.setFMUstate, self.state)


def march(rotor: Fmu, fuselage: Fmu, h: float, steps: int, order: str = "gauss-seidel",
          iterations: int = 1, inertia: np.ndarray | None = None, t0: float = 0.0,
          events=None, limit: float = 1e12) -> TransientResult:
    """March `steps` fixed steps of size h; both FMUs initialized in mode "transient".

    inertia: the M_rr moved to the fuselage (None: no split), used to report the physical
    hub loads F_hub = F_exchanged - M_rr a_junction. events: [(time, callable(t))], called
    before the first step at or after `time` (e.g. a control step). A run whose hub loads
    or junction motion exceed `limit` (or are not finite) stops as diverged."""
    if order not in ORDERS:
        raise ValueError(f"order must be one of {ORDERS}, got {order!r}")
    jnames = [f"junction.{k}.{c}" for k in contract.JUNCTION_KINDS for c in contract.JUNCTION]
    hnames = [f"hub.{L}" for L in contract.HUB_LOADS]
    r_in, r_out = rotor.real_group(jnames), rotor.real_group(hnames)
    f_in, f_out = fuselage.real_group(hnames), fuselage.real_group(jnames)
    has_az = rotor.has("rotor.azimuth")
    states = (_State(rotor), _State(fuselage)) if iterations > 1 else None
    pending = sorted(events or [], key=lambda e: e[0])

    ts = t0 + h * np.arange(steps + 1)
    hub = np.full((steps + 1, 6), np.nan)
    junc = np.full((steps + 1, 3, 6), np.nan)
    az = np.full(steps + 1, np.nan)
    j = np.zeros(18)               # junction motion at t_k (starts at rest)
    f = np.zeros(6)                # exchanged hub loads at t_k
    junc[0] = 0.0
    result = TransientResult(ts, hub, junc, az, 0)

    def physical(f_exch, jm):
        return f_exch - (inertia @ jm[12:18] if inertia is not None else 0.0)

    for k in range(steps):
        t = ts[k]
        while pending and pending[0][0] <= t + 1e-12 * h:
            pending.pop(0)[1](t)
        if states:
            for s in states:
                s.save()
        j_it, f_it = j, f
        for it in range(iterations):
            if it:
                for s in states:
                    s.restore()
            if order == "jacobi":
                r_in.set(j_it if it else j)
                f_in.set(f_it if it else f)
                rotor.do_step(t, h)
                fuselage.do_step(t, h)
                f_new, j_new = r_out.get(), f_out.get()
            else:
                r_in.set(j_it if it else j)
                rotor.do_step(t, h)
                f_new = r_out.get()
                f_in.set(f_new)
                fuselage.do_step(t, h)
                j_new = f_out.get()
            j_it, f_it = j_new, f_new
        j, f = j_it, f_it
        hub[k + 1] = physical(f, j)
        junc[k + 1] = j.reshape(3, 6)
        if has_az:
            az[k + 1] = rotor.get("rotor.azimuth")
        result.completed = k + 1
        if not (np.all(np.isfinite(f)) and np.all(np.isfinite(j))) or max(np.max(np.abs(f)), np.max(np.abs(j))) > limit:
            result.diverged = True
            result.message = f"diverged at step {k + 1} (t = {ts[k + 1]:.6g} s)"
            break
    return result
