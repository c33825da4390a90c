"""Rotor FMU parameters: one per scenario key under [rotor], [flight] and [solver].

Each parameter is named by its dotted scenario path and carries its FMI type,
default (the start value in modelDescription.xml), unit and meaning. The master
sets every parameter explicitly; the defaults serve FMI tools that do not.
Lists are comma-separated Strings, tables JSON Strings (README.md ("FMU variables")).
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Param:
    name: str
    kind: str          # "Real" | "Integer" | "String"
    default: object
    unit: str
    doc: str


PARAMETERS: tuple[Param, ...] = (
    Param("rotor.blades", "Integer", 3, "", "number of blades N_b (1..8)"),
    Param("rotor.radius", "Real", 5.345, "m", "rotor radius R"),
    Param("rotor.omega", "Real", 40.42, "rad/s", "rotor speed Omega"),
    Param("rotor.root_cutout", "Real", 1.069, "m", "aerodynamic root cutout, from the shaft axis"),
    Param("rotor.root.hinge_offset", "Real", 0.2, "m", "flap hinge offset e from the shaft axis"),
    Param("rotor.root.locked", "String", "lag,pitch", "", "locked root DOFs, comma-separated from flap, lag, pitch"),
    Param("rotor.root.flap_stiffness", "Real", 0.0, "N.m/rad", "flap hinge spring"),
    Param("rotor.root.lag_stiffness", "Real", 0.0, "N.m/rad", "lag hinge spring"),
    Param("rotor.root.pitch_stiffness", "Real", 0.0, "N.m/rad", "control-system (pitch) stiffness"),
    Param("rotor.root.flap_damping", "Real", 0.0, "N.m.s/rad", "flap hinge damper"),
    Param("rotor.root.lag_damping", "Real", 0.0, "N.m.s/rad", "lag damper"),
    Param("rotor.root.pitch_damping", "Real", 0.0, "N.m.s/rad", "pitch-bearing damper"),
    Param("rotor.blade.model", "String", "rigid", "", "blade structural model: rigid or elastic"),
    Param("rotor.blade.chord", "Real", 0.35, "m", "blade chord c"),
    Param("rotor.blade.twist", "Real", -0.2, "rad", "linear twist theta_tw per unit r/R"),
    Param("rotor.blade.lift_slope", "Real", 5.73, "1/rad", "section lift-curve slope a"),
    Param("rotor.blade.cd0", "Real", 0.01, "", "section profile drag coefficient"),
    Param("rotor.blade.mass_per_length", "Real", 7.2, "kg/m", "blade mass per unit length"),
    # elastic blade (issue 3; blade/config.py). "Not given" is encoded as 0 for the
    # stiffnesses and -1 for the offsets and ka (their defaults are derived), "" for sections.
    Param("rotor.blade.elements", "Integer", 8, "", "finite elements per blade (elastic)"),
    Param("rotor.blade.gauss_points", "Integer", 5, "", "structural Gauss points per element"),
    Param("rotor.blade.aero_points", "Integer", 6, "", "aerodynamic Gauss points per element"),
    Param("rotor.blade.modes", "Integer", 0, "", "0: full finite-element blade; n > 0: n vacuum modes"),
    Param("rotor.blade.EI_flap", "Real", 0.0, "N.m2", "flapwise bending stiffness (0: not given)"),
    Param("rotor.blade.EI_lag", "Real", 0.0, "N.m2", "chordwise bending stiffness (0: not given)"),
    Param("rotor.blade.GJ", "Real", 0.0, "N.m2", "torsional stiffness (0: not given)"),
    Param("rotor.blade.EA", "Real", 0.0, "N", "axial stiffness (0: not given)"),
    Param("rotor.blade.km", "Real", -1.0, "m", "polar mass radius of gyration (-1: from km1, km2)"),
    Param("rotor.blade.km1", "Real", 0.0, "m", "flapwise principal mass radius of gyration"),
    Param("rotor.blade.km2", "Real", 0.0, "m", "chordwise principal mass radius of gyration"),
    Param("rotor.blade.ka", "Real", -1.0, "m", "polar radius of gyration of the modulus-weighted area (-1: = km)"),
    Param("rotor.blade.cg_offset", "Real", 0.0, "m", "c.g. offset from the elastic axis, chordwise (+ leading edge)"),
    Param("rotor.blade.cg_offset_normal", "Real", 0.0, "m", "c.g. offset, normal (+ up)"),
    Param("rotor.blade.tc_offset", "Real", 0.0, "m", "tension-centre offset, chordwise"),
    Param("rotor.blade.tc_offset_normal", "Real", 0.0, "m", "tension-centre offset, normal"),
    Param("rotor.blade.sections", "String", "", "", "non-uniform section table (JSON list of rows; '' = uniform)"),
    Param("rotor.root.lag_hinge_offset", "Real", -1.0, "m", "lag hinge position (-1: at the flap hinge)"),
    Param("rotor.root.pitch_bearing_offset", "Real", -1.0, "m", "pitch bearing position (-1: at the lag hinge)"),
    Param("rotor.root.attachment_offset", "Real", -1.0, "m", "blade attachment (-1: at the pitch bearing)"),
    Param("rotor.root.precone", "Real", 0.0, "rad", "precone"),
    Param("rotor.root.presweep", "Real", 0.0, "rad", "presweep (+ toward the leading edge)"),
    Param("flight.theta0", "Real", 0.0, "rad", "collective pitch at r/R = flight.theta0_station"),
    Param("flight.theta1c", "Real", 0.0, "rad", "lateral cyclic (cos psi) pitch"),
    Param("flight.theta1s", "Real", 0.0, "rad", "longitudinal cyclic (sin psi) pitch"),
    Param("flight.speed", "Real", 0.0, "m/s", "flight speed V_F"),
    Param("flight.shaft_tilt", "Real", 0.0, "rad", "shaft forward tilt alpha_F (positive tilts the disk forward)"),
    Param("flight.density", "Real", 1.225, "kg/m3", "air density (0 = vacuum)"),
    Param("flight.theta0_station", "Real", 0.0, "", "r/R at which theta0 applies"),
    Param("flight.inflow.model", "String", "uniform", "", "inflow model: fixed, uniform or drees"),
    Param("flight.inflow.ratio", "Real", 0.0, "", "induced inflow ratio lambda_i for the fixed model"),
    Param("solver.harmonics", "Integer", 7, "", "harmonics N exchanged and reported (2 N_b + 1 <= N <= 16)"),
    Param("solver.steps_per_rev", "Integer", 64, "", "azimuth steps per revolution (collocation and time marching)"),
    Param("solver.newton_tolerance", "Real", 1e-10, "", "periodic Newton: stop when the correction is below tol*(1+|q|)"),
    Param("solver.newton_max_iterations", "Integer", 25, "", "periodic Newton iteration limit"),
    Param("solver.newton_jacobian", "String", "reuse", "",
          "periodic Newton matrix: reuse (chord steps while each cuts the residual below 0.3 of the last, "
          "also across coupling iterations) or fresh (relinearize every iteration)"),
)

BY_NAME = {p.name: p for p in PARAMETERS}
ROOT_DOFS = ("flap", "lag", "pitch")
MAX_BLADES = 8
H_MAX = 16


class ParameterError(ValueError):
    """A parameter value the model cannot use; str() is one line naming the parameter."""

    def __init__(self, name: str, message: str):
        super().__init__(f"{name}: {message}")
        self.name = name


def defaults() -> dict:
    return {p.name: p.default for p in PARAMETERS}


def validate(values: dict) -> dict:
    """Check and normalize a complete parameter dict; raise ParameterError on the first problem."""
    v = dict(values)
    for p in PARAMETERS:
        x = v.get(p.name, p.default)
        if p.kind == "Real":
            try:
                x = float(x)
            except (TypeError, ValueError):
                raise ParameterError(p.name, f"expected a number, got {x!r}") from None
            if not math.isfinite(x):
                raise ParameterError(p.name, f"must be finite, got {x!r}")
        elif p.kind == "Integer":
            if isinstance(x, bool) or int(x) != x:
                raise ParameterError(p.name, f"expected an integer, got {x!r}")
            x = int(x)
        v[p.name] = x

    def positive(name):
        if not v[name] > 0:
            raise ParameterError(name, f"must be > 0, got {v[name]!r}")

    def nonneg(name):
        if not v[name] >= 0:
            raise ParameterError(name, f"must be >= 0, got {v[name]!r}")

    if not 1 <= v["rotor.blades"] <= MAX_BLADES:
        raise ParameterError("rotor.blades", f"must be between 1 and {MAX_BLADES}, got {v['rotor.blades']}")
    for name in ("rotor.radius", "rotor.omega", "rotor.blade.chord", "rotor.blade.mass_per_length"):
        positive(name)
    for name in ("rotor.root_cutout", "rotor.root.hinge_offset", "flight.density", "flight.speed",
                 "rotor.root.flap_stiffness", "rotor.root.lag_stiffness", "rotor.root.pitch_stiffness",
                 "rotor.root.flap_damping", "rotor.root.lag_damping", "rotor.root.pitch_damping",
                 "rotor.blade.cd0"):
        nonneg(name)
    if v["rotor.root.hinge_offset"] >= v["rotor.radius"]:
        raise ParameterError("rotor.root.hinge_offset", "must be smaller than rotor.radius")
    if v["rotor.root_cutout"] >= v["rotor.radius"]:
        raise ParameterError("rotor.root_cutout", "must be smaller than rotor.radius")
    locked = v["rotor.root.locked"]
    if isinstance(locked, str):
        locked = [s.strip() for s in locked.split(",") if s.strip()]
    bad = [s for s in locked if s not in ROOT_DOFS]
    if bad:
        raise ParameterError("rotor.root.locked", f"unknown root DOF {bad[0]!r} (use flap, lag, pitch)")
    v["rotor.root.locked"] = tuple(dict.fromkeys(locked))
    if v["rotor.blade.model"] not in ("rigid", "elastic"):
        raise ParameterError("rotor.blade.model", f"must be 'rigid' or 'elastic', got {v['rotor.blade.model']!r}")
    if v["rotor.blade.model"] == "rigid":
        for dof in ("lag", "pitch"):
            if dof not in v["rotor.root.locked"]:
                raise ParameterError("rotor.root.locked", f"the rigid blade needs {dof} locked")
    if v["flight.inflow.model"] not in ("fixed", "uniform", "drees"):
        raise ParameterError("flight.inflow.model", f"must be fixed, uniform or drees, got {v['flight.inflow.model']!r}")
    # elastic-blade encodings of "not given" -> absent (blade/config.py derives the default)
    for name in ("rotor.blade.EI_flap", "rotor.blade.EI_lag", "rotor.blade.GJ", "rotor.blade.EA"):
        if v[name] == 0.0:
            v[name] = None
    for name in ("rotor.blade.km", "rotor.blade.ka", "rotor.root.lag_hinge_offset", "rotor.root.pitch_bearing_offset",
                 "rotor.root.attachment_offset"):
        if v[name] < 0.0:
            v[name] = None
    sections = v["rotor.blade.sections"]
    if isinstance(sections, str):
        if sections.strip():
            try:
                sections = json.loads(sections)
            except json.JSONDecodeError as exc:
                raise ParameterError("rotor.blade.sections", f"not valid JSON: {exc}") from None
        else:
            sections = None
    v["rotor.blade.sections"] = sections
    N = v["solver.harmonics"]
    if not 1 <= N <= H_MAX:
        raise ParameterError("solver.harmonics", f"must be between 1 and {H_MAX}, got {N}")
    if v["solver.steps_per_rev"] <= 2 * N:
        raise ParameterError("solver.steps_per_rev", f"must exceed 2*solver.harmonics = {2 * N}")
    positive("solver.newton_tolerance")
    if v["solver.newton_max_iterations"] < 1:
        raise ParameterError("solver.newton_max_iterations", "must be >= 1")
    if v["solver.newton_jacobian"] not in ("reuse", "fresh"):
        raise ParameterError("solver.newton_jacobian",
                             f"must be 'reuse' or 'fresh', got {v['solver.newton_jacobian']!r}")
    return v
