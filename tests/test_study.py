"""`cosim study paper` (docs/results.md): files, deviation table, claims with verdicts, Tables 1-2,
Example 2, failed cases reported."""
from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from helicosim import study
from helicosim.cli import main
from helicosim.study import BLADE, CONFIGS, GROUPS, QUANTITIES, deviation


def test_deviation_is_relative_to_the_reference_peak():
    psi = np.linspace(0, 2 * np.pi, 36, endpoint=False)
    b = 2.0 * np.sin(psi)
    assert deviation(b + 0.1, b) == pytest.approx(0.05)
    assert deviation(1.1 * b, b) == pytest.approx(0.1)


def check_study(out, sets, verdicts=None):
    for name in ("deviation.csv", "deviation.md", "claims.json", "claims.md", "study.json", "index.md",
                 "tables.md", "example2.json"):
        assert (out / name).is_file(), name
    index = (out / "index.md").read_text()
    for s in sets:
        for group, _, _ in GROUPS:
            png = out / f"fig-{s}-{group}.png"
            assert png.read_bytes()[:4] == b"\x89PNG"
            assert f"](fig-{s}-{group}.png)" in index          # inline in the report
        assert (out / f"fig-{s}-stations.png").read_bytes()[:4] == b"\x89PNG"
        rows = list(csv.reader(open(out / f"{s}.csv")))
        assert rows[0] == ["psi_rad"] + [f"{c}.{q}" for c in CONFIGS for q in QUANTITIES]
        st = list(csv.reader(open(out / f"{s}-stations.csv")))
        assert "pilot.az" in st[0] and "tail_rotor.az" in st[0]
    rows = list(csv.DictReader(open(out / "deviation.csv")))
    assert [r["quantity"] for r in rows] == QUANTITIES
    cols = [f"{s}.{c}" for s in sets for c in ("coupled", "rigid-hub")]
    assert list(rows[0]) == ["quantity"] + cols
    for r in rows:
        for k in cols:
            assert 0.0 <= float(r[k]) < 10.0
    claims = json.loads((out / "claims.json").read_text())
    assert len(claims) == 3
    for c in claims:
        assert c["verdict"] in ("holds", "does not hold") and "measure" in c and "hub_loads" in c
    paper = [s for s in sets if not s.endswith("-trimmed")]
    assert claims[0]["value"] == pytest.approx(max(float(r[f"{s}.coupled"]) for r in rows if r["quantity"] in BLADE
                                                   for s in paper), rel=1e-3)   # the CSV's 4 significant digits
    summary = json.loads((out / "study.json").read_text())
    assert all(c["ok"] for c in summary["cases"].values())
    assert summary["tables"]["ok"] and summary["example2"]["ok"]
    # Tables 1 and 2: the paper's three columns beside ours; ours within 0.2 % of the paper's
    # references [3] (our element against the Frobenius series: 2e-4, docs/verification.md)
    t1, t2 = summary["tables"]["table1"], summary["tables"]["table2"]
    assert [r["lambda"] for r in t1] == [0, 2, 4, 6, 8, 10, 12] and all(len(r["paper"]) == 2 for r in t1)
    for r in t1:
        assert r["ours"][0] == pytest.approx(r["paper"][0][0], rel=2e-3)
        assert r["ours"][1] == pytest.approx(r["paper"][1][0], rel=2e-3)
    for r in t2:
        assert r["ours"] == pytest.approx(r["paper"][0], rel=2e-3)
    assert "Ref. [11]" in index and "Table 2" in index
    # Example 2: the paper's 90 instants against the converged harmonic balance (1e-4 of the
    # amplitude: the collocation's error at 64 instants is 1.8e-5, docs/verification.md)
    e2 = summary["example2"]["summary"]
    assert e2["nt"] == 90 and e2["periodic"]["converged"] and e2["periodic"]["max_diff_rel"] < 1e-4
    assert (out / "fig-example2.png").read_bytes()[:4] == b"\x89PNG"
    if verdicts is not None:
        assert [c["verdict"] for c in claims] == verdicts
    return claims


def test_study_quick_writes_the_files_the_table_and_the_verdicts(fmu_dir, tmp_path):
    """--quick: hover only (4 elements, 24 steps), Tables 1-2 and Example 2, in 2 processes."""
    assert main(["study", "paper", "--quick", "-o", str(tmp_path), "--fmu-dir", str(fmu_dir)]) == 0
    claims = check_study(tmp_path, ["hover"])
    assert claims[0]["worst"].keys() == {"hover"}


def test_a_failed_case_is_reported_and_the_study_goes_on(fmu_dir, tmp_path, monkeypatch):
    """One case made to fail (its coupling limited to 1 iteration): the study ends, the case is
    listed as failed with its message, its deviations are NaN and the verdicts that need it are
    'undetermined'. Jobs in this process (--jobs 1) so the patch applies; the other cases
    still run; Example 2 and the tables are replaced by stubs to save time."""
    real = study._case_overrides

    def overrides(name, quick):
        scen, ov = real(name, quick)
        return scen, ov + (["coupling.max_iterations=1"] if name == "hover:shaft-only" else [])
    monkeypatch.setattr(study, "_case_overrides", overrides)
    monkeypatch.setattr(study, "_example2", lambda out: {"ok": False, "message": "skipped in this test"})
    monkeypatch.setattr(study, "tables", lambda: {"ok": False, "message": "skipped in this test"})
    assert main(["study", "paper", "--quick", "--jobs", "1", "-o", str(tmp_path), "--fmu-dir", str(fmu_dir)]) == 0
    summary = json.loads((tmp_path / "study.json").read_text())
    failed = summary["cases"]["hover:shaft-only"]
    assert not failed["ok"] and "residual history" in failed["message"]
    assert summary["cases"]["hover:coupled"]["ok"]
    index = (tmp_path / "index.md").read_text()
    assert "| hover:shaft-only | **failed**" in index and "Example 2: FAILED: skipped in this test" in index
    assert all(np.isnan(v) for q in summary["deviation"]["hover"].values() for v in q.values())
    assert [c["verdict"] for c in summary["claims"]] == ["undetermined"] * 3


def _fake_job(kind, name, quick, fmu_dir, out):
    import os
    if name == "hover:coupled":
        os._exit(3)                              # the worker dies (as an FMU abort would)
    return {"ok": True, "message": "", "kind": kind, "name": name, "wall": 0.0, "cpu": 0.0}


def test_a_dead_worker_is_a_failed_case(tmp_path, monkeypatch):
    """A job whose worker process dies breaks the pool; the jobs that were pending are rerun one
    at a time in fresh processes, and the one that dies again is reported as failed."""
    from helicosim import build
    monkeypatch.setattr(study, "MP_CONTEXT", "fork")       # the children see the patched module
    monkeypatch.setattr(study, "_job", _fake_job)
    monkeypatch.setattr(build, "build_rotor", lambda d: None)
    monkeypatch.setattr(build, "build_fuselage", lambda a, d: None)
    runs = study.run_all(True, tmp_path, tmp_path, jobs=2, progress=lambda m: None)
    dead = runs["cases"]["hover:coupled"]
    assert not dead["ok"] and "worker process died" in dead["message"]
    assert all(c["ok"] for n, c in runs["cases"].items() if n != "hover:coupled")
    assert runs["tables"]["ok"] and runs["example2"]["ok"]


@pytest.mark.slow
def test_full_study_verdicts(fmu_dir, tmp_path):
    """The full study (8 elements, 36 steps, 9 cases). The verdicts we report in docs/results.md
    (paper controls): claim 1 (within 10 %) does not hold in forward flight, claim 2 (hover
    nearly coincident) holds, claim 3 (rigid hub differs more than the fuselage) does not hold
    in hover, so not as stated."""
    assert main(["study", "paper", "-o", str(tmp_path), "--fmu-dir", str(fmu_dir)]) == 0
    claims = check_study(tmp_path, ["hover", "forward", "forward-trimmed"],
                         verdicts=["does not hold", "holds", "does not hold"])
    assert [claims[0]["trimmed"]["verdict"], claims[2]["trimmed"]["verdict"]] == ["does not hold", "holds"]
