"""Exit codes of many fresh processes per FMI host (issue 13: no abort at exit).

    python bench/bench_hosts.py [--runs 50] [--fmu-dir DIR] [--hosts fmpy-rotor,...]
                                [--loader native|pythonfmu] [--jobs 1]

Builds (or reuses) the rotor FMU and the as350-class fuselage FMU in DIR with the chosen
loader (HELICOSIM_FMU_LOADER), then runs tests/hosts/host_job.py HOST in `runs` fresh
processes per host and prints, per host, the count of each exit code and the distinct
abort messages (glibc's "corrupted ..." lines). Prints; asserts nothing.
"""
from __future__ import annotations

import argparse
import collections
import os
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
JOB = ROOT / "tests" / "hosts" / "host_job.py"
sys.path.insert(0, str(JOB.parent))
from host_job import HOSTS  # noqa: E402


def build(fmu_dir: Path, loader: str):
    os.environ["HELICOSIM_FMU_LOADER"] = loader
    from helicosim.build import build_fuselage, build_rotor
    rotor = build_rotor(fmu_dir)
    fuselage = build_fuselage(ROOT / "fmus" / "fuselage" / "airframes" / "as350-class.toml", fmu_dir)
    return rotor, fuselage


def run_many(host, rotor, fuselage, runs, jobs):
    def one(_):
        p = subprocess.run([sys.executable, str(JOB), host, str(rotor), str(fuselage)],
                           capture_output=True, text=True, timeout=600)
        lines = [ln for ln in (p.stderr + p.stdout).splitlines()
                 if "corrupted" in ln or "free():" in ln or "double free" in ln or "Segmentation" in ln]
        return p.returncode, lines
    with ThreadPoolExecutor(max_workers=jobs) as pool:
        return list(pool.map(one, range(runs)))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=50)
    ap.add_argument("--fmu-dir", default=None)
    ap.add_argument("--hosts", default=",".join(HOSTS))
    ap.add_argument("--loader", default="native", choices=("native", "pythonfmu"))
    ap.add_argument("--jobs", type=int, default=1)
    a = ap.parse_args()
    fmu_dir = Path(a.fmu_dir or ROOT / "build" / f"fmus-{a.loader}")
    rotor, fuselage = build(fmu_dir, a.loader)
    print(f"loader {a.loader}: {rotor}, {fuselage}; {a.runs} fresh processes per host")
    for host in a.hosts.split(","):
        t0 = time.perf_counter()
        results = run_many(host, rotor, fuselage, a.runs, a.jobs)
        codes = collections.Counter(code for code, _ in results)
        msgs = collections.Counter(m for _, lines in results for m in lines)
        print(f"{host:14s} exit codes {dict(sorted(codes.items()))}  "
              f"({time.perf_counter() - t0:.0f} s wall)" + "".join(f"\n    {n} x {m}" for m, n in msgs.items()),
              flush=True)


if __name__ == "__main__":
    main()
