"""Fuselage station accelerations in the summary and the MCAP log (docs/cli.md)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

import helicosim
from helicosim.mcap_log import read_messages

ROOT = Path(__file__).resolve().parents[1]


def test_station_at_the_junction_accelerates_as_the_junction(fmu_dir, tmp_path):
    """shaft-only.toml has a station `hub` at the junction node: its acceleration must be
    the second time derivative of the junction displacement, a_n = -(n Omega)^2 x_n per
    harmonic, computed here from the summary's junction series (a different FMU output).
    Tolerance 1e-9 of the largest coefficient: both are the same periodic solution, the
    station through the airframe's evaluation, the junction through the exchange."""
    airframe = ROOT / "fmus" / "fuselage" / "airframes" / "shaft-only.toml"
    r = helicosim.run(ROOT / "scenarios" / "forward-rigid.toml", [f"fuselage.airframe={airframe}"],
                      mcap=tmp_path / "s.mcap", fmu_dir=fmu_dir)
    assert r.converged, r.message
    s = r.summary
    assert set(s["stations"]) == {"hub", "gearbox"}
    omega = r.scenario["rotor.omega"]
    for axis, a in zip(("x", "y", "z"), ("ax", "ay", "az")):
        x, acc = s["junction"][axis], s["stations"]["hub"][a]
        n = np.arange(1, len(x["cos"]) + 1)
        expect_c = -(n * omega) ** 2 * np.array(x["cos"])
        expect_s = -(n * omega) ** 2 * np.array(x["sin"])
        scale = max(np.abs(expect_c).max(), np.abs(expect_s).max())
        assert scale > 1e-3                      # m/s^2: the hub does vibrate
        assert abs(acc["mean"]) <= 1e-9 * scale
        assert np.allclose(acc["cos"], expect_c, rtol=0, atol=1e-9 * scale)
        assert np.allclose(acc["sin"], expect_s, rtol=0, atol=1e-9 * scale)
    # the MCAP topic: one message per azimuth step, the series evaluated at psi
    msgs = [m for _, _, m in read_messages(tmp_path / "s.mcap", topics=["/fuselage/stations"])]
    assert len(msgs) == r.scenario["solver.steps_per_rev"]
    m = msgs[5]
    az = s["stations"]["gearbox"]["az"]
    n = np.arange(1, len(az["cos"]) + 1)
    value = az["mean"] + np.sum(np.array(az["cos"]) * np.cos(n * m["psi"])
                                + np.array(az["sin"]) * np.sin(n * m["psi"]))
    assert abs(m["gearbox"]["az"] - value) <= 1e-9 * max(1.0, abs(value))


def test_rigid_hub_has_no_stations(fmu_dir, tmp_path):
    r = helicosim.run(ROOT / "scenarios" / "forward-rigid.toml", ["configuration=rigid-hub"],
                      mcap=tmp_path / "r.mcap", fmu_dir=fmu_dir)
    assert "stations" not in r.summary
    assert not read_messages(tmp_path / "r.mcap", topics=["/fuselage/stations"])
