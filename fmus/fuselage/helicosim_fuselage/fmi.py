"""The shared FMI package (contract names, Fourier layout, schema, input errors, slave state)
as this model package reaches it: inside an FMU, `cosim build` bundles it as this package's
subpackage `_fmi` (each FMU self-contained); in the source tree it is `helicosim_fmi`."""
from importlib import import_module
from importlib.util import find_spec

_shared = import_module(f"{__package__}._fmi" if find_spec(f"{__package__}._fmi") else "helicosim_fmi")
contract, errors, fourier = _shared.contract, _shared.errors, _shared.fourier
schema, slave_state = _shared.schema, _shared.slave_state
InputError = errors.InputError
