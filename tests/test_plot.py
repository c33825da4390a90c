"""`cosim plot RUN.mcap [QUANTITY...] [-o PNG]` (docs/cli.md)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import helicosim
from helicosim.cli import main
from helicosim.plot import series

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def run_log(fmu_dir, tmp_path_factory):
    d = tmp_path_factory.mktemp("plot")
    airframe = ROOT / "fmus" / "fuselage" / "airframes" / "shaft-only.toml"
    r = helicosim.run(ROOT / "scenarios" / "forward-rigid.toml", [f"fuselage.airframe={airframe}"],
                      mcap=d / "run.mcap", fmu_dir=fmu_dir)
    assert r.converged
    return r


def test_plot_draws_the_default_and_chosen_quantities(run_log, tmp_path, capsys):
    assert main(["plot", str(run_log.mcap), "-o", str(tmp_path / "a.png")]) == 0
    assert main(["plot", str(run_log.mcap), "stations.hub.az", "blade.flap", "junction.acc.rx",
                 "hub_loads.Fz", "-o", str(tmp_path / "b.png")]) == 0
    for name in ("a.png", "b.png"):
        data = (tmp_path / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000


def test_plot_series_are_the_summary_series(run_log):
    """The plotted hub load is the summary's Fourier series evaluated at the logged psi."""
    psi, fz = series(run_log.mcap)["hub_loads.Fz"]
    c = run_log.summary["hub_loads"]["Fz"]
    n = np.arange(1, len(c["cos"]) + 1)
    expect = c["mean"] + (np.array(c["cos"])[None] * np.cos(np.outer(psi, n))
                          + np.array(c["sin"])[None] * np.sin(np.outer(psi, n))).sum(1)
    assert len(psi) == run_log.scenario["solver.steps_per_rev"]
    assert np.allclose(fz, expect, rtol=1e-12, atol=1e-9 * np.abs(expect).max())


def test_plot_bad_input_exits_2(run_log, tmp_path, capsys):
    assert main(["plot", str(run_log.mcap), "hub_loads.Fq"]) == 2
    err = capsys.readouterr().err
    assert "hub_loads.Fq" in err and "hub_loads.Fz" in err
    assert main(["plot", str(tmp_path / "missing.mcap")]) == 2
    assert "file not found" in capsys.readouterr().err
