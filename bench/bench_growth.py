"""Growth of the cost with the problem size (issue 12: the fitted exponent, target <= 1.2).
Prints tables and the fitted exponents, writes the curves as PNGs and JSON; asserts nothing.

(a) The rotor's isolated periodic solve (rigid hub, cold start, `RotorModel.solve_periodic`
    with the junction held still: what `configuration = "rigid-hub"` runs inside the rotor
    FMU, without the FMI layer) against the elements per blade (default 4, 8, 16, 32), for
    the elastic blades of scenarios/hover.toml and scenarios/forward.toml (everything else
    as shipped: 36 steps/rev, 7 harmonics). The model's set-up (`RotorModel(params)`) is
    timed apart from the solve.
(b) The fuselage model against the airframe DOFs (12 to about 3000): the shaft-only airframe
    (12 DOFs) and a generated lattice airframe (bench/bench_fuselage.py's truss-girder box:
    4 beam longerons, beam frame rings, X-braced truss bays, lumped masses, 2 % modal
    damping over 30 modes) with 3 to 124 frames, written as an airframe TOML into a
    temporary folder and read by `load_airframe` as a user's file would be. Timed: parse +
    assemble (+ the modal-damping eigen solve), the periodic set-up (`PeriodicSolver`: the
    receptance matrices of the mean and the scenario's 7 harmonics, what the fuselage FMU
    computes at its first periodic doStep), and one periodic solve after it (the work of
    every later doStep).

Exponents: least squares of log(time) against log(size) over all sizes, and over the upper
half of the sizes (the asymptotic growth, where fixed overheads no longer dominate).
Wall time (time.perf_counter) and CPU time of this process (time.process_time, summed over
the BLAS threads) are both recorded; on a shared machine the CPU time is the steadier one.
`--threads N` sets the BLAS/OpenMP thread count before numpy is imported (default: one, so
that the growth measures the algorithm and not the contention of BLAS threads with other
jobs on a shared machine; `--threads 0` leaves the library default). Before the timed
solves one untimed rotor solve (4 elements) warms up the lazy imports and caches.

    python bench/bench_growth.py [--part rotor|fuselage|both] [--elements 4 8 16 32]
        [--threads 1] [--direct-limit N] [--flights hover forward] [--frames 3 6 12 25 50 75 100 124] [--repeat 3]
        [--png-dir docs/img] [--out bench/results/growth.json] [--replot]
"""
from __future__ import annotations

import os
import sys


def _threads() -> str:
    for i, arg in enumerate(sys.argv):
        if arg == "--threads" and i + 1 < len(sys.argv):
            return sys.argv[i + 1]
        if arg.startswith("--threads="):
            return arg.split("=", 1)[1]
    return "1"


if _threads() != "0":        # before numpy is imported
    for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[_v] = _threads()

import argparse  # noqa: E402
import json  # noqa: E402
import statistics  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "bench"))
sys.path.insert(0, str(REPO / "master"))

from bench_fuselage import synthetic_airframe  # noqa: E402
from helicosim.scenario import load_scenario, rotor_parameters  # noqa: E402
from helicosim_fuselage import FuselageModel, load_airframe  # noqa: E402
from helicosim_fuselage.modal import DENSE_LIMIT, modal_analysis  # noqa: E402
from helicosim_fuselage.periodic import PeriodicSolver  # noqa: E402
from helicosim_rotor.rotor import RotorModel  # noqa: E402

OMEGA = 40.42
HARMONICS = 7          # the shipped scenarios' solver.harmonics


def timed(fn):
    w0, c0 = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - w0, time.process_time() - c0


def exponent(sizes, times) -> float:
    x, y = np.log(np.asarray(sizes, float)), np.log(np.asarray(times, float))
    return float(np.polyfit(x, y, 1)[0])


def exponents(sizes, times) -> tuple[float, float]:
    """(over all sizes, over the upper half of them: at least the two largest)."""
    k = max(2, (len(sizes) + 1) // 2)
    return exponent(sizes, times), exponent(sizes[-k:], times[-k:])


def scenario_params(name: str) -> dict:
    return {k: v for k, v in rotor_parameters(load_scenario(REPO / "scenarios" / f"{name}.toml")).items()
            if v is not None}


def rotor_growth(flights, elements, direct_limit=None) -> dict:
    if direct_limit is not None:       # the dense-LU limit of the blade system (n_t ndof)
        from helicosim_rotor import linear_solvers
        linear_solvers.DIRECT_LIMIT = direct_limit
        print(f"linear_solvers.DIRECT_LIMIT set to {direct_limit}")
    out = {}
    warm = dict(scenario_params(flights[0]), **{"rotor.blade.elements": 4})
    RotorModel(warm).solve_periodic()          # untimed: lazy imports, caches
    for flight in flights:
        base = scenario_params(flight)
        rows = []
        print(f"\n(a) rotor, {flight}: isolated periodic solve (rigid hub, cold start), "
              f"{base['solver.steps_per_rev']} steps/rev")
        print(f"{'elements':>8s} {'DOFs/blade':>10s} {'set-up [s]':>10s} {'solve wall [s]':>14s} "
              f"{'solve CPU [s]':>13s} {'Newton':>6s} {'lin.':>4s} {'thrust [N]':>11s}  linear path")
        for n in elements:
            p = dict(base)
            p["rotor.blade.elements"] = n
            model, t_set, _ = timed(lambda: RotorModel(p))
            sol, wall, cpu = timed(model.solve_periodic)
            ndof = int(model.blade.ndof)
            path = " > ".join(dict.fromkeys(sol.linear_path)) if sol.linear_path else "-"
            rows.append({"elements": n, "dofs_per_blade": ndof, "setup": t_set, "wall": wall,
                         "cpu": cpu, "newton": sol.nit, "linearizations": sol.njev,
                         "thrust": float(sol.thrust), "converged": bool(sol.success), "path": path})
            print(f"{n:8d} {ndof:10d} {t_set:10.3f} {wall:14.2f} {cpu:13.2f} {sol.nit:6d} "
                  f"{sol.njev:4d} {sol.thrust:11.2f}  {path}" + ("" if sol.success else "  NOT converged"))
        e = [r["elements"] for r in rows]
        fit = {"wall": exponents(e, [r["wall"] for r in rows]),
               "cpu": exponents(e, [r["cpu"] for r in rows])}
        print(f"fitted exponent of the solve time against the elements: wall {fit['wall'][0]:.2f} "
              f"(upper half {fit['wall'][1]:.2f}), CPU {fit['cpu'][0]:.2f} (upper half {fit['cpu'][1]:.2f})")
        out[flight] = {"rows": rows, "exponent": fit}
    return out


def fuselage_case(path: Path, repeat: int) -> dict:
    samples = []
    for _ in range(repeat):
        model, t_asm, c_asm = timed(lambda: FuselageModel(load_airframe(path)))
        per, t_per, c_per = timed(lambda: PeriodicSolver(model, OMEGA, HARMONICS))
        loads = np.random.default_rng(0).normal(size=(6, 2 * HARMONICS + 1))
        reps = 200
        _, t_sol, _ = timed(lambda: [per.solve(loads) for _ in range(reps)])
        samples.append((t_asm, c_asm, t_per, c_per, t_sol / reps))
    med = [statistics.median(s[i] for s in samples) for i in range(5)]
    out = {"dofs": int(model.n), "nodes": int(model.airframe.n_nodes), "assemble": med[0],
           "assemble_cpu": med[1], "setup": med[2], "setup_cpu": med[3], "solve": med[4],
           "total": med[0] + med[2] + med[4], "total_cpu": med[1] + med[3] + med[4]}
    # the modal-damping eigen solve inside "assemble", by each method (once each): the
    # "auto" choice (modal.DENSE_LIMIT) decides which one the assembly pays for
    damping = model.airframe.damping
    if getattr(damping, "model", None) == "modal":
        freqs = {}
        for method in ("dense", "sparse"):
            try:
                res, out[f"eig_{method}"], _ = timed(lambda: modal_analysis(model, n_modes=damping.modes,
                                                                             method=method))
                freqs[method] = np.asarray(res.frequencies)[~np.asarray(res.rigid)][:damping.modes]
            except Exception:          # e.g. sparse asked for nearly all modes of a tiny model
                out[f"eig_{method}"] = None
        if len(freqs) == 2 and len(freqs["dense"]) == len(freqs["sparse"]):
            # the two methods' elastic frequencies, relative (what the modal damping uses)
            out["eig_agreement"] = float(np.max(np.abs(freqs["sparse"] - freqs["dense"]) / freqs["dense"]))
    return out


def fuselage_growth(frames, repeat) -> dict:
    print(f"\n(b) fuselage model against the airframe DOFs ({HARMONICS} harmonics, median of {repeat})")
    print(f"{'airframe':>18s} {'nodes':>6s} {'DOFs':>6s} {'assemble [s]':>12s} {'periodic set-up [s]':>19s} "
          f"{'solve [ms]':>10s} {'total [s]':>9s} {'total CPU [s]':>13s} {'eig dense [s]':>13s} "
          f"{'eig sparse [s]':>14s} {'sparse vs dense':>15s}")
    rows = []
    with tempfile.TemporaryDirectory(prefix="helicosim-growth-") as tmp:
        cases = [("shaft-only", REPO / "fmus" / "fuselage" / "airframes" / "shaft-only.toml")]
        for f in frames:
            path = Path(tmp) / f"lattice-{f}.toml"
            path.write_text(synthetic_airframe(f))
            cases.append((f"lattice {f} frames", path))
        for name, path in cases:
            r = fuselage_case(path, repeat)
            r["airframe"] = name
            rows.append(r)
            print(f"{name:>18s} {r['nodes']:6d} {r['dofs']:6d} {r['assemble']:12.4f} {r['setup']:19.4f} "
                  f"{r['solve'] * 1e3:10.3f} {r['total']:9.3f} {r['total_cpu']:13.3f} "
                  + " ".join(f"{'-' if r.get(k) is None else format(r[k], '.3f'):>{w}s}"
                             for k, w in (("eig_dense", 13), ("eig_sparse", 14)))
                  + (f" {r['eig_agreement']:15.1e}" if r.get("eig_agreement") is not None else ""))
    d = [r["dofs"] for r in rows]
    fit = {k: exponents(d, [r[k] for r in rows]) for k in ("assemble", "setup", "solve", "total", "total_cpu")}
    for k, (a, u) in fit.items():
        print(f"fitted exponent of {k:9s} against the DOFs: {a:.2f} (upper half {u:.2f})")
    for k in ("eig_dense", "eig_sparse"):
        pts = [(r["dofs"], r[k]) for r in rows if r.get(k)]
        if len(pts) >= 2:
            fit[k] = exponents([p[0] for p in pts], [p[1] for p in pts])
            print(f"fitted exponent of the modal-damping eigen solve, {k[4:]}: {fit[k][0]:.2f} "
                  f"(upper half {fit[k][1]:.2f}; 'auto' takes dense up to {DENSE_LIMIT} DOFs)")
    return {"rows": rows, "exponent": fit}


def plot_elements(data, png: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    for flight, d in data.items():
        e = [r["elements"] for r in d["rows"]]
        for key, style in (("wall", "o-"), ("cpu", "s--")):
            ax.loglog(e, [r[key] for r in d["rows"]], style,
                      label=f"{flight}, {key} (exponent {d['exponent'][key][0]:.2f})")
    e = np.array([4, 32], float)
    ref = min(r["cpu"] for d in data.values() for r in d["rows"])
    ax.loglog(e, ref * (e / 4) ** 1.2, "k:", label="slope 1.2 (target)")
    ax.set_xlabel("elements per blade")
    ax.set_ylabel("isolated periodic solve [s]")
    ax.set_xticks([4, 8, 16, 32], ["4", "8", "16", "32"])
    from matplotlib.ticker import NullFormatter
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_title("Rotor periodic solve (rigid hub) against the elements per blade")
    _finish(fig, ax, png)


def _finish(fig, ax, png: Path) -> None:
    import matplotlib.pyplot as plt
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)


def plot_airframe(data, png: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    d = [r["dofs"] for r in data["rows"]]
    for key, label in (("assemble", "parse + assemble (+ modal damping)"),
                       ("setup", f"periodic set-up ({HARMONICS} harmonics)"),
                       ("solve", "one periodic solve"), ("total", "total")):
        ax.loglog(d, [r[key] for r in data["rows"]], "o-",
                  label=f"{label} (exponent {data['exponent'][key][0]:.2f})")
    for key, label in (("eig_dense", "modal-damping eigen solve, dense"),
                       ("eig_sparse", "modal-damping eigen solve, sparse")):
        pts = [(r["dofs"], r[key]) for r in data["rows"] if r.get(key)]
        if pts:
            ax.loglog(*zip(*pts), "x:", label=label)
    x = np.array([d[0], d[-1]], float)
    ax.loglog(x, data["rows"][-1]["total"] * (x / x[-1]) ** 1.2, "k:", label="slope 1.2 (target)")
    ax.set_xlabel("airframe DOFs (shaft-only, then the generated lattice)")
    ax.set_ylabel("wall time [s]")
    ax.set_title("Fuselage model against the airframe DOFs")
    _finish(fig, ax, png)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--part", choices=("rotor", "fuselage", "both"), default="both")
    ap.add_argument("--elements", type=int, nargs="+", default=[4, 8, 16, 32])
    ap.add_argument("--flights", nargs="+", default=["hover", "forward"])
    ap.add_argument("--frames", type=int, nargs="+", default=[3, 6, 12, 25, 50, 75, 100, 124])
    ap.add_argument("--repeat", type=int, default=3, help="fuselage: runs per size (median)")
    ap.add_argument("--threads", default="1", help="BLAS/OpenMP threads (0: library default)")
    ap.add_argument("--direct-limit", type=int, help="rotor: linear_solvers.DIRECT_LIMIT for this "
                    "run (blade systems up to this many unknowns take the dense LU; default 1500)")
    ap.add_argument("--replot", action="store_true", help="only redraw the PNGs from --out")
    ap.add_argument("--png-dir", default=str(REPO / "docs" / "img"))
    ap.add_argument("--out", default=str(REPO / "bench" / "results" / "growth.json"))
    a = ap.parse_args(argv)
    print(f"python {sys.version.split()[0]}, {os.cpu_count()} CPUs, BLAS threads "
          f"{os.environ.get('OPENBLAS_NUM_THREADS', 'default')}, load average at start "
          + " ".join(f"{x:.2f}" for x in os.getloadavg()))
    out_path = Path(a.out)
    result = json.loads(out_path.read_text()) if out_path.is_file() else {}
    png = Path(a.png_dir)
    if a.replot:                       # redraw the PNGs from the JSON, measure nothing
        if "rotor" in result:
            plot_elements(result["rotor"], png / "growth-elements.png")
        if "fuselage" in result:
            plot_airframe(result["fuselage"], png / "growth-airframe.png")
        print(f"redrew the PNGs in {png} from {out_path}")
        return
    if a.part in ("rotor", "both"):
        result["rotor"] = rotor_growth(a.flights, a.elements, a.direct_limit)
        plot_elements(result["rotor"], png / "growth-elements.png")
    if a.part in ("fuselage", "both"):
        result["fuselage"] = fuselage_growth(a.frames, a.repeat)
        plot_airframe(result["fuselage"], png / "growth-airframe.png")
    result["load_average_at_end"] = list(os.getloadavg())
    result["blas_threads"] = os.environ.get("OPENBLAS_NUM_THREADS", "default")
    print("load average at end " + " ".join(f"{x:.2f}" for x in os.getloadavg()))
    out_path.parent.mkdir(parents=True, exist_ok=True)
    out_path.write_text(json.dumps(result, indent=1) + "\n")
    print(f"wrote {out_path} and the PNGs in {png}")


if __name__ == "__main__":
    main()
