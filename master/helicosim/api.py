"""`helicosim.run` (this module's `run`): one coupled (or rigid-hub) run of a scenario, as a Python call.

    result = helicosim.run("scenarios/hover.toml", overrides=["flight.theta0=0.12"])
    result.converged, result.iterations, result.residual_history, result.hub_loads, ...

The run builds (or reuses) the FMUs, checks a fuselage FMU against the junction contract,
sets the rotor's parameters, runs the partition iteration (paper section 3: coupling.py),
writes the MCAP log and, if asked, the summary JSON, and returns a `RunResult`. It
reaches the models only through FMI. `cosim run` is this call plus a progress display and
exit codes (cli.py); sweeps, notebooks, tests and benchmarks call it directly.

Errors: bad input raises InputError (before any FMU is built where the scenario is at
fault), a failed FMI call FmuError; a coupling that does not converge is not an error:
the result says so (`converged` False, `status` "not-converged"). An interrupted run
(`should_stop()` true) returns status "interrupted". In every case the MCAP log is closed
with its last status.
"""

from __future__ import annotations

import json
import platform
import sys
import time
from dataclasses import dataclass, field
from importlib import metadata as importlib_metadata
from pathlib import Path
from typing import Any, Callable

import numpy as np

from .errors import FmuError, InputError
from .scenario import Scenario, load_scenario, load_scenario_data, rotor_parameters

DEFAULT_FMU_DIR = Path("build") / "fmus"

# progress(event, data): "start" {configuration, acceleration, tolerance, harmonics},
# "iteration" {iteration, residual (None in rigid-hub), relaxation, newton}
Progress = Callable[[str, dict], None]


@dataclass
class RunResult:
    """The outcome of `run` (SciPy-like: `converged`/`success`, `message`, `iterations`/`nit`).

    hub_loads: (6, 2N+1) coefficients (helicosim_fmi.fourier layout, contract.HUB_LOADS
    order), the loads on the fuselage in R0; junction: (6, 2N+1) junction motion
    (contract.JUNCTION order; zeros in rigid-hub); blade: {quantity: (N_b, 2N+1)};
    scalars: rotor.thrust, rotor.mu, ...; summary: the summary JSON as a dict.
    """

    converged: bool
    status: str                  # "converged" | "not-converged" | "interrupted"
    message: str
    iterations: int
    residual: float
    residual_history: list[float]
    hub_loads: np.ndarray | None
    junction: np.ndarray | None
    blade: dict[str, np.ndarray]
    scalars: dict[str, float]
    summary: dict
    mcap: Path
    summary_path: Path | None
    scenario: Scenario
    coupling: Any = None         # the coupling.CouplingResult
    timing: dict[str, float] = field(default_factory=dict)   # build, rotor, fuselage, master, total [s]
    fmi_calls: dict[str, int] = field(default_factory=dict)
    # receptance-qn: the rotor Jacobian the run used last (on the receptance's coefficient
    # index), to start a neighbouring point from (`run(..., rotor_jacobian0=...)`); else None
    rotor_jacobian: np.ndarray | None = None

    @property
    def success(self) -> bool:
        return self.converged

    @property
    def nit(self) -> int:
        return self.iterations

    def __repr__(self):
        return (f"RunResult(converged={self.converged}, status={self.status!r}, "
                f"iterations={self.iterations}, residual={self.residual:.3e}, "
                f"message={self.message!r})")


def versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for dist in ("helicosim", "fmpy", "pythonfmu", "mcap", "numpy", "scipy", "rich"):
        try:
            out[dist] = importlib_metadata.version(dist)
        except importlib_metadata.PackageNotFoundError:
            if dist == "helicosim":
                from . import __version__
                out[dist] = __version__ + " (not installed)"
    return out


def as_scenario(scenario, overrides=(), cwd: Path | None = None) -> Scenario:
    """A Scenario from a path, a TOML string, a dict (nested tables or dotted keys) or a
    Scenario. A string with a newline or '=' is TOML text; paths in text or a dict are
    relative to `cwd`."""
    if isinstance(scenario, Scenario):
        if overrides:
            raise ValueError("overrides apply to a scenario file, text or dict, not a loaded Scenario")
        return scenario
    if isinstance(scenario, dict):
        return load_scenario_data(scenario, overrides, cwd=cwd)
    if isinstance(scenario, str) and ("\n" in scenario or "=" in scenario):
        return load_scenario_data(scenario, overrides, cwd=cwd)
    return load_scenario(scenario, overrides, purpose="run", cwd=cwd)


def obtain_fmus(scenario: Scenario, fmu_dir=DEFAULT_FMU_DIR, rotor_fmu=None):
    """Paths of the rotor FMU and (coupled) the fuselage FMU: given, or built/reused."""
    from . import build
    fmu_dir = Path(fmu_dir)
    if rotor_fmu:
        rotor = Path(rotor_fmu).resolve()
        if not rotor.is_file():
            raise InputError("--rotor-fmu", None, f"file not found: {rotor}")
    else:
        rotor = Path(build.build_rotor(fmu_dir))
    fuselage = None
    if scenario.configuration == "coupled":
        if scenario["fuselage.fmu"] is not None:
            fuselage = Path(scenario["fuselage.fmu"])
        else:
            fuselage = Path(build.build_fuselage(Path(scenario["fuselage.airframe"]), fmu_dir))
    return rotor, fuselage


def _receptance_qn(rotor, fuselage, model: str, omega: float, n: int, mask, log, use_fmu: bool,
                   jacobian0=None, used=None):
    """The receptance quasi-Newton (docs/coupling.md): the fuselage's receptance probed
    through FMI, the prior rotor Jacobian from the rotor's inertia outputs. `jacobian0`: a
    rotor Jacobian given by the caller, used instead of the rotor FMU's own the first time the
    iteration asks for one (the FMU's own again when an iteration is slow); `used` (a dict)
    receives the last Jacobian used, as "J"."""
    from . import interface_inertia, receptance
    from .acceleration import ReceptanceQN

    rec = receptance.probe(fuselage, n, mask)
    inertia = (interface_inertia.rotor_inertia(rotor.fmu) if model != "none" else np.zeros((6, 6)))
    log.metadata("helicosim.receptance", {
        "probes": str(rec.probes), "seconds": f"{rec.seconds:.6f}", "rotor_inertia": model,
        "M": json.dumps(inertia.tolist())})
    used = {} if used is None else used
    m = len(rec.index)
    # the caller's Jacobian, taken by the first request only
    given = [np.asarray(jacobian0, dtype=float)] if np.shape(jacobian0) == (m, m) else []

    def rotor_jacobian():
        J = given.pop() if given else rotor.jacobian(rec.index)
        if J is not None:
            used["J"] = J
        return J

    if given:
        log.metadata("helicosim.rotor_jacobian0", {"given": "true", "size": str(m)})
    return ReceptanceQN(rec, receptance.inertia_jacobian(inertia, omega, n, rec.index),
                        rotor_jacobian=rotor_jacobian if use_fmu else None)


def run(scenario, overrides=None, progress: Progress | None = None, *, mcap=None, summary=None,
        fmu_dir=DEFAULT_FMU_DIR, rotor_fmu=None, should_stop: Callable[[], bool] | None = None,
        cwd=None, junction0=None, rotor_jacobian0=None) -> RunResult:
    """Run a scenario (path, TOML text, dict or Scenario) with `--set`-style overrides
    ("key=value" strings). `mcap`/`summary` override output.mcap/output.summary.
    `junction0`: the partition iteration's initial junction motion ((6, 2N+1) coefficients,
    e.g. a neighbouring point's `RunResult.junction`: a warm start); None starts from the
    undeformed junction (ignored in rigid-hub). `rotor_jacobian0`: with receptance-qn and
    `coupling.rotor_jacobian = "fmu"`, the rotor Jacobian to take first instead of the rotor
    FMU's directional derivatives (a neighbouring point's `RunResult.rotor_jacobian`: it
    changes the iteration's path, not its fixed point; the FMU's own is taken when an
    iteration is slow); ignored when its shape does not fit."""
    from helicosim_fmi import contract, fourier

    from . import interface_inertia
    from .acceleration import make_acceleration
    from .contract import check_fuselage_fmu
    from .convergence import RelativeChange
    from .coupling import PartitionIteration
    from .fmu import Fmu, sha256_file
    from .mcap_log import RunLog
    from .periodic_fmus import FuselagePeriodic, RotorPeriodic
    from .summary import build_summary, write_summary
    from .trim import CONTROLS, TrimNewton, TrimSpec

    scenario = as_scenario(scenario, list(overrides or []), cwd=Path(cwd) if cwd else None)
    should_stop = should_stop or (lambda: False)
    emit = progress or (lambda event, data: None)
    mcap_path = Path(mcap).resolve() if mcap else Path(scenario["output.mcap"])
    summary_path = Path(summary).resolve() if summary else scenario["output.summary"]
    omega = scenario["rotor.omega"]
    period = 2.0 * np.pi / omega
    n = scenario["solver.harmonics"]
    blades = scenario["rotor.blades"]
    tol = scenario["coupling.tolerance"]

    t_start = time.perf_counter()
    try:
        log = RunLog(mcap_path)
    except OSError as exc:
        raise InputError("--mcap" if mcap else str(scenario.path), "output.mcap",
                         f"cannot write {mcap_path}: {exc.strerror or exc}") from None
    fmus: list[Fmu] = []
    try:
        log.status("running", f"cosim run {scenario.path}", t=0.0)
        t0 = time.perf_counter()
        rotor_path, fuselage_path = obtain_fmus(scenario, fmu_dir, rotor_fmu)
        t_build = time.perf_counter() - t0
        if fuselage_path is not None:
            problems = check_fuselage_fmu(fuselage_path)
            if problems:
                raise InputError(fuselage_path, None, "does not meet the fuselage junction contract: "
                                 + "; ".join(problems))
        meta = {"scenario_path": str(scenario.path.resolve()), "scenario_text": scenario.text,
                "overrides": json.dumps(scenario.overrides),
                "values": json.dumps({k: (str(v) if isinstance(v, Path) else v)
                                      for k, v in scenario.values.items()}),
                "versions": json.dumps(versions()), "command": json.dumps(sys.argv),
                "fmu.rotor.path": str(rotor_path), "fmu.rotor.sha256": sha256_file(rotor_path)}
        if fuselage_path is not None:
            meta["fmu.fuselage.path"] = str(fuselage_path)
            meta["fmu.fuselage.sha256"] = sha256_file(fuselage_path)
        log.metadata("helicosim", meta)
        if scenario["coupling.mode"] == "transient":
            from .transient_coupling import run_scenario
            return run_scenario(scenario, rotor_path, fuselage_path, log, fmus, emit, should_stop,
                                mcap_path, summary_path, t_start, t_build, fmu_dir=fmu_dir)

        rotor_fmu_ = Fmu(rotor_path, role="rotor")
        fmus.append(rotor_fmu_)
        params = {"mode": "periodic", **rotor_parameters(scenario)}
        split, split_note = interface_inertia.choose(scenario["coupling.interface_inertia"],
                                                     rotor_fmu_, fuselage_path)
        if split:
            params.update(interface_inertia.rotor_parameters(scenario["coupling.interface_inertia"]))
        damped, damping_note = interface_inertia.choose_damping(scenario["coupling.interface_damping"], split,
                                                                rotor_fmu_, fuselage_path)
        if damped:
            params[contract.ROTOR_DAMPING_REMOVED] = True
        qn = scenario["coupling.acceleration"] == "receptance-qn" and fuselage_path is not None
        qn_fmu_jacobian = (qn and scenario["coupling.rotor_jacobian"] == "fmu"
                           and rotor_fmu_.provides_directional_derivative)
        # the inertia prior only matters without the rotor's own derivative (and costs a
        # linearization of the blade at initialization for the dynamic inertias)
        qn_model = scenario["coupling.rotor_inertia"] if qn and not split and not qn_fmu_jacobian else "none"
        if qn_model != "none" and not rotor_fmu_.has(contract.rotor_inertia_names()[0]):
            qn_model = "none"           # a rotor FMU without rotor.inertia.*: a zero prior
        if qn_model != "none" and qn_model != "rigid-body":
            if rotor_fmu_.has(contract.ROTOR_INERTIA_MODEL):
                params[contract.ROTOR_INERTIA_MODEL] = qn_model
            else:
                qn_model = "none"
        used = rotor_fmu_.set_parameters(params)
        log.metadata("helicosim.rotor_parameters", {
            "set": json.dumps(sorted(used)),
            "not_in_fmu": json.dumps(sorted(k for k, v in params.items()
                                            if v is not None and k not in used))})
        rotor_fmu_.initialize(0.0)
        inertia = interface_inertia.rotor_inertia(rotor_fmu_) if split else None
        damping = interface_inertia.rotor_damping(rotor_fmu_) if damped else None
        log.metadata("helicosim.interface_damping", {"moved": str(damped), "note": damping_note})
        log.metadata("helicosim.interface_inertia", {
            "placement": scenario["coupling.interface_inertia"] if split else "rotor", "note": split_note,
            "M_rr": json.dumps(inertia.tolist() if split else None)})
        rotor = RotorPeriodic(rotor_fmu_, n, blades, omega)
        fuselage = None
        if fuselage_path is not None:
            fus_fmu = Fmu(fuselage_path, role="fuselage")
            fmus.append(fus_fmu)
            fus_fmu.set_parameters({"mode": "periodic", "omega": omega, "harmonics": n,
                                    **(interface_inertia.fuselage_parameters(inertia) if split else {}),
                                    **(interface_inertia.fuselage_damping_parameters(damping) if damped else {})})
            fus_fmu.initialize(0.0)
            fuselage = FuselagePeriodic(fus_fmu, n, omega)

        def on_iteration(k, residual, relaxation, newton):
            emit("iteration", {"iteration": k, "residual": residual, "relaxation": relaxation,
                               "newton": newton})
            if residual is not None:
                log.iteration(k, residual, relaxation, (k - 1) * period, newton)

        emit("start", {"configuration": scenario.configuration, "tolerance": tol, "harmonics": n,
                       "acceleration": scenario["coupling.acceleration"]})
        trim = None
        spec = TrimSpec.from_scenario(scenario)
        if spec is not None:
            trim = TrimNewton(spec, {k: scenario[k] for k in CONTROLS})
        mask = (fourier.blade_passage_mask(n, blades) if scenario["coupling.filter"] == "blade-passage"
                else None)
        jacobian_used: dict = {}
        if qn:
            acceleration = _receptance_qn(rotor, fuselage, qn_model, omega, n, mask, log,
                                          qn_fmu_jacobian, rotor_jacobian0, jacobian_used)
        elif fuselage is None:       # rigid hub: no partition iteration to accelerate
            acceleration = make_acceleration("none", scenario["coupling.relaxation"])
        else:
            acceleration = make_acceleration(scenario["coupling.acceleration"], scenario["coupling.relaxation"])
        scheme = PartitionIteration(
            rotor, fuselage, acceleration,
            RelativeChange(tol), scenario["coupling.max_iterations"],
            callback=on_iteration, should_stop=should_stop, harmonic_mask=mask, trim=trim,
            trim_callback=lambda entry: log.trim_iteration(entry, (entry["iteration"] - 1) * period),
            junction0=junction0)
        result = scheme.run()
        if split and result.hub_loads is not None:     # the physical hub loads for the results
            result.hub_loads = interface_inertia.physical_hub_loads(
                result.hub_loads, rotor.last_input, inertia, omega, mask, damping=damping)

        summary_data = build_summary(result)
        if result.status != "interrupted":
            log.periodic(result, scenario["solver.steps_per_rev"], blades)
            if summary_path is not None:
                try:
                    write_summary(result, summary_path)
                except OSError as exc:
                    raise InputError("--summary" if summary else str(scenario.path), "output.summary",
                                     f"cannot write {summary_path}: {exc.strerror or exc}") from None
        if result.status == "interrupted":
            log.status("interrupted", "interrupted by the user")
        elif result.success:
            log.status("converged", result.message)
        else:
            log.status("not-converged", result.message + "; residual history: "
                       + ", ".join(f"{r:.3e}" for r in result.residual_history)
                       + ("; trim residual history: " + ", ".join(
                           f"{r:.3e}" for r in result.trim["residual_history"])
                          if result.trim else ""))
        t_rotor = fmus[0].fmi_time
        t_fus = fmus[1].fmi_time if len(fmus) > 1 else 0.0
        t_all = time.perf_counter() - t_start
        return RunResult(
            converged=bool(result.success), status=result.status, message=result.message,
            iterations=result.nit, residual=result.residual,
            residual_history=list(result.residual_history), hub_loads=result.hub_loads,
            junction=result.junction, blade=result.blade, scalars=result.scalars,
            summary=summary_data, mcap=mcap_path,
            summary_path=summary_path if result.status != "interrupted" else None,
            scenario=scenario, coupling=result,
            timing={"build": t_build, "rotor": t_rotor, "fuselage": t_fus,
                    "master": t_all - t_build - t_rotor - t_fus, "total": t_all},
            fmi_calls={"rotor": fmus[0].fmi_calls, "fuselage": fmus[1].fmi_calls if len(fmus) > 1 else 0},
            rotor_jacobian=jacobian_used.get("J"))
    except BaseException as exc:
        if should_stop() or isinstance(exc, KeyboardInterrupt):
            log.status("interrupted", f"interrupted by the user; {exc}".rstrip("; "))
        elif isinstance(exc, (InputError, FmuError)):
            log.status("failed", str(exc))
        else:
            log.status("failed", f"internal error: {exc.__class__.__name__}: {exc}")
        raise
    finally:
        for f in fmus:
            try:
                f.close()
            except Exception:
                pass
        log.close()
