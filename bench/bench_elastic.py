"""Elastic-blade benchmark (issue 3): coupled `cosim run` timing, cost against the element
count, and mesh convergence of the periodic response. Prints figures; asserts nothing.

1. Coupled runs (`--coupled`, default on): `cosim run` of scenarios/hover.toml and
   scenarios/forward.toml (elastic blades, 8 elements, as350-class airframe); the FMU
   build (first run) is subtracted from the wall time, as the run reports it: wall time of the run, coupling iterations, and
   the rotor's periodic Newton iterations summed over the coupling iterations (from the
   run's MCAP log, topic /coupling/iteration).
2. Element sweep: the scenario's rotor alone on a still hub (rigid-hub periodic solve,
   cold start) for 4, 8, 16 (and 32 with --with-32) elements per blade: wall time, Newton
   iterations and linearizations, the growth exponent of the time with the element count,
   and the tip flap deflection harmonics, whose differences to the finest mesh give the
   convergence rate of the periodic response.

    python bench/bench_elastic.py [--flight hover|forward] [--with-32] [--no-coupled]
"""
from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from helicosim.scenario import load_scenario, rotor_parameters
from helicosim_rotor.fmi import fourier  # noqa: E402
from helicosim_rotor.rotor import RotorModel

REPO = Path(__file__).resolve().parents[1]


def scenario_params(name: str) -> dict:
    """Rotor FMU parameters of a shipped scenario, as the master passes them."""
    # unset keys (None) are not passed: the FMU keeps its own "not given" default
    return {k: v for k, v in rotor_parameters(load_scenario(REPO / "scenarios" / f"{name}.toml")).items()
            if v is not None}


def newton_iterations(mcap_path: Path) -> list[int]:
    from mcap.reader import make_reader
    out = []
    with open(mcap_path, "rb") as f:
        for _, channel, message in make_reader(f).iter_messages(topics=["/coupling/iteration"]):
            n = json.loads(message.data).get("rotor_newton_iterations")
            if n is not None:
                out.append(int(n))
    return out


def coupled(names: list[str]) -> None:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(REPO / "master")] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p])
    print("coupled cosim run, 8 elements per blade, build excluded")
    print(f"{'scenario':10s} {'wall [s]':>9s} {'rotor FMU [s]':>14s} {'coupling it':>12s} {'Newton it':>10s}")
    with tempfile.TemporaryDirectory(prefix="helicosim-bench-") as tmp:
        tmp = Path(tmp)
        for name in names:
            mcap = tmp / f"{name}.mcap"
            cmd = [sys.executable, "-m", "helicosim.cli", "run", str(REPO / "scenarios" / f"{name}.toml"),
                   "--fmu-dir", str(tmp / "fmus"), "--mcap", str(mcap), "--summary", str(tmp / f"{name}.json")]
            t0 = time.perf_counter()
            proc = subprocess.run(cmd, env=env, capture_output=True, text=True, cwd=tmp)
            wall = time.perf_counter() - t0
            if proc.returncode != 0:
                print(f"{name:10s} FAILED (exit {proc.returncode}): {proc.stderr.strip().splitlines()[-1:]}")
                continue
            m = re.search(r"timing: build ([\d.]+) s, rotor FMU ([\d.]+) s", proc.stdout)
            build, rotor = (float(m.group(1)), float(m.group(2))) if m else (0.0, float("nan"))
            its = json.loads((tmp / f"{name}.json").read_text())["iterations"]
            newton = newton_iterations(mcap)
            print(f"{name:10s} {wall - build:9.2f} {rotor:14.2f} {its:12d} {sum(newton):10d}")


def sweep(flight: str, with_32: bool) -> None:
    base = scenario_params(flight)
    counts = [4, 8, 16] + ([32] if with_32 else [])
    rows = []
    print(f"\n{flight}, rotor alone on a still hub, cold start, {base['solver.steps_per_rev']} steps/rev")
    print(f"{'elements':>8s} {'time [s]':>9s} {'Newton':>6s} {'lin.':>5s} {'tip flap mean [m]':>18s} "
          f"{'1/rev amp [m]':>14s} {'thrust [N]':>11s}")
    for n in counts:
        p = dict(base)
        p["rotor.blade.elements"] = n
        t0 = time.perf_counter()
        sol = RotorModel(p).solve_periodic()
        dt = time.perf_counter() - t0
        m, c, s = fourier.split(sol.blade_quantity("tip_flap")[0])
        rows.append((n, dt, sol.nit, m, float(np.hypot(c[0], s[0])), sol.thrust))
        print(f"{n:8d} {dt:9.2f} {sol.nit:6d} {sol.njev:5d} {m:18.8f} {rows[-1][4]:14.8f} {sol.thrust:11.2f}")
    n = np.array([r[0] for r in rows], float)
    t = np.array([r[1] for r in rows])
    slope = np.polyfit(np.log(n), np.log(t), 1)[0]
    print(f"growth exponent of the time with elements: {slope:.2f}")
    ref = rows[-1]
    print("difference to the finest mesh (tip flap mean, 1/rev amplitude, thrust), relative:")
    for r in rows[:-1]:
        print(f"  {r[0]:3d} elements: {abs(r[3] - ref[3]) / abs(ref[3]):.2e}  "
              f"{abs(r[4] - ref[4]) / abs(ref[4]):.2e}  {abs(r[5] - ref[5]) / abs(ref[5]):.2e}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--flight", choices=("hover", "forward"), default="hover")
    ap.add_argument("--with-32", action="store_true")
    ap.add_argument("--no-coupled", action="store_true")
    a = ap.parse_args(argv)
    print(f"python {sys.version.split()[0]}, {os.cpu_count()} CPUs")
    if not a.no_coupled:
        coupled(["hover", "forward"])
    sweep(a.flight, a.with_32)


if __name__ == "__main__":
    main()
