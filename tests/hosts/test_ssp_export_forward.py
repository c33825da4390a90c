"""`cosim export` of a FORWARD-flight scenario (docs/interface-inertia.md, forward flight):
the exported system exchanges the rotor's current inertia every step (rotor.inertia.* ->
junction.mass_input.*, 21 more connections, junction.mass_from_input = true on the
fuselage), and libcosim (libcosimpy), ecos (ecospy) and fmpy (examples/fmpy_cosim.py) run it without a
master that knows about it.

Case: scenarios/forward-shaft-only.toml with the rigid blade, Jacobi (libcosim's master) at
16 steps/rev, 5 revolutions: the bounded Jacobi march measured there (with the fuselage's
transient.rho_inf = 0, which the export sets). Checks and tolerances:
- the tools against helicosim's own Jacobi march of the same system (`cosim run`,
  coupling.mode = "transient", coupling.interface_inertia = "fuselage-current"): 1e-5
  of the largest load for libcosim (its step is rounded to the nanosecond, 5e-7 relative,
  and the lightly damped in-plane response carries that from 4e-9 at the first step to
  3e-6 at the 80th, measured), 1e-9 for ecos and the fmpy script (the same exchange in
  double precision: round-off only);
- against the PERIODIC `cosim run` (harmonic balance, no time march): the last revolution's
  mean Fz to 3 % (measured 1.9 % after 5 revolutions, 1.3 % after 40: the explicit coupling
  and the zero-order hold of the junction motion are O(h), and 16 steps/rev is coarse for
  the near-resonant in-plane response; the in-plane 3/rev loads are not asserted, they are
  off by up to 95 % at this step, docs/interface-inertia.md).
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
from helicosim_fmi import contract

REPO = Path(__file__).resolve().parents[2]
RIGID = ["rotor.blade.model=rigid", "rotor.root.locked=lag,pitch", "rotor.root.flap_stiffness=0"]
TRANSIENT = ["transient.steps_per_rev=16", "transient.order=jacobi", "transient.revolutions=5"]
SCENARIO = REPO / "scenarios" / "forward-shaft-only.toml"
SPR = 16


@pytest.fixture(scope="module")
def forward(fmu_dir, tmp_path_factory):
    from helicosim import run
    from helicosim.ssp_export import export, read_export_info
    out = tmp_path_factory.mktemp("export-forward")
    ssp = export(SCENARIO, out, RIGID + TRANSIENT, fmu_dir=fmu_dir)
    periodic = run(SCENARIO, RIGID, mcap=out / "p.mcap", fmu_dir=fmu_dir)
    assert periodic.converged
    march = run(SCENARIO, RIGID + TRANSIENT + ["coupling.mode=transient", "coupling.interface_inertia=fuselage-current",
                                              "transient.rho_inf=0"], mcap=out / "t.mcap", fmu_dir=fmu_dir)
    assert march.converged
    return {"ssp": ssp, "info": read_export_info(ssp), "periodic_fz": float(periodic.hub_loads[2, 0]),
            "march": march.coupling.transient.hub[1:]}


def _physical(hub, acc, inertia_entries):
    return np.array([h - contract.inertia_matrix(m) @ a for h, a, m in zip(hub, acc, inertia_entries)])


def test_export_holds_the_mass_exchange(forward):
    info = forward["info"]
    with zipfile.ZipFile(forward["ssp"]) as z:
        root = ElementTree.fromstring(z.read("SystemStructure.ssd"))
    ns = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
          "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues"}
    conns = {(c.get("startElement"), c.get("startConnector"), c.get("endElement"), c.get("endConnector"))
             for c in root.findall("ssd:System/ssd:Connections/ssd:Connection", ns)}
    assert len(conns) == 6 + 18 + 21
    assert {("rotor", a, "fuselage", b) for a, b in zip(contract.rotor_inertia_names(),
                                                         contract.junction_mass_input_names())} <= conns
    params = {c.get("name"): {p.get("name"): list(p)[0].get("value") for p in c.iter(f"{{{ns['ssv']}}}Parameter")}
              for c in root.iter(f"{{{ns['ssd']}}}Component")}
    assert params["rotor"]["hub.inertia_model"] == "current" and params["rotor"]["hub.inertia_removed"] == "true"
    assert params["fuselage"][contract.FUSELAGE_MASS_FROM_INPUT] == "true"
    assert float(params["fuselage"]["transient.rho_inf"]) == 0.0
    # the factorized base: the start state's inertia, with its roll-yaw product of the flapped blades
    assert float(params["fuselage"]["junction.mass.rx_rz"]) == pytest.approx(info["M_rr"][3][5], rel=1e-15)
    assert abs(info["M_rr"][3][5]) > 10.0
    assert info["interface_inertia"] == "fuselage-current" and any("forward flight" in n for n in info["notes"])


def test_libcosim_runs_the_forward_system(forward):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver
    info = forward["info"]
    ex = CosimExecution.from_ssp_file(str(forward["ssp"]))
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    idx = {s.name.decode(): s.index for s in ex.slave_infos()}
    vr = {n: {v.name.decode(): v.reference for v in ex.slave_variables(i)} for n, i in idx.items()}
    hub_vr = [vr["rotor"][f"hub.{L}"] for L in contract.HUB_LOADS]
    acc_vr = [vr["fuselage"][f"junction.acc.{c}"] for c in contract.JUNCTION]
    m_vr = [vr["rotor"][n] for n in contract.rotor_inertia_names()]
    hub, acc, M = [], [], []
    for _ in range(info["steps"]):
        assert ex.step(1)
        hub.append(obs.last_real_values(idx["rotor"], hub_vr))
        acc.append(obs.last_real_values(idx["fuselage"], acc_vr))
        M.append(obs.last_real_values(idx["rotor"], m_vr))
    phys = _physical(hub, acc, M)
    ref = forward["march"]
    assert np.all(np.isfinite(phys)) and np.max(np.abs(phys[:, :2])) < 4e4          # bounded
    assert np.max(np.abs(phys - ref)) <= 1e-5 * np.max(np.abs(ref))
    fz = phys[-SPR:, 2].mean()
    assert fz == pytest.approx(forward["periodic_fz"], rel=0.03)


def test_fmpy_script_runs_the_forward_system(forward, tmp_path):
    csv = tmp_path / "out.csv"
    proc = subprocess.run([sys.executable, str(REPO / "examples" / "fmpy_cosim.py"), str(forward["ssp"]),
                           "--csv", str(csv)], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    header = csv.read_text().splitlines()[0].split(",")
    data = np.loadtxt(csv, delimiter=",", skiprows=1)
    col = {n: data[:, i] for i, n in enumerate(header)}
    hub = np.stack([col[f"rotor.hub.{L}"] for L in contract.HUB_LOADS], axis=1)[1:]
    acc = np.stack([col[f"fuselage.junction.acc.{c}"] for c in contract.JUNCTION], axis=1)[1:]
    M = np.stack([col[f"rotor.{n}"] for n in contract.rotor_inertia_names()], axis=1)[1:]
    ref = forward["march"]
    assert np.max(np.abs(_physical(hub, acc, M) - ref)) <= 1e-9 * np.max(np.abs(ref))
    mean = float(proc.stdout.split("mean Fz ")[1].split(" N")[0])
    assert mean == pytest.approx(float(ref[-SPR:, 2].mean()), rel=1e-5)


def test_ecospy_runs_the_forward_system(forward):
    info = forward["info"]
    hub, acc, M = ecos_march(forward["ssp"], info["step"], info["steps"], [
        [f"rotor::hub.{L}" for L in contract.HUB_LOADS],
        [f"fuselage::junction.acc.{c}" for c in contract.JUNCTION],
        [f"rotor::{n}" for n in contract.rotor_inertia_names()]])
    ref = forward["march"]
    # ecos keeps the step in double precision like helicosim: round-off only
    assert np.max(np.abs(_physical(hub, acc, M) - ref)) <= 1e-9 * np.max(np.abs(ref))
