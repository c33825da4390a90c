"""What a local sweep worker has imported before its first point: the preload of the local
cluster's fork server (helicosim.sweep._start_fork_server; docs/sweeps.md, "What runs where").

Imported only by that fork server, a process of its own that the worker processes are forked
from: so that a worker starts with Dask and the coupled run's numerical stack already imported
(a worker otherwise paid them at its first point: the rotor FMU's first instantiation
imports scipy.linalg and the rotor package, 0.6-0.8 s of a 0.4 s rigid-blade point,
measured), and the fork server does this on a free core while the client validates the
points and starts the scheduler. Importing it elsewhere is harmless but for one side effect,
which is its purpose in the fork server: SIGINT is ignored (see below).
"""
from __future__ import annotations

import gc
import signal

import distributed  # noqa: F401  (the worker itself)
import numpy  # noqa: F401
import scipy.linalg  # noqa: F401  (the rotor FMU's periodic and transient solvers)
import scipy.sparse  # noqa: F401
import scipy.sparse.linalg  # noqa: F401
import fmpy.fmi2  # noqa: F401  (the master's FMI layer)

from . import api  # noqa: F401  (helicosim.run)
from . import sweep  # noqa: F401  (run_point)
# what helicosim.run imports only when it runs (its first point otherwise): the coupling,
# the MCAP log, the FMU readers and their XML, the summary; pythonfmu, which the FMUs' slave
# classes import from the worker's environment (measured: 0.045 s of the first point)
from . import acceleration, contract, convergence, coupling, fmu, interface_inertia  # noqa: F401,E402
from . import mcap_log, periodic_fmus, receptance, summary, trim  # noqa: F401,E402
import fmpy.validation  # noqa: F401,E402
import lxml.etree  # noqa: F401,E402
import mcap.writer  # noqa: F401,E402
import pythonfmu.fmi2slave  # noqa: F401,E402

# The fork server restores in each child the SIGINT disposition it found when its preload
# ended, and a forked worker would otherwise take Python's default handler: a Ctrl-C in the
# terminal reaches the whole process group, and only the client acts on it (it stops the
# running points through the stop event, so that their MCAP logs are marked).
signal.signal(signal.SIGINT, signal.SIG_IGN)

# The imported modules are long-lived: out of the cyclic collector's reach in every worker
# (the workers freeze their heap again at their first points, helicosim.sweep.FREEZE_POINTS)
gc.collect()
gc.freeze()
