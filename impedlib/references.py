"""Reference motions: what a controller should track (joint space or task space).

A reference is any callable ``t -> (position, velocity, acceleration)``. With a scalar time each of the
three is an array of shape ``(dim,)``; the classes below also accept an array of times of shape ``(N,)``
and then return arrays of shape ``(N, dim)`` (convenient for plots and for evaluating Lyapunov
functions along a :class:`~impedlib.simulation.Trajectory`).

The same classes serve joint space (positions in rad) and task space (positions in m): the
controller that uses a reference decides what its components mean.

Examples
--------
>>> import numpy as np
>>> ref = MinimumJerk(start=[0.0, 0.0], goal=[1.0, -0.5], duration=2.0)
>>> pos, vel, acc = ref(1.0)
>>> np.round(pos, 3)
array([ 0.5 , -0.25])
>>> as_reference([0.3, 0.1])(5.0)[0]
array([0.3, 0.1])
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ._validation import as_finite_array, as_positive, as_vector
from .errors import ParameterError, ShapeError

__all__ = ["Reference", "Setpoint", "MinimumJerk", "Sinusoid", "FunctionReference", "as_reference"]


def _time(t) -> tuple[np.ndarray | float, bool]:
    """Return ``(t, is_scalar)``; a scalar stays a Python float (fast path)."""
    if isinstance(t, (int, float)):
        return float(t), True
    arr = np.asarray(t, dtype=float)
    if arr.ndim == 0:
        return float(arr), True
    return arr, False


class Reference:
    """Base class of the references: a callable ``t -> (position, velocity, acceleration)``.

    Attributes
    ----------
    dim : int
        Number of components of the position.

    Examples
    --------
    >>> ref = Setpoint(0.3)
    >>> isinstance(ref, Reference), ref.dim, ref(1.0)
    (True, 1, (array([0.3]), array([0.]), array([0.])))
    """

    dim: int

    def __call__(self, t):  # pragma: no cover - abstract
        raise NotImplementedError

    def position(self, t) -> np.ndarray:
        """The reference position at time ``t`` (s).

        Parameters
        ----------
        t : float or array_like (N,)
            Time (s), or N sample times.

        Returns
        -------
        numpy.ndarray, shape (dim,) or (N, dim)
            The reference position (rad in joint space, m in task space).

        Examples
        --------
        >>> Sinusoid(amplitude=2.0, frequency=1.0).position(0.0)
        array([0.])
        """
        return self(t)[0]

    def velocity(self, t) -> np.ndarray:
        """The reference velocity at time ``t`` (s).

        Parameters
        ----------
        t : float or array_like (N,)
            Time (s), or N sample times.

        Returns
        -------
        numpy.ndarray, shape (dim,) or (N, dim)
            The reference velocity (rad/s in joint space, m/s in task space).

        Examples
        --------
        >>> Sinusoid(amplitude=2.0, frequency=1.0).velocity(0.0)
        array([2.])
        """
        return self(t)[1]

    def acceleration(self, t) -> np.ndarray:
        """The reference acceleration at time ``t`` (s).

        Parameters
        ----------
        t : float or array_like (N,)
            Time (s), or N sample times.

        Returns
        -------
        numpy.ndarray, shape (dim,) or (N, dim)
            The reference acceleration (rad/s^2 in joint space, m/s^2 in task space).

        Examples
        --------
        >>> MinimumJerk(0.0, 1.0, duration=1.0).acceleration(0.0)
        array([0.])
        """
        return self(t)[2]


class Setpoint(Reference):
    """A constant target: position ``position``, zero velocity and acceleration.

    Parameters
    ----------
    position : float or array_like of shape (dim,)
        The target (rad in joint space, m in task space).

    Examples
    --------
    >>> ref = Setpoint([0.5, -0.2])
    >>> ref(3.0)
    (array([ 0.5, -0.2]), array([0., 0.]), array([0., 0.]))
    >>> ref([0.0, 1.0])[0].shape
    (2, 2)
    """

    def __init__(self, position):
        self.value = as_vector(position, "position")
        self.dim = self.value.shape[0]
        self._zero = np.zeros(self.dim)

    def __call__(self, t):
        t, scalar = _time(t)
        if scalar:
            return self.value.copy(), self._zero.copy(), self._zero.copy()
        shape = t.shape + (self.dim,)
        return (np.broadcast_to(self.value, shape).copy(), np.zeros(shape), np.zeros(shape))

    def __repr__(self) -> str:
        return f"Setpoint({self.value.tolist()})"


class MinimumJerk(Reference):
    """A minimum-jerk (quintic) move from ``start`` to ``goal`` in ``duration`` seconds.

    With :math:`s = (t - t_0) / T` clipped to [0, 1], the position is
    :math:`p(t) = p_0 + (p_1 - p_0)(10 s^3 - 15 s^4 + 6 s^5)`, the unique quintic with zero velocity
    and acceleration at both ends (Flash and Hogan, J. Neurosci. 5, 1985). Before ``t0`` the reference
    holds ``start``; after ``t0 + duration`` it holds ``goal``.

    Parameters
    ----------
    start, goal : float or array_like of shape (dim,)
        Initial and final positions (a scalar is broadcast to the other's length).
    duration : float
        Duration T of the move (s), positive.
    t0 : float, optional
        Start time of the move (s), default 0.

    Examples
    --------
    >>> ref = MinimumJerk(0.0, 1.0, duration=1.0)
    >>> [float(v[0]) for v in ref(0.5)]
    [0.5, 1.875, 0.0]
    """

    def __init__(self, start, goal, duration: float, t0: float = 0.0):
        start_arr = as_finite_array(start, "start")
        goal_arr = as_finite_array(goal, "goal")
        try:
            start_b, goal_b = np.broadcast_arrays(np.atleast_1d(start_arr), np.atleast_1d(goal_arr))
        except ValueError as exc:
            raise ShapeError(f"start and goal must have the same length, got shapes {start_arr.shape} "
                             f"and {goal_arr.shape}") from exc
        self.start = as_vector(start_b, "start")
        self.goal = as_vector(goal_b, "goal")
        self.duration = float(as_positive(duration, "duration", 1)[0])
        self.t0 = float(as_vector(t0, "t0", 1)[0])
        self.dim = self.start.shape[0]
        self._delta = self.goal - self.start

    def __call__(self, t):
        t, scalar = _time(t)
        T = self.duration
        if scalar:
            s = min(max((t - self.t0) / T, 0.0), 1.0)
            s2 = s * s
            shape_fun = s2 * s * (10.0 - 15.0 * s + 6.0 * s2)
            dshape = 30.0 * s2 * (1.0 - s) ** 2 / T
            ddshape = 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / (T * T)
            return (self.start + self._delta * shape_fun, self._delta * dshape, self._delta * ddshape)
        s = np.clip((t - self.t0) / T, 0.0, 1.0)[..., None]
        shape_fun = s**3 * (10.0 - 15.0 * s + 6.0 * s**2)
        dshape = 30.0 * s**2 * (1.0 - s) ** 2 / T
        ddshape = 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / (T * T)
        return (self.start + self._delta * shape_fun, self._delta * dshape, self._delta * ddshape)

    def __repr__(self) -> str:
        return (f"MinimumJerk(start={self.start.tolist()}, goal={self.goal.tolist()}, "
                f"duration={self.duration}, t0={self.t0})")


class Sinusoid(Reference):
    """A sinusoid ``offset + amplitude * sin(frequency * t + phase)`` in every component.

    Parameters
    ----------
    amplitude : float or array_like of shape (dim,)
        Amplitude (rad or m).
    frequency : float or array_like of shape (dim,)
        Angular frequency (rad/s), non-negative.
    offset : float or array_like, optional
        Mean value (default 0).
    phase : float or array_like, optional
        Phase (rad, default 0).

    Notes
    -----
    Velocity ``amplitude * frequency * cos(...)``, acceleration ``-amplitude * frequency**2 * sin(...)``.
    The length of the reference is the common broadcast length of the four arguments.

    Examples
    --------
    >>> ref = Sinusoid(amplitude=0.1, frequency=2.0, offset=[1.0, 0.5])
    >>> pos, vel, acc = ref(0.0)
    >>> pos, vel
    (array([1. , 0.5]), array([0.2, 0.2]))
    """

    def __init__(self, amplitude, frequency, offset=0.0, phase=0.0):
        args = {"amplitude": amplitude, "frequency": frequency, "offset": offset, "phase": phase}
        arrays = {k: np.atleast_1d(as_finite_array(v, k)) for k, v in args.items()}
        for k, v in arrays.items():
            if v.ndim != 1:
                raise ShapeError(f"{k} must be a scalar or a 1-D sequence, got shape {v.shape}")
        try:
            b = np.broadcast_arrays(*arrays.values())
        except ValueError as exc:
            shapes = {k: v.shape[0] for k, v in arrays.items()}
            raise ShapeError(f"amplitude, frequency, offset and phase must have compatible lengths, "
                             f"got {shapes}") from exc
        self.amplitude, self.frequency, self.offset, self.phase = (np.array(v, dtype=float) for v in b)
        if np.any(self.frequency < 0):
            raise ParameterError(f"frequency must be non-negative (rad/s), got {self.frequency.tolist()}")
        self.dim = self.amplitude.shape[0]

    def __call__(self, t):
        t, scalar = _time(t)
        if not scalar:
            t = t[..., None]
        arg = self.frequency * t + self.phase
        s, c = np.sin(arg), np.cos(arg)
        w = self.frequency
        return (self.offset + self.amplitude * s, self.amplitude * w * c, -self.amplitude * w * w * s)

    def __repr__(self) -> str:
        return (f"Sinusoid(amplitude={self.amplitude.tolist()}, frequency={self.frequency.tolist()}, "
                f"offset={self.offset.tolist()}, phase={self.phase.tolist()})")


class FunctionReference(Reference):
    """Wrap a user callable ``t -> (position, velocity, acceleration)`` as a :class:`Reference`.

    The callable is probed once at ``t_probe`` to learn the dimension and check the triple (shapes and
    finiteness); every later call converts the three values to float arrays and checks their shapes (a
    cheap test; finiteness is left to the caller, e.g. :func:`~impedlib.simulation.simulate`'s divergence
    check).

    An array of times is first passed to ``fun`` in one call; the result is used when its shape is
    ``t.shape + (dim,)`` and could not be the transpose of that (a vectorised ``fun`` naturally returns
    ``(dim, N)``, which has the same shape when ``N == dim``: then, and when the vectorised call fails,
    ``fun`` is called once per time instead).

    Parameters
    ----------
    fun : callable
        ``fun(t)`` returns three array_likes of equal length (a scalar counts as length 1).
    name : str, optional
        Name used in error messages.
    t_probe : float, optional
        Time of the probing call (default 0).

    Examples
    --------
    >>> import numpy as np
    >>> ref = FunctionReference(lambda t: (np.sin(t), np.cos(t), -np.sin(t)))
    >>> ref.dim
    1
    """

    def __init__(self, fun: Callable, name: str = "reference", t_probe: float = 0.0):
        if not callable(fun):
            raise ParameterError(f"{name} must be callable, got {fun!r}")
        self.fun = fun
        self.name = name
        self.dim = -1
        pos, _, _ = self._check(fun(float(t_probe)), scalar=True)
        self.dim = pos.shape[-1]

    def _check(self, out, scalar: bool):
        name = self.name
        if not isinstance(out, (tuple, list)) or len(out) != 3:
            raise ShapeError(f"{name} must return a triple (position, velocity, acceleration), got {out!r}")
        arrs = []
        for label, v in zip(("position", "velocity", "acceleration"), out, strict=True):
            a = np.asarray(v, dtype=float)
            if scalar:
                a = np.atleast_1d(a)
                if a.ndim != 1:
                    raise ShapeError(f"{name}'s {label} must be a scalar or 1-D, got shape {a.shape}")
            arrs.append(a)
        shapes = {a.shape for a in arrs}
        if len(shapes) != 1:
            raise ShapeError(f"{name}'s position, velocity and acceleration must have the same shape, got "
                             f"{[a.shape for a in arrs]}")
        if self.dim >= 0 and arrs[0].shape[-1:] != (self.dim,):
            raise ShapeError(f"{name} returned position of shape {arrs[0].shape}, expected last dimension "
                             f"{self.dim}")
        if not all(np.all(np.isfinite(a)) for a in arrs):
            raise ParameterError(f"{name} returned non-finite values")
        return arrs

    def __call__(self, t):
        """Evaluate ``(position, velocity, acceleration)`` at time(s) ``t`` (s).

        Returns three arrays of shape ``(dim,)`` for a scalar ``t``, ``t.shape + (dim,)`` otherwise.

        Examples
        --------
        >>> ref = FunctionReference(lambda t: ([t, 2 * t], [1.0, 2.0], [0.0, 0.0]))
        >>> ref(1.5)[0]
        array([1.5, 3. ])
        >>> ref([0.0, 1.0])[0]
        array([[0., 0.],
               [1., 2.]])
        """
        t, scalar = _time(t)
        if scalar:
            out = self.fun(t)
            # fast path: the common case of a well-formed triple of length-dim values
            if isinstance(out, (tuple, list)) and len(out) == 3:
                try:
                    p, v, a = (np.asarray(x, dtype=float) for x in out)
                except (TypeError, ValueError):
                    pass
                else:
                    shape = (self.dim,)
                    if p.shape == shape and v.shape == shape and a.shape == shape:
                        return p, v, a
            return tuple(self._check(out, scalar=True))
        # vectorised call when the function supports it and the layout is unambiguous, else a loop
        ambiguous = self.dim > 1 and all(s == self.dim for s in t.shape)
        if not ambiguous and t.size > 0:
            try:
                out = self._check(self.fun(t), scalar=False)
                if out[0].shape == t.shape + (self.dim,):
                    return tuple(out)
                if self.dim == 1 and out[0].shape == t.shape:
                    return tuple(a[..., None] for a in out)
            except (ShapeError, ValueError, TypeError):
                pass
        rows = [self._check(self.fun(float(ti)), scalar=True) for ti in t.ravel()]
        return tuple(np.array([r[i] for r in rows]).reshape(t.shape + (self.dim,)) for i in range(3))

    def __repr__(self) -> str:
        return f"FunctionReference({self.fun!r})"


def as_reference(obj, name: str = "reference", dim: int | None = None) -> Reference:
    """Turn ``obj`` into a :class:`Reference`.

    Parameters
    ----------
    obj : Reference, callable or array_like
        A reference is returned as is; a callable returning ``(position, velocity, acceleration)`` is
        wrapped (and probed once at t = 0); a number or array becomes a :class:`Setpoint`.
    name : str, optional
        Name used in error messages (for example ``"target"``).
    dim : int, optional
        Required dimension; a scalar setpoint is broadcast to it.

    Returns
    -------
    Reference
        ``obj`` itself, a :class:`FunctionReference` around the callable, or a :class:`Setpoint`.

    Raises
    ------
    ShapeError
        The triple has inconsistent shapes, or the dimension is not ``dim``.
    ParameterError
        Non-finite values, or an object that is neither callable nor numeric.

    Examples
    --------
    >>> as_reference(0.5, dim=2)(0.0)[0]
    array([0.5, 0.5])
    >>> as_reference(lambda t: ([t, 0.0], [1.0, 0.0], [0.0, 0.0])).dim
    2
    """
    if isinstance(obj, Reference):
        ref = obj
    elif callable(obj):
        ref = FunctionReference(obj, name=name)
    else:
        try:
            arr = as_finite_array(obj, name)
        except ParameterError as exc:
            raise ParameterError(f"{name} must be a reference, a callable t -> (position, velocity, "
                                 f"acceleration) or an array, got {obj!r}") from exc
        if arr.ndim == 0 and dim is not None:
            arr = np.full(dim, float(arr))
        if arr.ndim > 1:
            raise ShapeError(f"{name} as a setpoint must be a scalar or 1-D, got shape {arr.shape}")
        ref = Setpoint(arr)
    if dim is not None and ref.dim != dim:
        raise ShapeError(f"{name} must have dimension {dim}, got {ref.dim}")
    return ref
