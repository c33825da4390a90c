"""What helicosim's two slaves share: the FMU state (snapshot, restore, (de)serialization),
the guarded doStep, and the import of the whole package at instantiation.

pythonfmu saves only the registered FMI variables unless a slave overrides its state hooks
(docs/design.md), and the slaves keep hidden state (inputs, outputs, integrator history,
Newton warm starts), so both slaves mix in `SnapshotState`: the whole state dict is
deep-copied for fmi2GetFMUstate, restored IN PLACE for fmi2SetFMUstate (the variables'
getters and setters hold references to its arrays, which must stay the same objects), and
pickled for fmi2SerializeFMUstate. A rollback then replays bit for bit.
"""
from __future__ import annotations

import copy
import importlib
import pickle
import pkgutil
import traceback

import numpy as np


def import_whole_package(package: str) -> None:
    """Import every submodule of `package` now. A host may delete an FMU instance's unzip
    folder when it frees the instance (fmpy's and the master's drivers do), while the
    package stays in sys.modules with its __path__ in that folder: a submodule imported
    lazily by a later instance would then not be found. Importing all of it at the first
    instantiation makes later instances independent of the first one's folder."""
    pkg = importlib.import_module(package)
    for info in pkgutil.walk_packages(pkg.__path__, prefix=package + "."):
        importlib.import_module(info.name)


def restore_in_place(target: dict, state: dict) -> None:
    """Copy `state` into `target`: arrays element-wise into the existing arrays (same shape),
    nested dicts recursively, everything else by (deep-copied) value."""
    for key, value in state.items():
        old = target.get(key)
        if isinstance(value, np.ndarray) and isinstance(old, np.ndarray) and old.shape == value.shape:
            old[...] = value
        elif isinstance(value, dict) and isinstance(old, dict):
            old.clear()
            old.update(copy.deepcopy(value))
        else:
            target[key] = copy.deepcopy(value)


class SnapshotState:
    """Mixin for an Fmi2Slave whose state is `self._s` (a dict) plus what `_extra_state()`
    returns; `_restore_extra(extra)` puts the latter back (defaults: nothing)."""

    def _extra_state(self):
        return None

    def _restore_extra(self, extra) -> None:
        pass

    def _get_fmu_state(self):
        return {"s": copy.deepcopy(self._s), "extra": self._extra_state()}

    def _set_fmu_state(self, state):
        restore_in_place(self._s, state["s"])
        self._restore_extra(state["extra"])

    @staticmethod
    def _fmu_state_to_bytes(state) -> bytes:
        return pickle.dumps(state, protocol=pickle.HIGHEST_PROTOCOL)

    @staticmethod
    def _fmu_state_from_bytes(data: bytes):
        return pickle.loads(data)


class SlaveFailure(Exception):
    """A problem already logged: the guarded doStep turns it into a failed step."""


class GuardedStep:
    """Mixin for an Fmi2Slave: `do_step` calls `self._step(t, h)` and never raises.

    No exception may leave a slave method: pythonfmu 0.7's exception handler releases the
    slave class and instance once more than it should, and the host process later crashes
    in the garbage collector (measured). A failure is logged with its message (the host
    sees it through its logger; the traceback of an unexpected error is logged apart, with
    status ok, for a debug log) and doStep returns False (fmi2Discard)."""

    log_prefix = ""     # e.g. "fuselage FMU: ", put before every logged failure

    def _log_error(self, message: str) -> None:
        from pythonfmu.enums import Fmi2Status
        self.log(message, status=Fmi2Status.error)

    def _fail(self, message: str):
        self._log_error(self.log_prefix + message)
        raise SlaveFailure(message)

    def do_step(self, current_time: float, step_size: float) -> bool:
        try:
            self._step(current_time, step_size)
        except SlaveFailure:
            return False
        except Exception as exc:
            # the message the host shows is one line; the traceback goes to the debug log
            self.log(f"{self.log_prefix}doStep traceback: {traceback.format_exc()}", category="logAll")
            self._log_error(f"{self.log_prefix}doStep at t={current_time:.6g} s failed: "
                            f"{type(exc).__name__}: {exc}")
            return False
        return True
