"""The linearized coupled step map (bench/bench_transient_linear.py) against the FMU marches.

The bench differentiates the rotor's and the fuselage's transient steps in process and
assembles the explicit coupling's one-step maps; its verdicts (spectral radius > 1: the
march grows) are checked here against what the FMU marches through FMI measured
(docs/interface-inertia.md's stability table; another program path: fmpy, the FMUs'
own state, no linearization).
"""
from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
SCENARIO = REPO / "scenarios" / "hover-shaft-only.toml"
RIGID = ["rotor.blade.model=rigid", "rotor.root.locked=lag,pitch", "rotor.root.flap_stiffness=0"]


def _bench():
    spec = importlib.util.spec_from_file_location("bench_transient_linear", REPO / "bench" / "bench_transient_linear.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _radii(overrides, spr, rho_rotor, rho_fus):
    b = _bench()
    D, meta = b.rotor_jacobian(SCENARIO, overrides, spr, rho_rotor)
    AF, Ju = b.fuselage_map(meta["airframe"], meta["Minst"], rho_fus, meta["h"])
    return {k: b.radius(J, spr) for k, J in b.coupled_maps(D, meta["NR"], AF, Ju).items()}, meta


def test_rigid_blades_linear_map_matches_the_marches():
    # rigid blades, the instantaneous inertia moved, 64 steps/rev. FMU marches: Jacobi with
    # the average-acceleration fuselage (rho_inf 1) fails in 3 revolutions (the hub's
    # roll/pitch rocking on the mast at 18/rev); with rho_inf 0.3 Jacobi and Gauss-Seidel
    # are stable. Linear map: Jacobi rho_inf 1 grows 1.064 a step at 17.98/rev; the stable
    # cases' largest mode is the slow yaw one (0.9995 at 0.54/rev). The instantaneous
    # inertia, independent check: a uniform rigid blade hinged at one end has the
    # instantaneous vertical mass m / 4 (3 blades, 7.2 kg/m over 5.145 m; 1 % as in
    # tests/hosts/test_ssp_export.py).
    r1, meta = _radii(RIGID, 64, 0.9, 1.0)
    z, f = r1["jacobi"]
    assert z > 1.03 and 16 < f < 20, (z, f)
    r3, _ = _radii(RIGID, 64, 0.9, 0.3)
    for order in ("jacobi", "gauss-seidel"):
        assert r3[order][0] < 1.0, (order, r3[order])
    assert meta["Minst"][2, 2] == pytest.approx(3 * 7.2 * (5.345 - 0.2) / 4, rel=0.01)


@pytest.mark.slow
def test_elastic_blades_linear_map_matches_the_marches():
    # elastic blades (4 elements), 64 steps/rev, fuselage rho_inf 0.3 (about 50 s a case).
    # FMU marches: Gauss-Seidel with the rotor's rho_inf 0.9 fails at 0.09 s, with 0.3 it
    # is stable (12 revolutions); Jacobi with 0.3 fails at 0.087 s. Linear map: 1.26 a step
    # at 20/rev, 0.998 (the physical 0.41/rev mode), 1.56 at 13/rev; the implicit map is
    # stable in both (the coupled equations are; the explicit coupling is not).
    r9, meta = _radii(["rotor.blade.elements=4"], 64, 0.9, 0.3)
    assert r9["gauss-seidel"][0] > 1.1 and 18 < r9["gauss-seidel"][1] < 23, r9["gauss-seidel"]
    assert r9["implicit"][0] < 1.0
    r3, _ = _radii(["rotor.blade.elements=4"], 64, 0.3, 0.3)
    assert r3["gauss-seidel"][0] < 1.0 and r3["jacobi"][0] > 1.2 and r3["implicit"][0] < 1.0, r3
    # almost nothing of the elastic rotor is instantaneous (the blade hangs on its hinges,
    # its axial DOFs free): below 1 kg in x, y against the rigid blades' 112 kg
    assert np.all(np.diag(meta["Minst"])[:2] < 1.0)
