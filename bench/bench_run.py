"""Wall time of `cosim run` for scenarios/hover.toml and scenarios/forward.toml.

For each scenario: one run with a fresh FMU folder (FMU build included) and runs that
reuse the built FMUs (build excluded). Each run is a separate `cosim run` process; the
split between rotor FMU, fuselage FMU and master comes from the run's own `timing:` line
(wall time inside the FMI calls of each FMU, including instantiation; master = the rest
of `cosim run` after the scenario is loaded, build excluded). Process start-up and
imports are in "process" only. Prints figures; asserts nothing.

--rigid-hub: each reused-FMU run of a scenario is followed by the same scenario with
`--set configuration=rigid-hub` (the isolated rotor), so that the ratio coupled / rigid hub
(wall time, build excluded, and rotor-FMU time) is measured side by side under the same load
(issue 12's target: at most 1.3); the ratio line gives the median of the per-pair ratios.

    python bench/bench_run.py [--repeat N] [--rigid-hub] [--set KEY=VALUE ...] [SCENARIO ...]
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
TIMING = re.compile(r"timing: build ([\d.]+) s, rotor FMU ([\d.]+) s, fuselage FMU ([\d.]+) s, "
                    r"master ([\d.]+) s")
ITER = re.compile(r"converged in (\d+) iterations|rigid hub")


def cosim(scenario: Path, fmu_dir: Path, work: Path, sets: list[str]):
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(REPO / "master")] +
                                        [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p])
    env["COLUMNS"] = "200"
    cmd = [sys.executable, "-m", "helicosim.cli", "run", str(scenario), "--fmu-dir", str(fmu_dir),
           "--mcap", str(work / f"{scenario.stem}.mcap")]
    for s in sets:
        cmd += ["--set", s]
    t0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=work)
    wall = time.perf_counter() - t0
    m = TIMING.search(p.stdout)
    it = re.search(r"converged in (\d+) iterations", p.stdout)
    if p.returncode != 0 or m is None:
        return {"wall": wall, "rc": p.returncode, "error": (p.stderr or p.stdout).strip()[-400:]}
    build, rotor, fus, master = map(float, m.groups())
    return {"wall": wall, "rc": 0, "build": build, "rotor": rotor, "fuselage": fus,
            "master": master, "process": wall - build - rotor - fus - master,
            "iterations": int(it.group(1)) if it else 1}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenarios", nargs="*", type=Path,
                    default=[REPO / "scenarios" / "hover.toml", REPO / "scenarios" / "forward.toml"])
    ap.add_argument("--repeat", type=int, default=3, help="runs with reused FMUs (median shown)")
    ap.add_argument("--set", action="append", default=[], help="passed to cosim run")
    ap.add_argument("--rigid-hub", action="store_true",
                    help="also the rigid-hub variant, interleaved, and the ratio")
    a = ap.parse_args(argv)
    print(f"python {sys.version.split()[0]}, {os.cpu_count()} CPUs, load average "
          + " ".join(f"{x:.2f}" for x in os.getloadavg()))
    print(f"{'scenario':10s} {'case':12s} {'wall':>7s} {'build':>7s} {'rotor':>7s} {'fuselage':>8s} "
          f"{'master':>7s} {'process':>7s} {'iter':>5s}   [s]")
    for sc in [Path(s).resolve() for s in a.scenarios]:  # cosim runs in a scratch folder
        with tempfile.TemporaryDirectory(prefix="helicosim-bench-") as tmp:
            work = Path(tmp)
            fmu_dir = work / "fmus"
            runs = [("with build", cosim(sc, fmu_dir, work, a.set))]
            reuse, rigid = [], []
            for _ in range(a.repeat):
                reuse.append(cosim(sc, fmu_dir, work, a.set))
                if a.rigid_hub:
                    rigid.append(cosim(sc, fmu_dir, work, a.set + ["configuration=rigid-hub"]))
            ratios = [(c["wall"] - c["build"] - c["process"]) / (r["wall"] - r["build"] - r["process"])
                      for c, r in zip(reuse, rigid) if c["rc"] == 0 and r["rc"] == 0]
            rotor_ratios = [c["rotor"] / r["rotor"] for c, r in zip(reuse, rigid)
                            if c["rc"] == 0 and r["rc"] == 0]
            wall_ratios = [(c["wall"] - c["build"]) / (r["wall"] - r["build"]) for c, r in zip(reuse, rigid)
                           if c["rc"] == 0 and r["rc"] == 0]
            for label, group in (("reuse", reuse), ("rigid hub", rigid)):
                ok = [r for r in group if r["rc"] == 0]
                if ok:  # medians over the successful runs
                    med = {k: statistics.median(r[k] for r in ok) for k in ok[0] if k != "rc"}
                    med["rc"] = 0
                    runs.append((f"{label} (x{len(ok)})", med))
                for r in group:
                    if r["rc"] != 0:
                        runs.append((label, r))  # shown as FAILED below

            shutil.rmtree(fmu_dir, ignore_errors=True)
        for case, r in runs:
            if r["rc"] != 0:
                print(f"{sc.stem:10s} {case:12s} {r['wall']:7.3f}  FAILED (exit {r['rc']}): "
                      f"{r.get('error', '')}")
                continue
            print(f"{sc.stem:10s} {case:12s} {r['wall']:7.3f} {r['build']:7.3f} {r['rotor']:7.3f} "
                  f"{r['fuselage']:8.3f} {r['master']:7.3f} {r['process']:7.3f} "
                  f"{r['iterations']:5.0f}")
        if a.rigid_hub and ratios:
            print(f"{sc.stem:10s} coupled / rigid hub (median of {len(ratios)} side-by-side pairs): "
                  f"wall - build {statistics.median(wall_ratios):.2f}, run (rotor + fuselage + master) "
                  f"{statistics.median(ratios):.2f}, rotor FMU {statistics.median(rotor_ratios):.2f}")


if __name__ == "__main__":
    main()
