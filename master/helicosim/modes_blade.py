"""`cosim modes`: natural frequencies of the elastic blade in vacuum (rotating frame).

For each rotor speed the blade's steady deformed state under rotation is found
(Newton on eq. 30 with zero rates, Xiong & Yu section 2.8) and eq. (30) is linearized
about it (mass, gyroscopic and stiffness matrices of eqs. 7, 13-15, 18-19; the
Coriolis matrix is included). Modes are labelled flap / lag / torsion / axial by
their dominant kinetic energy. The pitch bearing sits at the collective pitch
(flight.theta0 at flight.theta0_station).

matplotlib is imported only when a Campbell diagram is requested. This module belongs to the
master (it imports the rotor package; the rotor FMU never imports matplotlib).
"""
from __future__ import annotations

import json
import sys

import numpy as np

from helicosim_fmi.errors import InputError
from helicosim_rotor.blade.config import collective_pitch, structure_from_params

N_MODES = 10
COLORS = {"flap": "tab:blue", "lag": "tab:red", "torsion": "tab:green", "axial": "tab:purple"}


def compute_modes(params: dict, omegas, n_modes: int = N_MODES, coriolis: bool = True):
    """List of ModesResult, one per rotor speed (rad/s)."""
    st = structure_from_params(params)
    pitch = collective_pitch(params, st.sections)
    out = []
    for w in omegas:
        w = float(w)
        if not np.isfinite(w) or w < 0:
            raise InputError("--omega", None, f"rotor speed must be finite and >= 0, got {w}")
        out.append(st.modes(w, pitch_control=pitch, n_modes=n_modes, coriolis=coriolis))
    return out


def summary_dict(results):
    return {"omega": [r.Omega for r in results],
            "modes": [[{"frequency": float(f), "type": t, "per_rev": (float(f / r.Omega) if r.Omega > 0 else None),
                        "damping_ratio": float(z)}
                       for f, t, z in zip(r.frequencies, r.types, r.damping_ratios)] for r in results]}


def print_table(results, file=None):
    file = file or sys.stdout
    for r in results:
        head = f"Omega = {r.Omega:.4g} rad/s" + ("" if r.steady.success else "  (steady state NOT converged)")
        print(head, file=file)
        print(f"  {'mode':>4}  {'type':<8} {'rad/s':>12} {'Hz':>10} {'per rev':>9}", file=file)
        for i, (f, t) in enumerate(zip(r.frequencies, r.types), 1):
            pr = f"{f / r.Omega:9.3f}" if r.Omega > 0 else f"{'-':>9}"
            print(f"  {i:>4}  {t:<8} {f:12.4f} {f / (2 * np.pi):10.4f} {pr}", file=file)


def track_modes(results) -> np.ndarray:
    """Campbell lines: index (n_speeds, n_modes) of the mode each line passes through at each
    speed. Consecutive speeds are matched by the modal assurance criterion
    MAC_ij = |phi_i^H phi_j|^2 / (|phi_i|^2 |phi_j|^2) (an optimal one-to-one assignment), so a
    line follows its mode shape through crossings and veerings instead of the frequency order."""
    from scipy.optimize import linear_sum_assignment
    n = min(len(r.frequencies) for r in results)
    lines = np.zeros((len(results), n), dtype=int)
    lines[0] = np.arange(n)
    for k in range(1, len(results)):
        a, b = results[k - 1].shapes[:, :n], results[k].shapes[:, :n]
        mac = np.abs(a.conj().T @ b) ** 2 / np.outer(np.sum(np.abs(a) ** 2, 0), np.sum(np.abs(b) ** 2, 0))
        rows, cols = linear_sum_assignment(-mac)
        step = np.empty(n, dtype=int)
        step[rows] = cols                      # mode i at speed k-1 continues as mode step[i]
        lines[k] = step[lines[k - 1]]
    return lines


def draw_campbell(results, path, operating_omega=None, max_rev=None):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    om = np.array([r.Omega for r in results])
    fig, ax = plt.subplots(figsize=(7, 5))
    # one line per mode, followed through the speeds by its shape (track_modes), coloured by
    # its type at the highest speed
    lines = track_modes(results)
    seen = set()
    for j in range(lines.shape[1]):
        y = [results[k].frequencies[lines[k, j]] for k in range(len(results))]
        kind = results[-1].types[lines[-1, j]]
        ax.plot(om, y, "o-", color=COLORS.get(kind, "k"), ms=3, lw=1.2, label=None if kind in seen else kind)
        seen.add(kind)
    fmax = max(float(np.max(r.frequencies)) for r in results) if results else 1.0
    omax = float(om.max()) if om.size else 1.0
    nrev = max_rev or int(min(12, np.ceil(fmax / max(omax, 1e-9))))
    xs = np.array([0.0, omax])
    for n in range(1, nrev + 1):
        ax.plot(xs, n * xs, ":", color="0.6", lw=0.8)
        if n * omax <= 1.05 * fmax:
            ax.text(omax, n * omax, f" {n}/rev", fontsize=7, color="0.4", va="center")
    if operating_omega:
        ax.axvline(operating_omega, color="k", lw=1, ls="--")
        ax.text(operating_omega, 1.02 * fmax, f"  operating {operating_omega:.2f} rad/s", fontsize=8)
    ax.set_xlim(0, omax * 1.12)
    ax.set_ylim(0, 1.1 * fmax)
    ax.set_xlabel("rotor speed Omega [rad/s]")
    ax.set_ylabel("natural frequency (rotating frame) [rad/s]")
    ax.set_title("Campbell diagram, blade in vacuum")
    ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(params: dict, omegas: list[float], summary: str | None, campbell: str | None) -> int:
    """Print the modes table, write the summary JSON and the Campbell PNG. Exit status 0/2."""
    try:
        op = params.get("rotor.omega")
        op = None if op is None else float(op)
        if not omegas:
            if op is None:
                raise InputError("--omega", "rotor.omega", "missing (or give --omega)")
            omegas = [op]
        results = compute_modes(params, omegas)
        print_table(results)
        if summary:
            with open(summary, "w") as fh:
                json.dump(summary_dict(results), fh, indent=2)
        if campbell:
            sweep = results
            if len(results) < 3:
                # a single speed gives no fan: sweep 0 .. 1.2 x the largest requested speed for the plot
                top = max(max(omegas), op or 0.0)
                sweep = compute_modes(params, np.linspace(0.0, 1.2 * top, 13))
            draw_campbell(sweep, campbell, operating_omega=op)
        return 0
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
