"""The one-blade reduction of the periodic problem: identical blades under blade-passage hub motion.

Blade k (k = 0..N_b-1) sits at psi_k = Omega t + 2 pi k / N_b. When the junction motion
carries only the mean and multiples of N_b per rev (a still hub, or what the master's
default coupling filter exchanges), every blade sees the same motion delayed by k/N_b rev,
so its periodic response is blade 1's shifted: q_k(t) = q_1(t + k T / N_b). Only blade 1 is
then solved (its thrust counted N_b times in the inflow balance) and the others are its
shifts on the collocation grid, exact because n_t is a multiple of N_b.
"""
from __future__ import annotations

import numpy as np

from .fmi import fourier


def passage_harmonics_only(junction: np.ndarray, blades: int) -> bool:
    """True when the junction coefficients (6, 2N+1) hold only the mean and multiples of
    `blades` per rev."""
    other = fourier.blade_passage_mask(fourier.harmonics_of(junction), blades) == 0.0
    return not np.any(junction[:, other])


def grid_size(steps_per_rev: int, blades: int) -> int:
    """Collocation instants per rev: steps_per_rev rounded up to a multiple of N_b, so that
    every blade sees the same discrete problem shifted by whole steps (fixed-frame
    filtering then holds to round-off)."""
    return blades * int(np.ceil(steps_per_rev / blades))


def all_blades(one: np.ndarray, blades: int) -> np.ndarray:
    """(N_b, n_t, ...) from blade 1's samples (n_t, ...): blade k is blade 1 advanced by
    k n_t / N_b instants."""
    shift = one.shape[0] // blades
    return np.stack([np.roll(one, -k * shift, axis=0) for k in range(blades)])
