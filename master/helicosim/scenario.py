"""Scenario files: TOML loading, `--set` overrides and validation against a declarative schema.

Every scenario key of the contract (issue 2, section 5) plus the master's own `[solver]`
keys is declared once in `SCHEMA` as a `Key` (type, unit, default, check, one-line doc).
Validation, default filling, the rotor-FMU parameter map and the Markdown key reference
(`key_reference_markdown`, used for README.md) are all derived from that table, so
adding a key (e.g. issue 3's section tables) is one `Key(...)` line.

Paths given in a scenario file are relative to the scenario file's folder; paths given
with `--set` are relative to the current directory (like any command-line path); the
default MCAP path `results/<scenario stem>.mcap` is relative to the current directory.
"""

from __future__ import annotations

import json
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from .errors import InputError

MAX_BLADES = 8  # blade output slots of the rotor FMU (README.md ("FMU variables"))
H_MAX = 16  # harmonic slots of the periodic exchange (README.md ("FMU variables"))

SET_SOURCE = "--set"

# Top-level names that make a TOML file a scenario (used by `cosim modes` to tell a
# scenario from an airframe file).
SCENARIO_TOP_LEVEL = ("configuration", "rotor", "flight", "fuselage", "coupling", "output", "solver")


# --------------------------------------------------------------------------- key types

@dataclass(frozen=True)
class Key:
    """One scenario key.

    kind: "real" | "integer" | "string" | "boolean" | "string-list" | "path" | "tables"
    default: a value, None (no default: optional), or a callable(values) -> value for
        defaults derived from other keys (evaluated after the explicit keys are known).
    check: callable(value) -> problem text or None (per-key checks; cross-key rules are
        in `RULES`).
    choices: allowed values (strings, or items of a string-list).
    fields: for kind "tables" (arrays of tables such as issue 3's
        `[[rotor.blade.sections]]`): the per-entry keys, paths relative to the entry.
    """

    path: str
    kind: str
    unit: str
    default: Any
    doc: str
    check: Callable[[Any], str | None] | None = None
    choices: tuple[str, ...] | None = None
    fields: tuple["Key", ...] = ()
    default_doc: str | None = None  # how the default is shown in the reference

    @property
    def section(self) -> str:
        return self.path.rsplit(".", 1)[0] if "." in self.path else ""


def positive(v):
    return None if v > 0 else "must be > 0"


def nonnegative(v):
    return None if v >= 0 else "must be >= 0"


def at_least(n):
    def check(v):
        return None if v >= n else f"must be >= {n}"

    return check


def between(lo, hi, lo_open=False, hi_open=False):
    def check(v):
        ok_lo = v > lo if lo_open else v >= lo
        ok_hi = v < hi if hi_open else v <= hi
        if ok_lo and ok_hi:
            return None
        return f"must be in {'(' if lo_open else '['}{lo}, {hi}{')' if hi_open else ']'}"

    return check


def unique_items(v):
    return None if len(set(v)) == len(v) else "items must not repeat"


def _default_harmonics(values):
    # N >= 2 N_b + 1 keeps the N_b/rev hub loads and the (N_b +- 1)/rev blade harmonics
    # that feed them; at least 7 so one- and two-bladed rotors still resolve 3/rev.
    return min(max(2 * values["rotor.blades"] + 1, 7), H_MAX)


# AS350-class defaults. Sources: Eurocopter AS350 B2 data (R = 5.345 m, 3 blades,
# Omega = 386 rpm = 40.42 rad/s as in the paper's examples, chord 0.35 m); blade mass
# about 33.9 kg over 4.68 m -> 7.2 kg/m (issue 3); twist about -12 deg over the span
# -> -0.2 rad per unit r/R; NACA 0012-like section: lift slope 5.73/rad, cd0 0.01.
SCHEMA: tuple[Key, ...] = (
    Key("configuration", "string", "", "coupled",
        "`coupled`: rotor FMU + fuselage FMU; `rigid-hub`: rotor alone, junction held still",
        choices=("coupled", "rigid-hub")),
    # [rotor]
    Key("rotor.blades", "integer", "", 3, "number of blades N_b", check=between(1, MAX_BLADES)),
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
        choices=("flap", "lag", "pitch"), check=unique_items, default_doc='["lag", "pitch"]'),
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
    # elastic blade (issue 3; docs: Elastic blades)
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
        "unless every section row gives it)", check=positive),
    Key("rotor.blade.EI_lag", "real", "N m^2", None, "chordwise bending stiffness", check=positive),
    Key("rotor.blade.GJ", "real", "N m^2", None, "torsional stiffness", check=positive),
    Key("rotor.blade.EA", "real", "N", None, "axial stiffness", check=positive),
    Key("rotor.blade.km", "real", "m", None, "polar mass radius of gyration about the c.g. "
        "(default: sqrt(km1^2 + km2^2); given alone it means km2 = km, km1 = 0)", check=nonnegative),
    Key("rotor.blade.km1", "real", "m", 0.0, "flapwise principal mass radius of gyration",
        check=nonnegative),
    Key("rotor.blade.km2", "real", "m", 0.0, "chordwise principal mass radius of gyration",
        check=nonnegative),
    Key("rotor.blade.ka", "real", "m", None,
        "polar radius of gyration of the modulus-weighted area (default: km)", check=nonnegative),
    Key("rotor.blade.cg_offset", "real", "m", 0.0,
        "c.g. offset from the elastic axis, chordwise (+ toward the leading edge)"),
    Key("rotor.blade.cg_offset_normal", "real", "m", 0.0, "c.g. offset, normal to the chord (+ up)"),
    Key("rotor.blade.tc_offset", "real", "m", 0.0, "tension-centre offset, chordwise"),
    Key("rotor.blade.tc_offset_normal", "real", "m", 0.0, "tension-centre offset, normal"),
    Key("rotor.blade.sections", "tables", "", None,
        "`[[rotor.blade.sections]]` rows: `r` (m from the shaft axis, increasing) and any of the "
        "section properties; linear interpolation, constant outside",
        fields=tuple(Key(f, "real", u, None, d) for f, u, d in (
            ("r", "m", "radial station from the shaft axis"),
            ("mass_per_length", "kg/m", "mass per length"), ("EI_flap", "N m^2", "flap stiffness"),
            ("EI_lag", "N m^2", "lag stiffness"), ("GJ", "N m^2", "torsional stiffness"),
            ("EA", "N", "axial stiffness"), ("km", "m", "polar mass radius of gyration"),
            ("km1", "m", "flapwise mass radius of gyration"),
            ("km2", "m", "chordwise mass radius of gyration"),
            ("ka", "m", "area radius of gyration"), ("cg_offset", "m", "c.g. offset"),
            ("cg_offset_normal", "m", "c.g. offset, normal"), ("tc_offset", "m", "tension-centre offset"),
            ("tc_offset_normal", "m", "tension-centre offset, normal"), ("chord", "m", "chord"),
            ("twist", "rad", "built-in twist at the station")))),
    Key("rotor.root.lag_hinge_offset", "real", "m", None,
        "lag hinge position from the shaft axis (default: at the flap hinge)", check=nonnegative),
    Key("rotor.root.pitch_bearing_offset", "real", "m", None,
        "pitch bearing position (default: at the lag hinge)", check=nonnegative),
    Key("rotor.root.attachment_offset", "real", "m", None,
        "blade attachment, start of the elastic blade (default: at the pitch bearing)",
        check=nonnegative),
    Key("rotor.root.precone", "real", "rad", 0.0, "precone (flap sense)"),
    Key("rotor.root.presweep", "real", "rad", 0.0, "presweep (+ toward the leading edge)"),
    # [flight]
    Key("flight.theta0", "real", "rad", 0.0, "collective pitch (at r/R = `theta0_station`)"),
    Key("flight.theta1c", "real", "rad", 0.0, "lateral cyclic (cos psi coefficient of pitch)"),
    Key("flight.theta1s", "real", "rad", 0.0, "longitudinal cyclic (sin psi coefficient of pitch)"),
    Key("flight.speed", "real", "m/s", 0.0, "flight speed V_F", check=nonnegative),
    Key("flight.shaft_tilt", "real", "rad", 0.0, "shaft tilt alpha_F, positive tilts the disk forward"),
    Key("flight.density", "real", "kg/m^3", 1.225, "air density rho (0 = vacuum)", check=nonnegative),
    Key("flight.theta0_station", "real", "", 0.0,
        "r/R at which theta0 applies (0: the axis, as in Johnson; 0.75: theta_.75)",
        check=between(0.0, 1.0)),
    Key("flight.inflow.model", "string", "", "uniform", "induced inflow model",
        choices=("fixed", "uniform", "drees")),
    Key("flight.inflow.ratio", "real", "", 0.0, "induced inflow ratio lambda_i for `fixed`"),
    # [fuselage]
    Key("fuselage.airframe", "path", "", None,
        "airframe TOML to build a fuselage FMU from (relative to the scenario)"),
    Key("fuselage.fmu", "path", "", None,
        "any fuselage FMU that meets the junction contract (relative to the scenario)"),
    # [coupling]
    Key("coupling.tolerance", "real", "", 1e-6,
        "convergence: ||x_new - x_old|| / max(||x_new||, 1e-12) of the junction coefficients",
        check=positive),
    Key("coupling.max_iterations", "integer", "", 30, "partition iterations before giving up (exit 3)",
        check=at_least(1)),
    Key("coupling.acceleration", "string", "", "aitken", "coupling acceleration",
        choices=("none", "constant", "aitken", "iqn-ils")),
    Key("coupling.relaxation", "real", "", 0.5,
        "relaxation factor of `constant`; initial factor of `aitken`",
        check=between(0.0, 2.0, lo_open=True, hi_open=True)),
    Key("coupling.filter", "string", "", "blade-passage",
        "`blade-passage`: keep only the mean and multiples of N_b per rev in the exchanged "
        "junction motion and hub loads (exact for identical blades); `none`: keep all harmonics",
        choices=("blade-passage", "none")),
    # [output]
    Key("output.mcap", "path", "", None, "MCAP log (relative to the scenario)",
        default_doc="results/<scenario stem>.mcap (relative to the current directory)"),
    Key("output.summary", "path", "", None, "summary JSON (relative to the scenario); none if unset"),
    # [solver]
    Key("solver.harmonics", "integer", "", _default_harmonics,
        "harmonics N of the periodic exchange; 2 N_b + 1 <= N <= 16",
        check=between(1, H_MAX), default_doc="max(2 N_b + 1, 7), at most 16"),
    Key("solver.steps_per_rev", "integer", "", 64,
        "azimuth steps per revolution (rotor quadrature, MCAP samples); > 2 N", check=at_least(1)),
    Key("solver.newton_tolerance", "real", "", 1e-10,
        "rotor periodic Newton (quasi-linearization) tolerance", check=positive),
    Key("solver.newton_max_iterations", "integer", "", 25, "rotor periodic Newton iteration limit",
        check=at_least(1)),
    Key("solver.newton_jacobian", "string", "", "reuse",
        "rotor periodic Newton matrix. `reuse`: keep the last linearization for chord steps while "
        "each cuts the residual below 0.3 of the last, also across coupling iterations (the converged answer "
        "is the same); `fresh`: relinearize at every iteration (pure Newton, quadratic convergence)",
        choices=("reuse", "fresh")),
)

KEYS: dict[str, Key] = {k.path: k for k in SCHEMA}
TABLES: set[str] = set()  # every table that holds a key, e.g. "rotor", "rotor.root"
for _k in SCHEMA:
    _parts = _k.path.split(".")
    for _i in range(1, len(_parts)):
        TABLES.add(".".join(_parts[:_i]))

PATH_KEYS = tuple(k.path for k in SCHEMA if k.kind == "path")


# --------------------------------------------------------------------------- cross-key rules

def _rule_hinge(values, err):
    if values["rotor.root.hinge_offset"] >= values["rotor.radius"]:
        err("rotor.root.hinge_offset", "must be less than rotor.radius "
            f"({values['rotor.root.hinge_offset']} >= {values['rotor.radius']})")


def _rule_cutout(values, err):
    if values["rotor.root_cutout"] >= values["rotor.radius"]:
        err("rotor.root_cutout", "must be less than rotor.radius "
            f"({values['rotor.root_cutout']} >= {values['rotor.radius']})")


def _rule_harmonics(values, err):
    n, nb = values["solver.harmonics"], values["rotor.blades"]
    if n < 2 * nb + 1:
        err("solver.harmonics", f"must be >= 2*rotor.blades+1 = {2 * nb + 1} (got {n}); "
            f"at most {H_MAX} harmonics exist, so at most {(H_MAX - 1) // 2} blades")


def _rule_steps(values, err):
    if values["solver.steps_per_rev"] <= 2 * values["solver.harmonics"]:
        err("solver.steps_per_rev", f"must be > 2*solver.harmonics = {2 * values['solver.harmonics']}"
            f" (got {values['solver.steps_per_rev']})")


def _rule_rigid_blade_locks(values, err):
    # Issue 2: the rigid blade has only the flap DOF. Delete this rule (or narrow it to
    # model == "rigid") when the elastic blade frees lag and pitch.
    if values["rotor.blade.model"] == "rigid":
        missing = [q for q in ("lag", "pitch") if q not in values["rotor.root.locked"]]
        if missing:
            err("rotor.root.locked", f"the rigid blade model needs lag and pitch locked (add {missing})")


def _rule_fuselage(values, err, purpose):
    if purpose != "run":
        return
    a, f = values["fuselage.airframe"], values["fuselage.fmu"]
    if values["configuration"] == "coupled":
        if a is None and f is None:
            err("fuselage", "configuration 'coupled' needs fuselage.airframe or fuselage.fmu")
        if a is not None and f is not None:
            err("fuselage", "give fuselage.airframe or fuselage.fmu, not both")


def _rule_omega_run(values, err, purpose):
    if purpose == "run" and not values["rotor.omega"] > 0:
        err("rotor.omega", "must be > 0 for cosim run")


RULES: list[Callable] = [_rule_hinge, _rule_cutout, _rule_harmonics, _rule_steps,
                         _rule_rigid_blade_locks]
PURPOSE_RULES: list[Callable] = [_rule_fuselage, _rule_omega_run]


# --------------------------------------------------------------------------- data object

@dataclass
class Scenario:
    """A validated scenario: `values` holds every schema key (dotted path -> value),
    default-filled; path keys are absolute `Path`s or None. `explicit` lists the keys
    given in the file or by `--set`."""

    path: Path
    text: str
    values: dict[str, Any]
    explicit: set[str] = field(default_factory=set)
    overrides: list[str] = field(default_factory=list)

    def __getitem__(self, key: str):
        return self.values[key]

    @property
    def configuration(self) -> str:
        return self.values["configuration"]

    @property
    def stem(self) -> str:
        return self.path.stem

    def section(self, *prefixes: str) -> dict[str, Any]:
        """The keys under the given top-level tables, e.g. section("rotor", "flight")."""
        return {k: v for k, v in self.values.items()
                if k.split(".", 1)[0] in prefixes}


# --------------------------------------------------------------------------- loading

def _type_name(v) -> str:
    if isinstance(v, bool):
        return "boolean"
    if isinstance(v, int):
        return "integer"
    if isinstance(v, float):
        return "real"
    if isinstance(v, str):
        return "string"
    if isinstance(v, list):
        return "array"
    if isinstance(v, dict):
        return "table"
    return type(v).__name__


def _coerce(key: Key, v, err, where: str):
    """Type-check one value; return it in canonical form (float for reals, tuple for lists)."""
    kind = key.kind
    if kind == "real":
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            err(where, f"must be a number, got {_type_name(v)} {v!r}")
        v = float(v)
        if not math.isfinite(v):
            err(where, f"must be finite, got {v}")
    elif kind == "integer":
        if isinstance(v, float) and math.isfinite(v) and v.is_integer():
            v = int(v)
        if isinstance(v, bool) or not isinstance(v, int):
            err(where, f"must be an integer, got {_type_name(v)} {v!r}")
    elif kind == "boolean":
        if not isinstance(v, bool):
            err(where, f"must be true or false, got {_type_name(v)} {v!r}")
    elif kind in ("string", "path"):
        if not isinstance(v, str):
            err(where, f"must be a string, got {_type_name(v)} {v!r}")
        if kind == "string" and key.choices and v not in key.choices:
            err(where, f"must be one of {', '.join(map(repr, key.choices))}, got {v!r}")
        if kind == "path" and not v:
            err(where, "must not be empty")
    elif kind == "string-list":
        if isinstance(v, str):  # a comma-separated string is accepted (as the FMU receives it)
            v = [s.strip() for s in v.split(",") if s.strip()]
        if not isinstance(v, list) or not all(isinstance(s, str) for s in v):
            err(where, f"must be an array of strings, got {_type_name(v)} {v!r}")
        if key.choices:
            bad = [s for s in v if s not in key.choices]
            if bad:
                err(where, f"items must be drawn from {', '.join(map(repr, key.choices))}, got {bad}")
        v = tuple(v)
    elif kind == "tables":
        if not isinstance(v, list) or not all(isinstance(t, dict) for t in v):
            err(where, f"must be an array of tables, got {_type_name(v)}")
        sub = {f.path: f for f in key.fields}
        out = []
        for i, entry in enumerate(v):
            row = {}
            for name, item in entry.items():
                if name not in sub:
                    err(f"{where}[{i}].{name}", "unknown key")
                row[name] = _coerce(sub[name], item, err, f"{where}[{i}].{name}")
            for f in key.fields:
                if f.path not in row:
                    if f.default is None:
                        err(f"{where}[{i}]", f"missing key {f.path!r}")
                    row[f.path] = f.default
            out.append(row)
        v = tuple(out)
    else:  # pragma: no cover - schema error
        raise ValueError(f"unknown key kind {kind!r}")
    if key.check is not None and kind != "tables":
        problem = key.check(v)
        if problem:
            err(where, f"{problem}, got {list(v) if isinstance(v, tuple) else v!r}")
    return v


def _flatten(tree: dict, prefix: str, out: dict, err_file):
    """Flatten nested tables into dotted keys; arrays of tables stay as values."""
    for name, v in tree.items():
        path = f"{prefix}.{name}" if prefix else name
        if isinstance(v, dict) and path not in KEYS:
            if path not in TABLES:
                raise InputError(err_file(path), path, "unknown table")
            _flatten(v, path, out, err_file)
        else:
            out[path] = v


def parse_set(item: str) -> tuple[str, Any]:
    """Parse one `--set KEY=VALUE`; VALUE is a TOML value, falling back to a string."""
    if "=" not in item:
        raise InputError(SET_SOURCE, item, "expected KEY=VALUE")
    key, raw = item.split("=", 1)
    key, raw = key.strip(), raw.strip()
    if not key:
        raise InputError(SET_SOURCE, item, "expected KEY=VALUE")
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    return key, value


def _toml_error(path, exc: tomllib.TOMLDecodeError) -> InputError:
    msg = str(exc)
    m = re.search(r"\(at line (\d+), column (\d+)\)", msg)
    where = f"line {m.group(1)}" if m else None
    text = re.sub(r"\s*\(at line \d+, column \d+\)", "", msg) or "malformed TOML"
    if m:
        text = f"malformed TOML: {text} (column {m.group(2)})"
    else:
        text = f"malformed TOML: {text}"
    return InputError(path, where, text)


def read_toml(path: Path) -> tuple[str, dict]:
    """Read a TOML file; missing/unreadable/malformed files raise InputError."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(path, None, "file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(path, None, f"cannot read file ({exc.__class__.__name__}: {exc})") from None
    try:
        return text, tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise _toml_error(path, exc) from None


def load_scenario(path, overrides: list[str] | tuple[str, ...] = (), purpose: str = "run",
                  cwd: Path | None = None) -> Scenario:
    """Load, override (`--set`), validate and default-fill a scenario.

    purpose: "run" (omega > 0, coupled needs a fuselage) or "modes" (omega >= 0,
    fuselage not needed). Raises InputError naming the file (or "--set") and key.
    """
    path = Path(path)
    cwd = Path.cwd() if cwd is None else Path(cwd)
    text, tree = read_toml(path)
    scenario_file = str(path)
    origin: dict[str, str] = {}

    def source(key: str) -> str:
        # a key (or its table) set by --set is reported as coming from --set
        for k, src in origin.items():
            if key == k or key.startswith(k + ".") or k.startswith(key + "."):
                return src
        return scenario_file

    def err(key, message):
        base = key.split("[", 1)[0]
        raise InputError(source(base), key, message)

    flat: dict[str, Any] = {}
    _flatten(tree, "", flat, lambda p: scenario_file)
    for item in overrides:
        key, value = parse_set(item)
        if key not in KEYS:
            raise InputError(SET_SOURCE, key, "unknown key" + (" (a table; set one of its keys)"
                                                                 if key in TABLES else ""))
        flat[key] = value
        origin[key] = SET_SOURCE

    for key in flat:
        if key not in KEYS:
            err(key, "unknown key")

    values: dict[str, Any] = {}
    for key, v in flat.items():
        values[key] = _coerce(KEYS[key], v, err, key)
    explicit = set(values)

    # defaults: constants first, then derived (callable) defaults in schema order
    for k in SCHEMA:
        if k.path not in values and not callable(k.default):
            values[k.path] = tuple(k.default) if isinstance(k.default, (list, tuple)) else k.default
    for k in SCHEMA:
        if k.path not in values:
            v = k.default(values)
            values[k.path] = _coerce(k, v, err, k.path)

    # paths: file keys relative to the scenario folder, --set ones to the cwd
    for key in PATH_KEYS:
        v = values[key]
        if v is not None:
            base = cwd if origin.get(key) == SET_SOURCE else path.parent
            values[key] = (base / Path(v).expanduser()).resolve() if not Path(v).is_absolute() \
                else Path(v)
    if values["output.mcap"] is None:
        values["output.mcap"] = (cwd / "results" / f"{path.stem}.mcap").resolve()

    values = {k.path: values[k.path] for k in SCHEMA}  # schema order
    for rule in RULES:
        rule(values, err)
    for rule in PURPOSE_RULES:
        rule(values, err, purpose)

    if purpose == "run":
        uses_fuselage = values["configuration"] == "coupled"
        for key in ("fuselage.airframe", "fuselage.fmu"):
            p = values[key]
            if p is not None and uses_fuselage and not p.is_file():
                err(key, f"file not found: {p}")

    return Scenario(path=path, text=text, values=values, explicit=explicit,
                    overrides=list(overrides))


# --------------------------------------------------------------------------- FMU parameters

def encode_parameter(value) -> Any:
    """Scenario value -> FMU parameter value (contract: lists are comma-separated
    Strings, tables JSON Strings, paths Strings)."""
    if isinstance(value, tuple) and value and isinstance(value[0], dict):
        return json.dumps(list(value))
    if isinstance(value, (list, tuple)):
        if value and isinstance(value[0], dict):
            return json.dumps(list(value))
        return ",".join(str(s) for s in value)
    if isinstance(value, dict):
        return json.dumps(value)
    if isinstance(value, Path):
        return str(value)
    return value


def rotor_parameters(scenario: Scenario) -> dict[str, Any]:
    """The flattened dotted-key dict the rotor FMU (and `cosim modes`) receives: every
    key under [rotor], [flight] and [solver], default-filled and encoded."""
    return {k: encode_parameter(v) for k, v in scenario.section("rotor", "flight", "solver").items()}


# --------------------------------------------------------------------------- reference

def _fmt_default(k: Key) -> str:
    if k.default_doc is not None:
        return k.default_doc
    if k.default is None:
        return "(none)"
    if isinstance(k.default, str):
        return f'"{k.default}"'
    return repr(k.default)


def key_reference_markdown() -> str:
    """The scenario key reference as a Markdown table (generated from SCHEMA)."""
    rows = ["| key | type | unit | default | meaning |", "|---|---|---|---|---|"]
    for k in SCHEMA:
        kind = k.kind
        if k.choices and kind == "string":
            kind = " \\| ".join(f'"{c}"' for c in k.choices)
        elif k.choices:
            kind = f"{kind} of " + ", ".join(f'"{c}"' for c in k.choices)
        doc = k.doc.replace("|", "\\|")
        rows.append(f"| `{k.path}` | {kind} | {k.unit or '-'} | {_fmt_default(k)} | {doc} |")
    return "\n".join(rows) + "\n"


BEGIN_MARK = "<!-- BEGIN generated: python -m helicosim.scenario -->\n"
END_MARK = "<!-- END generated -->"


def update_key_reference(doc_path) -> None:
    """Rewrite the generated key table between the markers of a Markdown file."""
    doc_path = Path(doc_path)
    text = doc_path.read_text(encoding="utf-8")
    i = text.index(BEGIN_MARK) + len(BEGIN_MARK)
    j = text.index(END_MARK, i)
    doc_path.write_text(text[:i] + key_reference_markdown() + text[j:], encoding="utf-8")


if __name__ == "__main__":
    # python -m helicosim.scenario              -> print the key table
    # python -m helicosim.scenario --update DOC -> rewrite the table in DOC (README.md)
    import sys
    if len(sys.argv) == 3 and sys.argv[1] == "--update":
        update_key_reference(sys.argv[2])
    else:
        print(key_reference_markdown(), end="")
