"""MCAP run log: JSON messages with JSON-Schema schemas, log_time = simulation time in ns.

Topics (contract, issue 2 section 5):
- `/run/status`        {status, message}; `running` is written first, so a file whose
                       last status is `running` belongs to a run that did not finish.
- `/coupling/iteration` one per partition iteration, log_time = the FMUs' communication
                       point of that iteration ((k-1) T).
- `/rotor/hub_loads`   one per azimuth step of the converged period, t in [0, T), psi = Omega t.
- `/rotor/blade`       one per azimuth step and blade.
- `/fuselage/junction` one per azimuth step (coupled only): disp/vel/acc from the series.
- `/fuselage/stations` one per azimuth step (coupled, when the fuselage FMU offers them):
                       {psi, <station>: {ax, ay, az}} accelerations [m/s^2], R0.
- `/trim/iteration`    one per trim iteration (with [trim]): controls, scaled residuals,
                       measured target quantities, whether the trim Jacobian was rebuilt.
A metadata record `helicosim` carries the scenario text, package versions and SHA-256 of
each FMU file.

The file is written in chunks (ZSTD), and the chunk in progress is closed and flushed
after every status message and every coupling iteration (`checkpoint`): if the process is
killed (SIGKILL, out of memory, power of the node) the file ends after the last completed
iteration, without a summary section. `read_messages` (mcap's indexed reader) needs the
summary section; `read_partial` reads such a file sequentially up to the last complete
chunk. `close()` (called on success, failure, Ctrl-C and SIGTERM) writes the summary
section so every reader opens it.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
from mcap.writer import Writer

from helicosim_fmi import fourier
from helicosim_fmi.contract import HUB_LOADS, JUNCTION

STATUSES = ("running", "converged", "not-converged", "failed", "interrupted")

_NUM = {"type": "number"}
_NUMNULL = {"type": ["number", "null"]}


def _obj(props: dict, required=None, title=None) -> dict:
    s = {"type": "object", "properties": props, "required": list(required or props)}
    if title:
        s["title"] = title
    return s


def _triple(names):
    return _obj({n: _NUM for n in names})


SCHEMAS = {
    "/run/status": ("helicosim.RunStatus", _obj(
        {"status": {"type": "string", "enum": list(STATUSES)}, "message": {"type": "string"}},
        title="run status")),
    "/coupling/iteration": ("helicosim.CouplingIteration", _obj(
        {"iteration": {"type": "integer"}, "residual": _NUMNULL,
         "relaxation": _NUMNULL,
         "rotor_newton_iterations": {"type": ["integer", "null"]},
         "rotor_residual": _NUMNULL},
        required=["iteration", "residual", "relaxation"], title="partition iteration")),
    "/rotor/hub_loads": ("helicosim.HubLoads", _obj(
        {"psi": _NUM, **{c: _NUM for c in HUB_LOADS}},
        title="loads the rotor applies to the fuselage at the hub, R0 (N, N m)")),
    "/rotor/blade": ("helicosim.Blade", {
        "type": "object", "title": "blade root quantities (rad) vs psi of blade 1",
        "properties": {"psi": _NUM, "blade": {"type": "integer"}, "psi_blade": _NUM,
                       "flap": _NUM},
        "required": ["psi", "blade", "psi_blade"],
        "additionalProperties": _NUM}),
    "/fuselage/junction": ("helicosim.Junction", _obj(
        {"psi": _NUM, "disp": _triple(JUNCTION), "vel": _triple(JUNCTION), "acc": _triple(JUNCTION)},
        title="junction motion in R0: m, rad and their time derivatives")),
    "/fuselage/stations": ("helicosim.Stations", {
        "type": "object", "title": "fuselage station accelerations in R0 (m/s^2) vs psi of blade 1",
        "properties": {"psi": _NUM}, "required": ["psi"],
        "additionalProperties": _obj({a: _NUMNULL for a in ("ax", "ay", "az")})}),
    "/trim/iteration": ("helicosim.TrimIteration", _obj(
        {"iteration": {"type": "integer"}, "controls": {"type": "object", "additionalProperties": _NUM},
         "residuals": {"type": "object", "additionalProperties": _NUMNULL},
         "measured": {"type": "object", "additionalProperties": _NUMNULL},
         "max_residual": _NUMNULL, "jacobian_built": {"type": "boolean"}},
        title="trim iteration: controls (rad), scaled target residuals (docs/trim.md)")),
    "/rotor/azimuth": ("helicosim.Azimuth", _obj(
        {"step": {"type": "integer"}, "azimuth": _NUMNULL},
        title="transient: blade 1 azimuth psi (rad, in [0, 2 pi)) at each coupling step")),
    "/transient/events": ("helicosim.ControlEvent", _obj(
        {"key": {"type": "string"}, "value": _NUMNULL},
        title="transient: a rotor control set by [[transient.events]] (rad), from this time on")),
}


def _finite(v):
    if v is None:
        return None
    v = float(v)
    return v if math.isfinite(v) else None


def _ns(t: float) -> int:
    return max(0, int(round(t * 1e9)))


class RunLog:
    """Writes one run's MCAP file. Always `close()` it (also on failure)."""

    def __init__(self, path):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = open(self.path, "wb")
        # chunk_size: a coupled run's periodic section (~10^4 messages) fits a few chunks;
        # `checkpoint` closes a chunk early after every status and iteration message
        self._writer = Writer(self._file, use_chunking=True, chunk_size=1 << 20)
        from . import __version__
        self._writer.start(profile="", library=f"helicosim {__version__}")
        self._channels = {}
        for topic, (name, schema) in SCHEMAS.items():
            sid = self._writer.register_schema(name=name, encoding="jsonschema",
                                               data=json.dumps(schema).encode())
            self._channels[topic] = self._writer.register_channel(
                topic=topic, message_encoding="json", schema_id=sid)
        self.last_status: str | None = None
        self.last_time = 0.0
        self._closed = False

    def _write(self, topic: str, t: float, msg: dict) -> None:
        data = json.dumps(msg, allow_nan=False).encode()
        ns = _ns(t)
        self._writer.add_message(self._channels[topic], log_time=ns, publish_time=ns, data=data)
        self.last_time = max(self.last_time, t)

    def metadata(self, name: str, data: dict[str, str]) -> None:
        self._writer.add_metadata(name, {k: str(v) for k, v in data.items()})

    def status(self, status: str, message: str = "", t: float | None = None) -> None:
        assert status in STATUSES
        self._write("/run/status", self.last_time if t is None else t,
                    {"status": status, "message": message})
        self.last_status = status
        self.checkpoint()

    def checkpoint(self) -> None:
        """Close the chunk in progress and flush it to the operating system: a process
        killed after this call leaves a file that `read_partial` reads up to here."""
        flush = getattr(self._writer, "flush", None)   # mcap >= 1.2: Writer.flush
        if flush is None:  # pragma: no cover - older mcap: the same, by its private name
            flush = getattr(self._writer, "_Writer__finalize_chunk")
        flush()
        self._file.flush()

    def iteration(self, k: int, residual: float | None, relaxation: float | None, t: float,
                  newton: dict | None = None) -> None:
        newton = newton or {}
        it = newton.get("newton_iterations")
        self._write("/coupling/iteration", t, {
            "iteration": int(k), "residual": _finite(residual), "relaxation": _finite(relaxation),
            "rotor_newton_iterations": int(it) if it is not None else None,
            "rotor_residual": _finite(newton.get("residual"))})
        self.checkpoint()

    def trim_iteration(self, entry: dict, t: float) -> None:
        self._write("/trim/iteration", t, {
            "iteration": int(entry["iteration"]),
            "controls": {k: float(v) for k, v in entry["controls"].items()},
            "residuals": {k: _finite(v) for k, v in entry["residuals"].items()},
            "measured": {k: _finite(v) for k, v in entry["measured"].items()},
            "max_residual": _finite(entry["max_residual"]),
            "jacobian_built": bool(entry["jacobian_built"])})

    def periodic(self, result, steps: int, blades: int) -> None:
        """The converged (or last) period, sampled at `steps` azimuths, t = psi / Omega."""
        if result.hub_loads is None:
            return
        omega = result.omega
        psi = fourier.grid(steps)
        t = psi / omega
        loads = fourier.evaluate(result.hub_loads, psi)  # (6, steps)
        for j in range(steps):
            msg = {"psi": float(psi[j])}
            msg.update({c: _finite(loads[i, j]) for i, c in enumerate(HUB_LOADS)})
            self._write("/rotor/hub_loads", t[j], msg)
        blade_series = {q: fourier.evaluate(c, psi) for q, c in result.blade.items()}  # (Nb, steps)
        for j in range(steps):
            for k in range(blades):
                msg = {"psi": float(psi[j]), "blade": k + 1,
                       "psi_blade": float((psi[j] + 2 * np.pi * k / blades) % (2 * np.pi))}
                msg.update({q: _finite(v[k, j]) for q, v in blade_series.items()})
                self._write("/rotor/blade", t[j], msg)
        if result.configuration == "coupled" and result.junction is not None:
            d = fourier.evaluate(result.junction, psi)
            v = fourier.evaluate(fourier.derivative(result.junction, omega, 1), psi)
            a = fourier.evaluate(fourier.derivative(result.junction, omega, 2), psi)
            for j in range(steps):
                self._write("/fuselage/junction", t[j], {
                    "psi": float(psi[j]),
                    "disp": {c: _finite(d[i, j]) for i, c in enumerate(JUNCTION)},
                    "vel": {c: _finite(v[i, j]) for i, c in enumerate(JUNCTION)},
                    "acc": {c: _finite(a[i, j]) for i, c in enumerate(JUNCTION)}})
        stations = {st: fourier.evaluate(c, psi) for st, c in getattr(result, "stations", {}).items()}
        if stations:
            for j in range(steps):
                msg = {"psi": float(psi[j])}
                msg.update({st: {a: _finite(v[i, j]) for i, a in enumerate(("ax", "ay", "az"))}
                            for st, v in stations.items()})
                self._write("/fuselage/stations", t[j], msg)

    def transient_step(self, k: int, t: float, hub, junction, azimuth: float | None) -> None:
        """One coupling step of a transient run (coupling.mode = transient): hub loads (6,),
        junction disp/vel/acc (3, 6) and the azimuth at time t; psi = the azimuth."""
        psi = _finite(azimuth)
        self._write("/rotor/azimuth", t, {"step": int(k), "azimuth": psi})
        msg = {"psi": psi if psi is not None else 0.0}
        msg.update({c: _finite(hub[i]) for i, c in enumerate(HUB_LOADS)})
        self._write("/rotor/hub_loads", t, msg)
        self._write("/fuselage/junction", t, {
            "psi": msg["psi"],
            **{kind: {c: _finite(junction[j][i]) for i, c in enumerate(JUNCTION)}
               for j, kind in enumerate(("disp", "vel", "acc"))}})

    def transient_event(self, t: float, key: str, value: float) -> None:
        """A rotor control set by a [[transient.events]] row at time t (coupling.mode = transient)."""
        self._write("/transient/events", t, {"key": key, "value": _finite(value)})

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        try:
            self._writer.finish()
        finally:
            self._file.close()


def read_messages(path, topics=None) -> list[tuple[str, int, dict]]:
    """(topic, log_time, decoded JSON) of every message, in file order (tests, tools)."""
    from mcap.reader import make_reader
    out = []
    with open(path, "rb") as f:
        reader = make_reader(f)
        for schema, channel, message in reader.iter_messages(topics=topics, log_time_order=False):
            out.append((channel.topic, message.log_time, json.loads(message.data)))
    return out


def read_partial(path, topics=None) -> list[tuple[str, int, dict]]:
    """As `read_messages`, for a file that may have been cut off (the writer was killed):
    a sequential read (mcap's StreamReader) that returns the messages of every complete
    chunk and stops at the first incomplete record. On a complete file it returns the
    same messages as `read_messages`. `is_complete(path)` says whether the file has its
    summary section (closed by `RunLog.close`)."""
    from mcap.records import Channel, Message
    from mcap.stream_reader import StreamReader
    out = []
    channels: dict[int, str] = {}
    wanted = None if topics is None else set(topics)
    with open(path, "rb") as f:
        records = StreamReader(f, record_size_limit=1 << 30).records
        while True:
            try:
                rec = next(records)
            except StopIteration:
                break
            except Exception:  # a truncated record (EndOfFile, a short chunk): stop here
                break
            if isinstance(rec, Channel):
                channels[rec.id] = rec.topic
            elif isinstance(rec, Message):
                topic = channels.get(rec.channel_id)
                if wanted is None or topic in wanted:
                    out.append((topic, rec.log_time, json.loads(rec.data)))
    return out


def is_complete(path) -> bool:
    """True if the MCAP file ends with its footer and magic (written by `RunLog.close`)."""
    from mcap.records import Footer
    from mcap.stream_reader import StreamReader
    footer = False
    try:
        with open(path, "rb") as f:
            for rec in StreamReader(f, record_size_limit=1 << 30).records:
                footer = footer or isinstance(rec, Footer)   # then the closing magic is read
    except Exception:
        return False
    return footer
