"""What a RotorModel carries from one solve to the next, as an FMU state (get/setFMUstate).

- the warm start of the periodic Newton iteration (q, lambda_0 of the last solution);
- the transient march (time, q, q', q'', the generalized-alpha acceleration, lambda_0);
- the kept GMRES preconditioners and the last converged Linearization, per number of
  solved blades: they steer the Krylov iterations and the chord steps, so they are part
  of the state (a rollback then repeats a solve bit for bit).

The preconditioners and linearizations are immutable once built, so a shallow copy of
their dictionaries is a faithful snapshot; the warm start and the march are deep-copied.
"""
from __future__ import annotations

import copy


def snapshot(model) -> dict:
    state = copy.deepcopy({"warm": model._warm, "transient": model.transient})
    state["preconditioners"] = {k: dict(v) for k, v in model._preconditioners.items()}
    state["linearization"] = dict(model._linearization)
    return state


def restore(model, state: dict) -> None:
    """Copy each part of `state` into the model (the caller's state is not aliased)."""
    model._warm = copy.deepcopy(state["warm"])
    model.transient = copy.deepcopy(state["transient"])
    model._preconditioners = {k: dict(v) for k, v in state.get("preconditioners", {}).items()}
    model._linearization = dict(state.get("linearization", {}))
