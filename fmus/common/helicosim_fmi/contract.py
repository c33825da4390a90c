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
    "omega": ("Real", "fundamental frequency of the periodic exchange [rad/s]"),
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
ROTOR_INERTIA_MODELS = ("rigid-body", "blade-passage", "instantaneous", "step")
ROTOR_INERTIA_STEP = "hub.inertia_step"        # optional rotor parameter: the step of the "step" inertia [s]


# optional fuselage parameters of the transient march (docs/interface-inertia.md)
FUSELAGE_TRANSIENT_START = "transient.start"
FUSELAGE_TRANSIENT_STARTS = ("static", "rest")
FUSELAGE_TRANSIENT_RHO_INF = "transient.rho_inf"


def rotor_inertia_names() -> list[str]:
    return [f"rotor.inertia.{a}_{b}" for a, b in INERTIA_PAIRS]


def junction_mass_names() -> list[str]:
    return [f"junction.mass.{a}_{b}" for a, b in INERTIA_PAIRS]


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
