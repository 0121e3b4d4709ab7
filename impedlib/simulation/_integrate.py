"""The integration loop: scipy's solver stepped by hand, one segment per stretch between contact switches.

The loop is the one ``solve_ivp`` runs, written out so that every accepted step is kept (a run that
diverges keeps what came before), so that the runaway test costs one comparison per step, and so that the
samples are read off each step's dense output as the step is accepted: the solver's step never depends on
the output grid. With switching functions, each step is searched for a switch (:mod:`._switches`) and the
contact force is watched for its peaks (:mod:`._contacts`); the solver restarts at each switch.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import BDF, DOP853, LSODA, RK23, RK45, Radau

from ._contacts import Contact, ContactRecorder
from ._loop import ClosedLoop, Diverged, LoopError
from ._switches import PROBES, SwitchFinder, locate_root

__all__ = ["SOLVERS", "Run", "integrate"]

SOLVERS = {"RK45": RK45, "RK23": RK23, "DOP853": DOP853, "Radau": Radau, "BDF": BDF, "LSODA": LSODA}


@dataclass
class Run:
    """What one integration produced.

    Attributes
    ----------
    t : ndarray, shape (N,)
        The sample times reached (s): all of the grid, or its part before a failure.
    y : ndarray, shape (N, size)
        The state at those times, read off the dense output of the steps.
    events : list of float
        Switch times (s).
    contacts : list of Contact
        Contacts and their peak forces.
    stats : dict
        ``nfev``, ``nsteps``, ``nsegments``, ``nevents`` (and ``warning`` if the switch search stopped).
    diverged : Diverged or None
        Set if the run stopped because it ran away.
    failure : LoopError or None
        Set if the controller, the environment or the plant raised.
    """

    t: np.ndarray
    y: np.ndarray
    events: list[float]
    contacts: list[Contact]
    stats: dict = field(default_factory=dict)
    diverged: Diverged | None = None
    failure: LoopError | None = None


class _Samples:
    """The output grid, filled step by step from each step's interpolant."""

    def __init__(self, grid: np.ndarray, size: int, t0: float, y0: np.ndarray):
        self.grid = grid
        self.y = np.empty((len(grid), size))
        self.filled = 0
        if len(grid) and grid[0] <= t0:
            self.y[0] = y0
            self.filled = 1

    def due(self, t_end: float) -> bool:
        """True when a sample not yet filled lies at or before ``t_end`` (s)."""
        return self.filled < len(self.grid) and self.grid[self.filled] <= t_end

    def fill(self, dense, t_end: float, *, last: bool = False) -> None:
        """Samples up to ``t_end`` (s) from ``dense``; all remaining samples if ``last``."""
        if not (last or self.due(t_end)):
            return
        i = self.filled
        if not last and (i + 1 == len(self.grid) or self.grid[i + 1] > t_end):
            self.y[i] = dense(min(float(self.grid[i]), t_end))          # one sample: the single-time form
            self.filled = i + 1
            return
        stop = len(self.grid) if last else int(np.searchsorted(self.grid, t_end, side="right"))
        if stop > i:
            self.y[i:stop] = dense(np.minimum(self.grid[i:stop], t_end)).T
            self.filled = stop


class _RkPolynomial:
    """An explicit Runge-Kutta step's interpolant, evaluated without scipy's per-call array set-up.

    scipy's ``RkDenseOutput`` (RK23, RK45) is the polynomial ``y_old + h Q (x, x^2, ..., x^k)`` with
    ``x = (t - t_old) / h``. This evaluates the same products in the same order (the same floats), with
    plain-float powers for one time: the switch search evaluates it at every step's middle, the sampling
    at the step's samples.
    """

    def __init__(self, dense):
        self.t_old, self.h, self.Q, self.y_old = dense.t_old, dense.h, dense.Q, dense.y_old
        self.k = dense.Q.shape[1]

    def __call__(self, t):
        if type(t) is not float and np.ndim(t) != 0:
            x = (np.asarray(t, dtype=float) - self.t_old) / self.h
            powers = np.empty((self.k, x.shape[0]))
            powers[:] = x                                  # the rows x, x^2, ... (a running product)
            np.cumprod(powers, axis=0, out=powers)
            return self.h * (self.Q @ powers) + self.y_old[:, None]
        x = (t - self.t_old) / self.h
        powers = [x]
        for _ in range(self.k - 1):
            powers.append(powers[-1] * x)
        return self.h * (self.Q @ np.array(powers)) + self.y_old


def _interpolant(solver):
    """The solver's dense output for its last step (with a fast single-time form for RK23 and RK45)."""
    dense = solver.dense_output()
    return _RkPolynomial(dense) if type(dense).__name__ == "RkDenseOutput" and hasattr(dense, "Q") else dense


def _exceeds(y: np.ndarray, limit: float) -> bool:
    """True when a component of ``y`` is larger in magnitude than ``limit`` (or infinite).

    A NaN cannot reach the state unnoticed: the right-hand side refuses a non-finite derivative first.
    """
    return not max(map(abs, y.tolist())) < limit


def integrate(loop: ClosedLoop, y0: np.ndarray, grid: np.ndarray, t0: float, t_final: float, *, method: str,
              rtol: float, atol: float, max_step: float, divergence_limit: float, max_events: int) -> Run:
    """Integrate ``loop`` from ``y0`` at ``t0`` to ``t_final`` (s), sampling on ``grid``.

    Never raises for a run that diverges or fails: the reason and the time are on the returned
    :class:`Run`, with the samples computed before.
    """
    samples = _Samples(grid, loop.size, t0, y0)
    switches = SwitchFinder(loop.switching_functions(), t0, y0, max_events)
    contacts = ContactRecorder(loop.force_magnitudes, t0) if switches.active else None
    solver_class = SOLVERS[method]
    stats = {"nfev": 0, "nsteps": 0, "nsegments": 0, "nevents": 0}
    diverged: Diverged | None = None
    failure: LoopError | None = None
    t_start, y_start = t0, y0
    while t_start < t_final:
        solver, switch, steps = None, None, 0
        try:
            solver = solver_class(loop.rhs, t_start, y_start, t_final, rtol=rtol, atol=atol,
                                  max_step=max_step)
            switch, t_start, y_start, steps = _segment(solver, loop, samples, switches, contacts,
                                                           divergence_limit)
        except Diverged as exc:
            diverged, steps = exc, getattr(exc, "steps", 0)
        except LoopError as exc:
            failure, steps = exc, getattr(exc, "steps", 0)
        stats["nfev"] += solver.nfev if solver is not None else 0
        stats["nsteps"] += steps
        stats["nsegments"] += 1 if steps else 0
        if switch is None:               # the end of the run, a divergence or a failure
            break
        switches.restart(switch, y_start)
        if contacts is not None:
            contacts.end(switch.t)
    if contacts is not None:
        contacts.end(contacts.last_time)
    stats["nevents"] = len(switches.times)
    if switches.warning:
        stats["warning"] = switches.warning
    filled = samples.filled
    return Run(t=grid[:filled], y=samples.y[:filled], events=list(switches.times),
               contacts=contacts.contacts if contacts is not None else [], stats=stats, diverged=diverged,
               failure=failure)


def _segment(solver, loop: ClosedLoop, samples: _Samples, switches: SwitchFinder,
             contacts: ContactRecorder | None, divergence_limit: float):
    """Step ``solver`` until the end of the run or the next switch.

    Returns ``(switch or None, t, y, steps)``: where the next segment starts. Raises :class:`Diverged` or
    :class:`LoopError` (with the count of accepted steps on it as ``steps``) when the run stops early.
    """
    steps = 0
    try:
        while solver.status == "running":
            t_old = float(solver.t)
            message = solver.step()
            if solver.status == "failed":
                raise Diverged(float(solver.t), f"the integrator failed: {message}")
            t_new, y_new = float(solver.t), solver.y
            steps += 1
            if _exceeds(y_new, divergence_limit):
                raise _runaway(_interpolant(solver), t_old, t_new, y_new, divergence_limit, samples)
            if contacts is None:                    # no switching functions: just the samples
                if samples.due(t_new) or solver.status == "finished":
                    samples.fill(_interpolant(solver), t_new, last=solver.status == "finished")
                continue
            dense = _interpolant(solver)
            switch = None
            if switches.active:
                ts = [t_old + (t_new - t_old) * f for f in PROBES[:-1]] + [t_new]
                ys = [dense(t) for t in ts[:-1]] + [y_new]
                switch = switches.find(dense, t_old, ts, ys)
            if switch is None:
                samples.fill(dense, t_new, last=solver.status == "finished")
                contacts.observe(dense, t_old, t_new, [t_new], [loop.force_magnitude(t_new, y_new)])
                continue
            y_switch = dense(switch.t)
            if switch.t > t_old:
                samples.fill(dense, switch.t)
                # the force at the switch itself belongs to neither side; a step cut short is seen at its middle
                inside = [t for t in ts if t < switch.t] or [0.5 * (t_old + switch.t)]
                mags = loop.force_magnitudes(np.array(inside), np.column_stack([dense(t) for t in inside]))
                contacts.observe(dense, t_old, switch.t, inside, mags)
            return switch, switch.t, y_switch, steps
    except (Diverged, LoopError) as exc:
        exc.steps = steps
        raise
    return None, float(solver.t), solver.y, steps


def _runaway(dense, t_old: float, t_new: float, y_new: np.ndarray, limit: float, samples: _Samples) -> Diverged:
    """The divergence of a step that ended beyond ``limit``, located within the step when it can be."""
    t_bad = t_new
    if np.all(np.isfinite(y_new)):
        def margin(t, y):
            return limit - float(np.abs(y).max())

        t_bad = locate_root(margin, dense, t_old, t_new, margin(t_old, dense(t_old)), margin(t_new, y_new))
        samples.fill(dense, t_bad)
    return Diverged(t_bad, f"a state exceeded divergence_limit={limit:g}")
