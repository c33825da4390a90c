"""Start-up cost of the `cosim` command (issue 12: at most 0.15 s for `cosim run --help` and
for the time to the first FMU call). Prints figures; asserts nothing.

Every figure is the median over N fresh processes (`--repeat`, default 11), measured in the
same run as two baselines, so the ratios are meaningful on a shared machine:

- `python -c pass`: the interpreter alone (with site and the editable-install finder);
- `python -c "import numpy"`: the interpreter plus numpy, which any run needs;
- `cosim --help`, `cosim run --help`: `python -m helicosim.cli ...`, wall time of the process
  from just before it is spawned to its exit, as a user sees it;
- to the first FMU call: `cosim run SCENARIO` (build excluded: the FMUs are built once into a
  scratch folder before timing) from just before the process is spawned to the moment the
  master enters the rotor FMU's fmi2Instantiate (fmpy's `FMU2Slave.instantiate`), the
  first FMI call of a run. The child process installs an import hook that wraps
  `fmpy.fmi2.FMU2Slave.instantiate` when fmpy.fmi2 is first imported (so the order and the
  set of the run's own imports are unchanged), records CLOCK_MONOTONIC (system-wide, so
  comparable across processes) on entry and on return, and leaves through os._exit. What the
  figure contains: interpreter start, the master's imports, loading and validating the
  scenario, opening the MCAP log, the FMU reuse check (content hash of the sources), the
  fuselage FMU's contract check (coupled runs), the recorded versions and FMU hashes, reading
  the rotor FMU's modelDescription, unzipping it and loading its binary. "instantiate" is the
  duration of that first call (the rotor slave imports numpy, scipy and the rotor package in
  the same interpreter) and is reported beside it, not in it.

    python bench/bench_startup.py [--repeat N] [SCENARIO ...]   (default scenarios/hover.toml)
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

# Run in the child in front of helicosim.cli.main: wraps FMU2Slave.instantiate on import.
HOOK = r"""
import os, sys, time
import importlib.abc, importlib.util

_OUT = os.environ["HELICOSIM_BENCH_FIRST_CALL"]

def _patch(mod):
    orig = mod.FMU2Slave.instantiate
    def instantiate(self, *a, **k):
        t_enter = time.monotonic()
        try:
            return orig(self, *a, **k)
        finally:
            t_exit = time.monotonic()
            with open(_OUT, "w") as f:
                f.write('{"enter": %r, "exit": %r}' % (t_enter, t_exit))
            os._exit(0)
    mod.FMU2Slave.instantiate = instantiate

class _Hook(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path, target=None):
        if name != "fmpy.fmi2":
            return None
        sys.meta_path.remove(self)
        spec = importlib.util.find_spec(name)
        run = spec.loader.exec_module
        def exec_module(module):
            run(module)
            _patch(module)
        spec.loader.exec_module = exec_module
        return spec

sys.meta_path.insert(0, _Hook())
from helicosim.cli import main
sys.argv[0] = "cosim"
sys.exit(main(sys.argv[1:]))
"""


def env() -> dict:
    e = dict(os.environ)
    e["PYTHONPATH"] = os.pathsep.join([str(REPO / "master")] +
                                      [p for p in e.get("PYTHONPATH", "").split(os.pathsep) if p])
    return e


def wall(cmd: list[str], environ: dict, cwd: Path) -> float:
    t0 = time.monotonic()
    p = subprocess.run(cmd, env=environ, cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    dt = time.monotonic() - t0
    if p.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)}: exit {p.returncode}: {p.stderr.decode()[-400:]}")
    return dt


def first_call(scenario: Path, sets: list[str], environ: dict, work: Path) -> tuple[float, float]:
    out = work / "first-call.json"
    out.unlink(missing_ok=True)
    e = dict(environ, HELICOSIM_BENCH_FIRST_CALL=str(out))
    cmd = [sys.executable, "-c", HOOK, "run", str(scenario), "--fmu-dir", str(work / "fmus"),
           "--mcap", str(work / "run.mcap")]
    for s in sets:
        cmd += ["--set", s]
    t0 = time.monotonic()
    p = subprocess.run(cmd, env=e, cwd=work, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    if not out.is_file():
        raise SystemExit(f"no FMU call: exit {p.returncode}: {p.stderr.decode()[-400:]}")
    t = json.loads(out.read_text())
    return t["enter"] - t0, t["exit"] - t["enter"]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenarios", nargs="*", type=Path, default=[REPO / "scenarios" / "hover.toml"])
    ap.add_argument("--repeat", type=int, default=11, help="processes per figure (median shown)")
    ap.add_argument("--set", action="append", default=[], help="passed to cosim run")
    a = ap.parse_args(argv)
    e = env()
    py = sys.executable
    print(f"python {sys.version.split()[0]}, {os.cpu_count()} CPUs, load average "
          + " ".join(f"{x:.2f}" for x in os.getloadavg()) + f", median of {a.repeat} processes")
    with tempfile.TemporaryDirectory(prefix="helicosim-startup-") as tmp:
        work = Path(tmp)
        scenarios = [s.resolve() for s in a.scenarios]
        # build once (not timed): the runs below reuse the FMUs
        subprocess.run([py, "-m", "helicosim.cli", "build", "-o", str(work / "fmus")], env=e, cwd=work,
                       check=True, stdout=subprocess.DEVNULL)
        cases = [("python -c pass", lambda: wall([py, "-c", "pass"], e, work)),
                 ('python -c "import numpy"', lambda: wall([py, "-c", "import numpy"], e, work)),
                 ("cosim --help", lambda: wall([py, "-m", "helicosim.cli", "--help"], e, work)),
                 ("cosim run --help", lambda: wall([py, "-m", "helicosim.cli", "run", "--help"], e, work))]
        times: dict[str, list] = {name: [] for name, _ in cases}
        firsts: dict[str, list] = {s.name: [] for s in scenarios}
        for _ in range(a.repeat):          # interleaved, so a load change hits every case alike
            for name, fn in cases:
                times[name].append(fn())
            for s in scenarios:
                firsts[s.name].append(first_call(s, a.set, e, work))
    base = statistics.median(times["python -c pass"])
    print(f"{'case':44s} {'median [s]':>10s} {'min [s]':>8s} {'- python [s]':>12s}")
    for name, ts in times.items():
        m = statistics.median(ts)
        print(f"{name:44s} {m:10.3f} {min(ts):8.3f} {m - base:12.3f}")
    for s, rows in firsts.items():
        enter = [r[0] for r in rows]
        inst = [r[1] for r in rows]
        m = statistics.median(enter)
        print(f"{'cosim run ' + s + ': to the first FMU call':44s} {m:10.3f} {min(enter):8.3f} "
              f"{m - base:12.3f}")
        print(f"{'  (the rotor instantiate itself)':44s} {statistics.median(inst):10.3f} {min(inst):8.3f}")


if __name__ == "__main__":
    main()
