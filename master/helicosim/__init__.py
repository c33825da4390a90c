"""helicosim master: couples a rotor FMU and a fuselage FMU by partition iteration.

The master reaches the models only through FMI 2.0 (fmpy); see docs/fmi-interface.md
for the variable contract and docs/master.md for the scenario keys, the CLI, the MCAP
log and the summary JSON.
"""

__version__ = "0.1.0"
