"""Summary JSON of a `cosim run` (contract, issue 2 section 5).

Top-level keys: converged, iterations, residual, residual_history, configuration, mu,
inflow_ratio, thrust, blade{flap, ...}, hub_loads{Fx..Mz}, junction{x..rz} (coupled only),
trim{converged, iterations, controls, residuals, ...} (with a [trim] table, docs/trim.md),
stations{<s>: {ax, ay, az}} (coupled, when the fuselage FMU offers station accelerations).
Every periodic quantity is {"mean": m, "cos": [c1..cN], "sin": [s1..sN]} with
x(psi) = m + sum_n (c_n cos n psi + s_n sin n psi), psi = Omega t the azimuth of blade 1.
Non-finite numbers (a diverged run) are written as null so the file stays valid JSON.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from helicosim_fmi import fourier
from helicosim_fmi.contract import HUB_LOADS, JUNCTION, STATION_PERIODIC


def _num(v):
    if v is None:
        return None
    v = float(v)
    return v if math.isfinite(v) else None


def _clean(obj):
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, float):
        return _num(obj)
    return obj


def build_summary(result) -> dict:
    s = result.scalars
    out = {
        "converged": bool(result.success),
        "iterations": int(result.nit),
        "residual": _num(result.residual),
        "residual_history": [_num(r) for r in result.residual_history],
        "configuration": result.configuration,
        "mu": _num(s.get("rotor.mu")),
        "inflow_ratio": _num(s.get("rotor.inflow_ratio")),
        "thrust": _num(s.get("rotor.thrust")),
        "blade": {q: fourier.as_dict(c[0]) for q, c in result.blade.items()},
        "hub_loads": ({c: fourier.as_dict(result.hub_loads[i]) for i, c in enumerate(HUB_LOADS)}
                      if result.hub_loads is not None else None),
    }
    if getattr(result, "trim", None) is not None:
        t = result.trim
        out["trim"] = {"converged": t["converged"], "iterations": t["iterations"],
                       "controls": t["controls"], "residuals": t["residuals"],
                       "targets": t["targets"], "jacobian_builds": t["jacobian_builds"],
                       "probe_solves": t["probe_solves"], "residual_history": t["residual_history"]}
    if getattr(result, "stations", None):
        out["stations"] = {st: {a: fourier.as_dict(c[i]) for i, a in enumerate(STATION_PERIODIC)}
                           for st, c in result.stations.items()}
    if result.configuration == "coupled":
        out["junction"] = ({c: fourier.as_dict(result.junction[i]) for i, c in enumerate(JUNCTION)}
                           if result.junction is not None else None)
    return _clean(out)


def write_summary(result, path) -> dict:
    data = build_summary(result)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=2, allow_nan=False) + "\n", encoding="utf-8")
    return data
