"""cosim sweep (helicosim.sweep): every row equals a direct helicosim.run of the same point,
the existing-cluster path (a dask scheduler and worker started as separate processes),
failure and resume, warm starts, and bad sweep files rejected (exit 2) before anything runs.

Rigid blades throughout (runs of 1-2 s); the clusters have 1-2 worker processes."""
from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import helicosim
from helicosim import cli
from helicosim.errors import InputError
from helicosim.sweep import load_sweep, run_sweep, toml_value

REPO = Path(__file__).resolve().parents[2]
FMUS = REPO / "build" / "fmus"
AIRFRAMES = REPO / "fmus" / "fuselage" / "airframes"
FORWARD_RIGID = REPO / "scenarios" / "forward-rigid.toml"
HOVER_RIGID = REPO / "scenarios" / "hover-rigid.toml"

# the compared columns: every number of a row that comes from the run
NUMBERS = ["iterations", "residual", "thrust", "mu"] + [
    f"hub.{c}.{s}" for c in ("Fx", "Fy", "Fz", "Mx", "My", "Mz") for s in ("mean", "nbrev")]


def write_sweep(folder: Path, body: str, scenario=FORWARD_RIGID) -> Path:
    path = folder / "sweep.toml"
    path.write_text(f"scenario = {json.dumps(str(scenario))}\n" + body)
    return path


FOUR_POINTS = f"""
[grid]
"flight.speed" = [40.0, 54.79]
"fuselage.airframe" = [{json.dumps(str(AIRFRAMES / "as350-class.toml"))},
                       {json.dumps(str(AIRFRAMES / "shaft-only.toml"))}]
"""


DIRECT = """
import json, sys
import numpy as np
import helicosim
out = []
for i, overrides in enumerate(json.loads(sys.argv[1])):
    r = helicosim.run(sys.argv[2], overrides, mcap=f"{sys.argv[3]}/direct-{i}.mcap", fmu_dir=sys.argv[4])
    blades = r.scenario["rotor.blades"]
    row = {"converged": r.converged, "iterations": r.iterations, "residual": r.residual,
           "thrust": r.scalars["rotor.thrust"], "mu": r.scalars["rotor.mu"]}
    for j, c in enumerate(("Fx", "Fy", "Fz", "Mx", "My", "Mz")):
        h = r.hub_loads[j]
        n = (len(h) - 1) // 2
        row[f"hub.{c}.mean"] = float(h[0])
        row[f"hub.{c}.nbrev"] = float(np.hypot(h[blades], h[n + blades]))
    row["junction"] = np.asarray(r.junction).tolist()
    out.append(row)
print(json.dumps(out))
"""
# the environment of a Dask worker (distributed.nanny.pre-spawn-environ): one BLAS thread. The
# rotor's numbers move by about 3e-8 with the BLAS thread count (measured: the regression pins,
# written with a multi-threaded OpenBLAS, differ by 3.0e-8 of their scale with one thread)
ONE_THREAD = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def test_every_row_equals_a_direct_run_of_its_point(tmp_path):
    """4 points (2 speeds x 2 airframes) on a local cluster of 2 processes; warm starts off,
    so each point's run is the direct run's: every number of every row equals
    helicosim.run of the same point in a fresh process with the workers' one BLAS thread
    (bitwise; the assertion allows 1e-12 of the number)."""
    sweep = write_sweep(tmp_path, FOUR_POINTS + '[sweep]\nname = "four"\n')
    t_before = time.time()
    res = run_sweep(sweep, tmp_path / "out", workers=2, fmu_dir=FMUS)
    t_after = time.time()
    assert res.success and res.ran == 4 and res.skipped == 0
    table = pd.read_parquet(res.parquet)
    assert len(table) == 4 and list(table["status"]) == ["converged"] * 4
    assert pd.read_csv(res.csv).shape[0] == 4
    assert (tmp_path / "out" / "plots" / "hub_loads.png").is_file()
    # each point's CPU time in its worker (the worker process, all threads): positive, and at
    # most its wall time on the worker's cores (one compute thread; the others mostly wait)
    assert all(0 < c <= 2 * w for c, w in zip(table["cpu_time"], table["wall_time"]))
    # the timeline: every point started and ended within the sweep, and the points of one
    # worker (one thread) do not overlap. start_time is the wall clock, wall_time a monotonic
    # interval: the wall clock is disciplined (measured here: 4 ms slower than the monotonic
    # clock over one 1 s point), so the ends are compared with a margin of 50 ms, far below a
    # rigid-blade point (0.2-0.8 s) that two overlapping points would share
    eps = 0.05
    assert all(t_before - eps <= s and s + w <= t_after + eps
               for s, w in zip(table["start_time"], table["wall_time"]))
    for _, rows in table.groupby("worker"):
        spans = sorted(zip(rows["start_time"], rows["start_time"] + rows["wall_time"]))
        assert all(e1 <= s2 + eps for (_, e1), (s2, _) in zip(spans, spans[1:])), spans
    assert {"load", "build", "cluster", "run", "close", "results", "plots"} <= set(res.timing)
    assert all(t >= 0 for t in res.timing.values()) and sum(res.timing.values()) <= res.wall_time + 1e-6
    proc = subprocess.run([sys.executable, "-c", DIRECT, json.dumps([p.overrides for p in res.spec.points]),
                           str(FORWARD_RIGID), str(tmp_path), str(FMUS)],
                          capture_output=True, text=True, env=dict(os.environ, **ONE_THREAD), timeout=300)
    assert proc.returncode == 0, proc.stderr
    direct = json.loads(proc.stdout.strip().splitlines()[-1])
    bitwise = True
    for p, (_, row), expect in zip(res.spec.points, table.iterrows(), direct):
        assert row["id"] == p.id and (tmp_path / "out" / "points" / p.id / "run.mcap").is_file()
        assert expect["converged"]
        for col in NUMBERS:
            assert row[col] == pytest.approx(expect[col], rel=1e-12, abs=1e-12 * max(1.0, abs(expect[col]))), col
            bitwise &= bool(row[col] == expect[col])
        summary = json.loads((tmp_path / "out" / "points" / p.id / "summary.json").read_text())
        assert summary["hub_loads"]["Fz"]["mean"] == row["hub.Fz.mean"]
    print("rows bitwise equal to the direct runs:", bitwise)
    # the warm-start hook: started at its own converged junction motion (a fixed point to the
    # coupling tolerance), a point converges in a fraction of the cold iterations, at most 2
    # (not in one: the coupled map amplifies the 1e-6 error of the start by its large
    # eigenvalues, the added-mass instability of docs/coupling.md) to the same answer
    cold = helicosim.run(FORWARD_RIGID, p.overrides, mcap=tmp_path / "cold.mcap", fmu_dir=FMUS)
    again = helicosim.run(FORWARD_RIGID, p.overrides, mcap=tmp_path / "again.mcap", fmu_dir=FMUS,
                          junction0=np.array(expect["junction"]))
    assert again.converged and again.iterations <= max(2, cold.iterations // 3) and again.iterations < cold.iterations
    assert np.allclose(again.hub_loads, cold.hub_loads, rtol=0,
                       atol=1e-4 * np.abs(cold.hub_loads).max())


def test_local_workers_run_without_the_statistical_profiler():
    """The local cluster's workers get helicosim.sweep.WORKER_CONFIG: no profiler thread (it
    took the GIL every 10 ms and cost up to 15 % of a point's CPU time, docs/sweeps.md); the
    client's own Dask configuration is left as it was."""
    import dask
    import distributed  # noqa: F401  (declares the distributed.* configuration)

    from helicosim import sweep as sweep_mod
    before = dask.config.get("distributed.worker.profile.enabled")
    client, cluster = sweep_mod._start_client(None, 1, sweep_mod._start_fork_server())
    try:
        flags = client.run(lambda dask_worker: ("profile" in dask_worker.periodic_callbacks,
                                                dask.config.get("distributed.worker.profile.enabled")))
        # and its event loop woken less often than Dask's 20 ms tick and 100 ms memory monitor
        slow = client.run(lambda: [dask.config.get(k) for k in (
            "distributed.admin.tick.interval", "distributed.worker.memory.monitor-interval",
            "distributed.admin.system-monitor.interval")])
    finally:
        client.close()
        cluster.close()
    assert len(flags) == 1 and all(tuple(f) == (False, False) for f in flags.values()), flags
    assert list(slow.values()) == [["1s", "1s", "2s"]], slow
    assert dask.config.get("distributed.worker.profile.enabled") == before
    assert dask.config.get("distributed.admin.tick.interval") == "20ms"      # the client's own


def _worker_state():
    import signal
    return {"preloaded": "helicosim.sweep_worker_preload" in sys.modules,
            "scipy.linalg": "scipy.linalg" in sys.modules,
            "sigint_ignored": signal.getsignal(signal.SIGINT) == signal.SIG_IGN,
            "blas_threads": os.environ.get("OPENBLAS_NUM_THREADS"),
            "parent": os.getppid()}


@pytest.mark.parametrize("forked", [True, False])
def test_local_workers_start_with_the_stack_imported_and_sigint_ignored(forked, monkeypatch):
    """The local cluster's workers are forked from the fork server (helicosim.sweep.
    _start_fork_server) that imported helicosim.sweep_worker_preload, with the workers' one
    BLAS thread set before numpy's import and SIGINT ignored (a Ctrl-C is the client's); with
    no fork server (FORK_SERVER_PRELOAD empty, as on a platform without one) they are spawned
    as Dask does by default, SIGINT still ignored, the stack imported at the first point. The
    client's environment is left as it was."""
    from helicosim import sweep as sweep_mod
    if not forked:
        monkeypatch.setattr(sweep_mod, "FORK_SERVER_PRELOAD", [])
    env = dict(os.environ)
    started = sweep_mod._start_fork_server()
    assert started == forked and dict(os.environ) == env
    client, cluster = sweep_mod._start_client(None, 1, started)
    try:
        state = list(client.run(_worker_state).values())
    finally:
        client.close()
        cluster.close()
    assert dict(os.environ) == env
    assert len(state) == 1
    st = state[0]
    assert st["sigint_ignored"] and st["blas_threads"] == "1"
    assert st["preloaded"] == forked and st["scipy.linalg"] == forked
    assert (st["parent"] != os.getpid()) == forked      # forked from the fork server, not from here


def test_warm_start_chains_and_agreement(tmp_path):
    """Warm start along speed: 40 m/s cold, 47 m/s from 40's junction motion, 54.79 m/s from
    the linear extrapolation of 40 and 47; the converged answers agree with the cold ones to
    the coupling tolerance (1e-6 on the junction motion: 1e-4 relative on the hub loads
    leaves a factor 40 over the measured 2.5e-6)."""
    cold = write_sweep(tmp_path, '[grid]\n"flight.speed" = [54.79, 40.0, 47.0]\n')
    spec = load_sweep(cold)
    assert all(p.previous is None for p in spec.points)
    warm_path = tmp_path / "warm.toml"
    warm_path.write_text(cold.read_text() + "[sweep]\nwarm_start = true\n")
    warm = load_sweep(warm_path)
    p54, p40, p47 = warm.points
    # the chain runs along increasing speed, whatever the order in the file
    assert (p40.previous, p47.previous, p54.previous) == (None, p40.id, p47.id)
    jac_path = tmp_path / "warm-jacobian.toml"
    jac_path.write_text(cold.read_text() + "[sweep]\nwarm_start = true\nwarm_jacobian = true\n")
    a = run_sweep(cold, tmp_path / "cold", workers=1, fmu_dir=FMUS)
    b = run_sweep(warm, tmp_path / "warm", workers=1, fmu_dir=FMUS)
    c = run_sweep(load_sweep(jac_path), tmp_path / "warm-jacobian", workers=1, fmu_dir=FMUS)
    assert a.success and b.success and c.success
    assert list(b.table["warm_start_from"]) == [f"{p47.id}+{p40.id}", "", p40.id]
    assert list(c.table["warm_start_from"]) == list(b.table["warm_start_from"])
    # the default: the junction motion only; every point takes the rotor FMU's own Jacobian
    assert list(b.table["rotor_jacobian_from"]) == ["", "", ""]
    assert list(a.table["rotor_jacobian_from"]) == ["", "", ""]
    assert list(a.table["rotor_jacobian_own"]) == [True, True, True]
    # warm_jacobian = true: 47 starts from 40's Jacobian (40 took its own); 54.79 from 47's
    # only if 47 took one of its own (a Jacobian is passed on once, not along the chain)
    own47 = bool(c.table["rotor_jacobian_own"][2])
    assert list(c.table["rotor_jacobian_from"]) == [p47.id if own47 else "", "", p40.id]
    assert bool(c.table["rotor_jacobian_own"][1])
    for t in (b, c):
        assert t.table["iterations"][1] == a.table["iterations"][1]      # the cold start of the chain
    for i in (0, 2):
        assert b.table["iterations"][i] < a.table["iterations"][i]
        for t in (b, c):
            for col in ("Fz", "Mx", "My"):
                ref = a.table[f"hub.{col}.nbrev"][i]
                assert t.table[f"hub.{col}.nbrev"][i] == pytest.approx(ref, rel=1e-4)


def test_run_from_a_neighbours_rotor_jacobian(tmp_path, monkeypatch):
    """helicosim.run(..., rotor_jacobian0=J): receptance-qn takes J (a neighbouring point's
    RunResult.rotor_jacobian) instead of the rotor FMU's directional derivatives, and
    converges to the cold run's answer (the coupling tolerance 1e-6 on the junction motion:
    1e-4 relative on the hub loads, as the warm-start test); a J of the wrong shape is
    ignored. Counted on the master's side: RotorPeriodic.jacobian, the only caller of
    fmi2GetDirectionalDerivative."""
    from helicosim import periodic_fmus
    calls = []
    original = periodic_fmus.RotorPeriodic.jacobian

    def counting(self, index):
        calls.append(len(index))
        return original(self, index)

    monkeypatch.setattr(periodic_fmus.RotorPeriodic, "jacobian", counting)

    def run(speed, **kw):
        calls.clear()
        r = helicosim.run(FORWARD_RIGID, [f"flight.speed={speed}"], mcap=tmp_path / "r.mcap",
                          fmu_dir=FMUS, **kw)
        return r, len(calls)

    r40, n40 = run(40.0)
    assert r40.converged and n40 >= 1 and r40.rotor_jacobian.shape == (calls[0], calls[0])
    cold, n_cold = run(47.0)
    warm_x, n_warm_x = run(47.0, junction0=r40.junction)      # the junction motion only
    warm, n_warm = run(47.0, junction0=r40.junction, rotor_jacobian0=r40.rotor_jacobian)
    assert cold.converged and warm_x.converged and warm.converged and n_cold >= 1 and n_warm_x >= 1
    assert n_warm < n_warm_x           # the neighbour's Jacobian replaced the FMU's first one
    assert warm.rotor_jacobian is not None
    assert np.allclose(warm.hub_loads, cold.hub_loads, rtol=0, atol=1e-4 * np.abs(cold.hub_loads).max())
    bad, n_bad = run(47.0, junction0=r40.junction, rotor_jacobian0=np.zeros((2, 2)))
    assert bad.converged and n_bad >= 1   # the wrong shape: the FMU's own Jacobian


def test_failed_point_exits_3_and_resume_redoes_only_it(tmp_path):
    sweep = write_sweep(tmp_path, '[grid]\n"flight.speed" = [0.0]\n'
                        '[[cases]]\n"coupling.max_iterations" = 1\n', scenario=HOVER_RIGID)
    out = tmp_path / "out"
    code = cli.main(["sweep", str(sweep), "-o", str(out), "--workers", "1", "--fmu-dir", str(FMUS)])
    assert code == cli.EXIT_NOT_CONVERGED
    table = pd.read_parquet(out / "results.parquet")
    assert list(table["status"]) == ["converged", "not-converged"]
    assert "not converged after 1 iterations" in table["message"][1]
    good = out / "points" / table["id"][0] / "row.json"
    stamp = good.stat().st_mtime_ns
    res = run_sweep(sweep, out, workers=1, fmu_dir=FMUS)
    assert (res.ran, res.skipped, res.failed) == (1, 1, 1)
    assert good.stat().st_mtime_ns == stamp          # the done point was not run again
    assert list(res.table["status"]) == ["converged", "not-converged"]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_resume_reruns_the_points_whose_fmus_changed(tmp_path):
    # Every row records the content hashes of the FMUs it was computed with (rotor_fmu,
    # fuselage_fmu): on resume, a converged point counts as done only with the FMUs of this
    # run. Edit one airframe file between two runs (its fuselage FMU is rebuilt): only that
    # airframe's point runs again. A row without the hashes (an older sweep's) runs again too.
    a, b = tmp_path / "a.toml", tmp_path / "b.toml"
    text = (AIRFRAMES / "shaft-only.toml").read_text()
    a.write_text(text)
    b.write_text(text)
    sweep = write_sweep(tmp_path, f'[grid]\n"fuselage.airframe" = {json.dumps([str(a), str(b)])}\n',
                        scenario=HOVER_RIGID)
    out, fmus = tmp_path / "out", tmp_path / "fmus"
    first = run_sweep(sweep, out, workers=1, fmu_dir=fmus)
    assert first.success and (first.ran, first.skipped, first.stale) == (2, 0, 0)
    t1 = pd.read_parquet(first.parquet)
    assert t1["rotor_fmu"].nunique() == 1 and len(t1["rotor_fmu"][0]) == 16
    assert t1["fuselage_fmu"][0] != t1["fuselage_fmu"][1]      # one FMU file per airframe file
    row_a = out / "points" / t1["id"][0] / "row.json"
    stamp = row_a.stat().st_mtime_ns
    assert "m = 120.0" in text
    b.write_text(text.replace("m = 120.0", "m = 150.0", 1))      # a heavier gearbox in b
    second = run_sweep(sweep, out, workers=1, fmu_dir=fmus)
    assert second.success and (second.ran, second.skipped, second.stale) == (1, 1, 1)
    assert row_a.stat().st_mtime_ns == stamp                    # a's point was not run again
    t2 = pd.read_parquet(second.parquet)
    assert t2["fuselage_fmu"][0] == t1["fuselage_fmu"][0]
    assert t2["fuselage_fmu"][1] != t1["fuselage_fmu"][1]
    assert t2["hub.Fz.mean"][1] != t1["hub.Fz.mean"][1] or t2["iterations"][1] != t1["iterations"][1] \
        or t2["hub.Fx.nbrev"][1] != t1["hub.Fx.nbrev"][1]      # b's point was computed anew
    old = json.loads(row_a.read_text())
    del old["rotor_fmu"], old["fuselage_fmu"]
    row_a.write_text(json.dumps(old))
    third = run_sweep(sweep, out, workers=1, fmu_dir=fmus)
    assert (third.ran, third.skipped, third.stale) == (1, 1, 1)
    assert "rotor_fmu" in json.loads(row_a.read_text())


def test_existing_cluster_by_address(tmp_path):
    """A dask scheduler and a dask worker started as separate processes; cosim sweep
    --scheduler runs on them (the FMUs shipped as bytes to the worker)."""
    port = _free_port()
    env = dict(os.environ)
    procs = []
    try:
        procs.append(subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler",
                                       "--host", "127.0.0.1", "--port", str(port),
                                       "--dashboard-address", ":0", "--no-dashboard"],
                                      env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        address = f"tcp://127.0.0.1:{port}"
        procs.append(subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", address,
                                       "--nthreads", "1", "--nworkers", "1", "--no-dashboard",
                                       "--local-directory", str(tmp_path / "worker")],
                                      env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        from distributed import Client
        deadline = time.time() + 60
        while True:
            try:
                with Client(address, timeout="5s") as c:
                    if c.nthreads():
                        break
            except OSError:
                pass
            assert time.time() < deadline, "the dask scheduler/worker did not start"
            time.sleep(0.5)
        sweep = write_sweep(tmp_path, '[grid]\n"flight.speed" = [0.0]\n'
                            '"configuration" = ["coupled", "rigid-hub"]\n', scenario=HOVER_RIGID)
        proc = subprocess.run([sys.executable, "-m", "helicosim.cli", "sweep", str(sweep), "-o",
                               str(tmp_path / "out"), "--scheduler", address, "--fmu-dir", str(FMUS)],
                              capture_output=True, text=True, env=env, timeout=300)
        assert proc.returncode == 0, proc.stdout + proc.stderr
        table = pd.read_parquet(tmp_path / "out" / "results.parquet")
        assert list(table["status"]) == ["converged", "converged"]
        worker_pids = {w.split(" pid ")[1] for w in table["worker"]}
        assert str(os.getpid()) not in worker_pids and len(worker_pids) == 1
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()


@pytest.mark.parametrize("body, scenario, named", [
    ('[grid]\n"flight.sped" = [1.0]\n', FORWARD_RIGID, "flight.sped: grid: unknown scenario key"),
    ('[grid]\n"flight.speed" = []\n', FORWARD_RIGID, "flight.speed: grid: empty array"),
    ('', FORWARD_RIGID, "grid: empty sweep"),
    ('[grid]\n"flight.speed" = [10.0, "fast"]\n', FORWARD_RIGID,
     "flight.speed: grid point 1 (flight.speed='fast')"),
    ('[[cases]]\n"rotor.blades" = 2.5\n', FORWARD_RIGID, "rotor.blades: cases[0]"),
    ('[grid]\n"flight.speed" = [1.0]\n', REPO / "scenarios" / "no-such.toml", "base scenario not found"),
    ('[grid]\n"output.mcap" = ["a.mcap"]\n', FORWARD_RIGID, "output.mcap: grid: the sweep writes"),
    ('[sweep]\nwarm_start = "yes"\n[grid]\n"flight.speed" = [1.0]\n', FORWARD_RIGID, "sweep.warm_start"),
])
def test_bad_sweep_files_exit_2_naming_key_and_case(tmp_path, capsys, body, scenario, named):
    sweep = write_sweep(tmp_path, body, scenario)
    with pytest.raises(InputError) as exc:
        load_sweep(sweep)
    assert str(sweep) in str(exc.value) and named in str(exc.value)
    assert cli.main(["sweep", str(sweep), "-o", str(tmp_path / "out")]) == cli.EXIT_INPUT
    assert not (tmp_path / "out").exists()     # nothing ran


def test_toml_values_round_trip():
    import tomllib
    for v in (1, -2.5e-7, 54.7917, 0.1 + 0.2, True, "a \"b\" \\ c", [1.0, 2.0], {"x": 1}):
        assert tomllib.loads(f"v = {toml_value(v)}")["v"] == v


# about 7 s each (two sweeps of 4 rigid points on one worker); 100 s measured on a 2-core
# machine with a load average of 10
@pytest.mark.parametrize("how", ["SIGTERM to the command", "SIGINT to its process group (Ctrl-C)"])
def test_signal_stops_cleanly_and_keeps_finished_points(tmp_path, how):
    """SIGTERM to `cosim sweep`, or Ctrl-C (SIGINT to the whole process group, the workers
    included), once a point has finished: exit 143 (SIGTERM) or 130 (SIGINT), the finished points are in
    results.parquet, the others have no status; the same command again completes them."""
    import signal
    sweep = write_sweep(tmp_path, '[grid]\n"flight.speed" = [0.0, 5.0, 10.0, 15.0]\n', scenario=HOVER_RIGID)
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "helicosim.cli", "sweep", str(sweep), "-o", str(out), "--workers", "1",
           "--fmu-dir", str(FMUS)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            start_new_session=True)
    try:
        deadline = time.time() + 120
        while not list((out / "points").glob("*/row.json")):
            assert proc.poll() is None and time.time() < deadline, proc.communicate()[0]
            time.sleep(0.2)
        if how.startswith("SIGTERM"):
            proc.send_signal(signal.SIGTERM)
        else:
            os.killpg(proc.pid, signal.SIGINT)
        text = proc.communicate(timeout=120)[0]
    finally:
        if proc.poll() is None:
            proc.kill()
    expected = cli.EXIT_TERMINATED if how.startswith("SIGTERM") else cli.EXIT_INTERRUPTED
    assert proc.returncode == expected, text
    table = pd.read_parquet(out / "results.parquet")
    finished = table["status"].notna()
    assert 1 <= finished.sum() < 4 and (table["status"][finished] == "converged").all()
    again = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stdout + again.stderr
    table2 = pd.read_parquet(out / "results.parquet")
    assert list(table2["status"]) == ["converged"] * 4
    assert "already done" in again.stdout


def test_row_builder_takes_stations_and_trim_when_present():
    """N_b/rev amplitude = hypot(cos_Nb, sin_Nb) of the summary's Fourier series (checked
    against hand values); station and trim columns appear only when the summary has them."""
    series = {"mean": 1.0, "cos": [0.0, 0.0, 3.0, 0.0], "sin": [9.0, 0.0, 4.0, 0.0]}
    base = {"converged": True, "iterations": 5, "residual": 1e-7, "thrust": 2.0e4, "mu": 0.2,
            "hub_loads": {"Fz": series}}
    from helicosim.sweep import row_from_summary
    row = row_from_summary(base, 3)
    assert row["hub.Fz.mean"] == 1.0 and row["hub.Fz.nbrev"] == 5.0
    assert not any(k.startswith(("stations.", "trim.")) for k in row)
    nested = dict(base, stations={"pilot": {"ax": series, "az": series}}, trim={"theta0": 0.12})
    row = row_from_summary(nested, 3)
    assert row["stations.pilot.ax.nbrev"] == 5.0 and row["stations.pilot.az.nbrev"] == 5.0
    assert row["trim.theta0"] == 0.12
    trimmed = dict(base, trim={"converged": True, "iterations": 4, "controls": {"theta0": 0.13, "theta1c": -0.01},
                               "residuals": {"thrust": 1e-7}, "residual_history": [1.0, 1e-7]})
    row = row_from_summary(trimmed, 3)
    assert (row["trim.converged"], row["trim.iterations"], row["trim.controls.theta0"],
            row["trim.controls.theta1c"], row["trim.residuals.thrust"]) == (True, 4, 0.13, -0.01, 1e-7)
    assert "trim.residual_history" not in row      # lists are not columns
    flat = dict(base, **{"stations.pilot.ay": series})
    assert row_from_summary(flat, 3)["stations.pilot.ay.nbrev"] == 5.0


def test_a_dead_worker_is_a_failed_point_and_the_sweep_goes_on(tmp_path):
    """The worker process running the first point is killed (SIGKILL). With Dask's retries
    off (allowed-failures = 0) the point is recorded as failed with the worker's death as its
    message (so is a point queued on the same worker: Dask counts it as a suspect too) and the
    sweep still ends normally with its table; run again (default retries), it redoes them."""
    import signal
    import threading

    import dask
    import distributed  # noqa: F401  (its config defaults exist before the override is set)
    import psutil
    sweep = write_sweep(tmp_path, '[grid]\n"flight.speed" = [40.0, 54.79]\n')
    out = tmp_path / "out"
    result = {}
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
        t = threading.Thread(target=lambda: result.update(
            res=run_sweep(sweep, out, workers=1, fmu_dir=FMUS)))
        t.start()
        deadline = time.time() + 120
        killed = None
        while killed is None and time.time() < deadline and t.is_alive():
            running = [d for d in (out / "points").glob("*") if (d / "run.mcap").is_file()
                       and not (d / "row.json").is_file()] if (out / "points").is_dir() else []
            if running:
                # the worker process is the one writing the point's MCAP log (whether the
                # local cluster's workers are forked from the fork server or spawned)
                workers = []
                for c in psutil.Process().children(recursive=True):
                    try:
                        if any(Path(f.path).parent == running[0] for f in c.open_files()):
                            workers.append(c)
                    except psutil.Error:
                        pass
                if not workers:
                    time.sleep(0.05)
                    continue
                assert len(workers) == 1
                os.kill(workers[0].pid, signal.SIGKILL)
                killed = running[0].name
            time.sleep(0.05)
        t.join(timeout=300)
    assert killed is not None and "res" in result
    table = result["res"].table.set_index("id")
    assert table.loc[killed, "status"] == "failed"
    assert "worker failed" in table.loc[killed, "message"]
    for _, row in table.iterrows():
        assert row["status"] == "converged" or "worker failed" in row["message"]
    assert result["res"].failed >= 1
    again = run_sweep(sweep, out, workers=1, fmu_dir=FMUS)
    assert again.success and list(again.table["status"]) == ["converged"] * 2
    assert again.ran == result["res"].failed


def test_stop_event_is_asked_at_most_once_an_interval(monkeypatch):
    """A point asks the sweep's stop event (a round trip to the scheduler) at most once every
    STOP_POLL_INTERVAL, not at every partition iteration; a stop, once seen, stays seen; a
    scheduler that is gone reads as "go on"."""
    from helicosim import sweep as sweep_mod
    now = [100.0]
    monkeypatch.setattr(sweep_mod.time, "monotonic", lambda: now[0])
    asked, answer = [], [False]

    def is_set():
        asked.append(now[0])
        return answer[0]

    stop = sweep_mod._throttled(is_set, 0.25)
    assert [stop() for _ in range(50)] == [False] * 50 and len(asked) == 1
    answer[0] = True
    now[0] += 0.2
    assert not stop() and len(asked) == 1        # within the interval: the last answer
    now[0] += 0.1
    assert stop() and len(asked) == 2            # the stop is seen at the next poll
    answer[0] = False
    now[0] += 1.0
    assert stop() and len(asked) == 2            # and stays seen

    def gone():
        raise OSError("scheduler gone")
    assert sweep_mod._throttled(gone, 0.25)() is False


def test_worker_heap_is_frozen_at_its_first_points_only():
    """_freeze_worker_heap (called by run_point in a Dask worker): gc.freeze after a
    collection at the start of the worker's first FREEZE_POINTS points, then no more. In a
    subprocess: freezing is process-wide."""
    code = ("import gc\nfrom helicosim import sweep as s\nassert gc.get_freeze_count() == 0\n"
            "counts = []\nfor _ in range(4):\n    s._freeze_worker_heap()\n"
            "    counts.append(gc.get_freeze_count())\n"
            "print(s.FREEZE_POINTS, counts[0] > 0, counts[s.FREEZE_POINTS - 1] == counts[-1], s._points_started[0])\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["2", "True", "True", "2"], out


def test_plots_are_drawn_without_pyplot(tmp_path):
    """write_plots draws on matplotlib's Figure and Agg canvas, so it neither imports pyplot
    nor sets a global backend (the process's own matplotlib state is left alone); both PNGs
    are written. In a subprocess, to see what it imports."""
    code = f"""
import sys
import matplotlib
import pandas as pd
from helicosim.sweep import load_sweep, write_plots
spec = load_sweep({str(write_sweep(tmp_path, FOUR_POINTS))!r})
rows = []
for p in spec.points:
    r = {{k: p.values[k] for k in spec.keys}}
    r.update(status="converged", **{{f"hub.{{c}}.nbrev": 1.0 + p.index for c in ("Fx", "Fy", "Fz", "Mx", "My", "Mz")}})
    r.update({{f"stations.pilot.{{a}}.nbrev": 2.0 + p.index for a in ("ax", "ay", "az")}})
    rows.append(r)
backend = dict.__getitem__(matplotlib.rcParams, "backend")   # get_backend() would import pyplot
paths = write_plots(spec, pd.DataFrame(rows), __import__("pathlib").Path({str(tmp_path / "plots")!r}))
print("matplotlib.pyplot" in sys.modules, dict.__getitem__(matplotlib.rcParams, "backend") == backend,
      [p.name for p in paths])
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False True ['hub_loads.png', 'pilot_seat.png']", out
    for name in ("hub_loads.png", "pilot_seat.png"):
        assert (tmp_path / "plots" / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
