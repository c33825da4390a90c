"""The rotor's instantaneous hub damping moved to the fuselage (coupling.interface_damping).

docs/interface-inertia.md, "Elastic blades in a Jacobi march": the rotor FMU computes C_inf
(hub_inertia.instantaneous_damping: the s^1 term of its hub impedance's high-frequency
expansion), outputs it (rotor.damping.*) and, with hub.damping_removed, exchanges hub loads
+ C_inf v_junction; the fuselage FMU carries C_inf as a lumped damper at the junction
(junction.damping.*). Checked here: C_inf against a closed form (flap-hinged rigid blades
with a flap damper in vacuum), the rotor FMU removing exactly that term, the periodic answer
unchanged (the same equations, split differently: 1e-9), and (slow) the explicit Jacobi
march of elastic blades stable where it was not: the linearized revolution map and an FMU
march.
"""
from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest
from helicosim_fmi import contract

import helicosim

REPO = Path(__file__).resolve().parents[1]
SHAFT = REPO / "scenarios" / "hover-shaft-only.toml"
RIGID_DAMPED = ["rotor.blade.model=rigid", "rotor.root.locked=lag,pitch", "rotor.root.flap_stiffness=0",
                "rotor.root.flap_damping=2000"]


def _model(overrides, scenario=SHAFT):
    from helicosim.scenario import load_scenario, rotor_parameters
    from helicosim_rotor.parameters import validate
    from helicosim_rotor.rotor import RotorModel
    s = load_scenario(scenario, list(overrides), purpose="run")
    return RotorModel(validate({k: v for k, v in rotor_parameters(s).items() if v is not None})), s


def test_instantaneous_damping_closed_form():
    # Rigid uniform blades (m' over L = R - e from the flap hinge at e), a flap damper c, no
    # air: at infinite frequency the blade's inertia holds it, so a hub rotation rate w about
    # the blade's hinge axis gives the relative flap rate -(1 + e S / I) w (S = m' L^2 / 2,
    # I = m' L^3 / 3 about the hinge); the damper's moment c (1 + e S / I) and the hinge force
    # its s^1 acceleration makes, S c / I, at the arm e: c (1 + e S / I)^2 about the hinge
    # axis, summed over 3 blades (sum of e_t e_t^T = 3/2 in x, y): roll and pitch
    # 3/2 c (1 + e S / I)^2; a vertical hub velocity: 3 c (S / I)^2; nothing else (no lag,
    # no air). Forward differences of 1e-6 on linear terms: 1e-6 relative.
    from helicosim_rotor.hub_inertia import instantaneous_damping
    m, s = _model(RIGID_DAMPED + ["flight.density=0"])
    C = instantaneous_damping(m)
    c, e = 2000.0, m.blade.e
    L, mp = s["rotor.radius"] - e, s["rotor.blade.mass_per_length"]
    S, I = mp * L ** 2 / 2, mp * L ** 3 / 3
    expect = np.diag([0.0, 0.0, 3 * c * (S / I) ** 2, 1.5 * c * (1 + e * S / I) ** 2,
                      1.5 * c * (1 + e * S / I) ** 2, 0.0])
    assert np.max(np.abs(C - expect)) <= 1e-6 * np.max(np.abs(expect)), (C, expect)
    assert np.allclose(C, C.T)


def test_rotor_fmu_removes_exactly_the_damping_term(rotor_fmu):
    # two rotor FMUs, one with hub.damping_removed: their hub loads differ by C_inf
    # v_junction exactly (periodic: C_inf times the junction velocity coefficients; transient:
    # C_inf junction.vel), to round-off
    from helicosim.fmu import Fmu
    from helicosim_fmi import fourier
    n, omega = 8, 40.42
    base = {"rotor.blade.model": "rigid", "rotor.root.flap_damping": 2000.0, "solver.harmonics": n}
    junction = np.zeros((6, 2 * n + 1))
    junction[2, 3], junction[3, n + 3] = 1e-3, 2e-4
    out, C = {}, {}
    for removed in (False, True):
        with Fmu(rotor_fmu, role="rotor") as r:
            r.set_parameters({"mode": "periodic", **base, contract.ROTOR_DAMPING_REMOVED: removed})
            r.initialize(0.0)
            C[removed] = contract.inertia_matrix([r.get(nm) for nm in contract.rotor_damping_names()])
            r.real_group(contract.junction_slot_names(n)).set(junction)
            r.do_step(0.0, 2 * np.pi / omega)
            out[removed] = r.real_group(contract.hub_slot_names(n)).get().reshape(6, -1)
    assert np.all(C[False] == 0.0) and C[True][3, 3] > 1000.0, C     # computed only when asked
    expect = C[True] @ fourier.derivative(junction, omega, 1)
    assert np.max(np.abs(out[True] - out[False] - expect)) <= 1e-9 * np.max(np.abs(expect))
    vel = np.array([0.1, -0.2, 0.3, 0.01, 0.02, -0.03])
    hub = {}
    for removed in (False, True):
        with Fmu(rotor_fmu, role="rotor") as r:
            r.set_parameters({"mode": "transient", **base, contract.ROTOR_DAMPING_REMOVED: removed})
            r.initialize(0.0)
            r.set_parameters({f"junction.vel.{c}": v for c, v in zip(contract.JUNCTION, vel)})
            r.do_step(0.0, 1e-3)
            hub[removed] = np.array([r.get(f"hub.{L}") for L in contract.HUB_LOADS])
    assert np.max(np.abs(hub[True] - hub[False] - C[True] @ vel)) <= 1e-9 * np.max(np.abs(C[True] @ vel))


@pytest.mark.parametrize("path, overrides", [
    pytest.param("scenarios/hover-rigid.toml", ["rotor.root.flap_damping=2000"], id="hover-rigid-flap-damper"),
    pytest.param("scenarios/hover-shaft-only.toml", ["rotor.blade.elements=4", "solver.steps_per_rev=24"],
                 id="hover-shaft-only-elastic", marks=pytest.mark.slow),
])
def test_periodic_answer_unchanged_by_the_damping_split(path, overrides, fmu_dir, tmp_path):
    # the same coupled equations (the damper moved from the rotor's hub loads to the
    # fuselage's junction), converged to 1e-12 as in test_interface_inertia.py; with the
    # instantaneous inertia and damping on the fuselage against everything in the rotor: hub
    # loads and junction motion to 1e-9 of their scale (hover-rigid with a flap damper; the
    # elastic blade with its lag dampers, slow)
    runs = {}
    common = list(overrides) + ["coupling.tolerance=1e-12", "coupling.max_iterations=150",
                                "coupling.acceleration=iqn-ils", "solver.newton_tolerance=1e-13"]
    for name, sets in (("rotor", ["coupling.interface_inertia=rotor"]),
                       ("fuselage", ["coupling.interface_inertia=fuselage-instantaneous",
                                     "coupling.interface_damping=true"])):
        runs[name] = helicosim.run(REPO / path, common + sets,
                                   mcap=tmp_path / f"{name}.mcap", fmu_dir=fmu_dir)
        assert runs[name].converged, runs[name].message
    a, b = runs["rotor"], runs["fuselage"]
    for x, y in ((a.hub_loads, b.hub_loads), (a.junction, b.junction)):
        scale = np.max(np.abs(x), axis=1, keepdims=True) + 1e-300
        assert np.max(np.abs(x - y) / scale) <= 1e-9
    assert abs(a.scalars["rotor.thrust"] - b.scalars["rotor.thrust"]) <= 1e-9 * abs(a.scalars["rotor.thrust"])
    from mcap.reader import make_reader
    with open(tmp_path / "fuselage.mcap", "rb") as f:
        meta = {m.name: m.metadata for m in make_reader(f).iter_metadata()}
    assert meta["helicosim.interface_damping"]["moved"] == "True"


def test_damping_split_needs_an_inertia_split(rotor_fmu):
    from helicosim import interface_inertia
    from helicosim.fmu import Fmu
    with Fmu(rotor_fmu, role="rotor") as r:
        moved, note = interface_inertia.choose_damping(True, False, r, None)
    assert not moved and "interface-inertia split" in note


def _bench():
    spec = importlib.util.spec_from_file_location("bench_transient_linear", REPO / "bench" / "bench_transient_linear.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_elastic_jacobi_linear_revolution_map_two_elements():
    # CI-sized (about 20 s): elastic blades of 2 elements, shaft-only, 32 steps/rev, rotor and
    # fuselage rho_inf 0.3, the instantaneous inertia on the fuselage. The per-step radius of
    # one revolution's map: Jacobi grows without the damping split (measured 1.79 a step)
    # and is stable with it (0.9937, the physical 0.41/rev mode; Gauss-Seidel 0.9953)
    b = _bench()
    D, meta = b.rotor_jacobian(SHAFT, ["rotor.blade.elements=2"], 32, 0.3)
    NR, Minst, C = meta["NR"], meta["Minst"], meta["Cinf"]
    out = {}
    for name, Cj in (("undamped", None), ("damped", C)):
        AF, Ju = b.fuselage_map(meta["airframe"], Minst, 0.3, meta["h"], Cj)
        out[name] = b.revolution_radii(b.with_inertia(D, NR, Minst, Minst, Cj), NR, AF, Ju, 32, passes=())
    assert out["undamped"]["jacobi"][0] > 1.5, out["undamped"]
    assert out["damped"]["jacobi"][0] < 0.999 and out["damped"]["gauss-seidel"][0] < 0.999, out["damped"]
    assert out["damped"]["implicit"][0] < 1.0


@pytest.mark.slow
def test_elastic_jacobi_linear_revolution_map():
    # elastic blades (4 elements), shaft-only, 64 steps/rev, rotor and fuselage rho_inf 0.3
    # (about 90 s): the per-step radius of one revolution's product of step maps (the rotor
    # turning; the frozen map at t = 0 missed the in-plane 3/rev mode, measured against the
    # FMU marches). Without the damping split Jacobi grows (the hub's yaw on the lag dampers,
    # 1.56 a step); with the step inertia over a quarter step and the damping both orders are
    # stable (largest mode the physical 0.41/rev one, 0.9977 / 0.9981); with the full-step
    # inertia and the damping the in-plane 3/rev mode grows (1.0039 a step: the FMU march
    # grew 1.27 a revolution = 1.0037 a step)
    from helicosim_rotor.hub_inertia import step_inertia
    b = _bench()
    D, meta = b.rotor_jacobian(SHAFT, ["rotor.blade.elements=4"], 64, 0.3)
    NR, Minst, C = meta["NR"], meta["Minst"], meta["Cinf"]
    out = {}
    for name, M, Cj in (("quarter", step_inertia(meta["model"], meta["h"] / 4), C),
                        ("quarter-undamped", step_inertia(meta["model"], meta["h"] / 4), None),
                        ("full", step_inertia(meta["model"], meta["h"]), C)):
        AF, Ju = b.fuselage_map(meta["airframe"], M, 0.3, meta["h"], Cj)
        out[name] = b.revolution_radii(b.with_inertia(D, NR, Minst, M, Cj), NR, AF, Ju, 64, passes=())
    assert out["quarter"]["jacobi"][0] < 0.999 and out["quarter"]["gauss-seidel"][0] < 0.999, out["quarter"]
    assert out["quarter-undamped"]["jacobi"][0] > 1.1, out["quarter-undamped"]
    assert out["full"]["jacobi"][0] > 1.002, out["full"]


@pytest.mark.slow
def test_elastic_jacobi_fmu_march_is_stable(fmu_dir, tmp_path):
    # the FMU march (helicosim.run, coupling.mode = transient, Jacobi, 64 steps/rev, elastic
    # blades with 4 elements, rotor solver.rho_inf = 0.3): with the damping split and the
    # quarter-step inertia 6 revolutions complete and the last revolution's hub loads are
    # within 1e-2 of the periodic answer (relative to the largest force / moment coefficient;
    # measured after 12 revolutions in docs/interface-inertia.md); without the damping split
    # the same march diverges (exit 3 in cosim run: not converged)
    sc = tmp_path / "t.toml"
    sc.write_text(SHAFT.read_text().replace('"../fmus/', f'"{REPO}/fmus/') + "\n")
    sets = ["rotor.blade.elements=4", "solver.rho_inf=0.3", "coupling.mode=transient",
            "coupling.interface_inertia=fuselage-step", "transient.inertia_step_fraction=0.25",
            "transient.revolutions=6", "transient.steps_per_rev=64", "transient.order=jacobi"]
    r = helicosim.run(sc, sets + ["coupling.interface_damping=true", "transient.compare_periodic=true"],
                      mcap=tmp_path / "d.mcap", summary=tmp_path / "d.json", fmu_dir=fmu_dir)
    assert r.converged, r.message
    tr = json.loads((tmp_path / "d.json").read_text())["transient"]
    assert tr["interface_damping"] is True
    assert max(tr["periodic"]["hub_loads_difference"].values()) < 1e-2, tr["periodic"]
    r = helicosim.run(sc, sets, mcap=tmp_path / "u.mcap", fmu_dir=fmu_dir)
    assert not r.converged


def test_quasi_static_axial_dofs_move_their_mass_with_the_hub():
    # solver.quasi_static = "axial" (transient only): the elastic blade's extension DOFs lose
    # their relative inertia, so in a sudden in-plane hub acceleration each blade's mass follows
    # the hub radially (the tangential part hangs on the lag hinge): the instantaneous x, y
    # inertia becomes sum cos^2 psi_k = 3/2 of one blade's mass (M_rr x / 3), against 0.91 kg
    # with the axial DOFs free; 1 % (the hinge offset's small tangential share). The
    # periodic mode ignores the option: the same periodic solution to round-off.
    from helicosim_rotor.hub_inertia import effective_inertia, model_inertia
    m, _ = _model(["rotor.blade.elements=4", "solver.quasi_static=axial"])
    blade_mass = model_inertia(m)[0, 0] / 3
    Mi = effective_inertia(m, None)
    assert Mi[0, 0] == pytest.approx(1.5 * blade_mass, rel=0.01) and Mi[1, 1] == pytest.approx(Mi[0, 0])
    free, _ = _model(["rotor.blade.elements=4"])
    assert effective_inertia(free, None)[0, 0] < 1.0
    a, b = m.solve_periodic(), free.solve_periodic()
    assert a.success and b.success
    assert np.max(np.abs(a.hub_loads - b.hub_loads)) <= 1e-12 * np.max(np.abs(b.hub_loads))
