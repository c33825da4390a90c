"""Helpers for tests that drive one FMU directly (no master), built on the master's
driver `helicosim.fmu.Fmu` (its single process-wide logger callback records each
instance's messages in `Fmu.log` / `Fmu.errors`; no fmpy callback code here).

Importable as `fmu_util` from every test: pytest puts tests/ on sys.path for the
rootdir conftest (tests/conftest.py). State handling (fmi2Get/Set/Serialize/
DeSerialize/FreeFMUstate) goes through `Fmu.slave`, fmpy's FMU2Slave: `Fmu` has no
state methods of its own.
"""
from __future__ import annotations

from helicosim.fmu import Fmu


def open_fmu(path, params: dict | None = None, role: str = "fmu", name: str | None = None) -> Fmu:
    """Instantiate `path`, set `params` by name (converted to their modelDescription
    types) and initialize; the caller closes it."""
    fmu = Fmu(path, role=role, instance_name=name)
    try:
        fmu.set_parameters(params or {}, only_existing=False)
        fmu.initialize()
    except BaseException:
        fmu.close()
        raise
    return fmu


def get_reals(fmu: Fmu, names) -> list[float]:
    """Values of the Real variables `names`, in order."""
    return fmu.real_group(names).get().tolist()


def set_reals(fmu: Fmu, values: dict) -> None:
    """Set Real variables by name."""
    fmu.real_group(list(values)).set([float(v) for v in values.values()])


def ecos_march(ssp, step: float, steps: int, names: list[list[str]]) -> list[list[list[float]]]:
    """An exported SSP system marched `steps` steps of `step` in ecos (ecospy): for each list
    of "component::variable" names in `names`, its values after every step. Skips the test
    when ecospy does not load (it needs Debian's libtbb12)."""
    import pytest
    try:
        from ecospy.EcosSimulation import EcosSimulation
    except Exception as exc:
        pytest.skip(f"ecospy does not load here: {type(exc).__name__}: {exc}")
    sim = EcosSimulation(step_size=step, ssp_path=str(ssp))
    sim.init(parameter_set="initial")
    out: list[list[list[float]]] = [[] for _ in names]
    try:
        for _ in range(steps):
            sim.step(1)
            for rows, group in zip(out, names):
                rows.append([sim.get_real(n) for n in group])
    finally:
        sim.terminate()
        sim.free()
    return out
