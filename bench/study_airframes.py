"""How much does the airframe change the N_b/rev hub loads? (issue 4 study)

Runs `helicosim.run` (the Python API of `cosim run`) for hover and forward flight with the rotor on a rigid hub, on the
shaft-only airframe (the paper's rotor on its elastic shaft bearing), on the
as350-class airframe and on its stiffened variant, and prints the amplitude of the
3/rev hub loads and their change relative to rigid-hub and shaft-only. Prints
figures; asserts nothing.

    python bench/study_airframes.py [--fmu-dir DIR] [--blade elastic|rigid]
"""
from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

import helicosim

REPO = Path(__file__).resolve().parents[1]
AIRFRAMES = REPO / "fmus" / "fuselage" / "airframes"
# (label, airframe file, extra overrides); the scenario is scenarios/{flight}.toml
# (elastic blades) or scenarios/{flight}-rigid.toml (--blade rigid) with its airframe set
CASES = [("rigid-hub", "as350-class", ['configuration="rigid-hub"']),
         ("shaft-only", "shaft-only", []),
         ("as350-class", "as350-class", []),
         ("as350-class-stiff", "as350-class-stiff", [])]
LOADS = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")


def run(scenario: Path, overrides: list[str], workdir: Path, fmu_dir: Path) -> dict:
    res = helicosim.run(scenario, overrides, mcap=workdir / "run.mcap", fmu_dir=fmu_dir)
    if not res.converged:
        raise SystemExit(f"{scenario} {overrides}: {res.message}")
    return res.summary


def amplitude(summary: dict, name: str, n: int) -> float:
    h = summary["hub_loads"][name]
    return float(np.hypot(h["cos"][n - 1], h["sin"][n - 1]))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fmu-dir", default=None)
    ap.add_argument("--blade", choices=("elastic", "rigid"), default="elastic",
                    help="the shipped (elastic) scenarios or their -rigid variants")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        fmu_dir = Path(args.fmu_dir) if args.fmu_dir else tmp / "fmus"
        for s in ("hover", "forward"):
            res = {}
            for label, frame, extra in CASES:
                base = REPO / "scenarios" / (f"{s}.toml" if args.blade == "elastic" else f"{s}-rigid.toml")
                extra = [f'fuselage.airframe="{AIRFRAMES / (frame + ".toml")}"', *extra]
                summary = run(base, extra, tmp, fmu_dir)
                nb = 3
                res[label] = {L: amplitude(summary, L, nb) for L in LOADS}
                res[label]["iterations"] = summary["iterations"]
            print(f"\n{s}: amplitude of the 3/rev hub loads on the airframe [N, N m]")
            print(f"{'airframe':20s}" + "".join(f"{L:>11s}" for L in LOADS) + "   iterations")
            for label in res:
                print(f"{label:20s}" + "".join(f"{res[label][L]:11.4g}" for L in LOADS)
                      + f"   {res[label]['iterations']:>5}")
            for ref in ("rigid-hub", "shaft-only"):
                print(f"change vs {ref}:")
                for label in res:
                    if label == ref:
                        continue
                    print(f"  {label:18s}" + "".join(
                        f"{100 * (res[label][L] / res[ref][L] - 1):+10.1f}%" for L in LOADS))


if __name__ == "__main__":
    main()
