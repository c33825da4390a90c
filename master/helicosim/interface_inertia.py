"""The rotor's rigid-body inertia on the structure side (docs/interface-inertia.md).

`coupling.interface_inertia = "fuselage"`: the master reads M_rr (the rotor's 6x6
rigid-body inertia about the hub centre, rotor outputs rotor.inertia.<a>_<b>) after the
rotor's initialization, sets it as the fuselage's lumped junction mass (parameters
junction.mass.<a>_<b>) before the fuselage's, and sets the rotor's hub.inertia_removed, so
the rotor's hub loads exclude -M_rr a_junction. The coupled equations are the same; only
the partition map changes (its large eigenvalues, the added-mass instability, go).
`"rotor"` (the default) leaves the inertia in the rotor's hub loads. A rotor or fuselage
FMU without the variables falls back to "rotor", with a note in the log.

The exchanged hub loads are then not the physical ones: `physical_hub_loads` restores
F_hub = F_exchanged - M_rr a_junction (of the rotor's own junction input) for the results.
The master reaches the models only through FMI.
"""
from __future__ import annotations

import numpy as np
from helicosim_fmi import contract, fourier

from .fmu import Fmu

CHOICES = ("rotor", "fuselage", "fuselage-blade-passage", "fuselage-instantaneous", "fuselage-step",
           "fuselage-current")
# the placement whose inertia follows the blade state (rotor hub.inertia_model = "current"),
# exchanged every transient step (fuselage junction.mass_input.*, junction.mass_from_input)
CURRENT = "fuselage-current"


def _fuselage_variables(fuselage_path) -> set[str]:
    from .fmu import read_description
    md = read_description(fuselage_path)
    return {v.name for v in md.modelVariables}


def choose(requested: str, rotor: Fmu, fuselage_path) -> tuple[bool, str]:
    """(split, note): whether the inertia moves to the fuselage, and why (for the log)."""
    if not requested.startswith("fuselage") or fuselage_path is None:
        return False, "rotor: the hub loads carry the rotor's rigid-body inertia"
    needed = contract.rotor_inertia_names() + [contract.ROTOR_INERTIA_REMOVED]
    if requested != "fuselage":
        needed.append(contract.ROTOR_INERTIA_MODEL)
    missing = [n for n in needed if not rotor.has(n)]
    if missing:
        return False, (f"fell back to 'rotor': the rotor FMU lacks {missing[0]} "
                       f"({len(missing)} interface-inertia variables missing)")
    have = _fuselage_variables(fuselage_path)
    missing = [n for n in contract.junction_mass_names() if n not in have]
    if missing:
        return False, (f"fell back to 'rotor': the fuselage FMU lacks {missing[0]} "
                       f"({len(missing)} junction-mass parameters missing)")
    if requested == CURRENT:
        missing = [n for n in contract.junction_mass_input_names() + [contract.FUSELAGE_MASS_FROM_INPUT]
                   if n not in have]
        if missing:
            return False, (f"fell back to 'rotor': the fuselage FMU lacks {missing[0]} "
                           f"({len(missing)} junction-mass inputs missing)")
    return True, f"{requested}: the rotor's inertia is a lumped mass at the junction"


def rotor_parameters(requested: str, step: float | None = None) -> dict:
    """The rotor FMU parameters of a split (`choose` said yes); `step`: the communication
    step of "fuselage-step" (None: the rotor's own step)."""
    out = {contract.ROTOR_INERTIA_REMOVED: True}
    if requested != "fuselage":
        out[contract.ROTOR_INERTIA_MODEL] = requested[len("fuselage-"):]
    if requested == "fuselage-step" and step is not None:
        out[contract.ROTOR_INERTIA_STEP] = float(step)
    return out


def rotor_inertia(rotor: Fmu) -> np.ndarray:
    """M_rr (6, 6) from the initialized rotor FMU's outputs."""
    return contract.inertia_matrix([rotor.get(n) for n in contract.rotor_inertia_names()])


def fuselage_parameters(inertia: np.ndarray) -> dict[str, float]:
    return dict(zip(contract.junction_mass_names(), contract.inertia_entries(inertia)))


def physical_hub_loads(exchanged: np.ndarray, junction: np.ndarray, inertia: np.ndarray, omega: float,
                       mask: np.ndarray | None = None, damping: np.ndarray | None = None) -> np.ndarray:
    """F_hub = F_exchanged - M_rr a_junction (- C_inf v_junction with `damping`), coefficients (6, 2N+1); `junction` is the
    rotor's junction input of the same evaluation, `mask` the coupling's harmonic filter."""
    correction = inertia @ fourier.derivative(junction, omega, 2)
    if damping is not None:
        correction = correction + damping @ fourier.derivative(junction, omega, 1)
    if mask is not None:
        correction = correction * mask
    return exchanged - correction


def choose_damping(requested: bool, split: bool, rotor: Fmu, fuselage_path) -> tuple[bool, str]:
    """(moved, note): whether the rotor's instantaneous hub damping C_inf moves to the fuselage
    too (coupling.interface_damping; only with an inertia split, docs/interface-inertia.md)."""
    if not requested:
        return False, "the hub loads carry the rotor's damping"
    if not split:
        return False, "coupling.interface_damping needs an interface-inertia split: not moved"
    if not rotor.has(contract.ROTOR_DAMPING_REMOVED):
        return False, f"not moved: the rotor FMU lacks {contract.ROTOR_DAMPING_REMOVED}"
    have = _fuselage_variables(fuselage_path)
    missing = [n for n in contract.junction_damping_names() if n not in have]
    if missing:
        return False, f"not moved: the fuselage FMU lacks {missing[0]}"
    return True, "the rotor's instantaneous hub damping is a lumped damper at the junction"


def rotor_damping(rotor: Fmu) -> np.ndarray:
    """C_inf (6, 6) from the initialized rotor FMU's outputs (hub.damping_removed = true)."""
    return contract.inertia_matrix([rotor.get(n) for n in contract.rotor_damping_names()])


def fuselage_damping_parameters(damping: np.ndarray) -> dict[str, float]:
    return dict(zip(contract.junction_damping_names(), contract.inertia_entries(damping)))
