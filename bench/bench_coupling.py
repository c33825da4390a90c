"""Coupling iterations and wall time with and without the interface inertia on the
structure side (docs/interface-inertia.md; issue 12).

For each scenario: the rigid-hub run (the isolated rotor solve) and the coupled run for
every acceleration (none = plain Gauss-Seidel, aitken, iqn-ils, receptance-qn) and every placement of the
rotor's inertia (coupling.interface_inertia = rotor | fuselage | fuselage-blade-passage |
fuselage-instantaneous),
all in one process with the same built FMUs, so the ratios coupled / rigid hub are
measured side by side (timings on a shared 2-core machine are noisy; the ratios are
the figures to compare). Per run: converged, iterations, wall time of helicosim.run
(build excluded), the rotor / fuselage / master split, the ratio to the rigid hub, and
the largest relative difference of the hub loads and junction motion against the
default (rotor, iqn-ils) answer. Writes bench/results/coupling.json and prints the
table. Asserts nothing.

    python bench/bench_coupling.py [--quick] [--set KEY=VALUE ...] [SCENARIO ...]

--quick: the short elastic cases (4 elements, 24 steps/rev), as in the tests.
--accelerations, --placements: subsets, e.g. issue 12's table:
    python bench/bench_coupling.py --accelerations none,iqn-ils,receptance-qn --placements rotor
"""
from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "master"))

import helicosim  # noqa: E402

SCENARIOS = ["hover-rigid", "forward-rigid", "hover-shaft-only", "forward-shaft-only",
             "hover", "forward", "hover-stiff", "forward-stiff"]
ACCELERATIONS = ("none", "aitken", "iqn-ils", "receptance-qn")
PLACEMENTS = ("rotor", "fuselage", "fuselage-blade-passage", "fuselage-instantaneous")


def one(scenario, sets, fmu_dir, work):
    t0 = time.perf_counter()
    try:
        r = helicosim.run(scenario, sets, mcap=work / "run.mcap", fmu_dir=fmu_dir)
    except Exception as exc:            # e.g. the rotor's Newton solve fails on a diverging coupling
        return {"converged": False, "status": "failed", "message": str(exc).splitlines()[0][:160],
                "wall": time.perf_counter() - t0}
    wall = time.perf_counter() - t0 - r.timing.get("build", 0.0)
    return {"converged": r.converged, "status": r.status, "iterations": r.iterations, "wall": wall,
            "rotor": r.timing["rotor"], "fuselage": r.timing["fuselage"], "master": r.timing["master"],
            "residual_history": r.residual_history, "_hub": r.hub_loads, "_junction": r.junction}


def rel_diff(a, b):
    if a is None or b is None:
        return None
    scale = np.max(np.abs(a), axis=1, keepdims=True) + 1e-300
    return float(np.max(np.abs(a - b) / scale))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenarios", nargs="*", default=SCENARIOS)
    ap.add_argument("--set", action="append", default=[], dest="sets")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--accelerations", default=",".join(ACCELERATIONS),
                    help="comma-separated coupling.acceleration values (default: all)")
    ap.add_argument("--placements", default=",".join(PLACEMENTS),
                    help="comma-separated coupling.interface_inertia values (default: all)")
    ap.add_argument("--out", default=str(REPO / "bench" / "results" / "coupling.json"))
    args = ap.parse_args(argv)
    sets = list(args.sets)
    if args.quick:
        sets += ["rotor.blade.elements=4", "solver.steps_per_rev=24"]
    fmu_dir = REPO / "build" / "fmus"
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        for name in args.scenarios:
            path = REPO / "scenarios" / f"{name}.toml"
            extra = [s for s in sets if not (s.startswith("rotor.blade.") and "rigid" in name)]
            base = ["coupling.max_iterations=60"] + extra
            rigid = one(path, base + ["configuration=rigid-hub"], fmu_dir, work)
            runs = {}
            for acc in args.accelerations.split(","):
                for where in args.placements.split(","):
                    runs[(acc, where)] = one(path, base + [f"coupling.acceleration={acc}",
                                                           f"coupling.interface_inertia={where}"], fmu_dir, work)
                    r = runs[(acc, where)]
                    print(f"  {name} {acc} {where}: {r['status']} {r.get('iterations')} it, "
                          f"{r['wall']:.2f} s", flush=True)
            ref = runs.get(("iqn-ils", "rotor"), next(iter(runs.values())))
            for (acc, where), r in runs.items():
                row = {"scenario": name, "acceleration": acc, "interface_inertia": where,
                       "rigid_hub_wall": rigid["wall"], "ratio": r["wall"] / rigid["wall"],
                       "hub_loads_vs_default": rel_diff(ref.get("_hub"), r.get("_hub")) if r["converged"] else None,
                       "junction_vs_default": rel_diff(ref.get("_junction"), r.get("_junction")) if r["converged"] else None}
                row.update({k: v for k, v in r.items() if not k.startswith("_")})
                rows.append(row)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"command": " ".join(["python", "bench/bench_coupling.py", *(argv or sys.argv[1:])]),
                               "sets": sets, "rows": rows}, indent=1) + "\n")
    print(f"\n{'scenario':20s} {'accel':13s} {'inertia':24s} {'status':14s} {'it':>3s} {'wall s':>7s} "
          f"{'rotor':>6s} {'fus':>6s} {'master':>6s} {'ratio':>6s} {'d(hub)':>8s}")
    for r in rows:
        d = r["hub_loads_vs_default"]
        print(f"{r['scenario']:20s} {r['acceleration']:13s} {r['interface_inertia']:24s} {r['status']:14s} "
              f"{r.get('iterations', '-')!s:>3s} {r['wall']:7.2f} {r.get('rotor', float('nan')):6.2f} "
              f"{r.get('fuselage', float('nan')):6.2f} {r.get('master', float('nan')):6.2f} {r['ratio']:6.2f} "
              f"{'-' if d is None else f'{d:.1e}':>8s}")
    print(f"\nwritten: {out}")


if __name__ == "__main__":
    main()
