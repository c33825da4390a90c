"""The free-free trim controller's loop on one rigid-body coordinate (docs/fuselage.md).

q'' = lam2 q - (k_p qb + k_d qb' + k_i z), z' = qb, qb the average of q over one rotor
revolution T = 2 pi / Omega (the fuselage FMU's transient, helicosim_fuselage/transient.py),
k_p, k_d, k_i = 3 w^2, 3 w, w^3 (triple pole at w = 2 pi f without the average). lam2 > 0: a
negative stiffness (the thrust's follower tilt without the preload's load stiffness gave
lam2 = 22 1/s^2 on the as350-class airframe). Marched explicitly at 64 steps a revolution
for 30 s from q = 1e-3; "stable" when the peak of the second half is below 1 % of the
first half's. Prints, per rotor speed and lam2, the trim frequencies that pass. Asserts
nothing.

    python bench/bench_trim_loop.py
"""
from __future__ import annotations

import numpy as np


def decay(fc: float, lam2: float, omega: float, tend: float = 30.0, spr: int = 64) -> float:
    T = 2 * np.pi / omega
    h, n = T / spr, spr
    wt = 2 * np.pi * fc
    kp, kd, ki = 3 * wt**2, 3 * wt, wt**3
    q, v, z = 1e-3, 0.0, 0.0
    hist = [q] * (n + 1)
    peaks = []
    for _ in range(int(tend / h)):
        H = np.asarray(hist[-(n + 1):])
        qb = (0.5 * H[0] + H[1:-1].sum() + 0.5 * H[-1]) / n
        qbd = (H[-1] - H[0]) / T
        a = lam2 * q - (kp * qb + kd * qbd + ki * z)
        v += h * a
        q += h * v
        z += h * qb
        hist.append(q)
        peaks.append(abs(q))
    p = np.asarray(peaks)
    return float(p[len(p) // 2:].max() / max(p[:len(p) // 2].max(), 1e-300))


def main():
    freqs = np.round(np.arange(0.1, 1.55, 0.1), 2)
    for omega in (20.0, 27.0, 40.42, 60.0):
        for lam2 in (0.0, 22.0):
            ok = [float(f) for f in freqs if decay(f, lam2, omega) < 1e-2]
            print(f"Omega {omega:5.2f} rad/s ({60 * omega / 2 / np.pi:4.0f} rpm), lam2 {lam2:4.0f} 1/s^2: "
                  f"stable and decaying for trim_frequency in {ok} Hz", flush=True)


if __name__ == "__main__":
    main()
