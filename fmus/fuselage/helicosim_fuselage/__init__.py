"""helicosim fuselage: the airframe of the paper's section 3 (eq. (32), Fig. 6) as a
finite-element model (masses, springs, beams, trusses, rigid links) with periodic
(harmonic-by-harmonic) and transient (Newmark) solutions, packaged as an FMU by
`fmu_slave.FuselageSlave`.

Only relative imports inside this package: the builder copies it into each FMU under a
content-hashed name (docs/design.md).
"""
from .errors import AirframeError
from .airframe import Airframe, load_airframe, parse_airframe
from .model import FuselageModel

__all__ = ["AirframeError", "Airframe", "load_airframe", "parse_airframe", "FuselageModel"]
