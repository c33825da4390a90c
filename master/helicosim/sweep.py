"""Sweeps (`cosim sweep`): many coupled runs of one base scenario on Dask (docs/sweeps.md).

A sweep file names a base scenario and the swept keys:

    scenario = "forward.toml"                 # relative to the sweep file
    [grid]                                    # full factorial, first key varies slowest
    "flight.speed" = [0.0, 20.0, 40.0]
    "fuselage.airframe" = ["../a.toml", "../b.toml"]
    [[cases]]                                 # explicit points, added to the grid
    "flight.speed" = 80.0
    [sweep]
    name = "speed-sweep"
    warm_start = true
    warm_jacobian = false                     # the default; see below

Every point is validated in the client (the scenario loader, with the point's values as
overrides) before anything is built or submitted; the FMUs are built once in the client and
only their paths (local cluster) or bytes (an existing cluster) go to the workers. Each point
is one `helicosim.run` in a worker process, writing DIR/points/<id>/{run.mcap, summary.json,
row.json, junction.json}; DIR/results.parquet and results.csv are assembled from the
row.json files, so a finished point is never lost, and a second run on the same DIR skips
the converged points (resume).

Warm start: the points form chains along the first swept key (all other swept keys equal);
a point starts its partition iteration from the converged junction motion of its
predecessor in the chain (the nearest smaller value of the first key), submitted when the
predecessor finishes. The chains are fixed by the sweep file, not by the workers or the
order of completion, so the numbers do not depend on the number of workers either way.
With receptance-qn (the default acceleration) and `warm_jacobian = true`, a warm-started
point also starts from its predecessor's rotor Jacobian (`helicosim.run(...,
rotor_jacobian0=...)`) instead of taking the rotor FMU's directional derivatives, when the
predecessor took that Jacobian from the rotor FMU itself (not one it was given in turn: a
Jacobian is at most one point of the chain old).
"""
from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
import tempfile
import threading
import time
import uuid
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from helicosim_fmi import toml_input

from .errors import InputError
from .scenario import KEYS, PATH_KEYS, SET_SOURCE, TABLES, Scenario, load_scenario

SWEEP_TOP_LEVEL = ("scenario", "grid", "cases", "sweep")
SWEEP_OPTIONS = {"name": str, "warm_start": bool, "warm_jacobian": bool}
RESERVED = ("output.mcap", "output.summary")   # the sweep writes each point's outputs
DEFAULT_FMU_DIR = Path("build") / "fmus"
# Dask configuration of the local cluster's workers (docs/sweeps.md, "Where the overhead per
# point went"): the worker's statistical profiler (distributed.worker.profile, a thread that
# takes the GIL every 10 ms to sample every thread's stack) cost up to 15 % of a point's CPU
# time (measured: rigid blades, CPU time of 5 points in one worker against the same runs in a
# plain process: +21 % with it, +6 % without; 3-7 points of percent in bench_sweep's runs)
WORKER_CONFIG = {"distributed.worker.profile.enabled": False,
                 # the worker's event loop woken less often than Dask's 20 ms tick, 100 ms
                 # memory monitor and 500 ms system monitor: its thread's CPU time over 12
                 # rigid-blade points fell from 0.15 to 0.05 s (2 % of the points' CPU time;
                 # measured, bench/bench_sweep_worker.py --modes dask,dask-quiet)
                 "distributed.admin.tick.interval": "1s",
                 "distributed.worker.memory.monitor-interval": "1s",
                 "distributed.admin.system-monitor.interval": "2s"}

# progress(event, data): "start" {total, skipped, workers}, "update" {done, failed,
# running, total, eta}, "point" {row}
Progress = Callable[[str, dict], None]


# --------------------------------------------------------------------------- the sweep file

@dataclass
class Point:
    index: int
    id: str
    origin: str                   # "grid point 3" or "cases[1]"
    values: dict[str, Any]        # swept key -> value as written in the sweep file
    overrides: list[str]          # the `--set` strings of this point (paths absolute)
    scenario: Scenario            # validated
    previous: str | None = None   # warm start: the id of the predecessor in its chain

    def describe(self) -> str:
        return f"{self.origin} ({', '.join(f'{k}={_short(v)}' for k, v in self.values.items())})"


@dataclass
class SweepSpec:
    path: Path
    name: str
    scenario_path: Path
    keys: list[str]               # swept keys: the grid's, then keys only the cases set
    points: list[Point]
    warm_start: bool
    warm_jacobian: bool = False   # with warm_start: also the predecessor's own rotor Jacobian


def _short(v) -> str:
    if isinstance(v, str) and v.endswith(".toml"):
        return Path(v).stem
    return repr(v) if isinstance(v, str) else str(v)


def toml_value(v) -> str:
    """A Python value as a TOML value (the `--set` syntax)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{json.dumps(str(k))} = {toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(f"cannot write {type(v).__name__} as TOML")


def _check_key(file, key: str, where: str) -> None:
    if key not in KEYS:
        hint = " (a table; sweep one of its keys)" if key in TABLES else ""
        raise InputError(file, key, f"{where}: unknown scenario key{hint}")
    if key in RESERVED:
        raise InputError(file, key, f"{where}: the sweep writes each point's outputs to DIR/points/<id>/; "
                         "this key cannot be swept")


def point_id(overrides: list[str], scenario_text: str) -> str:
    h = hashlib.sha256(scenario_text.encode())
    for o in sorted(overrides):
        h.update(b"\0" + o.encode())
    return h.hexdigest()[:12]


def load_sweep(path) -> SweepSpec:
    """Read and validate a sweep file and every point's scenario (InputError: exit 2)."""
    path = Path(path)
    text, tree = toml_input.read(path)
    f = str(path)
    for k in tree:
        if k not in SWEEP_TOP_LEVEL:
            raise InputError(f, k, f"unknown sweep key (expected {', '.join(SWEEP_TOP_LEVEL)})")
    if "scenario" not in tree:
        raise InputError(f, "scenario", "missing: name the base scenario file")
    if not isinstance(tree["scenario"], str):
        raise InputError(f, "scenario", "must be a file name (string)")
    scenario_path = (path.parent / tree["scenario"]).resolve()
    if not scenario_path.is_file():
        raise InputError(f, "scenario", f"base scenario not found: {scenario_path}")

    opts = tree.get("sweep", {})
    if not isinstance(opts, dict):
        raise InputError(f, "sweep", "must be a table")
    for k, v in opts.items():
        if k not in SWEEP_OPTIONS:
            raise InputError(f, f"sweep.{k}", f"unknown option (expected {', '.join(SWEEP_OPTIONS)})")
        if not isinstance(v, SWEEP_OPTIONS[k]):
            raise InputError(f, f"sweep.{k}", f"expected a {SWEEP_OPTIONS[k].__name__}, got {v!r}")
    name = opts.get("name", path.stem)
    warm = opts.get("warm_start", False)

    grid = tree.get("grid", {})
    if not isinstance(grid, dict):
        raise InputError(f, "grid", "must be a table of key = [values]")
    for k, vals in grid.items():
        _check_key(f, k, "grid")
        if not isinstance(vals, list):
            raise InputError(f, k, f"grid: expected an array of values, got {vals!r}")
        if not vals:
            raise InputError(f, k, "grid: empty array (no values to sweep)")
    cases = tree.get("cases", [])
    if not isinstance(cases, list) or not all(isinstance(c, dict) for c in cases):
        raise InputError(f, "cases", "must be an array of tables ([[cases]])")
    for i, case in enumerate(cases):
        if not case:
            raise InputError(f, f"cases[{i}]", "empty case (no keys)")
        for k in case:
            _check_key(f, k, f"cases[{i}]")
    if not grid and not cases:
        raise InputError(f, "grid", "empty sweep: give [grid] values or [[cases]]")

    keys = list(grid)
    for case in cases:
        keys += [k for k in case if k not in keys]

    raw: list[tuple[str, dict]] = []
    if grid:
        for j, combo in enumerate(itertools.product(*grid.values())):
            raw.append((f"grid point {j}", dict(zip(grid, combo))))
    for i, case in enumerate(cases):
        raw.append((f"cases[{i}]", dict(case)))

    base_text = toml_input.read_text(scenario_path)
    points: list[Point] = []
    seen: set[str] = set()
    for origin, values in raw:
        overrides = []
        for k, v in values.items():
            if k in PATH_KEYS and isinstance(v, str):
                v = str((path.parent / Path(v).expanduser()).resolve())
            try:
                overrides.append(f"{k}={toml_value(v)}")
            except TypeError as exc:
                raise InputError(f, k, f"{origin}: {exc}") from None
        label = f"{origin} ({', '.join(f'{k}={_short(v)}' for k, v in values.items())})"
        try:
            sc = load_scenario(scenario_path, overrides, purpose="run")
        except InputError as exc:
            if exc.file == SET_SOURCE:
                raise InputError(f, exc.key, f"{label}: {exc.message}") from None
            raise InputError(exc.file, exc.key, f"{exc.message} (in {label} of {f})") from None
        pid = point_id(overrides, base_text)
        if pid in seen:      # a case that repeats a grid point: run it once
            continue
        seen.add(pid)
        points.append(Point(len(points), pid, origin, values, overrides, sc))
    if warm:
        _chain(points, keys)
    return SweepSpec(path=path, name=name, scenario_path=scenario_path, keys=keys, points=points,
                     warm_start=warm, warm_jacobian=opts.get("warm_jacobian", False))


def _chain(points: list[Point], keys: list[str]) -> None:
    """Warm-start chains: the points that share every swept key but the first, ordered by
    the first key; each point's predecessor is the previous one in its chain."""
    first, rest = keys[0], keys[1:]
    groups: dict[str, list[Point]] = {}
    for p in points:
        g = json.dumps([str(p.scenario[k]) for k in rest])
        groups.setdefault(g, []).append(p)
    for members in groups.values():
        try:
            members = sorted(members, key=lambda p: (float(p.scenario[first]), p.index))
        except (TypeError, ValueError):
            pass      # not numbers: the order of the sweep file
        for a, b in zip(members, members[1:]):
            b.previous = a.id


# --------------------------------------------------------------------------- rows

def _nb_amplitude(series: dict | None, blades: int) -> float | None:
    if not isinstance(series, dict):
        return None
    cos, sin = series.get("cos") or [], series.get("sin") or []
    if len(cos) < blades or len(sin) < blades or cos[blades - 1] is None or sin[blades - 1] is None:
        return None
    return math.hypot(cos[blades - 1], sin[blades - 1])


def _fourier_leaves(tree, prefix: str):
    """(path, Fourier dict) of every {"mean", "cos", "sin"} dict in a nested dict."""
    if isinstance(tree, dict):
        if "cos" in tree and "sin" in tree:
            yield prefix, tree
            return
        for k, v in tree.items():
            yield from _fourier_leaves(v, f"{prefix}.{k}")


def row_from_summary(summary: dict, blades: int) -> dict:
    """The result columns of one point from its summary JSON: converged, iterations,
    residual, thrust, mu, trim controls (summary["trim"], if any), the mean and N_b/rev
    amplitude of each hub load, and the N_b/rev amplitude of every station acceleration
    the summary holds (`stations.<name>.<ax|ay|az>`, if any)."""
    row: dict[str, Any] = {"converged": bool(summary.get("converged")),
                           "iterations": summary.get("iterations"),
                           "residual": summary.get("residual"),
                           "thrust": summary.get("thrust"), "mu": summary.get("mu")}
    trim = summary.get("trim")
    if isinstance(trim, dict):
        def flat(t, pre):
            for k, v in t.items():
                if isinstance(v, dict):
                    yield from flat(v, f"{pre}.{k}")
                elif isinstance(v, (int, float, bool)) or v is None:
                    yield f"{pre}.{k}", v
        row.update(dict(flat(trim, "trim")))
    for name, series in (summary.get("hub_loads") or {}).items():
        row[f"hub.{name}.mean"] = series.get("mean")
        row[f"hub.{name}.nbrev"] = _nb_amplitude(series, blades)
    stations = summary.get("stations")
    flat_stations = {k: v for k, v in summary.items() if k.startswith("stations.")}
    for p, series in itertools.chain(_fourier_leaves(stations, "stations") if stations else (),
                                     ((k, v) for k, v in flat_stations.items() if isinstance(v, dict))):
        row[f"{p}.nbrev"] = _nb_amplitude(series, blades)
    return row


def _json_value(v):
    if isinstance(v, Path):
        return str(v)
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def _write_json(path: Path, data) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{uuid.uuid4().hex[:6]}")
    tmp.write_text(json.dumps(data, indent=1, default=str) + "\n", encoding="utf-8")
    os.replace(tmp, path)


# --------------------------------------------------------------------------- worker side

def _local_fmu(ref) -> str:
    """A shipped FMU on this worker: a path, or (name, sha256, bytes) written once into a
    per-machine cache folder keyed by the content hash."""
    if isinstance(ref, (str, Path)):
        return str(ref)
    name, digest, data = ref
    folder = Path(tempfile.gettempdir()) / "helicosim-fmus" / digest
    target = folder / name
    if not target.is_file():
        folder.mkdir(parents=True, exist_ok=True)
        tmp = folder / f".{name}.{os.getpid()}.partial"
        tmp.write_bytes(data)
        os.replace(tmp, target)
    return str(target)


# a point polls the sweep's stop event at most this often [s] (between partition iterations)
STOP_POLL_INTERVAL = 0.25
# the points after which a worker freezes its heap (gc.freeze, _freeze_worker_heap): the first
# (Dask's own objects) and the second (the modules the first point imported)
FREEZE_POINTS = 2
_points_started = [0]


def _freeze_worker_heap() -> None:
    """Move the worker process's long-lived objects out of the cyclic garbage collector's
    reach (gc.freeze) at the start of its first FREEZE_POINTS points, after a collection.

    A Dask worker process holds some 93,000 GC-tracked objects once it has run a point
    (distributed, tornado, ..., helicosim, scipy, fmpy, the FMU packages) against 57,000 in a
    plain `helicosim.run` loop, and every full collection walks all of them: a rigid-blade
    point triggers about one; over 12 points 0.64 s in the collector in the worker against
    0.47 s in the plain loop, 0.25 s frozen (measured, docs/sweeps.md, "The in-worker
    overhead, found and cut"). Frozen, they are never walked again; the points' own objects
    are collected as before (objects frozen here that later become cyclic garbage are not:
    module-level state, not per-point data)."""
    import gc
    if _points_started[0] < FREEZE_POINTS:
        _points_started[0] += 1
        gc.collect()
        gc.freeze()


def _throttled(is_set: Callable[[], bool], interval: float) -> Callable[[], bool]:
    """should_stop() from a stop event's is_set, asked at most once every `interval` seconds
    (the last answer in between; True once seen stays True). A Dask Event's is_set() is a
    round trip to the scheduler: 0.8 ms wall and 0.6 ms of the worker's CPU on an idle
    machine, and much more wall time on a loaded one (measured, docs/sweeps.md)."""
    last = [-math.inf, False]     # (when is_set was last asked, its answer)

    def should_stop() -> bool:
        now = time.monotonic()
        if not last[1] and now - last[0] >= interval:
            last[0] = now
            try:
                last[1] = bool(is_set())
            except Exception:   # the scheduler is gone: finish the point and write it
                last[1] = False
        return last[1]
    return should_stop


def run_point(task: dict, rotor_ref, fuselage_ref=None, junction0=None) -> dict:
    """One sweep point in a worker: helicosim.run; never raises. Writes row.json and
    junction.json in the point's folder and returns {"row": ..., "junction": ...}."""
    import numpy as np

    from .api import run

    t0 = time.perf_counter()
    c0 = time.process_time()
    started = time.time()
    point_dir = Path(task["dir"])
    point_dir.mkdir(parents=True, exist_ok=True)
    scenario: Scenario = task["scenario"]
    row = dict(task["row"])
    try:
        from distributed import get_worker
        row["worker"] = f"{get_worker().address} pid {os.getpid()}"
        _freeze_worker_heap()
    except Exception:
        row["worker"] = f"pid {os.getpid()}"
    stop_name = task.get("stop_event")
    should_stop = None
    if stop_name:
        try:
            from distributed import Event
            should_stop = _throttled(Event(stop_name).is_set, STOP_POLL_INTERVAL)
        except Exception:
            should_stop = None
    junction = jacobian = None
    try:
        rotor = _local_fmu(rotor_ref)
        if fuselage_ref is not None:
            scenario.values["fuselage.fmu"] = Path(_local_fmu(fuselage_ref))
            scenario.values["fuselage.airframe"] = None
        jac0 = task.get("rotor_jacobian0")
        jac0 = None if jac0 is None else np.asarray(jac0, dtype=float)
        res = run(scenario, mcap=point_dir / "run.mcap", summary=point_dir / "summary.json",
                  rotor_fmu=rotor, should_stop=should_stop,
                  junction0=None if junction0 is None else np.asarray(junction0),
                  rotor_jacobian0=jac0)
        row.update(row_from_summary(res.summary, scenario["rotor.blades"]))
        row.update(status=res.status, message=res.message)
        # the run's last rotor Jacobian is its own (the rotor FMU's, taken in this run) unless
        # it is the one it was given, kept to the end
        own = res.rotor_jacobian is not None and not (
            jac0 is not None and (res.rotor_jacobian is jac0 or np.array_equal(res.rotor_jacobian, jac0)))
        row["rotor_jacobian_own"] = own
        if res.junction is not None and res.converged:
            junction = np.asarray(res.junction).tolist()
            if own:      # a given Jacobian is not passed on: it would age along the chain
                jacobian = np.asarray(res.rotor_jacobian).tolist()
    except BaseException as exc:      # a point's failure is a row, not a crash of the sweep
        row.update(status="failed", converged=False,
                   message=f"{exc.__class__.__name__}: {' '.join(str(exc).split())}"[:2000])
        if isinstance(exc, (KeyboardInterrupt, SystemExit)):
            row["status"] = "interrupted"
    row["wall_time"] = time.perf_counter() - t0
    row["start_time"] = started      # UNIX time [s]: with wall_time, the sweep's timeline
    row["cpu_time"] = time.process_time() - c0    # the worker process's CPU time, all threads
    row = {k: _json_value(v) for k, v in row.items()}
    if row["status"] != "interrupted":
        _write_json(point_dir / "junction.json", junction)
        _write_json(point_dir / "rotor_jacobian.json", jacobian)
        _write_json(point_dir / "row.json", row)
    return {"row": row, "junction": junction}


# --------------------------------------------------------------------------- client side

@dataclass
class SweepResult:
    """The outcome of `run_sweep`: the table (one row per point, pandas), counts, paths."""

    spec: SweepSpec
    directory: Path
    table: Any                    # pandas.DataFrame
    ran: int                      # points run this time
    skipped: int                  # points already done (resume)
    failed: int                   # points whose status is not "converged"
    missing: int                  # points without a result (interrupted)
    interrupted: bool
    parquet: Path
    csv: Path
    plots: list[Path] = field(default_factory=list)
    wall_time: float = 0.0
    # points an earlier run had converged with other FMUs (another airframe file content,
    # another model version: the rows' rotor_fmu / fuselage_fmu hashes), run again
    stale: int = 0
    # the client's phases [s]: load (the sweep file and every point's scenario), build (the
    # fork server's start and the FMU builds or their hash check), cluster (start or connect),
    # run (submission to the last result), preload (waiting for the background imports of
    # pandas and matplotlib), results (the table), plots, close (waiting for the client and the
    # local cluster to close, which they do in the background from the end of run on)
    timing: dict[str, float] = field(default_factory=dict)
    # this process's CPU time in each phase [s] (all its threads: with the local cluster, the
    # scheduler's and the nannies' event loop, the background imports)
    cpu_timing: dict[str, float] = field(default_factory=dict)

    @property
    def success(self) -> bool:
        return not self.failed and not self.missing and not self.interrupted


def _base_row(spec: SweepSpec, p: Point, warm: str | None, jacobian_from: str | None = None) -> dict:
    row = {"index": p.index, "id": p.id, "origin": p.origin}
    for k in spec.keys:
        v = p.values.get(k, p.scenario[k])
        row[k] = str(v) if isinstance(v, Path) else v
    row["warm_start_from"] = warm or ""
    row["rotor_jacobian_from"] = jacobian_from or ""
    return row


def _read_row(point_dir: Path) -> dict | None:
    try:
        return json.loads((point_dir / "row.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def _read_junction(point_dir: Path, name: str = "junction.json"):
    try:
        return json.loads((point_dir / name).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def _preload_outputs() -> None:
    """Import what write_results and write_plots use (pandas, its Parquet engine pyarrow,
    matplotlib's Figure and Agg canvas: about 0.4 s of a sweep's fixed cost, measured) in a
    background thread of the client while the points run; a failed import shows later."""
    try:
        import pandas  # noqa: F401
        import pyarrow.parquet  # noqa: F401
        from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: F401
        from matplotlib.figure import Figure  # noqa: F401
    except Exception:
        pass


def _close_cluster(client, cluster) -> None:
    try:
        client.close(timeout=10)
    except Exception:
        pass
    if cluster is not None:
        try:
            cluster.close(timeout=10)
        except Exception:
            pass


# the local cluster's worker processes are forked from a fork server that imported these first
# (docs/sweeps.md, "What runs where"); empty: Dask's default, spawned workers
FORK_SERVER_PRELOAD = ["helicosim.sweep_worker_preload"]


def _start_fork_server() -> bool:
    """Start the fork server the local cluster's workers are forked from, if the platform has
    one (not Windows): a process of its own, started now with the workers' environment
    (distributed.nanny.pre-spawn-environ: one BLAS/OpenMP thread, ..., which numpy and glibc
    read only at their start, so they must be set before the preload), importing
    FORK_SERVER_PRELOAD on a free core while this process checks the FMUs, imports Dask and
    starts the scheduler. Returns whether the workers can be forked from it. A fork server
    already running in this process (an earlier sweep's) is reused as it is."""
    import multiprocessing
    if not FORK_SERVER_PRELOAD or "forkserver" not in multiprocessing.get_all_start_methods():
        return False
    from multiprocessing import forkserver

    import dask
    multiprocessing.get_context("forkserver").set_forkserver_preload(FORK_SERVER_PRELOAD)
    env = dict(os.environ)
    try:
        os.environ.update({k: str(v) for k, v in
                           (dask.config.get("distributed.nanny.pre-spawn-environ") or {}).items()})
        forkserver.ensure_running()
    except Exception:
        return False
    finally:
        os.environ.clear()
        os.environ.update(env)
    # Dask would otherwise, at the first nanny's start, import its own preload list in this
    # process (numpy, pandas, ...: 0.3 s on the client's critical path) for a fork server
    # that is already running
    try:
        import distributed.utils
        distributed.utils._forkserver_preload_set = True
    except Exception:
        pass
    return True


def _start_client(scheduler: str | None, workers: int | None, forked: bool = False):
    """A client of the cluster at `scheduler`, or of a new local cluster of `workers`
    processes: forked from the fork server when `forked` (_start_fork_server), else spawned."""
    import logging

    if scheduler:
        from distributed import Client
        return Client(scheduler, timeout="20s"), None
    from distributed import Client, LocalCluster
    import signal
    n = workers or os.cpu_count() or 1
    # the worker processes ignore SIGINT (inherited; Python keeps an ignored SIGINT): a Ctrl-C
    # in the terminal reaches the whole process group, and only the client should act on it
    # (it stops the running points through the stop event, so their MCAP logs are marked)
    try:
        old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:      # not the main thread
        old = None
    env = dict(os.environ)
    import dask
    try:
        config = dict(WORKER_CONFIG, **({"distributed.worker.multiprocessing-method": "forkserver"}
                                        if forked else {}))
        with dask.config.set(config):     # the nannies pass this config to their workers
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                   dashboard_address=None, silence_logs=logging.ERROR)
    finally:
        if old is not None:
            signal.signal(signal.SIGINT, old)
        # the nannies set the workers' environment (distributed.nanny.pre-spawn-environ: one
        # BLAS/OpenMP thread, ...) in this process's os.environ too; undo it, so that a library
        # loaded later in this process (scipy's OpenBLAS reads OPENBLAS_NUM_THREADS when it is
        # loaded) is not changed by having run a sweep
        os.environ.clear()
        os.environ.update(env)
    return Client(cluster), cluster


def run_sweep(sweep, out_dir=None, *, scheduler: str | None = None, workers: int | None = None,
              fmu_dir=DEFAULT_FMU_DIR, ship: str = "auto", progress: Progress | None = None,
              should_stop: Callable[[], bool] | None = None) -> SweepResult:
    """Run a sweep file (or a loaded SweepSpec) on Dask and write DIR/results.parquet,
    results.csv and plots/. `scheduler`: an existing cluster's address (tcp://host:8786);
    None starts a local cluster of `workers` processes (default: the cores). `ship`:
    "path" (workers read the client's FMU files), "bytes" (the FMU bytes go to each
    worker once), "auto" (paths on a local cluster, bytes on an existing one).
    Raises InputError for a bad sweep file before anything is built."""
    import numpy as np

    from . import build
    from .fmu import sha256_file

    t_start = time.perf_counter()
    spec = sweep if isinstance(sweep, SweepSpec) else load_sweep(sweep)
    timing: dict[str, float] = {}
    cpu_timing: dict[str, float] = {}
    tick = [time.perf_counter(), time.process_time()]

    def phase(name):
        now, cpu = time.perf_counter(), time.process_time()
        timing[name] = timing.get(name, 0.0) + now - tick[0]
        cpu_timing[name] = cpu_timing.get(name, 0.0) + cpu - tick[1]
        tick[:] = [now, cpu]

    phase("load")
    emit = progress or (lambda e, d: None)
    should_stop = should_stop or (lambda: False)
    out = Path(out_dir if out_dir is not None else Path("results") / spec.name).resolve()
    points_dir = out / "points"
    by_id = {p.id: p for p in spec.points}

    # resume: a point is done if an earlier run converged it with the FMUs of this run (their
    # content hashes, in its row): a changed airframe file or model version redoes it
    rows = {p.id: _read_row(points_dir / p.id) for p in spec.points}
    maybe_todo = any(r is None or r.get("status") != "converged" for r in rows.values())
    # first, when there is work: the fork server imports the workers' stack while this
    # process checks the FMUs, imports Dask and starts the scheduler
    forked = scheduler is None and maybe_todo and _start_fork_server()
    fmu_dir = Path(fmu_dir)
    rotor_path = Path(build.build_rotor(fmu_dir)).resolve()
    fuselage_paths: dict[str, Path] = {}
    by_airframe: dict[str, Path] = {}      # one build (or check) per distinct airframe
    for p in spec.points:
        sc = p.scenario
        if sc.configuration != "coupled":
            continue
        if sc["fuselage.fmu"] is not None:
            fuselage_paths[p.id] = Path(sc["fuselage.fmu"]).resolve()
        else:
            af = str(sc["fuselage.airframe"])
            if af not in by_airframe:
                by_airframe[af] = Path(build.build_fuselage(sc["fuselage.airframe"], fmu_dir)).resolve()
            fuselage_paths[p.id] = by_airframe[af]
    digests: dict[Path, str] = {}

    def digest(path: Path | None) -> str:
        if path is None:
            return ""
        if path not in digests:
            digests[path] = sha256_file(path)[:16]
        return digests[path]

    provenance = {p.id: {"rotor_fmu": digest(rotor_path), "fuselage_fmu": digest(fuselage_paths.get(p.id))}
                  for p in spec.points}
    done: dict[str, dict] = {}
    stale = 0
    for p in spec.points:
        r = rows[p.id]
        if r is not None and r.get("status") == "converged":
            if all(r.get(k) == v for k, v in provenance[p.id].items()):
                done[p.id] = r
            else:
                stale += 1
    todo = [p for p in spec.points if p.id not in done]
    skipped = len(done)
    phase("build")

    ran = 0
    interrupted = False
    preload = closer = None
    finished_run = False
    if todo:
        if not forked and scheduler is None:     # only stale points: not started above
            forked = _start_fork_server()
        client, cluster = _start_client(scheduler, workers, forked)
        phase("cluster")
        try:
            mode = ship if ship != "auto" else ("bytes" if scheduler else "path")
            refs: dict[Path, Any] = {}

            def ref(path: Path):
                if path not in refs:
                    if mode == "bytes":
                        data = (path.name, digest(path), path.read_bytes())
                        refs[path] = client.scatter(data, broadcast=True)
                    else:
                        refs[path] = str(path)
                return refs[path]

            stop_name = f"helicosim-sweep-stop-{uuid.uuid4().hex}"
            from distributed import Event
            stop_event = Event(stop_name, client=client)
            nthreads = sum(client.nthreads().values()) or 1
            emit("start", {"total": len(spec.points), "skipped": skipped, "stale": stale,
                           "workers": nthreads})

            waiting = {p.id for p in todo}
            futures: dict[Any, str] = {}
            failed = 0
            t_run = time.perf_counter()

            def submit(p: Point, junction0, warm_from):
                jac, jac_from = None, None
                if junction0 is not None and spec.warm_jacobian:   # the predecessor's rotor Jacobian
                    r = done.get(p.previous)
                    if r is not None and r.get("status") == "converged":
                        jac = _read_junction(points_dir / p.previous, "rotor_jacobian.json")
                        jac_from = p.previous if jac is not None else None
                task = {"dir": str(points_dir / p.id), "scenario": p.scenario,
                        "row": dict(_base_row(spec, p, warm_from, jac_from), **provenance[p.id]),
                        "stop_event": stop_name, "rotor_jacobian0": jac}
                fus = fuselage_paths.get(p.id)
                fut = client.submit(run_point, task, ref(rotor_path),
                                    ref(fus) if fus is not None else None, junction0,
                                    key=f"point-{p.id}-{uuid.uuid4().hex[:6]}", pure=False)
                futures[fut] = p.id
                waiting.discard(p.id)

            def ready(p: Point) -> bool:
                return (not spec.warm_start or p.previous is None or p.previous in done
                        or p.previous not in by_id)

            def release(p: Point):
                if not spec.warm_start or p.previous is None:
                    submit(p, None, None)
                    return
                j = _converged_junction(p.previous)
                if j is None:          # the predecessor failed: a cold start
                    submit(p, None, None)
                    return
                q = by_id[p.previous]
                j2 = _converged_junction(q.previous) if q.previous else None
                if j2 is not None:     # two predecessors: extrapolate linearly in the first key
                    try:
                        x = [float(by_id[i].scenario[spec.keys[0]]) for i in (p.id, q.id, q.previous)]
                    except (TypeError, ValueError):
                        x = [0.0, 0.0, 0.0]     # not numbers: no extrapolation
                    if x[1] != x[2]:
                        a = (x[0] - x[1]) / (x[1] - x[2])
                        j = (np.asarray(j) + a * (np.asarray(j) - np.asarray(j2))).tolist()
                        submit(p, j, f"{p.previous}+{q.previous}")
                        return
                submit(p, j, p.previous)

            def _converged_junction(pid):
                r = done.get(pid)
                if r is None or r.get("status") != "converged":
                    return None
                return _read_junction(points_dir / pid)

            for p in todo:
                if ready(p):
                    release(p)
            preload = threading.Thread(target=_preload_outputs, name="helicosim-sweep-preload",
                                       daemon=True)
            preload.start()      # pandas, pyarrow, matplotlib's Agg: while the points run

            from distributed import wait
            while futures:
                if should_stop():
                    interrupted = True
                    break
                try:
                    finished, _ = wait(list(futures), timeout=0.5, return_when="FIRST_COMPLETED")
                except TimeoutError:
                    finished = []
                for fut in finished:
                    pid = futures.pop(fut)
                    p = by_id[pid]
                    try:
                        out_ = fut.result()
                        row = out_["row"]
                    except Exception as exc:     # the worker died, or the task could not run
                        row = _read_row(points_dir / p.id)
                        if row is not None and row.get("status") == "converged":
                            # the worker finished and wrote the point, then died before the
                            # result reached the client (todo points had no converged row)
                            done[pid] = row
                            ran += 1
                            emit("point", {"row": row})
                            for q in todo:
                                if q.id in waiting and q.previous == pid:
                                    release(q)
                            continue
                        row = dict(_base_row(spec, p, None), **provenance[p.id])
                        row.update(status="failed", converged=False,
                                   message=f"worker failed: {exc.__class__.__name__}: {exc}"[:2000],
                                   wall_time=None, cpu_time=None, start_time=None, worker=None)
                        _write_json(points_dir / p.id / "junction.json", None)
                    if row.get("status") == "interrupted":
                        continue
                    _write_json(points_dir / p.id / "row.json", row)   # also when the worker could not
                    done[pid] = row
                    ran += 1
                    if row.get("status") != "converged":
                        failed += 1
                    emit("point", {"row": row})
                    for q in todo:          # the successors now ready
                        if q.id in waiting and q.previous == pid:
                            release(q)
                n_done = ran
                elapsed = time.perf_counter() - t_run
                remaining = len(todo) - n_done
                eta = elapsed / n_done * remaining if n_done else None
                emit("update", {"done": n_done + skipped, "failed": failed,
                                "running": min(len(futures), nthreads), "total": len(spec.points),
                                "eta": eta})
            if interrupted:
                stop_event.set()    # running points end at their next iteration, "interrupted"
                try:
                    wait(list(futures), timeout=30)
                except (TimeoutError, Exception):
                    pass
                for fut, pid in list(futures.items()):
                    if fut.done():
                        try:
                            row = fut.result()["row"]
                        except Exception:
                            continue
                        if row.get("status") != "interrupted":
                            _write_json(points_dir / pid / "row.json", row)
                            done[pid] = row
                            ran += 1
                client.cancel(list(futures))
            finished_run = True
        finally:
            phase("run")
            # the client and the local cluster close (0.5 s, mostly waiting for the worker
            # processes to exit) while this thread writes the results and the plots, which
            # read only the points' row.json files; when an exception leaves, before it does
            closer = threading.Thread(target=_close_cluster, args=(client, cluster),
                                      name="helicosim-sweep-close")
            closer.start()
            if not finished_run:
                closer.join()
    try:
        if preload is not None:
            preload.join()
        phase("preload")
        table, parquet, csv = write_results(spec, out)
        phase("results")
        plots = write_plots(spec, table, out / "plots")
        phase("plots")
    finally:
        if closer is not None:
            closer.join()
            phase("close")
    statuses = list(table["status"]) if "status" in table else []
    n_failed = sum(1 for s in statuses if s not in ("converged", None) and s == s)
    missing = len(spec.points) - sum(1 for s in statuses if isinstance(s, str))
    return SweepResult(spec=spec, directory=out, table=table, ran=ran, skipped=skipped,
                       failed=n_failed, missing=missing, interrupted=interrupted, parquet=parquet,
                       csv=csv, plots=plots, wall_time=time.perf_counter() - t_start, timing=timing,
                       cpu_timing=cpu_timing, stale=stale)


# --------------------------------------------------------------------------- outputs

def write_results(spec: SweepSpec, out: Path):
    """DIR/results.parquet and results.csv from the points' row.json files (one row per
    point of the sweep, in sweep order; a point without a result has an empty status)."""
    import pandas as pd
    rows = []
    for p in spec.points:
        r = _read_row(out / "points" / p.id)
        if r is None:
            r = _base_row(spec, p, None)
            r.update(status=None, converged=False)
        rows.append(r)
    table = pd.DataFrame(rows)
    first = ["index", "id", "origin", *spec.keys, "status", "converged", "iterations", "residual",
             "thrust", "mu"]
    cols = [c for c in first if c in table] + [c for c in table if c not in first]
    table = table[cols]
    for k in spec.keys:   # mixed-type columns (e.g. numbers and text) are stored as text
        if table[k].map(type).nunique() > 1:
            table[k] = table[k].map(lambda v: v if isinstance(v, str) else json.dumps(v))
    out.mkdir(parents=True, exist_ok=True)
    parquet, csv = out / "results.parquet", out / "results.csv"
    table.to_parquet(parquet, index=False)
    table.to_csv(csv, index=False)
    return table, parquet, csv


def _label(v) -> str:
    return _short(v) if isinstance(v, str) else str(v)


def write_plots(spec: SweepSpec, table, folder: Path) -> list[Path]:
    """plots/hub_loads.png (the N_b/rev hub loads) and, when the summaries hold station
    accelerations, plots/pilot_seat.png, against the first swept key, one curve per value
    of the second."""
    import numpy as np
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure    # not pyplot: no global backend, no figure manager

    if not spec.keys or table.empty:
        return []
    x_key = spec.keys[0]
    g_key = spec.keys[1] if len(spec.keys) > 1 else None
    ok = table[table["status"] == "converged"] if "status" in table else table
    if ok.empty:
        return []
    try:
        ok[x_key].astype(float)      # a numeric first key: curves against it
        numeric = True
    except (TypeError, ValueError):
        numeric = False
    groups = [(None, ok)] if g_key is None else [(v, ok[ok[g_key] == v]) for v in dict.fromkeys(ok[g_key])]
    blades = spec.points[0].scenario["rotor.blades"]
    unit = getattr(KEYS.get(x_key), "unit", "")
    x_label = f"{x_key} [{unit}]" if unit else x_key
    folder.mkdir(parents=True, exist_ok=True)
    written = []

    def draw(columns, titles, ylabels, filename, suptitle):
        ncol = 3
        nrow = math.ceil(len(columns) / ncol)
        fig = Figure(figsize=(12, 3.6 * nrow))
        FigureCanvasAgg(fig)
        axes = fig.subplots(nrow, ncol, squeeze=False)
        for ax, col, title, yl in zip(axes.flat, columns, titles, ylabels):
            for gv, sub in groups:
                sub = sub.sort_values(x_key) if numeric else sub
                x = sub[x_key].astype(float) if numeric else np.arange(len(sub))
                ax.plot(x, sub[col].astype(float), "o-", label=_label(gv) if gv is not None else None)
            ax.set_title(title)
            ax.set_xlabel(x_label)
            ax.set_ylabel(yl)
            ax.grid(True, alpha=0.3)
        for ax in list(axes.flat)[len(columns):]:
            ax.set_visible(False)
        if g_key is not None:
            axes.flat[0].legend(title=g_key, fontsize=8)
        fig.suptitle(suptitle)
        # fixed margins (inches, room for 6-digit tick labels), not tight_layout, which
        # draws every text once more to measure it: 0.1 s of the 0.35 s a figure (measured)
        w, h = fig.get_size_inches()
        fig.subplots_adjust(left=0.85 / w, right=1 - 0.2 / w, bottom=0.6 / h, top=1 - 0.7 / h,
                            wspace=0.32, hspace=0.45)
        path = folder / filename
        fig.savefig(path, dpi=110)
        written.append(path)

    loads = [c for c in ("Fx", "Fy", "Fz", "Mx", "My", "Mz") if f"hub.{c}.nbrev" in ok]
    if loads:
        draw([f"hub.{c}.nbrev" for c in loads], [f"{c}, {blades}/rev" for c in loads],
             ["N" if c.startswith("F") else "N m" for c in loads], "hub_loads.png",
             f"{spec.name}: {blades}/rev hub loads on the fuselage (amplitude)")
    pilot = [c for c in ok if c.startswith("stations.pilot") and c.endswith(".nbrev")]
    if pilot:
        draw(pilot, [c.split(".")[-2] + f", {blades}/rev" for c in pilot], ["m/s^2"] * len(pilot),
             "pilot_seat.png", f"{spec.name}: {blades}/rev pilot-seat vibration (amplitude)")
    return written
