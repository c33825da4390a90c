"""Globalization of the periodic Newton iteration: continuation in the advance ratio (issue 12).

Newton's method on the periodic problem (periodic.py) converges from the steady stretched
blade in vacuum (the elastic blade's initial guess) over most of the envelope, but not
everywhere: the hingeless blade of scenarios/hingeless-forward.toml at mu = 0.4 diverges
(the first correction throws the tip about 1 m up, the next ones wind the elastic twist up
to tens of radians). The same blade converges at mu = 0.2 or 0.3, and from that periodic
answer it converges at mu = 0.4 in 7-12 Newton iterations. So, when a solve fails by itself
(diverged, not finite, or out of iterations; not a failure of the linear solves), it is
repeated along the forward speed V -> s V, s = FIRST, then growing (s + 2 (s - s_last),
capped at 1) after each converged stage and halving the step after each failed one, each
stage starting from the last converged one (the model's warm start), down to a step of
MIN_STEP; the intermediate stages on a grid of half the steps (COARSE). The last stage is
the original flight condition on the original grid, restored exactly (an unchanged value
rebuilds a bitwise-identical model, RotorModel.set_controls), so the answer is that of
Newton's method at the requested condition, from a better start.

A solve that converges by itself never comes here: its iterates, and the shipped scenarios'
numbers, are those of plain Newton. Measured alternatives (docs/rotor.md): an Armijo
backtracking line search on the scaled residual stalls (steps of 2^-7, residual 3.7e-2 ->
3.2e-2 in 60 iterations; presumably the stiff axial residual makes a narrow curved valley
of the merit function); the rotor's own transient march reaches periodicity, but only with 96
steps per rev (24 diverge in the second revolution) and in 15 revolutions (54 s, against
1 s for the continuation, 4 elements).
"""
from __future__ import annotations

import numpy as np

from .fmi import fourier

FIRST = 0.5           # the first stage: half the forward speed
MIN_STEP = 1.0 / 16   # the smallest continuation step, as a fraction of the forward speed
# the intermediate stages (s < 1) are solved on a grid of half the instants when that grid
# still resolves the model's harmonics: they only provide the start of the next stage, and
# cost some 3 times less there (8 elements, 66 -> 33 instants: 2.6 s against 6.9 s, the final
# stage from the interpolated start taking the same 12 Newton iterations)
COARSE = True


def applies(model, sol) -> bool:
    """True when `sol` (a PeriodicSolution) failed in the Newton iteration itself (a failure
    of the linear solves carries its traceback in `debug`, and is not one continuation
    could mend) and the rotor is in forward flight (there is an advance ratio to follow)."""
    return not sol.success and not sol.debug and model.p["flight.speed"] != 0.0


def _coarse_model(model):
    """The model on a grid of half the steps per rev (None when that grid would not resolve
    its harmonics), starting from the model's warm start."""
    steps = model.p["solver.steps_per_rev"] // 2
    if steps <= 2 * model.N + 1:
        return None
    coarse = type(model)(dict(model.p, **{"solver.steps_per_rev": steps}))
    coarse.use_blade_symmetry = model.use_blade_symmetry
    if model._warm is not None:
        coarse._warm = (_resample(model._warm[0], coarse.nt), model._warm[1])
    return coarse


def _resample(q, nt: int):
    """q (blades, n_t', ndof) on grid(n_t') -> its trigonometric interpolant on grid(nt)."""
    x = np.moveaxis(np.asarray(q, dtype=float), 1, -1)
    coeffs = fourier.from_samples(x, (x.shape[-1] - 1) // 2)
    return np.moveaxis(fourier.evaluate(coeffs, fourier.grid(nt), 0), -1, 1)


def _set_speed(model, speed: float) -> None:
    p = dict(model.p)
    p["flight.speed"] = speed
    model.p = p
    model.set_controls()          # rebuilds mu, the inflow and the air velocity from p


def in_advance_ratio(model, junction, failed):
    """Re-solve by continuation in the forward speed after `failed` (the solve at the
    requested condition); returns the PeriodicSolution at the requested condition, with
    `globalization` and `stages` filled in. On failure: `failed`, its message extended by
    the continuation's diagnosis (one line), the model's warm start as it was before."""
    speed = model.p["flight.speed"]
    warm, linearization = model._warm, model._linearization
    stages = [(float(model.mu), False, failed.nit, failed.njev, model.nt)]
    done, trial = 0.0, FIRST
    solved = []
    sol = failed
    coarse = _coarse_model(model) if COARSE else None
    try:
        while True:
            target = model if trial == 1.0 or coarse is None else coarse
            _set_speed(target, speed if trial == 1.0 else trial * speed)
            if target is model and coarse is not None and coarse._warm is not None:
                model._warm = (_resample(coarse._warm[0], model.nt), coarse._warm[1])
            sol = target._solve_periodic(junction)
            stages.append((float(target.mu), sol.success, sol.nit, sol.njev, target.nt))
            if sol.success:
                solved.append(float(target.mu))
                if trial == 1.0:
                    break
                done, trial = trial, min(1.0, trial + 2.0 * (trial - done))
            else:
                step = 0.5 * (trial - done)
                if step < MIN_STEP:
                    break
                trial = done + step
    finally:
        _set_speed(model, speed)
    path = ">".join(f"{m:.3g}" for m in solved)
    if sol.success:
        sol.globalization = f"continuation mu {path}"
        sol.stages = stages
        return sol
    model._warm, model._linearization = warm, linearization
    tried = ", ".join(f"{m:.3g} {'ok' if ok else 'failed'}" for m, ok, *_ in stages[1:])
    failed.message = (f"{failed.message}; continuation in the advance ratio (mu {tried}; "
                      f"at mu {stages[-1][0]:.3g}: {sol.message})")
    failed.stages = stages
    failed.globalization = f"continuation mu {path + '>' if solved else ''}{stages[-1][0]:.3g} failed"
    return failed
