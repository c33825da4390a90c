"""Thin access layer over fmpy's FMU2Slave (FMI 2.0 co-simulation).

- instantiates with loggingOn=True and a logger callback that records the FMU's own log
  messages, so a failing call raises `FmuError` carrying the FMU's message (pythonfmu
  reports a Python exception in the slave only as status 4 plus a log message);
- sets parameters by name with the type of the modelDescription (Real/Integer/Boolean/
  String);
- reads and writes groups of Real variables (e.g. the harmonic coefficients of the
  periodic exchange) through preallocated ctypes arrays (fmi-stack.md: about half the
  cost of fmpy's per-call list conversion);
- accumulates the wall time spent inside FMI calls (for bench/bench_run.py);
- after a call returns fmi2Fatal it makes no further FMI call on that instance (FMI 2.0
  forbids it; with pythonfmu, terminate/free after a fatal doStep corrupted the heap and
  crashed the process later, measured), so that instance is leaked on purpose.
"""

from __future__ import annotations

import hashlib
import shutil
import tempfile
import time
from pathlib import Path
from typing import Any, Iterable

import numpy as np
from fmpy import calloc, extract, free, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2Real,
                       fmi2ValueReference)

from .errors import FmuError

STATUS = ["ok", "warning", "discard", "error", "fatal", "pending"]


# parsed modelDescriptions by (path, size, mtime): parsing the rotor FMU's 3700 variables costs
# about 0.06 s and a coupled run read its two FMUs' three times (0.17 s of a 0.47 s rigid-blade
# run, measured with cProfile); a rebuilt FMU has another size or mtime and is read again
_DESCRIPTIONS: dict[tuple[str, int, int], Any] = {}
_DESCRIPTIONS_KEPT = 16


def read_description(path):
    """fmpy's read_model_description(path, validate=False), parsed once per file version.

    validate=False: schema validation costs ~0.15 s for the 3700-variable rotor; the FMUs
    are validated by their own tests (fmpy validate) and `cosim check`. The object returned
    is shared: read it, never change it."""
    path = Path(path).resolve()
    st = path.stat()
    key = (str(path), st.st_size, st.st_mtime_ns)
    md = _DESCRIPTIONS.get(key)
    if md is None:
        md = read_model_description(str(path), validate=False)
        if len(_DESCRIPTIONS) >= _DESCRIPTIONS_KEPT:
            _DESCRIPTIONS.pop(next(iter(_DESCRIPTIONS)))
        _DESCRIPTIONS[key] = md
    return md


def sha256_file(path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


class RealGroup:
    """A fixed list of Real variables read/written as one numpy vector."""

    def __init__(self, fmu: "Fmu", names: list[str]):
        self.fmu = fmu
        self.names = list(names)
        n = len(self.names)
        self._n = n
        self._vr = (fmi2ValueReference * n)(*[fmu.variables[v].valueReference for v in self.names])
        self._buf = (fmi2Real * n)()
        self._view = np.ctypeslib.as_array(self._buf)

    def get(self) -> np.ndarray:
        f = self.fmu
        f._call("fmi2GetReal", f.slave.fmi2GetReal, f.slave.component, self._vr, self._n, self._buf)
        return self._view.copy()

    def set(self, values) -> None:
        f = self.fmu
        self._view[:] = np.asarray(values, dtype=float).ravel()
        f._call("fmi2SetReal", f.slave.fmi2SetReal, f.slave.component, self._vr, self._n, self._buf)


class Fmu:
    """One instance of an FMI 2.0 co-simulation FMU.

    `role` ("rotor", "fuselage") names the FMU in error messages. Use as a context
    manager or call `close()` (terminate, free, delete the unzip folder).
    """

    def __init__(self, path, role: str = "fmu", instance_name: str | None = None):
        self.path = Path(path)
        self.role = role
        self.log: list[str] = []  # every message the FMU logged: "[status] category: text"
        self.errors: list[str] = []  # messages logged with status warning or worse
        self.fmi_time = 0.0  # wall time spent inside FMI calls [s]
        self.fmi_calls = 0
        self._initialized = False
        self._fatal = False  # after fmi2Fatal no FMI function may be called (FMI 2.0, 2.1.3)
        self._unzipdir = None
        self.slave = None
        try:
            self.model_description = read_description(self.path)
        except Exception as exc:  # not an FMU, or a broken one
            raise FmuError(role, "read modelDescription", f"{self.path}: {exc}") from None
        md = self.model_description
        if md.coSimulation is None:
            raise FmuError(role, "read modelDescription", f"{self.path}: not a co-simulation FMU")
        self.variables = {v.name: v for v in md.modelVariables}
        self._unzipdir = tempfile.mkdtemp(prefix=f"helicosim-{role}-")
        global _serial
        _serial += 1
        self.instance_name = f"{instance_name or role}#{_serial}"
        _LIVE[self.instance_name] = self
        extract(str(self.path), unzipdir=self._unzipdir)
        self.slave = FMU2Slave(guid=md.guid, unzipDirectory=self._unzipdir,
                               modelIdentifier=md.coSimulation.modelIdentifier,
                               instanceName=self.instance_name)
        mark = len(self.errors)
        t0 = time.perf_counter()
        try:
            self.slave.instantiate(callbacks=_shared_callbacks(), loggingOn=True)
        except Exception as exc:
            raise FmuError(role, "fmi2Instantiate", self._message(mark, exc), self.log) from None
        finally:  # instantiation imports the slave's Python code: count it as FMU time
            self.fmi_time += time.perf_counter() - t0
            self.fmi_calls += 1

    # ------------------------------------------------------------------ plumbing
    def _record(self, status, cat, text):
        label = STATUS[status] if 0 <= status < len(STATUS) else str(status)
        self.log.append(f"[{label}] {cat}: {text}")
        if status >= 1:
            self.errors.append(text)

    def _message(self, mark: int, exc) -> str:
        new = [m for m in self.errors[mark:] if m.strip()]
        if new:
            return " | ".join(new)
        return str(exc)

    def _call(self, name: str, func, *args):
        mark = len(self.errors)
        t0 = time.perf_counter()
        try:
            return func(*args)
        except FMICallException as exc:
            if exc.status >= 4:
                self._fatal = True
            raise FmuError(self.role, name, self._message(mark, exc), self.log) from None
        finally:
            self.fmi_time += time.perf_counter() - t0
            self.fmi_calls += 1

    # ------------------------------------------------------------------ variables
    def has(self, name: str) -> bool:
        return name in self.variables

    def real_group(self, names: Iterable[str]) -> RealGroup:
        names = list(names)
        missing = [n for n in names if n not in self.variables]
        if missing:
            raise FmuError(self.role, "variables", f"{self.path.name} lacks {missing[:5]}"
                           + (f" and {len(missing) - 5} more" if len(missing) > 5 else ""))
        return RealGroup(self, names)

    def set_parameters(self, params: dict[str, Any], only_existing: bool = True) -> list[str]:
        """Set variables by name, converted to their modelDescription type.
        Returns the names that were set; unknown names are skipped (only_existing)."""
        done = []
        s = self.slave
        for name, value in params.items():
            if value is None:   # an optional key left unset: the FMU's own default applies
                continue
            var = self.variables.get(name)
            if var is None:
                if only_existing:
                    continue
                raise FmuError(self.role, "set parameter", f"no variable named {name!r}")
            vr = [var.valueReference]
            try:
                if var.type == "Real":
                    self._call("fmi2SetReal", s.setReal, vr, [float(value)])
                elif var.type in ("Integer", "Enumeration"):
                    self._call("fmi2SetInteger", s.setInteger, vr, [int(value)])
                elif var.type == "Boolean":
                    self._call("fmi2SetBoolean", s.setBoolean, vr, [bool(value)])
                elif var.type == "String":
                    text = value if isinstance(value, str) else _to_string(value)
                    self._call("fmi2SetString", s.setString, vr, [text])
                else:
                    raise FmuError(self.role, "set parameter", f"{name}: unsupported type {var.type}")
            except (TypeError, ValueError) as exc:
                raise FmuError(self.role, "set parameter",
                               f"{name}: cannot convert {value!r} to {var.type} ({exc})") from None
            done.append(name)
        return done

    def get(self, name: str):
        var = self.variables[name]
        vr = [var.valueReference]
        s = self.slave
        if var.type == "Real":
            return self._call("fmi2GetReal", s.getReal, vr)[0]
        if var.type in ("Integer", "Enumeration"):
            return self._call("fmi2GetInteger", s.getInteger, vr)[0]
        if var.type == "Boolean":
            return bool(self._call("fmi2GetBoolean", s.getBoolean, vr)[0])
        if var.type == "String":
            v = self._call("fmi2GetString", s.getString, vr)[0]
            return v.decode("utf-8") if isinstance(v, bytes) else v
        raise FmuError(self.role, "get", f"{name}: unsupported type {var.type}")

    @property
    def can_roll_back(self) -> bool:
        """The FMU declares canGetAndSetFMUstate (fmi2Get/SetFMUstate may be called)."""
        return bool(getattr(self.model_description.coSimulation, "canGetAndSetFMUstate", False))

    @property
    def provides_directional_derivative(self) -> bool:
        return bool(getattr(self.model_description.coSimulation, "providesDirectionalDerivative", False))

    def directional_derivative(self, unknowns: list[int], knowns: list[int], seed) -> np.ndarray:
        """fmi2GetDirectionalDerivative: d(unknowns)/d(knowns) . seed (value references)."""
        out = self._call("fmi2GetDirectionalDerivative", self.slave.getDirectionalDerivative,
                         list(unknowns), list(knowns), [float(v) for v in seed])
        return np.asarray(out, dtype=float)

    # ------------------------------------------------------------------ lifecycle
    def initialize(self, start_time: float = 0.0) -> None:
        s = self.slave
        self._call("fmi2SetupExperiment", s.setupExperiment, None, start_time)
        self._call("fmi2EnterInitializationMode", s.enterInitializationMode)
        self._call("fmi2ExitInitializationMode", s.exitInitializationMode)
        self._initialized = True

    def do_step(self, t: float, h: float) -> None:
        s = self.slave
        self._call("fmi2DoStep", s.fmi2DoStep, s.component, t, h, 1)

    def get_state(self):
        """fmi2GetFMUstate: an opaque state to roll back to (free it with `free_state`)."""
        return self._call("fmi2GetFMUstate", self.slave.getFMUstate)

    def set_state(self, state) -> None:
        self._call("fmi2SetFMUstate", self.slave.setFMUstate, state)

    def free_state(self, state) -> None:
        self._call("fmi2FreeFMUstate", self.slave.freeFMUstate, state)

    def close(self) -> None:
        try:
            if self.slave is not None and self.slave.component is not None and not self._fatal:
                if self._initialized:
                    try:
                        self.slave.terminate()
                    except Exception:
                        pass
                try:
                    self.slave.freeInstance()  # fmi2FreeInstance, then unload the library
                except Exception:
                    pass
                self.slave.component = None
        finally:
            _LIVE.pop(self.instance_name, None)
            if self._unzipdir:
                shutil.rmtree(self._unzipdir, ignore_errors=True)
                self._unzipdir = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


# One logger callback for all FMUs, dispatching on the instance name. It is registered
# WITHOUT fmpy's variadic logger proxy (fmpy.logging.addLoggerProxy): that proxy keeps ONE
# Python logger per process in a C global, so whichever code registered last receives
# every FMU's messages, and once that code's ctypes callback is garbage-collected the
# next log message from any FMU calls freed memory (a crash). Without the proxy the
# message arrives as the FMU passed it: pythonfmu passes the finished text; a C FMU that
# uses printf-style arguments shows its format string unformatted (safe, just less
# pretty).
_LIVE: dict[str, "Fmu"] = {}
_serial = 0
_CALLBACKS = None


def _dispatch(env, instance, status, category, message):
    name = instance.decode("utf-8", "replace") if instance else ""
    text = message.decode("utf-8", "replace") if message else ""
    cat = category.decode("utf-8", "replace") if category else ""
    fmu = _LIVE.get(name)
    if fmu is not None:   # a message of an instance already closed has no one to read it
        fmu._record(status, cat, text)


def _shared_callbacks():
    global _CALLBACKS
    if _CALLBACKS is None:
        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(_dispatch)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        _CALLBACKS = cb  # module global: FMUs keep a pointer to it for their lifetime
    return _CALLBACKS


def _to_string(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    return str(value)
