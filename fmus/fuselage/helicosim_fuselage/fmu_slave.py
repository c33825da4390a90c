"""FMI 2.0 co-simulation slave of the fuselage (README.md ("FMU variables"), "Fuselage FMU").

The airframe comes from `Path(self.resources) / "airframe.toml"`. Two modes:
- periodic: every doStep returns the exact steady periodic response (periodic.py) to the
  current hub-load Fourier coefficients; the transient-style outputs junction.disp|vel|acc
  and station.<s>.acc are that periodic response evaluated at psi = omega (t + h);
- transient: doStep advances the Newmark integration (transient.py) by h with the hub
  loads held (zero-order hold); periodic outputs are 0.

Variable names, parameter types and descriptions come from the shared contract
(helicosim_fmi.contract), the Fourier slots from helicosim_fmi.fourier. State
save/restore (slave_state.SnapshotState) deep-copies all hidden state (inputs, outputs,
integrator vectors, time, parameters); factorization caches are pure functions of the
parameters and are kept.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
from pythonfmu import Boolean, DefaultExperiment, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String
from pythonfmu.enums import Fmi2Initial, Fmi2Status

from .airframe import load_airframe
from .fmi import InputError, contract, fourier, metadata, slave_state
from .model import FuselageModel
from .periodic import PeriodicSolver
from .transient import NewmarkIntegrator

H_MAX = contract.H_MAX
slave_state.import_whole_package(__package__)
NC = 1 + 2 * H_MAX          # FMI slots of one periodic quantity
_FMI_TYPES = {"String": String, "Real": Real, "Integer": Integer}

# pythonfmu 0.7's loader releases a reference to the slave script's namespace at every
# instantiation that it never took; the generated slave script (helicosim.build)
# compensates for it.


OMEGA = 40.42               # default omega: the rotor's default speed [rad/s]
_REV, _STEP = metadata.one_revolution(OMEGA, 64)


class FuselageSlave(metadata.Described, slave_state.GuardedStep, slave_state.SnapshotState, Fmi2Slave):
    author = "helicosim"
    log_prefix = "fuselage FMU: "
    description = "helicosim airframe (paper eq. 32): hub loads in, junction motion out"
    # one revolution of 64 steps at the default omega, in mode "transient" (the start of `mode`)
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=_REV, step_size=_STEP)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.mode = "transient"     # the master always sets it; alone: the DefaultExperiment
        self.omega = OMEGA
        self.harmonics = H_MAX
        try:
            self.airframe = load_airframe(Path(self.resources) / "airframe.toml")
            self.model = FuselageModel(self.airframe)
        except InputError as exc:
            self.log(f"fuselage FMU: bad airframe: {exc}", status=Fmi2Status.error)
            raise
        except Exception as exc:
            self.log(f"fuselage FMU: cannot set up the airframe: {type(exc).__name__}: {exc}",
                     status=Fmi2Status.error)
            raise
        self.stations = list(self.airframe.stations)
        ns = len(self.stations)
        self._s = {
            "in_p": np.zeros((6, NC)),       # hub.periodic.<L>.*
            "in_t": np.zeros(6),             # hub.<L>
            "out_jp": np.zeros((6, NC)),     # junction.periodic.<c>.*
            "out_jt": np.zeros((3, 6)),      # junction.disp|vel|acc.<c>
            "out_sp": np.zeros((ns, 3, NC)), # station.<s>.periodic.ax|ay|az.*
            "out_st": np.zeros((ns, 3)),     # station.<s>.acc.x|y|z
            "integrator": None,              # Newmark state (transient)
            "in_m": np.zeros((6, 6)),        # junction.mass_input.<a>_<b> (symmetric)
            "time": None,
        }
        self._periodic = None
        self._integrator = None
        self.junction_mass = np.zeros((6, 6))     # lumped junction mass (docs/interface-inertia.md)
        self._applied_mass = np.zeros((6, 6))
        self.junction_damping = np.zeros((6, 6))  # lumped junction damper (docs/interface-inertia.md)
        self._applied_damping = np.zeros((6, 6))

        setters = {"mode": self._set_mode, "omega": self._set_omega, "harmonics": self._set_harmonics}
        for name, (typ, description) in contract.FUSELAGE_PARAMETERS.items():
            self.register_variable(_FMI_TYPES[typ](
                name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed,
                description=description, getter=lambda name=name: getattr(self, name),
                setter=setters[name]))
        for i, load in enumerate(contract.HUB_LOADS):
            for j, name in enumerate(contract.slot_names(contract.hub_periodic(load))):
                self._register_array(name, "in_p", (i, j), Fmi2Causality.input,
                                     "hub load on the fuselage, R0 [N, N m]")
        for i, load in enumerate(contract.HUB_LOADS):
            self._register_array(f"hub.{load}", "in_t", (i,), Fmi2Causality.input,
                                 "hub load on the fuselage, R0 [N, N m]")
        for i, c in enumerate(contract.JUNCTION):
            for j, name in enumerate(contract.slot_names(contract.junction_periodic(c))):
                self._register_array(name, "out_jp", (i, j), Fmi2Causality.output,
                                     "junction displacement [m, rad]")
        for k, kind in enumerate(contract.JUNCTION_KINDS):
            for i, c in enumerate(contract.JUNCTION):
                self._register_array(f"junction.{kind}.{c}", "out_jt", (k, i), Fmi2Causality.output,
                                     f"junction {kind} [SI]")
        for si, s in enumerate(self.stations):
            for a, ax in enumerate(contract.STATION_PERIODIC):
                for j, name in enumerate(contract.slot_names(contract.station_periodic(s, ax))):
                    self._register_array(name, "out_sp", (si, a, j), Fmi2Causality.output,
                                         "station acceleration [m/s^2]")
            for a, c in enumerate(contract.STATION_AXES):
                self._register_array(f"station.{s}.acc.{c}", "out_st", (si, a), Fmi2Causality.output,
                                     "station acceleration [m/s^2]")

        self._register_junction_mass()
        self._register_junction_damping()
        self._register_transient_options()
        self._register_junction_mass_input()

    # ------------------------------------------------------------------ variables
    def _register_junction_mass(self):
        """junction.mass.<a>_<b>: a lumped 6x6 mass at the junction, default 0 (the rotor's
        rigid-body inertia when the master moves it to the structure side)."""
        self._register_junction_matrix("junction_mass", contract.junction_mass_names(),
                                       "lumped junction mass, R0 [kg, kg m, kg m^2]")

    def _register_junction_damping(self):
        """junction.damping.<a>_<b>: a lumped 6x6 damper from the junction to ground, default 0
        (the rotor's instantaneous hub damping rotor.damping.* when the master moves it to the
        structure side with the rotor's hub.damping_removed)."""
        self._register_junction_matrix("junction_damping", contract.junction_damping_names(),
                                       "lumped junction damper to ground, R0 [N s/m, N s, N m s/rad]")

    def _register_junction_matrix(self, attr: str, names: list[str], description: str):
        """The 21 upper-triangle entries of the symmetric 6x6 matrix self.<attr> as parameters."""
        for (a, b), name in zip(contract.INERTIA_PAIRS, names):
            i, j = contract.JUNCTION.index(a), contract.JUNCTION.index(b)

            def setter(v, i=i, j=j):
                m = getattr(self, attr)
                m[i, j] = m[j, i] = float(v)
            self.register_variable(Real(
                name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed, start=0.0,
                description=description, getter=lambda i=i, j=j: float(getattr(self, attr)[i, j]), setter=setter))

    def _register_junction_mass_input(self):
        """junction.mass_input.<a>_<b> (21 inputs, a symmetric 6x6) and the Boolean parameter
        junction.mass_from_input (default false): when true, the transient march's junction
        mass at each step is the current input instead of junction.mass.*, whose matrix stays
        factorized (the difference is a rank-6 Woodbury update, transient.NewmarkIntegrator).
        The rotor's hub.inertia_model = "current" outputs rotor.inertia.* for them
        (docs/interface-inertia.md, forward flight). Periodic mode ignores the inputs."""
        self.mass_from_input = False
        self.register_variable(Boolean(
            contract.FUSELAGE_MASS_FROM_INPUT, causality=Fmi2Causality.parameter,
            variability=Fmi2Variability.fixed, start=False,
            description="transient mode: true = the junction mass of each step is the current "
                        "junction.mass_input.* (the rotor's rotor.inertia.* of hub.inertia_model = 'current'); "
                        "false = the constant junction.mass.*",
            getter=lambda: bool(self.mass_from_input),
            setter=lambda v: setattr(self, "mass_from_input", bool(v))))
        for (a, b), name in zip(contract.INERTIA_PAIRS, contract.junction_mass_input_names()):
            i, j = contract.JUNCTION.index(a), contract.JUNCTION.index(b)

            def setter(v, i=i, j=j):
                self._s["in_m"][i, j] = self._s["in_m"][j, i] = float(v)
            self.register_variable(Real(
                name, causality=Fmi2Causality.input, variability=Fmi2Variability.continuous, start=0.0,
                description="lumped junction mass of the current step, R0 [kg, kg m, kg m^2]",
                getter=lambda i=i, j=j: float(self._s["in_m"][i, j]), setter=setter))

    def _register_transient_options(self):
        """transient.start and transient.rho_inf: how the transient march starts and its
        numerical damping (docs/interface-inertia.md); neither changes the periodic answer."""
        self.transient_start = "static"
        self.transient_rho_inf = 1.0
        self.register_variable(String(
            contract.FUSELAGE_TRANSIENT_START, causality=Fmi2Causality.parameter,
            variability=Fmi2Variability.fixed, start="static",
            description="transient mode: 'static' starts in static equilibrium with the first hub-load "
                        "input (free-free: its rigid-body part balanced by the trim integral), 'rest' "
                        "undeformed at rest",
            getter=lambda: self.transient_start,
            setter=lambda v: setattr(self, "transient_start", str(v))))
        self.register_variable(Real(
            contract.FUSELAGE_TRANSIENT_RHO_INF, causality=Fmi2Causality.parameter,
            variability=Fmi2Variability.fixed, start=1.0,
            description="transient mode: spectral radius at infinite frequency of the generalized-alpha "
                        "march, in [0, 1]; 1 = Newmark average acceleration (no numerical damping)",
            getter=lambda: float(self.transient_rho_inf),
            setter=lambda v: setattr(self, "transient_rho_inf", float(v))))

    def _apply_junction_mass(self):
        """Hand changed junction.mass.* / junction.damping.* to the model (checked finite)."""
        for attr, applied, setter, label in (
                ("junction_mass", "_applied_mass", self.model.set_junction_mass, "junction.mass.*"),
                ("junction_damping", "_applied_damping", self.model.set_junction_damping, "junction.damping.*")):
            value = getattr(self, attr)
            if not np.array_equal(getattr(self, applied), value):
                if not np.all(np.isfinite(value)):
                    self._fail(f"parameter {label} must be finite")
                setter(value)
                setattr(self, applied, value.copy())
                self._model_changed()

    def _apply_rotor_period(self):
        # the free-free trim controller averages over one rotor revolution (model.py), so
        # that it acts on no rotor harmonic; its window follows the rotor speed
        period = 2.0 * np.pi / self.omega if self.model.free_free else None
        if self.model.rotor_period != period:
            self.model.set_rotor_period(period)
            self._model_changed()

    def _model_changed(self):
        # the periodic receptances and the Newmark factorizations are functions of the model
        self._periodic = None
        if self._integrator is not None:
            self._integrator._solvers.clear()

    def _register_array(self, name, slot, idx, causality, description):
        def getter(slot=slot, idx=idx):
            return float(self._s[slot][idx])
        kw = {}
        if causality == Fmi2Causality.output:
            kw["initial"] = Fmi2Initial.exact
            setter = None
        else:
            def setter(v, slot=slot, idx=idx):
                self._s[slot][idx] = v
        self.register_variable(Real(name, causality=causality, variability=Fmi2Variability.continuous,
                                    description=description, start=0.0, getter=getter, setter=setter,
                                    **kw))

    def _set_mode(self, v):
        self.mode = str(v)

    def _set_omega(self, v):
        self.omega = float(v)

    def _set_harmonics(self, v):
        self.harmonics = int(v)

    def _check_parameters(self):
        if self.mode not in contract.MODES:
            self._fail(f"parameter mode must be 'periodic' or 'transient', got {self.mode!r}")
        if not 0 <= self.harmonics <= H_MAX:
            self._fail(f"parameter harmonics must be in 0..{H_MAX}, got {self.harmonics}")
        if ((self.mode == "periodic" or self.model.free_free)
                and not (np.isfinite(self.omega) and self.omega > 0)):
            self._fail(f"parameter omega must be > 0 (the rotor speed: the periodic fundamental and "
                       f"the free-free trim controller's one-revolution window), got {self.omega}")
        if self.transient_start not in contract.FUSELAGE_TRANSIENT_STARTS:
            self._fail(f"parameter {contract.FUSELAGE_TRANSIENT_START} must be one of "
                       f"{', '.join(contract.FUSELAGE_TRANSIENT_STARTS)}, got {self.transient_start!r}")
        if not 0.0 <= self.transient_rho_inf <= 1.0:
            self._fail(f"parameter {contract.FUSELAGE_TRANSIENT_RHO_INF} must be in [0, 1], "
                       f"got {self.transient_rho_inf}")

    # ------------------------------------------------------------------ stepping
    def _step(self, current_time: float, step_size: float) -> None:
        # (slave_state.GuardedStep.do_step: errors are logged, the step fails, nothing raises)
        self._check_parameters()
        self._apply_junction_mass()
        self._apply_rotor_period()
        if self.mode == "periodic":
            self._step_periodic(current_time + step_size)
        else:
            self._step_transient(step_size)
        self._s["time"] = current_time + step_size

    def _step_periodic(self, t_end):
        p = self._periodic
        if p is None or p.omega != self.omega or p.harmonics != self.harmonics:
            self._periodic = p = PeriodicSolver(self.model, self.omega, self.harmonics)
        if not np.all(np.isfinite(self._s["in_p"])):
            self._fail("non-finite periodic hub-load input")
        disp = p.solve(fourier.unpack(self._s["in_p"], self.harmonics))   # (n_out, 2N+1)
        vel = fourier.derivative(disp, self.omega, 1)
        acc = fourier.derivative(disp, self.omega, 2)
        psi = self.omega * t_end
        ns = len(self.stations)
        self._s["out_jp"] = fourier.pack(disp[:6])
        self._s["out_jt"] = np.stack([fourier.evaluate(c, psi)[:6] for c in (disp, vel, acc)])
        self._s["out_sp"] = fourier.pack(acc[6:]).reshape(ns, 3, NC)
        self._s["out_st"] = fourier.evaluate(acc, psi)[6:].reshape(ns, 3)

    def _step_transient(self, h):
        if not h > 0:
            self._fail(f"transient doStep needs a step size > 0, got {h}")
        if self._integrator is None:
            self._integrator = NewmarkIntegrator(self.model, self.transient_rho_inf)
            if self._s["integrator"] is not None:
                self._integrator.set_state(self._s["integrator"])
        f_hub = self._s["in_t"]
        if not np.all(np.isfinite(f_hub)):
            self._fail("non-finite hub-load input")
        if self.mass_from_input:     # this step's junction mass: the input, on the factorized parameter's
            if not np.all(np.isfinite(self._s["in_m"])):
                self._fail("non-finite junction.mass_input.* input")
            self._integrator.mass_delta = self._s["in_m"] - self.junction_mass
        m = self.model
        self._integrator.step(m.B @ f_hub, h, start=self.transient_start, hub=f_hub)
        it = self._integrator
        out = np.stack([m.out_rows @ it.u, m.out_rows @ it.v, m.out_rows @ it.a])
        self._s["out_jt"] = out[:, :6].copy()
        self._s["out_st"] = out[2, 6:].reshape(-1, 3).copy()
        self._s["out_jp"] = np.zeros_like(self._s["out_jp"])
        self._s["out_sp"] = np.zeros_like(self._s["out_sp"])
        self._s["integrator"] = it.get_state()

    # ------------------------------------------------------------------ FMU state
    # slave_state.SnapshotState saves `_s` (inputs, outputs, Newmark state, time) and the
    # parameters below; the solvers' factorizations are pure functions of the parameters
    # and are kept.
    def _extra_state(self):
        return {"mode": self.mode, "omega": self.omega, "harmonics": self.harmonics,
                "junction_mass": self.junction_mass.copy(), "junction_damping": self.junction_damping.copy(),
                "transient": (self.transient_start, self.transient_rho_inf),
                "mass_from_input": self.mass_from_input}

    def _restore_extra(self, extra) -> None:
        self.mode, self.omega, self.harmonics = extra["mode"], extra["omega"], extra["harmonics"]
        if "junction_mass" in extra:
            self.junction_mass = extra["junction_mass"].copy()
        if "junction_damping" in extra:
            self.junction_damping = extra["junction_damping"].copy()
        if "transient" in extra:
            self.transient_start, self.transient_rho_inf = extra["transient"]
        self.mass_from_input = bool(extra.get("mass_from_input", False))
        if self._integrator is not None:      # re-sync the Newmark integrator with `_s`
            if self._s["integrator"] is None:
                self._integrator = None
            else:
                self._integrator.set_state(self._s["integrator"])
