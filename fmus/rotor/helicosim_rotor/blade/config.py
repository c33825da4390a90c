"""Elastic-blade description from the flattened (dotted-key) scenario parameters.

Turns `rotor.*` / `rotor.root.*` / `rotor.blade.*` keys into the BladeSections,
RootConfig and BladeStructure of the finite-element blade (Xiong & Yu sections
2.2-2.5; the hinge chain of eq. 8). Key reference: docs/elastic-blade.md and docs/scenarios.md.
"""
from __future__ import annotations

import json

import numpy as np

from .hinge_chain import RootGeometry
from ..fmi import InputError
from .section import PROPERTY_KEYS, SOURCE, BladeSections, _num
from .structure import ROOT_NAMES, BladeStructure, RootConfig

DEFAULT_ELEMENTS = 8
DEFAULT_GAUSS = 5
UNIFORM_KEYS = tuple(k for k in PROPERTY_KEYS if k != "twist")


def _get(params, key, default=None, required=False):
    if key in params and params[key] is not None:
        return params[key]
    if required:
        raise InputError(SOURCE, key, "missing")
    return default


def parse_locked(value, key="rotor.root.locked"):
    """List of root DOFs held fixed: a list or a comma-separated string of flap/lag/pitch."""
    if value is None:
        return ("lag", "pitch")
    if isinstance(value, str):
        items = [v.strip() for v in value.split(",") if v.strip()]
    elif isinstance(value, (list, tuple)):
        items = list(value)
    else:
        raise InputError(SOURCE, key, f"expected a list of {ROOT_NAMES}, got {value!r}")
    for it in items:
        if it not in ROOT_NAMES:
            raise InputError(SOURCE, key, f"unknown root DOF {it!r} (expected one of {', '.join(ROOT_NAMES)})")
    return tuple(dict.fromkeys(items))


def root_from_params(params) -> RootConfig:
    """Hinge chain: hub -> flap hinge (hinge_offset) -> lag hinge -> pitch bearing -> attachment."""
    e = _num("rotor.root.hinge_offset", _get(params, "rotor.root.hinge_offset", 0.0))
    lag = _num("rotor.root.lag_hinge_offset", _get(params, "rotor.root.lag_hinge_offset", e))
    pit = _num("rotor.root.pitch_bearing_offset", _get(params, "rotor.root.pitch_bearing_offset", lag))
    att = _num("rotor.root.attachment_offset", _get(params, "rotor.root.attachment_offset", pit))
    if e < 0:
        raise InputError(SOURCE, "rotor.root.hinge_offset", f"must be >= 0, got {e}")
    for key, lo, hi in (("rotor.root.lag_hinge_offset", e, lag), ("rotor.root.pitch_bearing_offset", lag, pit),
                        ("rotor.root.attachment_offset", pit, att)):
        if hi < lo:
            raise InputError(SOURCE, key, f"must not lie inboard of the previous hinge ({hi} < {lo})")
    geom = RootGeometry(b0=e, d0=lag - e, a0=pit - lag, s0=att - pit,
                        precone=_num("rotor.root.precone", _get(params, "rotor.root.precone", 0.0)),
                        presweep=_num("rotor.root.presweep", _get(params, "rotor.root.presweep", 0.0)))
    stiff, damp = [], []
    for n in ROOT_NAMES:
        k = _num(f"rotor.root.{n}_stiffness", _get(params, f"rotor.root.{n}_stiffness", 0.0))
        c = _num(f"rotor.root.{n}_damping", _get(params, f"rotor.root.{n}_damping", 0.0))
        if k < 0 or c < 0:
            raise InputError(SOURCE, f"rotor.root.{n}_{'stiffness' if k < 0 else 'damping'}", "must be >= 0")
        stiff.append(k)
        damp.append(c)
    return RootConfig(geometry=geom, locked=parse_locked(_get(params, "rotor.root.locked")),
                      stiffness=tuple(stiff), damping=tuple(damp))


def sections_from_params(params) -> BladeSections:
    radius = _num("rotor.radius", _get(params, "rotor.radius", required=True))
    if radius <= 0:
        raise InputError(SOURCE, "rotor.radius", f"must be > 0, got {radius}")
    uniform = {k: _get(params, f"rotor.blade.{k}") for k in UNIFORM_KEYS}
    rows = _get(params, "rotor.blade.sections")
    if isinstance(rows, str):
        try:
            rows = json.loads(rows) if rows.strip() else None
        except json.JSONDecodeError as exc:
            raise InputError(SOURCE, "rotor.blade.sections", f"not valid JSON ({exc.msg})") from None
    if rows:
        return BladeSections.table(rows, radius=radius, defaults=uniform)
    return BladeSections.uniform(radius=radius, twist=_get(params, "rotor.blade.twist", 0.0),
                                 **{k: v for k, v in uniform.items() if v is not None and k in (
                                     "mass_per_length", "EI_flap", "EI_lag", "GJ", "EA", "km", "km1", "km2",
                                     "ka", "cg_offset", "cg_offset_normal", "tc_offset", "tc_offset_normal",
                                     "chord")}, **_missing_uniform(uniform))


def _missing_uniform(uniform):
    for k in ("mass_per_length", "EI_flap", "EI_lag", "GJ", "EA"):
        if uniform.get(k) is None:
            raise InputError(SOURCE, f"rotor.blade.{k}", "missing (or give [[rotor.blade.sections]])")
    return {}


def structure_from_params(params) -> BladeStructure:
    radius = _num("rotor.radius", _get(params, "rotor.radius", required=True))
    # the ranges of elements and gauss_points are checked once, by the rotor's schema
    n = _get(params, "rotor.blade.elements", DEFAULT_ELEMENTS)
    g = _get(params, "rotor.blade.gauss_points", DEFAULT_GAUSS)
    return BladeStructure(sections_from_params(params), radius, root_from_params(params),
                          elements=int(n), gauss=int(g))


def collective_pitch(params, sections: BladeSections) -> float:
    """Pitch-bearing angle for the collective only: theta0 applies at r/R = theta0_station,
    so theta_p = theta0 - theta_b(station R) with theta_b the built-in twist."""
    theta0 = _num("flight.theta0", _get(params, "flight.theta0", 0.0))
    station = _num("flight.theta0_station", _get(params, "flight.theta0_station", 0.0))
    radius = _num("rotor.radius", _get(params, "rotor.radius", required=True))
    tw, _ = sections.twist(np.array(station * radius))
    return float(theta0 - tw)
