"""Damping models: modal damping gives every (retained) elastic mode exactly the ratio
zeta, checked against modal superposition; Rayleigh damping against the closed-form
receptance of one DOF."""
import numpy as np
import pytest

from fuselage_beam_models import beam_toml
from helicosim_fuselage import FuselageModel, parse_airframe
from helicosim_fuselage.modal import modal_analysis


def test_modal_damping_matches_modal_superposition():
    zeta = 0.03
    text = beam_toml(6, 2.0, (1.0, 0.5, 0.2), "clamp", orient=(0, 0, 1))
    text += f'[damping]\nmodel = "modal"\nratio = {zeta}\nmodes = 36\n'   # all 36 modes
    model = FuselageModel(parse_airframe(text))
    res = modal_analysis(model)
    assert len(res.frequencies) == 36
    phi = res.shapes_reduced
    b = np.zeros(model.n)
    b[-4] = 1.0
    for w in (0.5 * res.frequencies[0], res.frequencies[0], 1.7 * res.frequencies[2]):
        u = model.dynamic_solver(w).solve(b.astype(complex))
        wi = res.frequencies
        u_modal = phi @ ((phi.T @ b) / (wi**2 - w**2 + 2j * zeta * wi * w))
        # two exact algebraic routes to the same response: round-off only
        np.testing.assert_allclose(u, u_modal, rtol=1e-8, atol=1e-10 * np.abs(u_modal).max())


def test_rayleigh_damping_one_dof():
    k, m, alpha, beta = 4e6, 100.0, 3.0, 2e-4
    big = 1e11
    text = f"""
[airframe]
junction = "n"
[nodes]
n = [0.0, 0.0, 0.0]
[[masses]]
node = "n"
m = {m}
inertia = [1.0, 1.0, 1.0]
[[springs]]
nodes = ["n", "ground"]
k = [{big}, {big}, {k}, {big}, {big}, {big}]
[damping]
model = "rayleigh"
alpha = {alpha}
beta = {beta}
"""
    model = FuselageModel(parse_airframe(text))
    w0 = np.sqrt(k / m)
    # c = alpha m + beta k on the z DOF: closed-form receptance
    c = alpha * m + beta * k
    for w in (0.3 * w0, w0, 2 * w0):
        h = model.receptance(w)[2, 2]
        assert h == pytest.approx(1.0 / (k - w**2 * m + 1j * w * c), rel=1e-9)
