"""The rotor's parameter schema: every key under [rotor], [flight] and [solver], declared
once (type, unit, default, range, meaning), with the cross-key rules and `validate`.

The rotor owns these keys. The master composes its scenario schema from them
(helicosim/scenario.py) and validates a scenario with `validate` before any FMU is built;
the rotor FMU declares one FMI parameter per key (name = dotted key, start = `Key.start`)
and runs the same `validate` on what its host set. "Not given" is None in Python and
"not set" through FMI: the slave passes only the parameters its host set, so derived
defaults (km from km1 and km2, the hinge chain offsets, ...) are derived in both places.
Lists travel through FMI as comma-separated Strings, tables as JSON Strings.
"""
from __future__ import annotations

import math

from .fmi import InputError, contract, schema

Key, coerce, fill_defaults = schema.Key, schema.coerce, schema.fill_defaults
at_least, between, nonnegative, positive = schema.at_least, schema.between, schema.nonnegative, schema.positive
unique_items = schema.unique_items

SOURCE = "rotor parameter"   # the `file` of an InputError raised without a caller's err()
ROOT_DOFS = ("flap", "lag", "pitch")
SECTION_FIELDS = (
    ("r", "m", "radial station from the shaft axis"),
    ("mass_per_length", "kg/m", "mass per length"), ("EI_flap", "N m^2", "flap stiffness"),
    ("EI_lag", "N m^2", "lag stiffness"), ("GJ", "N m^2", "torsional stiffness"),
    ("EA", "N", "axial stiffness"), ("km", "m", "polar mass radius of gyration"),
    ("km1", "m", "flapwise mass radius of gyration"),
    ("km2", "m", "chordwise mass radius of gyration"),
    ("ka", "m", "area radius of gyration"), ("cg_offset", "m", "c.g. offset"),
    ("cg_offset_normal", "m", "c.g. offset, normal"), ("tc_offset", "m", "tension-centre offset"),
    ("tc_offset_normal", "m", "tension-centre offset, normal"), ("chord", "m", "chord"),
    ("twist", "rad", "built-in twist at the station"))


def _default_harmonics(values):
    # N >= 2 N_b + 1 keeps the N_b/rev hub loads and the (N_b +- 1)/rev blade harmonics
    # that feed them; at least 7 so one- and two-bladed rotors still resolve 3/rev.
    return min(max(2 * values["rotor.blades"] + 1, 7), contract.H_MAX)


# Mass radii of gyration: any two of km1, km2, km, or km alone (thin section: km1 = 0).
# km1 and km2 are derived before km (key order), from what was given.
def _default_km1(v):
    km, km2 = v.get("rotor.blade.km"), v.get("rotor.blade.km2")
    if km is not None and km2 is not None:
        return math.sqrt(max(km * km - km2 * km2, 0.0))
    return 0.0


def _default_km2(v):
    km, km1 = v.get("rotor.blade.km"), v["rotor.blade.km1"]
    if km is not None:
        return math.sqrt(max(km * km - km1 * km1, 0.0))
    return 0.0


def _default_km(v):
    km1, km2 = v["rotor.blade.km1"], v["rotor.blade.km2"]
    return math.sqrt(km1 * km1 + km2 * km2)


# AS350-class defaults. Sources: Eurocopter AS350 B2 data (R = 5.345 m, 3 blades,
# Omega = 386 rpm = 40.42 rad/s as in the paper's examples, chord 0.35 m); blade mass
# about 33.9 kg over 4.68 m -> 7.2 kg/m; twist about -12 deg over the span -> -0.2 rad
# per unit r/R; NACA 0012-like section: lift slope 5.73/rad, cd0 0.01. The stiffnesses'
# FMU start values are the shipped elastic blade's (scenarios/hover.toml).
# The rotor FMU alone (a host that sets none of them) flies the shipped hover
# (scenarios/hover-rigid.toml: the paper's section 5 (1) controls at theta_.75); every other
# default already is that scenario's. Scenarios keep the key defaults (every shipped scenario
# states these four keys).
HOVER = {"flight.theta0": 0.15, "flight.theta1c": 0.2384e-2, "flight.theta1s": -0.3316e-2,
         "flight.theta0_station": 0.75}

KEYS: tuple[Key, ...] = (
    # [rotor]
    Key("rotor.blades", "integer", "", 3, "number of blades N_b",
        check=between(1, contract.MAX_BLADES)),
    Key("rotor.radius", "real", "m", 5.345, "rotor radius R", check=positive),
    Key("rotor.omega", "real", "rad/s", 40.42, "rotor speed Omega (> 0 for `cosim run`)",
        check=nonnegative),
    Key("rotor.root_cutout", "real", "m", lambda v: 0.2 * v["rotor.radius"],
        "radius where the aerodynamic span starts (from the shaft axis; aerodynamics only)",
        check=nonnegative, default_doc="0.2 R (1.069)"),
    # [rotor.root]
    Key("rotor.root.hinge_offset", "real", "m", 0.2, "flap hinge offset e from the shaft axis",
        check=nonnegative),
    Key("rotor.root.locked", "string-list", "", ("lag", "pitch"),
        "root DOFs held fixed, drawn from `flap`, `lag`, `pitch`",
        choices=ROOT_DOFS, check=unique_items),
    Key("rotor.root.flap_stiffness", "real", "N m/rad", 0.0, "flap hinge spring", check=nonnegative),
    Key("rotor.root.lag_stiffness", "real", "N m/rad", 0.0, "lag hinge spring", check=nonnegative),
    Key("rotor.root.pitch_stiffness", "real", "N m/rad", 0.0,
        "pitch bearing spring (control-system stiffness)", check=nonnegative),
    Key("rotor.root.flap_damping", "real", "N m s/rad", 0.0, "flap hinge damper", check=nonnegative),
    Key("rotor.root.lag_damping", "real", "N m s/rad", 0.0, "lag damper", check=nonnegative),
    Key("rotor.root.pitch_damping", "real", "N m s/rad", 0.0, "pitch bearing damper",
        check=nonnegative),
    # [rotor.blade]
    Key("rotor.blade.model", "string", "", "rigid", "blade structural model",
        choices=("rigid", "elastic")),
    Key("rotor.blade.chord", "real", "m", 0.35, "blade chord c", check=positive),
    Key("rotor.blade.twist", "real", "rad", -0.2,
        "linear twist theta_tw per unit r/R: theta = theta0 + theta_tw (r/R - theta0_station) + cyclic"),
    Key("rotor.blade.lift_slope", "real", "1/rad", 5.73, "section lift-curve slope a",
        check=nonnegative),
    Key("rotor.blade.cd0", "real", "", 0.01, "section profile drag coefficient", check=nonnegative),
    Key("rotor.blade.mass_per_length", "real", "kg/m", 7.2, "blade mass per unit length m",
        check=positive),
    # elastic blade (docs/elastic-blade.md)
    Key("rotor.blade.elements", "integer", "", 8, "finite elements per blade (elastic)",
        check=between(1, 64)),
    Key("rotor.blade.gauss_points", "integer", "", 5, "structural Gauss points per element",
        check=between(2, 10)),
    Key("rotor.blade.aero_points", "integer", "", 6, "aerodynamic Gauss points per element",
        check=between(1, 40)),
    Key("rotor.blade.modes", "integer", "", 0,
        "0: full finite-element blade; n > 0: reduced to n vacuum modes (generalized coordinates)",
        check=between(0, 200)),
    Key("rotor.blade.EI_flap", "real", "N m^2", None, "flapwise bending stiffness (elastic: required "
        "unless every section row gives it)", check=positive, fmu_start=2.5e4),
    Key("rotor.blade.EI_lag", "real", "N m^2", None, "chordwise bending stiffness", check=positive,
        fmu_start=4.0e5),
    Key("rotor.blade.GJ", "real", "N m^2", None, "torsional stiffness", check=positive,
        fmu_start=2.5e4),
    Key("rotor.blade.EA", "real", "N", None, "axial stiffness", check=positive, fmu_start=1.0e8),
    Key("rotor.blade.km1", "real", "m", _default_km1, "flapwise principal mass radius of gyration",
        check=nonnegative, default_doc="0.0 (sqrt(km^2 - km2^2) when km and km2 are given)"),
    Key("rotor.blade.km2", "real", "m", _default_km2, "chordwise principal mass radius of gyration",
        check=nonnegative, default_doc="0.0 (sqrt(km^2 - km1^2) when km is given)"),
    Key("rotor.blade.km", "real", "m", _default_km, "polar mass radius of gyration about the c.g. "
        "(given alone it means km2 = km, km1 = 0)", check=nonnegative,
        default_doc="sqrt(km1^2 + km2^2)"),
    Key("rotor.blade.ka", "real", "m", lambda v: v["rotor.blade.km"],
        "polar radius of gyration of the modulus-weighted area", check=nonnegative,
        default_doc="km"),
    Key("rotor.blade.cg_offset", "real", "m", 0.0,
        "c.g. offset from the elastic axis, chordwise (+ toward the leading edge)"),
    Key("rotor.blade.cg_offset_normal", "real", "m", 0.0, "c.g. offset, normal to the chord (+ up)"),
    Key("rotor.blade.tc_offset", "real", "m", 0.0, "tension-centre offset, chordwise"),
    Key("rotor.blade.tc_offset_normal", "real", "m", 0.0, "tension-centre offset, normal"),
    Key("rotor.blade.sections", "tables", "", None,
        "`[[rotor.blade.sections]]` rows: `r` (m from the shaft axis, increasing) and any of the "
        "section properties (a property a row omits comes from the uniform key if given); linear "
        "interpolation, constant outside",
        fields=tuple(Key(f, "real", u, None, d) for f, u, d in SECTION_FIELDS)),
    Key("rotor.root.lag_hinge_offset", "real", "m", lambda v: v["rotor.root.hinge_offset"],
        "lag hinge position from the shaft axis", check=nonnegative, default_doc="the flap hinge's"),
    Key("rotor.root.pitch_bearing_offset", "real", "m", lambda v: v["rotor.root.lag_hinge_offset"],
        "pitch bearing position", check=nonnegative, default_doc="the lag hinge's"),
    Key("rotor.root.attachment_offset", "real", "m", lambda v: v["rotor.root.pitch_bearing_offset"],
        "blade attachment, start of the elastic blade", check=nonnegative,
        default_doc="the pitch bearing's"),
    Key("rotor.root.precone", "real", "rad", 0.0, "precone (flap sense)"),
    Key("rotor.root.presweep", "real", "rad", 0.0, "presweep (+ toward the leading edge)"),
    # [flight]
    Key("flight.theta0", "real", "rad", 0.0, "collective pitch (at r/R = `theta0_station`)",
        fmu_start=HOVER["flight.theta0"]),
    Key("flight.theta1c", "real", "rad", 0.0, "lateral cyclic (cos psi coefficient of pitch)",
        fmu_start=HOVER["flight.theta1c"]),
    Key("flight.theta1s", "real", "rad", 0.0, "longitudinal cyclic (sin psi coefficient of pitch)",
        fmu_start=HOVER["flight.theta1s"]),
    Key("flight.speed", "real", "m/s", 0.0, "flight speed V_F", check=nonnegative),
    Key("flight.shaft_tilt", "real", "rad", 0.0, "shaft tilt alpha_F, positive tilts the disk forward"),
    Key("flight.density", "real", "kg/m^3", 1.225, "air density rho (0 = vacuum)", check=nonnegative),
    Key("flight.theta0_station", "real", "", 0.0,
        "r/R at which theta0 applies (0: the axis, as in Johnson; 0.75: theta_.75)",
        check=between(0.0, 1.0), fmu_start=HOVER["flight.theta0_station"]),
    Key("flight.inflow.model", "string", "", "uniform", "induced inflow model",
        choices=("fixed", "uniform", "drees")),
    Key("flight.inflow.ratio", "real", "", 0.0, "induced inflow ratio lambda_i for `fixed`"),
    # [solver]
    Key("solver.harmonics", "integer", "", _default_harmonics,
        f"harmonics N of the periodic exchange; 2 N_b + 1 <= N <= {contract.H_MAX}",
        check=between(1, contract.H_MAX), default_doc="max(2 N_b + 1, 7), at most 16"),
    Key("solver.steps_per_rev", "integer", "", 64,
        "azimuth steps per revolution (rotor quadrature, MCAP samples); > 2 N", check=at_least(1)),
    Key("solver.newton_tolerance", "real", "", 1e-10,
        "rotor periodic Newton (quasi-linearization) tolerance", check=positive),
    Key("solver.newton_max_iterations", "integer", "", 25, "rotor periodic Newton iteration limit",
        check=at_least(1)),
    Key("solver.newton_jacobian", "string", "", "reuse",
        "rotor periodic Newton matrix. `reuse`: keep the last linearization for chord steps while "
        "each cuts the residual below 0.3 of the last, also across coupling iterations (the converged "
        "answer is the same); `fresh`: relinearize at every iteration (pure Newton, quadratic convergence)",
        choices=("reuse", "fresh")),
    Key("solver.rho_inf", "real", "", 0.9,
        "transient mode: spectral radius at infinite frequency of the blades' generalized-alpha march "
        "(1: no numerical damping; lower damps the steps' high frequencies: 0.3 makes the explicit "
        "coupling of elastic blades stable, docs/interface-inertia.md)", check=between(0.0, 1.0)),
    Key("solver.quasi_static", "string", "", "none",
        "transient mode: blade DOFs marched without their relative-acceleration inertia. `axial`: the "
        "elastic blade's extension DOFs (their modes lie far above a coupling step's band; "
        "docs/interface-inertia.md); `none`: the full model. The periodic mode ignores it",
        choices=("none", "axial")),
)
BY_NAME: dict[str, Key] = {k.path: k for k in KEYS}


# --------------------------------------------------------------------------- cross-key rules

def _rule_hinge(v, err):
    if v["rotor.root.hinge_offset"] >= v["rotor.radius"]:
        err("rotor.root.hinge_offset", "must be less than rotor.radius "
            f"({v['rotor.root.hinge_offset']} >= {v['rotor.radius']})")


def _rule_cutout(v, err):
    if v["rotor.root_cutout"] >= v["rotor.radius"]:
        err("rotor.root_cutout", "must be less than rotor.radius "
            f"({v['rotor.root_cutout']} >= {v['rotor.radius']})")


def _rule_steps(v, err):
    if v["solver.steps_per_rev"] <= 2 * v["solver.harmonics"]:
        err("solver.steps_per_rev", f"must be > 2*solver.harmonics = {2 * v['solver.harmonics']}"
            f" (got {v['solver.steps_per_rev']})")


def _rule_rigid_blade_locks(v, err):
    # the rigid blade has only the flap DOF
    if v["rotor.blade.model"] == "rigid":
        missing = [q for q in ("lag", "pitch") if q not in v["rotor.root.locked"]]
        if missing:
            err("rotor.root.locked", f"the rigid blade model needs lag and pitch locked (add {missing})")


def _rule_gyration(v, err):
    km, km1, km2 = v["rotor.blade.km"], v["rotor.blade.km1"], v["rotor.blade.km2"]
    if abs(km * km - km1 * km1 - km2 * km2) > 1e-9 * max(km * km, 1e-30):
        err("rotor.blade.km", f"km^2 must equal km1^2 + km2^2 (km = {km}, km1 = {km1}, km2 = {km2})")


def _rule_elastic_blade(v, err):
    """The finite-element blade's description (sections, hinge chain) is built here, so a bad
    elastic blade is reported before any FMU is built."""
    if v["rotor.blade.model"] != "elastic":
        return
    from .blade.config import root_from_params, sections_from_params
    try:
        root_from_params(v)
        sections_from_params(v)
    except InputError as exc:
        err(exc.key, exc.message)


RULES = (_rule_hinge, _rule_cutout, _rule_steps, _rule_rigid_blade_locks, _rule_gyration,
         _rule_elastic_blade)


def _raise(key, message):
    raise InputError(SOURCE, key, message)


def validate(values: dict, err=None, rotating: bool = True) -> dict:
    """Check a (partial) rotor parameter dict and complete it with the defaults.

    Keys absent or None are "not given" and take their default (constant or derived);
    values may be Python values or their FMI encoding (comma-separated lists, JSON
    tables). Returns every key of KEYS, in key order, lists as tuples, tables as tuples
    of dicts (None: no table). Problems call `err(key, message)`, which must raise
    (default: InputError("rotor parameter", key, message)).
    """
    err = err or _raise
    given = {}
    for name, value in values.items():
        key = BY_NAME.get(name)
        if key is None:
            err(name, "unknown rotor parameter")
        if value is not None:
            value = coerce(key, value, err)
        if value is not None:
            given[name] = value
    out = fill_defaults(KEYS, given, err)
    if rotating and not out["rotor.omega"] > 0:
        err("rotor.omega", f"must be > 0 (got {out['rotor.omega']})")
    for rule in RULES:
        rule(out, err)
    return out


def defaults() -> dict:
    """The keys with a constant default, at that default (Python values): a parameter dict
    in which everything derived or optional is left "not given"."""
    return {k.path: k.default for k in KEYS if k.default is not None and not callable(k.default)}


def start_values() -> dict:
    """The rotor FMU's start value of every parameter (FMI-encoded): the defaults, derived
    ones derived from the others' defaults, and `fmu_start` where a key has no default."""
    v = validate({})
    out = {k.path: schema.encode(k.fmu_start if k.fmu_start is not None else v[k.path]) for k in KEYS}
    return {name: "" if value is None else value for name, value in out.items()}  # no table: ""
