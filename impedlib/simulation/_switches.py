"""Locating the environment's contact switches on the integrator's dense output.

A one-sided contact switches its force law where a switching function ``g(t, y)`` changes sign (the
environment's ``events()``, see ``CONTRIBUTING.md``). The search follows scipy's event handling in
``solve_ivp`` (sign test over each accepted step, root of ``g(t, y(t)) = 0`` on the step's interpolant by
Brent's method, Brent 1973, ch. 4), with two additions for contacts:

- the sign is also tested at the middle of the step (:data:`PROBES`), and a parabola through the start,
  middle and end predicts whether the function crossed zero and back in between (:func:`hidden_crossing`),
  so a contact made and broken within one step is not missed;
- sign flips smaller than a round-off floor (a tiny fraction of the largest magnitude the function has
  shown) are ignored, so a function that hovers at zero in a resting contact does not chatter.

The integrator restarts at the earliest root. :class:`SwitchFinder` carries the few values the search needs
from one step to the next; the helpers above it are stateless.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq, minimize_scalar

__all__ = ["PROBES", "Switch", "SwitchFinder", "crossed", "first_crossing", "hidden_crossing", "locate_root",
           "step_past"]

EPS = float(np.finfo(float).eps)

PROBES = (0.5, 1.0)
"""Fractions of a step at which the switching functions are tested (the last one is the step's end). With
the step's start these are three points: enough for the parabola of :func:`hidden_crossing`."""

_FLOOR = 1e-12           # sign flips below this fraction of a function's largest magnitude are round-off
_STALL_LIMIT = 50        # this many switches in a row that do not advance time: chatter, stop restarting


def crossed(before: float, after: float) -> bool:
    """True when a switching function changed sign (or reached zero) between two times.

    Examples
    --------
    >>> crossed(-1.0, 2.0), crossed(1.0, 0.0), crossed(0.0, 1.0), crossed(1.0, 3.0)
    (True, True, False, False)
    """
    return (before < 0.0 < after) or (before > 0.0 > after) or (after == 0.0 and before != 0.0)


def locate_root(fun: Callable[[float, np.ndarray], float], dense, t_a: float, t_b: float, g_a: float,
                g_b: float) -> float:
    """The time (s) in ``[t_a, t_b]`` at which ``fun(t, dense(t))`` is zero, by Brent's method.

    Parameters
    ----------
    fun : callable
        ``fun(t, y) -> float``, with ``g_a`` and ``g_b`` its values at the ends (of opposite signs, or
        ``g_b == 0``).
    dense : callable
        The step's interpolant ``dense(t) -> y``.
    t_a, t_b : float
        The bracket (s).
    g_a, g_b : float
        ``fun`` at ``t_a`` and ``t_b``.

    Returns
    -------
    float
        The root (s), to about four machine epsilons (as ``solve_ivp`` locates its events).

    Examples
    --------
    >>> round(locate_root(lambda t, y: y[0] - 0.25, lambda t: np.array([t]), 0.0, 1.0, -0.25, 0.75), 12)
    0.25
    """
    if g_b == 0.0:
        return t_b

    def g(t):
        return g_a if t == t_a else fun(t, dense(t))

    return float(brentq(g, t_a, t_b, xtol=4 * EPS, rtol=4 * EPS))


def step_past(fun: Callable[[float, np.ndarray], float], dense, root: float, t_b: float,
              g_b: float) -> tuple[float, float]:
    """The first time at or just after ``root`` at which ``fun`` has the sign it has at ``t_b``.

    Brent's root lies within a few epsilons of the switch, on either side of it, and near the root the
    function's sign is round-off noise; the offsets tried double from four epsilons until the sign is the
    new one. Restarting the
    integration on the far side means the new segment starts in the new force law: its first evaluation
    of the right-hand side agrees with the rest of its first step (an implicit method would otherwise
    see the discontinuity inside its first step).

    Returns
    -------
    tuple of float
        The time (s) and the value of ``fun`` there (never of the old sign; ``t_b`` and ``g_b`` if no
        earlier time qualifies).

    Examples
    --------
    >>> t, g = step_past(lambda t, y: y[0] - 0.1, lambda t: np.array([t]), 0.1 - 1e-17, 1.0, 0.9)
    >>> t >= 0.1 and g >= 0.0
    True
    """
    spacing = 4 * EPS * max(1.0, abs(root))
    offset = 0.0
    while True:                        # root, then root + 4 eps, 8 eps, 16 eps, ...: past the round-off noise
        t = root + offset
        if t >= t_b:
            return t_b, g_b
        g = float(fun(t, dense(t)))
        if g != 0.0 and (g > 0.0) == (g_b > 0.0):
            return t, g
        offset = spacing if offset == 0.0 else 2.0 * offset


def first_crossing(times: Sequence[float], values: Sequence[float],
                   floor: float) -> tuple[float, float, float, float] | None:
    """The first pair of neighbouring probes between which a function changes sign by more than ``floor``.

    Returns
    -------
    tuple or None
        ``(t_a, t_b, g_a, g_b)``: the bracket (s) and the function's values at its ends.

    Examples
    --------
    >>> first_crossing([0.0, 0.5, 1.0], [-1.0, -0.5, 0.5], 1e-12)
    (0.5, 1.0, -0.5, 0.5)
    """
    for j in range(1, len(times)):
        g_a, g_b = values[j - 1], values[j]
        if crossed(g_a, g_b) and max(abs(g_a), abs(g_b)) > floor:
            return times[j - 1], times[j], g_a, g_b
    return None


def hidden_crossing(fun: Callable[[float, np.ndarray], float], dense, times: Sequence[float],
                    values: Sequence[float], floor: float) -> tuple[float, float, float, float] | None:
    """A brief excursion across zero between probes that all have one sign (a grazing contact).

    For each three neighbouring probes of one sign, the parabola through them predicts the function's
    extremum. If the extremum lies between the outer two and the parabola crosses zero there, the extremum
    is searched on the interpolant (bounded Brent, Brent 1973, ch. 5) and, if the function really crosses,
    the bracket from the left probe to the extremum is returned.

    Returns
    -------
    tuple or None
        ``(t_a, t_b, g_a, g_b)`` as :func:`first_crossing` returns it.

    Examples
    --------
    >>> bump = lambda t, y: 1e-3 - (y[0] - 0.4) ** 2       # positive only for |t - 0.4| < 0.0316
    >>> line = lambda t: np.array([t])
    >>> a, b, ga, gb = hidden_crossing(bump, line, [0.0, 0.5, 1.0], [bump(t, [t]) for t in (0.0, 0.5, 1.0)],
    ...                                1e-12)
    >>> a, round(b, 6), gb > 0
    (0.0, 0.4, True)
    >>> late = lambda t, y: 5e-3 - (y[0] - 0.9) ** 2      # the end is closer to zero than the middle
    >>> a, b, ga, gb = hidden_crossing(late, line, [0.0, 0.5, 1.0], [late(t, [t]) for t in (0.0, 0.5, 1.0)],
    ...                                1e-12)
    >>> a, round(b, 6), gb > 0
    (0.0, 0.9, True)
    """
    for j in range(1, len(times) - 1):
        g0, g1, g2 = values[j - 1], values[j], values[j + 1]
        side = 1.0 if g1 > 0 else -1.0
        if g1 == 0.0 or side * g0 <= 0.0 or side * g2 <= 0.0:
            continue
        t0, t1, t2 = times[j - 1], times[j], times[j + 1]
        # the parabola through the three probes, in Newton's divided-difference form
        d01, d12 = (g1 - g0) / (t1 - t0), (g2 - g1) / (t2 - t1)
        curvature = (d12 - d01) / (t2 - t0)
        if side * curvature <= 0.0:
            continue                                   # it bends away from zero: no extremum toward it
        t_v = 0.5 * (t0 + t1) - d01 / (2.0 * curvature)
        if not t0 < t_v < t2 or side * (g0 + d01 * (t_v - t0) + curvature * (t_v - t0) * (t_v - t1)) > 0.0:
            continue                                   # the parabola stays on one side between the probes
        found = minimize_scalar(lambda t, s=side: s * fun(t, dense(t)), bounds=(t0, t2), method="bounded",
                                options={"xatol": 4 * EPS * max(1.0, abs(t2))})
        g_min = side * float(found.fun)
        if side * g_min < 0.0 and abs(g_min) > floor:
            return t0, float(found.x), g0, g_min
    return None


@dataclass(frozen=True)
class Switch:
    """A located switch: its time (s), the indices of the functions that fired, their values after it."""

    t: float
    fired: tuple[int, ...]
    after: tuple[float, ...]


class SwitchFinder:
    """The switch search of one simulation: sign tests inside each step, roots, restarts.

    Parameters
    ----------
    functions : sequence of callable
        Switching functions ``g(t, y) -> float`` of the solver's state.
    t0 : float
        Start time (s).
    y0 : ndarray
        Initial state.
    max_events : int
        After this many switches the search stops (later switches are integrated through).

    Attributes
    ----------
    active : bool
        False when there are no functions, or after ``max_events`` switches or a chatter.
    times : list of float
        The switch times found so far (s).
    warning : str or None
        Why the search stopped early, if it did.
    """

    def __init__(self, functions: Sequence[Callable], t0: float, y0: np.ndarray, max_events: int):
        self.functions = list(functions)
        self.values = [g(t0, y0) for g in self.functions]       # each function at the current step's start
        self.scale = [abs(v) for v in self.values]              # the largest magnitude each has shown
        self.max_events = max_events
        self.active = bool(self.functions)
        self.times: list[float] = []
        self.warning: str | None = None
        self._stalled = 0

    def find(self, dense, t_old: float, ts: Sequence[float], ys: Sequence[np.ndarray]) -> Switch | None:
        """The earliest switch within one accepted step, or None (then the step's end values are kept).

        Parameters
        ----------
        dense : callable
            The step's interpolant.
        t_old : float
            The step's start (s).
        ts : sequence of float
            Probe times inside the step, increasing, the last one the step's end.
        ys : sequence of ndarray
            The state at each probe time.
        """
        best: tuple[float, int, float, float] | None = None   # (root, index, bracket end, value there)
        ends = list(self.values)
        times = [t_old, *ts]
        for k, g in enumerate(self.functions):
            values = [self.values[k]] + [g(t, y) for t, y in zip(ts, ys, strict=True)]
            self.scale[k] = max(self.scale[k], max(abs(v) for v in values))
            floor = _FLOOR * self.scale[k]
            bracket = first_crossing(times, values, floor) or hidden_crossing(g, dense, times, values, floor)
            if bracket is None:
                ends[k] = values[-1]
                continue
            t_a, t_b, g_a, g_b = bracket
            root = locate_root(g, dense, t_a, t_b, g_a, g_b)
            if best is None or root < best[0]:
                best = (root, k, t_b, g_b)
        if best is None:
            self.values = ends
            return None
        root, k, t_b, g_b = best
        if g_b == 0.0:
            return Switch(t=root, fired=(k,), after=(0.0,))
        t_switch, g_after = step_past(self.functions[k], dense, root, t_b, g_b)
        return Switch(t=t_switch, fired=(k,), after=(g_after,))

    def restart(self, switch: Switch, y_switch: np.ndarray) -> None:
        """Record ``switch`` and prepare the search for the segment that starts there."""
        stalled = bool(self.times) and switch.t - self.times[-1] <= 64 * EPS * max(1.0, abs(switch.t))
        self._stalled = self._stalled + 1 if stalled else 0
        self.times.append(switch.t)
        old = self.values
        self.values = [g(switch.t, y_switch) for g in self.functions]
        for k, after in zip(switch.fired, switch.after, strict=True):
            # at the restart the function is (numerically) zero: record the side it has just crossed to, so
            # the first step of the new segment does not see the same crossing again
            side = np.sign(after) if after != 0 else -np.sign(old[k])
            self.values[k] = float(side) * max(abs(self.values[k]), 1e-300)
        if len(self.times) >= self.max_events:
            self.active = False
            self.warning = (f"more than {self.max_events} contact switches: later switches were integrated "
                            "through without restarting")
        elif self._stalled >= _STALL_LIMIT:
            self.active = False
            self.warning = (f"the environment's switching functions chattered about zero at t = {switch.t:.6g} "
                            "s: later switches were integrated through without restarting")
