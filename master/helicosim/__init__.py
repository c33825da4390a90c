"""helicosim master: couples a rotor FMU and a fuselage FMU by partition iteration.

The master reaches the models only through FMI 2.0 (fmpy); see README.md ("FMU variables")
for the variable contract and README.md for the scenario keys, the CLI, the MCAP
log and the summary JSON.
"""

__version__ = "0.1.0"
