"""`cosim study paper [-o DIR] [--quick] [--jobs N]`: the paper's coupled study (Xiong & Yu
section 5, Figs. 11-24), its deviation table and its three claims checked, with the paper's
Tables 1 and 2 and Example 2 beside ours (docs/results.md).

Cases, each a `helicosim.run`: hover (scenarios/paper-hover.toml) and forward flight
(scenarios/paper-forward.toml) with the paper's controls, and forward flight trimmed
(scenarios/forward-trimmed.toml: the same thrust, zero mean hub moments; a trimmed hover is
axisymmetric and has no vibration to compare, see SETS), each as
- `coupled`:    rotor + as350-class airframe (the coupled rotor-fuselage system),
- `shaft-only`: rotor + shaft-only airframe (the rotor without the fuselage: hub on its
                shaft bearing),
- `rigid-hub`:  the rotor alone with the hub held still (the paper's single rotor).
A trimmed case is trimmed in its own configuration (the same targets in all three).
Beside them: Tables 1 and 2 (`cosim modes`' eigen-solver, helicosim.modes_blade) and Example
2 with the paper's 90 time steps (bench/example2.py --study-json, a subprocess: the model is
the test's). The jobs are independent and run in `jobs` worker processes (default 2, one
BLAS thread each), the longest first; the FMUs are built once before.

A set is one flight phase with one control choice: "hover", "forward" (paper controls),
"forward-trimmed". Outputs in DIR: `index.md` (everything, figures inline),
`<set>.csv` (psi and every compared quantity of every configuration, one row per azimuth
step), `fig-<set>-<group>.png` (one figure per group of the paper's figures, the three
configurations against the azimuth) and `fig-<set>-stations.png` / `<set>-stations.csv`
(pilot-seat and tail vertical vibration of the coupled airframe), `deviation.csv` and
`deviation.md`, `claims.json` and `claims.md`, `tables.md` (Tables 1-2), `example2.json`
and `fig-example2.png`, `study.json` (deviations, claims, cases with their status, timing),
`runs/*.mcap`. `--quick`: hover only, 4 elements and 24 steps a rev (for tests; the numbers
then differ a little from the full study; Tables 1-2 and Example 2 are the same).

Deviation of configuration A from the reference B for one quantity q(psi) over the period:
max_psi |q_A - q_B| / max_psi |q_B| (the paper's "maximum relative deviation", read as
relative to the reference's peak value).

A case that fails (an exception, or a coupling or trim that does not converge) is reported as
failed with its message; the study goes on, and what needs that case is left out (NaN in the
tables, verdict "undetermined").
"""
from __future__ import annotations

import csv
import json
import math
import os
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

import numpy as np

from helicosim_fmi import fourier

ROOT = Path(__file__).resolve().parents[2]
PHASES = {"hover": "paper-hover.toml", "forward": "paper-forward.toml"}
CONFIGS = ("coupled", "shaft-only", "rigid-hub")
# forward flight trimmed: scenarios/forward-trimmed.toml (thrust 11 500 N, Mx = My = 0), trimmed in
# each configuration. Hover is not trimmed: trimmed to its thrust and zero mean hub moments the
# hover rotor is axisymmetric (measured: cyclic within 1e-5 rad of zero), a steady state in which
# every vibratory quantity vanishes in all three configurations, so there is nothing to compare.
SETS = {"hover": ("paper-hover.toml", []), "forward": ("paper-forward.toml", []),
        "forward-trimmed": ("forward-trimmed.toml", [])}
QUICK_SETS = ("hover",)
# the paper's figures: (group, [(quantity, label)]); quantities are summary blade keys or hub loads
GROUPS = [
    ("tip", "Figs. 11/18, 12/19: tip flap and lag deflection and acceleration",
     ["tip_flap", "tip_flap_acc", "tip_lag", "tip_lag_acc"]),
    ("mid", "Figs. 13/20, 14/21: mid-span flap and lag deflection and acceleration",
     ["mid_flap", "mid_flap_acc", "mid_lag", "mid_lag_acc"]),
    ("abs", "Figs. 11-14/18-21, absolute: tip and mid-span accelerations in the hub frame",
     ["tip_flap_acc_abs", "tip_lag_acc_abs", "mid_flap_acc_abs", "mid_lag_acc_abs"]),
    ("angles", "Figs. 15/22: flap, lag and pitch angles", ["flap", "lag", "pitch"]),
    ("hub", "Figs. 16-17/23-24: hub loads", ["Fx", "Fy", "Fz", "Mx", "My", "Mz"]),
]
UNITS = {"tip_flap": "m", "tip_lag": "m", "mid_flap": "m", "mid_lag": "m", "flap": "rad",
         "lag": "rad", "pitch": "rad", "Fx": "N", "Fy": "N", "Fz": "N", "Mx": "N m", "My": "N m",
         "Mz": "N m"}
QUANTITIES = [q for _, _, qs in GROUPS for q in qs]
HUB = ["Fx", "Fy", "Fz", "Mx", "My", "Mz"]
# the claims speak of the blades' vibration loads of the paper's figures (relative quantities)
BLADE = [q for q in QUANTITIES if q not in HUB and not q.endswith("_abs")]
STATIONS = ("pilot", "tail_rotor")          # the coupled airframe's stations in the vibration figure
MP_CONTEXT = "spawn"   # the workers' start method (fresh interpreters; tests use fork)
WITHIN = 0.10          # claim 1: within 10 %
COINCIDE = 0.02        # claim 2: "nearly coincident" read as within 2 %

# Tables 1 and 2 (Example 1): the paper's three columns (Ref. [3], Ref. [11], this work), rad/s
PAPER_T1 = {0: ((63.40, 63.40, 63.38), (397.49, 397.71, 396.97)),
            2: ((74.64, 74.66, 74.58), (407.96, 407.96, 407.42)),
            4: ((100.77, 100.81, 100.67), (437.91, 437.91, 437.29)),
            6: ((132.80, 132.87, 132.68), (483.74, 484.10, 482.96)),
            8: ((167.03, 167.10, 166.87), (541.29, 541.84, 540.35)),
            10: ((202.08, 202.26, 201.95), (606.98, 608.06, 606.02)),
            12: ((237.63, 237.63, 237.43), (678.43, 680.77, 677.41))}
PAPER_T2 = {0: (244.19, 244.38, 244.09), 2: (251.56, 251.21, 251.44), 4: (270.72, 269.27, 270.64),
            6: (296.08, 293.71, 296.18), 8: (323.44, 319.97, 323.94), 10: (350.66, 345.59, 351.96),
            12: (376.91, 369.90, 379.44)}
EX1 = {"rho": 0.113, "L": 0.508, "EI_y": 2.446, "EI_z": 36.27}
EA_STRIP = 2.9e6       # N: a 12.7 x 3.2 mm aluminium strip whose EI_y is 2.446 N m^2 (verification.md)


def _series(summary: dict, q: str, psi: np.ndarray) -> np.ndarray:
    d = summary["hub_loads"][q] if q in summary["hub_loads"] else summary["blade"][q]
    return fourier.evaluate(np.array([d["mean"], *d["cos"], *d["sin"]]), psi)


def deviation(a: np.ndarray, b: np.ndarray) -> float:
    peak = float(np.max(np.abs(b)))
    return float(np.max(np.abs(a - b)) / peak) if peak > 0 else float("nan")


# --------------------------------------------------------------------------- the jobs
def _case_overrides(name: str, quick: bool) -> tuple[Path, list[str]]:
    set_name, cfg = name.rsplit(":", 1)
    scen, ov = SETS[set_name]
    ov = list(ov) + (["rotor.blade.elements=4", "solver.steps_per_rev=24"] if quick else [])
    if cfg == "rigid-hub":
        ov.append("configuration=rigid-hub")
    else:
        frame = "as350-class.toml" if cfg == "coupled" else "shaft-only.toml"
        ov.append(f"fuselage.airframe={ROOT / 'fmus' / 'fuselage' / 'airframes' / frame}")
    return ROOT / "scenarios" / scen, ov


def _job(kind: str, name: str, quick: bool, fmu_dir: str, out: str) -> dict:
    """One job in a worker process; never raises (a failure is a result)."""
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        if kind == "case":
            res = _run_case(name, quick, fmu_dir, Path(out))
        elif kind == "tables":
            res = tables()
        else:
            res = _example2(Path(out))
    except Exception as exc:   # noqa: BLE001 -- reported as a failed job
        res = {"ok": False, "message": f"{type(exc).__name__}: {' '.join(str(exc).split())}"}
    res.update(kind=kind, name=name, wall=time.perf_counter() - t0, cpu=time.process_time() - c0)
    return res


def _run_case(name: str, quick: bool, fmu_dir: str, out: Path) -> dict:
    import helicosim
    scen, ov = _case_overrides(name, quick)
    r = helicosim.run(scen, ov, mcap=out / "runs" / f"{name.replace(':', '-')}.mcap", fmu_dir=fmu_dir)
    trim = r.summary.get("trim")
    ok = r.converged and (trim is None or trim.get("converged", False))
    msg = r.message if r.converged else f"{r.message}; residual history {r.residual_history}"
    if r.converged and not ok:
        msg = f"trim not converged: residual history {trim.get('residual_history')}"
    return {"ok": ok, "message": msg, "iterations": r.iterations, "summary": r.summary,
            "steps": r.scenario["solver.steps_per_rev"], "timing": r.timing,
            "thrust": r.summary.get("thrust"),
            "trim": None if trim is None else {k: trim.get(k) for k in ("converged", "iterations", "controls",
                                                                          "jacobian_builds", "probe_solves")}}


def _example2(out: Path) -> dict:
    script = ROOT / "bench" / "example2.py"
    if not script.is_file():
        return {"ok": False, "message": f"{script} not found (Example 2 needs the source checkout)"}
    path = out / "example2.json"
    p = subprocess.run([sys.executable, str(script), "--study-json", str(path), "--study-plot",
                        str(out / "fig-example2.png")], capture_output=True, text=True)
    if p.returncode != 0:
        tail = " ".join((p.stderr or p.stdout).strip().splitlines()[-1:])
        return {"ok": False, "message": f"bench/example2.py exited {p.returncode}: {tail}"}
    return {"ok": True, "message": "", "example2": json.loads(path.read_text())}


def _modes(lam_list, EI, EA, coriolis):
    from .modes_blade import compute_modes
    from .scenario import load_scenario_data, rotor_parameters
    d = {"rotor.blades": 1, "rotor.radius": EX1["L"], "rotor.omega": 0.0, "rotor.root.hinge_offset": 0.0,
         "rotor.root.locked": ["flap", "lag", "pitch"], "rotor.blade.model": "elastic",
         "rotor.blade.mass_per_length": EX1["rho"], "rotor.blade.EI_flap": EX1["EI_y"],
         "rotor.blade.EI_lag": EX1["EI_z"], "rotor.blade.GJ": 10.0, "rotor.blade.EA": EA,
         "rotor.blade.elements": 10, "rotor.blade.twist": 0.0, "flight.theta0": 0.0, "flight.density": 0.0}
    params = rotor_parameters(load_scenario_data(d, purpose="modes"))
    omegas = [lam * math.sqrt(EI / (EX1["rho"] * EX1["L"] ** 4)) for lam in lam_list]
    out = []
    for r in compute_modes(params, omegas, coriolis=coriolis):
        out.append({t: [float(f) for f, tt in zip(r.frequencies, r.types) if tt == t] for t in ("flap", "lag")})
    return omegas, out


def tables() -> dict:
    """Tables 1 and 2 of the paper (Example 1, rotating uniform cantilever) with ours: 10 of the
    project's elements through `cosim modes`' solver, inextensible (EA = 1e9 N) and without
    Coriolis like the references; Table 2 also with the strip's real EA, and with Coriolis.
    lambda = Omega sqrt(rho L^4 / EI): the paper's "EJ" is EI_y in Table 1 and EI_z in Table 2
    (the lambda = 0 rows are 3.516 sqrt(EI/(rho L^4)) = 63.39 and 244.09 rad/s with these)."""
    lams = sorted(PAPER_T1)
    om1, m1 = _modes(lams, EX1["EI_y"], 1e9, False)
    om2, m2 = _modes(lams, EX1["EI_z"], 1e9, False)
    _, m2s = _modes(lams, EX1["EI_z"], EA_STRIP, False)
    _, m2c = _modes(lams, EX1["EI_z"], EA_STRIP, True)
    t1 = [{"lambda": lam, "omega": om1[i], "paper": PAPER_T1[lam], "ours": m1[i]["flap"][:2]}
          for i, lam in enumerate(lams)]
    t2 = [{"lambda": lam, "omega": om2[i], "paper": PAPER_T2[lam], "ours": m2[i]["lag"][0],
           "ours_EA_strip": m2s[i]["lag"][0], "ours_EA_strip_coriolis": m2c[i]["lag"][0]}
          for i, lam in enumerate(lams)]
    return {"ok": True, "message": "", "table1": t1, "table2": t2}


def run_all(quick: bool, fmu_dir, out: Path, jobs: int = 2, progress=print) -> dict:
    """Run every job; returns {"cases": {name: result}, "tables": ..., "example2": ..., "wall": s}."""
    from . import build
    fmu_dir = Path(fmu_dir)
    airframes = ROOT / "fmus" / "fuselage" / "airframes"
    build.build_rotor(fmu_dir)                       # once, before the workers (they reuse them)
    for frame in ("as350-class.toml", "shaft-only.toml"):
        build.build_fuselage(airframes / frame, fmu_dir)
    sets = QUICK_SETS if quick else tuple(SETS)
    cases = [f"{s}:{c}" for s in sets for c in CONFIGS]
    # longest first, so that the two workers end together (CPU seconds measured on the idle
    # machine, 8 elements and 36 steps; the order is all that matters)
    cost = {"forward-trimmed:coupled": 20, "forward-trimmed:shaft-only": 20, "example2": 11,
            "forward-trimmed:rigid-hub": 9, "forward:coupled": 5, "forward:shaft-only": 5}
    work = sorted([("case", n) for n in cases] + [("example2", "example2"), ("tables", "tables")],
                  key=lambda w: -cost.get(w[1], 1))
    t0 = time.perf_counter()
    results = []
    if jobs <= 1:
        for kind, name in work:
            results.append(_job(kind, name, quick, str(fmu_dir), str(out)))
            _report(results[-1], progress)
    else:
        import multiprocessing
        saved = os.environ.get("OPENBLAS_NUM_THREADS")
        os.environ["OPENBLAS_NUM_THREADS"] = "1"     # one BLAS thread per worker: the workers share the cores
        ctx = multiprocessing.get_context(MP_CONTEXT)
        try:
            retry = []
            with ProcessPoolExecutor(jobs, mp_context=ctx) as ex:
                futs = [(w, ex.submit(_job, *w, quick, str(fmu_dir), str(out))) for w in work]
                for w, f in futs:
                    try:
                        results.append(f.result())
                        _report(results[-1], progress)
                    except BrokenProcessPool:      # a worker died: which job killed it is unknown
                        retry.append(w)
            for w in retry:                        # each alone in a fresh process
                t1 = time.perf_counter()
                try:
                    with ProcessPoolExecutor(1, mp_context=ctx) as ex:
                        results.append(ex.submit(_job, *w, quick, str(fmu_dir), str(out)).result())
                except BrokenProcessPool as exc:
                    results.append({"ok": False, "kind": w[0], "name": w[1], "wall": time.perf_counter() - t1,
                                    "cpu": 0.0, "message": f"its worker process died ({exc})"})
                _report(results[-1], progress)
        finally:
            if saved is None:
                os.environ.pop("OPENBLAS_NUM_THREADS", None)
            else:
                os.environ["OPENBLAS_NUM_THREADS"] = saved
    wall = time.perf_counter() - t0
    by = {r["name"]: r for r in results}
    return {"cases": {n: by[n] for n in cases}, "tables": by["tables"], "example2": by["example2"],
            "sets": list(sets), "wall": wall, "jobs": jobs, "quick": quick}


def _report(r: dict, progress) -> None:
    status = "ok" if r["ok"] else f"FAILED: {r['message']}"
    it = f"{r['iterations']:3d} iterations" if "iterations" in r else ""
    progress(f"{r['name']:28s} {it:15s} wall {r['wall']:6.1f} s  cpu {r['cpu']:6.1f} s  {status}")


# --------------------------------------------------------------------------- analysis
def analyse(runs: dict) -> dict:
    cases = runs["cases"]
    steps = next((c["steps"] for c in cases.values() if c["ok"]), 36)
    psi = fourier.grid(steps)
    table, series, stations = {}, {}, {}
    for s in runs["sets"]:
        ok = {cfg: cases[f"{s}:{cfg}"] for cfg in CONFIGS if cases[f"{s}:{cfg}"]["ok"]}
        series[s] = {cfg: {q: _series(c["summary"], q, psi) for q in QUANTITIES} for cfg, c in ok.items()}
        nan = float("nan")
        ref = series[s].get("shaft-only")
        table[s] = {q: {c: (deviation(series[s][c][q], ref[q]) if ref is not None and c in series[s] else nan)
                        for c in ("coupled", "rigid-hub")} for q in QUANTITIES}
        coupled = ok.get("coupled")
        if coupled and coupled["summary"].get("stations"):
            st = coupled["summary"]["stations"]
            stations[s] = {f"{name}.a{ax}": fourier.evaluate(np.array([st[name][f"a{ax}"]["mean"],
                                                                       *st[name][f"a{ax}"]["cos"],
                                                                       *st[name][f"a{ax}"]["sin"]]), psi)
                           for name in STATIONS if name in st for ax in "xyz"}

    def worst(s, c, qs):
        vals = [table[s][q][c] for q in qs]
        return (max(vals), max(qs, key=lambda q: table[s][q][c])) if not any(map(math.isnan, vals)) \
            else (float("nan"), None)

    out_claims = {}
    for label, group in (("paper", [s for s in runs["sets"] if not s.endswith("-trimmed")]),
                         ("trimmed", [s for s in runs["sets"] if s.endswith("-trimmed")])):
        if group:
            out_claims[label] = _claims(group, table, worst)
    claims = out_claims.get("paper") or out_claims["trimmed"]
    for i, c in enumerate(claims):
        if "trimmed" in out_claims and claims is not out_claims["trimmed"]:
            t = out_claims["trimmed"][i]
            c["trimmed"] = {k: t[k] for k in ("value", "verdict", "worst", "coupled", "forward") if k in t}
    return {"psi": psi, "series": series, "deviation": table, "claims": claims, "stations": stations}


def _claims(group, table, worst) -> list[dict]:
    phase = {s.split("-")[0]: s for s in group}       # "hover" / "forward" -> set name
    w = {ph: {c: worst(s, c, BLADE) for c in ("coupled", "rigid-hub")} for ph, s in phase.items()}
    hub = {ph: {c: worst(s, c, HUB)[0] for c in ("coupled", "rigid-hub")} for ph, s in phase.items()}
    nan = float("nan")

    def verdict(ok, *values):
        if any(isinstance(v, float) and math.isnan(v) for v in values):
            return "undetermined"
        return "holds" if ok else "does not hold"

    def nanmax(vals):
        vals = list(vals)
        return nan if any(math.isnan(v) for v in vals) else max(vals)

    v1 = nanmax(w[ph]["coupled"][0] for ph in phase)
    c1 = {"claim": "the coupled vibration loads are within 10 % of the rotor without fuselage",
          "measure": "max over the blade quantities and the phases of the coupled deviation from shaft-only",
          "value": v1, "worst": {ph: [w[ph]["coupled"][1], w[ph]["coupled"][0]] for ph in phase},
          "threshold": WITHIN}
    c1["verdict"] = verdict(v1 <= WITHIN, v1)
    hv = w["hover"]["coupled"][0] if "hover" in w else nan
    fw = w["forward"]["coupled"][0] if "forward" in w else None
    c2 = {"claim": "in hover the coupled and the shaft-only results nearly coincide",
          "measure": f"max hover coupled deviation of the blade quantities from shaft-only "
                     f"(nearly: <= {COINCIDE:g}), and smaller than in forward flight",
          "value": hv, "forward": fw, "threshold": COINCIDE}
    c2["verdict"] = verdict(hv <= COINCIDE and (fw is None or hv < fw), hv, *([fw] if fw is not None else []))
    v3 = {ph: w[ph]["rigid-hub"][0] for ph in phase}
    k3 = {ph: w[ph]["coupled"][0] for ph in phase}
    c3 = {"claim": "the rigid hub (single rotor) differs clearly: the shaft bearing matters more "
                   "than the fuselage",
          "measure": "max rigid-hub deviation of the blade quantities from shaft-only against "
                     "the max coupled deviation, per phase",
          "value": v3, "coupled": k3}
    c3["verdict"] = verdict(all(v3[ph] > k3[ph] for ph in phase), *v3.values(), *k3.values())
    for c in (c1, c2, c3):
        c["hub_loads"] = hub
    return [c1, c2, c3]


# --------------------------------------------------------------------------- output
def _fmt(v, pct=True):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "n/a"
    return f"{100 * v:.1f} %" if pct else f"{v:.4g}"


def write(res: dict, runs: dict, out: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    psi = res["psi"]
    deg = np.degrees(np.append(psi, 2 * np.pi))
    for s in runs["sets"]:
        ser = res["series"][s]
        cfgs = [c for c in CONFIGS if c in ser]
        with open(out / f"{s}.csv", "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["psi_rad"] + [f"{cfg}.{q}" for cfg in CONFIGS for q in QUANTITIES])
            for j in range(len(psi)):
                w.writerow([f"{psi[j]:.6f}"] + [f"{ser[cfg][q][j]:.9e}" if cfg in ser else "nan"
                                                for cfg in CONFIGS for q in QUANTITIES])
        for group, title, qs in GROUPS:
            fig, axes = plt.subplots(len(qs), 1, figsize=(7, 1.4 + 1.6 * len(qs)), sharex=True, squeeze=False)
            for ax, q in zip(axes[:, 0], qs):
                for cfg, style in zip(CONFIGS, ("-", "--", ":")):
                    if cfg in cfgs:
                        v = ser[cfg][q]
                        ax.plot(deg, np.append(v, v[0]), style, lw=1.5, label=cfg)
                ax.set_ylabel(f"{q} [{UNITS.get(q, 'm/s^2')}]", fontsize=8)
                ax.grid(True, alpha=0.3)
            axes[0, 0].legend(fontsize=7, loc="best")
            axes[-1, 0].set_xlabel("azimuth of blade 1, psi [deg]")
            axes[-1, 0].set_xlim(0, 360)
            axes[-1, 0].set_xticks(range(0, 361, 45))
            fig.suptitle(f"{s}: {title}", fontsize=9)
            fig.tight_layout()
            fig.savefig(out / f"fig-{s}-{group}.png", dpi=100)
            plt.close(fig)
        st = res["stations"].get(s)
        if st:
            with open(out / f"{s}-stations.csv", "w", newline="") as f:
                w = csv.writer(f)
                w.writerow(["psi_rad"] + list(st))
                for j in range(len(psi)):
                    w.writerow([f"{psi[j]:.6f}"] + [f"{st[k][j]:.9e}" for k in st])
            names = [n for n in STATIONS if f"{n}.az" in st]
            fig, axes = plt.subplots(len(names), 1, figsize=(7, 1.4 + 1.8 * len(names)), sharex=True, squeeze=False)
            for ax, n in zip(axes[:, 0], names):
                ax.plot(deg, np.append(st[f"{n}.az"], st[f"{n}.az"][0]), "-", lw=1.5, label=f"{n} az (vertical)")
                ax.set_ylabel(f"{n} az [m/s^2]", fontsize=8)
                ax.grid(True, alpha=0.3)
                ax.legend(fontsize=7, loc="best")
            axes[-1, 0].set_xlabel("azimuth of blade 1, psi [deg]")
            axes[-1, 0].set_xlim(0, 360)
            axes[-1, 0].set_xticks(range(0, 361, 45))
            fig.suptitle(f"{s}: vertical vibration of the coupled airframe (not in the paper)", fontsize=9)
            fig.tight_layout()
            fig.savefig(out / f"fig-{s}-stations.png", dpi=100)
            plt.close(fig)
    dev = res["deviation"]
    cols = [(s, c) for s in runs["sets"] for c in ("coupled", "rigid-hub")]
    with open(out / "deviation.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["quantity"] + [f"{s}.{c}" for s, c in cols])
        for q in QUANTITIES:
            w.writerow([q] + [f"{dev[s][q][c]:.6f}" for s, c in cols])
    dev_md = ("Maximum relative deviation from the rotor without fuselage (shaft-only), "
              "max |q - q_ref| / max |q_ref| over the period\n\n"
              + "| quantity | " + " | ".join(f"{s}: {c}" for s, c in cols) + " |\n"
              + "|---|" + "---|" * len(cols) + "\n"
              + "".join(f"| {q} | " + " | ".join(_fmt(dev[s][q][c]) for s, c in cols) + " |\n" for q in QUANTITIES))
    (out / "deviation.md").write_text(dev_md)
    claims = res["claims"]
    (out / "claims.json").write_text(json.dumps(claims, indent=2) + "\n")
    md = []
    for i, c in enumerate(claims, 1):
        md.append(f"{i}. **{c['claim']}** — {c['verdict']}. Measure: {c['measure']}; value "
                  f"{json.dumps(c['value'])}" + (f"; coupled {json.dumps(c['coupled'])}" if "coupled" in c else "")
                  + (f"; forward {json.dumps(c['forward'])}" if "forward" in c else "")
                  + f"; hub loads (max deviation): {json.dumps(c['hub_loads'])}"
                  + (f". Trimmed: {c['trimmed']['verdict']}, value {json.dumps(c['trimmed']['value'])}"
                     if "trimmed" in c else ""))
    (out / "claims.md").write_text("\n".join(md) + "\n")
    tables_md = _tables_md(runs["tables"])
    (out / "tables.md").write_text(tables_md)
    cases = {n: {k: v for k, v in c.items() if k != "summary"} for n, c in runs["cases"].items()}
    (out / "study.json").write_text(json.dumps(
        {"deviation": dev, "claims": claims, "cases": cases, "wall": runs["wall"], "jobs": runs["jobs"],
         "quick": runs["quick"], "tables": runs["tables"],
         "example2": {k: v for k, v in runs["example2"].items() if k != "example2"}
         | ({"summary": {k: v for k, v in runs["example2"]["example2"].items() if not k.startswith(("w_", "t_"))}}
            if runs["example2"].get("ok") else {})}, indent=2, default=float) + "\n")
    (out / "index.md").write_text(_index_md(res, runs, dev_md, "\n".join(md), tables_md))


def _tables_md(t: dict) -> str:
    if not t.get("ok"):
        return f"Tables 1 and 2: FAILED: {t['message']}\n"

    def rel(a, b):
        return f"{100 * (a / b - 1):+.2f} %"
    lines = ["Table 1, flap frequencies (rad/s), lambda = Omega sqrt(rho L^4 / EI_y). Paper: Ref. [3], "
             "Ref. [11], this work (the paper's); ours: 10 elements, EA = 1e9 N (inextensible), no Coriolis; "
             "last columns: each paper column relative to ours.", "",
             "| lambda | 1st: Ref. [3] | Ref. [11] | paper | **ours** | 2nd: Ref. [3] | Ref. [11] | paper | **ours** "
             "| [3] / ours - 1 (1st, 2nd) | [11] / ours - 1 | paper / ours - 1 |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in t["table1"]:
        p, o = r["paper"], r["ours"]
        lines.append(f"| {r['lambda']} | " + " | ".join(f"{v:.2f}" for v in p[0]) + f" | **{o[0]:.3f}** | "
                     + " | ".join(f"{v:.2f}" for v in p[1]) + f" | **{o[1]:.3f}** | "
                     + " | ".join(f"{rel(p[0][k], o[0])}, {rel(p[1][k], o[1])}" for k in range(3)) + " |")
    lines += ["", "Table 2, lag frequencies (rad/s), lambda = Omega sqrt(rho L^4 / EI_z). Ours as in Table 1; "
              f"then with the strip's real axial stiffness EA = {EA_STRIP:.2g} N, without and with the Coriolis "
              "coupling.", "",
              "| lambda | Ref. [3] | Ref. [11] | paper | **ours** | [3] / ours - 1 | [11] / ours - 1 | paper / ours - 1 "
              "| ours, EA strip | ours, EA strip + Coriolis |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for r in t["table2"]:
        p, o = r["paper"], r["ours"]
        lines.append(f"| {r['lambda']} | " + " | ".join(f"{v:.2f}" for v in p) + f" | **{o:.3f}** | "
                     + " | ".join(rel(p[k], o) for k in range(3))
                     + f" | {r['ours_EA_strip']:.3f} | {r['ours_EA_strip_coriolis']:.3f} |")
    return "\n".join(lines) + "\n"


def _example2_md(e: dict) -> str:
    if not e.get("ok"):
        return f"Example 2: FAILED: {e['message']}\n"
    d = e["example2"]
    m = d["march"]
    march = (f"a generalized-alpha march with {m['steps_per_period']} steps a period (the other reading of "
             f"the count) differs by {m['max_diff_rel']:.2e} of the amplitude" if not m.get("error") else
             f"a generalized-alpha march with {m['steps_per_period']} steps a period (the other reading of "
             f"the count) does not get there: {m['error']}")
    return (f"The paper: \"after only 90 time steps\" (four elements, mid-span deflection, Fig. 9). Ours: the "
            f"quasi-linearization with {d['nt']} collocation instants a period (4 elements, started from "
            f"{d['start']['periods']} periods of a 256-step march from rest, which selects the branch) against "
            f"the converged answer, the harmonic balance with H = {d['H']} (H = 56 changes it by 1.3e-6): "
            f"largest difference at the {d['nt']} instants **{d['periodic']['max_diff_rel']:.2e} of the "
            f"amplitude** {d['amplitude_m']:.4f} m ({d['periodic']['newton_iterations']} Newton iterations; "
            f"mid-span max {d['max_m']:.4f} m, min {d['min_m']:.4f} m); {march}.\n\n"
            "![Example 2: mid-span deflection, 90 instants against the converged answer](fig-example2.png)\n")


def _index_md(res, runs, dev_md, claims_md, tables_md) -> str:
    L = ["# The paper's coupled study (`cosim study paper`)", "",
         f"{'Quick study (hover only, 4 elements, 24 steps a rev)' if runs['quick'] else 'Full study'}: "
         f"{len(runs['cases'])} cases in {runs['jobs']} worker process(es), {runs['wall']:.1f} s wall time. "
         "Definitions and the reading of the paper: docs/results.md.", "",
         "## Cases", "", "| case | status | iterations | thrust [N] | trim controls [rad] | wall [s] | CPU [s] |",
         "|---|---|---|---|---|---|---|"]
    for n, c in runs["cases"].items():
        trim = (c.get("summary") or {}).get("trim") if c.get("summary") else None
        ctl = ", ".join(f"{k.split('.')[-1]} {v:.5f}" for k, v in trim["controls"].items()) if trim else ""
        status = "ok" if c["ok"] else f"**failed**: {c['message']}"
        thrust = f"{c['thrust']:.1f}" if c.get("thrust") is not None else ""
        L.append(f"| {n} | {status} | {c.get('iterations', '')} | {thrust} | {ctl} | {c['wall']:.1f} | {c['cpu']:.1f} |")
    for k in ("tables", "example2"):
        c = runs[k]
        L.append(f"| {k} | {'ok' if c['ok'] else '**failed**: ' + c['message']} | | | | {c['wall']:.1f} | {c['cpu']:.1f} |")
    L += ["", "CPU: of the worker process (the FMUs run in it; Example 2 runs in a subprocess, whose CPU "
          "is not counted).", "", "## Deviation table", "", dev_md, "## Claims", "",
          "Paper controls; the trimmed sets' verdicts beside.", "", claims_md, ""]
    for s in runs["sets"]:
        L += [f"## Figures: {s}", ""]
        for group, title, _ in GROUPS:
            L.append(f"![{s}: {title}](fig-{s}-{group}.png)")
        if s in res["stations"]:
            L.append(f"![{s}: pilot-seat and tail vertical vibration](fig-{s}-stations.png)")
        L.append("")
    L += ["## Tables 1 and 2 (Example 1)", "", tables_md, "## Example 2", "", _example2_md(runs["example2"])]
    return "\n".join(L) + "\n"


def main(out="study", quick: bool = False, fmu_dir=None, jobs: int = 2) -> dict:
    from .api import DEFAULT_FMU_DIR
    out = Path(out)
    (out / "runs").mkdir(parents=True, exist_ok=True)
    runs = run_all(quick, fmu_dir or DEFAULT_FMU_DIR, out, jobs=jobs)
    res = analyse(runs)
    write(res, runs, out)
    for c in res["claims"]:
        print(f"- {c['claim']}: {c['verdict']}")
    print(f"study: {out} ({runs['wall']:.1f} s)")
    return res
