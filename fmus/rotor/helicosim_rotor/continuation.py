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
MIN_STEP. The last stage is the original flight condition, restored exactly (an unchanged
value rebuilds a bitwise-identical model, RotorModel.set_controls), so the answer is that
of Newton's method at the requested condition, from a better start.

A solve that converges by itself never comes here: its iterates, and the shipped scenarios'
numbers, are those of plain Newton. Measured alternatives (docs/rotor.md): an Armijo
backtracking line search on the scaled residual stalls (steps of 2^-7, residual 3.7e-2 ->
3.2e-2 in 60 iterations: the stiff axial residual makes a narrow curved valley of the
merit function); the rotor's own transient march reaches periodicity, but only with 96
steps per rev (24 diverge in the second revolution) and in 15 revolutions (54 s, against
1 s for the continuation, 4 elements).
"""
from __future__ import annotations

FIRST = 0.5           # the first stage: half the forward speed
MIN_STEP = 1.0 / 16   # the smallest continuation step, as a fraction of the forward speed


def applies(model, sol) -> bool:
    """True when `sol` (a PeriodicSolution) failed in the Newton iteration itself (a failure
    of the linear solves carries its traceback in `debug`, and is not one continuation
    could mend) and the rotor is in forward flight (there is an advance ratio to follow)."""
    return not sol.success and not sol.debug and model.p["flight.speed"] != 0.0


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
    stages = [(float(model.mu), False, failed.nit, failed.njev)]
    done, trial = 0.0, FIRST
    solved = []
    sol = failed
    try:
        while True:
            _set_speed(model, speed if trial == 1.0 else trial * speed)
            sol = model._solve_periodic(junction)
            stages.append((float(model.mu), sol.success, sol.nit, sol.njev))
            if sol.success:
                solved.append(float(model.mu))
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
    tried = ", ".join(f"{m:.3g} {'ok' if ok else 'failed'}" for m, ok, _, _ in stages[1:])
    failed.message = (f"{failed.message}; continuation in the advance ratio (mu {tried}; "
                      f"at mu {stages[-1][0]:.3g}: {sol.message})")
    failed.stages = stages
    failed.globalization = f"continuation mu {path + '>' if solved else ''}{stages[-1][0]:.3g} failed"
    return failed
