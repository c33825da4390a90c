"""Exceptions the `cosim` command turns into exit codes.

- `InputError`  -> exit 2 (bad user input, one line "FILE: KEY: problem", no traceback;
  the shared type of helicosim_fmi.errors)
- `FmuError`    -> exit 1 (an FMU call failed; carries the FMU's own log message)
"""

from __future__ import annotations

from helicosim_fmi import errors as _shared_errors


# the one input-error type, shared with the model packages (helicosim_fmi.errors)
InputError = _shared_errors.InputError


class FmuError(Exception):
    """An FMI call failed. `message` is what the FMU itself logged (if anything).

    `fmu` names the FMU (role or file), `call` the FMI function that failed,
    `log` all messages the FMU logged since it was instantiated.
    """

    def __init__(self, fmu: str, call: str, message: str, log: list[str] | None = None):
        self.fmu = fmu
        self.call = call
        self.message = message
        self.log = list(log or [])
        super().__init__(str(self))

    def __str__(self) -> str:
        text = " ".join(str(self.message).split())
        return f"{self.fmu} FMU: {self.call}: {text}"
