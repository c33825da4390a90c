"""The `cosim` command: run, build, modes, check.

Exit codes (contract): 0 converged / ok, 1 internal failure (the FMU's own message is
shown), 2 bad input (one line "FILE: KEY: problem", no traceback), 3 not converged,
130 interrupted (Ctrl-C).
"""

from __future__ import annotations

import argparse
import signal
import os
import sys
import traceback
from pathlib import Path

import numpy as np

from . import display
from .errors import FmuError, InputError

EXIT_OK, EXIT_FAILURE, EXIT_INPUT, EXIT_NOT_CONVERGED, EXIT_INTERRUPTED = 0, 1, 2, 3, 130

DEFAULT_FMU_DIR = Path("build") / "fmus"   # as helicosim.run's


def _repo_root() -> Path:
    return Path(__file__).resolve().parents[2]


class _Interrupt:
    """SIGINT handler: the first Ctrl-C asks the iteration to stop at the next FMU call
    boundary (an exception raised inside a pythonfmu slave would only come back as an
    FMU failure); a second Ctrl-C raises KeyboardInterrupt at once."""

    def __init__(self):
        self.requested = False
        self._old = None

    def __call__(self, signum, frame):
        if self.requested:
            raise KeyboardInterrupt
        self.requested = True

    def __enter__(self):
        try:
            self._old = signal.signal(signal.SIGINT, self)
        except ValueError:  # not the main thread
            self._old = None
        return self

    def __exit__(self, *exc):
        if self._old is not None:
            signal.signal(signal.SIGINT, self._old)


# --------------------------------------------------------------------------- run

def _show_progress(event: str, data: dict) -> None:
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
    from .api import run

    with _Interrupt() as interrupt:
        try:
            res = run(args.scenario, args.set or [], _show_progress, mcap=args.mcap,
                      summary=args.summary, fmu_dir=args.fmu_dir, rotor_fmu=args.rotor_fmu,
                      should_stop=lambda: interrupt.requested)
        except KeyboardInterrupt:
            display.error("interrupted")
            return EXIT_INTERRUPTED
        except (InputError, FmuError) as exc:
            if interrupt.requested:
                display.error("interrupted")
                return EXIT_INTERRUPTED
            display.error(str(exc))
            return EXIT_INPUT if isinstance(exc, InputError) else EXIT_FAILURE
        except Exception as exc:  # an internal bug: say so, keep the traceback for the report
            if interrupt.requested:
                display.error("interrupted")
                return EXIT_INTERRUPTED
            display.error(f"internal error: {exc.__class__.__name__}: {exc}")
            traceback.print_exc(file=sys.stderr)
            return EXIT_FAILURE
    if res.status == "interrupted":
        display.error("interrupted")
        return EXIT_INTERRUPTED
    display.final_table(res.coupling, res.scenario["rotor.blades"])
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
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse: usage errors are bad input
        return EXIT_INPUT if exc.code not in (0, None) else EXIT_OK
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
    """The `cosim` command: main(), then leave the process without interpreter and library
    teardown. The outputs are complete and closed by then (MCAP, summary, stdout flushed);
    the teardown only frees memory, and with pythonfmu 0.7 FMUs loaded through fmpy it has
    aborted the process after a successful run ("corrupted double-linked list" in a shared
    library's exit handler, about 1 run in 10 with the elastic rotor), turning a correct
    result into exit status 134. docs/design.md has the measurements."""
    code = main()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(int(code or 0))


if __name__ == "__main__":
    entry()
