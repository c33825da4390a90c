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
from pathlib import Path

import numpy as np
from helicosim_fmi import contract

from .errors import FmuError
from .fmu import Fmu

ORDERS = ("jacobi", "gauss-seidel")
# what an FMU's failed doStep says when the march itself diverged (helicosim_rotor's
# TransientStepError, the slaves' non-finite checks)
DIVERGENCE_MARKS = ("TransientStepError", "diverged", "non-finite")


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
          events=None, limit: float = 1e12, on_step=None, should_stop=None,
          damping: np.ndarray | None = None, mass_exchange: bool = False) -> TransientResult:
    """March `steps` fixed steps of size h; both FMUs initialized in mode "transient".

    inertia: the M_rr moved to the fuselage (None: no split), used to report the physical
    hub loads F_hub = F_exchanged - M_rr a_junction. events: [(time, callable(t))], called
    before the first step at or after `time` (e.g. a control step). A run whose hub loads
    or junction motion exceed `limit` (or are not finite) stops as diverged.
    on_step(k, t, hub (6,), junction (3, 6), azimuth) after every step; should_stop() true
    stops the march (result.extra["interrupted"]). mass_exchange: the rotor's inertia follows
    its blade state (hub.inertia_model = "current"): its rotor.inertia.* go to the fuselage's
    junction.mass_input.* at every step like the hub loads (Jacobi: those of t_k;
    Gauss-Seidel: the rotor's new ones), and the physical hub loads subtract the rotor's
    current matrix instead of `inertia` (result.extra["inertia"]: (steps + 1, 6, 6))."""
    if order not in ORDERS:
        raise ValueError(f"order must be one of {ORDERS}, got {order!r}")
    jnames = [f"junction.{k}.{c}" for k in contract.JUNCTION_KINDS for c in contract.JUNCTION]
    hnames = [f"hub.{L}" for L in contract.HUB_LOADS]
    r_in, r_out = rotor.real_group(jnames), rotor.real_group(hnames)
    f_in, f_out = fuselage.real_group(hnames), fuselage.real_group(jnames)
    has_az = rotor.has("rotor.azimuth")
    if mass_exchange:
        rm_out = rotor.real_group(contract.rotor_inertia_names())
        fm_in = fuselage.real_group(contract.junction_mass_input_names())
        mass = np.asarray(rm_out.get(), dtype=float)     # the rotor's inertia at t_k
        mass_hist = np.full((steps + 1, 6, 6), np.nan)
        mass_hist[0] = contract.inertia_matrix(mass)
    states = (_State(rotor), _State(fuselage)) if iterations > 1 else None
    pending = sorted(events or [], key=lambda e: e[0])

    ts = t0 + h * np.arange(steps + 1)
    hub = np.full((steps + 1, 6), np.nan)
    junc = np.full((steps + 1, 3, 6), np.nan)
    az = np.full(steps + 1, np.nan)
    j = np.asarray(f_out.get(), dtype=float)     # junction motion at t_k (the fuselage's outputs
    f = np.asarray(r_out.get(), dtype=float)     # after initialization), exchanged hub loads at t_k
    junc[0] = 0.0
    result = TransientResult(ts, hub, junc, az, 0)
    if mass_exchange:
        result.extra["inertia"] = mass_hist

    def physical(f_exch, jm):
        m = contract.inertia_matrix(mass) if mass_exchange else inertia    # the matrix removed
        return (f_exch - (m @ jm[12:18] if m is not None else 0.0)
                - (damping @ jm[6:12] if damping is not None else 0.0))

    for k in range(steps):
        t = ts[k]
        if should_stop is not None and should_stop():
            result.extra["interrupted"] = True
            break
        while pending and pending[0][0] <= t + 1e-12 * h:
            pending.pop(0)[1](t)
        if states:
            for s in states:
                s.save()
        j_it, f_it = j, f
        m_it = mass if mass_exchange else None
        try:
            for it in range(iterations):
                if it:
                    for s in states:
                        s.restore()
                if order == "jacobi":
                    r_in.set(j_it if it else j)
                    f_in.set(f_it if it else f)
                    if mass_exchange:
                        fm_in.set(m_it)
                    rotor.do_step(t, h)
                    fuselage.do_step(t, h)
                    f_new, j_new = r_out.get(), f_out.get()
                    m_new = rm_out.get() if mass_exchange else None
                else:
                    r_in.set(j_it if it else j)
                    rotor.do_step(t, h)
                    f_new = r_out.get()
                    f_in.set(f_new)
                    if mass_exchange:
                        m_new = rm_out.get()
                        fm_in.set(m_new)
                    else:
                        m_new = None
                    fuselage.do_step(t, h)
                    j_new = f_out.get()
                j_it, f_it, m_it = j_new, f_new, m_new
        except FmuError as exc:
            # the rotor's implicit step fails on a growing motion (its Newton iteration stops
            # converging, or its response turns non-finite): the march diverged (exit 3)
            if not any(s in str(exc) for s in DIVERGENCE_MARKS):
                raise
            result.diverged = True
            result.message = f"diverged at step {k + 1} (t = {ts[k + 1]:.6g} s): {exc}"
            break
        j, f = j_it, f_it
        if mass_exchange:
            mass = np.asarray(m_it, dtype=float)
            mass_hist[k + 1] = contract.inertia_matrix(mass)
        hub[k + 1] = physical(f, j)
        junc[k + 1] = j.reshape(3, 6)
        if has_az:
            az[k + 1] = rotor.get("rotor.azimuth")
        result.completed = k + 1
        if on_step is not None:
            on_step(k + 1, ts[k + 1], hub[k + 1], junc[k + 1], az[k + 1])
        if not (np.all(np.isfinite(f)) and np.all(np.isfinite(j))) or max(np.max(np.abs(f)), np.max(np.abs(j))) > limit:
            result.diverged = True
            result.message = f"diverged at step {k + 1} (t = {ts[k + 1]:.6g} s)"
            break
    return result


def fuselage_transient_parameters(scenario, fuselage: Fmu | None = None) -> dict:
    """The fuselage FMU's optional transient parameters of a scenario (transient.rho_inf;
    transient.start stays at its default, "static"), those the FMU has when `fuselage` is
    given (a third-party fuselage FMU may have none)."""
    out = {contract.FUSELAGE_TRANSIENT_RHO_INF: float(scenario["transient.rho_inf"])}
    return {k: v for k, v in out.items() if fuselage is None or fuselage.has(k)}


def control_events(events, rotor: Fmu, h: float, on_set=None) -> list:
    """march() events of `[[transient.events]]` rows {time, key, value, ramp}: the tunable
    rotor control `key` goes from its value when the event starts to `value`, linearly over
    `ramp` seconds (0: a step at the first communication point at or after `time`). A ramp
    sets the control at every communication point t in [time, time + ramp], to the value
    at the middle of the step that follows (t + h/2, clipped to the ramp's end). on_set(t,
    key, value) after every change (the MCAP log)."""
    out = []
    for ev in sorted(events or (), key=lambda e: e["time"]):
        t0, key, target, ramp = float(ev["time"]), ev["key"], float(ev["value"]), float(ev.get("ramp", 0.0))
        start = {}

        def apply(t, t0=t0, key=key, target=target, ramp=ramp, start=start):
            if "v" not in start:
                start["v"] = float(rotor.get(key))
            frac = 1.0 if ramp <= 0 else min(1.0, max(0.0, (t + 0.5 * h - t0) / ramp))
            value = start["v"] + frac * (target - start["v"])
            rotor.set_parameters({key: value})
            if on_set is not None:
                on_set(t, key, value)

        n = 0 if ramp <= 0 else int(np.ceil(ramp / h - 1e-9))
        out += [(t0 + i * h, apply) for i in range(n + 1)]
    return out


def run_scenario(scenario, rotor_path, fuselage_path, log, fmus, emit, should_stop, mcap_path,
                 summary_path, t_start, t_build, fmu_dir=None):
    """`helicosim.run` of a scenario with coupling.mode = "transient" (called from api.run,
    which closes `fmus` and the log's status on failure): both FMUs in mode "transient",
    `transient.revolutions` revolutions of `transient.steps_per_rev` fixed steps in
    `transient.order`, every step logged to the MCAP file (/rotor/hub_loads,
    /fuselage/junction, /rotor/azimuth), and the last revolution's harmonics as the
    result (summary JSON: the periodic run's keys plus "transient"). The rotor's inertia
    placement is coupling.interface_inertia's. A diverged march is "not-converged"."""
    import json
    import time

    from helicosim_fmi import fourier

    from . import interface_inertia
    from .api import RunResult
    from .coupling import CouplingResult
    from .errors import InputError
    from .scenario import rotor_parameters
    from .summary import _clean, build_summary

    omega = scenario["rotor.omega"]
    n = scenario["solver.harmonics"]
    spr = scenario["transient.steps_per_rev"]
    revs = scenario["transient.revolutions"]
    order = scenario["transient.order"]
    iterations = scenario["transient.iterations"]
    h = 2.0 * np.pi / omega / spr
    steps = revs * spr

    rotor = Fmu(rotor_path, role="rotor")
    fmus.append(rotor)
    params = {"mode": "transient", **rotor_parameters(scenario)}
    split, note = interface_inertia.choose(scenario["coupling.interface_inertia"], rotor, fuselage_path)
    if split:
        params.update(interface_inertia.rotor_parameters(scenario["coupling.interface_inertia"],
                                                         h * scenario["transient.inertia_step_fraction"]))
    damped, damping_note = interface_inertia.choose_damping(scenario["coupling.interface_damping"], split,
                                                            rotor, fuselage_path)
    if damped:
        params[contract.ROTOR_DAMPING_REMOVED] = True
    rotor.set_parameters(params)
    rotor.initialize(0.0)
    inertia = interface_inertia.rotor_inertia(rotor) if split else None
    damping = interface_inertia.rotor_damping(rotor) if damped else None
    # "fuselage-current": the rotor's inertia follows its blades, exchanged every step
    # (the fuselage's junction.mass.* = the start state's, factorized; its inputs the current)
    current = split and scenario["coupling.interface_inertia"] == interface_inertia.CURRENT
    log.metadata("helicosim.interface_damping", {"moved": str(damped), "note": damping_note,
                                                 "C_inf": json.dumps(damping.tolist() if damped else None)})
    log.metadata("helicosim.interface_inertia", {
        "placement": scenario["coupling.interface_inertia"] if split else "rotor", "note": note,
        "M_rr": json.dumps(inertia.tolist() if split else None)})
    fus = Fmu(fuselage_path, role="fuselage")
    fmus.append(fus)
    fus.set_parameters({"mode": "transient", "omega": omega, "harmonics": n,
                        **(interface_inertia.fuselage_parameters(inertia) if split else {}),
                        **(interface_inertia.fuselage_damping_parameters(damping) if damped else {}),
                        **({contract.FUSELAGE_MASS_FROM_INPUT: True} if current else {}),
                        **fuselage_transient_parameters(scenario, fus)})
    fus.initialize(0.0)
    log.metadata("helicosim.transient", {"steps_per_rev": str(spr), "revolutions": str(revs),
                                         "order": order, "iterations": str(iterations), "h": repr(h)})
    emit("transient-start", {"revolutions": revs, "steps_per_rev": spr, "order": order,
                             "iterations": iterations,
                             "interface_inertia": scenario["coupling.interface_inertia"] if split else "rotor"})
    fz = []

    def on_step(k, t, hub, junction, azimuth):
        log.transient_step(k, t, hub, junction, azimuth)
        fz.append(hub[2])
        if k % spr == 0:
            emit("transient-revolution", {"revolution": k // spr, "Fz": float(np.mean(fz[-spr:]))})

    t0 = time.perf_counter()
    events = control_events(scenario["transient.events"], rotor, h,
                            on_set=lambda t, key, value: log.transient_event(t, key, value))
    res = march(rotor, fus, h, steps, order=order, iterations=iterations, inertia=inertia,
                events=events, on_step=on_step, should_stop=should_stop, damping=damping,
                mass_exchange=current)
    wall = time.perf_counter() - t0
    interrupted = bool(res.extra.get("interrupted"))
    done = res.completed == steps and not res.diverged
    hub_c = junc_c = None
    periodicity = None
    if done:
        def rev(a, end):
            # the revolution ending at step `end`, reordered to start at psi = 0 (the step
            # end t = end h is psi = 0 mod 2 pi): psi_j = 2 pi j / spr
            return np.roll(a[end - spr + 1:end + 1], 1, axis=0)

        hub_c = fourier.from_samples(rev(res.hub, steps), n, axis=0)
        junc_c = fourier.from_samples(rev(res.junction[:, 0], steps), n, axis=0)
        if revs >= 2:
            prev = fourier.from_samples(rev(res.hub, steps - spr), n, axis=0)
            periodicity = float(np.max(np.abs(hub_c - prev)) / max(np.max(np.abs(hub_c)), 1e-300))
    if interrupted:
        status, message = "interrupted", "interrupted by the user"
    elif done:
        status, message = "converged", (f"transient: {revs} revolutions of {spr} steps ({order}, "
                                        f"{iterations} pass(es)/step); last two revolutions' hub-load "
                                        f"harmonics differ by {periodicity if periodicity is not None else float('nan'):.3e}")
    else:
        status, message = "not-converged", (f"transient coupling {res.message or 'stopped'}; the step "
                                            f"(transient.steps_per_rev = {spr}) or the order may be beyond "
                                            f"the stability limit (docs/interface-inertia.md)")
    result = CouplingResult(
        success=done, status=status, message=message, nit=res.completed,
        residual=periodicity if periodicity is not None else float("nan"),
        residual_history=[], configuration="coupled", harmonics=n, omega=omega,
        hub_loads=hub_c, junction=junc_c, blade={}, scalars={},
        time_rotor=rotor.fmi_time, time_fuselage=fus.fmi_time, time_total=wall)
    result.transient = res             # the step histories (TransientResult)
    periodic = None
    if done and scenario["transient.compare_periodic"]:
        periodic = compare_periodic(scenario, hub_c, mcap_path, fmu_dir, rotor_path)
    summary = build_summary(result)
    summary["transient"] = _clean({
        "steps_per_rev": spr, "revolutions": revs, "order": order, "iterations": iterations,
        "step": h, "steps_done": res.completed, "diverged": res.diverged, "periodicity": periodicity,
        "interface_inertia": scenario["coupling.interface_inertia"] if split else "rotor",
        "interface_damping": damped,
        "wall_time": wall, "real_time_factor": res.completed * h / wall if wall > 0 else None,
        "periodic": periodic})
    if summary_path is not None and not interrupted:
        try:
            Path(summary_path).write_text(json.dumps(summary, indent=2) + "\n")
        except OSError as exc:
            raise InputError(str(scenario.path), "output.summary",
                             f"cannot write {summary_path}: {exc.strerror or exc}") from None
    if interrupted:
        log.status("interrupted", "interrupted by the user")
    elif done:
        log.status("converged", message)
    else:
        log.status("not-converged", message)
    t_all = time.perf_counter() - t_start
    return RunResult(
        converged=done, status=status, message=message, iterations=res.completed,
        residual=result.residual, residual_history=[], hub_loads=hub_c, junction=junc_c, blade={},
        scalars={}, summary=summary, mcap=mcap_path,
        summary_path=summary_path if not interrupted else None, scenario=scenario, coupling=result,
        timing={"build": t_build, "rotor": rotor.fmi_time, "fuselage": fus.fmi_time,
                "master": t_all - t_build - rotor.fmi_time - fus.fmi_time, "total": t_all},
        fmi_calls={"rotor": rotor.fmi_calls, "fuselage": fus.fmi_calls})


def compare_periodic(scenario, hub_c, mcap_path, fmu_dir, rotor_path) -> dict:
    """The periodic partition iteration of the same scenario (coupling.mode = periodic, its
    own MCAP file beside the transient's) and the difference of the transient's last
    revolution to it: per hub load, max |coefficient difference| over the largest periodic
    coefficient of the forces (Fx, Fy, Fz) or of the moments (Mx, My, Mz): the in-plane loads
    of a hover are near zero and would not make a scale of their own."""
    from helicosim_fmi import contract

    from .api import DEFAULT_FMU_DIR, run
    from .scenario import load_scenario_data
    sc = load_scenario_data(scenario.text, list(scenario.overrides) + ["coupling.mode=periodic"],
                            cwd=scenario.path.parent)
    p = run(sc, mcap=Path(mcap_path).with_suffix(".periodic.mcap"), fmu_dir=fmu_dir or DEFAULT_FMU_DIR,
            rotor_fmu=rotor_path)
    out = {"converged": p.converged, "iterations": p.iterations, "hub_loads_difference": None}
    if p.converged and p.hub_loads is not None:
        ref = p.hub_loads
        scale = [max(np.max(np.abs(ref[:3])), 1e-300)] * 3 + [max(np.max(np.abs(ref[3:])), 1e-300)] * 3
        out["hub_loads_difference"] = {
            L: float(np.max(np.abs(hub_c[i] - ref[i])) / scale[i]) for i, L in enumerate(contract.HUB_LOADS)}
        out["Fz_mean"] = float(ref[2, 0])
    return out
