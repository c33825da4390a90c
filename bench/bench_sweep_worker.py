"""Where a sweep point's time goes in a Dask worker against a plain process (docs/sweeps.md,
"Where the overhead per point went").

    python bench/bench_sweep_worker.py [--blades rigid|elastic] [--points N] [--repeat R]
                                       [--modes plain,dask,...]

Runs the same points (the first N of bench_sweep.py's 12-point speed x airframe sweep, warm
start off) through the sweep's own task body, `helicosim.sweep.run_point` (helicosim.run
plus the point's summary, MCAP log, row.json, junction and Jacobian files), in a fresh
process per mode and repetition, the modes alternated (A B C A B C ...). Every process has
the environment of Dask's worker processes (distributed.nanny.pre-spawn-environ: one
BLAS/OpenMP thread and MALLOC_TRIM_THRESHOLD_=65536), so the modes compare like with like.
The first point of each process (its imports) is not counted. Modes:

- plain: run_point in the main thread of a plain process (no Dask cluster);
- plain-run: helicosim.run alone (what bench_sweep.py's plain loop does: no summary, no row
  files, `distributed` not imported);
- plain-thread: run_point in a second thread of a plain process (the main thread waiting), as
  a Dask worker runs its tasks in a thread of its own;
- plain-freeze: plain, with the heap frozen as a worker freezes its own (gc.freeze after the
  first point);
- dask: run_point as the sweep submits it, in a 1-worker local cluster with the sweep's worker
  configuration (helicosim.sweep.WORKER_CONFIG) and stop event;
- dask-nofreeze: the same without the worker's heap freeze (helicosim.sweep.FREEZE_POINTS = 0);
- dask-poll: the same, polling the stop event at every iteration (STOP_POLL_INTERVAL = 0);
- dask-switch: the same with sys.setswitchinterval(0.05) in the worker (Python's default 0.005);
- dask-loud: the same with the worker's event loop woken as often as Dask's defaults (LOUD: the
  tick, the memory monitor and the system monitor every 20 ms, 100 ms, 500 ms, where the
  sweep's WORKER_CONFIG has 1 s, 1 s, 2 s).
The "loop" column is the process's CPU time outside the point's thread (the worker's event
loop and Dask's other threads).

Prints per mode the median over the repetitions of the counted points' wall time, the
process's CPU time, the point thread's CPU time, the time inside the cyclic garbage
collector (gc.callbacks, thread time), the full (generation 2) collections, the minor page
faults and the GC-tracked objects, and each mode's CPU time against plain's, paired per
repetition. Timings on a shared machine are noisy: compare the paired ratios.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
MODES = ("plain", "plain-run", "plain-thread", "plain-freeze", "dask", "dask-nofreeze", "dask-poll",
         "dask-switch", "dask-loud")
# dask-loud: the worker's event loop at Dask's defaults (the tick, the memory monitor and the
# system monitor every 20 ms, 100 ms, 500 ms; helicosim.sweep.WORKER_CONFIG: 1 s, 1 s, 2 s)
LOUD = {"distributed.admin.tick.interval": "20ms", "distributed.worker.memory.monitor-interval": "100ms",
        "distributed.admin.system-monitor.interval": "500ms"}
ENV = {"MALLOC_TRIM_THRESHOLD_": "65536", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
       "OPENBLAS_NUM_THREADS": "1"}


def instrumented(task, rotor, fuselage, mode):
    """One point, measured: in the mode's process (and thread)."""
    import gc
    import resource
    import sys
    import time

    from helicosim import sweep
    if mode == "dask-nofreeze":
        sweep.FREEZE_POINTS = 0
    if mode == "dask-poll":
        sweep.STOP_POLL_INTERVAL = 0.0
    if mode == "dask-switch":
        sys.setswitchinterval(0.05)
    gct = {"t": 0.0, "n2": 0, "start": 0.0}

    def cb(phase, info):
        if phase == "start":
            gct["start"] = time.thread_time()
        else:
            gct["t"] += time.thread_time() - gct["start"]
            gct["n2"] += info["generation"] == 2

    r0 = resource.getrusage(resource.RUSAGE_SELF)
    w, c, t = time.perf_counter(), time.process_time(), time.thread_time()
    gc.callbacks.append(cb)
    try:
        if mode == "plain-run":
            import helicosim
            r = helicosim.run(task["scenario_path"], task["overrides"], mcap=task["dir"] + ".mcap",
                              fmu_dir=task["fmus"])
            status = r.status
        else:
            status = sweep.run_point(task, rotor, fuselage, None)["row"]["status"]
    finally:
        gc.callbacks.remove(cb)
    w, c, t = time.perf_counter() - w, time.process_time() - c, time.thread_time() - t
    r1 = resource.getrusage(resource.RUSAGE_SELF)
    return {"wall": w, "cpu": c, "thread": t, "gc": gct["t"], "full_gc": gct["n2"],
            "minflt": r1.ru_minflt - r0.ru_minflt, "objects": len(gc.get_objects()), "status": status}


def child(args) -> None:
    """One process: the points of one mode; prints the sums as JSON."""
    sys.path.insert(0, str(REPO / "bench"))
    import bench_sweep as B
    from helicosim import build
    from helicosim import sweep as S

    work = Path(args.work)
    fmus = Path(args.fmus)
    spec = S.load_sweep(B.sweep_file(work, args.blades, False))
    rotor = str(Path(build.build_rotor(fmus)).resolve())
    tasks = []
    for p in spec.points[: args.points]:
        af = p.scenario["fuselage.airframe"]
        tasks.append(({"dir": str(work / args.mode / p.id), "scenario": p.scenario,
                       "row": S._base_row(spec, p, None), "stop_event": None,
                       "scenario_path": str(B.SCENARIO[args.blades]), "overrides": p.overrides,
                       "fmus": str(fmus)},
                      rotor, str(Path(build.build_fuselage(af, fmus)).resolve()) if af else None))
    tasks = [tasks[0]] + tasks          # the first point (the imports) is not counted
    if args.mode.startswith("dask"):
        import logging

        import dask
        from distributed import Client, Event, LocalCluster
        with dask.config.set(dict(S.WORKER_CONFIG, **(LOUD if args.mode == "dask-loud" else {}))):
            cluster = LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                   dashboard_address=None, silence_logs=logging.ERROR)
        client = Client(cluster)
        Event("bench-stop", client=client)
        res = []
        for task, rotor_, fus in tasks:
            task = dict(task, stop_event="bench-stop")
            res.append(client.submit(instrumented, task, rotor_, fus, args.mode, pure=False).result())
        client.close()
        cluster.close()
    elif args.mode == "plain-thread":
        import threading
        res = []
        th = threading.Thread(target=lambda: res.extend(instrumented(t, r, f, args.mode) for t, r, f in tasks))
        th.start()
        th.join()
    else:
        res = []
        for i, (t, r, f) in enumerate(tasks):
            if args.mode == "plain-freeze" and i < S.FREEZE_POINTS:
                import gc
                gc.collect()
                gc.freeze()
            res.append(instrumented(t, r, f, args.mode))
    res = res[1:]
    out = {k: sum(r[k] for r in res) for k in ("wall", "cpu", "thread", "gc", "full_gc", "minflt")}
    out["objects"] = res[-1]["objects"]
    out["statuses"] = sorted({r["status"] for r in res})
    print("RESULT " + json.dumps(out), flush=True)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--blades", choices=("rigid", "elastic"), default="rigid")
    ap.add_argument("--points", type=int, default=12, help="points counted per process (<= 12)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--modes", default="plain,plain-run,dask,dask-nofreeze")
    ap.add_argument("--mode", help=argparse.SUPPRESS)
    ap.add_argument("--work", help=argparse.SUPPRESS)
    ap.add_argument("--fmus", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.mode:
        child(args)
        return
    import tempfile
    modes = args.modes.split(",")
    for m in modes:
        if m not in MODES:
            ap.error(f"unknown mode {m!r} (expected {', '.join(MODES)})")
    work = Path(tempfile.mkdtemp(prefix="bench_sweep_worker_"))
    fmus = work / "fmus"
    env = dict(os.environ, **ENV)
    results: dict[str, list[dict]] = {m: [] for m in modes}
    print(f"{args.blades} blades, {args.points} points a process, {args.repeat} repetitions; "
          f"load average before: {os.getloadavg()[0]:.2f} (2-core machine: timings are noisy)")
    t0 = time.perf_counter()
    for rep in range(args.repeat):
        for m in modes:
            p = subprocess.run([sys.executable, __file__, "--mode", m, "--blades", args.blades,
                                "--points", str(args.points), "--work", str(work), "--fmus", str(fmus)],
                               env=env, capture_output=True, text=True, cwd=REPO)
            line = [ln for ln in p.stdout.splitlines() if ln.startswith("RESULT ")]
            if p.returncode or not line:
                sys.exit(f"{m} failed ({p.returncode}):\n{p.stderr[-3000:]}")
            results[m].append(json.loads(line[0][7:]))
    print(f"load average after: {os.getloadavg()[0]:.2f}; {time.perf_counter() - t0:.0f} s")
    print(f"{'mode':14s} {'wall':>7s} {'CPU':>7s} {'thread':>7s} {'loop':>6s} {'in GC':>7s} {'full GC':>7s} "
          f"{'minflt':>7s} {'objects':>8s}   CPU / plain's, paired")
    base = results.get("plain")
    for m in modes:
        rs = results[m]
        med = {k: statistics.median(r[k] for r in rs) for k in rs[0] if k != "statuses"}
        ratio = ""
        if base is not None and m != "plain":
            rat = [r["cpu"] / b["cpu"] - 1 for r, b in zip(rs, base)]
            ratio = " ".join(f"{100 * x:+.1f}%" for x in rat) + f"  (median {100 * statistics.median(rat):+.1f} %)"
        loop = statistics.median(r["cpu"] - r["thread"] for r in rs)
        print(f"{m:14s} {med['wall']:7.2f} {med['cpu']:7.2f} {med['thread']:7.2f} {loop:6.3f} {med['gc']:7.3f} "
              f"{med['full_gc']:7.0f} {med['minflt']:7.0f} {med['objects']:8.0f}   {ratio}")
    statuses = {s for rs in results.values() for r in rs for s in r["statuses"]}
    print(f"statuses: {sorted(statuses)}; seconds summed over the counted points")


if __name__ == "__main__":
    main()
