"""The fuselage's periodic receptance, probed through FMI (issue 12, docs/coupling.md).

The fuselage FMU solves, per harmonic n, the linear periodic response of the paper's
eq. (32): (K_F - (n Omega)^2 M_F + i n Omega C_F) U_n = B F_n. Its periodic map
x = F(f) (hub-load coefficients in, junction-motion coefficients out) is therefore affine,

    F(f) = H f + c,

with c = F(0) (zero for the shipped airframes) and H the harmonic receptance, a
block-diagonal matrix (one 6 x 6 block per harmonic, coupling cos and sin). `probe` obtains
H column by column, one periodic doStep per active coefficient (the coupling's harmonic
filter decides which are active): 6 (2 m + 1) doSteps for m kept harmonics, a few ms in all.
The master still reaches the fuselage only through FMI; a third-party fuselage FMU that is
not affine is detected by `Receptance.check` against each real fuselage evaluation.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from helicosim_fmi import contract, fourier

# probe amplitudes: a realistic hub load (N, N m), so the junction response is far above
# round-off; the map is affine, so the amplitude does not change H
PROBE_FORCE = 1.0e4
PROBE_MOMENT = 1.0e4


@dataclass
class Receptance:
    """F(f) = H f + c on the active coefficients `index` of the flattened (6, 2N+1) layout."""

    H: np.ndarray          # (na, na)  [m/N, rad/(N m), ...]
    c: np.ndarray          # (na,)
    index: np.ndarray      # (na,) flat indices into the (6, 2N+1) coefficient array
    shape: tuple[int, int]
    probes: int            # fuselage doSteps spent
    seconds: float         # wall time of those doSteps

    def apply(self, f: np.ndarray) -> np.ndarray:
        """H f + c for a full (6, 2N+1) load array; the result on the active entries (na,)."""
        return self.H @ np.asarray(f, dtype=float).ravel()[self.index] + self.c

    def check(self, f: np.ndarray, x_tilde: np.ndarray) -> float:
        """Relative difference between the affine model and a real fuselage evaluation."""
        pred = self.apply(f)
        real = np.asarray(x_tilde, dtype=float).ravel()[self.index]
        return float(np.linalg.norm(pred - real) / max(np.linalg.norm(real), 1e-300))


def active_index(harmonics: int, mask: np.ndarray | None) -> np.ndarray:
    """Flat indices of the exchanged coefficients (all, or the coupling filter's)."""
    keep = np.ones(2 * harmonics + 1) if mask is None else mask
    return fourier.flat_index(keep, len(contract.JUNCTION))


def probe(fuselage, harmonics: int, mask: np.ndarray | None = None) -> Receptance:
    """H and c of a `periodic_fmus.FuselagePeriodic` (one doStep per active load coefficient)."""
    shape = (len(contract.HUB_LOADS), 2 * harmonics + 1)
    index = active_index(harmonics, mask)
    t0, calls0 = fuselage.fmu.fmi_time, fuselage.calls
    zero = np.zeros(shape)
    c = fuselage.step(zero).ravel()[index]
    H = np.empty((index.size, index.size))
    scale = np.where(np.arange(len(contract.HUB_LOADS)) < 3, PROBE_FORCE, PROBE_MOMENT)
    for j, flat in enumerate(index):
        f = zero.copy()
        row = flat // shape[1]
        f.flat[flat] = scale[row]
        H[:, j] = (fuselage.step(f).ravel()[index] - c) / scale[row]
    return Receptance(H=H, c=c, index=index, shape=shape, probes=fuselage.calls - calls0,
                      seconds=fuselage.fmu.fmi_time - t0)


def inertia_jacobian(inertia: np.ndarray, omega: float, harmonics: int, index: np.ndarray) -> np.ndarray:
    """The rigid-body part of the rotor's Jacobian d(hub loads)/d(junction motion) on the
    active coefficients: F = -M a and a_n = -(n Omega)^2 x_n give dF_n/dx_n = (n Omega)^2 M
    for the cos and the sin coefficient of harmonic n (0 for the mean)."""
    m = 2 * harmonics + 1
    n = np.concatenate([[0], np.arange(1, harmonics + 1), np.arange(1, harmonics + 1)])
    comp, slot = np.divmod(index, m)
    same = slot[:, None] == slot[None, :]
    w2 = (n[slot] * omega) ** 2
    return np.where(same, np.asarray(inertia, dtype=float)[comp[:, None], comp[None, :]] * w2[:, None], 0.0)
