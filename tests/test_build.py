"""FMU builder: content-hashed module names, reuse, rebuild on change, no stale code."""
from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np

from fmu_util import open_fmu, set_reals
from helicosim.build import build_fuselage, build_rotor, model_identifier

REPO = Path(__file__).resolve().parents[1]
SHAFT_ONLY = REPO / "fmus" / "fuselage" / "airframes" / "shaft-only.toml"


def test_rotor_fmu_is_reused_until_its_sources_change(tmp_path):
    a = build_rotor(tmp_path)
    stamp = a.stat().st_mtime_ns
    b = build_rotor(tmp_path)
    assert a == b and b.stat().st_mtime_ns == stamp            # reused, not rebuilt
    assert model_identifier(a).startswith("HelicosimRotor_")


def test_changed_airframe_rebuilds_and_stale_code_never_runs(tmp_path):
    # Two versions of one airframe file give two FMUs with different module names; both can
    # be loaded in ONE process and each answers with its own airframe (pythonfmu would
    # silently run the first one's code if the names collided).
    frame = tmp_path / "frame.toml"
    shutil.copy(SHAFT_ONLY, frame)
    first = build_fuselage(frame, tmp_path / "v1")
    first_id = model_identifier(first)
    text = frame.read_text()
    stiffer = text.replace("k = [2.0e7, 2.0e7, 5.0e7,", "k = [4.0e7, 4.0e7, 1.0e8,")
    assert stiffer != text, "the test edits the MGB mount stiffness line of shaft-only.toml"
    frame.write_text(stiffer)
    second = build_fuselage(frame, tmp_path / "v1")      # same output path: must rebuild
    assert second == first and model_identifier(second) != first_id
    ids = set()
    responses = []
    for path in (build_fuselage(SHAFT_ONLY, tmp_path / "orig"), second):
        ids.add(model_identifier(path))
        inst = open_fmu(path, {"mode": "periodic", "omega": 40.42, "harmonics": 7}, "fuselage", f"f{len(ids)}")
        try:
            set_reals(inst, {"hub.periodic.Fx.cos_3": 1000.0})
            inst.do_step(0.0, 2 * np.pi / 40.42)
            responses.append(inst.get("junction.periodic.x.cos_3"))
        finally:
            inst.close()
    assert len(ids) == 2
    assert responses[0] != responses[1]


def test_bad_airframe_is_a_one_line_input_error(tmp_path, capsys):
    # `cosim build` checks the airframe before pythonfmu sees it: exit 2, one line naming
    # the file, the entry and the problem, no traceback.
    from helicosim.cli import main
    bad = tmp_path / "bad.toml"
    bad.write_text('[airframe]\nname = "bad"\njunction = "hub"\n[nodes]\nhub = [0, 0, 0]\n'
                   '[[springs]]\nnodes = ["hub", "nowhere"]\nk = [1, 1, 1, 1, 1, 1]\n')
    code = main(["build", str(bad), "-o", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2
    lines = [l for l in err.splitlines() if l.strip()]
    assert len(lines) == 1 and "bad.toml" in lines[0] and "springs[1].nodes" in lines[0] \
        and "nowhere" in lines[0], err
    assert "Traceback" not in err


def test_fmu_carries_hash_checked_bytecode_of_its_python_package(rotor_fmu, tmp_path):
    """Every Python file under resources/ has its bytecode beside it for this interpreter,
    hash-checked (PEP 552: flags 0b11 and the source hash importlib computes), so an
    unzipped FMU is imported without compiling its package; and an instance imports it from
    that bytecode (no source compiled from the extracted folder)."""
    import importlib.util
    import subprocess
    import sys
    import zipfile
    with zipfile.ZipFile(rotor_fmu) as z:
        names = set(z.namelist())
        sources = [n for n in names if n.startswith("resources/") and n.endswith(".py")]
        assert len(sources) > 20
        for n in sources:
            pyc = importlib.util.cache_from_source(n)
            assert pyc in names, n
            data = z.read(pyc)
            assert data[:4] == importlib.util.MAGIC_NUMBER, n
            assert int.from_bytes(data[4:8], "little") == 0b11, n     # hash-based, checked
            assert data[8:16] == importlib.util.source_hash(z.read(n)), n
    probe = (
        "import sys, importlib._bootstrap_external as be\n"
        "seen = []\n"
        "orig = be.SourceLoader.source_to_code\n"
        "def s2c(self, data, path, **kw):\n"
        "    seen.append(path)\n"
        "    return orig(self, data, path, **kw)\n"
        "be.SourceLoader.source_to_code = s2c\n"
        "from helicosim.fmu import Fmu\n"
        "f = Fmu(sys.argv[1], 'rotor')\n"
        "print([p for p in seen if 'helicosim-rotor-' in p])\n"
        "f.close()\n")
    out = subprocess.run([sys.executable, "-c", probe, str(rotor_fmu)], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().splitlines()[-1] == "[]", out.stdout
