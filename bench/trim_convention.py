"""The paper's cyclic convention, found by test (issue 9 section 2; docs/trim.md).

Runs the paper's forward-flight controls (section 5 (2): theta0 = 0.1367, theta1c =
-0.0968, theta1s = 0.013326 rad, V = 197.25 km/h, alpha_F = 0.169 rad) under four readings
of its cyclic convention in the project's (Johnson's) convention, on the rotor alone
(rigid hub), and prints for each: the blade-1 root 1/rev flapping, the mean hub moments
and the thrust against the weight. The reading that leaves the rotor closest to trimmed
(small 1/rev flapping and hub moments, thrust near the weight) is the paper's convention.
A trimmed rotor (thrust = W, Mx = My = 0) is printed for comparison.

    python bench/trim_convention.py [--blade elastic|rigid]
"""
from __future__ import annotations

import argparse
import math
import tempfile
from pathlib import Path

import helicosim

ROOT = Path(__file__).resolve().parents[1]
T0, T1C, T1S = 0.1367, -0.09680, 0.013326
WEIGHT = 2250.0 * 9.80665      # N: AS350 B2 maximum take-off mass 2250 kg (the paper gives none)
READINGS = {
    "as written (theta1c, theta1s)": (T1C, T1S),
    "swapped (theta1s, theta1c)": (T1S, T1C),
    "signs flipped (-theta1c, -theta1s)": (-T1C, -T1S),
    "swapped and flipped (-theta1s, -theta1c)": (-T1S, -T1C),
}


def row(name, s):
    f, h = s["blade"]["flap"], s["hub_loads"]
    b1c, b1s = f["cos"][0], f["sin"][0]
    return (f"| {name} | {s['controls'][0]:+.4f} | {s['controls'][1]:+.4f} | {b1c:+.4f} | {b1s:+.4f} "
            f"| {math.hypot(b1c, b1s):.4f} | {h['Mx']['mean'] / 1e3:+.2f} | {h['My']['mean'] / 1e3:+.2f} "
            f"| {h['Fy']['mean'] / 1e3:+.2f} | {s['thrust'] / WEIGHT:.3f} |")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--blade", choices=("elastic", "rigid"), default="elastic")
    args = ap.parse_args()
    scenario = ROOT / "scenarios" / ("forward.toml" if args.blade == "elastic" else "forward-rigid.toml")
    tmp = Path(tempfile.mkdtemp())
    print(f"{scenario.name}, rigid hub, weight {WEIGHT:.0f} N\n")
    print("| reading | theta1c | theta1s | beta1c | beta1s | 1/rev flap | Mx kN m | My kN m | Fy kN | T/W |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name, (c, s_) in READINGS.items():
        r = helicosim.run(scenario, ["configuration=rigid-hub", f"flight.theta1c={c}", f"flight.theta1s={s_}"],
                          mcap=tmp / "r.mcap", fmu_dir=ROOT / "build" / "fmus")
        sm = dict(r.summary, controls=(c, s_))
        print(row(name, sm), flush=True)
    r = helicosim.run(scenario, ["configuration=rigid-hub",
                                 'trim.free=["flight.theta0","flight.theta1c","flight.theta1s"]',
                                 f"trim.targets.thrust={WEIGHT}", "trim.targets.Mx=0.0", "trim.targets.My=0.0"],
                      mcap=tmp / "t.mcap", fmu_dir=ROOT / "build" / "fmus")
    c = r.summary["trim"]["controls"]
    sm = dict(r.summary, controls=(c["flight.theta1c"], c["flight.theta1s"]))
    print(row(f"trimmed (T = W, Mx = My = 0; theta0 = {c['flight.theta0']:.4f})", sm))


if __name__ == "__main__":
    main()
