"""The rotor FMU (FMI 2.0 co-simulation, pythonfmu): README.md ("FMU variables").

Two modes in one FMU:
- periodic: every doStep returns the rotor's periodic response to the current
  periodic junction motion (Fourier coefficients): the partition-iteration step
  of section 3 (b). The Newton iteration starts from the previous solution.
- transient: doStep marches eq. (30) in time (generalized-alpha), the junction
  motion inputs held over the step.

The model is built in exitInitializationMode from the parameters. Errors are
logged with their message (fmpy only sees a status code otherwise) before the
call fails. Full state (parameters, inputs, outputs, Newton warm start,
integrator history) is deep-copied for get/setFMUstate and pickled for
serialization, so a rollback replays bit for bit.
"""
from __future__ import annotations

import copy
import pickle
import traceback

import numpy as np
from pythonfmu import Fmi2Causality, Fmi2Initial, Fmi2Slave, Fmi2Variability
from pythonfmu.enums import Fmi2Status
from pythonfmu.variables import Boolean, Integer, Real, String

from .parameters import H_MAX, MAX_BLADES, PARAMETERS, ParameterError, defaults
from .fmi import contract, fourier
from .rotor import RotorModel
from .kinematics import HubMotion

NCOEF = 1 + 2 * H_MAX
JUNCTION, LOADS, OBSERVABLES = contract.JUNCTION, contract.HUB_LOADS, contract.BLADE_QUANTITIES


def coefficient_names(base: str) -> list[str]:
    return ([f"{base}.mean"] + [f"{base}.cos_{n}" for n in range(1, H_MAX + 1)]
            + [f"{base}.sin_{n}" for n in range(1, H_MAX + 1)])


class RotorSlave(Fmi2Slave):
    author = "helicosim"
    description = ("helicosim rotor: N_b blades (rigid or finite-element) in the rotating frame, "
                   "quasi-steady aerodynamics, inflow model, driven by hub motion (Xiong & Yu)")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._s = {
            "mode": "periodic",
            "params": defaults(),
            "j_periodic": np.zeros((6, NCOEF)),
            "j_disp": np.zeros(6), "j_vel": np.zeros(6), "j_acc": np.zeros(6),
            "hub_periodic": np.zeros((6, NCOEF)),
            "hub": np.zeros(6),
            "blade_periodic": np.zeros((MAX_BLADES, len(OBSERVABLES), NCOEF)),
            "blade": np.zeros((MAX_BLADES, len(OBSERVABLES))),
            "scalars": {"thrust": 0.0, "inflow_induced": 0.0, "inflow_ratio": 0.0, "mu": 0.0,
                        "azimuth": 0.0, "residual": 0.0},
            "newton_iterations": 0, "converged": False,
            "model_state": None, "last_junction": None,
        }
        self._model = None
        self._register()

    # -- variables --------------------------------------------------------------------
    def _register(self):
        s = self._s
        P, I, O = Fmi2Causality.parameter, Fmi2Causality.input, Fmi2Causality.output
        fixed = Fmi2Variability.fixed

        def param(name, kind):
            cls = {"Real": Real, "Integer": Integer, "String": String}[kind]
            self.register_variable(cls(name, causality=P, variability=fixed,
                                       getter=lambda: s["params"][name],
                                       setter=lambda v: s["params"].__setitem__(name, v)))

        self.register_variable(String("mode", causality=P, variability=fixed,
                                      getter=lambda: s["mode"], setter=lambda v: s.__setitem__("mode", v)))
        for p in PARAMETERS:
            param(p.name, p.kind)

        def arr_in(name, arr, idx):
            self.register_variable(Real(name, causality=I, start=0.0,
                                        getter=lambda: float(arr[idx]),
                                        setter=lambda v: arr.__setitem__(idx, v)))

        def arr_out(name, arr, idx):
            self.register_variable(Real(name, causality=O, initial=Fmi2Initial.exact, start=0.0,
                                        getter=lambda: float(arr[idx])))

        for i, c in enumerate(JUNCTION):
            for j, name in enumerate(coefficient_names(f"junction.periodic.{c}")):
                arr_in(name, s["j_periodic"], (i, j))
        for key, arr in (("disp", "j_disp"), ("vel", "j_vel"), ("acc", "j_acc")):
            for i, c in enumerate(JUNCTION):
                arr_in(f"junction.{key}.{c}", s[arr], i)
        for i, L in enumerate(LOADS):
            for j, name in enumerate(coefficient_names(f"hub.periodic.{L}")):
                arr_out(name, s["hub_periodic"], (i, j))
        for i, L in enumerate(LOADS):
            arr_out(f"hub.{L}", s["hub"], i)
        for k in range(MAX_BLADES):
            for i, q in enumerate(OBSERVABLES):
                for j, name in enumerate(coefficient_names(f"blade{k + 1}.periodic.{q}")):
                    arr_out(name, s["blade_periodic"], (k, i, j))
        for k in range(MAX_BLADES):
            for i, q in enumerate(OBSERVABLES):
                arr_out(f"blade{k + 1}.{q}", s["blade"], (k, i))
        sc = s["scalars"]
        for name, key in (("rotor.thrust", "thrust"), ("rotor.inflow_induced", "inflow_induced"),
                          ("rotor.inflow_ratio", "inflow_ratio"), ("rotor.mu", "mu"),
                          ("rotor.azimuth", "azimuth"), ("periodic.residual", "residual")):
            self.register_variable(Real(name, causality=O, initial=Fmi2Initial.exact, start=0.0,
                                        getter=lambda key=key: float(sc[key])))
        self.register_variable(Integer("periodic.newton_iterations", causality=O, initial=Fmi2Initial.exact,
                                       variability=Fmi2Variability.discrete,
                                       start=0, getter=lambda: int(s["newton_iterations"])))
        self.register_variable(Boolean("periodic.converged", causality=O, initial=Fmi2Initial.exact,
                                       variability=Fmi2Variability.discrete,
                                       start=False, getter=lambda: bool(s["converged"])))

    # -- FMI calls --------------------------------------------------------------------
    # No exception may leave a slave method: pythonfmu 0.7's exception handler releases
    # the slave class and instance once more than it should, and the host process later
    # crashes in the garbage collector (measured). Errors are logged (the host sees the
    # message through its logger) and doStep returns False (fmi2Discard/fmi2Error); a
    # model that failed to build makes every doStep fail with its message.
    class _Failure(Exception):
        pass

    def _fail(self, message: str):
        self.log(message, status=Fmi2Status.error)
        raise RotorSlave._Failure(message)

    def exit_initialization_mode(self):
        s = self._s
        self._init_error = None
        try:
            if s["mode"] not in ("periodic", "transient"):
                raise ParameterError("mode", f"must be 'periodic' or 'transient', got {s['mode']!r}")
            self._model = RotorModel(s["params"])
            if s["model_state"] is not None:
                self._model.set_state(s["model_state"])
        except ParameterError as exc:
            self._init_error = f"bad parameter {exc}"
        except Exception as exc:
            self._init_error = f"rotor model construction failed: {exc}\n{traceback.format_exc()}"
        if self._init_error:
            self._model = None
            self.log(self._init_error, status=Fmi2Status.error)

    def do_step(self, current_time: float, step_size: float) -> bool:
        try:
            if self._model is None:
                self._fail(getattr(self, "_init_error", None) or "rotor model not initialized")
            if self._s["mode"] == "periodic":
                self._periodic_step()
            else:
                self._transient_step(current_time, step_size)
        except RotorSlave._Failure:
            return False
        except Exception as exc:
            self.log(f"rotor doStep at t={current_time:.6g} s failed: {exc}\n{traceback.format_exc()}",
                     status=Fmi2Status.error)
            return False
        self._s["model_state"] = None
        return True

    def _periodic_step(self):
        s, m = self._s, self._model
        N = m.N
        J = s["j_periodic"]
        junction = np.concatenate([J[:, :1], J[:, 1:N + 1], J[:, H_MAX + 1:H_MAX + 1 + N]], axis=1)
        sol = m.solve_periodic(junction)
        s["newton_iterations"] = sol.nit
        s["converged"] = bool(sol.success)
        s["scalars"]["residual"] = float(sol.step_history[-1]) if sol.step_history else 0.0
        if not sol.success:
            self._fail(f"periodic rotor response: {sol.message}")
        s["hub_periodic"][:] = fourier.pack(sol.hub_loads)
        bp = s["blade_periodic"]
        bp[:] = 0.0
        bp[:m.nb] = fourier.pack(sol.blades)
        sc = s["scalars"]
        sc["thrust"], sc["inflow_induced"] = sol.thrust, sol.lambda_i
        sc["inflow_ratio"], sc["mu"] = sol.lambda_total, sol.mu

    def _hub_now(self) -> HubMotion:
        s = self._s
        d, v, a = s["j_disp"], s["j_vel"], s["j_acc"]
        return HubMotion(d[:3].copy(), d[3:].copy(), v[:3].copy(), v[3:].copy(), a[:3].copy(), a[3:].copy())

    def _transient_step(self, t: float, h: float):
        s, m = self._s, self._model
        hub = self._hub_now()
        if m.transient is None:
            m.start_transient(t, hub=hub)
        m.step_transient(t, h, hub)
        out = m.transient_outputs(hub)
        if not np.all(np.isfinite(out["loads"])):
            self._fail(f"transient rotor response diverged at t={t + h:.6g} s")
        s["hub"][:] = out["loads"]
        s["blade"][:] = 0.0
        for i, q in enumerate(OBSERVABLES):
            s["blade"][: m.nb, i] = out["observables"][q]
        sc = s["scalars"]
        sc["thrust"], sc["inflow_induced"] = out["thrust"], out["lambda_i"]
        sc["inflow_ratio"] = m.inflow.mu_z + out["lambda_i"]
        sc["mu"], sc["azimuth"] = m.mu, out["azimuth"]

    # -- state --------------------------------------------------------------------------
    def _get_fmu_state(self):
        state = copy.deepcopy(self._s)
        state["model_state"] = self._model.get_state() if self._model is not None else None
        return state

    def _set_fmu_state(self, state):
        # the model copies what it needs of its own state (set_state)
        state = {k: (v if k == "model_state" else copy.deepcopy(v)) for k, v in state.items()}
        model_state = state["model_state"]
        for key, value in state.items():
            if isinstance(value, np.ndarray):
                self._s[key][...] = value      # keep the arrays the getters/setters hold
            elif isinstance(value, dict) and key == "scalars":
                self._s[key].update(value)
            elif key == "params":
                self._s[key].clear()
                self._s[key].update(value)
            else:
                self._s[key] = value
        if self._model is not None and model_state is not None:
            self._model.set_state(model_state)

    @staticmethod
    def _fmu_state_to_bytes(state) -> bytes:
        return pickle.dumps(state, protocol=pickle.HIGHEST_PROTOCOL)

    @staticmethod
    def _fmu_state_from_bytes(data: bytes):
        return pickle.loads(data)
