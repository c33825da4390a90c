"""Example 2 of Xiong & Yu (section 4, Figs. 8-9): mid-span deflection of the nonlinear
periodic beam by three methods. Prints figures; asserts nothing (the assertions are in
tests/rotor/blade/test_example2.py, the model and its interpretation in
tests/rotor/blade/example2_model.py).

  1. quasi-linearization (section 2.8, eq. 31): helicosim_rotor.periodic, nt instants,
     started from the last period of the coarse march (which selects its branch);
  2. generalized-alpha time march (helicosim_rotor.transient) from rest: 256 steps per
     period over 24 periods, then 512 steps per period over 18 more from that state, and
     the Richardson extrapolation of the two (second-order scheme);
  3. the harmonic balance of the test module (H harmonics, exact Galerkin projection).

    python bench/example2.py [--nt 64] [--H 48] [--plot fig9.png] [--branches]

--branches also computes the two other periodic solutions (B': stable, from the
Np -> -Np march mirrored; A: unstable, continuation from the symmetric problem) and
marches from A to show it leaves for B.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests" / "rotor" / "blade"))   # the test's model

from example2_model import (NP2, Example2Beam, closed_form_omega1, collocation_times, mirror,  # noqa: E402
                            periodic_solution, richardson, symmetric_branch, time_march)
from test_example2 import amplitude, harmonic_balance, rel_diff  # noqa: E402
from helicosim_rotor.fmi import fourier  # noqa: E402


def timed(fun, *a, **k):
    t0 = time.perf_counter()
    out = fun(*a, **k)
    return out, time.perf_counter() - t0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--nt", type=int, default=64, help="collocation instants of the periodic solver")
    ap.add_argument("--H", type=int, default=48, help="harmonics of the harmonic balance")
    ap.add_argument("--plot", help="save mid-span deflection over one period (like Fig. 9) to this file")
    ap.add_argument("--branches", action="store_true", help="also the coexisting solutions B' and A")
    args = ap.parse_args(argv)
    nt = args.nt

    beam = Example2Beam()
    fb, fa = beam.linear_frequencies()
    T = 2 * np.pi / beam.Omega
    print("Example 2 (Xiong & Yu section 4): hinged beam, axial spring Kt, F2 sin(Omega t) at mid-span,")
    print(f"  Np2 sin(Omega t) (compression) at x = L; Omega = {beam.Omega} rad/s, T = {T * 1e3:.4f} ms")
    print(f"  4 elements, {beam.ndof} DOFs, EA = {beam.EA:.0e} N, strain energy {beam.gauss}-point Gauss")
    print(f"  omega1: model {fb[0]:.4f} rad/s, closed form pi^2 sqrt(EI/(m L^4)) = {closed_form_omega1():.4f}"
          f" (rel {fb[0] / closed_form_omega1() - 1:.2e}); bending modes {np.round(fb[:4], 1)}")
    zeta = beam.alpha / (2 * fb) + beam.beta * fb / 2
    print(f"  damping C = {beam.alpha:.4g} M + {beam.beta:.4g} K_bending: zeta = "
          + ", ".join(f"{z * 100:.2f} %" for z in zeta[:4]) + " (bending modes 1-4)")

    # -- time march ------------------------------------------------------------------------
    coarse, t_c = timed(time_march, beam, 256, 24, nt=nt)
    fine, t_f = timed(time_march, beam, 512, 18, nt=nt, q0=coarse.state[0][0], qd0=coarse.state[1][0],
                      t0=coarse.t_end)
    rich = richardson(coarse.q, fine.q)
    # -- periodic solver -------------------------------------------------------------------
    per, t_p = timed(periodic_solution, beam, nt, q0=coarse.q)
    # -- harmonic balance ------------------------------------------------------------------
    (hb, c), t_h = timed(harmonic_balance, beam, args.H, coarse.q)

    i = beam.i_wmid
    t = collocation_times(beam, nt)
    w_per = per.q[0, :, i]
    w_hb = hb.evaluate(c, t)[:, i]
    tf = np.linspace(0.0, T, 1024, endpoint=False)
    w_hb_f = hb.evaluate(c, tf)[:, i]
    print(f"\nperiodic solver: {per.message}, corrections "
          + " ".join(f"{s:.1e}" for s in per.step_history))
    mean, cs, sn = fourier.split(fourier.from_samples(w_per, 8))
    print(f"mid-span deflection (periodic, nt = {nt}): max {w_hb_f.max():.5f} m, min {w_hb_f.min():.5f} m "
          f"(continuous, from the HB series), amplitude (max-min)/2 {amplitude(w_hb_f):.5f} m, mean {mean:.5f} m")
    print("  harmonics k: amplitude [m] / phase of sin(k Omega t + phase) [deg]")
    for k in range(8):
        a = np.hypot(cs[k], sn[k])
        print(f"    {k + 1}: {a:.5f} / {np.degrees(np.arctan2(cs[k], sn[k])):8.2f}")
    A = amplitude(w_per)
    print(f"\ndifferences at the {nt} collocation instants, relative to the amplitude {A:.4f} m:")
    print(f"  periodic vs march 256/period          {rel_diff(coarse.q[:, i], w_per):.2e}")
    print(f"  periodic vs march 512/period          {rel_diff(fine.q[:, i], w_per):.2e}"
          f"   (error ratio 256/512: {rel_diff(coarse.q[:, i], w_per) / rel_diff(fine.q[:, i], w_per):.2f})")
    print(f"  periodic vs Richardson(256, 512)      {rel_diff(rich[:, i], w_per):.2e}")
    print(f"  periodic vs harmonic balance H = {args.H}  {rel_diff(w_hb, w_per):.2e}")
    print(f"  HB vs Richardson(256, 512)            {rel_diff(rich[:, i], w_hb):.2e}")
    left = rel_diff(coarse.history_w[-2 * nt:-nt], coarse.history_w[-nt:])
    print(f"  transient left in the coarse march    {left:.2e} (change over its last period)")
    print("\nwall time [s]:")
    print(f"  periodic solver (nt = {nt}, {per.nit} Newton iterations)   {t_p:7.2f}")
    print(f"  time march 256/period x 24 periods ({coarse.steps} steps, max {coarse.max_newton} Newton it.) {t_c:7.2f}")
    print(f"  time march 512/period x 18 periods ({fine.steps} steps, max {fine.max_newton} Newton it.) {t_f:7.2f}")
    print(f"  harmonic balance (H = {args.H}, {(2 * args.H + 1) * beam.ndof} unknowns)          {t_h:7.2f}")

    branches = {}
    if args.branches:
        neg, t_n = timed(time_march, Example2Beam(Np2=-NP2), 256, 30, nt=nt)
        rBp, t_b = timed(periodic_solution, beam, nt, q0=mirror(beam, np.roll(neg.q, nt // 2, axis=0)))
        (rA, _), t_a = timed(symmetric_branch, nt)
        away, t_w = timed(time_march, beam, 256, 30, nt=nt, q0=rA.q[0, 0], qd0=rA.qd[0, 0])
        hBp = harmonic_balance(beam, args.H, rBp.q[0])
        hA = harmonic_balance(beam, args.H, rA.q[0])
        print("\ncoexisting periodic solutions (mid-span, continuous max/min from the HB series):")
        print(f"  B  (march from rest at t = 0; the one above): {w_hb_f.max():.4f} / {w_hb_f.min():.4f} m")
        wbp = hBp[0].evaluate(hBp[1], tf)[:, i]
        wa = hA[0].evaluate(hA[1], tf)[:, i]
        print(f"  B' (Np -> -Np march from rest, mirrored; stable): {wbp.max():.4f} / {wbp.min():.4f} m"
              f"   [{t_n:.1f} s march + {t_b:.1f} s periodic]")
        print(f"  A  (continuation from the symmetric problem): {wa.max():.4f} / {wa.min():.4f} m   [{t_a:.1f} s]")
        print(f"  march from A over 30 periods ends {rel_diff(away.q[:, i], w_per):.1e} from B "
              f"(A to B: {rel_diff(rA.q[0, :, i], w_per):.2f}): A is unstable   [{t_w:.1f} s]")
        branches = {"B'": wbp, "A (unstable)": wa}

    if args.plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(7, 4))
        ax.plot(tf / T, w_hb_f, "-", color="k", lw=1.2, label=f"harmonic balance, H = {args.H}")
        ax.plot(t / T, w_per, "o", ms=4, mfc="none", label=f"quasi-linearization, nt = {nt}")
        ax.plot(t / T, rich[:, i], "+", ms=6, label="time march (Richardson 256/512 per period)")
        for name, w in branches.items():
            ax.plot(tf / T, w, "--", lw=1, label=name)
        ax.set_xlabel("t / T  (T = 2 pi / Omega)")
        ax.set_ylabel("mid-span deflection w(L/2, t) [m]")
        ax.set_title("Xiong & Yu Example 2 (Fig. 9): lateral deflection at mid-span")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(args.plot, dpi=130)
        print(f"\nplot saved to {args.plot}")


if __name__ == "__main__":
    main()
