"""Scenario files: TOML loading, `--set` overrides and validation against one schema.

The scenario schema is composed of the models' own key lists (helicosim_fmi.schema.Key):
the master declares its keys here (`configuration`, `[fuselage]`, `[coupling]`,
`[output]`), the rotor owns `[rotor]`, `[flight]` and `[solver]`
(helicosim_rotor/parameters.py) and validates them with its `validate`, the same code
the rotor FMU runs on its parameters. A scenario is therefore checked completely
(elastic blades included) before any FMU is built. The key table of docs/scenarios.md is
generated from the same lists (`python -m helicosim.scenario --update docs/scenarios.md`).

Paths given in a scenario file are relative to the scenario file's folder; paths given
with `--set` are relative to the current directory (like any command-line path); the
default MCAP path `results/<scenario stem>.mcap` is relative to the current directory.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from helicosim_fmi import schema, toml_input
from helicosim_fmi.contract import H_MAX
from helicosim_fmi.schema import Key, at_least, between, positive
from helicosim_rotor import parameters as rotor_schema

from .errors import InputError

SET_SOURCE = "--set"

# the master's own keys
MASTER_KEYS: tuple[Key, ...] = (
    Key("configuration", "string", "", "coupled",
        "`coupled`: rotor FMU + fuselage FMU; `rigid-hub`: rotor alone, junction held still",
        choices=("coupled", "rigid-hub")),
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
    Key("coupling.acceleration", "string", "", "receptance-qn",
        "coupling acceleration: `receptance-qn` (Newton on the interface with the fuselage's "
        "probed receptance and the rotor FMU's directional derivatives), `iqn-ils`, `aitken`, "
        "`constant`, `none` (plain Gauss-Seidel; docs/coupling.md)",
        choices=("none", "constant", "aitken", "iqn-ils", "receptance-qn")),
    Key("coupling.rotor_inertia", "string", "", "blade-passage",
        "receptance-qn only: the rotor inertia of its initial rotor Jacobian (n Omega)^2 M "
        "(hub.inertia_model of the rotor FMU: `rigid-body`, `blade-passage`, `instantaneous`; "
        "`none`: start from a zero Jacobian); ignored when coupling.interface_inertia moves that "
        "inertia to the fuselage (docs/coupling.md)",
        choices=("rigid-body", "blade-passage", "instantaneous", "none")),
    Key("coupling.rotor_jacobian", "string", "", "fmu",
        "receptance-qn only: `fmu`: the rotor FMU's own derivative of its periodic map "
        "(fmi2GetDirectionalDerivative) at the first iteration and whenever an iteration cuts the "
        "residual by less than 10x (2x with [trim]), the inertia prior (coupling.rotor_inertia) where the FMU has "
        "none; `secant`: the inertia prior and secant updates only (docs/coupling.md)",
        choices=("fmu", "secant")),
    Key("coupling.relaxation", "real", "", 0.5,
        "relaxation factor of `constant`; initial factor of `aitken`",
        check=between(0.0, 2.0, lo_open=True, hi_open=True)),
    Key("coupling.filter", "string", "", "blade-passage",
        "`blade-passage`: keep only the mean and multiples of N_b per rev in the exchanged "
        "junction motion and hub loads (exact for identical blades); `none`: keep all harmonics",
        choices=("blade-passage", "none")),
    Key("coupling.interface_inertia", "string", "", "rotor",
        "where the rotor's inertia about the hub centre sits: `rotor`: in the rotor's hub loads; "
        "`fuselage`: the rigid-body inertia M_rr, `fuselage-blade-passage`: the blades' dynamic "
        "inertia at N_b/rev, `fuselage-instantaneous`: their infinite-frequency inertia, "
        "`fuselage-step`: their inertia within one transient step (the stable explicit transient), "
        "`fuselage-current`: the instantaneous inertia at the current blade state, exchanged every "
        "transient step (forward flight; periodic mode: as `fuselage-instantaneous`), each as a "
        "lumped mass at the fuselage's junction and removed from the exchanged hub loads (the "
        "same coupled equations, split differently; docs/interface-inertia.md); falls back to "
        "`rotor` when an FMU lacks the variables",
        choices=("rotor", "fuselage", "fuselage-blade-passage", "fuselage-instantaneous", "fuselage-step",
                 "fuselage-current")),
    Key("coupling.interface_damping", "boolean", "", False,
        "with an interface-inertia split: also move the rotor's instantaneous hub damping (its root "
        "dampers against the hub, rotor.damping.*) to the fuselage's junction as a lumped damper and "
        "out of the exchanged hub loads (the same equations; what makes the explicit Jacobi march of "
        "elastic blades stable, docs/interface-inertia.md)"),
    Key("coupling.mode", "string", "", "periodic",
        "`periodic`: the partition iteration on one period (paper section 3); `transient`: "
        "both FMUs marched in time at a fixed step ([transient] keys, docs/interface-inertia.md)",
        choices=("periodic", "transient")),
    # [transient]
    Key("transient.revolutions", "integer", "", 10, "rotor revolutions marched (coupling.mode = transient)",
        check=at_least(1)),
    Key("transient.steps_per_rev", "integer", "", 64,
        "coupling steps per revolution (the FMUs exchange the junction motion and hub loads once per step)",
        check=at_least(4)),
    Key("transient.order", "string", "", "gauss-seidel",
        "`jacobi`: both FMUs step with the other's outputs at the step start; `gauss-seidel`: "
        "the rotor first, then the fuselage with the rotor's new hub loads",
        choices=("jacobi", "gauss-seidel")),
    Key("transient.iterations", "integer", "", 1,
        "passes per step, each after rolling both FMUs back to the step start (FMU state); 1 = explicit",
        check=at_least(1)),
    Key("transient.rho_inf", "real", "", 0.3,
        "the fuselage FMU's numerical damping in the march (its parameter transient.rho_inf: "
        "spectral radius at infinite frequency, 1 = none); 0.3 keeps Jacobi stable at 32-64 steps/rev "
        "(docs/interface-inertia.md)", check=between(0.0, 1.0)),
    Key("transient.inertia_step_fraction", "real", "", 1.0,
        "with coupling.interface_inertia = `fuselage-step`: the step of the rotor's step inertia "
        "(hub.inertia_step) as a fraction of the coupling step; 0.25 with coupling.interface_damping "
        "makes elastic blades stable in Jacobi at 32-64 steps/rev (docs/interface-inertia.md)",
        check=between(0.0, 1.0)),
    Key("transient.compare_periodic", "boolean", "", False,
        "after the march, also run the periodic partition iteration of the same scenario and report "
        "the difference of the last revolution's hub-load harmonics to it (summary: transient.periodic)"),
    Key("transient.events", "tables", "", None,
        "`[[transient.events]]` rows: at `time` (s) the rotor control `key` (flight.theta0, "
        "flight.theta1c, flight.theta1s, flight.shaft_tilt) goes to `value` (rad), linearly over "
        "`ramp` (s; 0 = a step); applied by the transient march and logged (/transient/events)",
        fields=(Key("time", "real", "s", None, "when the change starts", check=at_least(0.0)),
                Key("key", "string", "", None, "the tunable rotor control",
                    choices=("flight.theta0", "flight.theta1c", "flight.theta1s", "flight.shaft_tilt")),
                Key("value", "real", "rad", None, "the new value"),
                Key("ramp", "real", "s", 0.0, "duration of the linear change (0: a step)",
                    check=at_least(0.0)))),
    # [trim] (docs/trim.md)
    Key("trim.free", "string-list", "", None,
        "trim controls solved for (none: no trim); as many as there are targets",
        choices=("flight.theta0", "flight.theta1c", "flight.theta1s", "flight.shaft_tilt")),
    Key("trim.tolerance", "real", "", 1e-6, "convergence: max |scaled target residual| (docs/trim.md)",
        check=positive),
    Key("trim.max_iterations", "integer", "", 30,
        "trim Newton steps before giving up (exit 3); in `coupled` one a partition iteration",
        check=at_least(1)),
    Key("trim.weight", "real", "N", None, "free-flight trim: the weight the rotor carries",
        check=positive),
    Key("trim.drag_area", "real", "m^2", 0.0,
        "free-flight trim: fuselage drag D = 1/2 rho V^2 f, f the flat-plate area",
        check=at_least(0.0)),
    Key("trim.targets.thrust", "real", "N", None, "target mean rotor thrust (rotor.thrust)"),
    Key("trim.targets.beta1c", "real", "rad", None, "target blade-1 root flap cos 1/rev"),
    Key("trim.targets.beta1s", "real", "rad", None, "target blade-1 root flap sin 1/rev"),
    Key("trim.targets.Mx", "real", "N m", None, "target mean hub moment Mx (R0)"),
    Key("trim.targets.My", "real", "N m", None, "target mean hub moment My (R0)"),
    Key("trim.targets.propulsive", "boolean", "", False,
        "free flight: rotor force balances trim.weight and the drag, Mx = My = 0 (4 targets)"),
    # [output]
    Key("output.mcap", "path", "", None, "MCAP log (relative to the scenario)",
        default_doc="results/<scenario stem>.mcap (relative to the current directory)"),
    Key("output.summary", "path", "", None, "summary JSON (relative to the scenario); none if unset"),
)
ROTOR_KEYS: tuple[Key, ...] = rotor_schema.KEYS
SCHEMA: tuple[Key, ...] = MASTER_KEYS + ROTOR_KEYS

KEYS: dict[str, Key] = {k.path: k for k in SCHEMA}
TABLES: set[str] = set()  # every table that holds a key, e.g. "rotor", "rotor.root"
for _k in SCHEMA:
    _parts = _k.path.split(".")
    for _i in range(1, len(_parts)):
        TABLES.add(".".join(_parts[:_i]))

# Top-level names that make a TOML file a scenario (used by `cosim modes` to tell a
# scenario from an airframe file).
SCENARIO_TOP_LEVEL = tuple(sorted({k.path.split(".", 1)[0] for k in SCHEMA}))
PATH_KEYS = tuple(k.path for k in SCHEMA if k.kind == "path")


# --------------------------------------------------------------------------- cross-key rules

def _rule_fuselage(values, err, purpose):
    if purpose != "run":
        return
    a, f = values["fuselage.airframe"], values["fuselage.fmu"]
    if values["configuration"] == "coupled":
        if a is None and f is None:
            err("fuselage", "configuration 'coupled' needs fuselage.airframe or fuselage.fmu")
        if a is not None and f is not None:
            err("fuselage", "give fuselage.airframe or fuselage.fmu, not both")


def _rule_transient(values, err, purpose):
    events = values.get("transient.events")
    if values["coupling.mode"] != "transient":
        if events:
            err("transient.events", "control events need coupling.mode = 'transient'")
        return
    for i, ev in enumerate(events or ()):
        missing = [f for f in ("time", "key", "value") if f not in ev]
        if missing:
            err(f"transient.events[{i}].{missing[0]}", "missing (each event needs time, key and value)")
    if values["configuration"] != "coupled":
        err("coupling.mode", "'transient' couples the rotor and the fuselage: it needs configuration = 'coupled'")
    n = values.get("solver.harmonics")
    if isinstance(n, int) and values["transient.steps_per_rev"] < 2 * n + 1:
        err("transient.steps_per_rev", f"must be >= 2 solver.harmonics + 1 = {2 * n + 1} "
            "(the last revolution's harmonics are taken from the steps)")


def _rule_harmonics(values, err, purpose):
    # the exchange must carry the N_b/rev hub loads and the (N_b +- 1)/rev blade harmonics
    # that feed them (the rotor itself runs with any N)
    n, nb, hmax = values["solver.harmonics"], values["rotor.blades"], H_MAX
    if n < 2 * nb + 1:
        err("solver.harmonics", f"must be >= 2*rotor.blades+1 = {2 * nb + 1} (got {n}); "
            f"at most {hmax} harmonics exist, so at most {(hmax - 1) // 2} blades")


def _rule_trim(values, err, purpose):
    from .trim import check_trim_values
    check_trim_values(values, err)


PURPOSE_RULES: list[Callable] = [_rule_harmonics, _rule_fuselage, _rule_trim, _rule_transient]


# --------------------------------------------------------------------------- data object

@dataclass
class Scenario:
    """A validated scenario: `values` holds every schema key (dotted path -> value),
    default-filled; path keys are absolute `Path`s or None (not given)."""

    path: Path
    text: str
    values: dict[str, Any]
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


def read_toml(path: Path) -> tuple[str, dict]:
    """Read a TOML file; missing/unreadable/malformed files raise InputError."""
    return toml_input.read(path)


def load_scenario(path, overrides: list[str] | tuple[str, ...] = (), purpose: str = "run",
                  cwd: Path | None = None) -> Scenario:
    """Load, override (`--set`), validate and default-fill a scenario.

    purpose: "run" (omega > 0, coupled needs a fuselage) or "modes" (omega >= 0,
    fuselage not needed). Raises InputError naming the file (or "--set") and key.
    """
    path = Path(path)
    text, tree = read_toml(path)
    return _load(path, str(path), text, tree, overrides, purpose, cwd)


def load_scenario_data(data, overrides: list[str] | tuple[str, ...] = (), purpose: str = "run",
                       cwd: Path | None = None) -> Scenario:
    """A scenario given as TOML text or as a dict (nested tables, or dotted keys as in
    `--set`), e.g. from `helicosim.run`. Its paths are relative to `cwd` (default the
    current directory); errors name "<string>" or "<dict>" as the file; the default MCAP
    log is results/scenario.mcap."""
    cwd = Path.cwd() if cwd is None else Path(cwd)
    if isinstance(data, str):
        name, text = "<string>", data
        tree = toml_input.loads(data, name)
    elif isinstance(data, dict):
        name, tree = "<dict>", data
        text = "\n".join(f"{k} = {v!r}" for k, v in data.items())
    else:
        raise InputError("<scenario>", None, f"expected a path, TOML text or a dict, got {type(data).__name__}")
    return _load(cwd / "scenario.toml", name, text, tree, overrides, purpose, cwd)


def _load(path: Path, scenario_file: str, text: str, tree: dict, overrides, purpose: str,
          cwd: Path | None) -> Scenario:
    cwd = Path.cwd() if cwd is None else Path(cwd)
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

    master = {k: schema.coerce(KEYS[k], v, err) for k, v in flat.items() if k not in rotor_schema.BY_NAME}
    values = schema.fill_defaults(MASTER_KEYS, master, err)
    # the rotor's keys: validated (and their defaults derived) by the rotor's own schema
    values.update(rotor_schema.validate({k: v for k, v in flat.items() if k in rotor_schema.BY_NAME}, err,
                                        rotating=purpose == "run"))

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
    for rule in PURPOSE_RULES:
        rule(values, err, purpose)

    if purpose == "run":
        uses_fuselage = values["configuration"] == "coupled"
        for key in ("fuselage.airframe", "fuselage.fmu"):
            p = values[key]
            if p is not None and uses_fuselage and not p.is_file():
                err(key, f"file not found: {p}")

    return Scenario(path=path, text=text, values=values, overrides=list(overrides))


# --------------------------------------------------------------------------- FMU parameters

def rotor_parameters(scenario: Scenario) -> dict[str, Any]:
    """The rotor FMU's parameters (and `cosim modes`'s): every rotor key, FMI-encoded;
    None where the scenario does not give a key (the FMU's start value then applies)."""
    return {k.path: schema.encode(scenario.values[k.path]) for k in ROTOR_KEYS}


# --------------------------------------------------------------------------- reference

def key_reference_markdown() -> str:
    """The scenario key reference as a Markdown table (generated from the schema)."""
    return schema.markdown_table(SCHEMA)


if __name__ == "__main__":
    # python -m helicosim.scenario              -> print the key table
    # python -m helicosim.scenario --update DOC -> rewrite the table in DOC (docs/scenarios.md)
    from .docgen import main
    main("helicosim.scenario", key_reference_markdown)
