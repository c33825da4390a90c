"""`cosim check`: hold a fuselage FMU against the junction contract (helicosim_fmi.contract,
docs/fmi-interface.md), the variables any fuselage FMU must have so the master can couple
it. Used by `cosim check FUSELAGE.fmu` and by `cosim run` before it starts.

`check_fuselage_fmu(path) -> list[str]` returns one line per missing or mismatched
variable (empty list: the FMU complies). Names, type, causality and variability are
checked; stations (`station.<s>.*`) are optional, but a station that is present must
have its full set of variables; so are the junction mass and junction damping parameters of
the interface split (docs/interface-inertia.md): all 21 of a group or none.

`fuselage_table_markdown()` is the contract's table in docs/fmi-interface.md, generated
from the same definition (`python -m helicosim.contract --update docs/fmi-interface.md`).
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
    from .fmu import read_description

    path = Path(path)
    try:
        md = read_description(path)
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
    problems += optional_group_problems(variables, contract.junction_mass_names(), "junction mass")
    problems += optional_group_problems(variables, contract.junction_damping_names(), "junction damping")
    return problems


def optional_group_problems(variables: dict, names: list[str], what: str) -> list[str]:
    """An optional group of parameters (the junction mass, the junction damping of
    docs/interface-inertia.md): none of them, or all, each a Real parameter."""
    present = [n for n in names if n in variables]
    if not present:
        return []
    out = [f"missing variable {n} (Real parameter) of the {what} ({len(present)} of {len(names)} present)"
           for n in names if n not in variables]
    for n in present:
        out += _check(n, variables[n], "Real", "parameter", contract.PARAMETER_VARIABILITY)
    return out


def fuselage_table_markdown() -> str:
    """The fuselage junction contract as a Markdown table (from helicosim_fmi.contract)."""
    c = contract
    par, sig = " or ".join(c.PARAMETER_VARIABILITY), " or ".join(c.SIGNAL_VARIABILITY)
    coef = "`.mean`, `.cos_<n>`, `.sin_<n>`"
    rows = [(f"`{name}`", typ, "parameter", par, meaning)
            for name, (typ, meaning) in c.FUSELAGE_PARAMETERS.items()]
    rows += [
        (f"`{c.hub_periodic('<L>')}` {coef}, n = 1..{c.H_MAX}", "Real", "input", sig,
         f"periodic hub loads, L in {' '.join(c.HUB_LOADS)} [{', '.join(dict.fromkeys(c.HUB_LOAD_UNITS))}]"),
        ("`hub.<L>`", "Real", "input", sig, "instantaneous hub loads (transient mode)"),
        (f"`{c.junction_periodic('<c>')}` {coef}", "Real", "output", sig,
         f"periodic junction displacement, c in {' '.join(c.JUNCTION)} "
         f"[{', '.join(dict.fromkeys(c.JUNCTION_UNITS))}]"),
        (", ".join(f"`junction.{k}.<c>`" for k in c.JUNCTION_KINDS), "Real", "output", sig,
         "instantaneous junction motion [m, m/s, m/s^2; rad, rad/s, rad/s^2]"),
        (f"optional, per station s: `station.<s>.acc.<a>`, a in {' '.join(c.STATION_AXES)}; "
         f"`{c.station_periodic('<s>', '<p>')}` {coef}, p in {' '.join(c.STATION_PERIODIC)}",
         "Real", "output", sig, "station acceleration [m/s^2]; all of a station's or none"),
        (f"optional: `junction.mass.<a>_<b>`, the {len(c.INERTIA_PAIRS)} pairs a <= b of "
         f"{' '.join(c.JUNCTION)}", "Real", "parameter", par,
         "lumped 6x6 junction mass (the rotor's inertia moved to the structure side, "
         "[interface-inertia.md](interface-inertia.md)); without them the master keeps the "
         "inertia in the rotor's hub loads [kg, kg m, kg m^2]"),
        (f"optional: `junction.damping.<a>_<b>`, the same {len(c.INERTIA_PAIRS)} pairs", "Real", "parameter", par,
         "lumped 6x6 junction damper to ground (the rotor's instantaneous hub damping moved to the "
         "structure side, coupling.interface_damping); without them the master keeps the damping in "
         "the rotor's hub loads [N s/m, N s, N m s/rad]"),
        (f"optional: `junction.mass_input.<a>_<b>`, the same {len(c.INERTIA_PAIRS)} pairs; "
         f"`{c.FUSELAGE_MASS_FROM_INPUT}`", "Real; Boolean", "input; parameter", f"{sig}; {par}",
         "the junction mass of the current transient step, used instead of `junction.mass.*` when "
         f"`{c.FUSELAGE_MASS_FROM_INPUT}` is true (the rotor's `rotor.inertia.*` of hub.inertia_model = "
         "'current': forward flight, [interface-inertia.md](interface-inertia.md#forward-flight-the-inertia-at-the-current-blade-state)) "
         "[kg, kg m, kg m^2]"),
    ]
    lines = ["| variables | type | causality | variability | meaning [unit] |", "|---|---|---|---|---|"]
    lines += ["| " + " | ".join(cell.replace("|", "\\|") for cell in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    from .docgen import main
    main("helicosim.contract", fuselage_table_markdown)
