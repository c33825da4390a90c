"""The `cosim` command: run, build, modes, check, sweep.

Exit codes (contract): 0 converged / ok, 1 internal failure (the FMU's own message is
shown), 2 bad input (one line "FILE: KEY: problem", no traceback), 3 not converged,
130 interrupted (Ctrl-C, SIGINT), 143 terminated (SIGTERM, as batch schedulers and Dask
send it; the run stops the same way as on Ctrl-C).
"""

from __future__ import annotations

import argparse
import signal
import sys
import traceback
from pathlib import Path

# numpy, rich (display), fmpy, mcap, matplotlib and dask are imported inside the commands
# that use them, so `cosim --help` and `cosim run --help` start in a few tens of ms
# (docs/performance.md#start-up); helicosim.errors pulls in numpy through helicosim_fmi.

EXIT_OK, EXIT_FAILURE, EXIT_INPUT, EXIT_NOT_CONVERGED, EXIT_INTERRUPTED = 0, 1, 2, 3, 130
EXIT_TERMINATED = 128 + signal.SIGTERM

DEFAULT_FMU_DIR = Path("build") / "fmus"   # as helicosim.run's


def _repo_root() -> Path:
    return Path(__file__).resolve().parents[2]


class _Interrupt:
    """SIGINT and SIGTERM handler: the first signal asks the iteration to stop at the next
    FMU call boundary (an exception raised inside a pythonfmu slave would only come back as
    an FMU failure); a second one raises KeyboardInterrupt at once. Either way the run log
    is closed with status `interrupted`. Python's default SIGTERM action kills the process
    without closing anything (the MCAP then lacks its summary section)."""

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self):
        self.requested = False
        self.signum: int | None = None
        self._old: dict = {}

    def __call__(self, signum, frame):
        if self.requested:
            raise KeyboardInterrupt
        self.requested = True
        self.signum = signum

    @property
    def exit_code(self) -> int:
        return EXIT_TERMINATED if self.signum == signal.SIGTERM else EXIT_INTERRUPTED

    def __enter__(self):
        for sig in self.SIGNALS:
            try:
                self._old[sig] = signal.signal(sig, self)
            except ValueError:  # not the main thread
                pass
        return self

    def __exit__(self, *exc):
        for sig, old in self._old.items():
            signal.signal(sig, old)
        self._old = {}


# --------------------------------------------------------------------------- run

def _show_progress(event: str, data: dict) -> None:
    from . import display
    if event == "transient-start":
        display.console.print(f"transient coupling: {data['revolutions']} revolutions, "
                              f"{data['steps_per_rev']} steps/rev, {data['order']}, "
                              f"{data['iterations']} pass(es)/step, inertia: {data['interface_inertia']}")
        return
    if event == "transient-revolution":
        display.console.print(f"  revolution {data['revolution']}: mean Fz {data['Fz']:.6g} N")
        return
    if event == "start":
        display.console.print(f"partition iteration: {data['configuration']}, "
                              f"{data['acceleration']} acceleration, tolerance "
                              f"{data['tolerance']:g}, N = {data['harmonics']} harmonics")
        _show_progress.tolerance = data["tolerance"]
    elif data["residual"] is None:
        display.console.print("  rotor periodic solution (rigid hub)")
    else:
        display.progress_line(data["iteration"], data["residual"], data["relaxation"],
                              _show_progress.tolerance)


def cmd_run(args) -> int:
    """`cosim run`: helicosim.run with a progress display; the result becomes an exit code."""
    from . import display
    from .api import run
    from .errors import FmuError, InputError

    with _Interrupt() as interrupt:
        try:
            res = run(args.scenario, args.set or [], _show_progress, mcap=args.mcap,
                      summary=args.summary, fmu_dir=args.fmu_dir, rotor_fmu=args.rotor_fmu,
                      should_stop=lambda: interrupt.requested)
        except KeyboardInterrupt:
            display.error("interrupted")
            return interrupt.exit_code
        except (InputError, FmuError) as exc:
            if interrupt.requested:
                display.error("interrupted")
                return interrupt.exit_code
            display.error(str(exc))
            return EXIT_INPUT if isinstance(exc, InputError) else EXIT_FAILURE
        except Exception as exc:  # an internal bug: say so, keep the traceback for the report
            if interrupt.requested:
                display.error("interrupted")
                return interrupt.exit_code
            display.error(f"internal error: {exc.__class__.__name__}: {exc}")
            traceback.print_exc(file=sys.stderr)
            return EXIT_FAILURE
    if res.status == "interrupted":
        display.error("interrupted")
        return interrupt.exit_code
    display.final_table(res.coupling, res.scenario["rotor.blades"])
    trim = res.summary.get("trim")
    if trim:   # docs/trim.md
        display.console.print(
            f"trim: {'converged' if trim['converged'] else 'NOT converged'} in {trim['iterations']} "
            "iterations; " + ", ".join(f"{k} = {v:.6g}" for k, v in trim["controls"].items())
            + "; max |residual| " + f"{max(abs(v) for v in trim['residuals'].values()):.2e}")
    if res.converged:
        display.console.print(res.message)
        code = EXIT_OK
    else:
        display.residual_history(res.residual_history)
        display.error(res.message)
        code = EXIT_NOT_CONVERGED
    if res.summary_path is not None:
        display.console.print(f"summary: {res.summary_path}")
    display.console.print(f"log: {res.mcap}")
    t = res.timing
    display.console.print(
        f"timing: build {t['build']:.3f} s, rotor FMU {t['rotor']:.3f} s, fuselage FMU "
        f"{t['fuselage']:.3f} s, master {t['master']:.3f} s (FMI calls: rotor "
        f"{res.fmi_calls['rotor']}, fuselage {res.fmi_calls['fuselage']})")
    return code


# --------------------------------------------------------------------------- build

def cmd_build(args) -> int:
    from . import build as builder
    from .errors import InputError
    outdir = Path(args.output)
    airframes = [Path(a) for a in args.airframes]
    if not airframes:
        folder = _repo_root() / "fmus" / "fuselage" / "airframes"
        if not folder.is_dir():
            folder = Path("fmus") / "fuselage" / "airframes"
        airframes = sorted(folder.glob("*.toml"))
    for a in airframes:
        if not a.is_file():
            raise InputError(a, None, "file not found")
    print(Path(builder.build_rotor(outdir)))
    for a in airframes:
        print(Path(builder.build_fuselage(a, outdir)))
    return EXIT_OK


def cmd_export(args) -> int:
    """`cosim export`: the scenario's transient system as DIR/helicosim.ssp (ssp_export.py)."""
    from .ssp_export import export, read_export_info
    path = export(args.scenario, args.output, args.set or [], fmu_dir=args.fmu_dir, rotor_fmu=args.rotor_fmu)
    for note in read_export_info(path)["notes"]:
        print(f"note: {note}", file=sys.stderr)
    print(path)
    return EXIT_OK


# --------------------------------------------------------------------------- modes

def is_airframe_file(tree: dict) -> bool:
    """A TOML file is a scenario if it has any scenario top-level key (configuration,
    [rotor], [flight], [fuselage], [coupling], [output], [solver]) or is empty;
    otherwise (only other tables, e.g. nodes/masses/springs/junction) an airframe file."""
    from .scenario import SCENARIO_TOP_LEVEL
    if not tree or any(k in tree for k in SCENARIO_TOP_LEVEL):
        return False
    return True


def _omegas(args, scenario) -> list[float]:
    import numpy as np

    from .errors import InputError
    out: list[float] = []
    for group in args.omega or []:
        out.extend(group)
    if args.omega_range:
        a, b, n = args.omega_range
        try:
            count = int(n)
        except ValueError:
            count = -1
        if count < 1 or float(n) != count:
            raise InputError("--omega-range", None, f"N must be a positive integer, got {n}")
        out.extend(float(w) for w in np.linspace(float(a), float(b), count))
    if not out:
        out = [scenario["rotor.omega"]]
    bad = [w for w in out if not np.isfinite(w) or w < 0]
    if bad:
        raise InputError("--omega", None, f"rotor speeds must be finite and >= 0, got {bad}")
    return out


def _exit_of(ret) -> int:
    return EXIT_OK if ret is None else int(ret)


def cmd_modes(args) -> int:
    from .errors import InputError
    from .scenario import load_scenario, read_toml, rotor_parameters
    path = Path(args.path)
    _, tree = read_toml(path)
    if is_airframe_file(tree):
        if args.omega or args.omega_range or args.campbell or args.set:
            raise InputError(path, None, "is an airframe file: --omega, --omega-range, --campbell "
                             "and --set apply to scenarios only")
        from . import modes_airframe
        return _exit_of(modes_airframe.main(path, args.summary, args.png))
    if args.png:
        raise InputError(path, None, "is a scenario file: --png applies to airframe files "
                         "(use --campbell)")
    scenario = load_scenario(path, args.set or [], purpose="modes")
    omegas = _omegas(args, scenario)
    if scenario["rotor.blade.model"] != "elastic":
        raise InputError(path, "rotor.blade.model",
                         'cosim modes computes finite-element blade modes: set rotor.blade.model = '
                         '"elastic" with EI_flap, EI_lag, GJ and EA (or --set rotor.blade.model=elastic ...)')
    from . import modes_blade
    return _exit_of(modes_blade.main(rotor_parameters(scenario), omegas, args.summary, args.campbell))


# --------------------------------------------------------------------------- check

def cmd_check(args) -> int:
    from .errors import InputError
    path = Path(args.fmu)
    if not path.is_file():
        raise InputError(path, None, "file not found")
    from .contract import check_fuselage_fmu
    problems = check_fuselage_fmu(path)
    if problems:
        print(f"{path}: does not meet the fuselage junction contract "
              f"({len(problems)} problem{'s' if len(problems) != 1 else ''}):")
        for p in problems:
            print(f"  - {p}")
        return EXIT_INPUT
    from fmpy import read_model_description
    md = read_model_description(str(path))
    names = [v.name for v in md.modelVariables]
    stations = sorted({nm.split(".")[1] for nm in names if nm.startswith("station.")})
    print(f"{path}: meets the fuselage junction contract")
    print(f"  model {md.modelName!r}, FMI {md.fmiVersion}, {len(names)} variables, "
          f"stations: {', '.join(stations) if stations else 'none'}")
    return EXIT_OK


# --------------------------------------------------------------------------- sweep

def cmd_sweep(args) -> int:
    """`cosim sweep`: helicosim.sweep.run_sweep with a progress bar; exit 0 when every
    point converged, 3 when any failed, 130 when interrupted (Ctrl-C), 143 on SIGTERM."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    from . import display
    from .errors import InputError
    from .sweep import load_sweep, run_sweep

    if args.workers is not None and args.workers < 1:
        raise InputError("--workers", None, f"must be >= 1, got {args.workers}")
    if args.workers is not None and args.scheduler:
        raise InputError("--workers", None, "applies to the local cluster; an existing cluster "
                         "(--scheduler) has the workers it was started with")
    spec = load_sweep(args.sweep)          # every point validated before anything is built
    stop = {"requested": False}

    def on_signal(signum, frame):
        stop["requested"] = True
        stop.setdefault("signum", signum)

    old = {}
    for sig in (signal.SIGINT, signal.SIGTERM):
        try:
            old[sig] = signal.signal(sig, on_signal)
        except ValueError:    # not the main thread
            pass
    bar = Progress(TextColumn("[bold]{task.description}"), BarColumn(),
                   TextColumn("{task.completed}/{task.total} done, {task.fields[failed]} failed, "
                              "{task.fields[running]} running, {task.fields[eta]}"),
                   TimeElapsedColumn(), console=display.console, transient=False)
    task = bar.add_task(spec.name, total=len(spec.points), failed=0, running=0, eta="")

    def on_progress(event, data):
        if event == "start":
            bar.update(task, completed=data["skipped"])
            if data["skipped"]:
                display.console.print(f"resume: {data['skipped']} of {data['total']} points done")
            if data.get("stale"):
                display.console.print(f"resume: {data['stale']} converged points run again: their FMUs "
                                      "changed since (an airframe file, the model version)")
            display.console.print(f"{data['workers']} workers")
        elif event == "update":
            eta = data["eta"]
            bar.update(task, completed=data["done"], failed=data["failed"], running=data["running"],
                       eta="" if eta is None else f"{eta:.0f} s left")
        elif event == "point" and data["row"].get("status") != "converged":
            r = data["row"]
            bar.console.print(f"point {r['id']} ({r['origin']}): {r.get('status')}: {r.get('message')}")

    try:
        with bar:
            res = run_sweep(spec, args.output, scheduler=args.scheduler, workers=args.workers,
                            fmu_dir=args.fmu_dir, progress=on_progress,
                            should_stop=lambda: stop["requested"])
    finally:
        for sig, h in old.items():
            signal.signal(sig, h)
    display.console.print(f"{len(spec.points)} points: {res.ran} run, {res.skipped} already done, "
                          f"{res.failed} failed, {res.missing} missing ({res.wall_time:.1f} s)")
    display.console.print(f"results: {res.parquet}, {res.csv}")
    for p in res.plots:
        display.console.print(f"plot: {p}")
    if res.interrupted:
        display.error("interrupted: the finished points are kept; run the same command again to resume")
        return EXIT_TERMINATED if stop.get("signum") == signal.SIGTERM else EXIT_INTERRUPTED
    if res.failed or res.missing:
        display.error(f"{res.failed + res.missing} of {len(spec.points)} points did not converge "
                      f"or have no result (see results.csv, status and message)")
        return EXIT_NOT_CONVERGED
# --------------------------------------------------------------------------- plot

def cmd_plot(args) -> int:
    from . import plot
    print(plot.main(args.mcap, args.quantities, args.output))
    return EXIT_OK


# --------------------------------------------------------------------------- study

def cmd_study(args) -> int:
    from . import study
    study.main(args.output, quick=args.quick, fmu_dir=args.fmu_dir, jobs=args.jobs)
    return EXIT_OK


# --------------------------------------------------------------------------- main

def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="cosim", description="Coupled helicopter rotor-fuselage "
                                "aeroelastic analysis by partition iteration of FMUs.")
    sub = p.add_subparsers(dest="command", required=True)

    r = sub.add_parser("run", help="run a scenario (partition iteration of rotor and fuselage FMUs)")
    r.add_argument("scenario", help="scenario TOML file")
    r.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="override a scenario key by dotted path (repeatable); VALUE is a TOML value")
    r.add_argument("--summary", metavar="PATH", help="write the summary JSON here")
    r.add_argument("--mcap", metavar="PATH", help="write the MCAP log here (default output.mcap)")
    r.add_argument("--fmu-dir", default=str(DEFAULT_FMU_DIR), metavar="DIR",
                   help="where FMUs are built or reused (default build/fmus)")
    r.add_argument("--rotor-fmu", metavar="PATH", help="use this rotor FMU instead of building one")
    r.set_defaults(func=cmd_run)

    b = sub.add_parser("build", help="build the rotor FMU and one fuselage FMU per airframe")
    b.add_argument("airframes", nargs="*", metavar="AIRFRAME.toml",
                   help="airframe files (default: all of fmus/fuselage/airframes/)")
    b.add_argument("-o", "--output", default=str(DEFAULT_FMU_DIR), metavar="DIR",
                   help="output folder (default build/fmus)")
    b.set_defaults(func=cmd_build)

    e = sub.add_parser("export", help="write the scenario's transient system as an SSP file (DIR/helicosim.ssp)")
    e.add_argument("scenario", help="scenario TOML file")
    e.add_argument("-o", "--output", required=True, metavar="DIR", help="output folder")
    e.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a scenario key")
    e.add_argument("--fmu-dir", default=str(DEFAULT_FMU_DIR), metavar="DIR",
                   help="where the FMUs are built or reused")
    e.add_argument("--rotor-fmu", metavar="PATH", help="use this rotor FMU instead of building one")
    e.set_defaults(func=cmd_export)

    m = sub.add_parser("modes", help="blade modes of a scenario, or airframe modes of an airframe file")
    m.add_argument("path", help="scenario TOML or airframe TOML")
    m.add_argument("--omega", action="append", nargs="+", type=float, metavar="W",
                   help="rotor speed(s) in rad/s (repeatable; default the scenario's)")
    m.add_argument("--omega-range", nargs=3, metavar=("A", "B", "N"),
                   help="N rotor speeds from A to B rad/s")
    m.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a scenario key")
    m.add_argument("--summary", metavar="PATH", help="write the modes JSON here")
    m.add_argument("--campbell", metavar="PNG", help="draw the Campbell (fan) diagram")
    m.add_argument("--png", metavar="PNG", help="airframe: draw the lowest elastic mode shapes")
    m.set_defaults(func=cmd_modes)

    c = sub.add_parser("check", help="check a fuselage FMU against the junction contract")
    c.add_argument("fmu", metavar="FUSELAGE.fmu")
    c.set_defaults(func=cmd_check)

    w = sub.add_parser("sweep", help="run a sweep of a scenario over speeds, airframes and "
                       "parameters on Dask (local processes, or an existing cluster)")
    w.add_argument("sweep", metavar="SWEEP.toml", help="sweep file (docs/sweeps.md)")
    w.add_argument("-o", "--output", metavar="DIR",
                   help="output folder (default results/<sweep name>); an existing one is resumed")
    w.add_argument("--scheduler", metavar="ADDRESS",
                   help="an existing Dask scheduler, e.g. tcp://host:8786 (default: a local cluster)")
    w.add_argument("--workers", type=int, metavar="N",
                   help="local cluster: worker processes (default: the machine's cores)")
    w.add_argument("--fmu-dir", default=str(DEFAULT_FMU_DIR), metavar="DIR",
                   help="where the FMUs are built once, or reused (default build/fmus)")
    w.set_defaults(func=cmd_sweep)
    pl = sub.add_parser("plot", help="azimuth plots of logged quantities of a finished run")
    pl.add_argument("mcap", metavar="RUN.mcap")
    pl.add_argument("quantities", nargs="*", metavar="QUANTITY",
                    help="e.g. hub_loads.Fz blade.flap stations.pilot.az junction.acc.rx "
                         "(default: the hub loads and blade 1's flap)")
    pl.add_argument("-o", "--output", metavar="PNG", help="the PNG (default RUN.png beside the log)")
    pl.set_defaults(func=cmd_plot)

    st = sub.add_parser("study", help="the paper's coupled study: figures, CSVs, deviation table, claims")
    st.add_argument("name", choices=["paper"], help="the study (paper: Xiong & Yu section 5)")
    st.add_argument("-o", "--output", default="study", metavar="DIR", help="output folder (default study/)")
    st.add_argument("--quick", action="store_true", help="hover only, 4 elements, 24 steps a rev (tests)")
    st.add_argument("--jobs", type=int, default=2, metavar="N",
                    help="worker processes for the independent cases (default 2; 1: in this process)")
    st.add_argument("--fmu-dir", default=str(DEFAULT_FMU_DIR), metavar="DIR",
                    help="where FMUs are built or reused (default build/fmus)")
    st.set_defaults(func=cmd_study)
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse: usage errors are bad input
        return EXIT_INPUT if exc.code not in (0, None) else EXIT_OK
    from . import display
    from .errors import FmuError, InputError
    try:
        return args.func(args)
    except InputError as exc:
        display.error(str(exc))
        return EXIT_INPUT
    except FmuError as exc:
        display.error(str(exc))
        return EXIT_FAILURE
    except KeyboardInterrupt:
        display.error("interrupted")
        return EXIT_INTERRUPTED


def entry() -> None:
    """The `cosim` command: main(), then the normal interpreter shutdown. (Until issue 13
    this left through os._exit: with pythonfmu 0.7's loader the teardown could abort the
    process with heap corruption after a successful run; the FMUs now carry helicosim's
    own FMI wrapper, docs/fmi-tools.md.)"""
    sys.exit(main())


if __name__ == "__main__":
    entry()
