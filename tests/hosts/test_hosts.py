"""The FMUs in hosts other than the project's master (docs/fmi-tools.md).

- A C host (tests/hosts/c_host.c, compiled here with the system compiler) loads the rotor
  FMU's binary with dlopen, with no Python in the process and no LD_PRELOAD: the wrapper
  starts the libpython recorded at build time. It steps the transient rotor, restores the
  saved FMU state and repeats the steps. Checked against fmpy running the same FMU in this
  process (a different host: Python's ctypes, the host's own interpreter): equal to 1e-12
  relative (the same arithmetic; the tolerance only allows for a different BLAS thread
  split), and the restored run equals the first one bitwise.
- The ecos C++ CLI (from ecospy) runs the rotor FMU alone, without LD_PRELOAD.
- A Python host without scipy: fmi2Instantiate fails and the FMI logger receives a message
  naming the package and the interpreter it looked in.
"""
from __future__ import annotations

import importlib.util
import os
import shutil
import subprocess
import sys
import textwrap
import zipfile

import pytest

from fmu_util import get_reals, open_fmu

STEPS, H, THETA0 = 5, 0.002, 0.1
HERE = os.path.dirname(os.path.abspath(__file__))


def _vr(fmu_path, name):
    from fmpy import read_model_description
    md = read_model_description(str(fmu_path))
    return next(v.valueReference for v in md.modelVariables if v.name == name)


@pytest.fixture(scope="module")
def c_host(tmp_path_factory):
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.skip("no C compiler")
    exe = tmp_path_factory.mktemp("c_host") / "c_host"
    subprocess.run([cc, "-O1", "-Wall", "-o", str(exe), os.path.join(HERE, "c_host.c"), "-ldl"],
                   check=True, capture_output=True)
    return exe


def _clean_env():
    env = {k: v for k, v in os.environ.items()
           if k not in ("LD_PRELOAD", "PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")
           and not k.startswith("HELICOSIM_FMU_")}
    env["PATH"] = "/usr/bin:/bin"
    return env


def test_c_host_steps_the_rotor_without_ld_preload(c_host, rotor_fmu, tmp_path):
    import json
    from helicosim.build import model_identifier
    with zipfile.ZipFile(rotor_fmu) as z:
        z.extractall(tmp_path / "fmu")
    env = json.loads((tmp_path / "fmu" / "resources" / "python_env.json").read_text())
    if not env["libpython"]:
        pytest.skip("the building Python has no shared libpython (Debian: apt-get install libpython3.X)")
    binary = tmp_path / "fmu" / "binaries" / "linux64" / f"{model_identifier(rotor_fmu)}.so"
    uri = (tmp_path / "fmu" / "resources").as_uri()
    out = subprocess.run([str(c_host), str(binary), uri, str(_vr(rotor_fmu, "mode")), "transient",
                          str(_vr(rotor_fmu, "hub.Fz")), str(STEPS), str(H),
                          str(_vr(rotor_fmu, "flight.theta0")), str(THETA0)],
                         capture_output=True, text=True, env=_clean_env(), timeout=300)
    assert out.returncode == 0, out.stdout + out.stderr
    values = [float(line.split()[1]) for line in out.stdout.splitlines() if line.startswith("value ")]
    assert len(values) == 2 and values[0] == values[1]          # restored state: bitwise
    fmu = open_fmu(rotor_fmu, {"mode": "transient", "flight.theta0": THETA0}, role="rotor")
    try:
        for k in range(STEPS):
            fmu.do_step(k * H, H)
        (ref,) = get_reals(fmu, ["hub.Fz"])
    finally:
        fmu.close()
    assert values[0] == pytest.approx(ref, rel=1e-12, abs=0.0)
    assert abs(ref) > 100.0                                       # a loaded rotor, not zeros


def test_python_without_scipy_names_the_missing_package(rotor_fmu):
    # a host Python in which scipy cannot be imported (sys.modules entry None: import fails,
    # importlib.util.find_spec returns None, as for an uninstalled package)
    script = textwrap.dedent(f"""
        import sys
        sys.modules["scipy"] = None
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave
        md = read_model_description({str(rotor_fmu)!r})
        slave = FMU2Slave(guid=md.guid, unzipDirectory=extract({str(rotor_fmu)!r}),
                          modelIdentifier=md.coSimulation.modelIdentifier, instanceName="noscipy")
        messages = []
        def logger(env, name, status, category, message):
            messages.append((status, message.decode()))
        from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE
        from fmpy import calloc, free
        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(logger)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        try:
            slave.instantiate(callbacks=cb, loggingOn=False)
            print("INSTANTIATED")
        except Exception as exc:
            print("FAILED", exc)
        for status, m in messages:
            print("MESSAGE", status, m.replace("%%", "%"))
        """)
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "FAILED" in out.stdout and "INSTANTIATED" not in out.stdout
    msg = [line for line in out.stdout.splitlines() if line.startswith("MESSAGE 4")]
    assert msg, out.stdout
    assert "'scipy' not found" in msg[0] and "'numpy'" not in msg[0]
    assert sys.executable in msg[0]                     # the interpreter it looked in
    assert "HELICOSIM_FMU_SITE_PACKAGES" in msg[0]      # how to point it elsewhere


def test_ecos_cli_runs_the_rotor_without_ld_preload(rotor_fmu, tmp_path):
    # the ecos C++ CLI (shipped in ecospy's wheel), a non-Python host; 10 steps (with fewer
    # its progress display divides by zero: SIGFPE in ecos::run_simulation, not in the FMU)
    spec = importlib.util.find_spec("ecospy")
    if spec is None:
        pytest.skip("ecospy is not installed")
    exe = os.path.join(os.path.dirname(spec.origin), "binaries", "ecos")
    if not os.access(exe, os.X_OK):
        os.chmod(exe, 0o755)
    out = subprocess.run([exe, "simulate", "--path", str(rotor_fmu), "--stopTime", "0.02",
                          "--stepSize", "0.002", "--noParallel"], capture_output=True, text=True,
                         env=_clean_env(), cwd=tmp_path, timeout=300)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    rows = (tmp_path / "rotor.csv").read_text().splitlines()
    header = [h.strip() for h in rows[0].split(",")]
    col = header.index("instance::rotor.inflow_ratio[REAL]")
    last = rows[-1].split(",")
    assert len(rows) == 11 and float(last[1]) == pytest.approx(0.018)   # rows t = 0 .. 9 h
    # the FMU's defaults are the shipped hover (mode transient, theta0 = 0.15 at 0.75 R):
    # momentum theory's hover inflow lambda = sqrt(C_T / 2) ~ 0.048 at 23.9 kN; the rotor did
    # compute (0 would be the start value)
    assert 0.03 < float(last[col]) < 0.07
