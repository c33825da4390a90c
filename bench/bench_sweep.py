"""Benchmark of `cosim sweep` (helicosim.sweep.run_sweep): a 12-point speed x airframe sweep
(6 speeds x 2 airframes) of the forward-flight scenario, rigid and elastic blades, on local
clusters of 1 and 2 worker processes.

    python bench/bench_sweep.py [--blades rigid|elastic|both] [--repeat N] [--speeds N]
                                [--start forkserver|spawn] [--out DIR] [--compare-profiler]

Prints, per blade model:
- plain: the 12 points run one after the other with helicosim.run in a fresh process (no Dask);
- sweep, 1 and 2 workers (warm start off, so each point's iteration path is the plain run's):
  each sweep in a fresh process of its own (`cosim sweep` is one: the client's imports of
  Dask, pandas and matplotlib are part of every sweep; run in one process, the second sweep
  would find them imported), the 1- and 2-worker sweeps in turn, --repeat pairs, medians:
  run_sweep's wall time and the whole process's, points per minute, the speed-up of 2 workers
  over 1 (the median of the pairs' ratios), the client's phases, and the overhead per point
  against the plain runs: end to end (cluster start, build check, shipping, results, plots)
  and inside the worker (the point's own wall time, and its CPU time, against its plain run:
  on a shared machine the CPU time is the steadier of the two);
- the fixed cost of a sweep (the 1-worker sweep's time beyond the plain loop's) and the best
  speed-up it allows (2 workers sharing the points perfectly, no contention for the cores:
  sweep1 / (fixed + plain / 2)), beside Dask's own floor: a local cluster of 2 workers
  started the sweep's way, one empty task each, closed, in a fresh process;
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
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "master"))

import helicosim  # noqa: E402
from helicosim import build  # noqa: E402
from helicosim import sweep as sweep_mod  # noqa: E402
from helicosim.sweep import load_sweep, run_sweep  # noqa: E402

SPEEDS = [20.0, 30.0, 40.0, 50.0, 60.0, 70.0]     # the 12 points with the 2 airframes


def speeds(n: int) -> list[float]:
    """n speeds from 20 to 70 m/s (the default 6: SPEEDS)."""
    return SPEEDS if n == len(SPEEDS) else [round(20.0 + 50.0 * i / (n - 1), 3) for i in range(n)]
AIRFRAMES = [REPO / "fmus" / "fuselage" / "airframes" / f"{a}.toml" for a in ("as350-class", "shaft-only")]
SCENARIO = {"rigid": REPO / "scenarios" / "forward-rigid.toml", "elastic": REPO / "scenarios" / "forward.toml"}


def sweep_file(folder: Path, blades: str, warm: bool, jacobian: bool = False, n_speeds: int = 6) -> Path:
    path = folder / f"{blades}-{n_speeds}-{'warm' if warm else 'cold'}{'-jac' if jacobian else ''}.toml"
    path.write_text(f"scenario = {json.dumps(str(SCENARIO[blades]))}\n[grid]\n"
                    f'"flight.speed" = {json.dumps(speeds(n_speeds))}\n'
                    f'"fuselage.airframe" = {json.dumps([str(a) for a in AIRFRAMES])}\n'
                    f'[sweep]\nname = "bench-{blades}"\nwarm_start = {str(warm).lower()}\n'
                    f'warm_jacobian = {str(jacobian).lower()}\n')
    return path


def child_plain(blades: str, sweep_toml: Path, work: Path, fmus: Path) -> dict:
    """The plain loop, in this (fresh) process: {id: [wall, iterations, converged, cpu]}."""
    spec = load_sweep(sweep_toml)
    plain = {}
    for p in spec.points:
        t, c = time.perf_counter(), time.process_time()
        r = helicosim.run(SCENARIO[blades], p.overrides, mcap=work / f"plain-{p.id}.mcap", fmu_dir=fmus)
        plain[p.id] = [time.perf_counter() - t, r.iterations, r.converged, time.process_time() - c]
    return plain


def child_sweep(sweep_toml: Path, workers: int, out: Path, fmus: Path, profiler: bool = False) -> dict:
    """One sweep, in this (fresh) process, as `cosim sweep` runs it (load_sweep, then run_sweep)."""
    if profiler:
        sweep_mod.WORKER_CONFIG.clear()          # Dask's defaults: the profiler on
    if os.environ.get("BENCH_SWEEP_START") == "spawn":
        sweep_mod.FORK_SERVER_PRELOAD.clear()    # Dask's default start: spawned workers
    shutil.rmtree(out, ignore_errors=True)
    spec = load_sweep(sweep_toml)
    t = time.perf_counter()
    res = run_sweep(spec, out, workers=workers, fmu_dir=fmus)
    wall = time.perf_counter() - t
    tab = res.table
    return {"wall": wall, "timing": res.timing, "cpu_timing": res.cpu_timing, "failed": res.failed,
            "rows": {row["id"]: [float(row["wall_time"]), float(row["cpu_time"]), int(row["iterations"]),
                                 row.get("rotor_jacobian_from") or ""]
                     for _, row in tab.iterrows()}}


def child_floor(workers: int) -> dict:
    """Dask's own fixed cost, in this (fresh) process: a local cluster started the sweep's way
    (helicosim.sweep._start_fork_server and _start_client: forked workers, the sweep's worker
    configuration), one empty task per worker, closed: no FMU, no point, no results, no plots."""
    t = time.perf_counter()
    forked = sweep_mod._start_fork_server()
    client, cluster = sweep_mod._start_client(None, workers, forked)
    client.gather(client.map(abs, range(workers), pure=False))
    sweep_mod._close_cluster(client, cluster)
    return {"wall": time.perf_counter() - t}


def in_fresh_process(*args) -> tuple[dict, float]:
    """This script's child mode in a new process: (its JSON answer, the process's wall time)."""
    t = time.perf_counter()
    out = subprocess.run([sys.executable, __file__, "--child", json.dumps([str(a) for a in args])],
                         check=True, capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1]), time.perf_counter() - t


def bench(blades: str, work: Path, fmus: Path, repeat: int, compare_profiler: bool = False,
          n_speeds: int = 6) -> dict:
    cold = sweep_file(work, blades, False, n_speeds=n_speeds)
    plain, plain_process = in_fresh_process("plain", blades, cold, work, fmus)
    n = len(plain)
    t_plain = sum(v[0] for v in plain.values())
    cpu_plain = sum(v[3] for v in plain.values())
    out = {"points": n, "plain": t_plain, "plain_cpu": cpu_plain, "plain_process": plain_process,
           "runs": {1: [], 2: []}}
    for r in range(repeat):          # the 1- and 2-worker sweeps in turn, the order alternated
        for workers in ((1, 2) if r % 2 == 0 else (2, 1)):
            res, whole = in_fresh_process("sweep", cold, workers, work / f"{blades}-cold-{workers}", fmus)
            res["process"] = whole
            out["runs"][workers].append(res)
    med = statistics.median
    for workers in (1, 2):
        runs = out["runs"][workers]
        out[f"sweep{workers}"] = med(x["wall"] for x in runs)
        out[f"process{workers}"] = med(x["process"] for x in runs)
        out[f"inner{workers}"] = med(sum(v[0] for v in x["rows"].values()) / t_plain - 1.0 for x in runs)
        out[f"cpu{workers}"] = med(sum(v[1] for v in x["rows"].values()) / cpu_plain - 1.0 for x in runs)
        out[f"timing{workers}"] = {k: med(x["timing"][k] for x in runs) for k in runs[0]["timing"]}
        out[f"cpu_timing{workers}"] = {k: med(x["cpu_timing"][k] for x in runs) for k in runs[0]["cpu_timing"]}
        out[f"failed{workers}"] = max(x["failed"] for x in runs)
        out[f"same_iterations{workers}"] = all(v[2] == plain[i][1] for x in runs for i, v in x["rows"].items())
        out[f"cold_cpu{workers}"] = med(sum(v[1] for v in x["rows"].values()) for x in runs)
    out["cold_iterations"] = sum(v[2] for v in out["runs"][2][0]["rows"].values())
    pairs = list(zip(out["runs"][1], out["runs"][2]))
    out["speedup"] = med(a["wall"] / b["wall"] for a, b in pairs)
    out["speedup_range"] = (min(a["wall"] / b["wall"] for a, b in pairs), max(a["wall"] / b["wall"] for a, b in pairs))
    out["speedup_process"] = med(a["process"] / b["process"] for a, b in pairs)
    out["speedup_run"] = med(a["timing"]["run"] / b["timing"]["run"] for a, b in pairs)
    # the sweep's fixed cost: the 1-worker sweep's time beyond its points' plain run time; with
    # the same fixed cost and the points perfectly shared by 2 workers (no tail, no contention
    # for the 2 cores), the 2-worker sweep takes fixed + plain / 2: the best speed-up possible
    fixed = out["sweep1"] - t_plain
    out["fixed"] = fixed
    out["speedup_bound"] = out["sweep1"] / (fixed + t_plain / 2)
    out["dask_floor"] = med(in_fresh_process("floor", 2)[0]["wall"] for _ in range(max(1, min(repeat, 3))))
    if compare_profiler:
        res, _ = in_fresh_process("sweep", cold, 1, work / f"{blades}-cold-1-profiler", fmus, "profiler")
        out["sweep1_profiler"] = res["wall"]
        out["cpu1_profiler"] = sum(v[1] for v in res["rows"].values()) / cpu_plain - 1.0
        out["inner1_profiler"] = sum(v[0] for v in res["rows"].values()) / t_plain - 1.0
    warm, _ = in_fresh_process("sweep", sweep_file(work, blades, True, n_speeds=n_speeds), 2, work / f"{blades}-warm-2", fmus)
    out["warm_iterations"] = sum(v[2] for v in warm["rows"].values())
    out["warm_failed"] = warm["failed"]
    out["sweep_warm2"] = warm["wall"]
    out["warm_cpu"] = sum(v[1] for v in warm["rows"].values())
    nj, _ = in_fresh_process("sweep", sweep_file(work, blades, True, jacobian=True, n_speeds=n_speeds), 2,
                             work / f"{blades}-warm-jacobian-2", fmus)
    out["warm_jacobian_iterations"] = sum(v[2] for v in nj["rows"].values())
    out["warm_jacobian_cpu"] = sum(v[1] for v in nj["rows"].values())
    out["sweep_warm_jacobian2"] = nj["wall"]
    out["warm_jacobian_failed"] = nj["failed"]
    out["warm_jacobian_given"] = sum(1 for v in nj["rows"].values() if v[3])
    return out


def main() -> None:
    if len(sys.argv) == 3 and sys.argv[1] == "--child":      # in_fresh_process
        a = json.loads(sys.argv[2])
        if a[0] == "plain":
            res = child_plain(a[1], Path(a[2]), Path(a[3]), Path(a[4]))
        elif a[0] == "floor":
            res = child_floor(int(a[1]))
        else:
            res = child_sweep(Path(a[1]), int(a[2]), Path(a[3]), Path(a[4]), profiler=len(a) > 5)
        print(json.dumps(res))
        return
    ap = argparse.ArgumentParser()
    ap.add_argument("--blades", choices=("rigid", "elastic", "both"), default="both")
    ap.add_argument("--repeat", type=int, default=3,
                    help="pairs of 1- and 2-worker sweeps, in turn (default 3; medians)")
    ap.add_argument("--speeds", type=int, default=len(SPEEDS),
                    help="speeds from 20 to 70 m/s, times the 2 airframes (default 6: the 12 points; "
                         "more shows how the sweep's fixed costs are spread)")
    ap.add_argument("--start", choices=("forkserver", "spawn"), default="forkserver",
                    help="how the local workers start: forked from the fork server (the sweep's "
                         "default) or spawned (Dask's default, the sweep before 15 Dec 2026)")
    ap.add_argument("--out", help="work folder (default: a temporary one, removed)")
    ap.add_argument("--compare-profiler", action="store_true",
                    help="also a 1-worker sweep with Dask's statistical profiler on (Dask's default)")
    args = ap.parse_args()
    os.environ["BENCH_SWEEP_START"] = args.start       # read by the child processes
    work = Path(args.out) if args.out else Path(tempfile.mkdtemp(prefix="bench_sweep_"))
    work.mkdir(parents=True, exist_ok=True)
    fmus = work / "fmus"
    build.build_rotor(fmus)
    for a in AIRFRAMES:
        build.build_fuselage(a, fmus)
    try:
        for blades in (("rigid", "elastic") if args.blades == "both" else (args.blades,)):
            load = os.getloadavg()[0]
            r = bench(blades, work, fmus, args.repeat, args.compare_profiler, args.speeds)
            n = r["points"]
            print(f"\n{blades} blades, {n} points ({args.speeds} speeds x 2 airframes), forward flight; every sweep and the "
                  f"plain loop in a fresh process; {args.repeat} pairs of sweeps, medians; workers: {args.start}")
            print(f"  load average before: {load:.1f}, after: {os.getloadavg()[0]:.1f} (2-core machine: timings are noisy)")
            print(f"  plain helicosim.run loop      {r['plain']:7.1f} s  {60 * n / r['plain']:6.1f} points/min  "
                  f"CPU {r['plain_cpu']:.1f} s (the runs; the whole process {r['plain_process']:.1f} s)")
            for w in (1, 2):
                t = r[f"sweep{w}"]
                print(f"  sweep, {w} worker{'s' if w > 1 else ' '}              {t:7.1f} s  {60 * n / t:6.1f} points/min  "
                      f"(the whole process {r[f'process{w}']:.1f} s); "
                      f"point wall time in the worker {100 * r[f'inner{w}']:+.1f} %, CPU time "
                      f"{100 * r[f'cpu{w}']:+.1f} % over plain; "
                      f"iterations as plain: {r[f'same_iterations{w}']}; failed {r[f'failed{w}']}")
            print(f"  overhead per point, 1 worker, end to end (cluster start, shipping, results, plots): "
                  f"{100 * (r['sweep1'] - r['plain']) / r['plain']:+.1f} % "
                  f"({(r['sweep1'] - r['plain']) / n:.2f} s a point)")
            for w in (1, 2):
                print(f"  where the {w}-worker sweep's time went [s]: "
                      + ", ".join(f"{k} {v:.2f}" for k, v in r[f"timing{w}"].items())
                      + "; the client's CPU time: "
                      + ", ".join(f"{k} {v:.2f}" for k, v in r[f"cpu_timing{w}"].items()))
            print(f"  (plain loop {r['plain']:.2f} s; run = submission to the last result)")
            lo, hi = r["speedup_range"]
            print(f"  speed-up 2 workers / 1 worker: run_sweep {r['speedup']:.2f} (pairs {lo:.2f}-{hi:.2f}); "
                  f"the whole process {r['speedup_process']:.2f}; the run phase alone {r['speedup_run']:.2f}")
            print(f"  fixed cost of a sweep (1-worker sweep - plain loop): {r['fixed']:.2f} s; the best speed-up it "
                  f"allows (the points perfectly shared, no contention): {r['speedup_bound']:.2f}; of it, Dask's own "
                  f"floor (a local cluster of 2 forked workers started, 2 empty tasks, closed): {r['dask_floor']:.2f} s")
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
