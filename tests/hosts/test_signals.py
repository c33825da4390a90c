"""Signals during an elastic forward-flight `cosim run` (the shipped forward.toml, coarser:
4 elements per blade, 24 azimuth steps, a tolerance it cannot reach so the run goes on).

SIGINT and SIGTERM: the run stops at the next FMU call boundary and closes its MCAP with
last status `interrupted` (exit 130 / 143); mcap's indexed reader opens it.
SIGKILL: nothing runs in the process; the chunked MCAP ends after the last completed
coupling iteration, `read_partial` returns every iteration written before the kill
(1..k, consecutive) and the last status is `running`.

The signal is sent once the file holds two coupling iterations (polled with
`read_partial`, so the test also reads a file that is being written).
"""
from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from helicosim.mcap_log import is_complete, read_messages, read_partial

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "scenarios" / "forward.toml"
AIRFRAME = ROOT / "fmus" / "fuselage" / "airframes" / "as350-class.toml"
FAST = ["rotor.blade.elements=4", "solver.steps_per_rev=24", "coupling.tolerance=1e-30",
        "coupling.max_iterations=200"]


@pytest.fixture(scope="module")
def built(fmu_dir):
    from helicosim.build import build_fuselage, build_rotor
    build_rotor(fmu_dir)
    build_fuselage(AIRFRAME, fmu_dir)
    return fmu_dir


def _iterations(msgs):
    return [d["iteration"] for t, _, d in msgs if t == "/coupling/iteration"]


def _statuses(msgs):
    return [d["status"] for t, _, d in msgs if t == "/run/status"]


def run_and_signal(built, tmp_path, sig, after_iterations=2):
    log = tmp_path / "run.mcap"
    cmd = [sys.executable, "-m", "helicosim.cli", "run", str(SCENARIO), "--fmu-dir", str(built),
           "--mcap", str(log)]
    for s in FAST:
        cmd += ["--set", s]
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    seen = 0
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and p.poll() is None:
            if log.exists():
                seen = len(_iterations(read_partial(log)))
                if seen >= after_iterations:
                    break
            time.sleep(0.05)
        assert p.poll() is None, f"the run ended before the signal: {p.stderr.read()}"
        assert seen >= after_iterations, "no coupling iterations in the MCAP within 120 s"
        p.send_signal(sig)
        _, err = p.communicate(timeout=120)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    return p.returncode, err, log, seen


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_sigint_and_sigterm_close_the_mcap_marked_interrupted(built, tmp_path, sig, code):
    rc, err, log, seen = run_and_signal(built, tmp_path, sig)
    assert rc == code, err
    assert "Traceback" not in err
    assert is_complete(log)
    msgs = read_messages(log)           # the indexed reader: summary section present
    st = _statuses(msgs)
    assert st[0] == "running" and st[-1] == "interrupted"
    its = _iterations(msgs)
    assert len(its) >= seen and its == list(range(1, len(its) + 1))
    assert read_partial(log) == msgs    # the sequential reader agrees on a complete file


def test_sigkill_leaves_every_completed_iteration_readable(built, tmp_path):
    rc, err, log, seen = run_and_signal(built, tmp_path, signal.SIGKILL)
    assert rc == -signal.SIGKILL
    assert not is_complete(log)
    with pytest.raises(Exception):
        read_messages(log)              # no summary section: the indexed reader refuses
    msgs = read_partial(log)
    its = _iterations(msgs)
    assert len(its) >= seen and its == list(range(1, len(its) + 1))
    assert _statuses(msgs) == ["running"]
