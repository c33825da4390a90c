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
  comparable across processes) on entry and on return, and leaves through os._exit (the hook
  itself imports importlib.abc, which the run imports anyway through importlib.metadata). What the
  figure contains: interpreter start, the master's imports, loading and validating the
  scenario, opening the MCAP log, the FMU reuse check (content hash of the sources), the
  fuselage FMU's contract check (coupled runs), the recorded versions and FMU hashes, reading
  the rotor FMU's modelDescription, unzipping it and loading its binary. "instantiate" is the
  duration of that first call (the rotor slave imports numpy, scipy and the rotor package in
  the same interpreter) and is reported beside it, not in it.

--baseline-tree DIR: the same cosim cases also for another checkout of the repository (e.g.
`git worktree add DIR <commit>`, or `git archive <commit> | tar -x -C DIR`), interleaved
process by process with this tree's, so that a before/after comparison sees the same load.

    python bench/bench_startup.py [--repeat N] [--baseline-tree DIR] [SCENARIO ...]
        (default scenarios/hover.toml)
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


def env(tree: Path = REPO) -> dict:
    """The environment of a cosim process of `tree`: its own packages first on the path."""
    e = dict(os.environ)
    own = [str(tree / d) for d in ("master", "fmus/rotor", "fmus/fuselage", "fmus/common")]
    e["PYTHONPATH"] = os.pathsep.join(own + [p for p in e.get("PYTHONPATH", "").split(os.pathsep)
                                             if p and p not in own])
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


def cosim_cases(label: str, environ: dict, work: Path, scenarios, sets):
    py = sys.executable
    cases = [(f"cosim --help{label}", lambda: wall([py, "-m", "helicosim.cli", "--help"], environ, work)),
             (f"cosim run --help{label}",
              lambda: wall([py, "-m", "helicosim.cli", "run", "--help"], environ, work))]
    for s in scenarios:
        cases.append((f"cosim run {s.name}{label}: to the first FMU call",
                      lambda s=s: first_call(s, sets, environ, work)))
    return cases


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenarios", nargs="*", type=Path, default=[REPO / "scenarios" / "hover.toml"])
    ap.add_argument("--repeat", type=int, default=11, help="processes per figure (median shown)")
    ap.add_argument("--set", action="append", default=[], help="passed to cosim run")
    ap.add_argument("--baseline-tree", type=Path, help="another checkout, measured interleaved")
    a = ap.parse_args(argv)
    py = sys.executable
    print(f"python {sys.version.split()[0]}, {os.cpu_count()} CPUs, load average "
          + " ".join(f"{x:.2f}" for x in os.getloadavg()) + f", median of {a.repeat} processes")
    trees = [("", REPO)] + ([(" [baseline]", a.baseline_tree.resolve())] if a.baseline_tree else [])
    with tempfile.TemporaryDirectory(prefix="helicosim-startup-") as tmp:
        scenarios = [s.resolve() for s in a.scenarios]
        e = env()
        cases = [("python -c pass", lambda: wall([py, "-c", "pass"], e, Path(tmp))),
                 ('python -c "import numpy"', lambda: wall([py, "-c", "import numpy"], e, Path(tmp)))]
        for label, tree in trees:
            work = Path(tmp) / (label.strip(" []") or "this")
            work.mkdir()
            te = env(tree)
            # build once (not timed): the runs below reuse the FMUs
            subprocess.run([py, "-m", "helicosim.cli", "build", "-o", str(work / "fmus")], env=te,
                           cwd=work, check=True, stdout=subprocess.DEVNULL)
            cases += cosim_cases(label, te, work, [tree / "scenarios" / s.name
                                                   if (tree / "scenarios" / s.name).is_file() else s
                                                   for s in scenarios], a.set)
        times: dict[str, list] = {name: [] for name, _ in cases}
        for _ in range(a.repeat):          # interleaved, so a load change hits every case alike
            for name, fn in cases:
                times[name].append(fn())
    base = statistics.median(times["python -c pass"])
    print(f"{'case':58s} {'median [s]':>10s} {'min [s]':>8s} {'- python [s]':>12s}")
    for name, ts in times.items():
        if isinstance(ts[0], tuple):       # (to the first call, the instantiate itself)
            enter, inst = [t[0] for t in ts], [t[1] for t in ts]
            m = statistics.median(enter)
            print(f"{name:58s} {m:10.3f} {min(enter):8.3f} {m - base:12.3f}")
            print(f"{'  (the rotor instantiate itself)':58s} {statistics.median(inst):10.3f} "
                  f"{min(inst):8.3f}")
            continue
        m = statistics.median(ts)
        print(f"{name:58s} {m:10.3f} {min(ts):8.3f} {m - base:12.3f}")
    print("load average at end " + " ".join(f"{x:.2f}" for x in os.getloadavg()))


if __name__ == "__main__":
    main()
