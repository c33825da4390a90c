"""Errors of the fuselage package.

`AirframeError` is the one exception for bad airframe input (standards: a one-line
message naming the file, the table/entry and the problem). The `cosim` command turns it
into exit status 2 without a traceback.
"""
from __future__ import annotations


class AirframeError(Exception):
    """Bad airframe input. `str()` is one line "FILE: KEY: problem".

    file: the airframe file (or "<string>" for text parsed from memory);
    key: the table/entry at fault, dotted ("springs[2].k", "nodes.hub"), or None;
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

    def __reduce__(self):  # picklable with its attributes
        return (self.__class__, (self.file, self.key, self.message))
