"""The junction contract of a fuselage FMU (README.md ("FMU variables"), "Fuselage FMU";
README.md ("Fuselage"), "Junction contract"): the variables any fuselage FMU must have so the
master can couple it. Used by `cosim check FUSELAGE.fmu` and by `cosim run` before it
starts.

`check_fuselage_fmu(path) -> list[str]` returns one line per missing or mismatched
variable (empty list: the FMU complies). Names, type, causality and variability are
checked; stations (`station.<s>.*`) are optional, but a station that is present must
have its full set of variables.
"""
from __future__ import annotations

import re
from pathlib import Path

H_MAX = 16
LOADS = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")
COMPONENTS = ("x", "y", "z", "rx", "ry", "rz")
PARAMETER_VARIABILITY = ("fixed", "tunable")
SIGNAL_VARIABILITY = ("continuous", "discrete")


def _coefficients(base: str) -> list[str]:
    return ([f"{base}.mean"] + [f"{base}.cos_{n}" for n in range(1, H_MAX + 1)]
            + [f"{base}.sin_{n}" for n in range(1, H_MAX + 1)])


def expected_variables() -> dict[str, tuple[str, str, tuple[str, ...]]]:
    """name -> (type, causality, allowed variabilities) of the mandatory variables."""
    exp: dict[str, tuple[str, str, tuple[str, ...]]] = {
        "mode": ("String", "parameter", PARAMETER_VARIABILITY),
        "omega": ("Real", "parameter", PARAMETER_VARIABILITY),
        "harmonics": ("Integer", "parameter", PARAMETER_VARIABILITY),
    }
    for load in LOADS:
        for name in _coefficients(f"hub.periodic.{load}"):
            exp[name] = ("Real", "input", SIGNAL_VARIABILITY)
        exp[f"hub.{load}"] = ("Real", "input", SIGNAL_VARIABILITY)
    for c in COMPONENTS:
        for name in _coefficients(f"junction.periodic.{c}"):
            exp[name] = ("Real", "output", SIGNAL_VARIABILITY)
        for kind in ("disp", "vel", "acc"):
            exp[f"junction.{kind}.{c}"] = ("Real", "output", SIGNAL_VARIABILITY)
    return exp


def station_variables(station: str) -> list[str]:
    names = [f"station.{station}.acc.{a}" for a in ("x", "y", "z")]
    for a in ("ax", "ay", "az"):
        names += _coefficients(f"station.{station}.periodic.{a}")
    return names


_STATION_RE = re.compile(r"^station\.([A-Za-z_][A-Za-z0-9_]*)\.")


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
    for name, (typ, causality, variabilities) in expected_variables().items():
        var = variables.get(name)
        if var is None:
            problems.append(f"missing variable {name} ({typ} {causality})")
        else:
            problems += _check(name, var, typ, causality, variabilities)
    stations = sorted({m.group(1) for n in variables if (m := _STATION_RE.match(n))})
    for s in stations:
        for name in station_variables(s):
            var = variables.get(name)
            if var is None:
                problems.append(f"missing variable {name} (Real output) of station '{s}'")
            else:
                problems += _check(name, var, "Real", "output", SIGNAL_VARIABILITY)
    return problems
