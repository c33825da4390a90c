"""The junction contract: the FMI variables through which the master couples a rotor FMU
and a fuselage FMU (paper section 3: the rotor gives the hub loads f_HF for a period of
junction motion, the fuselage the junction motion for a period of hub loads).

Every name here is contract (docs/fmi-interface.md): the FMUs declare their variables from
it, the master reads and writes them by these names, and `cosim check` holds a third-party
fuselage FMU against `fuselage_required()`.

Periodic quantities travel as Fourier coefficients in fixed slots (`fourier.py`):
`<base>.mean`, `<base>.cos_1..cos_H_MAX`, `<base>.sin_1..sin_H_MAX`; only the first
`harmonics` of them are used.
"""
from __future__ import annotations

import re

H_MAX = 16          # harmonic slots of every periodic quantity
MAX_BLADES = 8      # blade output slots of the rotor FMU

# junction motion: hub-centre displacement and small rotations, R0
JUNCTION = ("x", "y", "z", "rx", "ry", "rz")
JUNCTION_UNITS = ("m", "m", "m", "rad", "rad", "rad")
# hub loads: what the rotor applies to the fuselage at the hub centre, R0
HUB_LOADS = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")
HUB_LOAD_UNITS = ("N", "N", "N", "N m", "N m", "N m")
JUNCTION_KINDS = ("disp", "vel", "acc")   # junction.<kind>.<c>: instantaneous (transient) motion
# blade outputs of the rotor FMU, blade<k>.periodic.<q>.* and blade<k>.<q> (docs/fmi-interface.md)
BLADE_QUANTITIES = ("flap", "lag", "pitch", "tip_flap", "tip_lag", "mid_flap", "mid_lag",
                    "tip_flap_acc", "tip_lag_acc", "mid_flap_acc", "mid_lag_acc", "tip_twist",
                    "tip_flap_acc_abs", "tip_lag_acc_abs", "mid_flap_acc_abs", "mid_lag_acc_abs")
# rotor scalar outputs the master reads when present
ROTOR_SCALARS = ("rotor.thrust", "rotor.inflow_induced", "rotor.inflow_ratio", "rotor.mu")
# station accelerations of a fuselage FMU (optional): station.<s>.acc.<x|y|z> and
# station.<s>.periodic.<ax|ay|az>.*
STATION_AXES = ("x", "y", "z")
STATION_PERIODIC = ("ax", "ay", "az")
MODES = ("periodic", "transient")

PARAMETER_VARIABILITY = ("fixed", "tunable")
SIGNAL_VARIABILITY = ("continuous", "discrete")


def slot_names(base: str, harmonics: int = H_MAX) -> list[str]:
    """FMI names of one periodic quantity's first `harmonics` coefficients, in the order of
    a coefficient vector (fourier.py): mean, cos_1..cos_N, sin_1..sin_N."""
    return ([f"{base}.mean"] + [f"{base}.cos_{n}" for n in range(1, harmonics + 1)]
            + [f"{base}.sin_{n}" for n in range(1, harmonics + 1)])


def junction_periodic(c: str) -> str:
    return f"junction.periodic.{c}"


def hub_periodic(load: str) -> str:
    return f"hub.periodic.{load}"


def blade_periodic(k: int, q: str) -> str:
    """Blade k (1-based) periodic output base name."""
    return f"blade{k}.periodic.{q}"


def station_periodic(station: str, a: str) -> str:
    return f"station.{station}.periodic.{a}"


def junction_slot_names(harmonics: int = H_MAX) -> list[str]:
    """All junction-motion coefficient names, JUNCTION-major (a (6, 2N+1) array raveled)."""
    return [n for c in JUNCTION for n in slot_names(junction_periodic(c), harmonics)]


def hub_slot_names(harmonics: int = H_MAX) -> list[str]:
    """All hub-load coefficient names, HUB_LOADS-major (a (6, 2N+1) array raveled)."""
    return [n for L in HUB_LOADS for n in slot_names(hub_periodic(L), harmonics)]


BLADE_PERIODIC_RE = re.compile(r"^blade(\d+)\.periodic\.([A-Za-z0-9_]+)\.mean$")
STATION_RE = re.compile(r"^station\.([A-Za-z_][A-Za-z0-9_]*)\.")

# The fuselage's parameters (name -> FMI type, meaning); set by the master.
FUSELAGE_PARAMETERS = {
    "mode": ("String", "periodic | transient"),
    "omega": ("Real", "rotor speed [rad/s]: the fundamental of the periodic exchange; on a free-free "
                      "airframe also the one-revolution window of the trim controller"),
    "harmonics": ("Integer", f"harmonics used (<= {H_MAX})"),
}


def fuselage_required() -> dict[str, tuple[str, str, tuple[str, ...]]]:
    """name -> (type, causality, allowed variabilities) of every variable a fuselage FMU
    must have for the master to couple it."""
    req: dict[str, tuple[str, str, tuple[str, ...]]] = {
        name: (typ, "parameter", PARAMETER_VARIABILITY)
        for name, (typ, _) in FUSELAGE_PARAMETERS.items()}
    for L in HUB_LOADS:
        for name in slot_names(hub_periodic(L)):
            req[name] = ("Real", "input", SIGNAL_VARIABILITY)
        req[f"hub.{L}"] = ("Real", "input", SIGNAL_VARIABILITY)
    for c in JUNCTION:
        for name in slot_names(junction_periodic(c)):
            req[name] = ("Real", "output", SIGNAL_VARIABILITY)
        for kind in JUNCTION_KINDS:
            req[f"junction.{kind}.{c}"] = ("Real", "output", SIGNAL_VARIABILITY)
    return req


def station_variables(station: str) -> list[str]:
    """The full variable set of one (optional) fuselage station."""
    names = [f"station.{station}.acc.{a}" for a in STATION_AXES]
    for a in STATION_PERIODIC:
        names += slot_names(station_periodic(station, a))
    return names


# -- interface inertia (docs/interface-inertia.md) ----------------------------------------
# The rotor's rigid-body inertia about the hub centre in R0, M_rr (6x6, symmetric, JUNCTION
# order), as its 21 upper-triangle entries <a>_<b>: rotor FMU outputs rotor.inertia.<a>_<b>
# (optional), fuselage FMU parameters junction.mass.<a>_<b> (optional: a lumped mass at the
# junction, default 0). With the rotor parameter hub.inertia_removed = true the rotor's hub
# loads exclude the rigid-body term -M_rr a_junction, which the fuselage then carries.
INERTIA_PAIRS = tuple((a, b) for i, a in enumerate(JUNCTION) for b in JUNCTION[i:])
ROTOR_INERTIA_REMOVED = "hub.inertia_removed"
ROTOR_INERTIA_MODEL = "hub.inertia_model"      # optional rotor parameter: which inertia
ROTOR_INERTIA_MODELS = ("rigid-body", "blade-passage", "instantaneous", "step", "current")
# "current": the instantaneous inertia at the CURRENT blade state, re-evaluated at every
# transient communication point (the flapped blades of forward flight); the fuselage then
# takes it every step through its junction.mass_input.<a>_<b> inputs with
# junction.mass_from_input = true (docs/interface-inertia.md, forward flight)
FUSELAGE_MASS_FROM_INPUT = "junction.mass_from_input"   # optional fuselage Boolean parameter
ROTOR_INERTIA_STEP = "hub.inertia_step"        # optional rotor parameter: the step of the "step" inertia [s]


# The rotor's instantaneous damping at the hub, C_inf (6x6, symmetric, JUNCTION order: the
# s^1 coefficient of the hub impedance's high-frequency expansion s^2 M_inst + s C_inf + ...,
# the blades' root dampers and aerodynamic damping acting against the hub while the blades'
# inertia holds them): rotor FMU outputs rotor.damping.<a>_<b> (optional), fuselage FMU
# parameters junction.damping.<a>_<b> (optional: a lumped damper from the junction to ground,
# default 0). With hub.damping_removed = true the rotor's hub loads exclude -C_inf v_junction,
# which the fuselage then carries (docs/interface-inertia.md, elastic blades in Jacobi).
ROTOR_DAMPING_REMOVED = "hub.damping_removed"


def rotor_damping_names() -> list[str]:
    return [f"rotor.damping.{a}_{b}" for a, b in INERTIA_PAIRS]


def junction_damping_names() -> list[str]:
    return [f"junction.damping.{a}_{b}" for a, b in INERTIA_PAIRS]


def _damping_unit(a: str, b: str) -> str:
    rot = sum(c.startswith("r") for c in (a, b))
    return ("N s/m", "N s", "N m s/rad")[rot]


# optional fuselage parameters of the transient march (docs/interface-inertia.md)
FUSELAGE_TRANSIENT_START = "transient.start"
FUSELAGE_TRANSIENT_STARTS = ("static", "rest")
FUSELAGE_TRANSIENT_RHO_INF = "transient.rho_inf"


def rotor_inertia_names() -> list[str]:
    return [f"rotor.inertia.{a}_{b}" for a, b in INERTIA_PAIRS]


def junction_mass_names() -> list[str]:
    return [f"junction.mass.{a}_{b}" for a, b in INERTIA_PAIRS]


def junction_mass_input_names() -> list[str]:
    """The fuselage's optional junction-mass INPUTS (used with junction.mass_from_input)."""
    return [f"junction.mass_input.{a}_{b}" for a, b in INERTIA_PAIRS]


def inertia_entries(matrix) -> list[float]:
    """The 21 upper-triangle entries of a symmetric 6x6 matrix, INERTIA_PAIRS order."""
    return [float(matrix[JUNCTION.index(a)][JUNCTION.index(b)]) for a, b in INERTIA_PAIRS]


def inertia_matrix(entries):
    """The symmetric 6x6 matrix (numpy) of 21 upper-triangle entries, INERTIA_PAIRS order."""
    import numpy as np
    out = np.zeros((6, 6))
    for (a, b), v in zip(INERTIA_PAIRS, entries):
        i, j = JUNCTION.index(a), JUNCTION.index(b)
        out[i, j] = out[j, i] = float(v)
    return out


# -- descriptions and units of the contract's variables (docs/fmi-interface.md) -------------
# Units in the schema's notation ("N m", "m/s^2", "" = dimensionless); helicosim_fmi.metadata
# turns them into FMI unit names with unit definitions.
JUNCTION_MEANING = {"x": "hub-centre displacement along x (aft), R0", "y": "hub-centre displacement "
                    "along y (advancing side), R0", "z": "hub-centre displacement along z (up the shaft), R0",
                    "rx": "hub rotation about x, R0", "ry": "hub rotation about y, R0",
                    "rz": "hub rotation about z, R0"}
HUB_LOAD_MEANING = {"Fx": "hub force along x (aft)", "Fy": "hub force along y (advancing side)",
                    "Fz": "hub force along z (up the shaft; hover: +thrust)", "Mx": "hub moment about x",
                    "My": "hub moment about y", "Mz": "hub moment about z"}
_KIND_MEANING = {"disp": ("displacement", "rotation", "", ""), "vel": ("velocity", "angular velocity", "/s", "/s"),
                 "acc": ("acceleration", "angular acceleration", "/s^2", "/s^2")}
# blade quantity -> (meaning, unit) (docs/elastic-blade.md, "Observables")
BLADE_QUANTITY_MEANING = {
    "flap": ("flap angle at the root (precone + beta)", "rad"),
    "lag": ("lag angle at the root (zeta)", "rad"),
    "pitch": ("pitch-bearing angle (theta_p, controls included)", "rad"),
    "tip_flap": ("elastic flap deflection w at the tip (blade frame, + up)", "m"),
    "tip_lag": ("elastic lag deflection v at the tip (blade frame, + toward the leading edge)", "m"),
    "mid_flap": ("elastic flap deflection w at mid-span", "m"),
    "mid_lag": ("elastic lag deflection v at mid-span", "m"),
    "tip_flap_acc": ("relative flap acceleration d2w/dt2 at the tip (blade frame)", "m/s^2"),
    "tip_lag_acc": ("relative lag acceleration d2v/dt2 at the tip (blade frame)", "m/s^2"),
    "mid_flap_acc": ("relative flap acceleration d2w/dt2 at mid-span", "m/s^2"),
    "mid_lag_acc": ("relative lag acceleration d2v/dt2 at mid-span", "m/s^2"),
    "tip_twist": ("elastic twist phi at the tip", "rad"),
    "tip_flap_acc_abs": ("absolute acceleration at the tip along z1 (up the shaft)", "m/s^2"),
    "tip_lag_acc_abs": ("absolute acceleration at the tip along y1 (toward the leading edge)", "m/s^2"),
    "mid_flap_acc_abs": ("absolute acceleration at mid-span along z1", "m/s^2"),
    "mid_lag_acc_abs": ("absolute acceleration at mid-span along y1", "m/s^2"),
}
ROTOR_OUTPUT_MEANING = {
    "rotor.thrust": ("rotor thrust along z (periodic mode: the mean)", "N"),
    "rotor.inflow_induced": ("induced inflow ratio lambda_i (mean)", ""),
    "rotor.inflow_ratio": ("total inflow ratio lambda through the disk", ""),
    "rotor.mu": ("advance ratio mu", ""),
    "rotor.azimuth": ("azimuth psi of blade 1 (transient mode; psi = 0 downstream)", "rad"),
    "periodic.residual": ("last periodic Newton correction norm of the rotor solve (dimensionless)", ""),
    "periodic.newton_iterations": ("Newton iterations of the last periodic rotor solve", ""),
    "periodic.converged": ("the last periodic rotor solve converged", ""),
    "mode": ("'periodic': every doStep returns the steady periodic response (Fourier slots); "
             "'transient': doStep marches in time (instantaneous variables)", ""),
}


def _unit_of(c: str, kind: str = "disp") -> str:
    lin = c in ("x", "y", "z")
    return ("m" if lin else "rad") + _KIND_MEANING[kind][2]


def slot_meaning(slot: str) -> str | None:
    """'mean' -> 'mean'; 'cos_3' -> 'cos 3psi coefficient' (psi = blade 1's azimuth)."""
    if slot == "mean":
        return "mean (0/rev coefficient)"
    m = re.fullmatch(r"(cos|sin)_(\d+)", slot)
    if m is None or not 1 <= int(m.group(2)) <= H_MAX:
        return None
    n = int(m.group(2))
    return f"{m.group(1)} {'' if n == 1 else n}psi coefficient"


def _inertia_unit(a: str, b: str) -> str:
    rot = sum(c.startswith("r") for c in (a, b))
    return ("kg", "kg m", "kg m^2")[rot]


# contract parameters whose slaves write their own description: only the unit lives here
_UNIT_ONLY = {ROTOR_INERTIA_STEP: "s", FUSELAGE_TRANSIENT_RHO_INF: ""}


def describe(name: str) -> tuple[str, str] | None:
    """(description, unit) of a contract variable name (unit in the schema's notation,
    "" dimensionless), or None if `name` is not one of the contract's. An empty
    description keeps the one the slave registered."""
    if name in _UNIT_ONLY:
        return "", _UNIT_ONLY[name]
    if name in ROTOR_OUTPUT_MEANING:
        return ROTOR_OUTPUT_MEANING[name]
    if name in FUSELAGE_PARAMETERS:
        unit = {"omega": "rad/s"}.get(name, "")
        return FUSELAGE_PARAMETERS[name][1], unit
    parts = name.split(".")
    if name.startswith(("hub.periodic.", "junction.periodic.")) and len(parts) == 4:
        slot = slot_meaning(parts[3])
        if parts[0] == "hub" and parts[2] in HUB_LOADS and slot:
            i = HUB_LOADS.index(parts[2])
            return (f"periodic {HUB_LOAD_MEANING[parts[2]]} on the fuselage, R0, {slot}", HUB_LOAD_UNITS[i])
        if parts[0] == "junction" and parts[2] in JUNCTION and slot:
            return f"periodic {JUNCTION_MEANING[parts[2]]}, {slot}", _unit_of(parts[2])
        return None
    if parts[0] == "hub" and len(parts) == 2 and parts[1] in HUB_LOADS:
        i = HUB_LOADS.index(parts[1])
        return (f"instantaneous {HUB_LOAD_MEANING[parts[1]]} on the fuselage, R0 (transient mode)",
                HUB_LOAD_UNITS[i])
    if parts[0] == "junction" and len(parts) == 3 and parts[1] in JUNCTION_KINDS and parts[2] in JUNCTION:
        lin, rot, _, _ = _KIND_MEANING[parts[1]]
        what = JUNCTION_MEANING[parts[2]].replace("displacement", lin).replace("rotation", rot)
        return f"instantaneous {what} (transient mode)", _unit_of(parts[2], parts[1])
    if name.startswith(("rotor.inertia.", "junction.mass.")) and len(parts) == 3:
        ab = parts[2].split("_")
        if len(ab) == 2 and tuple(ab) in INERTIA_PAIRS:
            if parts[0] == "rotor":
                return (f"the rotor's inertia about the hub centre (hub.inertia_model), R0, entry "
                        f"({ab[0]}, {ab[1]}) of the symmetric 6x6 matrix", _inertia_unit(*ab))
            return (f"lumped junction mass (the rotor's inertia moved to the fuselage), R0, entry "
                    f"({ab[0]}, {ab[1]}) of the symmetric 6x6 matrix", _inertia_unit(*ab))
        return None
    if name.startswith("junction.mass_input.") and len(parts) == 3:
        ab = parts[2].split("_")
        if len(ab) == 2 and tuple(ab) in INERTIA_PAIRS:
            return (f"lumped junction mass of the current step (transient mode, used with "
                    f"{FUSELAGE_MASS_FROM_INPUT} = true: the rotor's rotor.inertia.* of hub.inertia_model = "
                    f"'current'), R0, entry ({ab[0]}, {ab[1]}) of the symmetric 6x6 matrix", _inertia_unit(*ab))
        return None
    if name.startswith(("rotor.damping.", "junction.damping.")) and len(parts) == 3:
        ab = parts[2].split("_")
        if len(ab) == 2 and tuple(ab) in INERTIA_PAIRS:
            who = ("the rotor's instantaneous damping at the hub centre" if parts[0] == "rotor" else
                   "lumped junction damper to ground (the rotor's damping moved to the fuselage)")
            return f"{who}, R0, entry ({ab[0]}, {ab[1]}) of the symmetric 6x6 matrix", _damping_unit(*ab)
        return None
    m = re.fullmatch(r"blade(\d+)\.(periodic\.)?([a-z_]+)(?:\.([a-z0-9_]+))?", name)
    if m and 1 <= int(m.group(1)) <= MAX_BLADES and m.group(3) in BLADE_QUANTITY_MEANING:
        meaning, unit = BLADE_QUANTITY_MEANING[m.group(3)]
        k = int(m.group(1))
        if m.group(2) and m.group(4):
            slot = slot_meaning(m.group(4))
            return (f"blade {k} {meaning}, periodic, {slot}", unit) if slot else None
        if not m.group(2) and not m.group(4):
            return f"blade {k} {meaning} (transient mode)", unit
        return None
    m = STATION_RE.match(name)
    if m:
        rest = name[m.end():].split(".")
        s = m.group(1)
        if len(rest) == 2 and rest[0] == "acc" and rest[1] in STATION_AXES:
            return f"station '{s}' acceleration along {rest[1]}, R0 (transient mode)", "m/s^2"
        if len(rest) == 3 and rest[0] == "periodic" and rest[1] in STATION_PERIODIC and slot_meaning(rest[2]):
            return (f"station '{s}' periodic acceleration along {rest[1][1]}, R0, {slot_meaning(rest[2])}",
                    "m/s^2")
    return None
