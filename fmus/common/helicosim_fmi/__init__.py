"""helicosim_fmi: the one definition of what crosses the FMI boundary of helicosim's FMUs.

Shared by the rotor FMU, the fuselage FMU and the master (docs/fmi-interface.md):

- `contract`: the variable names of the junction contract (hub loads, junction motion,
  blade and station outputs), the harmonic slots and their limits (H_MAX, MAX_BLADES),
  and the variables a third-party fuselage FMU must have;
- `fourier`: the one layout of a periodic quantity's Fourier coefficients, with pack and
  unpack to the FMI slots;
- `schema`: declarative parameter keys (type, unit, default, range, meaning), validation
  and the generated key tables; each model owns its own key list;
- `errors`: the one input-error type (one line "FILE: KEY: problem");
- `slave_state`: the FMU state snapshot and (de)serialization both slaves use;
- `toml_input`: reading a user's TOML file with one-line errors;
- `metadata`: FMI unit definitions, units and descriptions in modelDescription.xml.

The package depends on numpy and the standard library only. `cosim build` copies it into
each FMU as the subpackage `_fmi` of the FMU's (hash-named) model package, so every FMU
stays self-contained and two FMUs built from different versions never share its code;
the model packages reach it through their `fmi` module (`from .fmi import contract`).
"""

from . import contract, errors, fourier, metadata, schema, slave_state, toml_input  # noqa: E402,F401

MODULES = ("contract", "errors", "fourier", "schema", "slave_state", "toml_input", "metadata")
