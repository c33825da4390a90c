"""The shared FMI package helicosim_fmi (contract names, Fourier layout, schema, input error,
slave state) as this model package reaches it: inside an FMU, `cosim build` bundles it as
the subpackage `_fmi` (each FMU self-contained); in the source tree it is helicosim_fmi."""
from importlib import import_module, util

_shared = import_module(f"{__package__}._fmi" if util.find_spec(f"{__package__}._fmi") else "helicosim_fmi")
contract, errors, fourier, schema, slave_state, toml_input = (getattr(_shared, m) for m in _shared.MODULES[:6])
metadata = _shared.metadata
InputError = errors.InputError
