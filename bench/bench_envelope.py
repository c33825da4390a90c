"""Robustness and speed of the periodic solver over the envelope (issue 12).

Isolated rotor, rigid hub: one cold periodic solve (RotorModel.solve_periodic(), what a
`configuration = "rigid-hub"` run does) per case, timed, with the linear-solver path it took
(linear_solvers.py: the stages that delivered Newton corrections, in the order of first use),
and the nonlinear path (continuation.py: "newton", or "continuation mu 0.2>0.4" when Newton
failed by itself from the cold start; the Newton and linearization counts then sum all stages).
Cases: the hingeless rotor of scenarios/hingeless-forward.toml (clamped at the axis, first
flap 1.12/rev, stiff lag) at mu = 0.3, theta0 = 8 deg, 8 and 16 elements, 64 steps/rev, and
corners of the envelope (mu 0 and 0.4, theta0 12 deg with cyclic, 4 and 32 elements, 18
and 128 steps/rev, the articulated rigid blade of forward-rigid.toml, the soft in-plane
elastic blade of forward.toml). Prints a table (wall and CPU seconds: on a loaded machine
the CPU time of a single-threaded run, OPENBLAS_NUM_THREADS=1, is the steadier figure); no
assertions.

    python bench/bench_envelope.py                  # all cases
    python bench/bench_envelope.py --quick          # the 8-element cases only
    python bench/bench_envelope.py --chain averaged,banded-3,sparse-lu   # another chain
    python bench/bench_envelope.py --only hingeless   # cases whose label contains the text
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
for sub in ("master", "fmus/rotor", "fmus/fuselage", "fmus/common"):
    sys.path.insert(0, str(REPO / sub))

from helicosim.scenario import load_scenario, rotor_parameters  # noqa: E402
from helicosim_rotor import linear_solvers  # noqa: E402
from helicosim_rotor.rotor import RotorModel  # noqa: E402

OMEGA_R = 40.42 * 5.345
DEG = 0.017453292519943295
CYCLIC = {"flight.theta1c": 0.02, "flight.theta1s": -0.06}


def mu(v):
    return {"flight.speed": v * OMEGA_R, "flight.shaft_tilt": 0.0}


# (label, scenario, overrides, long: only without --quick)
CASES = [
    ("hingeless mu .3 th 8", "hingeless-forward", {}, False),
    ("hingeless mu .3 th 8", "hingeless-forward", {"rotor.blade.elements": 16}, True),
    ("hingeless mu 0 th 8", "hingeless-forward", mu(0.0), False),
    ("hingeless mu .4 th 8", "hingeless-forward", mu(0.4), False),
    ("hingeless mu .4 th 8", "hingeless-forward", dict(mu(0.4), **{"rotor.blade.elements": 16}), True),
    ("hingeless mu .3 th 12 cyc", "hingeless-forward", dict(CYCLIC, **{"flight.theta0": 12 * DEG}), False),
    ("hingeless mu .3 th 12 cyc", "hingeless-forward",
     dict(CYCLIC, **{"flight.theta0": 12 * DEG, "rotor.blade.elements": 16}), True),
    ("hingeless mu .4 th 12 cyc", "hingeless-forward", dict(mu(0.4), **CYCLIC, **{"flight.theta0": 12 * DEG}), False),
    ("hingeless mu .3 th 8", "hingeless-forward", {"rotor.blade.elements": 4}, False),
    ("hingeless mu .3 th 8", "hingeless-forward", {"rotor.blade.elements": 32}, True),
    ("hingeless mu .3 th 8", "hingeless-forward", {"solver.steps_per_rev": 18}, False),
    ("hingeless mu .3 th 8", "hingeless-forward", {"solver.steps_per_rev": 128}, True),
    ("articulated rigid (forward-rigid)", "forward-rigid", {"solver.steps_per_rev": 64}, False),
    ("articulated rigid mu .4 th 12 cyc", "forward-rigid", dict(mu(0.4), **CYCLIC, **{"flight.theta0": 12 * DEG,
                                                                                      "solver.steps_per_rev": 128}), False),
    ("soft in-plane (forward)", "forward", {}, False),
    ("soft in-plane (forward)", "forward", {"solver.steps_per_rev": 64}, False),
    ("soft in-plane (forward)", "forward", {"solver.steps_per_rev": 64, "rotor.blade.elements": 16}, True),
    ("soft in-plane mu .4 th 12 cyc", "forward", dict(mu(0.4), **CYCLIC, **{"flight.theta0": 12 * DEG,
                                                                           "solver.steps_per_rev": 64}), False),
    ("soft in-plane mu 0 (hover)", "hover", {"solver.steps_per_rev": 64}, False),
]


def parameters(scenario: str, overrides: dict) -> dict:
    p = {k: v for k, v in rotor_parameters(load_scenario(REPO / "scenarios" / f"{scenario}.toml")).items()
         if v is not None}
    p.update(overrides)
    return p


def stages(rows) -> str:
    """The continuation's Newton solves: mu, iterations/linearizations, converged or not,
    collocation instants."""
    return ", ".join(f"mu {m:.3g} {its}/{lin} {'ok' if ok else 'failed'} ({nt})" for m, ok, its, lin, nt in rows)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="skip the 16- and 32-element and 128-step cases")
    ap.add_argument("--chain", help="linear-solver chain for large systems (default: linear_solvers.CHAIN_SPARSE)")
    ap.add_argument("--only", help="run only the cases whose label or scenario contains this text")
    args = ap.parse_args()
    if args.chain:
        linear_solvers.CHAIN_SPARSE = tuple(args.chain.split(","))
    print(f"linear-solver chain: n_t ndof <= {linear_solvers.DIRECT_LIMIT}: dense LU; <= "
          f"{linear_solvers.DENSE_LIMIT}: {' > '.join(linear_solvers.CHAIN_DENSE)}; beyond: "
          f"{' > '.join(linear_solvers.CHAIN_SPARSE)}")
    head = (f"{'case':34s} {'el':>3s} {'steps':>5s} {'unknowns':>8s} {'wall s':>7s} {'cpu s':>7s} {'Newton':>6s} {'lin':>4s} "
            f"{'ok':>3s}  path (solves per stage)")
    print(head)
    print("-" * len(head))
    for label, scenario, over, long in CASES:
        if args.quick and long:
            continue
        if args.only and args.only not in label and args.only not in scenario:
            continue
        p = parameters(scenario, over)
        t0, c0 = time.perf_counter(), time.process_time()
        m = RotorModel(p)
        sol = m.solve_periodic()
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        el = p.get("rotor.blade.elements", 0) if p.get("rotor.blade.model") == "elastic" else 0
        counts: dict = {}
        for stage, _, ok in sol.linear_log:
            if ok:
                counts[stage] = counts.get(stage, 0) + 1
        path = " > ".join(f"{s} ({counts.get(s, 0)})" for s in sol.linear_path)
        # Newton iterations and linearizations over every stage taken (continuation.py: the
        # failed first attempt included); the nonlinear path first
        nit = sum(st[2] for st in sol.stages) if sol.stages else sol.nit
        njev = sum(st[3] for st in sol.stages) if sol.stages else sol.njev
        print(f"{label:34s} {el or '-':>3} {m.nt:5d} {m.nt * m.blade.ndof:8d} {wall:7.2f} {cpu:7.2f} {nit:6d} "
              f"{njev:4d} {'yes' if sol.success else 'NO':>3s}  {sol.globalization}; {path}"
              + (f"  [stages: {stages(sol.stages)}]" if sol.stages else "")
              + ("" if sol.success else f"  [{sol.message}]"), flush=True)


if __name__ == "__main__":
    main()
