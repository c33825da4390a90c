"""No abort at exit: fresh processes of every host exit 0 (issue 13).

Each run is `python tests/hosts/host_job.py HOST rotor.fmu fuselage.fmu` in a new process
(fmpy simulate_fmu of each FMU, both FMUs in one process, libcosimpy and ecospy with rotor
and fuselage connected, `cosim run` through its console entry point), ending through the
normal interpreter shutdown. With pythonfmu 0.7's loader 2 of 20 fmpy runs of the rotor
aborted ("corrupted double-linked list", docs/fmi-tools.md). CI: 10 runs per host, two at a
time; `-m slow`: 50 per host. libcosimpy and ecospy are skipped if not installed (ecospy
needs Debian's libtbb12, which .ci/run installs).
"""
from __future__ import annotations

import importlib.util
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from host_job import HOSTS

JOB = Path(__file__).with_name("host_job.py")
AIRFRAME = Path(__file__).resolve().parents[2] / "fmus" / "fuselage" / "airframes" / "as350-class.toml"
NEEDS = {"libcosim": "libcosimpy", "ecos": "ecospy"}


@pytest.fixture(scope="module")
def fmus(fmu_dir, rotor_fmu):
    from helicosim.build import build_fuselage
    return rotor_fmu, build_fuselage(AIRFRAME, fmu_dir)


def _runs(host, fmus, n):
    module = NEEDS.get(host)
    if module and importlib.util.find_spec(module) is None:
        pytest.skip(f"{module} is not installed")
    rotor, fuselage = fmus

    def one(_):
        p = subprocess.run([sys.executable, str(JOB), host, str(rotor), str(fuselage)],
                           capture_output=True, text=True, timeout=600)
        return p.returncode, p.stderr[-2000:]
    with ThreadPoolExecutor(max_workers=2) as pool:
        results = list(pool.map(one, range(n)))
    bad = [(code, err) for code, err in results if code != 0]
    assert not bad, f"{len(bad)} of {n} runs of {host} failed; first: exit {bad[0][0]}\n{bad[0][1]}"


@pytest.mark.parametrize("host", HOSTS)
def test_ten_fresh_processes_exit_0(host, fmus):
    _runs(host, fmus, 10)


@pytest.mark.slow
@pytest.mark.parametrize("host", HOSTS)
def test_fifty_fresh_processes_exit_0(host, fmus):
    _runs(host, fmus, 50)
