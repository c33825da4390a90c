"""Root DOFs and the hinge chain against closed-form rigid-blade results,
and the steady stretched state against the exact solution of the axial equation."""
import numpy as np
import pytest

from helicosim_rotor.blade.hinge_chain import RootGeometry
from helicosim_fmi.errors import InputError
from helicosim_rotor.blade.section import BladeSections
from helicosim_rotor.blade.structure import BladeStructure, RootConfig

R, M = 5.0, 8.0
STIFF = dict(EI_flap=1e12, EI_lag=1e13, GJ=1e12, EA=1e13)


def stiff_blade(locked, geometry, stiffness=(0.0, 0.0, 0.0), km2=0.0, elements=4):
    sec = BladeSections.uniform(mass_per_length=M, radius=R, km1=0.0, km2=km2, **STIFF)
    return BladeStructure(sec, R, RootConfig(geometry=geometry, locked=locked, stiffness=stiffness),
                          elements=elements)


def lowest(m, kind):
    return [f for f, t in zip(m.frequencies, m.types) if t == kind][0]


# Tolerance for the stiff-blade checks: with EI = 1e12 N m^2 the first elastic mode is
# ~ 5e4 rad/s, so flexibility shifts the rigid modes by ~(f/5e4)^2 < 1e-7 relative; the
# stiffness contrast (~1e8) costs ~1e-8 in eigenvalue accuracy; 1e-5 leaves margin.
TOL = 1e-5


def test_flap_hinge_offset():
    """nu_beta^2 = 1 + 3 e / (2 (R - e)) for a rigid uniform blade hinged at e (flap only)."""
    e, Om = 0.4, 40.0
    b = stiff_blade(("lag", "pitch"), RootGeometry(b0=e))
    nu = lowest(b.modes(Om, coriolis=True), "flap") / Om
    assert nu == pytest.approx(np.sqrt(1 + 1.5 * e / (R - e)), rel=TOL)


def test_flap_spring_nonrotating():
    """Omega = 0: omega^2 = K_beta / I_beta with I_beta = m (R - e)^3 / 3."""
    e, K = 0.3, 5e4
    b = stiff_blade(("lag", "pitch"), RootGeometry(b0=e), stiffness=(K, 0, 0))
    w = lowest(b.modes(0.0), "flap")
    assert w == pytest.approx(np.sqrt(K / (M * (R - e) ** 3 / 3)), rel=TOL)


def test_lag_hinge_offset_after_flap_hinge():
    """Lag hinge at e_l = b0 + d0 (flap locked): nu_zeta^2 = 3 e_l / (2 (R - e_l)); with the flap
    hinge free too, Coriolis flap-lag coupling vanishes at zero coning, so nu is unchanged."""
    b0, d0, Om = 0.2, 0.15, 40.0
    el_ = b0 + d0
    ref = np.sqrt(1.5 * el_ / (R - el_))
    for locked in (("flap", "pitch"), ("pitch",)):
        b = stiff_blade(locked, RootGeometry(b0=b0, d0=d0))
        nu = lowest(b.modes(Om), "lag") / Om
        assert nu == pytest.approx(ref, rel=TOL)


def test_pitch_bearing_propeller_moment():
    """Rigid pitch about the feathering axis with a thin section (km1 = 0): the propeller moment
    gives nu_theta^2 = 1 + K_p / (I_f Omega^2), I_f = m km2^2 (R - e)."""
    e, km2, Om, Kp = 0.3, 0.08, 40.0, 300.0
    b = stiff_blade(("flap", "lag"), RootGeometry(b0=e), stiffness=(0, 0, Kp), km2=km2)
    nu = lowest(b.modes(Om), "torsion") / Om
    If = M * km2**2 * (R - e)
    assert nu == pytest.approx(np.sqrt(1 + Kp / (If * Om**2)), rel=TOL)


def test_steady_stretch_exact():
    """Axial equation EA u'' + m Omega^2 (a + x + u) = 0, u(0) = 0, u'(L) = 0 (exact with the
    stretched centrifugal load): u(L) = A sin kL + a cos kL - a - L, k^2 = m Omega^2 / EA,
    A = (1 + a k sin kL) / (k cos kL). Cubic u elements: 8 elements reach ~1e-9 relative;
    tolerance 1e-7."""
    a, EA, Om = 0.3, 2e6, 40.0
    sec = BladeSections.uniform(mass_per_length=M, radius=R, EI_flap=1e5, EI_lag=1e6, GJ=1e5, EA=EA)
    b = BladeStructure(sec, R, RootConfig(geometry=RootGeometry(b0=a), locked=("flap", "lag", "pitch")), elements=8)
    st = b.steady_state(Om)
    assert st.success and st.nit <= 6
    L = R - a
    k = np.sqrt(M * Om**2 / EA)
    A = (1 + a * k * np.sin(k * L)) / (k * np.cos(k * L))
    u_tip = A * np.sin(k * L) + a * np.cos(k * L) - a - L
    assert st.q[b.node_dof(8, "u")] == pytest.approx(u_tip, rel=1e-7)


def test_bad_input():
    with pytest.raises(InputError) as ex:
        BladeSections.uniform(mass_per_length=-1, radius=R, **STIFF)
    assert ex.value.key == "rotor.blade.mass_per_length"
    with pytest.raises(InputError) as ex:
        BladeSections.table([dict(r=1.0, mass_per_length=1, EI_flap=1, EI_lag=1, GJ=1, EA=1),
                             dict(r=0.5, mass_per_length=1, EI_flap=1, EI_lag=1, GJ=1, EA=1)], radius=R)
    assert "increasing" in ex.value.message
    with pytest.raises(InputError) as ex:
        BladeSections.table([dict(r=1.0, mass=1)], radius=R)
    assert ex.value.key == "rotor.blade.sections[0].mass"


def test_table_interpolation():
    rows = [dict(r=1.0, mass_per_length=10.0, EI_flap=1, EI_lag=1, GJ=1, EA=1, twist=0.1, chord=0.3),
            dict(r=3.0, mass_per_length=6.0, EI_flap=3, EI_lag=1, GJ=1, EA=1, twist=-0.1, chord=0.3)]
    s = BladeSections.table(rows, radius=R)
    g = s.at(np.array([0.5, 2.0, 2.5, 4.0]))
    np.testing.assert_allclose(g.mass, [10, 8, 7, 6])
    np.testing.assert_allclose(g.D22, [1, 2, 2.5, 3])
    np.testing.assert_allclose(g.theta, [0.1, 0.0, -0.05, -0.1])
    np.testing.assert_allclose(g.theta_x, [0.0, -0.1, -0.1, 0.0])
