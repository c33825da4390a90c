"""`cosim study paper [-o DIR] [--quick]`: the paper's coupled study (Xiong & Yu section 5,
Figs. 11-24), its deviation table and its three claims checked (docs/results.md).

Six runs through `helicosim.run`: hover (scenarios/paper-hover.toml) and forward flight
(scenarios/paper-forward.toml), each as
- `coupled`:    rotor + as350-class airframe (the coupled rotor-fuselage system),
- `shaft-only`: rotor + shaft-only airframe (the rotor without the fuselage: hub on its
                shaft bearing),
- `rigid-hub`:  the rotor alone with the hub held still (the paper's single rotor).

Outputs in DIR: `<phase>.csv` (psi and every compared quantity of every configuration, one
row per azimuth step), `fig-<phase>-<group>.png` (one figure per group of the paper's
figures, the three configurations against the azimuth), `deviation.csv` and
`deviation.md` (the deviation table), `claims.json` and `claims.md` (each claim with its
numbers and verdict), `study.json` (everything). `--quick`: 4 elements and 24 steps a rev
(for tests; the numbers then differ a little from the full study).

Deviation of configuration A from the reference B for one quantity q(psi) over the period:
max_psi |q_A - q_B| / max_psi |q_B| (the paper's "maximum relative deviation", read as
relative to the reference's peak value).
"""
from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

from helicosim_fmi import fourier

ROOT = Path(__file__).resolve().parents[2]
PHASES = {"hover": "paper-hover.toml", "forward": "paper-forward.toml"}
CONFIGS = ("coupled", "shaft-only", "rigid-hub")
# the paper's figures: (group, [(quantity, label)]); quantities are summary blade keys or hub loads
GROUPS = [
    ("tip", "Figs. 11/18, 12/19: tip flap and lag deflection and acceleration",
     ["tip_flap", "tip_flap_acc", "tip_lag", "tip_lag_acc"]),
    ("mid", "Figs. 13/20, 14/21: mid-span flap and lag deflection and acceleration",
     ["mid_flap", "mid_flap_acc", "mid_lag", "mid_lag_acc"]),
    ("angles", "Figs. 15/22: flap, lag and pitch angles", ["flap", "lag", "pitch"]),
    ("hub", "Figs. 16-17/23-24: hub loads", ["Fx", "Fy", "Fz", "Mx", "My", "Mz"]),
]
UNITS = {"tip_flap": "m", "tip_lag": "m", "mid_flap": "m", "mid_lag": "m", "flap": "rad",
         "lag": "rad", "pitch": "rad", "Fx": "N", "Fy": "N", "Fz": "N", "Mx": "N m", "My": "N m",
         "Mz": "N m"}
QUANTITIES = [q for _, _, qs in GROUPS for q in qs]
HUB = ["Fx", "Fy", "Fz", "Mx", "My", "Mz"]
BLADE = [q for q in QUANTITIES if q not in HUB]
WITHIN = 0.10          # claim 1: within 10 %
COINCIDE = 0.02        # claim 2: "nearly coincident" read as within 2 %


def _series(summary: dict, q: str, psi: np.ndarray) -> np.ndarray:
    d = summary["hub_loads"][q] if q in summary["hub_loads"] else summary["blade"][q]
    return fourier.evaluate(np.array([d["mean"], *d["cos"], *d["sin"]]), psi)


def deviation(a: np.ndarray, b: np.ndarray) -> float:
    peak = float(np.max(np.abs(b)))
    return float(np.max(np.abs(a - b)) / peak) if peak > 0 else float("nan")


def run_all(quick: bool, fmu_dir, out: Path, progress=print) -> dict:
    import helicosim
    airframes = ROOT / "fmus" / "fuselage" / "airframes"
    extra = ["rotor.blade.elements=4", "solver.steps_per_rev=24"] if quick else []
    runs = {}
    for phase, scen in PHASES.items():
        for cfg in CONFIGS:
            ov = list(extra)
            if cfg == "rigid-hub":
                ov.append("configuration=rigid-hub")
            else:
                frame = "as350-class.toml" if cfg == "coupled" else "shaft-only.toml"
                ov.append(f"fuselage.airframe={airframes / frame}")
            r = helicosim.run(ROOT / "scenarios" / scen, ov, mcap=out / "runs" / f"{phase}-{cfg}.mcap",
                              fmu_dir=fmu_dir)
            if not r.converged:
                raise RuntimeError(f"{phase} {cfg}: {r.message}")
            progress(f"{phase:8s} {cfg:10s} {r.iterations:3d} iterations  {r.timing['total']:6.1f} s")
            runs[(phase, cfg)] = r
    return runs


def analyse(runs: dict, steps: int) -> dict:
    psi = fourier.grid(steps)
    table, series = {}, {}
    for phase in PHASES:
        s = {cfg: runs[(phase, cfg)].summary for cfg in CONFIGS}
        series[phase] = {cfg: {q: _series(s[cfg], q, psi) for q in QUANTITIES} for cfg in CONFIGS}
        ref = series[phase]["shaft-only"]
        table[phase] = {q: {"coupled": deviation(series[phase]["coupled"][q], ref[q]),
                            "rigid-hub": deviation(series[phase]["rigid-hub"][q], ref[q])}
                        for q in QUANTITIES}
    # the claims speak of the blades' vibration loads (Figs. 11-15, 18-22): the blade
    # quantities; the hub loads are reported beside them
    worst = {ph: {c: max(table[ph][q][c] for q in BLADE) for c in ("coupled", "rigid-hub")}
             for ph in PHASES}
    arg = {ph: {c: max(BLADE, key=lambda q: table[ph][q][c]) for c in ("coupled", "rigid-hub")}
           for ph in PHASES}
    hub = {ph: {c: max(table[ph][q][c] for q in HUB) for c in ("coupled", "rigid-hub")} for ph in PHASES}
    claims = [
        {"claim": "the coupled vibration loads are within 10 % of the rotor without fuselage",
         "measure": "max over the blade quantities and both phases of the coupled deviation "
                    "from shaft-only",
         "value": max(worst[ph]["coupled"] for ph in PHASES),
         "worst": {ph: [arg[ph]["coupled"], worst[ph]["coupled"]] for ph in PHASES},
         "threshold": WITHIN},
        {"claim": "in hover the coupled and the shaft-only results nearly coincide",
         "measure": f"max hover coupled deviation of the blade quantities from shaft-only "
                    f"(nearly: <= {COINCIDE:g}), and smaller than in forward flight",
         "value": worst["hover"]["coupled"], "forward": worst["forward"]["coupled"],
         "threshold": COINCIDE},
        {"claim": "the rigid hub (single rotor) differs clearly: the shaft bearing matters more "
                  "than the fuselage",
         "measure": "max rigid-hub deviation of the blade quantities from shaft-only against "
                    "the max coupled deviation, per phase",
         "value": {ph: worst[ph]["rigid-hub"] for ph in PHASES},
         "coupled": {ph: worst[ph]["coupled"] for ph in PHASES}},
    ]
    for c in claims:
        c["hub_loads"] = hub
    claims[0]["verdict"] = "holds" if claims[0]["value"] <= WITHIN else "does not hold"
    claims[1]["verdict"] = ("holds" if claims[1]["value"] <= COINCIDE and claims[1]["value"] < claims[1]["forward"]
                            else "does not hold")
    claims[2]["verdict"] = ("holds" if all(claims[2]["value"][ph] > claims[2]["coupled"][ph] for ph in PHASES)
                            else "does not hold")
    return {"psi": psi, "series": series, "deviation": table, "claims": claims}


def write(res: dict, out: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    psi = res["psi"]
    for phase in PHASES:
        ser = res["series"][phase]
        with open(out / f"{phase}.csv", "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["psi_rad"] + [f"{cfg}.{q}" for cfg in CONFIGS for q in QUANTITIES])
            for j in range(len(psi)):
                w.writerow([f"{psi[j]:.6f}"] + [f"{ser[cfg][q][j]:.9e}" for cfg in CONFIGS for q in QUANTITIES])
        for group, title, qs in GROUPS:
            fig, axes = plt.subplots(len(qs), 1, figsize=(7, 1.4 + 1.6 * len(qs)), sharex=True, squeeze=False)
            deg = np.degrees(np.append(psi, 2 * np.pi))
            for ax, q in zip(axes[:, 0], qs):
                for cfg, style in zip(CONFIGS, ("-", "--", ":")):
                    v = ser[cfg][q]
                    ax.plot(deg, np.append(v, v[0]), style, lw=1.5, label=cfg)
                unit = UNITS.get(q, "m/s^2")
                ax.set_ylabel(f"{q} [{unit}]", fontsize=8)
                ax.grid(True, alpha=0.3)
            axes[0, 0].legend(fontsize=7, loc="best")
            axes[-1, 0].set_xlabel("azimuth of blade 1, psi [deg]")
            axes[-1, 0].set_xlim(0, 360)
            axes[-1, 0].set_xticks(range(0, 361, 45))
            fig.suptitle(f"{phase}: {title}", fontsize=9)
            fig.tight_layout()
            fig.savefig(out / f"fig-{phase}-{group}.png", dpi=100)
            plt.close(fig)
    dev = res["deviation"]
    with open(out / "deviation.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["quantity", "hover.coupled", "hover.rigid-hub", "forward.coupled", "forward.rigid-hub"])
        for q in QUANTITIES:
            w.writerow([q] + [f"{dev[ph][q][c]:.6f}" for ph in PHASES for c in ("coupled", "rigid-hub")])
    lines = ["| quantity | hover: coupled | hover: rigid hub | forward: coupled | forward: rigid hub |",
             "|---|---|---|---|---|"]
    for q in QUANTITIES:
        lines.append(f"| {q} | " + " | ".join(f"{100 * dev[ph][q][c]:.1f} %" for ph in PHASES
                                              for c in ("coupled", "rigid-hub")) + " |")
    (out / "deviation.md").write_text("Maximum relative deviation from the rotor without fuselage "
                                      "(shaft-only), max |q - q_ref| / max |q_ref| over the period\n\n"
                                      + "\n".join(lines) + "\n")
    claims = res["claims"]
    (out / "claims.json").write_text(json.dumps(claims, indent=2) + "\n")
    md = []
    for i, c in enumerate(claims, 1):
        md.append(f"{i}. **{c['claim']}** — {c['verdict']}. Measure: {c['measure']}; value "
                  f"{json.dumps(c['value'])}" + (f"; coupled {json.dumps(c['coupled'])}" if "coupled" in c else "")
                  + (f"; forward {c['forward']:.4f}" if "forward" in c else "")
                  + f"; hub loads (max deviation): {json.dumps(c['hub_loads'])}")
    (out / "claims.md").write_text("\n".join(md) + "\n")
    (out / "study.json").write_text(json.dumps({"deviation": dev, "claims": claims}, indent=2) + "\n")


def main(out="study", quick: bool = False, fmu_dir=None) -> dict:
    from .api import DEFAULT_FMU_DIR
    out = Path(out)
    (out / "runs").mkdir(parents=True, exist_ok=True)
    runs = run_all(quick, fmu_dir or DEFAULT_FMU_DIR, out)
    steps = next(iter(runs.values())).scenario["solver.steps_per_rev"]
    res = analyse(runs, steps)
    write(res, out)
    for c in res["claims"]:
        print(f"- {c['claim']}: {c['verdict']}")
    print(f"study: {out}")
    return res
