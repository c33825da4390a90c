"""Bootstrap of helicosim's FMI 2.0 wrapper (fmi2_python.c), run in the host's Python.

The wrapper executes this source once per loaded FMU binary, in a fresh namespace (it is
never imported, so two FMUs cannot collide on its name), then calls `create(...)` once per
fmi2Instantiate. Everything that can go wrong in Python is caught here and reported through
the FMI logger (the `log` function pointer the wrapper passes), so no Python exception ever
reaches C. Values move between the host's C arrays and Python through ctypes at the
addresses the wrapper passes; FMU states are kept here, the host holds integer tokens.

The slave is pythonfmu's: the class named like the slave module (resources/slavemodule.txt),
a subclass of pythonfmu.Fmi2Slave, driven through the same methods pythonfmu's own loader
calls (setup_experiment, do_step, get_real, ..., _get_fmu_state, _fmu_state_to_bytes).

The Python environment: resources/python_env.json (written by `cosim build`) records the
interpreter the FMU was built with and the packages it needs. In a Python host the host's
interpreter runs the FMU; HELICOSIM_FMU_SITE_PACKAGES (folders separated by os.pathsep) adds
site-packages folders first. In a C host the wrapper starts the recorded libpython
(HELICOSIM_FMU_LIBPYTHON overrides it) and the recorded site-packages are added unless
HELICOSIM_FMU_SITE_PACKAGES is set. A missing package is named in an error message with the
interpreter that was searched.
"""
import ctypes
import importlib
import importlib.util
import json
import os
import site
import sys
import traceback
from urllib.parse import unquote, urlparse

OK, WARNING, DISCARD, ERROR, FATAL = 0, 1, 2, 3, 4
ENV_SITE = "HELICOSIM_FMU_SITE_PACKAGES"
_LOGGER = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p)
_CATEGORY = {OK: "logAll", WARNING: "logStatusWarning", DISCARD: "logStatusDiscard",
             ERROR: "logStatusError", FATAL: "logStatusFatal"}
_NATIVE = "_helicosim_native_loader"   # module names loaded by this wrapper (see build.py)


def _resource_path(uri):
    if uri.startswith("file:"):
        path = unquote(urlparse(uri).path)
    else:
        path = uri
    return path.rstrip("/") or "/"


def _read_env(resources):
    try:
        with open(os.path.join(resources, "python_env.json"), encoding="utf-8") as f:
            return json.load(f)
    except (OSError, ValueError):
        return {}


def _interpreter(embedded):
    ver = ".".join(map(str, sys.version_info[:3]))
    if embedded:
        return (f"the Python {ver} that this FMU started inside its host (libpython of "
                f"sys.prefix {sys.prefix})")
    return f"the host's Python {ver} interpreter {sys.executable} (sys.prefix {sys.prefix})"


def _prepare_environment(resources, recorded, embedded):
    """Add site-packages folders; return an error message naming a missing package, or None."""
    extra = [p for p in os.environ.get(ENV_SITE, "").split(os.pathsep) if p]
    if not extra and embedded:
        same = recorded.get("version", "")[:2] == list(sys.version_info[:2])
        if same or not recorded.get("version"):
            extra = list(recorded.get("site_packages", []))
    for folder in reversed(extra):
        if os.path.isdir(folder) and folder not in sys.path:
            site.addsitedir(folder)
            # addsitedir appends: put the folder before the interpreter's own packages
            sys.path.remove(folder)
            sys.path.insert(0, folder)
    missing = [name for name in recorded.get("requires", []) if importlib.util.find_spec(name) is None]
    if not missing:
        return None
    built = recorded.get("executable", "an unknown interpreter")
    return (f"Python package{'s' if len(missing) > 1 else ''} "
            f"{', '.join(repr(m) for m in missing)} not found in {_interpreter(embedded)}; "
            f"searched sys.path = {sys.path}. This FMU was built with {built} "
            f"(resources/python_env.json). Install {' and '.join(recorded.get('requires', missing))} "
            f"there, or set {ENV_SITE} to the site-packages folder of a Python "
            f"{'.'.join(map(str, recorded.get('version', [])[:2])) or ''} environment that has "
            f"them (docs/fmi-tools.md).")


def _slave_class(resources):
    with open(os.path.join(resources, "slavemodule.txt"), encoding="utf-8") as f:
        name = f.readline().strip()
    if resources not in sys.path:
        sys.path.insert(0, resources)
    marked = getattr(sys, _NATIVE, None)
    if marked is None:
        marked = set()
        setattr(sys, _NATIVE, marked)
    marked.add(name)
    module = importlib.import_module(name)
    cls = getattr(module, name, None)
    if isinstance(cls, type):
        return cls
    from pythonfmu import Fmi2Slave   # pythonfmu's rule: the deepest Fmi2Slave subclass
    found = [c for c in vars(module).values()
             if isinstance(c, type) and issubclass(c, Fmi2Slave) and c is not Fmi2Slave]
    if not found:
        raise ImportError(f"{name}.py defines no subclass of pythonfmu.Fmi2Slave")
    return max(found, key=lambda c: len(c.__mro__))


class _Adapter:
    def __init__(self, component, log, instance_name, resources, visible, logging_on):
        self._component = component
        self._log = log
        self.logging_on = bool(logging_on)
        self.kwargs = {"instance_name": instance_name, "resources": resources,
                       "visible": bool(visible)}
        self.cls = None
        self.slave = None
        self._states = {}
        self._next = 1
        self._strings = []
        self._bytes = (None, b"")

    def emit(self, status, category, msg):
        if status >= WARNING or self.logging_on:
            self._log(self._component, int(status), (category or _CATEGORY.get(status, "logAll")).encode(),
                      str(msg).encode("utf-8", "replace"))

    def _drain(self):
        queue = getattr(self.slave, "log_queue", None)
        if queue:
            for m in list(queue):
                self.emit(int(m.status), m.category, m.msg)
            del queue[:]

    def _guard(self, what, fn):
        try:
            status = fn()
        except BaseException as exc:  # noqa: BLE001 - nothing may reach C
            self._drain()
            self.emit(ERROR, "logStatusError", f"{what}: {exc.__class__.__name__}: {exc}\n"
                      + "".join(traceback.format_exception(exc)))
            return ERROR
        self._drain()
        return OK if status is None else status

    # lifecycle
    def instantiate(self):
        self.slave = self.cls(**self.kwargs)
        self._drain()

    def setup_experiment(self, start, has_tol, tol, has_stop, stop):
        return self._guard("fmi2SetupExperiment", lambda: self.slave.setup_experiment(
            start, stop if has_stop else None, tol if has_tol else None))

    def enter_initialization_mode(self):
        return self._guard("fmi2EnterInitializationMode", self.slave.enter_initialization_mode)

    def exit_initialization_mode(self):
        return self._guard("fmi2ExitInitializationMode", self.slave.exit_initialization_mode)

    def do_step(self, t, h, no_prior):
        return self._guard("fmi2DoStep", lambda: OK if self.slave.do_step(t, h) else DISCARD)

    def terminate(self):
        return self._guard("fmi2Terminate", self.slave.terminate)

    def reset(self):
        return self._guard("fmi2Reset", self.instantiate)

    def free(self):
        self._states.clear()
        self._strings = []
        self.slave = None
        return OK

    # values
    def _get(self, what, method, ctype, convert, vr, n, out):
        def f():
            if n:
                vrs = list((ctypes.c_uint * n).from_address(vr))
                values = [convert(v) for v in method(vrs)]
                if len(values) != n:
                    raise ValueError(f"{len(values)} values for {n} value references")
                (ctype * n).from_address(out)[:] = values
        return self._guard(what, f)

    def _set(self, what, method, ctype, convert, vr, n, values):
        def f():
            if n:
                method(list((ctypes.c_uint * n).from_address(vr)),
                       [convert(v) for v in (ctype * n).from_address(values)])
        return self._guard(what, f)

    def get_real(self, vr, n, out):
        return self._get("fmi2GetReal", self.slave.get_real, ctypes.c_double, float, vr, n, out)

    def get_integer(self, vr, n, out):
        return self._get("fmi2GetInteger", self.slave.get_integer, ctypes.c_int, int, vr, n, out)

    def get_boolean(self, vr, n, out):
        return self._get("fmi2GetBoolean", self.slave.get_boolean, ctypes.c_int,
                         lambda v: 1 if v else 0, vr, n, out)

    def get_string(self, vr, n, out):
        def f():
            if n:
                vrs = list((ctypes.c_uint * n).from_address(vr))
                bufs = [ctypes.create_string_buffer(str(v).encode("utf-8")) for v in self.slave.get_string(vrs)]
                self._strings = bufs   # valid until the next fmi2GetString of this instance
                (ctypes.c_void_p * n).from_address(out)[:] = [ctypes.addressof(b) for b in bufs]
        return self._guard("fmi2GetString", f)

    def set_real(self, vr, n, values):
        return self._set("fmi2SetReal", self.slave.set_real, ctypes.c_double, float, vr, n, values)

    def set_integer(self, vr, n, values):
        return self._set("fmi2SetInteger", self.slave.set_integer, ctypes.c_int, int, vr, n, values)

    def set_boolean(self, vr, n, values):
        return self._set("fmi2SetBoolean", self.slave.set_boolean, ctypes.c_int, bool, vr, n, values)

    def set_string(self, vr, n, values):
        return self._set("fmi2SetString", self.slave.set_string, ctypes.c_char_p,
                         lambda v: (v or b"").decode("utf-8"), vr, n, values)

    # directional derivatives: dz = d(unknowns)/d(knowns) . dv (FMI 2.0 section 2.1.9)
    def directional_derivative(self, unknown, n_unknown, known, n_known, seed, out):
        def f():
            method = getattr(self.slave, "get_directional_derivative", None)
            if method is None:
                raise NotImplementedError("this FMU does not provide directional derivatives")
            u = list((ctypes.c_uint * n_unknown).from_address(unknown)) if n_unknown else []
            z = list((ctypes.c_uint * n_known).from_address(known)) if n_known else []
            dv = list((ctypes.c_double * n_known).from_address(seed)) if n_known else []
            values = [float(v) for v in method(u, z, dv)]
            if len(values) != n_unknown:
                raise ValueError(f"{len(values)} derivatives for {n_unknown} unknowns")
            if n_unknown:
                (ctypes.c_double * n_unknown).from_address(out)[:] = values
        return self._guard("fmi2GetDirectionalDerivative", f)

    # FMU state: tokens 1, 2, ... stand for the state objects kept here
    def _token(self, state):
        token = self._next
        self._next += 1
        self._states[token] = state
        return token

    def get_state(self, cell_address):
        def f():
            cell = ctypes.c_void_p.from_address(cell_address)
            state = self.slave._get_fmu_state()
            if cell.value in self._states:   # FMI: a given state is overwritten
                self._states[cell.value] = state
            else:
                cell.value = self._token(state)
        return self._guard("fmi2GetFMUstate", f)

    def set_state(self, token):
        return self._guard("fmi2SetFMUstate", lambda: self.slave._set_fmu_state(self._states[token]))

    def free_state(self, cell_address):
        def f():
            cell = ctypes.c_void_p.from_address(cell_address)
            self._states.pop(cell.value, None)
            cell.value = None
        return self._guard("fmi2FreeFMUstate", f)

    def _state_bytes(self, token):
        if self._bytes[0] != token:
            self._bytes = (token, bytes(type(self.slave)._fmu_state_to_bytes(self._states[token])))
        return self._bytes[1]

    def state_size(self, token, size_address):
        def f():
            ctypes.c_size_t.from_address(size_address).value = len(self._state_bytes(token))
        return self._guard("fmi2SerializedFMUstateSize", f)

    def serialize_state(self, token, address, size):
        def f():
            data = self._state_bytes(token)
            self._bytes = (None, b"")
            if len(data) != size:
                raise ValueError(f"buffer of {size} bytes for a state of {len(data)} bytes")
            ctypes.memmove(address, data, size)
        return self._guard("fmi2SerializeFMUstate", f)

    def deserialize_state(self, address, size, cell_address):
        def f():
            state = type(self.slave)._fmu_state_from_bytes(ctypes.string_at(address, size))
            ctypes.c_void_p.from_address(cell_address).value = self._token(state)
        return self._guard("fmi2DeSerializeFMUstate", f)


def create(component, log_address, instance_name, resource_uri, visible, logging_on, embedded):
    """A slave adapter for one fmi2Instantiate, or False (the reason is logged)."""
    log = _LOGGER(log_address)
    adapter = _Adapter(component, log, instance_name, "", visible, logging_on)
    try:
        resources = _resource_path(resource_uri)
        adapter.kwargs["resources"] = resources
        recorded = _read_env(resources)
        problem = _prepare_environment(resources, recorded, bool(embedded))
        if problem:
            adapter.emit(FATAL, "logStatusFatal", problem)
            return False
        adapter.cls = _slave_class(resources)
        adapter.instantiate()
        return adapter
    except BaseException as exc:  # noqa: BLE001
        if isinstance(exc, ModuleNotFoundError) and exc.name:
            msg = (f"Python package {exc.name!r} not found in {_interpreter(bool(embedded))} "
                   f"while loading the FMU's slave: {exc}")
        else:
            msg = f"fmi2Instantiate: {exc.__class__.__name__}: {exc}"
        adapter.emit(FATAL, "logStatusFatal", msg + "\n" + "".join(traceback.format_exception(exc)))
        return False
