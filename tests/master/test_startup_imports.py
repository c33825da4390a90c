"""Start-up stays light (issue 12, docs/performance.md#start-up): what `cosim --help`,
`cosim run --help` and loading an elastic scenario import, checked by module name in a fresh
interpreter (no wall-clock assertion: the timings are in bench/bench_startup.py).

Independent reference: the modules a bare `python -c pass` already has (site, .pth files),
so the check holds in any environment."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
HEAVY = ("numpy", "scipy", "rich", "fmpy", "mcap", "matplotlib", "dask", "pandas", "pyarrow")

REPORT = ("import json, sys; print(json.dumps(sorted(m for m in " + repr(HEAVY)
          + " if m in sys.modules)))")


def imported(code: str) -> list[str]:
    """The HEAVY modules loaded after running `code` in a fresh interpreter."""
    p = subprocess.run([sys.executable, "-c", code + "\n" + REPORT], capture_output=True, text=True,
                       cwd=REPO)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def baseline() -> set[str]:
    return set(imported("pass"))


@pytest.mark.parametrize("argv", [["--help"], ["run", "--help"], ["sweep", "--help"]])
def test_help_imports_no_heavy_module(argv, baseline):
    code = ("import contextlib, io\nfrom helicosim.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            f"    assert main({argv!r}) == 0\n")
    assert set(imported(code)) - baseline == set()


def test_loading_an_elastic_scenario_does_not_import_scipy(baseline):
    # the elastic blade's sections are validated through helicosim_rotor.blade.config, which
    # imports blade/structure.py; scipy is needed only by its modes()
    code = ("from helicosim.scenario import load_scenario\n"
            f"s = load_scenario({str(REPO / 'scenarios' / 'hover.toml')!r})\n"
            "assert s['rotor.blade.model'] == 'elastic'\n")
    extra = set(imported(code)) - baseline
    assert "scipy" not in extra
    assert extra <= {"numpy"}      # the shared package's Fourier layout needs numpy
