"""Contact extremes found on the integrator's dense output, whatever the output grid.

A sample grid of 10 ms misses the impact peak of a stiff wall: the peak lasts a millisecond. The simulator
therefore watches the contact force inside every step, on the step's interpolant, and records each contact's
peak. A *contact* is a stretch of the run between two switches of the environment's force law (or the start
or end of the run) over which the force is not zero everywhere. Its peak ``|f_int|`` is first taken at the
end of each step (the right-hand side's last evaluation, for an explicit Runge-Kutta step), or inside a
step that a switch cuts short, then refined by a bounded Brent maximisation on the dense output between the
best point's neighbours (Brent 1973, ch. 5).
"""

from __future__ import annotations

import bisect
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar

__all__ = ["Contact", "ContactRecorder"]


@dataclass(frozen=True)
class Contact:
    """One contact with the environment, between two switches of its force law.

    Its fields are also the constructor's parameters; :func:`~impedlib.simulation.simulate` builds them
    (``Trajectory.contacts``).

    Parameters
    ----------
    t_start, t_end : float
        The switch that made the contact and the one that broke it (s); the start or end of the run if the
        contact was already made, or was not yet broken.
    peak_force : float
        The largest magnitude ``|f_int|`` (N) of the force during the contact, located on the integrator's
        dense output (not on the sample grid).
    t_peak : float
        When it occurs (s).

    Examples
    --------
    >>> Contact(t_start=0.1, t_end=0.13, peak_force=34.3, t_peak=0.115)
    Contact(t_start=0.1, t_end=0.13, peak_force=34.3, t_peak=0.115)
    """

    t_start: float
    t_end: float
    peak_force: float
    t_peak: float


class ContactRecorder:
    """Watches ``|f_int|`` through the steps of one segment at a time and records the contacts.

    Parameters
    ----------
    magnitudes : callable
        ``magnitudes(t, y) -> |f_int|`` for times ``t`` (k,) and states ``y`` (size, k), in N: used to
        refine each peak on the dense output.
    t0 : float
        The start of the run (s): the first segment begins there.

    Attributes
    ----------
    contacts : list of Contact
        The contacts closed so far.
    """

    def __init__(self, magnitudes: Callable[[np.ndarray, np.ndarray], np.ndarray], t0: float):
        self.magnitudes = magnitudes
        self.contacts: list[Contact] = []
        self.begin(t0)

    def begin(self, t: float) -> None:
        """A segment (the stretch between two switches) starts at ``t`` (s)."""
        self._start = t
        self._steps: list[tuple[float, float, object, list]] = []   # (t_old, t_end, dense, sample times)
        self._best = (0.0, t, -1, -1)                                      # (|f|, t, step index, probe index)

    def observe(self, dense, t_old: float, t_end: float, ts, mags) -> None:
        """Take in one accepted step ``[t_old, t_end]`` with ``|f_int|`` (N) ``mags`` at times ``ts`` in it."""
        self._steps.append((t_old, t_end, dense, ts))
        if len(ts) == 0:
            return
        j = 0 if len(mags) == 1 else int(np.argmax(mags))
        if mags[j] > self._best[0]:
            self._best = (float(mags[j]), float(ts[j]), len(self._steps) - 1, j)

    @property
    def last_time(self) -> float:
        """The end of the last step taken in (s), or the segment's start."""
        return self._steps[-1][1] if self._steps else self._start

    def end(self, t: float) -> None:
        """The segment ends at ``t`` (s): record it as a contact if the force was not zero in it."""
        peak, t_peak, i, j = self._best
        if peak > 0.0:
            peak, t_peak = self._refine(peak, t_peak, i, j)
            self.contacts.append(Contact(t_start=float(self._start), t_end=float(t), peak_force=peak,
                                         t_peak=t_peak))
        self.begin(t)

    def _refine(self, peak: float, t_peak: float, i: int, j: int) -> tuple[float, float]:
        """Maximise ``|f_int|`` on the dense output between the neighbours of the best probe."""
        t_old, t_end, _, ts = self._steps[i]
        lower = float(ts[j - 1]) if j > 0 else t_old
        if j + 1 < len(ts):
            upper = float(ts[j + 1])
        elif i + 1 < len(self._steps):
            after = self._steps[i + 1]
            upper = float(after[3][0]) if len(after[3]) else after[1]
        else:
            upper = t_end
        if not upper > lower:
            return peak, t_peak
        ends = [step[1] for step in self._steps]

        def negative_magnitude(t: float) -> float:
            k = min(bisect.bisect_left(ends, t), len(self._steps) - 1)
            dense = self._steps[k][2]
            return -float(self.magnitudes(np.array([t]), dense(t)[:, None])[0])

        xatol = 1e-10 * max(1.0, abs(t_peak))
        found = minimize_scalar(negative_magnitude, bounds=(lower, upper), method="bounded",
                                options={"xatol": xatol})
        if -found.fun > peak:
            return float(-found.fun), float(found.x)
        return peak, t_peak
