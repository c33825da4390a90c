"""`cosim plot RUN.mcap [QUANTITY...] [-o PNG]`: azimuth plots of logged quantities of a
finished run (docs/cli.md).

Quantities are named by their MCAP topic and field:

    hub_loads.<Fx|Fy|Fz|Mx|My|Mz>          /rotor/hub_loads              N, N m
    blade.<q>, blade<k>.<q>                /rotor/blade (blade 1, or k)  flap, lag, pitch, ... (rad, m, m/s^2)
    junction.<disp|vel|acc>.<x|...|rz>     /fuselage/junction            m, rad and derivatives
    stations.<s>.<ax|ay|az>                /fuselage/stations            m/s^2

Default: the six hub loads and blade 1's flap. One panel per quantity against the azimuth
of blade 1 (deg) over the logged period. An unknown quantity is bad input (exit 2) and
the message lists the quantities the file holds.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .errors import InputError
from .mcap_log import read_messages

DEFAULT = ("hub_loads.Fx", "hub_loads.Fy", "hub_loads.Fz", "hub_loads.Mx", "hub_loads.My",
           "hub_loads.Mz", "blade.flap")
UNITS = {"hub_loads.F": "N", "hub_loads.M": "N m", "stations.": "m/s^2",
         "junction.disp.r": "rad", "junction.disp.": "m", "junction.vel.r": "rad/s",
         "junction.vel.": "m/s", "junction.acc.r": "rad/s^2", "junction.acc.": "m/s^2",
         "blade.": ""}


def series(path) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """{quantity: (psi [rad], values)} of every azimuth series in an MCAP run log."""
    path = Path(path)
    if not path.is_file():
        raise InputError(path, None, "file not found")
    try:
        msgs = read_messages(path, topics=["/rotor/hub_loads", "/rotor/blade", "/fuselage/junction",
                                           "/fuselage/stations"])
    except Exception as exc:
        raise InputError(path, None, f"not a readable MCAP run log: {exc}") from None
    out: dict[str, list[tuple[float, float]]] = {}

    def add(name, psi, v):
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            out.setdefault(name, []).append((psi, float(v)))

    for topic, _, m in msgs:
        psi = m.get("psi")
        if topic == "/rotor/hub_loads":
            for k, v in m.items():
                if k != "psi":
                    add(f"hub_loads.{k}", psi, v)
        elif topic == "/rotor/blade":
            k = m.get("blade")
            for q, v in m.items():
                if q not in ("psi", "blade", "psi_blade"):
                    add(f"blade{k}.{q}", psi, v)
                    if k == 1:
                        add(f"blade.{q}", psi, v)
        elif topic == "/fuselage/junction":
            for kind in ("disp", "vel", "acc"):
                for c, v in (m.get(kind) or {}).items():
                    add(f"junction.{kind}.{c}", psi, v)
        elif topic == "/fuselage/stations":
            for st, acc in m.items():
                if st != "psi" and isinstance(acc, dict):
                    for a, v in acc.items():
                        add(f"stations.{st}.{a}", psi, v)
    res = {}
    for name, pts in out.items():
        arr = np.array(sorted(pts))
        res[name] = (arr[:, 0], arr[:, 1])
    return res


def unit(name: str) -> str:
    for prefix, u in UNITS.items():
        if name.startswith(prefix):
            return u
    return ""


def main(mcap, quantities=(), png=None) -> Path:
    """Draw the quantities of a run log; returns the PNG path (default RUN.png beside it)."""
    data = series(mcap)
    if not data:
        raise InputError(mcap, None, "no azimuth series in this log (did the run finish?)")
    quantities = list(quantities) or [q for q in DEFAULT if q in data]
    missing = [q for q in quantities if q not in data]
    if missing:
        raise InputError(mcap, missing[0], "no such quantity in this log; it has: "
                         + ", ".join(sorted(q for q in data if not q.startswith("blade") or
                                            q.startswith("blade."))))
    png = Path(png) if png else Path(mcap).with_suffix(".png")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(quantities)
    fig, axes = plt.subplots(n, 1, figsize=(7.0, 1.6 + 1.5 * n), sharex=True, squeeze=False)
    for ax, q in zip(axes[:, 0], quantities):
        psi, v = data[q]
        deg = np.degrees(np.append(psi, psi[0] + 2 * np.pi))   # close the period
        ax.plot(deg, np.append(v, v[0]), "-", lw=1.4)
        u = unit(q)
        ax.set_ylabel(f"{q}\n[{u}]" if u else q, fontsize=8)
        ax.grid(True, alpha=0.3)
    axes[-1, 0].set_xlabel("azimuth of blade 1, psi [deg]")
    axes[-1, 0].set_xlim(0, 360)
    axes[-1, 0].set_xticks(range(0, 361, 45))
    fig.suptitle(Path(mcap).name, fontsize=10)
    fig.tight_layout()
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png, dpi=110)
    plt.close(fig)
    return png
