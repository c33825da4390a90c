"""Terminal output of `cosim run` (rich): iteration progress and the final table."""

from __future__ import annotations


from rich.console import Console
from rich.table import Table

from helicosim_fmi import fourier
from helicosim_fmi.contract import HUB_LOADS

console = Console(highlight=False, soft_wrap=True)  # long lines are not cut at 80 columns
err_console = Console(stderr=True, highlight=False)


def progress_line(k: int, residual: float, relaxation: float | None, tolerance: float) -> None:
    relax = "" if relaxation is None else f"  relaxation {relaxation:.4g}"
    mark = "ok" if residual <= tolerance else ""
    console.print(f"  iteration {k:3d}  residual {residual:.3e}{relax}  {mark}".rstrip())


def residual_history(history: list[float]) -> None:
    console.print("residual history: " + ", ".join(f"{r:.3e}" for r in history))


def final_table(result, blades: int) -> None:
    t = Table(title=f"cosim run ({result.configuration})")
    t.add_column("quantity")
    t.add_column("value", justify="right")
    t.add_row("converged", "yes" if result.success else "NO")
    t.add_row("iterations", str(result.nit))
    if result.residual_history:
        t.add_row("residual", f"{result.residual:.3e}")
    for name, label in (("rotor.thrust", "thrust [N]"), ("rotor.mu", "mu"),
                        ("rotor.inflow_ratio", "inflow ratio")):
        if name in result.scalars:
            t.add_row(label, f"{result.scalars[name]:.6g}")
    console.print(t)
    if result.hub_loads is None:
        return
    n = result.harmonics
    multiples = [m for m in range(blades, n + 1, blades)]
    h = Table(title="hub loads on the fuselage, R0 (mean; amplitude at k N_b/rev)")
    h.add_column("load")
    h.add_column("mean", justify="right")
    for m in multiples:
        h.add_column(f"{m}/rev", justify="right")
    for i, c in enumerate(HUB_LOADS):
        unit = "N" if c.startswith("F") else "N m"
        h.add_row(f"{c} [{unit}]", f"{result.hub_loads[i, 0]:.5g}",
                  *[f"{fourier.amplitude(result.hub_loads[i], m):.4g}" for m in multiples])
    console.print(h)
    flap = result.blade.get("flap")
    if flap is not None:
        b = Table(title="blade 1 root flap beta [rad]")
        for col in ("harmonic", "cos", "sin", "amplitude"):
            b.add_column(col, justify="right")
        b.add_row("mean", f"{flap[0, 0]:.6g}", "", f"{abs(flap[0, 0]):.6g}")
        for m in range(1, min(n, blades + 1) + 1):
            b.add_row(f"{m}/rev", f"{flap[0, m]:.6g}", f"{flap[0, n + m]:.6g}",
                      f"{fourier.amplitude(flap[0], m):.6g}")
        console.print(b)


def error(message: str) -> None:
    err_console.print(f"error: {message}", markup=False, soft_wrap=True)
