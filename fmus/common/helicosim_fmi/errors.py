"""The one input-error type of helicosim: the master's scenarios, the rotor's parameters and
the fuselage's airframe files all report bad input with it (standards: a one-line message
naming the file, the key and the problem; the `cosim` command exits 2 on it)."""
from __future__ import annotations


class InputError(ValueError):
    """Bad user input. `str()` is one line "FILE: KEY: problem".

    file: the file the value came from ("--set" for a command-line override, the FMU
        parameter's name space "FMU parameter" inside an FMU, "<string>" for text parsed
        from memory);
    key: the dotted key or table entry at fault ("rotor.blade.EI_flap", "springs[2].k"),
        or None when the whole file is at fault;
    message: what is wrong.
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

    def __reduce__(self):  # picklable with its attributes (FMU state, worker processes)
        return (self.__class__, (self.file, self.key, self.message))
