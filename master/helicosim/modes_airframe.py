"""`cosim modes AIRFRAME.toml`: modal table, summary JSON and mode-shape plot of an
airframe (undamped modes of eq. (32), see modal.py).

`main(airframe_path, summary, png) -> int` prints the table, writes
{"modes": [{"frequency": rad/s, "rigid": bool, "effective_mass": {...}, ...}, ...]}
when `summary` is given and draws the lowest elastic mode shapes on a 3D stick view
when `png` is given. InputError propagates (the CLI turns it into exit status 2).
This module belongs to the master (it imports the fuselage package and, for the plot,
matplotlib; the fuselage FMU never imports matplotlib).
"""
from __future__ import annotations

import json
import math
import sys

import numpy as np

from helicosim_fuselage.airframe import DOF_NAMES, load_airframe
from helicosim_fuselage.modal import modal_analysis
from helicosim_fuselage.model import FuselageModel

N_ELASTIC = 20       # elastic modes listed
N_PLOTTED = 6        # elastic mode shapes drawn


def _edges(af):
    e = [(b.a, b.b) for b in af.beams] + [(t.a, t.b) for t in af.trusses]
    e += [(s.a, s.b) for s in af.springs if s.b is not None]
    e += [(link.master, s) for link in af.rigid_links for s in link.slaves]
    return e


def plot_modes(model, res, png: str, n_plot: int = N_PLOTTED) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    af = model.airframe
    x = af.coords
    el = np.flatnonzero(~res.rigid)[:n_plot]
    ncol = 3
    nrow = max(1, math.ceil(len(el) / ncol))
    fig = plt.figure(figsize=(5 * ncol, 4.2 * nrow))
    span = float(np.ptp(x, axis=0).max()) or 1.0
    edges = _edges(af)
    for k, i in enumerate(el):
        ax = fig.add_subplot(nrow, ncol, k + 1, projection="3d")
        d = res.shapes[:, :3, i]
        scale = 0.12 * span / (np.abs(d).max() or 1.0)
        xd = x + scale * d
        for a, b in edges:
            ax.plot(*zip(x[a], x[b]), color="0.75", lw=0.8)
            ax.plot(*zip(xd[a], xd[b]), color="C0", lw=1.4)
        ax.scatter(*x[af.junction], color="C3", s=20)
        ax.set_title(f"mode {i + 1}: {res.hz[i]:.2f} Hz")
        ax.set_xlabel("x aft")
        ax.set_ylabel("y starboard")
        ax.set_zlabel("z up")
        c = x.mean(axis=0)
        for setlim, ci in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), c):
            setlim(ci - 0.6 * span, ci + 0.6 * span)
    fig.suptitle(f"{af.name}: lowest elastic modes (grey: undeformed; red dot: junction)")
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)


def summary_dict(model, res) -> dict:
    modes = []
    for i, w in enumerate(res.frequencies):
        jm = {d: (None if not np.isfinite(v) else float(v)) for d, v in zip(DOF_NAMES, res.junction_mass[i])}
        modes.append({"frequency": float(w), "frequency_hz": float(w / (2 * np.pi)),
                      "rigid": bool(res.rigid[i]),
                      "effective_mass": {d: float(v) for d, v in zip(DOF_NAMES, res.effective_mass[i])},
                      "junction_effective_mass": jm})
    return {"airframe": model.airframe.name, "file": model.airframe.file,
            "total_mass": model.total_mass, "cg": [float(c) for c in model.cg],
            "free_free": model.free_free, "modes": modes}


def main(airframe_path: str, summary: str | None = None, png: str | None = None) -> int:
    af = load_airframe(airframe_path)
    model = FuselageModel(af)
    n_rigid = 6 if model.free_free else 0
    res = modal_analysis(model, n_modes=N_ELASTIC)
    print(f"airframe {af.name} ({airframe_path}): {af.n_nodes} nodes, {model.n} DOFs, "
          f"{'free-free' if model.free_free else 'supported/grounded'}")
    print(f"total mass {model.total_mass:.3f} kg, CG ({model.cg[0]:.4f}, {model.cg[1]:.4f}, "
          f"{model.cg[2]:.4f}) m; {n_rigid} rigid-body modes; effective masses [kg, kg m^2] "
          "for base motion along/about R0 axes through the CG")
    print(res.table())
    if summary:
        with open(summary, "w", encoding="utf-8") as f:
            json.dump(summary_dict(model, res), f, indent=1)
    if png:
        plot_modes(model, res, png)
    return 0


if __name__ == "__main__":   # python -m helicosim.modes_airframe AIRFRAME [SUMMARY] [PNG]
    args = sys.argv[1:] + [None, None]
    sys.exit(main(args[0], args[1], args[2]))
