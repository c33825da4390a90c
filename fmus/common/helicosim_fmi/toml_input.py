"""Reading a user's TOML file (scenario, airframe) with the one-line errors of errors.py:
a missing or unreadable file, or malformed TOML, names the file (and the line)."""
from __future__ import annotations

import re
import tomllib
from pathlib import Path

from .errors import InputError


def read_text(path) -> str:
    """The text of a file; a missing or unreadable one raises InputError."""
    path = Path(path)
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(path, None, "file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(path, None, f"cannot read file ({exc.__class__.__name__}: {exc})") from None


def loads(text: str, file) -> dict:
    """Parse TOML text; malformed TOML raises InputError(file, "line N", ...)."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        msg = str(exc)
        m = re.search(r"\(at line (\d+), column (\d+)\)", msg)
        problem = re.sub(r"\s*\(at line \d+, column \d+\)", "", msg) or "malformed TOML"
        where = f"line {m.group(1)}" if m else None
        column = f" (column {m.group(2)})" if m else ""
        raise InputError(file, where, f"malformed TOML: {problem}{column}") from None


def read(path) -> tuple[str, dict]:
    """(text, table) of a TOML file."""
    text = read_text(path)
    return text, loads(text, path)
