"""FMU march of elastic blades with the damping split (docs/interface-inertia.md, "Elastic
blades in a Jacobi march"): the rotor and fuselage FMUs through FMI (transient_coupling.march),
printing per revolution the peak-to-peak junction acceleration and the mean hub loads, so a
growing or decaying march shows at once. Arguments are `name=value`: spr (64), revs (8),
order (jacobi | gauss-seidel), placement (fuselage-step), frac (the step inertia's fraction
of the coupling step, 0.25), damp (1: move C_inf), rhof (the fuselage's rho_inf, 0.3),
scen (a scenario path); every other argument is a scenario override, e.g.

    python bench/bench_jacobi_elastic.py spr=64 revs=10 rotor.blade.elements=4 solver.rho_inf=0.3
    python bench/bench_jacobi_elastic.py frac=1 rotor.blade.elements=4 solver.rho_inf=0.3    # grows 1.27 a rev

FMUs are built into /tmp/helicosim-bench-fmus. Prints; asserts nothing.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
OPTIONS = ("spr", "revs", "order", "placement", "damp", "scen", "rhof", "frac")


def main(argv):
    from helicosim import interface_inertia
    from helicosim.build import build_fuselage, build_rotor
    from helicosim.fmu import Fmu
    from helicosim.scenario import load_scenario, rotor_parameters
    from helicosim.transient_coupling import march
    from helicosim_fmi import contract
    opts = dict(a.split("=", 1) for a in argv if a.split("=", 1)[0] in OPTIONS)
    sets = [a for a in argv if a.split("=", 1)[0] not in OPTIONS]
    spr, revs = int(opts.get("spr", 64)), int(opts.get("revs", 8))
    order, placement = opts.get("order", "jacobi"), opts.get("placement", "fuselage-step")
    damp, frac = opts.get("damp", "1") == "1", float(opts.get("frac", 0.25))
    s = load_scenario(opts.get("scen", str(REPO / "scenarios" / "hover-shaft-only.toml")), sets, purpose="run")
    fmu_dir = Path("/tmp/helicosim-bench-fmus")
    fus_path, rotor_path = build_fuselage(Path(s["fuselage.airframe"]), fmu_dir), build_rotor(fmu_dir)
    r, f = Fmu(rotor_path, role="rotor"), Fmu(fus_path, role="fuselage")
    h = 2 * np.pi / s["rotor.omega"] / spr
    params = {"mode": "transient", **rotor_parameters(s), "solver.steps_per_rev": spr,
              **interface_inertia.rotor_parameters(placement, h * frac)}
    if damp:
        params[contract.ROTOR_DAMPING_REMOVED] = True
    r.set_parameters(params)
    r.initialize(0.0)
    M = interface_inertia.rotor_inertia(r)
    C = interface_inertia.rotor_damping(r) if damp else None
    f.set_parameters({"mode": "transient", "omega": s["rotor.omega"], "harmonics": 8,
                      "transient.rho_inf": float(opts.get("rhof", 0.3)), **interface_inertia.fuselage_parameters(M),
                      **(interface_inertia.fuselage_damping_parameters(C) if damp else {})})
    f.initialize(0.0)
    t = time.perf_counter()
    with r, f:
        res = march(r, f, h, revs * spr, order=order, inertia=M, damping=C)
    print(f"{order}, {spr} steps/rev, {placement} x {frac}, damping {damp}: {res.completed} steps, "
          f"diverged {res.diverged} {res.message or ''} ({time.perf_counter() - t:.1f} s)")
    acc, hub, n = res.junction[1:, 2], res.hub[1:], res.completed // spr
    for c, name in enumerate(contract.JUNCTION):
        print(f"junction acc {name:>2} peak-to-peak per rev:",
              " ".join(f"{np.ptp(acc[k * spr:(k + 1) * spr, c]):.3g}" for k in range(n)))
    for c, name in enumerate(contract.HUB_LOADS):
        print(f"hub {name} mean per rev:", " ".join(f"{np.mean(hub[k * spr:(k + 1) * spr, c]):.6g}" for k in range(n)))


if __name__ == "__main__":
    main(sys.argv[1:])
