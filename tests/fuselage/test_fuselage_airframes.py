"""The shipped airframes (issue 4 section 4): total mass and CG as given in the input,
exactly 6 rigid-body modes, elastic modes in 5-30 Hz, first vertical and lateral
bending modes near but not on 3/rev, the stiff variant and shaft-only clear of the
N_b/rev harmonics."""
import json
import tomllib

import numpy as np
import pytest

from fuselage_paths import AIRFRAMES
from helicosim_fuselage import FuselageModel, load_airframe
from helicosim import modes_airframe
from helicosim_fuselage.modal import modal_analysis

OMEGA = 40.42
F3 = 3 * OMEGA / (2 * np.pi)     # 3/rev = 19.30 Hz
F6 = 2 * F3


def input_mass_and_cg(path):
    """Mass and CG summed straight from the TOML entries (independent of the assembly):
    point masses at node + offset, trusses rho A L and beams (rho A + nsm) L at their
    midpoints (intermediate beam nodes do not move the midpoint of a straight member)."""
    d = tomllib.loads(path.read_text())
    x = {n: np.array(v, float) for n, v in d["nodes"].items()}
    mats, secs = d.get("materials", {}), d.get("sections", {})
    items = []
    for m in d.get("masses", []):
        items.append((m["m"], x[m["node"]] + np.array(m.get("offset", [0, 0, 0]))))
    for kind in ("trusses", "beams"):
        for e in d.get(kind, []):
            mat, sec = mats[e["material"]], secs[e["section"]]
            mu = mat["rho"] * sec["A"] + sec.get("nsm", 0.0) + e.get("nsm", 0.0)
            pairs = e["members"] if "members" in e else [e["nodes"]]
            for a, b in pairs:
                length = np.linalg.norm(x[b] - x[a])
                items.append((mu * length, 0.5 * (x[a] + x[b])))
    total = sum(m for m, _ in items)
    return total, sum(m * p for m, p in items) / total


@pytest.fixture(scope="module", params=["as350-class", "as350-class-stiff"])
def as350(request):
    path = AIRFRAMES / f"{request.param}.toml"
    model = FuselageModel(load_airframe(path))
    return path, model, modal_analysis(model, n_modes=30)


def test_mass_and_cg_as_input(as350):
    path, model, _ = as350
    total, cg = input_mass_and_cg(path)
    # same physics summed two ways: round-off only
    assert model.total_mass == pytest.approx(total, rel=1e-12)
    np.testing.assert_allclose(model.cg, cg, rtol=0, atol=1e-10)
    # with the rotor's 3 blades (7.2 kg/m over ~4.9 m each, ~105 kg) ~2250 kg (issue 4)
    assert 2200 < model.total_mass + 105 < 2300


def test_six_rigid_body_modes(as350):
    _, model, res = as350
    assert model.free_free
    assert res.rigid.sum() == 6
    first = res.frequencies[~res.rigid][0]
    assert np.all(res.frequencies[res.rigid] <= 1e-6 * first)
    # the rigid-body modes carry the whole mass in each direction
    np.testing.assert_allclose(res.effective_mass[res.rigid][:, :3].sum(axis=0), model.total_mass, rtol=1e-10)
    # independent of the deflation in modal.py: a plain dense eigensolve of (K, M) has
    # exactly six modes in the gap below the first elastic one (its round-off on them is
    # ~1e-6 of w_1, hence the gap test at 1e-3), and the same first elastic frequency
    import scipy.linalg as sla
    lam = sla.eigh(model.K.toarray(), model.M.toarray(), eigvals_only=True)
    w = np.sqrt(np.abs(lam))
    assert np.sum(w < 1e-3 * first) == 6
    assert w[6] == pytest.approx(first, rel=1e-9)


def classify(model, res):
    """(frequency Hz, 'vertical' | 'lateral' | 'other') by the tail-boom end motion."""
    it = model.airframe.node_index("tail")
    out = []
    for i in np.flatnonzero(~res.rigid):
        d = np.abs(res.shapes[it, :3, i])
        kind = "vertical" if d[2] > 2 * d[1] else "lateral" if d[1] > 2 * d[2] else "other"
        out.append((res.hz[i], kind))
    return out


def test_baseline_modes_near_but_not_on_3rev():
    model = FuselageModel(load_airframe(AIRFRAMES / "as350-class.toml"))
    res = modal_analysis(model, n_modes=12)
    el = res.hz[~res.rigid]
    assert 5.0 <= el[0] and el[5] <= 30.0           # the lowest elastic modes lie in 5-30 Hz
    modes = classify(model, res)
    first_v = next(f for f, k in modes if k == "vertical")
    first_l = next(f for f, k in modes if k == "lateral")
    for f in (first_v, first_l):
        # near (within 15 %) but not on (more than 5 %, i.e. outside 2.5x the half-power
        # band 2 zeta = 4 % of the 2 % modal damping) 3/rev
        assert 0.05 < abs(f / F3 - 1) < 0.15, (first_v, first_l)


def test_stiff_variant_and_shaft_only_clear_of_nb_per_rev():
    for name in ("as350-class-stiff", "shaft-only"):
        model = FuselageModel(load_airframe(AIRFRAMES / f"{name}.toml"))
        res = modal_analysis(model, n_modes=12)
        for f in res.hz[~res.rigid]:
            assert abs(f / F3 - 1) > 0.05 and abs(f / F6 - 1) > 0.05, (name, f)
    base = modal_analysis(FuselageModel(load_airframe(AIRFRAMES / "as350-class.toml")), n_modes=6)
    stiff = modal_analysis(FuselageModel(load_airframe(AIRFRAMES / "as350-class-stiff.toml")), n_modes=6)
    assert stiff.hz[~stiff.rigid][0] > 1.3 * base.hz[~base.rigid][0]


def test_modes_airframe_summary_and_png(tmp_path, capsys):
    summ, png = tmp_path / "m.json", tmp_path / "m.png"
    assert modes_airframe.main(str(AIRFRAMES / "as350-class.toml"), str(summ), str(png)) == 0
    out = capsys.readouterr().out
    assert "rigid" in out and "elastic" in out and "total mass" in out
    data = json.loads(summ.read_text())
    modes = data["modes"]
    assert sum(m["rigid"] for m in modes) == 6
    assert all(set(m) >= {"frequency", "rigid", "effective_mass"} for m in modes)
    el = [m["frequency"] for m in modes if not m["rigid"]]
    assert el == sorted(el) and 5 * 2 * np.pi < el[0] < 30 * 2 * np.pi
    assert png.stat().st_size > 10_000


def test_modes_airframe_bad_airframe_raises(tmp_path):
    from helicosim_fuselage import InputError
    bad = tmp_path / "bad.toml"
    bad.write_text('[airframe]\njunction = "x"\n[nodes]\na = [0, 0, 0]\n')
    with pytest.raises(InputError) as exc:
        modes_airframe.main(str(bad), None, None)
    assert exc.value.key == "airframe.junction"
