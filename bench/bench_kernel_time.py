"""User, system (kernel) and wall time of whole `cosim run` processes, and their page faults
(docs/performance.md, "Kernel time: fresh memory for the blade system"). Prints figures;
asserts nothing.

Each case is a fresh `python -m helicosim.cli run SCENARIO` process (the FMUs built once
into a scratch folder first, not timed), its times and minor page faults from the operating
system's accounting of the finished child (os.wait4). The cases, interleaved process by
process over --repeat rounds (medians), so that a change of the machine's load hits them
alike:

- this tree as it is (the factorizations' arrays without numpy's huge-page hint:
  helicosim_rotor.linear_solvers.small_pages);
- this tree with NUMPY_MADVISE_HUGEPAGE=0 (numpy's hint off for the whole process: what
  remains of the hint's cost outside the factorizations);
- with --baseline-tree DIR, another checkout (e.g. `git worktree add DIR <commit>`) the same
  way: the before of a before/after comparison.

One BLAS/OpenMP thread (the steadier figures on a shared machine) unless --threads.

    python bench/bench_kernel_time.py [--repeat N] [--baseline-tree DIR] [--set KEY=VALUE ...]
                                      [--threads N] [SCENARIO ...]
        (default scenarios/forward.toml)
"""
from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_startup import env as tree_env  # noqa: E402  (a tree's packages first on the path)


def env(tree: Path, extra: dict) -> dict:
    return dict(tree_env(tree), **extra)


def measure(cmd: list[str], environ: dict, cwd: Path) -> dict:
    """One child process: wall, user, sys [s] and minor page faults, from os.wait4."""
    t0 = time.monotonic()
    p = subprocess.Popen(cmd, env=environ, cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, ru = os.wait4(p.pid, 0)
    wall = time.monotonic() - t0
    p.returncode = os.waitstatus_to_exitcode(status)
    err = p.stderr.read().decode(errors="replace")
    p.stderr.close()
    if p.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)}: exit {p.returncode}: {err[-400:]}")
    return {"wall": wall, "user": ru.ru_utime, "sys": ru.ru_stime, "faults": ru.ru_minflt}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenarios", nargs="*", type=Path, default=[REPO / "scenarios" / "forward.toml"])
    ap.add_argument("--repeat", type=int, default=5, help="processes per case (medians)")
    ap.add_argument("--set", action="append", default=[], help="passed to cosim run")
    ap.add_argument("--threads", type=int, default=1, help="BLAS/OpenMP threads (default 1)")
    ap.add_argument("--baseline-tree", type=Path, help="another checkout, measured interleaved")
    a = ap.parse_args(argv)
    threads = {k: str(a.threads) for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")}
    print(f"python {sys.version.split()[0]}, {os.cpu_count()} CPUs, load average "
          + " ".join(f"{x:.2f}" for x in os.getloadavg()) + f", median of {a.repeat} processes, "
          f"{a.threads} BLAS thread(s)")
    try:
        thp = Path("/sys/kernel/mm/transparent_hugepage")
        print(f"transparent huge pages: enabled {(thp / 'enabled').read_text().strip()}; "
              f"defrag {(thp / 'defrag').read_text().strip()}")
    except OSError:
        pass
    trees = [("this tree", REPO)] + ([("baseline", a.baseline_tree.resolve())] if a.baseline_tree else [])
    with tempfile.TemporaryDirectory(prefix="helicosim-kernel-") as tmp:
        cases = []
        for label, tree in trees:
            work = Path(tmp) / label.replace(" ", "-")
            work.mkdir()
            subprocess.run([sys.executable, "-m", "helicosim.cli", "build", "-o", str(work / "fmus")],
                           env=env(tree, threads), cwd=work, check=True, stdout=subprocess.DEVNULL)
            variants = [("", {})] + ([(" NUMPY_MADVISE_HUGEPAGE=0", {"NUMPY_MADVISE_HUGEPAGE": "0"})]
                                     if tree == REPO else [])
            for suffix, extra in variants:
                e = env(tree, dict(threads, **extra))
                for s in a.scenarios:
                    s = s.resolve()
                    scen = tree / "scenarios" / s.name if (tree / "scenarios" / s.name).is_file() else s
                    cmd = [sys.executable, "-m", "helicosim.cli", "run", str(scen), "--fmu-dir",
                           str(work / "fmus"), "--mcap", str(work / "run.mcap")]
                    for kv in a.set:
                        cmd += ["--set", kv]
                    cases.append((f"{s.name}, {label}{suffix}", cmd, e, work))
        runs: dict[str, list] = {name: [] for name, *_ in cases}
        for _ in range(a.repeat):        # interleaved
            for name, cmd, e, work in cases:
                runs[name].append(measure(cmd, e, work))
    med = statistics.median
    print(f"{'case':58s} {'wall [s]':>8s} {'user [s]':>8s} {'sys [s]':>8s} {'faults':>8s}")
    for name, rs in runs.items():
        print(f"{name:58s} {med(r['wall'] for r in rs):8.2f} {med(r['user'] for r in rs):8.2f} "
              f"{med(r['sys'] for r in rs):8.2f} {med(r['faults'] for r in rs):8.0f}")
    if a.baseline_tree:
        for s in a.scenarios:
            this, base = runs[f"{s.name}, this tree"], runs[f"{s.name}, baseline"]
            ratios = [x["wall"] / y["wall"] for x, y in zip(this, base)]
            print(f"{s.name}: wall this tree / baseline, median of the {len(ratios)} interleaved pairs "
                  f"{med(ratios):.3f} (min {min(ratios):.3f}, max {max(ratios):.3f})")
    print("load average at end " + " ".join(f"{x:.2f}" for x in os.getloadavg()))


if __name__ == "__main__":
    main()
