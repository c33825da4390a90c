"""Example 1 of Xiong & Yu (Tables 1 and 2): the rotating uniform cantilever.

References are computed here by the Frobenius power series of reference.py
(independent of the element). Data: rho = 0.113 kg/m, L = 0.508 m,
EI_y = 2.446 N m^2 (flap), EI_z = 36.27 N m^2 (lag); lambda = Omega sqrt(rho L^4/EI)
with the flap EI for Table 1 and the lag EI for Table 2.

The references are inextensible Euler-Bernoulli beams without Coriolis coupling,
so the element model is run with a very stiff EA (1e9 N, axial strain < 3e-6) and
the Coriolis matrix dropped; the effect of the real strip's EA (about 2.9e6 N for
a 12.7 mm x 3.2 mm aluminium strip, whose EI_y matches 2.446) and of the axial-lag
Coriolis coupling is measured separately below.

Tolerance: 0.1 % (the issue's requirement). With 10 cubic elements the
discretisation error is below 3e-4 for the lag mode at lambda = 12 (where the
cancellation omega^2 = omega_f^2 - Omega^2 amplifies it) and below 1e-5 for flap;
the EA = 1e9 extensibility adds < 1e-5.
"""
import numpy as np
import pytest

from helicosim_rotor.blade.section import BladeSections
from helicosim_rotor.blade.structure import BladeStructure, RootConfig
from blade_reference import flap_frequencies, lag_frequencies

RHO, L, EIY, EIZ = 0.113, 0.508, 2.446, 36.27
LAMBDAS = (0, 2, 4, 6, 8, 10, 12)
# the paper's columns, for the record (docs/elastic-blade.md): "This work" of Tables 1 and 2
PAPER_T1 = {0: (63.38, 396.97), 2: (74.58, 407.42), 4: (100.67, 437.29), 6: (132.68, 482.96),
            8: (166.87, 540.35), 10: (201.95, 606.02), 12: (237.43, 677.41)}
PAPER_T2 = {0: 244.09, 2: 251.44, 4: 270.64, 6: 296.18, 8: 323.94, 10: 351.96, 12: 379.44}


def beam(elements=10, EA=1e9):
    sec = BladeSections.uniform(mass_per_length=RHO, EI_flap=EIY, EI_lag=EIZ, GJ=10.0, EA=EA, radius=L)
    return BladeStructure(sec, L, RootConfig(locked=("flap", "lag", "pitch")), elements=elements)


def of_type(m, kind):
    return np.array([f for f, t in zip(m.frequencies, m.types) if t == kind])


@pytest.fixture(scope="module")
def blade10():
    return beam(10)


def test_table1_flap(blade10):
    for lam in LAMBDAS:
        Om = lam * np.sqrt(EIY / (RHO * L**4))
        ref = flap_frequencies(lam, EIY, RHO, L, 2)
        got = of_type(blade10.modes(Om, coriolis=False), "flap")[:2]
        np.testing.assert_allclose(got, ref, rtol=1e-3)


def test_table2_lag(blade10):
    for lam in LAMBDAS:
        Om = lam * np.sqrt(EIZ / (RHO * L**4))
        ref = lag_frequencies(lam, EIZ, RHO, L, 1)
        got = of_type(blade10.modes(Om, coriolis=False), "lag")[:1]
        np.testing.assert_allclose(got, ref, rtol=1e-3)


def test_coriolis_and_extensibility_effect():
    """Axial-lag Coriolis coupling lowers the lag frequency; negligible when EA is stiff.

    Measured (docs/elastic-blade.md): at lambda = 12 (Table 2), EA = 2.9e6 N: -0.54 % from
    Coriolis; EA = 1e9 N: -1.6e-5. Asserted loosely: the sign, and the size
    bracket [0.1 %, 2 %] for the soft strip, < 1e-4 for the stiff one.
    """
    lam = 12
    Om = lam * np.sqrt(EIZ / (RHO * L**4))
    for EA, lo, hi in ((2.9e6, 1e-3, 2e-2), (1e9, 0.0, 1e-4)):
        b = beam(10, EA)
        f0 = of_type(b.modes(Om, coriolis=False), "lag")[0]
        f1 = of_type(b.modes(Om, coriolis=True), "lag")[0]
        assert f1 <= f0
        assert lo <= (f0 - f1) / f0 <= hi


def test_mesh_convergence_rate():
    """Frequency error of cubic Hermite elements falls as h^4 (2(p+1-m) with p = 3, m = 2).

    Measured on the second flap mode at lambda = 6 with 2, 4, 8, 16 elements: every
    observed rate must exceed 3.2 and the finest one 3.7 (asymptotic 4; the coarse
    pairs are pre-asymptotic).
    """
    lam = 6
    Om = lam * np.sqrt(EIY / (RHO * L**4))
    ref = flap_frequencies(lam, EIY, RHO, L, 2)[1]
    errs = []
    for n in (2, 4, 8, 16):
        errs.append(abs(of_type(beam(n).modes(Om, coriolis=False), "flap")[1] - ref) / ref)
    rates = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    print("errors", errs, "rates", rates)
    assert np.all(rates > 3.2) and rates[-1] > 3.7
