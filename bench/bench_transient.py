"""The stability table of the explicit transient coupling (docs/interface-inertia.md,
"Transient mode: measured stability"; issue 10 section 1) and its speed.

Each case: both FMUs in mode "transient", the rotor's inertia placement, the fuselage's
transient.rho_inf, the coupling order (Jacobi or Gauss-Seidel, one pass per step: a
master that does not iterate) and steps/rev, `revs` revolutions of hover from the
fuselage's static start, through helicosim.transient_coupling.march (FMI only). Printed
per case: completed or where it failed, the peak-to-peak roll/pitch junction acceleration
of the first and the last revolution (stable: the last is not larger), the mean Fz of the
last revolution, wall time and the real-time factor (simulated / wall; noisy on a shared
machine: compare the ratios within one run). Writes bench/results/transient.json.
Asserts nothing.

    python bench/bench_transient.py [--quick] [--revs N]

--quick: the rigid-blade shaft-only cases only.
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

from helicosim import interface_inertia  # noqa: E402
from helicosim.build import build_fuselage, build_rotor  # noqa: E402
from helicosim.errors import FmuError  # noqa: E402
from helicosim.fmu import Fmu  # noqa: E402
from helicosim.scenario import load_scenario, rotor_parameters  # noqa: E402
from helicosim.transient_coupling import march  # noqa: E402

RIGID = ["rotor.blade.model=rigid", "rotor.root.locked=lag,pitch", "rotor.root.flap_stiffness=0"]
ELASTIC = ["rotor.blade.elements=4"]


def case(fmu_dir, scenario, blade, placement, order, spr, revs, rho=1.0, sets=()):
    s = load_scenario(REPO / "scenarios" / scenario, (RIGID if blade == "rigid" else ELASTIC) + list(sets),
                      purpose="run")
    h = 2 * np.pi / s["rotor.omega"] / spr
    r = Fmu(build_rotor(fmu_dir), role="rotor")
    f = Fmu(build_fuselage(Path(s["fuselage.airframe"]), fmu_dir), role="fuselage")
    split = placement != "rotor"
    params = {"mode": "transient", **rotor_parameters(s), "solver.steps_per_rev": spr}
    if split:
        params.update(interface_inertia.rotor_parameters(placement, h))
    r.set_parameters(params)
    r.initialize(0.0)
    M = interface_inertia.rotor_inertia(r) if split else None
    f.set_parameters({"mode": "transient", "omega": s["rotor.omega"], "harmonics": 8,
                      "transient.rho_inf": rho, **(interface_inertia.fuselage_parameters(M) if split else {})})
    f.initialize(0.0)
    hist = []
    t0 = time.perf_counter()
    outcome = "completed"
    try:
        with r, f:
            res = march(r, f, h, revs * spr, order=order, inertia=M,
                        on_step=lambda k, t, hub, j, az: hist.append((hub[2], j[2, 3:5].copy())))
        if res.diverged:
            outcome = f"diverged at {len(hist) * h:.3f} s"
    except FmuError:
        outcome = f"fails at {len(hist) * h:.3f} s"
    wall = time.perf_counter() - t0
    out = {"scenario": scenario, "blade": blade, "placement": placement, "order": order,
           "steps_per_rev": spr, "rho_inf": rho, "sets": list(sets), "outcome": outcome,
           "steps": len(hist), "wall": wall, "real_time_factor": len(hist) * h / wall if wall else None}
    n = len(hist) // spr
    if n >= 1:
        acc = np.array([x[1] for x in hist])
        fz = np.array([x[0] for x in hist])
        p2p = [float(np.max(np.ptp(acc[k * spr:(k + 1) * spr], axis=0))) for k in range(n)]
        # rev-to-rev change of the roll/pitch junction acceleration: decays geometrically
        # when the march settles to a periodic state; its factor per revolution from the
        # 3rd revolution on (after the start)
        d = [float(np.max(np.abs(acc[k * spr:(k + 1) * spr] - acc[(k - 1) * spr:k * spr]))) for k in range(1, n)]
        growth = (d[-1] / d[1]) ** (1.0 / (len(d) - 2)) if len(d) >= 4 and d[1] > 0 else None
        out.update(p2p_first=p2p[0], p2p_last=p2p[-1], Fz_last=float(np.mean(fz[(n - 1) * spr:n * spr])),
                   growth_per_rev=growth,
                   stable=outcome == "completed" and growth is not None and growth < 1.0)
    else:
        out["stable"] = False
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--revs", type=int, default=16)
    ap.add_argument("--elastic-revs", type=int, default=4)
    a = ap.parse_args(argv)
    so, hv = "hover-shaft-only.toml", "hover.toml"
    cases = [(so, "rigid", "rotor", "gauss-seidel", 64, 1.0)]
    cases += [(so, "rigid", "fuselage-instantaneous", "gauss-seidel", spr, 1.0) for spr in (16, 32, 64, 128)]
    cases += [(so, "rigid", "fuselage-instantaneous", "jacobi", spr, 1.0) for spr in (16, 32, 64, 128)]
    cases += [(so, "rigid", "fuselage-instantaneous", "jacobi", spr, 0.3) for spr in (16, 32, 64)]
    cases += [(so, "rigid", "fuselage-instantaneous", "gauss-seidel", spr, 0.3) for spr in (16, 32, 64)]
    cases += [(so, "rigid", "fuselage-step", order, 64, 1.0) for order in ("gauss-seidel", "jacobi")]
    if not a.quick:
        # as350-class as shipped (0.3 Hz trim on the revolution average, the preload stiffness), and with the 0.1 Hz
        # trim it shipped with until December 2026 (the roll divergence, docs/fuselage.md)
        cases += [(hv, "rigid", "fuselage-instantaneous", order, spr, rho) for order, rho, spr in
                  (("gauss-seidel", 1.0, 64), ("gauss-seidel", 0.3, 32), ("gauss-seidel", 0.3, 64),
                   ("jacobi", 0.3, 16), ("jacobi", 0.3, 32), ("jacobi", 0.3, 64))]
        cases += [(hv, "rigid", "fuselage-instantaneous", order, 64, rho, "trim0.1") for order, rho in
                  (("gauss-seidel", 0.3), ("jacobi", 0.3))]
        cases += [(so, "elastic", p, "gauss-seidel", 64, 0.3) for p in ("fuselage-instantaneous", "fuselage-step")]
        cases += [("forward-shaft-only.toml", "rigid", "fuselage-instantaneous", o, 64, 0.3)
                  for o in ("gauss-seidel", "jacobi")]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        fmu_dir = Path(tmp) / "fmus"
        slow_trim = Path(tmp) / "as350-class-trim0.1.toml"
        slow_trim.write_text((REPO / "fmus/fuselage/airframes/as350-class.toml").read_text()
                             .replace("trim_frequency = 0.3 ", "trim_frequency = 0.1 "))
        for c in cases:
            sets = [f"fuselage.airframe={slow_trim}"] if len(c) > 6 else []
            revs = a.revs if c[1] == "rigid" else a.elastic_revs
            row = case(fmu_dir, *c[:5], revs, c[5], sets)
            row["airframe_trim_0.1Hz"] = bool(sets)
            rows.append(row)
            print(f"{c[0]:26s} {c[1]:7s} {c[2]:23s} {c[3]:12s} {c[4]:4d} rho={c[5]:.1f}"
                  f"{' trim 0.1 Hz' if sets else '            '}  {row['outcome']:22s} "
                  f"p2p {row.get('p2p_first', float('nan')):9.3g} -> {row.get('p2p_last', float('nan')):9.3g}  "
                  f"x{row.get('growth_per_rev') or float('nan'):.3f}/rev  "
                  f"Fz {row.get('Fz_last', float('nan')):9.1f}  wall {row['wall']:6.2f} s  "
                  f"x{row['real_time_factor'] or 0:.2f} real time  {'STABLE' if row['stable'] else 'unstable'}",
                  flush=True)
    out = REPO / "bench" / "results" / "transient.json"
    out.write_text(json.dumps(rows, indent=1) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
