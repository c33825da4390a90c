"""Where the rotor's periodic solve spends its time (issue 12): cProfile of the isolated
periodic solve (rigid hub, cold start, `RotorModel.solve_periodic`, what
`configuration = "rigid-hub"` runs inside the rotor FMU) of the elastic blades of
scenarios/hover.toml and scenarios/forward.toml. Prints a table of the solver's parts by
cumulative time and the top functions; asserts nothing.

The parts (cumulative time of one function each, share of the profiled solve; a part
contains the parts indented below it, so only the shares of one level under one parent add
up, to at most 100 %; the aero and inertial densities are called from both the residual and
the linearization and are listed on their own):

- linearization: `PeriodicProblem.linearize` (the blade's `jacobians`: the elastic part
  analytic, the inertial and aerodynamic parts by complex step at the quadrature points
  (`point_tangents`), chained through the shape functions (`chain_points`) and assembled);
- linear solves: small blade systems (n_t ndof <= 1500: 4 elements, rigid blades) are
  factored by dense LU when the solver is set up (`blade_solver`); larger ones go down the
  chain (`blade_solver`'s `solve`, in the Newton corrections and in the inflow bordering),
  which builds its stage lazily: the azimuth-averaged preconditioner, the dense LU
  (`dense_factor` = the dense blade Jacobian `blade_jacobian` + LAPACK's `lu_factor`) or
  the sparse LU (`sparse_factor`), then GMRES (scipy), whose time is the matrix-free
  operator (`blade_operator`'s `matvec`), the preconditioner applications (e.g. the dense LU
  back-substitution `lu_solve`) and its own Krylov work; rows marked "anywhere" total a
  function wherever it is called;
- residual evaluation: `PeriodicProblem.evaluate` (the blade residual at the collocation
  points).

cProfile adds a per-call overhead, so the profiled total is longer than the plain wall time
(printed beside it); the shares are the figures to read.

    python bench/bench_profile.py [--flights hover forward] [--top 25] [--set KEY=VALUE ...]
"""
from __future__ import annotations

import argparse
import cProfile
import io
import os
import pstats
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "master"))

from helicosim.scenario import load_scenario, rotor_parameters  # noqa: E402
from helicosim_rotor.rotor import RotorModel  # noqa: E402

# (indent, label, file suffix, function name); cumulative time of that function
PARTS = [
    (0, "Newton iteration (periodic.solve_periodic)", "periodic.py", "solve_periodic"),
    (1, "linearization (PeriodicProblem.linearize)", "periodic.py", "linearize"),
    (2, "complex step at the points (point_tangents)", "linearization.py", "point_tangents"),
    (2, "chain to element matrices (chain_points)", "linearization.py", "chain_points"),
    (2, "elastic tangent (elastic_forces)", "strain_energy.py", "elastic_forces"),
    (1, "blade solver set-up (blade_solver; small systems: dense LU)", "linear_solvers.py",
     "blade_solver"),
    (1, "chain solves (blade_solver's solve: stage set-up + GMRES)", "linear_solvers.py", "solve"),
    (2, "GMRES (scipy gmres)", "_isolve/iterative.py", "gmres"),
    (3, "matrix-free operator (blade_operator matvec)", "periodic.py", "matvec"),
    (1, "residual evaluation (PeriodicProblem.evaluate)", "periodic.py", "evaluate"),
    (0, "anywhere: dense LU of the blade system (dense_factor)", "linear_solvers.py", "dense_factor"),
    (1, "dense blade Jacobian (blade_jacobian)", "periodic.py", "blade_jacobian"),
    (1, "LAPACK getrf (lu_factor)", "_decomp_lu.py", "lu_factor"),
    (0, "anywhere: dense LU back-substitution (lu_solve)", "_decomp_lu.py", "lu_solve"),
    (0, "anywhere: sparse LU of the blade system (sparse_factor)", "linear_solvers.py", "sparse_factor"),
    (0, "anywhere: azimuth-averaged preconditioner set-up", "linear_solvers.py", "averaged_preconditioner"),
    (0, "anywhere: aero densities (_aero_density)", "elastic.py", "_aero_density"),
    (0, "anywhere: inertial densities (_inertial_density)", "elastic.py", "_inertial_density"),
]


def scenario_params(name: str, sets) -> dict:
    sc = load_scenario(REPO / "scenarios" / f"{name}.toml", list(sets))
    return {k: v for k, v in rotor_parameters(sc).items() if v is not None}


def cumulative(stats: pstats.Stats, suffix: str, name: str) -> tuple[float, int]:
    """Cumulative time and primitive calls of the function(s) file*suffix:name (outermost
    calls only: cProfile's cumtime already excludes recursion)."""
    total, calls = 0.0, 0
    for (file, _line, func), (cc, _nc, _tt, ct, _callers) in stats.stats.items():
        if func == name and file.replace(os.sep, "/").endswith(suffix):
            total += ct
            calls += cc
    return total, calls


def profile(flight: str, sets, top: int) -> None:
    p = scenario_params(flight, sets)
    w0 = time.perf_counter()
    RotorModel(p).solve_periodic()
    plain = time.perf_counter() - w0
    model = RotorModel(p)
    prof = cProfile.Profile()
    w0 = time.perf_counter()
    prof.enable()
    sol = model.solve_periodic()
    prof.disable()
    profiled = time.perf_counter() - w0
    stats = pstats.Stats(prof)
    total = max(v[3] for v in stats.stats.values())
    path = " > ".join(dict.fromkeys(sol.linear_path)) or "-"
    print(f"\n{flight}: {p['rotor.blade.elements']} elements, {p['solver.steps_per_rev']} steps/rev, "
          f"{model.blade.ndof} DOFs a blade; Newton {sol.nit} iterations, {sol.njev} linearizations, "
          f"linear path {path}; wall {plain:.2f} s plain, {profiled:.2f} s profiled")
    print(f"{'part':70s} {'cum [s]':>8s} {'share':>6s} {'calls':>6s}")
    for indent, label, suffix, name in PARTS:
        ct, calls = cumulative(stats, suffix, name)
        if calls == 0:
            continue
        print(f"{'  ' * indent + label:70s} {ct:8.3f} {100 * ct / total:5.1f}% {calls:6d}")
    buf = io.StringIO()
    pstats.Stats(prof, stream=buf).sort_stats("cumulative").print_stats(top)
    print(f"top {top} functions by cumulative time:")
    lines = buf.getvalue().splitlines()
    start = next(i for i, line in enumerate(lines) if line.strip().startswith("ncalls"))
    for line in lines[start:start + top + 1]:
        print("  " + line.replace(str(REPO) + "/", "").replace(sys.prefix + "/", "")[:150])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--flights", nargs="+", default=["hover", "forward"])
    ap.add_argument("--top", type=int, default=25)
    ap.add_argument("--set", action="append", default=[], help="scenario override KEY=VALUE")
    a = ap.parse_args(argv)
    print(f"python {sys.version.split()[0]}, {os.cpu_count()} CPUs, load average "
          + " ".join(f"{x:.2f}" for x in os.getloadavg()))
    for flight in a.flights:
        profile(flight, a.set, a.top)


if __name__ == "__main__":
    main()
