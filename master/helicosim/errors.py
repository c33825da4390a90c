"""Exceptions the `cosim` command turns into exit codes.

- `InputError`  -> exit 2 (bad user input, one line, no traceback)
- `FmuError`    -> exit 1 (an FMU call failed; carries the FMU's own log message)
"""

from __future__ import annotations


class InputError(Exception):
    """Bad user input: `str()` is one line "FILE: KEY: problem".

    `file` is the file the value came from (or "--set" for a command-line override),
    `key` the dotted scenario key or table/entry (None when the whole file is at fault).
    """

    def __init__(self, file, key: str | None, message: str):
        self.file = str(file)
        self.key = key
        self.message = message
        super().__init__(str(self))

    def __str__(self) -> str:
        text = " ".join(str(self.message).split())  # always one line
        if self.key:
            return f"{self.file}: {self.key}: {text}"
        return f"{self.file}: {text}"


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
