"""helicosim fuselage: the airframe of the paper's section 3 (eq. (32), Fig. 6) as a
finite-element model (masses, springs, beams, trusses, rigid links) with periodic
(harmonic-by-harmonic) and transient (Newmark) solutions, packaged as an FMU by
`fmu_slave.FuselageSlave`. Bad airframe input raises the shared `InputError`.

Only relative imports inside this package: the builder copies it into each FMU under a
content-hashed name (docs/design.md).
"""
from .fmi import InputError
from .airframe import Airframe, load_airframe, parse_airframe
from .model import FuselageModel

__all__ = ["InputError", "Airframe", "load_airframe", "parse_airframe", "FuselageModel"]
