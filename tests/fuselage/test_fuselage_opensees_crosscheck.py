"""OpenSeesPy cross-check (issue 4): the same 3D frame + truss structure with lumped
masses, real geometry with out-of-plane members, non-trivial orientation vectors, a
member with rigid end offsets and a Timoshenko member, in both codes. First 10
frequencies and one static load case must agree.

Both codes use the same element theories (Euler-Bernoulli / Timoshenko 12-DOF beams,
axial truss) and the same lumped masses, so they agree to solver round-off; the test
asserts 1e-6 (relative), well inside the issue's 0.1 %."""
import numpy as np
import pytest

ops = pytest.importorskip("openseespy.opensees")

from helicosim_fuselage import FuselageModel, parse_airframe
from helicosim_fuselage.modal import modal_analysis

E, G = 7.0e10, 2.7e10
NODES = {
    "a1": (0.0, 0.0, 0.0), "a2": (2.0, 0.0, 0.0), "a3": (2.2, 1.5, 0.1), "a4": (-0.1, 1.4, -0.05),
    "b1": (0.1, 0.1, 1.8), "b2": (1.9, -0.1, 1.9), "b3": (2.1, 1.6, 2.0), "b4": (0.0, 1.5, 1.7),
    "c1": (0.6, 0.5, 3.2), "c2": (1.5, 0.6, 3.3), "c3": (1.1, 1.3, 3.6),
}
# (i, j, section, orientation vecxz, shear, offset_i, offset_j)
BEAMS = [
    ("a1", "b1", "col", (1.0, 0.3, 0.0), False, None, None),
    ("a2", "b2", "col", (0.2, 1.0, 0.1), False, None, None),
    ("a3", "b3", "col", (1.0, -0.5, 0.2), True, None, None),
    ("a4", "b4", "col", (-0.3, 1.0, 0.0), False, (0.0, 0.05, 0.1), (0.02, 0.0, -0.1)),
    ("b1", "b2", "girder", (0.0, 0.2, 1.0), False, None, None),
    ("b2", "b3", "girder", (0.1, 0.0, 1.0), True, None, None),
    ("b3", "b4", "girder", (0.0, -0.3, 1.0), False, None, None),
    ("b4", "b1", "girder", (0.2, 0.1, 1.0), False, None, None),
    ("b1", "c1", "strut", (1.0, 1.0, 0.3), False, None, None),
    ("b2", "c2", "strut", (0.0, 1.0, 0.5), False, None, None),
    ("b3", "c3", "strut", (1.0, 0.0, 0.4), False, None, None),
    ("c1", "c2", "girder", (0.0, 0.0, 1.0), False, None, None),
    ("c2", "c3", "girder", (0.3, 0.3, 1.0), False, None, None),
]
TRUSSES = [("a1", "b2"), ("a2", "b3"), ("a3", "b4"), ("a4", "b1"), ("b1", "b3"), ("c1", "c3"), ("b4", "c3")]
SECTIONS = {  # A, Iy, Iz, J, Asy, Asz
    "col": (3.0e-3, 4.0e-6, 6.5e-6, 5.0e-6, 1.6e-3, 1.4e-3),
    "girder": (2.2e-3, 2.5e-6, 5.0e-6, 3.0e-6, 1.1e-3, 1.0e-3),
    "strut": (1.5e-3, 1.2e-6, 1.8e-6, 1.6e-6, 0.8e-3, 0.7e-3),
}
TRUSS_A = 4.0e-4
SUPPORTED = ("a1", "a2", "a3", "a4")
MASSES = {n: (40.0 + 7 * i, (0.8 + 0.1 * i, 1.1, 0.9 + 0.05 * i)) for i, n in enumerate(NODES) if n not in SUPPORTED}
LOADS = {"c1": (1.0e4, -3.0e3, -2.0e4, 500.0, -800.0, 1200.0), "b3": (-5.0e3, 8.0e3, 1.0e3, 0.0, 300.0, -400.0)}


def airframe_toml(beams=BEAMS, sections=SECTIONS, rho=0.0, mass_matrix="lumped"):
    lines = ["[airframe]", 'junction = "c1"', f'mass_matrix = "{mass_matrix}"', "[nodes]"]
    lines += [f"{n} = {list(x)}" for n, x in NODES.items()]
    lines += ["[materials.m]", f"E = {E}", f"G = {G}", f"rho = {rho}"]
    for s, (a, iy, iz, j, asy, asz) in sections.items():
        lines += [f"[sections.{s}]", f"A = {a}", f"Iy = {iy}", f"Iz = {iz}", f"J = {j}", f"Asy = {asy}", f"Asz = {asz}"]
    lines += ["[sections.rod]", f"A = {TRUSS_A}"]
    for i, j, s, v, shear, oi, oj in beams:
        lines += ["[[beams]]", f'nodes = ["{i}", "{j}"]', 'material = "m"', f'section = "{s}"',
                  f"orientation = {list(v)}", f"shear = {'true' if shear else 'false'}"]
        if oi:
            lines += [f"offset_a = {list(oi)}", f"offset_b = {list(oj)}"]
    for i, j in TRUSSES:
        lines += ["[[trusses]]", f'nodes = ["{i}", "{j}"]', 'material = "m"', 'section = "rod"']
    for n, (m, inertia) in MASSES.items():
        lines += ["[[masses]]", f'node = "{n}"', f"m = {m}", f"inertia = {list(inertia)}"]
    for n in SUPPORTED:
        lines += ["[[supports]]", f'node = "{n}"']
    return "\n".join(lines) + "\n"


def opensees_model(beams=BEAMS, sections=SECTIONS, rho=0.0):
    ops.wipe()
    ops.model("basic", "-ndm", 3, "-ndf", 6)
    tag = {n: i + 1 for i, n in enumerate(NODES)}
    for n, x in NODES.items():
        ops.node(tag[n], *x)
    for n in SUPPORTED:
        ops.fix(tag[n], 1, 1, 1, 1, 1, 1)
    for n, (m, inertia) in MASSES.items():
        ops.mass(tag[n], m, m, m, *inertia)
    ops.uniaxialMaterial("Elastic", 1, E)
    for k, (i, j, s, v, shear, oi, oj) in enumerate(beams, start=1):
        a, iy, iz, jt, asy, asz = sections[s]
        extra = ["-jntOffset", *oi, *oj] if oi else []
        ops.geomTransf("Linear", k, *v, *extra)
        mass = ["-mass", rho * a, "-cMass"] if rho else []
        if shear:
            ops.element("ElasticTimoshenkoBeam", k, tag[i], tag[j], E, G, a, jt, iy, iz, asy, asz, k)
        else:
            ops.element("elasticBeamColumn", k, tag[i], tag[j], a, E, G, jt, iy, iz, k, *mass)
    for k, (i, j) in enumerate(TRUSSES, start=100):
        mass = ["-rho", rho * TRUSS_A, "-cMass", 1] if rho else []
        ops.element("Truss", k, tag[i], tag[j], TRUSS_A, 1, *mass)
    return tag


def test_frequencies_match_opensees():
    tag = opensees_model()
    lam = np.array(ops.eigen("-fullGenLapack", 10))
    w_ops = np.sqrt(lam)
    model = FuselageModel(parse_airframe(airframe_toml()))
    res = modal_analysis(model)
    w = res.frequencies[:10]
    assert not res.rigid.any()
    np.testing.assert_allclose(w, w_ops, rtol=1e-6)
    assert w[0] > 10.0   # a real structure, not a near-mechanism


def test_static_case_matches_opensees():
    tag = opensees_model()
    ops.timeSeries("Constant", 1)
    ops.pattern("Plain", 1, 1)
    for n, f in LOADS.items():
        ops.load(tag[n], *f)
    ops.system("FullGeneral")
    ops.numberer("Plain")
    ops.constraints("Plain")
    ops.integrator("LoadControl", 1.0)
    ops.algorithm("Linear")
    ops.analysis("Static")
    assert ops.analyze(1) == 0
    u_ops = np.array([ops.nodeDisp(tag[n]) for n in NODES])
    model = FuselageModel(parse_airframe(airframe_toml()))
    f = np.zeros(model.n_full)
    names = list(NODES)
    for n, load in LOADS.items():
        f[6 * names.index(n):6 * names.index(n) + 6] = load
    u = model.expand(model.static(model.full_load(f))).reshape(-1, 6)
    scale = np.abs(u_ops).max()
    assert scale > 1e-5
    np.testing.assert_allclose(u, u_ops, rtol=0, atol=1e-6 * scale)


def test_consistent_mass_frequencies_match_opensees():
    """Same frame with element mass (rho = 2700), consistent mass in both codes
    (OpenSees -cMass): Euler-Bernoulli members, no end offsets, and J = Iy + Iz (solid
    round-like sections) because OpenSees takes the torsional inertia from J while this
    code uses the polar moment Iy + Iz; then the mass formulations are identical."""
    beams = [b[:4] + (False, None, None) for b in BEAMS]
    sections = {s: (a, iy, iz, iy + iz, asy, asz) for s, (a, iy, iz, j, asy, asz) in SECTIONS.items()}
    opensees_model(beams, sections, rho=2700.0)
    w_ops = np.sqrt(np.array(ops.eigen("-fullGenLapack", 10)))
    model = FuselageModel(parse_airframe(airframe_toml(beams, sections, 2700.0, "consistent")))
    w = modal_analysis(model).frequencies[:10]
    np.testing.assert_allclose(w, w_ops, rtol=1e-6)
