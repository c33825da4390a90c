"""Tiny mock FMUs (pythonfmu) with the periodic interface of the junction contract.

The maps are linear, per Fourier coefficient, so the coupled fixed point is known in
closed form:

    rotor:    hub[L] = theta0 * A[L] + b * junction[c_L]     (L-th load <- L-th junction dof)
    fuselage: junction[c] = g * hub[L_c]

    fixed point:  junction = g theta0 A / (1 - g b),   hub = theta0 A / (1 - g b)

Plain iteration converges iff |g b| < 1, at the linear rate |g b|. Each build gets unique
module and class names (pythonfmu runs the first-loaded module of a given name). The
variable names come from the junction contract (helicosim_fmi.contract).
"""

from __future__ import annotations

import subprocess
import sys
import textwrap
import uuid
from pathlib import Path

from helicosim_fmi.contract import H_MAX, JUNCTION
from helicosim_fmi.contract import HUB_LOADS as HUB

# The mock slaves take the contract's names from helicosim_fmi (installed in the test
# environment, which hosts them), so they can never drift from the real FMUs'.
_COMMON = '''
import math, time
from pythonfmu import Fmi2Slave, Fmi2Causality, Fmi2Variability, Fmi2Initial
from pythonfmu.enums import Fmi2Status
from pythonfmu import Real, Integer, Boolean, String
from helicosim_fmi.contract import H_MAX, JUNCTION, HUB_LOADS as HUB, slot_names as names


def used(n):
    """indices of the coefficient slots that are used with n harmonics"""
    return [0] + list(range(1, n + 1)) + list(range(H_MAX + 1, H_MAX + 1 + n))


class _Base(Fmi2Slave):
    def _reg(self, var_cls, name, start, causality, variability=None, initial=None):
        self.v[name] = start
        kw = dict(causality=causality, getter=lambda: self.v[name],
                  setter=lambda x: self.v.__setitem__(name, x))
        if variability is not None:
            kw["variability"] = variability
        if initial is not None:
            kw["initial"] = initial
        self.register_variable(var_cls(name, start=start, **kw), nested=False)

    def par(self, var_cls, name, start):
        self._reg(var_cls, name, start, Fmi2Causality.parameter, Fmi2Variability.tunable)

    def inp(self, name):
        self._reg(Real, name, 0.0, Fmi2Causality.input, Fmi2Variability.continuous)

    def out(self, name, var_cls=Real, start=0.0):
        var = Fmi2Variability.continuous if var_cls is Real else Fmi2Variability.discrete
        self._reg(var_cls, name, start, Fmi2Causality.output, var, Fmi2Initial.exact)
'''

_ROTOR = '''
A = {A!r}
B = {b!r}
SLEEP = {sleep!r}
FAIL = {fail!r}
FLAP = {flap!r}
NEWTON_CONVERGED = {newton_converged!r}


class {cls}(_Base):
    author = "helicosim tests"
    description = "mock rotor: hub = theta0*A + b*junction"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.v = {{}}
        self.par(String, "mode", "transient")
        self.par(Real, "rotor.omega", 1.0)
        self.par(Integer, "rotor.blades", 3)
        self.par(Integer, "solver.harmonics", 7)
        self.par(Real, "flight.theta0", 0.0)
        self.par(String, "rotor.root.locked", "")
        self.par(String, "flight.inflow.model", "")
        for c in JUNCTION:
            for nm in names(f"junction.periodic.{{c}}"):
                self.inp(nm)
        for L in HUB:
            for nm in names(f"hub.periodic.{{L}}"):
                self.out(nm)
        for k in range(1, 9):
            for nm in names(f"blade{{k}}.periodic.flap"):
                self.out(nm)
        self.out("periodic.newton_iterations", Integer, 0)
        self.out("periodic.residual", Real, 0.0)
        self.out("periodic.converged", Boolean, False)
        for nm in ("rotor.thrust", "rotor.inflow_induced", "rotor.inflow_ratio", "rotor.mu"):
            self.out(nm)
        self.steps = 0

    def do_step(self, current_time, step_size):
        if SLEEP:
            time.sleep(SLEEP)
        if FAIL:
            self.log("mock rotor: blade 2 stalled beyond recovery (deliberate failure)",
                     status=Fmi2Status.error)
            raise RuntimeError("mock rotor exploded")
        if self.v["mode"] != "periodic":
            self.log(f"mock rotor: mode {{self.v['mode']!r}} is not supported", status=Fmi2Status.error)
            return False
        n = self.v["solver.harmonics"]
        th = self.v["flight.theta0"]
        idx = used(n)
        for i, (c, L) in enumerate(zip(JUNCTION, HUB)):
            x = names(f"junction.periodic.{{c}}")
            h = names(f"hub.periodic.{{L}}")
            for j in range(2 * H_MAX + 1):
                self.v[h[j]] = th * A[i][j] + B * self.v[x[j]] if j in idx else 0.0
        for k in range(1, self.v["rotor.blades"] + 1):
            f = names(f"blade{{k}}.periodic.flap")
            for j in range(2 * H_MAX + 1):
                self.v[f[j]] = th * FLAP[j] * k if j in idx else 0.0
        self.v["rotor.thrust"] = self.v["hub.periodic.Fz.mean"]
        self.v["rotor.mu"] = 0.0
        self.v["rotor.inflow_ratio"] = 0.05
        self.v["rotor.inflow_induced"] = 0.05
        self.v["periodic.newton_iterations"] = 3
        self.v["periodic.residual"] = 1e-12
        self.v["periodic.converged"] = NEWTON_CONVERGED
        self.steps += 1
        return True
'''

_FUSELAGE = '''
G = {g!r}


class {cls}(_Base):
    author = "helicosim tests"
    description = "mock fuselage: junction = g*hub"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.v = {{}}
        self.par(String, "mode", "transient")
        self.par(Real, "omega", 1.0)
        self.par(Integer, "harmonics", 7)
        for L in HUB:
            for nm in names(f"hub.periodic.{{L}}"):
                self.inp(nm)
            self.inp(f"hub.{{L}}")
        for c in JUNCTION:
            for nm in names(f"junction.periodic.{{c}}"):
                self.out(nm)
            for kind in ("disp", "vel", "acc"):
                self.out(f"junction.{{kind}}.{{c}}")

    def do_step(self, current_time, step_size):
        if self.v["mode"] != "periodic":
            self.log("mock fuselage: only periodic mode", status=Fmi2Status.error)
            return False
        idx = used(self.v["harmonics"])
        for c, L in zip(JUNCTION, HUB):
            x = names(f"junction.periodic.{{c}}")
            h = names(f"hub.periodic.{{L}}")
            for j in range(2 * H_MAX + 1):
                self.v[x[j]] = G * self.v[h[j]] if j in idx else 0.0
        return True
'''


def _build(source: str, cls: str, outdir: Path) -> Path:
    outdir = Path(outdir)
    src_dir = outdir / f"src_{cls}"
    src_dir.mkdir(parents=True, exist_ok=True)
    script = src_dir / f"{cls}.py"
    script.write_text(source)
    subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(script), "-d",
                    str(outdir), "--no-external-tool"], check=True, capture_output=True, text=True)
    fmu = outdir / f"{cls}.fmu"
    assert fmu.is_file(), fmu
    return fmu


def _unique(prefix: str) -> str:
    return f"{prefix}_{uuid.uuid4().hex[:10]}"


def coefficients_A() -> list[list[float]]:
    """A[L][slot]: a distinct, non-trivial value in every used slot (slot order: mean,
    cos_1..cos_16, sin_1..sin_16)."""
    return [[(1000.0 if j == 0 else 100.0) * (i + 1) + 7.0 * j + 3.0 * i * j
             for j in range(2 * H_MAX + 1)] for i in range(6)]


def flap_coefficients() -> list[float]:
    return [0.05] + [0.01 / k for k in range(1, H_MAX + 1)] + [-0.02 / k for k in range(1, H_MAX + 1)]


def build_rotor(outdir, b: float, sleep: float = 0.0, fail: bool = False,
                newton_converged: bool = True) -> Path:
    cls = _unique("MockRotor")
    src = _COMMON + _ROTOR.format(A=coefficients_A(), b=float(b), sleep=float(sleep),
                                  fail=bool(fail), flap=flap_coefficients(), cls=cls,
                                  newton_converged=bool(newton_converged))
    return _build(textwrap.dedent(src), cls, outdir)


def build_fuselage(outdir, g: float) -> Path:
    cls = _unique("MockFuselage")
    src = _COMMON + _FUSELAGE.format(g=float(g), cls=cls)
    return _build(textwrap.dedent(src), cls, outdir)
