"""`cosim check`: hold a fuselage FMU against the junction contract (helicosim_fmi.contract,
docs/fmi-interface.md), the variables any fuselage FMU must have so the master can couple
it. Used by `cosim check FUSELAGE.fmu` and by `cosim run` before it starts.

`check_fuselage_fmu(path) -> list[str]` returns one line per missing or mismatched
variable (empty list: the FMU complies). Names, type, causality and variability are
checked; stations (`station.<s>.*`) are optional, but a station that is present must
have its full set of variables.
"""
from __future__ import annotations

from pathlib import Path

from helicosim_fmi import contract


def _check(name, var, typ, causality, variabilities) -> list[str]:
    out = []
    if var.type != typ:
        out.append(f"{name}: type is {var.type}, expected {typ}")
    if var.causality != causality:
        out.append(f"{name}: causality is '{var.causality}', expected '{causality}'")
    variability = var.variability or ("continuous" if var.type == "Real" else "discrete")
    if variability not in variabilities:
        out.append(f"{name}: variability is '{variability}', expected "
                   + " or ".join(f"'{v}'" for v in variabilities))
    return out


def check_fuselage_fmu(path) -> list[str]:
    """Every missing or mismatched junction-contract variable of the FMU at `path`."""
    from fmpy import read_model_description

    path = Path(path)
    try:
        md = read_model_description(str(path), validate=False)
    except Exception as exc:          # not a file, not a zip, bad XML, ...
        return [f"{path}: cannot read the FMU's modelDescription.xml: " + " ".join(str(exc).split())]
    problems = []
    if md.fmiVersion != "2.0":
        problems.append(f"FMI version is {md.fmiVersion}, expected 2.0")
    if md.coSimulation is None:
        problems.append("the FMU does not support co-simulation")
    variables = {v.name: v for v in md.modelVariables}
    for name, (typ, causality, variabilities) in contract.fuselage_required().items():
        var = variables.get(name)
        if var is None:
            problems.append(f"missing variable {name} ({typ} {causality})")
        else:
            problems += _check(name, var, typ, causality, variabilities)
    stations = sorted({m.group(1) for n in variables if (m := contract.STATION_RE.match(n))})
    for s in stations:
        for name in contract.station_variables(s):
            var = variables.get(name)
            if var is None:
                problems.append(f"missing variable {name} (Real output) of station '{s}'")
            else:
                problems += _check(name, var, "Real", "output", contract.SIGNAL_VARIABILITY)
    return problems
