"""Closed-form checks of the beam, truss and rigid-link elements (issue 4, within 0.1 %
on a converged mesh). Each tolerance: the discretization error of the stated mesh
(consistent-mass FE frequencies converge as h^2 for rods/torsion and h^4 for bending
from above); 0.1 % is the issue's bound and holds with a margin at these meshes."""
import numpy as np
import pytest

from fuselage_beam_models import beam_toml
from helicosim_fuselage import FuselageModel, parse_airframe
from helicosim_fuselage.modal import modal_analysis

E, G, RHO, A, IY, IZ, J, L = 7e10, 2.7e10, 2700.0, 1e-3, 2e-7, 3e-7, 4e-7, 2.0
AXIS = (1.0, 2.0, 3.0)          # a skewed member axis exercises the 3D transformation
ORIENT = (0.0, 0.0, 1.0)


def nearest(w, target):
    return w[np.argmin(np.abs(w - target))]


@pytest.fixture(scope="module")
def cantilever():
    model = FuselageModel(parse_airframe(beam_toml(40, L, AXIS, "clamp", orient=ORIENT)))
    return modal_analysis(model).frequencies


@pytest.mark.parametrize("beta_l", [1.875104068711961, 4.694091132974175])
@pytest.mark.parametrize("inertia", [IY, IZ])
def test_cantilever_bending(cantilever, beta_l, inertia):
    w = beta_l**2 * np.sqrt(E * inertia / (RHO * A * L**4))
    assert nearest(cantilever, w) == pytest.approx(w, rel=1e-3)


@pytest.mark.parametrize("k", [1, 2])
def test_cantilever_torsion(cantilever, k):
    # polar mass moment rho (Iy + Iz) per length, torsion constant J
    w = (2 * k - 1) * np.pi / (2 * L) * np.sqrt(G * J / (RHO * (IY + IZ)))
    assert nearest(cantilever, w) == pytest.approx(w, rel=1e-3)


@pytest.mark.parametrize("k", [1, 2])
def test_cantilever_axial(cantilever, k):
    w = (2 * k - 1) * np.pi / (2 * L) * np.sqrt(E / RHO)
    assert nearest(cantilever, w) == pytest.approx(w, rel=1e-3)


def test_lumped_mass_converges_too():
    model = FuselageModel(parse_airframe(beam_toml(80, L, AXIS, "clamp", mass="lumped", orient=ORIENT)))
    w = modal_analysis(model).frequencies
    w1 = 1.875104068711961**2 * np.sqrt(E * IY / (RHO * A * L**4))
    assert nearest(w, w1) == pytest.approx(w1, rel=1e-3)


def test_free_free_beam():
    model = FuselageModel(parse_airframe(beam_toml(40, L, AXIS, None, orient=ORIENT)))
    res = modal_analysis(model)
    assert res.rigid.sum() == 6
    w = res.frequencies[~res.rigid]
    for bl in (4.730040744862704, 7.853204624095838):
        for inertia in (IY, IZ):
            wc = bl**2 * np.sqrt(E * inertia / (RHO * A * L**4))
            assert nearest(w, wc) == pytest.approx(wc, rel=1e-3)
    # free-free rod and torsion: k pi / L
    wa = np.pi / L * np.sqrt(E / RHO)
    wt = np.pi / L * np.sqrt(G * J / (RHO * (IY + IZ)))
    assert nearest(w, wa) == pytest.approx(wa, rel=1e-3)
    assert nearest(w, wt) == pytest.approx(wt, rel=1e-3)


def tip_static(text, node, load):
    model = FuselageModel(parse_airframe(text))
    f = np.zeros(model.n_full)
    i = model.airframe.node_index(node)
    f[6 * i:6 * i + 6] = load
    return model.expand(model.static(model.full_load(f))).reshape(-1, 6), model


def test_cantilever_static_euler_and_timoshenko():
    """Tip force P along global z on a cantilever along x: EB delta = P L^3 / (3 E I);
    Timoshenko adds P L / (G A_s). Both are exact for these elements (any mesh)."""
    P = 1000.0
    asz = 4e-4
    eb, _ = tip_static(beam_toml(4, L, (1, 0, 0), "clamp", orient=(0, 0, 1)), "n4", [0, 0, P, 0, 0, 0])
    assert eb[4, 2] == pytest.approx(P * L**3 / (3 * E * IY), rel=1e-10)
    assert eb[4, 4] == pytest.approx(-P * L**2 / (2 * E * IY), rel=1e-10)   # ry = -dw/dx
    ts, _ = tip_static(beam_toml(4, L, (1, 0, 0), "clamp", orient=(0, 0, 1), shear=True, Asy=5e-4, Asz=asz),
                       "n4", [0, 0, P, 0, 0, 0])
    assert ts[4, 2] == pytest.approx(P * L**3 / (3 * E * IY) + P * L / (G * asz), rel=1e-10)


def test_timoshenko_simply_supported_frequency():
    """Pinned-pinned Timoshenko beam (shear + rotary inertia), mode 1, closed form:
    EI k^4 - rho A w^2 - rho I (1 + E / (kappa G)) k^2 w^2 + rho^2 I / (kappa G) w^4 = 0
    with kappa G = G A_s / A. A deep beam (L / r = 8) so shear and rotary inertia matter."""
    Lb, Ab, Ib = 0.5, 1e-2, 4e-5
    asv = 0.85 * Ab
    text = beam_toml(40, Lb, (1, 0, 0), "pinned", A=Ab, Iy=Ib, Iz=Ib, J=2 * Ib,
                     orient=(0, 0, 1), shear=True, Asy=asv, Asz=asv)
    w = modal_analysis(FuselageModel(parse_airframe(text))).frequencies
    k = np.pi / Lb
    kg = G * asv / Ab
    c4, c2, c0 = RHO**2 * Ib / kg, -(RHO * Ab + RHO * Ib * (1 + E / kg) * k**2), E * Ib * k**4
    wt = np.sqrt(np.min(np.roots([c4, c2, c0]).real))
    web = k**2 * np.sqrt(E * Ib / (RHO * Ab))
    assert wt < 0.97 * web                       # Timoshenko effects really matter here
    assert nearest(w, wt) == pytest.approx(wt, rel=1e-3)


def test_truss_tripod_deflection_by_hand():
    """Three rods from an apex at height h to base points on a circle of radius a
    (120 deg apart), vertical load P: each rod carries N = P / (3 cos a), and by virtual
    work the apex sinks delta = sum N n L / (E A) = P L / (3 E A cos^2 a), cos a = h / L."""
    a, h, P, Ar = 1.2, 2.0, -5.0e4, 2e-4
    lines = ["[airframe]", 'junction = "g0"', "[nodes]", "apex = [0.0, 0.0, 2.0]"]
    for k in range(3):
        t = 2 * np.pi * k / 3 + 0.3
        lines.append(f"g{k} = [{float(a * np.cos(t))!r}, {float(a * np.sin(t))!r}, 0.0]")
    lines += ["[materials.steel]", "E = 2.1e11", "G = 8.1e10", "rho = 7800.0",
              "[sections.rod]", f"A = {Ar}",
              "[[trusses]]", 'members = [["apex", "g0"], ["apex", "g1"], ["apex", "g2"]]',
              'material = "steel"', 'section = "rod"', "[[masses]]", 'node = "apex"', "m = 10.0"]
    for k in range(3):
        lines += ["[[supports]]", f'node = "g{k}"']   # all six DOFs (pins: rotations carry nothing)
    u, model = tip_static("\n".join(lines) + "\n", "apex", [0, 0, P, 0, 0, 0])
    length = np.hypot(a, h)
    cos_a = h / length
    delta = P * length / (3 * 2.1e11 * Ar * cos_a**2)
    assert u[0, 2] == pytest.approx(delta, rel=1e-12)
    assert abs(u[0, 0]) < 1e-12 * abs(delta) and abs(u[0, 1]) < 1e-12 * abs(delta)
    # the rotations of truss-only nodes carry nothing and are eliminated
    assert model.n == 3


def test_rigid_link_arm_on_cantilever():
    """A rigid arm of length e (along +y) at the tip of a cantilever along x; force P
    along z at the arm's end = tip force P plus torque P e about x; slave moves by
    u_tip + theta_tip x arm. Closed forms: w = P L^3/(3EI), twist = P e L / (G J)."""
    P, e = 800.0, 0.5
    text = beam_toml(4, L, (1, 0, 0), "clamp", orient=(0, 0, 1))
    text = text.replace("[materials.m]", f"arm = [{L}, {e}, 0.0]\n[materials.m]")
    text += '[[rigid_links]]\nmaster = "n4"\nslaves = ["arm"]\n'
    u, _ = tip_static(text, "arm", [0, 0, P, 0, 0, 0])
    w_tip = P * L**3 / (3 * E * IY)
    twist = P * e * L / (G * J)
    assert u[4, 2] == pytest.approx(w_tip, rel=1e-10)
    assert u[4, 3] == pytest.approx(twist, rel=1e-10)
    # slave: w = w_tip + twist * e (rx rotates +y into +z), same rotations as the master
    assert u[-1, 2] == pytest.approx(w_tip + twist * e, rel=1e-10)
    np.testing.assert_allclose(u[-1, 3:], u[4, 3:], rtol=1e-12)
