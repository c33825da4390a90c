"""Self-describing FMUs: FMI unit definitions, a unit on every Real variable and a
description on every variable of helicosim's modelDescription.xml (docs/fmi-interface.md).

The facts come from where they live: the contract's variables from
`contract.describe(name)`, the rotor's parameters from its schema keys (`Key.doc`,
`Key.unit`); this module only translates the schema's unit notation ("N m", "m/s^2",
"" = dimensionless) into FMI unit names ("N.m", "m/s2", "1") with their SI base-unit
exponents, and writes them into the XML that pythonfmu generates (`Described.to_xml`).
"""
from __future__ import annotations

import math
from xml.etree.ElementTree import Element, SubElement

# FMI unit name -> SI base-unit exponents (FMI 2.0 <BaseUnit kg m s A K mol cd rad>)
UNITS: dict[str, dict[str, int]] = {
    "1": {}, "s": {"s": 1}, "m": {"m": 1}, "m/s": {"m": 1, "s": -1}, "m/s2": {"m": 1, "s": -2},
    "rad": {"rad": 1}, "rad/s": {"rad": 1, "s": -1}, "rad/s2": {"rad": 1, "s": -2},
    "1/rad": {"rad": -1}, "kg": {"kg": 1}, "kg.m": {"kg": 1, "m": 1}, "kg.m2": {"kg": 1, "m": 2},
    "kg/m": {"kg": 1, "m": -1}, "kg/m3": {"kg": 1, "m": -3},
    "N": {"kg": 1, "m": 1, "s": -2}, "N.m": {"kg": 1, "m": 2, "s": -2},
    "N.m2": {"kg": 1, "m": 3, "s": -2}, "N.m/rad": {"kg": 1, "m": 2, "s": -2, "rad": -1},
    "N.m.s/rad": {"kg": 1, "m": 2, "s": -1, "rad": -1},
    "N.s/m": {"kg": 1, "s": -1}, "N.s": {"kg": 1, "m": 1, "s": -1},
}
# the schema's notation -> FMI unit name (names already in FMI notation map to themselves)
_NOTATION = {"": "1", "N m": "N.m", "N m^2": "N.m2", "kg/m^3": "kg/m3", "N m/rad": "N.m/rad",
             "N m s/rad": "N.m.s/rad", "m/s^2": "m/s2", "rad/s^2": "rad/s2", "kg m": "kg.m",
             "kg m^2": "kg.m2", "N s/m": "N.s/m", "N s": "N.s"}


def fmi_unit(unit: str) -> str:
    """The FMI unit name of a unit in the schema's notation; KeyError if it has no definition."""
    name = _NOTATION.get(unit, unit)
    if name not in UNITS:
        raise KeyError(f"unit {unit!r} has no FMI unit definition (helicosim_fmi.metadata.UNITS)")
    return name


def one_revolution(omega: float, steps: int) -> tuple[float, float]:
    """(stop time, step) of one rotor revolution of `steps` steps at `omega` [rad/s]."""
    period = 2.0 * math.pi / omega
    return period, period / steps


def annotate(root: Element, describe) -> None:
    """Give every ScalarVariable of a modelDescription (root element) its description and,
    for Real variables, its unit, from describe(name) -> (description, unit) | None; add
    the <UnitDefinitions> of the units used. describe() wins over a description given at
    registration; a variable it does not know keeps its own. Raises ValueError naming every variable left without one (or a unit)."""
    used, missing = set(), []
    for var in root.iter("ScalarVariable"):
        name = var.get("name")
        info = describe(name)
        if info is not None and info[0]:
            var.set("description", info[0])
        real = var.find("Real")
        if real is not None:
            if info is None:
                missing.append(f"{name} (unit)")
            else:
                unit = fmi_unit(info[1])
                real.set("unit", unit)
                used.add(unit)
        if not var.get("description"):
            missing.append(f"{name} (description)")
    if missing:
        raise ValueError(f"{len(missing)} variables lack metadata: {', '.join(missing[:10])}")
    defs = Element("UnitDefinitions")
    for unit in sorted(used):
        u = SubElement(defs, "Unit", {"name": unit})
        SubElement(u, "BaseUnit", {k: str(v) for k, v in UNITS[unit].items()})
    # FMI 2.0 order: ModelExchange, CoSimulation, UnitDefinitions, TypeDefinitions, ...
    children = list(root)
    pos = max((i + 1 for i, c in enumerate(children) if c.tag in ("ModelExchange", "CoSimulation")), default=0)
    root.insert(pos, defs)


class Described:
    """Mixin for an Fmi2Slave: the generated modelDescription carries descriptions, units
    and unit definitions (annotate); `_describe(name)` gives the slave's own variables'
    (description, unit), the contract the rest."""

    def _describe(self, name: str):
        return None

    def to_xml(self, model_options=None):
        from . import contract
        root = super().to_xml(model_options if model_options is not None else {})
        annotate(root, lambda name: self._describe(name) or contract.describe(name))
        return root
