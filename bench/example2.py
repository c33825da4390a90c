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
    python bench/example2.py --study-json OUT.json [--study-plot fig.png]   (`cosim study paper`)

--study-json: the paper's 90 time steps ("After only 90 time steps", section 4) against our
converged answer, for the study's report (helicosim.study): the quasi-linearization with 90
collocation instants a period, and a generalized-alpha march with 90 steps a period (the other
reading of the paper's count), each against the harmonic balance with H = 48 (converged: H = 56
changes it by 1.3e-6 of the amplitude, docs/verification.md); written as JSON.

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
                            periodic_solution, resample, richardson, symmetric_branch, time_march)
from test_example2 import amplitude, harmonic_balance, rel_diff  # noqa: E402
from helicosim_rotor.fmi import fourier  # noqa: E402


def timed(fun, *a, **k):
    t0 = time.perf_counter()
    out = fun(*a, **k)
    return out, time.perf_counter() - t0


def study(path, plot=None, nt=90, H=48, periods=12):
    """The paper's 90 time steps against the converged answer (module docstring); JSON to path."""
    import json
    beam = Example2Beam()
    T = 2 * np.pi / beam.Omega
    i = beam.i_wmid
    # the start (selects the branch B of docs/elastic-blade.md): a march from rest, 256 steps a
    # period (coarser marches from rest diverge in the first period's Newton), resampled to nt
    start, t_s = timed(time_march, beam, 256, periods, nt=64)
    q_start = resample(start.q, nt)
    per, t_p = timed(periodic_solution, beam, nt, q0=q_start)
    (hb, c), t_h = timed(harmonic_balance, beam, H, start.q)
    try:             # the other reading: a march of nt steps a period, from the start's last state
        march, t_m = timed(time_march, beam, nt, 4, nt=nt, q0=start.state[0][0], qd0=start.state[1][0],
                           t0=start.t_end)
        march_error = None
    except Exception as exc:    # noqa: BLE001 -- reported in the study
        march, t_m, march_error = None, 0.0, " ".join(str(exc).split())
    t = collocation_times(beam, nt)
    w_hb = hb.evaluate(c, t)[:, i]
    tf = np.linspace(0.0, T, 720, endpoint=False)
    w_f = hb.evaluate(c, tf)[:, i]
    A = amplitude(w_f)
    out = {"nt": nt, "H": H, "amplitude_m": A, "max_m": float(w_f.max()), "min_m": float(w_f.min()),
           "periodic": {"converged": bool(per.success), "newton_iterations": int(per.nit),
                        "max_diff_rel": float(np.max(np.abs(per.q[0, :, i] - w_hb)) / A),
                        "max_m": float(per.q[0, :, i].max()), "min_m": float(per.q[0, :, i].min()),
                        "seconds": t_p},
           "start": {"steps_per_period": 256, "periods": periods,
                     "transient_left_rel": rel_diff(start.history_w[-128:-64], start.history_w[-64:]),
                     "max_diff_rel": float(np.max(np.abs(q_start[:, i] - w_hb)) / A), "seconds": t_s},
           "march": ({"steps_per_period": nt, "periods": 4, "error": None,
                      "max_diff_rel": float(np.max(np.abs(march.q[:, i] - w_hb)) / A), "seconds": t_m}
                     if march is not None else {"steps_per_period": nt, "error": march_error}),
           "harmonic_balance_seconds": t_h,
           "t_over_T": list(map(float, t / T)), "w_periodic": list(map(float, per.q[0, :, i])),
           "w_march": None if march is None else list(map(float, march.q[:, i])),
           "w_converged": list(map(float, w_hb))}
    Path(path).write_text(json.dumps(out, indent=1) + "\n")
    if plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(7, 3.8))
        ax.plot(tf / T, w_f, "-", color="k", lw=1.2, label=f"converged: harmonic balance, H = {H}")
        ax.plot(t / T, per.q[0, :, i], "o", ms=3, mfc="none", label=f"quasi-linearization, {nt} instants")
        if march is not None:
            ax.plot(t / T, march.q[:, i], "+", ms=4, label=f"time march, {nt} steps a period")
        ax.set_xlabel("t / T  (T = 2 pi / Omega)")
        ax.set_ylabel("mid-span deflection w(L/2, t) [m]")
        ax.set_title("Example 2 (Fig. 9): the paper's 90 time steps against the converged answer", fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(plot, dpi=100)
        plt.close(fig)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--nt", type=int, default=64, help="collocation instants of the periodic solver")
    ap.add_argument("--H", type=int, default=48, help="harmonics of the harmonic balance")
    ap.add_argument("--plot", help="save mid-span deflection over one period (like Fig. 9) to this file")
    ap.add_argument("--branches", action="store_true", help="also the coexisting solutions B' and A")
    ap.add_argument("--study-json", help="only the study's comparison (90 time steps) to this JSON file")
    ap.add_argument("--study-plot", help="with --study-json: its figure")
    args = ap.parse_args(argv)
    if args.study_json:
        study(args.study_json, args.study_plot)
        return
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
