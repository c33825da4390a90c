"""Elastic-blade periodic solve: cost against the element count, and mesh convergence of
the periodic response (issue 3 benchmark). Prints figures; asserts nothing.

For N = 4, 8, 16 (and 32 with --with-32) elements per blade, the AS350-class elastic
blade of scenarios/hover-elastic.toml is solved in hover on a still hub (rigid-hub
periodic solve, cold start): wall time, Newton iterations, the growth exponent of the
time with N, and the tip flap deflection harmonics, whose change with N shows the
convergence of the periodic response (differences to the finest mesh and their ratio).

    python bench/bench_elastic.py [--flight hover|forward] [--with-32]
"""
from __future__ import annotations

import argparse
import time
import tomllib
from pathlib import Path

import numpy as np

from helicosim_rotor.parameters import defaults
from helicosim_rotor.rotor import RotorModel

REPO = Path(__file__).resolve().parents[1]


def scenario_params(name: str) -> dict:
    sc = tomllib.loads((REPO / "scenarios" / f"{name}.toml").read_text())
    p = defaults()

    def flat(d, pre):
        for k, v in d.items():
            if isinstance(v, dict):
                flat(v, pre + k + ".")
            else:
                p[pre + k] = ",".join(v) if isinstance(v, list) else v
    for sec in ("rotor", "flight"):
        flat(sc[sec], sec + ".")
    return p


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--flight", choices=("hover", "forward"), default="hover")
    ap.add_argument("--with-32", action="store_true")
    a = ap.parse_args(argv)
    base = scenario_params(f"{a.flight}-elastic")
    counts = [4, 8, 16] + ([32] if a.with_32 else [])
    rows = []
    print(f"{a.flight}, still hub, cold start")
    print(f"{'elements':>8s} {'time [s]':>9s} {'Newton':>6s} {'tip flap mean [m]':>18s} {'1/rev amp [m]':>14s} {'thrust [N]':>11s}")
    for n in counts:
        p = dict(base)
        p["rotor.blade.elements"] = n
        t0 = time.perf_counter()
        sol = RotorModel(p).solve_periodic()
        dt = time.perf_counter() - t0
        m, c, s = sol.blades[0]["tip_flap"]
        rows.append((n, dt, sol.nit, m, float(np.hypot(c[0], s[0])), sol.thrust))
        print(f"{n:8d} {dt:9.2f} {sol.nit:6d} {m:18.8f} {rows[-1][4]:14.8f} {sol.thrust:11.2f}")
    n = np.array([r[0] for r in rows], float)
    t = np.array([r[1] for r in rows])
    slope = np.polyfit(np.log(n), np.log(t), 1)[0]
    print(f"growth exponent of the time with elements: {slope:.2f}")
    ref = rows[-1]
    print("difference to the finest mesh (tip flap mean, 1/rev amplitude, thrust), relative:")
    for r in rows[:-1]:
        print(f"  {r[0]:3d} elements: {abs(r[3] - ref[3]) / abs(ref[3]):.2e}  "
              f"{abs(r[4] - ref[4]) / abs(ref[4]):.2e}  {abs(r[5] - ref[5]) / abs(ref[5]):.2e}")


if __name__ == "__main__":
    main()
