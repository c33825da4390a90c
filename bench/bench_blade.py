"""Elastic-blade figures: Example 1 tables, Coriolis effect, mesh convergence, timings.

Usage:  python bench/bench_blade.py [--tables] [--timing]   (both by default)

Prints (does not assert):
- Tables 1 and 2 of Xiong & Yu (Example 1): Frobenius reference, this element
  (10 elements, Coriolis off, EA = 1e9 N), relative error, and the paper's column;
- the effect of the axial-lag Coriolis coupling and of the strip's real EA on Table 2;
- the observed convergence rate of the frequencies with the number of elements;
- wall times: one `cosim modes` speed for the AS350-class blade; the blade residual and
  its exact Jacobians over a periodic problem (3 blades x 64 instants) for 4, 8, 16, 32
  elements, with the growth exponent, and the per-DOF complex step they replace.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "rotor" / "blade"))   # the test's closed-form reference

from blade_reference import flap_frequencies, lag_frequencies  # noqa: E402
from helicosim_rotor.blade.section import BladeSections  # noqa: E402
from helicosim_rotor.blade.structure import BladeStructure, RootConfig  # noqa: E402

RHO, L, EIY, EIZ = 0.113, 0.508, 2.446, 36.27
PAPER_T1 = {0: (63.38, 396.97), 2: (74.58, 407.42), 4: (100.67, 437.29), 6: (132.68, 482.96),
            8: (166.87, 540.35), 10: (201.95, 606.02), 12: (237.43, 677.41)}
PAPER_T2 = {0: 244.09, 2: 251.44, 4: 270.64, 6: 296.18, 8: 323.94, 10: 351.96, 12: 379.44}

AS350 = {"rotor.radius": 5.345, "rotor.omega": 40.42, "rotor.blades": 3,
         "rotor.root.hinge_offset": 0.2, "rotor.root.attachment_offset": 0.665, "rotor.root.locked": [],
         "rotor.root.flap_stiffness": 2.0e4, "rotor.root.lag_stiffness": 2.6e5, "rotor.root.lag_damping": 2500.0,
         "rotor.root.pitch_stiffness": 1.5e4, "rotor.blade.mass_per_length": 33.9 / 4.68,
         "rotor.blade.EI_flap": 2.5e4, "rotor.blade.EI_lag": 4.0e5, "rotor.blade.GJ": 2.5e4, "rotor.blade.EA": 1.0e8,
         "rotor.blade.km1": 0.01, "rotor.blade.km2": 0.08, "rotor.blade.chord": 0.35, "rotor.blade.twist": -0.2,
         "flight.theta0": 0.15, "flight.theta0_station": 0.75}


def beam(n, EA=1e9):
    sec = BladeSections.uniform(mass_per_length=RHO, EI_flap=EIY, EI_lag=EIZ, GJ=10.0, EA=EA, radius=L)
    return BladeStructure(sec, L, RootConfig(locked=("flap", "lag", "pitch")), elements=n)


def of_type(m, kind):
    return [f for f, t in zip(m.frequencies, m.types) if t == kind]


def tables():
    b = beam(10)
    print("Table 1 (flap, rad/s): lambda | Frobenius 1st, 2nd | FE-10 1st, 2nd | rel. err. | paper 'this work'")
    for lam in sorted(PAPER_T1):
        Om = lam * np.sqrt(EIY / (RHO * L ** 4))
        ref = flap_frequencies(lam, EIY, RHO, L, 2)
        fe = np.array(of_type(b.modes(Om, coriolis=False), "flap")[:2])
        err = (fe - ref) / ref
        print(f"  {lam:2d} | {ref[0]:8.3f} {ref[1]:8.3f} | {fe[0]:8.3f} {fe[1]:8.3f} | "
              f"{err[0]:+.1e} {err[1]:+.1e} | {PAPER_T1[lam][0]:7.2f} {PAPER_T1[lam][1]:7.2f}")
    print("Table 2 (lag, rad/s): lambda | Frobenius | FE-10 | rel. err. | paper | FE-10 EA=2.9e6 no Coriolis | "
          "EA=2.9e6 with Coriolis")
    soft = beam(10, 2.9e6)
    for lam in sorted(PAPER_T2):
        Om = lam * np.sqrt(EIZ / (RHO * L ** 4))
        ref = lag_frequencies(lam, EIZ, RHO, L, 1)[0]
        fe = of_type(b.modes(Om, coriolis=False), "lag")[0]
        s0 = of_type(soft.modes(Om, coriolis=False), "lag")[0]
        s1 = of_type(soft.modes(Om, coriolis=True), "lag")[0]
        print(f"  {lam:2d} | {ref:8.3f} | {fe:8.3f} | {(fe - ref) / ref:+.1e} | {PAPER_T2[lam]:7.2f} | "
              f"{s0:8.3f} | {s1:8.3f} ({(s1 - s0) / s0:+.2%})")
    lam = 12
    Om = lam * np.sqrt(EIZ / (RHO * L ** 4))
    f0 = of_type(b.modes(Om, coriolis=False), "lag")[0]
    f1 = of_type(b.modes(Om, coriolis=True), "lag")[0]
    print(f"Coriolis effect, EA = 1e9, lambda = 12: {f0:.4f} -> {f1:.4f} ({(f1 - f0) / f0:+.2e})")
    print("Mesh convergence (2nd flap, lambda = 6): elements, rel. error, observed rate")
    Om = 6 * np.sqrt(EIY / (RHO * L ** 4))
    ref = flap_frequencies(6, EIY, RHO, L, 2)[1]
    prev = None
    for n in (1, 2, 4, 8, 16):
        e = abs(of_type(beam(n).modes(Om, coriolis=False), "flap")[1] - ref) / ref
        print(f"  {n:3d}  {e:.3e}  " + (f"{np.log2(prev / e):.2f}" if prev else ""))
        prev = e


def timing():
    from helicosim.modes_blade import compute_modes
    from helicosim_rotor.fmi import fourier
    from helicosim_rotor.kinematics import HubMotion
    from helicosim_rotor.rotor import RotorModel

    t = time.perf_counter()
    compute_modes(AS350, [40.42])
    print(f"cosim modes, AS350-class blade, 8 elements, one speed: {time.perf_counter() - t:.2f} s")
    base = {"rotor.blades": 3, "rotor.radius": 5.345, "rotor.omega": 40.42, "rotor.root_cutout": 1.069,
            "rotor.blade.model": "elastic", "flight.density": 1.225, "flight.theta0": 0.15,
            "flight.theta0_station": 0.75, "flight.inflow.model": "fixed", "flight.inflow.ratio": 0.05,
            "solver.steps_per_rev": 64, "solver.harmonics": 7}
    base.update({k: v for k, v in AS350.items() if k.startswith("rotor.")})
    rows = []
    for n in (4, 8, 16, 32):
        m = RotorModel(dict(base, **{"rotor.blade.elements": n}))
        b = m.blade
        psi = fourier.grid(m.nt)
        env = m.environment(psi / m.omega, HubMotion.still((m.nt,)), 0.05)
        q = b.initial_guess(env)
        z = np.zeros_like(q)
        t = time.perf_counter()
        b.residual(q, z, z, env)
        tr = time.perf_counter() - t
        t = time.perf_counter()
        b.jacobians(q, z, z, env)
        tj = time.perf_counter() - t
        rows.append((n, b.ndof, tr, tj))
        print(f"  elements {n:3d}  ndof {b.ndof:4d}  residual {tr * 1e3:8.1f} ms  jacobians {tj:7.2f} s  "
              f"(per-DOF complex step would cost ~{3 * b.ndof * tr:7.2f} s)")
    n = np.log([r[0] for r in rows])
    for k, name in ((2, "residual"), (3, "jacobians")):
        slope = np.polyfit(n, np.log([r[k] for r in rows]), 1)[0]
        print(f"  growth exponent of the {name} cost with elements: {slope:.2f}")


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--tables", action="store_true")
    ap.add_argument("--timing", action="store_true")
    a = ap.parse_args()
    if a.tables or not a.timing:
        tables()
    if a.timing or not a.tables:
        timing()
