"""The forward-flight transient table (docs/interface-inertia.md, "Forward flight: the inertia
at the current blade state"): forward-shaft-only with the rigid blade (flap hinge, lag and
pitch locked), `coupling.interface_inertia = "fuselage-current"` (the rotor's inertia at its
current blade state exchanged every step), through `helicosim.run` (coupling.mode =
"transient", FMI only).

Printed per case (order, fuselage transient.rho_inf, steps/rev, passes per step): completed or
where it failed, the peak in-plane hub force |Fx|, |Fy| of the 1st, the middle and the last
revolution (bounded: the last is not larger), the last revolution's mean Fz, and against the
periodic `cosim run` of the same scenario the summary's transient.periodic.hub_loads_difference
(max coefficient difference over the force or moment scale). Wall times are noisy on a shared
machine. Writes bench/results/forward_transient.json. Asserts nothing.

    python bench/bench_forward_transient.py [--revs N] [--cases gauss-seidel:0.3:16:1,jacobi:0:16:1,...]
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

RIGID = ['rotor.blade.model="rigid"', 'rotor.root.locked=["lag","pitch"]', "rotor.root.flap_stiffness=0"]
CASES = ("gauss-seidel:0.3:16:1,gauss-seidel:0.3:16:3,gauss-seidel:0:32:1,gauss-seidel:0.3:32:1,"
         "gauss-seidel:0.3:32:3,gauss-seidel:0.3:64:1,gauss-seidel:0:64:1,gauss-seidel:0.3:64:3,"
         "jacobi:0.3:16:1,jacobi:0:16:1,jacobi:0.3:32:1,jacobi:0:32:1")


def case(scenario, order, rho, spr, passes, revs, tmp):
    import helicosim
    sets = RIGID + ['coupling.mode="transient"', 'coupling.interface_inertia="fuselage-current"',
                    f"transient.rho_inf={rho}", f"transient.revolutions={revs}", f"transient.steps_per_rev={spr}",
                    f'transient.order="{order}"', f"transient.iterations={passes}", "transient.compare_periodic=true"]
    t0 = time.perf_counter()
    r = helicosim.run(scenario, overrides=sets, mcap=Path(tmp) / f"{order}-{rho}-{spr}-{passes}.mcap",
                      fmu_dir=REPO / "build" / "fmus")
    wall = time.perf_counter() - t0
    tr = r.coupling.transient
    hub = tr.hub[1:tr.completed + 1]
    n = tr.completed // spr
    peaks = [float(np.max(np.abs(hub[i * spr:(i + 1) * spr, :2]))) for i in range(n)]
    periodic = (r.summary.get("transient") or {}).get("periodic") or {}
    return {"order": order, "rho_inf": rho, "steps_per_rev": spr, "passes": passes, "revolutions": revs,
            "completed_steps": tr.completed, "diverged": tr.diverged, "message": tr.message,
            "inplane_peak_per_rev": peaks, "last_mean_Fz": float(hub[-spr:, 2].mean()) if n else None,
            "periodic_Fz_mean": periodic.get("Fz_mean"),
            "hub_loads_difference": periodic.get("hub_loads_difference"), "wall": wall}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default=str(REPO / "scenarios" / "forward-shaft-only.toml"))
    ap.add_argument("--revs", type=int, default=40)
    ap.add_argument("--cases", default=CASES, help="order:rho_inf:steps_per_rev:passes, comma list")
    ap.add_argument("--out", default=str(REPO / "bench" / "results" / "forward_transient.json"))
    a = ap.parse_args(argv)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for spec in a.cases.split(","):
            order, rho, spr, passes = spec.split(":")
            row = case(a.scenario, order, float(rho), int(spr), int(passes), a.revs, tmp)
            rows.append(row)
            p = row["inplane_peak_per_rev"]
            d = row["hub_loads_difference"] or {}
            print(f"{order:>12} rho {rho:>3} {spr:>3}/rev x{passes}: "
                  + (f"diverged at step {row['completed_steps']}" if row["diverged"] else "completed")
                  + (f"  in-plane peak {p[0]:8.0f} / {p[len(p) // 2]:8.0f} / {p[-1]:8.0f} N" if p else "")
                  + (f"  mean Fz {row['last_mean_Fz']:9.1f} N" if row["last_mean_Fz"] is not None else "")
                  + ("  diff " + " ".join(f"{k} {v:.3f}" for k, v in d.items()) if d else "")
                  + f"  ({row['wall']:.0f} s)", flush=True)
    Path(a.out).write_text(json.dumps(rows, indent=1) + "\n")
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
