"""What fmpy's default recording costs on the rotor FMU (issue 10, section 4).

fmpy.simulate_fmu records every variable of causality "output" at every output interval
unless `output=[...]` names the ones to record. The rotor FMU has thousands of outputs
(the periodic Fourier slots of 8 blades x 16 quantities), so recording can cost more than
the physics of a rigid-blade transient step. This script runs the rotor alone in transient
mode (hover controls, rigid blades) for one revolution of 64 steps, each case in the same
process and run, and prints the wall time per case:

- default: simulate_fmu's default (all outputs recorded at every step);
- hub: output=[the six hub loads] (what a user of the hub loads needs);
- hub, coarse: output=hub loads and output_interval = 8 steps.

Usage: python bench/bench_fmu_record.py [--fmu-dir DIR | --fmu ROTOR.fmu] [--repeat N]
(--fmu: an FMU built elsewhere, e.g. from an older commit, to compare in the same run)
Times are wall-clock on a shared machine (noisy): compare the ratios of one run.
"""
from __future__ import annotations

import argparse
import math
import statistics
import time

PARAMS = {"mode": "transient", "flight.theta0": 0.15, "flight.theta1c": 0.2384e-2,
          "flight.theta1s": -0.3316e-2, "flight.theta0_station": 0.75}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fmu-dir", default="build/fmus")
    ap.add_argument("--fmu", action="append", default=[], help="rotor FMU(s) to time instead of building")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    if not args.fmu:
        from helicosim.build import build_rotor
        args.fmu = [build_rotor(args.fmu_dir)]
    for rotor in args.fmu:
        run(rotor, args.repeat)


def run(rotor, repeat):
    from fmpy import read_model_description, simulate_fmu
    md = read_model_description(str(rotor), validate=False)
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    h = 2 * math.pi / 40.42 / 64
    stop = 64 * h
    hub = [f"hub.{L}" for L in ("Fx", "Fy", "Fz", "Mx", "My", "Mz")]
    cases = {"default (all outputs)": {}, "hub loads only": {"output": hub},
             "hub loads, every 8th step": {"output": hub, "output_interval": 8 * h}}
    print(f"rotor FMU {rotor}: {len(md.modelVariables)} variables, {len(outputs)} outputs; "
          f"1 revolution of 64 steps (h = {h:.6g} s), rigid blades, transient mode")
    times = {name: [] for name in cases}
    for _ in range(repeat):
        for name, kw in cases.items():
            t0 = time.perf_counter()
            res = simulate_fmu(str(rotor), start_time=0.0, stop_time=stop, step_size=h,
                               output_interval=kw.get("output_interval", h), start_values=PARAMS,
                               output=kw.get("output"), fmi_type="CoSimulation")
            times[name].append(time.perf_counter() - t0)
            fz = res["hub.Fz"][-1]
    base = statistics.median(times["hub loads only"])
    print(f"{'case':30s} {'median wall [s]':>16s} {'/ hub loads only':>17s}   (last Fz {fz:.1f} N)")
    for name, ts in times.items():
        m = statistics.median(ts)
        print(f"{name:30s} {m:16.3f} {m / base:17.2f}")


if __name__ == "__main__":
    main()
