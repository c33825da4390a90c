"""The rotor FMU (FMI 2.0 co-simulation, pythonfmu): docs/fmi-interface.md.

Two modes in one FMU:
- periodic: every doStep returns the rotor's periodic response to the current
  periodic junction motion (Fourier coefficients): the partition-iteration step
  of section 3 (b). The Newton iteration starts from the previous solution.
- transient: doStep marches eq. (30) in time (generalized-alpha), the junction
  motion inputs held over the step.

The variables are declared from the junction contract (helicosim_fmi.contract) and the
rotor's parameter schema (parameters.py): one parameter per key, named by its dotted
path. The model is built in exitInitializationMode from the parameters the host SET
(the others are "not given": their defaults are derived as in a scenario), validated by
the schema. Errors are logged with their message (fmpy only sees a status code
otherwise) before the call fails. The full state (parameters, inputs, outputs, Newton
warm start, integrator history) is snapshotted for get/setFMUstate and pickled for
serialization (helicosim_fmi.slave_state), so a rollback replays bit for bit.
"""
from __future__ import annotations

import traceback

import numpy as np
from pythonfmu import DefaultExperiment, Fmi2Causality, Fmi2Initial, Fmi2Slave, Fmi2Variability
from pythonfmu.enums import Fmi2Status
from pythonfmu.variables import Boolean, Integer, Real, String

from .fmi import InputError, contract, fourier, metadata, slave_state
from .hub_inertia import current_inertia, effective_inertia, instantaneous_damping, model_inertia, step_inertia
from .kinematics import HubMotion
from .parameters import BY_NAME, KEYS, start_values, validate
from .rotor import RotorModel

H_MAX, MAX_BLADES = contract.H_MAX, contract.MAX_BLADES
OBSERVABLES = contract.BLADE_QUANTITIES
slave_state.import_whole_package(__package__)
NCOEF = 1 + 2 * H_MAX
SCALARS = (("rotor.thrust", "thrust"), ("rotor.inflow_induced", "inflow_induced"),
           ("rotor.inflow_ratio", "inflow_ratio"), ("rotor.mu", "mu"),
           ("rotor.azimuth", "azimuth"), ("periodic.residual", "residual"))


# DefaultExperiment: one revolution at the default rotor speed, in mode 'transient' (the
# start of `mode`), at the rotor's default solver.steps_per_rev (docs/fmi-interface.md)
_REV, _STEP = metadata.one_revolution(BY_NAME["rotor.omega"].default, BY_NAME["solver.steps_per_rev"].default)


class RotorSlave(metadata.Described, slave_state.GuardedStep, slave_state.SnapshotState, Fmi2Slave):
    author = "helicosim"
    description = ("helicosim rotor: N_b blades (rigid or finite-element) in the rotating frame, "
                   "quasi-steady aerodynamics, inflow model, driven by hub motion (Xiong & Yu)")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=_REV, step_size=_STEP)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._s = {
            "mode": "transient",        # the master always sets it; alone: the DefaultExperiment
            "params": start_values(),
            "given": set(),                 # parameters the host set
            "j_periodic": np.zeros((6, NCOEF)),
            "j_disp": np.zeros(6), "j_vel": np.zeros(6), "j_acc": np.zeros(6),
            "hub_periodic": np.zeros((6, NCOEF)),
            "hub": np.zeros(6),
            "blade_periodic": np.zeros((MAX_BLADES, len(OBSERVABLES), NCOEF)),
            "blade": np.zeros((MAX_BLADES, len(OBSERVABLES))),
            "scalars": {key: 0.0 for _, key in SCALARS},
            "newton_iterations": 0, "converged": False,
            "inertia": np.zeros((6, 6)),        # M_rr (hub_inertia.py), set at initialization
            "inertia_removed": False,           # hub loads without -M_rr a_junction
            "inertia_model": "rigid-body",      # which inertia: hub_inertia.py
            "inertia_step": 0.0,                # the step of the "step" inertia (0: the rotor's own)
            "damping": np.zeros((6, 6)),        # C_inf (hub_inertia.instantaneous_damping)
            "damping_removed": False,           # hub loads without -C_inf v_junction
        }
        self._model = None
        self._model_state = None            # a restored model state waiting for the model
        self._register()

    # -- variables --------------------------------------------------------------------
    def _register(self):
        s = self._s
        P, I, O = Fmi2Causality.parameter, Fmi2Causality.input, Fmi2Causality.output
        fixed = Fmi2Variability.fixed

        def set_param(name, v):
            s["params"][name] = v
            s["given"].add(name)

        self.register_variable(String("mode", causality=P, variability=fixed,
                                      getter=lambda: s["mode"], setter=lambda v: s.__setitem__("mode", v)))
        for key in KEYS:
            cls = {"Real": Real, "Integer": Integer, "String": String}[key.fmi_type]
            # the trim controls may change between doSteps (FMI 2.0 CS: tunable parameters
            # may be set in step mode); the model picks them up at the next doStep
            var = Fmi2Variability.tunable if key.path in RotorModel.CONTROL_KEYS else fixed
            self.register_variable(cls(key.path, causality=P, variability=var,
                                       getter=lambda name=key.path: s["params"][name],
                                       setter=lambda v, name=key.path: set_param(name, v)))

        def arr_in(name, arr, idx):
            self.register_variable(Real(name, causality=I, start=0.0,
                                        getter=lambda: float(arr[idx]),
                                        setter=lambda v: arr.__setitem__(idx, v)))

        def arr_out(name, arr, idx, causality=O):
            self.register_variable(Real(name, causality=causality, initial=Fmi2Initial.exact, start=0.0,
                                        getter=lambda: float(arr[idx])))

        for i, c in enumerate(contract.JUNCTION):
            for j, name in enumerate(contract.slot_names(contract.junction_periodic(c))):
                arr_in(name, s["j_periodic"], (i, j))
        for kind, arr in zip(contract.JUNCTION_KINDS, ("j_disp", "j_vel", "j_acc")):
            for i, c in enumerate(contract.JUNCTION):
                arr_in(f"junction.{kind}.{c}", s[arr], i)
        for i, L in enumerate(contract.HUB_LOADS):
            for j, name in enumerate(contract.slot_names(contract.hub_periodic(L))):
                arr_out(name, s["hub_periodic"], (i, j))
        for i, L in enumerate(contract.HUB_LOADS):
            arr_out(f"hub.{L}", s["hub"], i)
        for k in range(MAX_BLADES):
            for i, q in enumerate(OBSERVABLES):
                for j, name in enumerate(contract.slot_names(contract.blade_periodic(k + 1, q))):
                    # local, not output: read by name (fmi2GetReal), not recorded by default
                    # by hosts that record every output (docs/fmi-interface.md)
                    arr_out(name, s["blade_periodic"], (k, i, j), Fmi2Causality.local)
        for k in range(MAX_BLADES):
            for i, q in enumerate(OBSERVABLES):
                arr_out(f"blade{k + 1}.{q}", s["blade"], (k, i))
        sc = s["scalars"]
        for name, key in SCALARS:
            self.register_variable(Real(name, causality=O, initial=Fmi2Initial.exact, start=0.0,
                                        getter=lambda key=key: float(sc[key])))
        self.register_variable(Integer("periodic.newton_iterations", causality=O, initial=Fmi2Initial.exact,
                                       variability=Fmi2Variability.discrete,
                                       start=0, getter=lambda: int(s["newton_iterations"])))
        self.register_variable(Boolean("periodic.converged", causality=O, initial=Fmi2Initial.exact,
                                       variability=Fmi2Variability.discrete,
                                       start=False, getter=lambda: bool(s["converged"])))
        self._register_inertia()

    def _register_inertia(self):
        """rotor.inertia.<a>_<b> outputs and the hub.inertia_removed parameter
        (docs/interface-inertia.md)."""
        s = self._s
        self.register_variable(Boolean(
            contract.ROTOR_INERTIA_REMOVED, causality=Fmi2Causality.parameter,
            variability=Fmi2Variability.fixed, start=False,
            description="true: the hub loads exclude the rotor's rigid-body inertia term -M_rr a_junction "
                        "(the fuselage carries M_rr at the junction)",
            getter=lambda: bool(s["inertia_removed"]),
            setter=lambda v: s.__setitem__("inertia_removed", bool(v))))
        self.register_variable(String(
            contract.ROTOR_INERTIA_MODEL, causality=Fmi2Causality.parameter,
            variability=Fmi2Variability.fixed, start="rigid-body",
            description="the inertia of rotor.inertia.* (and removed with hub.inertia_removed): "
                        "'rigid-body' (undeformed rotor, M_rr), 'blade-passage' (the blades' "
                        "dynamic inertia at N_b Omega), 'instantaneous' (at infinite frequency) or 'step' "
                        "(within one transient step of hub.inertia_step: what an explicit coupling at that "
                        "step needs on the fuselage) or 'current' (transient mode: the instantaneous inertia at "
                        "the current blade state, re-evaluated at every communication point, the one removed "
                        "at that step; periodic mode: as 'instantaneous')",
            getter=lambda: s["inertia_model"], setter=lambda v: s.__setitem__("inertia_model", str(v))))
        self.register_variable(Real(
            contract.ROTOR_INERTIA_STEP, causality=Fmi2Causality.parameter,
            variability=Fmi2Variability.fixed, start=0.0,
            description="the communication step [s] of hub.inertia_model = 'step' (set it to the "
                        "co-simulation step); 0: the rotor's own step 2 pi / (Omega solver.steps_per_rev)",
            getter=lambda: float(s["inertia_step"]),
            setter=lambda v: s.__setitem__("inertia_step", float(v))))
        self._register_matrix_outputs("inertia", contract.rotor_inertia_names(),
                                      "the rotor's inertia about the hub centre (hub.inertia_model), R0 "
                                      "[kg, kg m, kg m^2]")
        self._register_damping()

    def _register_matrix_outputs(self, slot: str, names: list[str], description: str):
        """The 21 upper-triangle entries of the symmetric 6x6 matrix self._s[slot] as outputs."""
        s = self._s
        for (a, b), name in zip(contract.INERTIA_PAIRS, names):
            i, j = contract.JUNCTION.index(a), contract.JUNCTION.index(b)
            self.register_variable(Real(
                name, causality=Fmi2Causality.output, initial=Fmi2Initial.exact, start=0.0,
                description=description, getter=lambda i=i, j=j: float(s[slot][i, j])))

    def _register_damping(self):
        """rotor.damping.<a>_<b> outputs and the hub.damping_removed parameter: the rotor's
        instantaneous damping C_inf moved to the fuselage (hub_inertia.instantaneous_damping,
        docs/interface-inertia.md)."""
        s = self._s
        self.register_variable(Boolean(
            contract.ROTOR_DAMPING_REMOVED, causality=Fmi2Causality.parameter,
            variability=Fmi2Variability.fixed, start=False,
            description="true: the rotor computes its instantaneous hub damping C_inf at initialization "
                        "(outputs rotor.damping.*) and its hub loads exclude -C_inf v_junction (the "
                        "fuselage carries C_inf at the junction: junction.damping.*)",
            getter=lambda: bool(s["damping_removed"]),
            setter=lambda v: s.__setitem__("damping_removed", bool(v))))
        self._register_matrix_outputs("damping", contract.rotor_damping_names(),
                                      "the rotor's instantaneous damping at the hub centre, R0 "
                                      "(0 unless hub.damping_removed)")

    def _describe(self, name):
        """(description, unit) of a rotor parameter: its schema key (metadata.Described)."""
        key = BY_NAME.get(name)
        if key is None:
            return None
        how = {"string-list": " (comma-separated)", "tables": " (JSON; \"\" = none)"}.get(key.kind, "")
        return key.doc + how, key.unit

    # -- FMI calls --------------------------------------------------------------------
    # No exception may leave a slave method (slave_state.GuardedStep): errors are logged
    # and doStep returns False; a model that failed to build makes every doStep fail with
    # its message.
    def _parameters(self) -> dict:
        """The parameters the host set; keys without a default take their documented start
        value, derived ones are derived (parameters.validate)."""
        s = self._s
        given = {name: s["params"][name] for name in s["given"]}
        for key in KEYS:
            if key.path not in given and key.fmu_start is not None:
                given[key.path] = key.fmu_start
        return validate(given)

    def exit_initialization_mode(self):
        s = self._s
        self._init_error = None
        try:
            if s["mode"] not in contract.MODES:
                raise InputError("rotor FMU", "mode", f"must be 'periodic' or 'transient', got {s['mode']!r}")
            self._model = RotorModel(self._parameters())
            if s["inertia_model"] not in contract.ROTOR_INERTIA_MODELS:
                raise InputError("rotor FMU", contract.ROTOR_INERTIA_MODEL,
                                 f"must be one of {', '.join(contract.ROTOR_INERTIA_MODELS)}, "
                                 f"got {s['inertia_model']!r}")
            kind, mdl = s["inertia_model"], self._model
            if kind == "step":
                if not (np.isfinite(s["inertia_step"]) and s["inertia_step"] >= 0):
                    raise InputError("rotor FMU", contract.ROTOR_INERTIA_STEP,
                                     f"must be a finite step >= 0 s, got {s['inertia_step']!r}")
                s["inertia"] = step_inertia(mdl, s["inertia_step"] or None)
            else:
                # "current": q = 0's instantaneous inertia until the transient start state's
                # (_initial_transient_outputs) and every step's (_transient_step) replace it
                s["inertia"] = (model_inertia(mdl) if kind == "rigid-body" else
                                effective_inertia(mdl, mdl.nb * mdl.omega if kind == "blade-passage" else None))
            s["damping"] = instantaneous_damping(mdl) if s["damping_removed"] else np.zeros((6, 6))
            if self._model_state is not None:
                self._model.set_state(self._model_state)
                self._model_state = None
            elif s["mode"] == "transient" and self._model.transient is None:
                self._initial_transient_outputs()
        except InputError as exc:
            self._init_error = f"bad parameter {exc.key}: {exc.message}"
        except Exception as exc:
            self.log(f"rotor model construction, traceback: {traceback.format_exc()}", category="logAll")
            self._init_error = f"rotor model construction failed: {type(exc).__name__}: {exc}"
        if self._init_error:
            self._model = None
            self.log(self._init_error, status=Fmi2Status.error)

    def _step(self, current_time: float, step_size: float) -> None:
        if self._model is None:
            self._fail(getattr(self, "_init_error", None) or "rotor model not initialized")
        self._sync_controls()
        if self._s["mode"] == "periodic":
            self._periodic_step()
        else:
            self._transient_step(current_time, step_size)

    def _sync_controls(self):
        """Tunable controls set since the last doStep reach the model (RotorModel.set_controls)."""
        m, params = self._model, self._s["params"]
        now = m.controls()
        changed = {k: float(params[k]) for k in RotorModel.CONTROL_KEYS
                   if params[k] is not None and float(params[k]) != now[k]}
        if changed:
            bad = [k for k, v in changed.items() if not np.isfinite(v)]
            if bad:
                self._fail(f"bad parameter {bad[0]}: must be finite, got {changed[bad[0]]}")
            m.set_controls(**changed)

    def _periodic_step(self):
        s, m = self._s, self._model
        sol = m.solve_periodic(fourier.unpack(s["j_periodic"], m.N))
        s["newton_iterations"] = sol.nit
        s["converged"] = bool(sol.success)
        s["scalars"]["residual"] = float(sol.step_history[-1]) if sol.step_history else 0.0
        if sol.globalization != "newton":     # continuation.py engaged: say so in the log
            self.log(f"periodic rotor response: {sol.globalization} (Newton solves: {sol.stages})", category="logAll")
        if not sol.success:
            if sol.debug:   # the traceback goes to the debug log, the message stays one line
                self.log(f"periodic rotor response, traceback: {sol.debug}", category="logAll")
            self._fail(f"periodic rotor response: {sol.message}")
        loads = sol.hub_loads
        if s["inertia_removed"]:        # + M_rr a_junction: the term the fuselage carries
            loads = loads + s["inertia"] @ fourier.derivative(fourier.unpack(s["j_periodic"], m.N), m.omega, 2)
        if s["damping_removed"]:        # + C_inf v_junction: the damper the fuselage carries
            loads = loads + s["damping"] @ fourier.derivative(fourier.unpack(s["j_periodic"], m.N), m.omega, 1)
        s["hub_periodic"][:] = fourier.pack(loads)
        s["blade_periodic"][:] = 0.0
        s["blade_periodic"][:m.nb] = fourier.pack(sol.blades)
        sc = s["scalars"]
        sc["thrust"], sc["inflow_induced"] = sol.thrust, sol.lambda_i
        sc["inflow_ratio"], sc["mu"] = sol.lambda_total, sol.mu

    # -- fmi2GetDirectionalDerivative (the native loader forwards it; docs/coupling.md) ------
    def _periodic_slots(self):
        """{value reference: (component, slot)} of the junction.periodic.* inputs and of the
        hub.periodic.* outputs."""
        if not hasattr(self, "_dd_slots"):
            by_name = {v.name: vr for vr, v in self.vars.items()}
            inp = {by_name[nm]: (i, j) for i, c in enumerate(contract.JUNCTION)
                   for j, nm in enumerate(contract.slot_names(contract.junction_periodic(c)))}
            out = {by_name[nm]: (i, j) for i, L in enumerate(contract.HUB_LOADS)
                   for j, nm in enumerate(contract.slot_names(contract.hub_periodic(L)))}
            self._dd_slots = (inp, out)
        return self._dd_slots

    def get_directional_derivative(self, unknowns, knowns, seed):
        """d(hub.periodic.* outputs)/d(junction.periodic.* inputs) . seed at the last periodic
        doStep's solution (hub_sensitivity.py): the derivative of the rotor's periodic map,
        paper section 3 (b). Only those outputs and inputs, and only in the periodic mode. A
        seed that breaks the blades' symmetry after a one-blade solve costs one all-blade
        solve (RotorModel.hub_load_sensitivity)."""
        s, m = self._s, self._model
        if m is None or s["mode"] != "periodic":
            raise RuntimeError("directional derivatives exist in the periodic mode, after initialization")
        inp, out = self._periodic_slots()
        S = np.zeros((6, NCOEF))
        for vr, dv in zip(knowns, seed):
            if vr in inp:
                S[inp[vr]] += dv
            elif dv != 0.0:
                raise ValueError(f"no derivative with respect to {self.vars[vr].name} "
                                 "(only junction.periodic.* inputs)")
        bad = [vr for vr in unknowns if vr not in out]
        if bad:
            raise ValueError(f"no derivative of {self.vars[bad[0]].name} (only hub.periodic.* outputs)")
        seed_n = fourier.unpack(S, m.N)
        flat = seed_n.ravel()
        J, cols = self._rotor_jacobian(all_columns=bool(np.any(np.delete(flat, self._passage_columns()) != 0.0)))
        dF = (J @ flat[cols]).reshape(6, -1)
        if s["inertia_removed"]:        # the exchanged loads carry + M a_junction
            dF = dF + s["inertia"] @ fourier.derivative(seed_n, m.omega, 2)
        if s["damping_removed"]:
            dF = dF + s["damping"] @ fourier.derivative(seed_n, m.omega, 1)
        dF = fourier.pack(dF)
        return [float(dF[out[vr]]) for vr in unknowns]

    def _passage_columns(self) -> np.ndarray:
        m = self._model
        return fourier.flat_index(fourier.blade_passage_mask(m.N, m.nb), len(contract.HUB_LOADS))

    def _rotor_jacobian(self, all_columns: bool = False):
        """The derivative of the last periodic solution on the blade-passage columns (all
        columns if asked, or if the rotor solved every blade), built at the first request (one
        batched evaluation: a host asks one direction per call) and kept until the next
        solve. Returns (J on those columns, their flat indices)."""
        m = self._model
        ctx = m._sensitivity
        if ctx is None:
            raise RuntimeError("no converged periodic solution to differentiate (make a periodic doStep first)")
        all_columns = all_columns or ctx.solved_blades == m.nb
        cached = getattr(self, "_jacobian_cache", None)
        if cached is not None and cached[0] is ctx and (cached[2] or not all_columns):
            return cached[1]
        ncoef = 1 + 2 * m.N
        cols = np.arange(6 * ncoef) if all_columns else self._passage_columns()
        seeds = np.zeros((cols.size, 6 * ncoef))
        seeds[np.arange(cols.size), cols] = 1.0
        J = m.hub_load_sensitivity(seeds.reshape(-1, 6, ncoef)).reshape(cols.size, -1).T
        self._jacobian_cache = (ctx, (J, cols), all_columns)
        return J, cols

    def _hub_now(self) -> HubMotion:
        s = self._s
        d, v, a = s["j_disp"], s["j_vel"], s["j_acc"]
        return HubMotion(d[:3].copy(), d[3:].copy(), v[:3].copy(), v[3:].copy(), a[:3].copy(), a[3:].copy())

    def _initial_transient_outputs(self):
        """Transient mode: the hub loads of the march's start state (t = 0, quasi-static
        equilibrium with the junction input set before initialization) are the outputs from
        initialization on, so a master that exchanges before the first doStep (Jacobi)
        hands the fuselage the start load rather than zero. The march itself starts at the
        first doStep, as before."""
        s, m = self._s, self._model
        hub = self._hub_now()
        m.start_transient(0.0, hub=hub)
        try:
            out = m.transient_outputs(hub)
            if s["inertia_model"] == "current":     # the start state's inertia
                s["inertia"] = current_inertia(m, hub)
        finally:
            m.transient = None
        if np.all(np.isfinite(out["loads"])):
            s["hub"][:] = (out["loads"] + (s["inertia"] @ s["j_acc"] if s["inertia_removed"] else 0.0)
                          + (s["damping"] @ s["j_vel"] if s["damping_removed"] else 0.0))

    def _transient_step(self, t: float, h: float):
        s, m = self._s, self._model
        hub = self._hub_now()
        if m.transient is None:
            m.start_transient(t, hub=hub)
        m.step_transient(t, h, hub)
        out = m.transient_outputs(hub)
        if not np.all(np.isfinite(out["loads"])):
            self._fail(f"transient rotor response diverged at t={t + h:.6g} s")
        if s["inertia_model"] == "current":     # removed and output: the same matrix, this state's
            s["inertia"] = current_inertia(m, hub)
        s["hub"][:] = (out["loads"] + (s["inertia"] @ s["j_acc"] if s["inertia_removed"] else 0.0)
                          + (s["damping"] @ s["j_vel"] if s["damping_removed"] else 0.0))
        s["blade"][:] = 0.0
        for i, q in enumerate(OBSERVABLES):
            s["blade"][: m.nb, i] = out["observables"][q]
        sc = s["scalars"]
        sc["thrust"], sc["inflow_induced"] = out["thrust"], out["lambda_i"]
        sc["inflow_ratio"] = m.inflow.mu_z + out["lambda_i"]
        sc["mu"], sc["azimuth"] = m.mu, out["azimuth"]

    # -- state: the model's own state rides beside the snapshot of self._s ----------------
    def _extra_state(self):
        return self._model.get_state() if self._model is not None else self._model_state

    def _restore_extra(self, model_state) -> None:
        # the model copies what it needs of its own state (set_state)
        if self._model is not None and model_state is not None:
            self._model.set_state(model_state)
        else:
            self._model_state = model_state
