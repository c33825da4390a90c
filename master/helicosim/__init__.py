"""helicosim master: couples a rotor FMU and a fuselage FMU by partition iteration.

The master reaches the models only through FMI 2.0 (fmpy); see docs/fmi-interface.md for
the variable contract, docs/scenarios.md for the scenario keys and docs/cli.md for the
command line, the MCAP log and the summary JSON.

`helicosim.run(scenario, overrides=None, progress=None, ...) -> RunResult` runs a scenario
from Python (helicosim/api.py); `cosim run` is that call with a display.
"""

__version__ = "0.1.0"


def run(scenario, overrides=None, progress=None, **options):
    """Run a scenario (path, TOML text or dict); see helicosim.api.run."""
    from .api import run as _run   # imported on use: `cosim --help` stays light
    return _run(scenario, overrides, progress, **options)


__all__ = ["run", "__version__"]
