"""`cosim export SCENARIO -o DIR`: the scenario's transient co-simulation as an SSP 1.0 system
(docs/fmi-tools.md), for FMI tools that run SSP files (libcosim, ecos) or a script (fmpy).

DIR/helicosim.ssp is a zip archive with
- SystemStructure.ssd: the two components (resources/rotor.fmu, resources/fuselage.fmu),
  the transient junction contract as connections (hub.<L> rotor -> fuselage,
  junction.disp|vel|acc.<c> fuselage -> rotor), the scenario's parameter values inline
  (ssd:ParameterBindings with an ssv:ParameterSet named "initial" per component), and the
  DefaultExperiment: start 0, stop = transient.revolutions rotor periods, the step
  2 pi / Omega / transient.steps_per_rev in libcosim's annotation
  (osp:FixedStepAlgorithm baseStepSize, read by libcosim's SSP parser);
- resources/rotor.fmu, resources/fuselage.fmu: the FMUs `cosim run` uses;
- resources/helicosim-export.json: what the SSD cannot say (the coupling order the
  scenario asks for, the inertia placement, M_rr, the scenario and its overrides).

Both FMUs run in mode "transient". The rotor's inertia is moved to the fuselage
(docs/interface-inertia.md): with coupling.interface_inertia = "fuselage",
"fuselage-blade-passage" or "fuselage-instantaneous" that placement, otherwise (the default
"rotor", which diverges in every third-party master) "fuselage-instantaneous", the stable
placement measured there. M_rr is read from the rotor FMU initialized with the scenario's
parameters (as `cosim run` does) and written as the fuselage's junction.mass.* values. The
exchanged hub.<L> then exclude -M_rr a_junction: the physical hub loads are
hub.<L> - (M_rr a_junction)_L (helicosim-export.json has M_rr).

Elastic blades get the recipe that makes their explicit (Jacobi or Gauss-Seidel) march
stable at 16-64 steps/rev (docs/interface-inertia.md, "the damping split"), each setting
printed as a note where it replaces the scenario's: the "fuselage-step" placement with the
step inertia taken over 1/256 of a revolution (hub.inertia_step; the scenario's
transient.inertia_step_fraction if it is not the default 1), the rotor's instantaneous hub
damping C_inf moved to the fuselage (hub.damping_removed, junction.damping.* = the rotor's
rotor.damping.*: also with coupling.interface_damping = true on rigid blades) and the
rotor's numerical damping solver.rho_inf = 0.3 (if the scenario's is larger). The physical
hub loads are then hub.<L> - (M_rr a_junction + C_inf v_junction)_L.

Rigid blades in forward flight (flight.speed > 0) get the "fuselage-current" placement
(docs/interface-inertia.md, forward flight): the rotor's hub.inertia_model = "current" (its
inertia at the current blade state, every step), 21 more connections rotor.inertia.<a>_<b> ->
the fuselage's junction.mass_input.<a>_<b>, the fuselage's junction.mass_from_input = true
(its junction.mass.* the start state's inertia, as a factorized base) and the fuselage's
transient.rho_inf = 0 (the Jacobi march of libcosim and ecos is bounded at 16 steps/rev only
with it), each printed as a note. The physical hub loads are then
hub.<L> - (M(t) junction.acc)_L with M(t) the rotor's rotor.inertia.* of the same step.

The SSP cannot choose the coupling order: libcosim's and ecos's fixed-step masters are
Jacobi (every FMU steps with the others' outputs of the last communication point);
examples/fmpy_cosim.py runs the same file in either order.
"""
from __future__ import annotations

import json
import zipfile
from pathlib import Path
from xml.etree.ElementTree import Element, SubElement, indent, register_namespace, tostring

import numpy as np
from helicosim_fmi import contract

from .errors import InputError

SSP_NAME = "helicosim.ssp"
PARAMETER_SET = "initial"
STABLE_PLACEMENT = "fuselage-instantaneous"
# elastic blades (docs/interface-inertia.md, "the damping split"): the step inertia over
# 1/256 of a revolution, the hub damping on the fuselage, the rotor's numerical damping
ELASTIC_PLACEMENT = "fuselage-step"
ELASTIC_INERTIA_REVOLUTIONS = 1.0 / 256.0
ELASTIC_ROTOR_RHO_INF = 0.3
# rigid blades in forward flight (docs/interface-inertia.md, forward flight): the inertia at
# the current blade state exchanged every step, the fuselage's strongest numerical damping
FORWARD_PLACEMENT = "fuselage-current"
FORWARD_FUSELAGE_RHO_INF = 0.0
NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
      "osp": "https://opensimulationplatform.com/SSP/OSPAnnotations"}
_SSV_TYPE = {"Real": "ssv:Real", "Integer": "ssv:Integer", "Boolean": "ssv:Boolean", "String": "ssv:String"}


def hub_names() -> list[str]:
    return [f"hub.{L}" for L in contract.HUB_LOADS]


def junction_names() -> list[str]:
    return [f"junction.{k}.{c}" for k in contract.JUNCTION_KINDS for c in contract.JUNCTION]


def connections(mass_exchange: bool = False) -> list[tuple[str, str, str, str]]:
    """(start element, start connector, end element, end connector) of the transient
    junction contract; mass_exchange: also rotor.inertia.* -> junction.mass_input.* (the
    "fuselage-current" placement)."""
    return ([("rotor", n, "fuselage", n) for n in hub_names()]
            + [("fuselage", n, "rotor", n) for n in junction_names()]
            + ([("rotor", a, "fuselage", b) for a, b in zip(contract.rotor_inertia_names(),
                                                             contract.junction_mass_input_names())]
               if mass_exchange else []))


def _elastic(scenario) -> bool:
    return scenario["rotor.blade.model"] != "rigid"


def _forward(scenario) -> bool:
    """Rigid blades in forward flight: the "fuselage-current" system (module docstring)."""
    return not _elastic(scenario) and scenario["flight.speed"] > 0.0


def mass_exchange(scenario) -> bool:
    """Whether the system exchanges the rotor's current inertia every step."""
    return placement(scenario) == FORWARD_PLACEMENT


def placement(scenario) -> str:
    """The inertia placement of the exported system (module docstring)."""
    p = scenario["coupling.interface_inertia"]
    if p.startswith("fuselage"):
        return p
    if _elastic(scenario):
        return ELASTIC_PLACEMENT
    return FORWARD_PLACEMENT if _forward(scenario) else STABLE_PLACEMENT


def damping_moved(scenario) -> bool:
    """Whether the rotor's instantaneous hub damping goes to the fuselage (module docstring)."""
    return bool(scenario["coupling.interface_damping"]) or _elastic(scenario)


def inertia_step(scenario) -> float:
    """hub.inertia_step of the "fuselage-step" placement [s]."""
    h = 2.0 * np.pi / scenario["rotor.omega"] / scenario["transient.steps_per_rev"]
    fraction = scenario["transient.inertia_step_fraction"]
    if _elastic(scenario) and fraction == 1.0:
        return ELASTIC_INERTIA_REVOLUTIONS * 2.0 * np.pi / scenario["rotor.omega"]
    return h * fraction


def fuselage_rho_inf(scenario) -> float:
    rho = scenario["transient.rho_inf"]
    return min(rho, FORWARD_FUSELAGE_RHO_INF) if mass_exchange(scenario) else rho


def rotor_rho_inf(scenario) -> float:
    rho = scenario["solver.rho_inf"]
    return min(rho, ELASTIC_ROTOR_RHO_INF) if _elastic(scenario) else rho


def _value_text(typ: str, value) -> str:
    if typ == "Real":
        return repr(float(value))
    if typ == "Integer":
        return str(int(value))
    if typ == "Boolean":
        return "true" if value else "false"
    return str(value)


def notes(scenario) -> list[str]:
    """What a user of the exported system should know about this scenario (printed by
    `cosim export`, kept in helicosim-export.json)."""
    out = []
    if scenario["transient.order"] != "jacobi":
        out.append(f"transient.order = {scenario['transient.order']!r}: libcosim and ecos step in Jacobi "
                   "order; examples/fmpy_cosim.py --order gauss-seidel runs the requested order")
    if not scenario["coupling.interface_inertia"].startswith("fuselage"):
        out.append(f"coupling.interface_inertia = {scenario['coupling.interface_inertia']!r} diverges in a "
                   f"master that does not iterate: the system moves the rotor's inertia to the fuselage "
                   f"({placement(scenario)})")
    if mass_exchange(scenario):
        out.append(f"forward flight: the rotor's inertia at its current blade state is exchanged every step "
                   f"(rotor.inertia.* -> junction.mass_input.*, {contract.FUSELAGE_MASS_FROM_INPUT} = true) "
                   f"and the fuselage's transient.rho_inf = {fuselage_rho_inf(scenario):g}; bounded at 16 "
                   f"steps/rev in Jacobi (the scenario asks {scenario['transient.steps_per_rev']}; "
                   f"docs/interface-inertia.md)")
    if _elastic(scenario):
        out.append(f"elastic blades: the system uses the damping split (docs/interface-inertia.md): "
                   f"placement {placement(scenario)}, hub.inertia_step = {inertia_step(scenario):.6g} s, "
                   f"the rotor's hub damping on the fuselage, solver.rho_inf = {rotor_rho_inf(scenario):g}; "
                   f"stable at 16-64 steps/rev (the scenario asks {scenario['transient.steps_per_rev']})")
    return out


def _typed(path, values: dict) -> list[tuple[str, str, str]]:
    """(name, FMI type, value text) of every non-None value, typed by the FMU's
    modelDescription; a name the FMU lacks is an error (a wrong contract)."""
    from .fmu import read_description
    md = read_description(path)
    types = {v.name: v.type for v in md.modelVariables}
    out = []
    for name, value in values.items():
        if value is None:
            continue
        if name not in types:
            raise InputError(str(path), name, "the FMU has no such parameter")
        out.append((name, types[name], _value_text(types[name], value)))
    return out


def rotor_inertia(rotor_path, params: dict, damping: bool = False):
    """M_rr of the rotor FMU initialized with `params` (the master's way); with `damping`
    (M_rr, C_inf), C_inf its instantaneous hub damping (hub.damping_removed = true)."""
    from . import interface_inertia
    from .fmu import Fmu
    rotor = Fmu(rotor_path, role="rotor")
    try:
        rotor.set_parameters(params)
        rotor.initialize(0.0)
        M = interface_inertia.rotor_inertia(rotor)
        return (M, interface_inertia.rotor_damping(rotor)) if damping else M
    finally:
        rotor.close()


def system_parameters(scenario, rotor_path, fuselage_path=None) -> dict:
    """The exported system's settings: parameter values per component, step, stop time,
    M_rr and the inertia placement. The fuselage gets the scenario's transient options
    (transient.rho_inf: the numerical damping the stability limit needs,
    docs/interface-inertia.md) where its FMU has them."""
    from . import interface_inertia
    from .fmu import read_description
    from .scenario import rotor_parameters
    from .transient_coupling import fuselage_transient_parameters
    where = placement(scenario)
    omega = scenario["rotor.omega"]
    spr = scenario["transient.steps_per_rev"]
    revs = scenario["transient.revolutions"]
    rotor = {"mode": "transient", **rotor_parameters(scenario),
             **interface_inertia.rotor_parameters(where, inertia_step(scenario))}
    rotor["solver.rho_inf"] = rotor_rho_inf(scenario)
    damped = damping_moved(scenario)
    if damped:
        rotor[contract.ROTOR_DAMPING_REMOVED] = True
        inertia, damping = rotor_inertia(rotor_path, rotor, damping=True)
    else:
        inertia, damping = rotor_inertia(rotor_path, rotor), None
    fuselage = {"mode": "transient", "omega": omega, "harmonics": scenario["solver.harmonics"],
                **interface_inertia.fuselage_parameters(inertia),
                **(interface_inertia.fuselage_damping_parameters(damping) if damped else {})}
    if mass_exchange(scenario):
        fuselage[contract.FUSELAGE_MASS_FROM_INPUT] = True
    if fuselage_path is not None:
        have = {v.name for v in read_description(fuselage_path).modelVariables}
        fuselage.update({k: v for k, v in fuselage_transient_parameters(scenario).items() if k in have})
        if mass_exchange(scenario) and contract.FUSELAGE_TRANSIENT_RHO_INF in have:
            fuselage[contract.FUSELAGE_TRANSIENT_RHO_INF] = fuselage_rho_inf(scenario)
    step = 2.0 * np.pi / omega / spr
    return {"rotor": rotor, "fuselage": fuselage, "step": step, "stop": revs * spr * step,
            "steps": revs * spr, "inertia": inertia, "damping": damping, "placement": where}


def _check_fuselage(scenario, fuselage_path) -> None:
    from .contract import check_fuselage_fmu
    from .fmu import read_description
    problems = check_fuselage_fmu(fuselage_path)
    names = {v.name for v in read_description(fuselage_path).modelVariables}
    missing = [n for n in contract.junction_mass_names() if n not in names]
    if missing:
        problems.append(f"lacks the junction-mass parameters ({missing[0]}, ...) the transient "
                        "system needs (docs/interface-inertia.md)")
    missing = [n for n in contract.junction_mass_input_names() + [contract.FUSELAGE_MASS_FROM_INPUT]
               if n not in names]
    if mass_exchange(scenario) and missing:
        problems.append(f"lacks the junction-mass inputs ({missing[0]}, ...) the forward-flight transient "
                        "system needs (docs/interface-inertia.md)")
    missing = [n for n in contract.junction_damping_names() if n not in names]
    if damping_moved(scenario) and missing:
        problems.append(f"lacks the junction-damping parameters ({missing[0]}, ...) the transient "
                        "system of elastic blades needs (docs/interface-inertia.md)")
    if problems:
        raise InputError(str(scenario.path), "fuselage.fmu", "; ".join(problems))


def ssd_xml(settings: dict, description: str = "") -> bytes:
    """SystemStructure.ssd of the system (module docstring)."""
    for prefix, uri in NS.items():
        register_namespace(prefix, uri)

    def q(tag):
        prefix, name = tag.split(":")
        return f"{{{NS[prefix]}}}{name}"

    root = Element(q("ssd:SystemStructureDescription"), {"name": "helicosim", "version": "1.0"})
    system = SubElement(root, q("ssd:System"), {"name": "helicosim", "description": description})
    elements = SubElement(system, q("ssd:Elements"))
    kinds = {"rotor": ({n: "input" for n in junction_names()} | {n: "output" for n in hub_names()}),
             "fuselage": ({n: "input" for n in hub_names()} | {n: "output" for n in junction_names()})}
    exchange = settings.get("placement") == FORWARD_PLACEMENT
    if exchange:
        kinds["rotor"].update({n: "output" for n in contract.rotor_inertia_names()})
        kinds["fuselage"].update({n: "input" for n in contract.junction_mass_input_names()})
    for comp in ("rotor", "fuselage"):
        el = SubElement(elements, q("ssd:Component"), {
            "name": comp, "source": f"resources/{comp}.fmu", "type": "application/x-fmu-sharedlibrary"})
        cons = SubElement(el, q("ssd:Connectors"))
        for name, kind in kinds[comp].items():
            c = SubElement(cons, q("ssd:Connector"), {"name": name, "kind": kind})
            SubElement(c, q("ssc:Real"))
        bindings = SubElement(el, q("ssd:ParameterBindings"))
        values = SubElement(SubElement(bindings, q("ssd:ParameterBinding")), q("ssd:ParameterValues"))
        pset = SubElement(values, q("ssv:ParameterSet"), {"version": "1.0", "name": PARAMETER_SET})
        params = SubElement(pset, q("ssv:Parameters"))
        for name, typ, text in settings[f"{comp}_typed"]:
            p = SubElement(params, q("ssv:Parameter"), {"name": name})
            SubElement(p, q(_SSV_TYPE[typ]), {"value": text})
    conns = SubElement(system, q("ssd:Connections"))
    for a, ac, b, bc in connections(exchange):
        SubElement(conns, q("ssd:Connection"), {"startElement": a, "startConnector": ac,
                                                "endElement": b, "endConnector": bc})
    ex = SubElement(root, q("ssd:DefaultExperiment"), {"startTime": "0.0", "stopTime": repr(settings["stop"])})
    ann = SubElement(SubElement(ex, q("ssd:Annotations")), q("ssc:Annotation"),
                     {"type": "com.opensimulationplatform"})
    SubElement(SubElement(ann, q("osp:Algorithm")), q("osp:FixedStepAlgorithm"),
               {"baseStepSize": repr(settings["step"])})
    indent(root)
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + tostring(root, encoding="utf-8") + b"\n"


def export(scenario, outdir, overrides=(), fmu_dir=None, rotor_fmu=None) -> Path:
    """Write `outdir`/helicosim.ssp for a scenario (path, TOML text or Scenario, with
    `--set`-style overrides); returns its path. Bad input (the scenario, a third-party fuselage without the junction contract
    or junction-mass parameters, an unwritable folder) raises InputError before anything
    is written."""
    from .api import DEFAULT_FMU_DIR, as_scenario, obtain_fmus
    scenario = as_scenario(scenario, list(overrides))
    if scenario.configuration != "coupled":
        raise InputError(str(scenario.path), "configuration",
                         "cosim export writes the coupled rotor + fuselage system: needs 'coupled'")
    outdir = Path(outdir)
    if outdir.exists() and not outdir.is_dir():
        raise InputError("-o", None, f"{outdir} exists and is not a folder")
    rotor_path, fuselage_path = obtain_fmus(scenario, fmu_dir or DEFAULT_FMU_DIR, rotor_fmu)
    _check_fuselage(scenario, fuselage_path)
    settings = system_parameters(scenario, rotor_path, fuselage_path)
    settings["rotor_typed"] = _typed(rotor_path, settings["rotor"])
    settings["fuselage_typed"] = _typed(fuselage_path, settings["fuselage"])
    desc = (f"helicosim: {scenario.path.name}, transient, {scenario['transient.revolutions']} revolutions "
            f"of {scenario['transient.steps_per_rev']} steps, rotor inertia on the fuselage "
            f"({settings['placement']})")
    info = {"scenario": str(scenario.path), "overrides": list(scenario.overrides),
            "order": scenario["transient.order"], "interface_inertia": settings["placement"],
            "step": settings["step"], "stop": settings["stop"], "steps": settings["steps"],
            "steps_per_rev": scenario["transient.steps_per_rev"],
            "revolutions": scenario["transient.revolutions"], "omega": scenario["rotor.omega"],
            "harmonics": scenario["solver.harmonics"], "M_rr": settings["inertia"].tolist(),
            "C_inf": None if settings["damping"] is None else settings["damping"].tolist(),
            "hub_loads": (("exchanged hub.<L> exclude -M(t) a_junction: physical = hub - M(t) junction.acc, "
                           "M(t) the rotor's rotor.inertia.* of the same step (M_rr: the start state's)")
                          if mass_exchange(scenario) else
                          "exchanged hub.<L> exclude -M_rr a_junction: physical = hub - M_rr junction.acc")
                          + (" - C_inf junction.vel" if settings["damping"] is not None else ""),
            "notes": notes(scenario),
            "connections": [list(c) for c in connections(mass_exchange(scenario))]}
    try:
        outdir.mkdir(parents=True, exist_ok=True)
        target = outdir / SSP_NAME
        partial = target.with_suffix(".ssp.partial")
        with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr("SystemStructure.ssd", ssd_xml(settings, desc))
            z.write(rotor_path, "resources/rotor.fmu")
            z.write(fuselage_path, "resources/fuselage.fmu")
            z.writestr("resources/helicosim-export.json", json.dumps(info, indent=2) + "\n")
        partial.replace(target)
    except OSError as exc:
        raise InputError("-o", None, f"cannot write {outdir}: {exc.strerror or exc}") from None
    return target


def read_export_info(ssp) -> dict:
    """resources/helicosim-export.json of an exported .ssp."""
    with zipfile.ZipFile(ssp) as z:
        return json.loads(z.read("resources/helicosim-export.json"))
