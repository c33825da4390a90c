"""`cosim study paper` (docs/results.md): files, deviation table, claims with verdicts."""
from __future__ import annotations

import csv
import json

import pytest

from helicosim.cli import main
from helicosim.study import BLADE, CONFIGS, QUANTITIES, deviation

import numpy as np


def test_deviation_is_relative_to_the_reference_peak():
    psi = np.linspace(0, 2 * np.pi, 36, endpoint=False)
    b = 2.0 * np.sin(psi)
    assert deviation(b + 0.1, b) == pytest.approx(0.05)
    assert deviation(1.1 * b, b) == pytest.approx(0.1)


def check_study(out, verdicts=None):
    for name in ("hover.csv", "forward.csv", "deviation.csv", "deviation.md", "claims.json",
                 "claims.md", "study.json"):
        assert (out / name).is_file(), name
    for phase in ("hover", "forward"):
        for group in ("tip", "mid", "angles", "hub"):
            png = out / f"fig-{phase}-{group}.png"
            assert png.read_bytes()[:4] == b"\x89PNG"
        rows = list(csv.reader(open(out / f"{phase}.csv")))
        assert rows[0] == ["psi_rad"] + [f"{c}.{q}" for c in CONFIGS for q in QUANTITIES]
    rows = list(csv.DictReader(open(out / "deviation.csv")))
    assert [r["quantity"] for r in rows] == QUANTITIES
    for r in rows:
        for k in ("hover.coupled", "hover.rigid-hub", "forward.coupled", "forward.rigid-hub"):
            assert 0.0 <= float(r[k]) < 10.0
    claims = json.loads((out / "claims.json").read_text())
    assert len(claims) == 3
    for c in claims:
        assert c["verdict"] in ("holds", "does not hold") and "measure" in c and "hub_loads" in c
    dev = {r["quantity"]: float(r["forward.coupled"]) for r in rows}
    assert claims[0]["value"] == pytest.approx(max(max(dev[q] for q in BLADE),
                                                   max(float(r["hover.coupled"]) for r in rows
                                                       if r["quantity"] in BLADE)), rel=1e-5)
    if verdicts is not None:
        assert [c["verdict"] for c in claims] == verdicts
    return claims


@pytest.mark.slow
def test_study_quick_writes_the_files_the_table_and_the_verdicts(fmu_dir, tmp_path, capsys):
    """--quick (4 elements, 24 steps): about 40 s of CPU, so marked slow."""
    assert main(["study", "paper", "--quick", "-o", str(tmp_path), "--fmu-dir", str(fmu_dir)]) == 0
    check_study(tmp_path)


@pytest.mark.slow
def test_full_study_verdicts(fmu_dir, tmp_path):
    """The full study (8 elements, 36 steps). The verdicts we report in docs/results.md:
    claim 1 (within 10 %) does not hold in forward flight (the tip and mid-span lag
    accelerations deviate by 27 % and 23 %), claim 2 (hover nearly coincident) holds for
    the blade quantities (<= 0.8 %), claim 3 (rigid hub differs more than the fuselage)
    holds in forward flight (47 % against 27 %) but not in hover (0.6 % against 0.8 %), so
    it does not hold as stated."""
    assert main(["study", "paper", "-o", str(tmp_path), "--fmu-dir", str(fmu_dir)]) == 0
    check_study(tmp_path, verdicts=["does not hold", "holds", "does not hold"])
