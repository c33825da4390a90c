"""Cost of FMI calls through the FMUs' linux64 loader: helicosim's wrapper vs pythonfmu's.

    python bench/bench_fmi_calls.py [--n 3000]

Builds the rotor FMU with each loader (build/fmus-native, build/fmus-pythonfmu), opens
both in this process (fmpy, helicosim.fmu.Fmu), and prints the median time of getReal of
10 outputs, setReal of 10 inputs, and getFMUstate + setFMUstate + freeFMUstate, with the
ratio native / pythonfmu measured in the same run (noisy on a shared machine).
"""
from __future__ import annotations

import argparse
import os
import statistics
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ["hub.Fx", "hub.Fy", "hub.Fz", "hub.Mx", "hub.My", "hub.Mz", "rotor.thrust", "rotor.mu",
       "rotor.inflow_ratio", "rotor.azimuth"]
INP = [f"junction.disp.{c}" for c in ("x", "y", "z", "rx", "ry")] + \
      [f"junction.vel.{c}" for c in ("x", "y", "z", "rx", "ry")]


def build(loader):
    os.environ["HELICOSIM_FMU_LOADER"] = loader
    from helicosim.build import build_rotor
    return build_rotor(ROOT / "build" / f"fmus-{loader}")


def median_us(fn, n):
    ts = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return 1e6 * statistics.median(ts)


def measure(path, n):
    from helicosim.fmu import Fmu
    fmu = Fmu(path, role="rotor")
    try:
        fmu.set_parameters({"mode": "transient", "flight.theta0": 0.1})
        fmu.initialize(0.0)
        fmu.do_step(0.0, 0.002)
        out, inp = fmu.real_group(OUT), fmu.real_group(INP)
        values = [0.0] * len(INP)
        s = fmu.slave

        def state():
            st = s.getFMUstate()
            s.setFMUstate(st)
            s.freeFMUstate(st)
        return {"getReal x10": median_us(out.get, n), "setReal x10": median_us(lambda: inp.set(values), n),
                "get+set+free state": median_us(state, n)}
    finally:
        fmu.close()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=3000)
    a = ap.parse_args()
    paths = {loader: build(loader) for loader in ("native", "pythonfmu")}
    res = {loader: measure(p, a.n) for loader, p in paths.items()}
    print(f"{'call':22s} {'native us':>10s} {'pythonfmu us':>13s} {'ratio':>6s}")
    for k in res["native"]:
        print(f"{k:22s} {res['native'][k]:10.1f} {res['pythonfmu'][k]:13.1f} "
              f"{res['native'][k] / res['pythonfmu'][k]:6.2f}")


if __name__ == "__main__":
    main()
