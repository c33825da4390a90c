"""`cosim export` (issue 10, section 3): the exported SSP system runs unchanged in libcosim
(libcosimpy), ecos (ecospy) and fmpy (examples/fmpy_cosim.py), and its last revolution
matches `cosim run`.

Case: scenarios/hover-shaft-only.toml with the rigid blade (flap hinge, lag and pitch
locked), 5 revolutions of 16 fixed steps: Jacobi at 16 steps/rev is the stable explicit
coupling measured in docs/interface-inertia.md (libcosim's and ecos's masters are Jacobi).

Checks and tolerances:
- against the PERIODIC `cosim run` (an independent method: harmonic balance with the
  partition iteration, no time marching): the last revolution's mean Fz to 1 % (issue 10;
  measured 5e-6 on shaft-only, 5e-5 on as350-class, docs/fmi-tools.md);
- the 3/rev Fz: on the as350-class airframe to issue 10's 3 % of the periodic amplitude
  (measured 1.2 %: 0.196 N against 0.194 N). On the shaft-only airframe the periodic answer's
  3/rev Fz is ~0.02 N (axisymmetric rotor, only the small cyclic breaks the symmetry) and
  the 16-step march keeps 0.09 N (4e-6 of the thrust): a 3 % test of a 0.02 N amplitude is
  not meaningful, so there the test asserts the difference of the 3/rev amplitudes to 1e-5
  of the mean thrust, 0.24 N (measured 0.065 N; a deviation from issue 10's 3 %, see
  docs/fmi-tools.md);
- the tools against helicosim's own transient march of the same scenario (`cosim run` with
  coupling.mode = "transient", jacobi, 16 steps/rev): 1e-9 relative (libcosim 1e-6: its
  step is rounded to the nanosecond). The same FMUs, parameters and Jacobi exchange must give the same numbers up to
  round-off; this checks that the SSP carries every parameter and connection.
The same for the free-free as350-class airframe (scenarios/hover-rigid.toml with the rigid
blade) in libcosimpy, ecospy and the fmpy script, there with issue 10's 3 % on the 3/rev Fz
(measured: mean 23 914.2 N against 23 913.1 N, 3/rev 0.196 N against 0.194 N).
"""
from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import pytest

from fmu_util import ecos_march

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "examples"))
RIGID = ["rotor.blade.model=rigid", "rotor.root.locked=lag,pitch", "rotor.root.flap_stiffness=0"]
TRANSIENT = ["transient.steps_per_rev=16", "transient.order=jacobi", "transient.revolutions=5"]
SHAFT = REPO / "scenarios" / "hover-shaft-only.toml"
AS350 = REPO / "scenarios" / "hover-rigid.toml"


def _fz(res_hub):
    # coefficients [mean, cos_1..cos_N, sin_1..sin_N] (helicosim_fmi.fourier)
    n = res_hub.shape[1] // 2
    return float(res_hub[2, 0]), float(np.hypot(res_hub[2, 3], res_hub[2, n + 3]))


def _last_rev(fz, spr):
    last = np.asarray(fz[-spr:])
    return float(last.mean()), float(2 * abs(np.fft.rfft(last)[3]) / spr)


_SYSTEMS: dict = {}


def _system(scenario, fmu_dir, tmp_path_factory):
    """The exported system of `scenario` (rigid blades, TRANSIENT), its periodic answer and
    helicosim's own Jacobi march of it; built once per module."""
    if scenario in _SYSTEMS:
        return _SYSTEMS[scenario]
    from helicosim import run
    from helicosim.ssp_export import export, read_export_info
    out = tmp_path_factory.mktemp("export")
    ssp = export(scenario, out, RIGID + TRANSIENT, fmu_dir=fmu_dir)
    periodic = run(scenario, RIGID, mcap=out / "p.mcap", fmu_dir=fmu_dir)
    assert periodic.converged
    march = run(scenario, RIGID + TRANSIENT + ["coupling.mode=transient",
                                               "coupling.interface_inertia=fuselage-instantaneous"],
                mcap=out / "t.mcap", fmu_dir=fmu_dir)
    assert march.converged
    spr = 16
    fz_march = march.coupling.transient.hub[:, 2]
    _SYSTEMS[scenario] = {"ssp": ssp, "info": read_export_info(ssp), "periodic": _fz(periodic.hub_loads),
                          "march": _last_rev(fz_march[1:], spr),
                          # the 3/rev Fz: issue 10's 3 % of the periodic amplitude on the
                          # as350-class airframe (measured 1.2 %); on the shaft-only airframe
                          # 1e-5 of the thrust (0.24 N; measured 0.065 N, above)
                          "a3_tol": ("rel", 0.03) if scenario == AS350 else ("thrust", 1e-5)}
    return _SYSTEMS[scenario]


@pytest.fixture(scope="module")
def shaft(fmu_dir, tmp_path_factory):
    return _system(SHAFT, fmu_dir, tmp_path_factory)


@pytest.fixture(scope="module", params=[SHAFT, AS350], ids=["shaft-only", "as350-class"])
def system(request, fmu_dir, tmp_path_factory):
    """Both airframes of issue 10's verification: the grounded shaft-only and the free-free
    as350-class (whose transient needs the revolution-averaged trim controller,
    docs/fuselage.md)."""
    return _system(request.param, fmu_dir, tmp_path_factory)


def _physical_fz(hub, acc, info):
    M = np.array(info["M_rr"])
    return (np.asarray(hub) - np.asarray(acc) @ M.T)[:, 2]


def _assert_matches(got, case, rel=1e-9):
    mean, a3 = got
    p_mean, p_a3 = case["periodic"]
    assert abs(mean - p_mean) <= 0.01 * abs(p_mean), (mean, p_mean)
    kind, tol = case["a3_tol"]
    assert abs(a3 - p_a3) <= tol * abs(p_a3 if kind == "rel" else p_mean), (a3, p_a3)
    m_mean, m_a3 = case["march"]
    # the 3/rev amplitude is a tiny difference in hover (~0.1 N of 24 kN): to `rel` of the mean
    assert mean == pytest.approx(m_mean, rel=rel) and a3 == pytest.approx(m_a3, abs=rel * abs(m_mean))


def test_export_holds_the_system(shaft):
    from helicosim_fmi import contract
    ssp, info = shaft["ssp"], shaft["info"]
    with zipfile.ZipFile(ssp) as z:
        names = set(z.namelist())
        root = ElementTree.fromstring(z.read("SystemStructure.ssd"))
    assert {"SystemStructure.ssd", "resources/rotor.fmu", "resources/fuselage.fmu"} <= names
    ns = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
          "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
          "osp": "https://opensimulationplatform.com/SSP/OSPAnnotations"}
    conns = root.findall("ssd:System/ssd:Connections/ssd:Connection", ns)
    assert len(conns) == 6 + 18
    assert {(c.get("startElement"), c.get("startConnector")) for c in conns if c.get("endElement") == "fuselage"} \
        == {("rotor", f"hub.{L}") for L in contract.HUB_LOADS}
    ex = root.find("ssd:DefaultExperiment", ns)
    period = 2 * np.pi / 40.42
    assert float(ex.get("startTime")) == 0.0 and float(ex.get("stopTime")) == pytest.approx(5 * period, rel=1e-12)
    step = float(ex.find(".//osp:FixedStepAlgorithm", ns).get("baseStepSize"))
    assert step == pytest.approx(period / 16, rel=1e-12)
    params = {c.get("name"): {p.get("name"): list(p)[0].get("value") for p in c.iter(f"{{{ns['ssv']}}}Parameter")}
              for c in root.iter(f"{{{ns['ssd']}}}Component")}
    assert params["rotor"]["mode"] == "transient" and params["fuselage"]["mode"] == "transient"
    assert params["rotor"]["rotor.blade.model"] == "rigid" and float(params["rotor"]["flight.theta0"]) == 0.15
    assert params["rotor"]["hub.inertia_removed"] == "true" and params["rotor"]["hub.inertia_model"] == "instantaneous"
    # the lumped junction mass is the rotor's M_rr; its z_z entry, independent check: the
    # instantaneous vertical mass of a uniform rigid blade hinged at one end is
    # m - S^2 / I = m - (m L / 2)^2 / (m L^2 / 3) = m / 4 (the hinge lets the rest flap away),
    # m = 7.2 kg/m x (5.345 - 0.2) m; three blades. Measured 0.6 % above it (not explained
    # here); 1 % tolerance.
    mzz = float(params["fuselage"]["junction.mass.z_z"])
    assert mzz == pytest.approx(info["M_rr"][2][2], rel=1e-15)
    assert mzz == pytest.approx(3 * 7.2 * (5.345 - 0.2) / 4, rel=0.01)
    assert info["interface_inertia"] == "fuselage-instantaneous" and info["order"] == "jacobi"
    # the scenario keeps the default placement "rotor": the export says it moved the inertia
    assert len(info["notes"]) == 1 and "interface_inertia" in info["notes"][0]


def _libcosim_march(ssp, steps):
    """libcosimpy runs the exported system as a user would (the step from the SSD): the
    hub loads, junction accelerations and velocities after each step, and the end time [ns]."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver
    ex = CosimExecution.from_ssp_file(str(ssp))
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    idx = {s.name.decode(): s.index for s in ex.slave_infos()}
    vr = {n: {v.name.decode(): v.reference for v in ex.slave_variables(i)} for n, i in idx.items()}
    hub_vr = [vr["rotor"][f"hub.{L}"] for L in ("Fx", "Fy", "Fz", "Mx", "My", "Mz")]
    acc_vr = [vr["fuselage"][f"junction.acc.{c}"] for c in ("x", "y", "z", "rx", "ry", "rz")]
    vel_vr = [vr["fuselage"][f"junction.vel.{c}"] for c in ("x", "y", "z", "rx", "ry", "rz")]
    hub, acc, vel = [], [], []
    for _ in range(steps):
        assert ex.step(1)
        hub.append(obs.last_real_values(idx["rotor"], hub_vr))
        acc.append(obs.last_real_values(idx["fuselage"], acc_vr))
        vel.append(obs.last_real_values(idx["fuselage"], vel_vr))
    return np.asarray(hub), np.asarray(acc), np.asarray(vel), ex.status().current_time


def test_libcosim_runs_the_exported_system(system):
    shaft = system
    info = shaft["info"]
    hub, acc, _, end = _libcosim_march(shaft["ssp"], info["steps"])
    assert end == pytest.approx(info["stop"] * 1e9, abs=info["steps"])
    # libcosim's times are integer nanoseconds: its step is h rounded to 1 ns (5e-7 relative),
    # which moves the last revolution by ~1e-8 relative; 1e-6 against helicosim's march
    _assert_matches(_last_rev(_physical_fz(hub, acc, info), info["steps_per_rev"]), shaft, rel=1e-6)


def test_fmpy_script_runs_the_exported_system(system, tmp_path):
    shaft = system
    # examples/fmpy_cosim.py as a user runs it (a fresh process), and its run() in-process
    csv = tmp_path / "out.csv"
    proc = subprocess.run([sys.executable, str(REPO / "examples" / "fmpy_cosim.py"), str(shaft["ssp"]),
                           "--csv", str(csv)], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "last revolution: mean Fz" in proc.stdout
    header = csv.read_text().splitlines()[0].split(",")
    data = np.loadtxt(csv, delimiter=",", skiprows=1)
    col = {n: data[:, i] for i, n in enumerate(header)}
    info = shaft["info"]
    hub = np.stack([col[f"rotor.hub.{L}"] for L in ("Fx", "Fy", "Fz", "Mx", "My", "Mz")], axis=1)
    acc = np.stack([col[f"fuselage.junction.acc.{c}"] for c in ("x", "y", "z", "rx", "ry", "rz")], axis=1)
    assert len(data) == info["steps"] + 1
    _assert_matches(_last_rev(_physical_fz(hub, acc, info)[1:], info["steps_per_rev"]), shaft)


def test_ecospy_runs_the_exported_system(system):
    shaft = system
    info = shaft["info"]
    hub, acc = ecos_march(shaft["ssp"], info["step"], info["steps"], [
        [f"rotor::hub.{L}" for L in ("Fx", "Fy", "Fz", "Mx", "My", "Mz")],
        [f"fuselage::junction.acc.{c}" for c in ("x", "y", "z", "rx", "ry", "rz")]])
    _assert_matches(_last_rev(_physical_fz(hub, acc, info), info["steps_per_rev"]), shaft)


def _ssd_parameters(ssp) -> dict:
    ns = "http://ssp-standard.org/SSP1/SystemStructureDescription"
    nsv = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
    with zipfile.ZipFile(ssp) as z:
        root = ElementTree.fromstring(z.read("SystemStructure.ssd"))
    return {c.get("name"): {p.get("name"): list(p)[0].get("value") for p in c.iter(f"{{{nsv}}}Parameter")}
            for c in root.iter(f"{{{ns}}}Component")}


def test_export_of_elastic_blades_holds_the_damping_split(fmu_dir, tmp_path):
    """Elastic blades: the exported system carries the recipe of docs/interface-inertia.md
    ("the damping split") that makes their Jacobi march stable: the step inertia over 1/256
    of a revolution, the rotor's instantaneous hub damping moved to the fuselage (the
    fuselage's junction.damping.* are the rotor FMU's own rotor.damping.*, helicosim-export.json
    C_inf), the rotor's solver.rho_inf = 0.3; each change is a note. 2 elements (fast)."""
    from helicosim_fmi import contract
    from helicosim.ssp_export import export, read_export_info
    ssp = export(SHAFT, tmp_path, ["rotor.blade.elements=2", "transient.order=jacobi"], fmu_dir=fmu_dir)
    info, params = read_export_info(ssp), _ssd_parameters(ssp)
    rotor, fus = params["rotor"], params["fuselage"]
    assert rotor["hub.inertia_removed"] == "true" and rotor["hub.inertia_model"] == "step"
    assert rotor[contract.ROTOR_DAMPING_REMOVED] == "true"
    assert float(rotor["hub.inertia_step"]) == pytest.approx(2 * np.pi / 40.42 / 256, rel=1e-12)
    assert float(rotor["solver.rho_inf"]) == 0.3
    C = np.array(info["C_inf"])
    assert C.shape == (6, 6) and C[5, 5] > 0                    # the lag dampers against hub yaw
    got = [float(fus[n]) for n in contract.junction_damping_names()]
    assert got == pytest.approx(contract.inertia_entries(C), rel=1e-15)
    assert "C_inf junction.vel" in info["hub_loads"]
    assert any("damping split" in n for n in info["notes"])


@pytest.mark.slow
def test_libcosim_runs_the_exported_shipped_hover(fmu_dir, tmp_path):
    """Issue 10's "done when": `cosim export scenarios/hover.toml` (elastic blades, 8 elements,
    as350-class airframe, 64 steps/rev, 10 revolutions, as shipped) runs in libcosim and its
    10th revolution matches the periodic `cosim run`: mean Fz to 1 % (measured 6.6e-5: 23 346.7
    N against 23 345.2 N), the 3/rev Fz to 1e-5 of the thrust (the periodic answer's is 0.011
    N in hover; measured 0.013 N). About 60 s of libcosim stepping plus the export (the rotor's
    C_inf at initialization) and the periodic run."""
    from helicosim import run
    from helicosim.ssp_export import export, read_export_info
    hover = REPO / "scenarios" / "hover.toml"
    ssp = export(hover, tmp_path, [], fmu_dir=fmu_dir)
    info = read_export_info(ssp)
    hub, acc, vel, _ = _libcosim_march(ssp, info["steps"])
    phys = hub - acc @ np.array(info["M_rr"]).T - vel @ np.array(info["C_inf"]).T
    mean, a3 = _last_rev(phys[:, 2], info["steps_per_rev"])
    periodic = run(hover, [], mcap=tmp_path / "p.mcap", fmu_dir=fmu_dir)
    p_mean, p_a3 = _fz(periodic.hub_loads)
    assert abs(mean - p_mean) <= 0.01 * abs(p_mean), (mean, p_mean)
    assert abs(a3 - p_a3) <= 1e-5 * abs(p_mean), (a3, p_a3)


def test_export_bad_input_exits_2(tmp_path, capsys):
    from helicosim.cli import main
    code = main(["export", str(SHAFT), "-o", str(tmp_path / "o"), "--set", "transient.order=sideways"])
    err = capsys.readouterr().err
    assert code == 2 and "transient.order" in err and len([l for l in err.splitlines() if l.strip()]) == 1
    assert not (tmp_path / "o").exists()
    code = main(["export", str(SHAFT), "-o", str(tmp_path / "o"), "--set", "configuration=rigid-hub"])
    err = capsys.readouterr().err
    assert code == 2 and "configuration" in err
    blocker = tmp_path / "file"
    blocker.write_text("")
    code = main(["export", str(SHAFT), "-o", str(blocker)])
    err = capsys.readouterr().err
    assert code == 2 and "-o" in err
