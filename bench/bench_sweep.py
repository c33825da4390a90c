"""Benchmark of `cosim sweep` (helicosim.sweep.run_sweep): a 12-point speed x airframe sweep
(6 speeds x 2 airframes) of the forward-flight scenario, rigid and elastic blades, on local
clusters of 1 and 2 worker processes.

    python bench/bench_sweep.py [--blades rigid|elastic|both] [--out DIR] [--compare-profiler]

Prints, per blade model:
- plain: the 12 points run one after the other with helicosim.run in this process (no Dask);
- sweep, 1 and 2 workers (warm start off, so each point's iteration path is the plain run's):
  wall time, points per minute, the speed-up of 2 workers over 1, and the overhead per point
  against the plain runs: end to end (cluster start, build check, shipping, results, plots)
  and inside the worker (the point's own wall time, and its CPU time, against its plain run:
  on a shared machine the CPU time is the steadier of the two);
- warm start (2 workers): the coupling iterations summed over the points, against cold, and
  the sweep's wall time against the cold 2-worker sweep (both have 2 chains or more to run
  in parallel): from the predecessor's junction motion (the default), and with
  `warm_jacobian = true` (also the predecessor's own rotor Jacobian, when it took one);
- with --compare-profiler: the 1-worker sweep again with Dask's statistical profiler on
  (Dask's default; helicosim.sweep.WORKER_CONFIG turns it off), to show what it costs.
Timings on a shared machine are noisy; compare the ratios of one run. The plain runs use one
BLAS/OpenMP thread and MALLOC_TRIM_THRESHOLD_=65536, as Dask's workers do
(distributed.nanny.pre-spawn-environ; the script starts itself again with them), so that the
overhead compares like with like (a multi-threaded BLAS on a loaded 2-core machine made the plain
loop twice as slow as the same runs in a worker).
"""
from __future__ import annotations

import os

import sys

# the plain loop runs in the environment of Dask's worker processes (distributed.nanny.
# pre-spawn-environ): one BLAS/OpenMP thread, and glibc's MALLOC_TRIM_THRESHOLD_, which glibc
# reads when the process starts: so the benchmark starts itself again with it
WORKER_ENV = {"MALLOC_TRIM_THRESHOLD_": "65536", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
              "OPENBLAS_NUM_THREADS": "1"}
if __name__ == "__main__" and any(os.environ.get(k) != v for k, v in WORKER_ENV.items()):
    os.execve(sys.executable, [sys.executable, *sys.argv], dict(os.environ, **WORKER_ENV))
for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"     # before numpy is imported (when imported as a module)

import argparse
import json
import shutil
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "master"))

import helicosim  # noqa: E402
from helicosim import build  # noqa: E402
from helicosim import sweep as sweep_mod  # noqa: E402
from helicosim.sweep import load_sweep, run_sweep  # noqa: E402

SPEEDS = [20.0, 30.0, 40.0, 50.0, 60.0, 70.0]
AIRFRAMES = [REPO / "fmus" / "fuselage" / "airframes" / f"{a}.toml" for a in ("as350-class", "shaft-only")]
SCENARIO = {"rigid": REPO / "scenarios" / "forward-rigid.toml", "elastic": REPO / "scenarios" / "forward.toml"}


def sweep_file(folder: Path, blades: str, warm: bool, jacobian: bool = False) -> Path:
    path = folder / f"{blades}-{'warm' if warm else 'cold'}{'-jac' if jacobian else ''}.toml"
    path.write_text(f"scenario = {json.dumps(str(SCENARIO[blades]))}\n[grid]\n"
                    f'"flight.speed" = {json.dumps(SPEEDS)}\n'
                    f'"fuselage.airframe" = {json.dumps([str(a) for a in AIRFRAMES])}\n'
                    f'[sweep]\nname = "bench-{blades}"\nwarm_start = {str(warm).lower()}\n'
                    f'warm_jacobian = {str(jacobian).lower()}\n')
    return path


def bench(blades: str, work: Path, fmus: Path, compare_profiler: bool = False) -> dict:
    spec = load_sweep(sweep_file(work, blades, False))
    n = len(spec.points)
    plain = {}
    t0 = time.perf_counter()
    for p in spec.points:
        t, c = time.perf_counter(), time.process_time()
        r = helicosim.run(SCENARIO[blades], p.overrides, mcap=work / f"plain-{p.id}.mcap", fmu_dir=fmus)
        plain[p.id] = (time.perf_counter() - t, r.iterations, r.converged, time.process_time() - c)
    t_plain = time.perf_counter() - t0
    cpu_plain = sum(v[3] for v in plain.values())
    out = {"points": n, "plain": t_plain, "plain_cpu": cpu_plain}
    for workers in (1, 2):
        d = work / f"{blades}-cold-{workers}"
        t = time.perf_counter()
        res = run_sweep(spec, d, workers=workers, fmu_dir=fmus)
        out[f"sweep{workers}"] = time.perf_counter() - t
        tab = res.table
        out[f"inner{workers}"] = sum(tab["wall_time"]) / sum(v[0] for v in plain.values()) - 1.0
        out[f"cpu{workers}"] = sum(tab["cpu_time"]) / cpu_plain - 1.0
        out[f"timing{workers}"] = dict(res.timing, points=float(sum(tab["wall_time"])))
        out[f"failed{workers}"] = res.failed
        same = all(int(row["iterations"]) == plain[row["id"]][1] for _, row in tab.iterrows())
        out[f"same_iterations{workers}"] = same
        out["cold_iterations"] = int(tab["iterations"].sum())
        out[f"cold_cpu{workers}"] = float(tab["cpu_time"].sum())
    if compare_profiler:
        saved = dict(sweep_mod.WORKER_CONFIG)
        sweep_mod.WORKER_CONFIG.clear()          # Dask's defaults: the profiler on
        try:
            t = time.perf_counter()
            res = run_sweep(spec, work / f"{blades}-cold-1-profiler", workers=1, fmu_dir=fmus)
            out["sweep1_profiler"] = time.perf_counter() - t
            out["cpu1_profiler"] = sum(res.table["cpu_time"]) / cpu_plain - 1.0
            out["inner1_profiler"] = sum(res.table["wall_time"]) / sum(v[0] for v in plain.values()) - 1.0
        finally:
            sweep_mod.WORKER_CONFIG.update(saved)
    warm = run_sweep(load_sweep(sweep_file(work, blades, True)), work / f"{blades}-warm-2", workers=2,
                     fmu_dir=fmus)
    out["warm_iterations"] = int(warm.table["iterations"].sum())
    out["warm_failed"] = warm.failed
    out["sweep_warm2"] = warm.wall_time
    out["warm_cpu"] = float(warm.table["cpu_time"].sum())
    jac = load_sweep(sweep_file(work, blades, True, jacobian=True))
    nj = run_sweep(jac, work / f"{blades}-warm-jacobian-2", workers=2, fmu_dir=fmus)
    out["warm_jacobian_iterations"] = int(nj.table["iterations"].sum())
    out["warm_jacobian_cpu"] = float(nj.table["cpu_time"].sum())
    out["sweep_warm_jacobian2"] = nj.wall_time
    out["warm_jacobian_failed"] = nj.failed
    out["warm_jacobian_given"] = int((nj.table["rotor_jacobian_from"] != "").sum())
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--blades", choices=("rigid", "elastic", "both"), default="both")
    ap.add_argument("--out", help="work folder (default: a temporary one, removed)")
    ap.add_argument("--compare-profiler", action="store_true",
                    help="also a 1-worker sweep with Dask's statistical profiler on (Dask's default)")
    args = ap.parse_args()
    work = Path(args.out) if args.out else Path(tempfile.mkdtemp(prefix="bench_sweep_"))
    work.mkdir(parents=True, exist_ok=True)
    fmus = work / "fmus"
    build.build_rotor(fmus)
    for a in AIRFRAMES:
        build.build_fuselage(a, fmus)
    try:
        for blades in (("rigid", "elastic") if args.blades == "both" else (args.blades,)):
            r = bench(blades, work, fmus, args.compare_profiler)
            n = r["points"]
            print(f"\n{blades} blades, {n} points (6 speeds x 2 airframes), forward flight")
            print(f"  load average before: {os.getloadavg()[0]:.1f} (2-core machine: timings are noisy)")
            print(f"  plain helicosim.run loop      {r['plain']:7.1f} s  {60 * n / r['plain']:6.1f} points/min  "
                  f"CPU {r['plain_cpu']:.1f} s")
            for w in (1, 2):
                t = r[f"sweep{w}"]
                print(f"  sweep, {w} worker{'s' if w > 1 else ' '}              {t:7.1f} s  {60 * n / t:6.1f} points/min  "
                      f"point wall time in the worker {100 * r[f'inner{w}']:+.1f} %, CPU time "
                      f"{100 * r[f'cpu{w}']:+.1f} % over plain; "
                      f"iterations as plain: {r[f'same_iterations{w}']}; failed {r[f'failed{w}']}")
            print(f"  overhead per point, 1 worker, end to end (cluster start, shipping, results, plots): "
                  f"{100 * (r['sweep1'] - r['plain']) / r['plain']:+.1f} % "
                  f"({(r['sweep1'] - r['plain']) / n:.2f} s a point)")
            print("  where the 1-worker sweep's time went [s]: "
                  + ", ".join(f"{k} {v:.2f}" for k, v in r["timing1"].items())
                  + f" (plain loop {r['plain']:.2f}; run = submission to the last result, points = the sum "
                  "of the points' wall times in the worker)")
            print(f"  speed-up 2 workers / 1 worker {r['sweep1'] / r['sweep2']:.2f}")
            if "sweep1_profiler" in r:
                print(f"  sweep, 1 worker, Dask's profiler on {r['sweep1_profiler']:7.1f} s  point wall time in the "
                      f"worker {100 * r['inner1_profiler']:+.1f} %, CPU time {100 * r['cpu1_profiler']:+.1f} % over plain")
            print(f"  warm start (2 workers; the junction motion, the default): {r['warm_iterations']} coupling iterations against "
                  f"{r['cold_iterations']} cold ({100 * (1 - r['warm_iterations'] / r['cold_iterations']):.0f} % fewer), "
                  f"{r['sweep_warm2']:.1f} s against {r['sweep2']:.1f} s cold "
                  f"({100 * (1 - r['sweep_warm2'] / r['sweep2']):.0f} % less wall); CPU time of the points "
                  f"{r['warm_cpu']:.1f} s against {r['cold_cpu2']:.1f} s cold "
                  f"({100 * (1 - r['warm_cpu'] / r['cold_cpu2']):.0f} % less); failed {r['warm_failed']}")
            print(f"  warm start with the predecessor's own rotor Jacobian (warm_jacobian = true): "
                  f"{r['warm_jacobian_iterations']} iterations ({100 * (1 - r['warm_jacobian_iterations'] / r['cold_iterations']):.0f} % "
                  f"fewer than cold), {r['sweep_warm_jacobian2']:.1f} s, CPU time of the points {r['warm_jacobian_cpu']:.1f} s "
                  f"({100 * (1 - r['warm_jacobian_cpu'] / r['cold_cpu2']):.0f} % less than cold); "
                  f"{r['warm_jacobian_given']} points started from a Jacobian; failed {r['warm_jacobian_failed']}")
    finally:
        if not args.out:
            shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
