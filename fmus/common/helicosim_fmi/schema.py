"""Declarative parameter keys: the one place a key's type, unit, default, range and meaning
are written. Each model owns its key list (the rotor its [rotor], [flight] and [solver]
keys in helicosim_rotor/parameters.py; the master its [coupling], [output] ... keys in
helicosim/scenario.py); validation, default filling, the FMU's parameter declarations and
the documentation's key table (docs/scenarios.md) are all derived from these lists.

A value that is "not given" is None in Python; FMI has no None, so a key with no default
declares the FMU start value it is documented with (`fmu_start`). A key with a default may
declare an `fmu_start` too: the value the FMU takes when its host does not set the parameter
(the rotor FMU alone flies the shipped hover), while a scenario keeps `default`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Iterable

# scenario kind -> FMI type of the FMU parameter (lists travel as comma-separated Strings,
# tables as JSON Strings; docs/fmi-interface.md)
FMI_TYPE = {"real": "Real", "integer": "Integer", "boolean": "Boolean", "string": "String",
            "string-list": "String", "tables": "String", "path": "String"}


@dataclass(frozen=True)
class Key:
    """One parameter key.

    kind: "real" | "integer" | "string" | "boolean" | "string-list" | "path" | "tables"
    default: a value, None (not given unless set), or a callable(values) -> value for
        defaults derived from other keys (evaluated after the explicit keys are known).
    check: callable(value) -> problem text or None (per-key; cross-key rules are
        functions rule(values, err) listed beside the keys).
    choices: allowed values (strings, or items of a string-list).
    fields: for kind "tables" (arrays of tables such as `[[rotor.blade.sections]]`): the
        per-entry keys, paths relative to the entry.
    default_doc: how the default is shown in the key table.
    fmu_start: the FMU parameter's start value where `default` is None (an FMI parameter
        always has a value; the documentation says where it is unused), or, beside a
        default, the FMU's own value when its host does not set the parameter.
    """

    path: str
    kind: str
    unit: str
    default: Any
    doc: str
    check: Callable[[Any], str | None] | None = None
    choices: tuple[str, ...] | None = None
    fields: tuple["Key", ...] = ()
    default_doc: str | None = None
    fmu_start: Any = None

    @property
    def section(self) -> str:
        return self.path.rsplit(".", 1)[0] if "." in self.path else ""

    @property
    def fmi_type(self) -> str:
        return FMI_TYPE[self.kind]




# --------------------------------------------------------------------------- per-key checks

def positive(v):
    return None if v > 0 else "must be > 0"


def nonnegative(v):
    return None if v >= 0 else "must be >= 0"


def at_least(n):
    def check(v):
        return None if v >= n else f"must be >= {n}"
    return check


def between(lo, hi, lo_open=False, hi_open=False):
    def check(v):
        ok_lo = v > lo if lo_open else v >= lo
        ok_hi = v < hi if hi_open else v <= hi
        if ok_lo and ok_hi:
            return None
        return f"must be in {'(' if lo_open else '['}{lo}, {hi}{')' if hi_open else ']'}"
    return check


def unique_items(v):
    return None if len(set(v)) == len(v) else "items must not repeat"


# --------------------------------------------------------------------------- coercion

def type_name(v) -> str:
    if isinstance(v, bool):
        return "boolean"
    if isinstance(v, int):
        return "integer"
    if isinstance(v, float):
        return "real"
    if isinstance(v, str):
        return "string"
    if isinstance(v, (list, tuple)):
        return "array"
    if isinstance(v, dict):
        return "table"
    return type(v).__name__


def coerce(key: Key, v, err: Callable[[str, str], None], where: str | None = None):
    """Type-check one value; return it in canonical form (float for reals, tuple for lists
    and tables). `err(where, problem)` must raise."""
    where = key.path if where is None else where
    kind = key.kind
    if kind == "real":
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            err(where, f"must be a number, got {type_name(v)} {v!r}")
        v = float(v)
        if not math.isfinite(v):
            err(where, f"must be finite, got {v}")
    elif kind == "integer":
        if isinstance(v, float) and math.isfinite(v) and v.is_integer():
            v = int(v)
        if isinstance(v, bool) or not isinstance(v, int):
            err(where, f"must be an integer, got {type_name(v)} {v!r}")
    elif kind == "boolean":
        if not isinstance(v, bool):
            err(where, f"must be true or false, got {type_name(v)} {v!r}")
    elif kind in ("string", "path"):
        if not isinstance(v, str):
            err(where, f"must be a string, got {type_name(v)} {v!r}")
        if kind == "string" and key.choices and v not in key.choices:
            err(where, f"must be one of {', '.join(map(repr, key.choices))}, got {v!r}")
        if kind == "path" and not v:
            err(where, "must not be empty")
    elif kind == "string-list":
        if isinstance(v, str):  # comma-separated, as the FMU receives it
            v = [s.strip() for s in v.split(",") if s.strip()]
        if not isinstance(v, (list, tuple)) or not all(isinstance(s, str) for s in v):
            err(where, f"must be an array of strings, got {type_name(v)} {v!r}")
        if key.choices:
            bad = [s for s in v if s not in key.choices]
            if bad:
                err(where, f"items must be drawn from {', '.join(map(repr, key.choices))}, got {bad}")
        v = tuple(v)
    elif kind == "tables":
        if isinstance(v, str):  # JSON, as the FMU receives it ("" = no table)
            import json
            try:
                v = json.loads(v) if v.strip() else None
            except json.JSONDecodeError as exc:
                err(where, f"not valid JSON ({exc.msg})")
            if v is None:
                return None
        if not isinstance(v, (list, tuple)) or not all(isinstance(t, dict) for t in v):
            err(where, f"must be an array of tables, got {type_name(v)}")
        sub = {f.path: f for f in key.fields}
        out = []
        for i, entry in enumerate(v):
            row = {}
            for name, item in entry.items():
                if name not in sub:
                    err(f"{where}[{i}].{name}", "unknown key")
                row[name] = coerce(sub[name], item, err, f"{where}[{i}].{name}")
            out.append(row)
        v = tuple(out)
    else:  # pragma: no cover - schema error
        raise ValueError(f"unknown key kind {kind!r}")
    if key.check is not None and kind != "tables":
        problem = key.check(v)
        if problem:
            err(where, f"{problem}, got {list(v) if isinstance(v, tuple) else v!r}")
    return v


def fill_defaults(keys: Iterable[Key], values: dict, err) -> dict:
    """Defaults for every key not in `values`: constants first, then derived (callable)
    defaults in key order; the result is in key order."""
    keys = tuple(keys)
    out = dict(values)
    for k in keys:
        if k.path not in out and not callable(k.default):
            out[k.path] = tuple(k.default) if isinstance(k.default, list) else k.default
    for k in keys:
        if k.path not in out:
            v = k.default(out)
            out[k.path] = None if v is None else coerce(k, v, err)
    return {k.path: out[k.path] for k in keys}


def encode(value) -> Any:
    """A value -> its FMU parameter value: lists comma-separated Strings, tables JSON
    Strings, paths Strings, None stays None (not set)."""
    import json
    from pathlib import PurePath
    if isinstance(value, (list, tuple)):
        if value and isinstance(value[0], dict):
            return json.dumps(list(value))
        return ",".join(str(s) for s in value)
    if isinstance(value, dict):
        return json.dumps(value)
    if isinstance(value, PurePath):
        return str(value)
    return value


# --------------------------------------------------------------------------- documentation

def _fmt_default(k: Key) -> str:
    if k.fmu_start is not None and k.default is not None and k.default_doc is None:
        return f"{k.default!r} (FMU alone: {k.fmu_start!r})"
    if k.default_doc is not None:
        return k.default_doc
    if k.default is None:
        return "(none)"
    if isinstance(k.default, str):
        return f'"{k.default}"'
    if isinstance(k.default, tuple):
        return "[" + ", ".join(f'"{s}"' for s in k.default) + "]"
    return repr(k.default)


def markdown_table(keys: Iterable[Key]) -> str:
    """The key reference as a Markdown table."""
    rows = ["| key | type | unit | default | meaning |", "|---|---|---|---|---|"]
    for k in keys:
        kind = k.kind
        if k.choices and kind == "string":
            kind = " \\| ".join(f'"{c}"' for c in k.choices)
        elif k.choices:
            kind = f"{kind} of " + ", ".join(f'"{c}"' for c in k.choices)
        doc = k.doc.replace("|", "\\|")
        rows.append(f"| `{k.path}` | {kind} | {k.unit or '-'} | {_fmt_default(k)} | {doc} |")
    return "\n".join(rows) + "\n"
