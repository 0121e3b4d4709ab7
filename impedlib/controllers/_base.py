"""What every controller shares: the base class, the call's argument checks, the gain checks.

The call contract (``CONTRIBUTING.md``, "Controllers"): ``controller(t, q, qd, f_int) -> tau`` with
``q, qd`` of shape (n,) and ``f_int`` of shape (task_dim,) (None: zeros). A controller whose class sets
``supports_batch = True`` also accepts ``q, qd`` of shape (N, n), ``f_int`` of shape (N, task_dim) and ``t``
a scalar or of shape (N,), and returns (N, n), equal row by row to N single calls (up to round-off: the
batched model terms are numpy's vectorised forms, the single ones the plant's scalar kernels).
"""

from __future__ import annotations

import numpy as np

from .._validation import as_gain
from ..errors import ParameterError, ShapeError
from ..references import Reference, as_reference

__all__ = ["Controller"]


class Controller:
    """Base class: a stateless controller ``tau = controller(t, q, qd, f_int)``.

    Attributes
    ----------
    n : int
        Size of ``q`` and ``tau``.
    task_dim : int
        Size of ``f_int``.
    n_states : int
        0 for a stateless controller.
    supports_batch : bool
        True when a call also accepts a batch of states (see the module docstring).

    Examples
    --------
    >>> class Zero(Controller):
    ...     n = task_dim = 1
    ...     def __call__(self, t, q, qd, f_int=None):
    ...         return np.zeros(1)
    >>> Zero()(0.0, [0.0], [0.0]), Zero.supports_batch
    (array([0.]), False)
    """

    n: int
    task_dim: int
    n_states: int = 0
    supports_batch: bool = False

    def __call__(self, t, q, qd, f_int=None):  # pragma: no cover - abstract
        raise NotImplementedError


def _states(q, qd, n: int, *, batch: bool = False):
    """``q, qd`` as float arrays of shape (n,) (a single number is accepted when n = 1).

    With ``batch=True`` a pair of shape (N, n) is accepted as well. The check is one shape comparison on
    the fast path: controllers are called at every step of a simulation, and also by hand, where a
    wrong-sized q would otherwise broadcast silently.
    """
    try:
        q_arr = np.asarray(q, dtype=float)
        qd_arr = np.asarray(qd, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ParameterError(f"q and qd must be numeric arrays of shape ({n},), got q={q!r}, qd={qd!r}") from exc
    if q_arr.shape != (n,) or qd_arr.shape != (n,):
        if n == 1 and q_arr.size == 1 and qd_arr.size == 1 and q_arr.ndim <= 1 and qd_arr.ndim <= 1:
            return q_arr.reshape(1), qd_arr.reshape(1)
        if batch and q_arr.ndim == 2 and q_arr.shape[1] == n and qd_arr.shape == q_arr.shape:
            return q_arr, qd_arr
        q_ok = q_arr.shape == (n,) or (batch and q_arr.ndim == 2 and q_arr.shape[1] == n)
        name, arr = ("qd", qd_arr) if q_ok else ("q", q_arr)
        what = f"({n},) or (N, {n}), the same as q's" if batch and q_ok else (
            f"({n},) or (N, {n})" if batch else f"({n},)")
        raise ShapeError(f"{name} must have shape {what} (one entry per coordinate of the controller's model), "
                         f"got shape {arr.shape}")
    return q_arr, qd_arr


def _force(f_int, d: int, batch: tuple[int, ...] = ()) -> np.ndarray:
    """The measured interaction force as a float array of shape ``batch + (d,)`` (None: zeros)."""
    shape = batch + (d,)
    if f_int is None:
        return np.zeros(shape)
    try:
        f = np.asarray(f_int, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ParameterError(f"f_int must be a numeric array of shape {shape}, got {f_int!r}") from exc
    if f.shape != shape:
        if not batch and d == 1 and f.size == 1 and f.ndim <= 1:
            return f.reshape(1)
        if batch and f.shape == (d,):
            return np.broadcast_to(f, shape)
        raise ShapeError(f"f_int must have shape {shape} (task coordinates), got shape {f.shape}")
    return f


def _time(t, batch: tuple[int, ...]):
    """A scalar time, or for a batch a time of shape (N,) (a scalar is shared by every row)."""
    if not batch or np.ndim(t) == 0:
        return t
    t_arr = np.asarray(t, dtype=float)
    if t_arr.shape != batch:
        raise ShapeError(f"t must be a scalar or have shape {batch} (one time per state), got {t_arr.shape}")
    return t_arr


def _mv(A: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``A x`` for x of shape (n,) or a batch (N, n) (rows are states)."""
    return A @ x if x.ndim == 1 else x @ A.T


_CALL_DOC = """{what}

        Parameters
        ----------
        t : float{tb}
            Time (s).
        q, qd : array_like, shape (n,){qb}
            {coords}
        f_int : array_like, shape (task_dim,), optional
            Measured force of the environment on the robot (N); None means zero.{fuse}

        Returns
        -------
        numpy.ndarray, shape (n,){qb}
            {out}

        Raises
        ------
        ShapeError
            ``q``, ``qd`` or ``f_int`` of the wrong size.
        """


def _call_doc(*, batch: bool, **fields) -> str:
    """The ``__call__`` docstring of a controller (with the batch shapes when it supports batches)."""
    extra = {"tb": " or array_like (N,)", "qb": " or (N, n)"} if batch else {"tb": "", "qb": ""}
    return _CALL_DOC.format(**fields, **extra)


def _impedance_gains(stiffness, damping, inertia, d: int, *, inertia_required: bool = False):
    """Stiffness, damping (symmetric PSD), target inertia (SPD or None) and its inverse, checked once."""
    K = as_gain(stiffness, "stiffness", d)
    D = as_gain(damping, "damping", d)
    if inertia is None and not inertia_required:
        return K, D, None, None
    M = as_gain(inertia, "inertia", d, definite="positive definite")
    return K, D, M, np.linalg.inv(M)


def _nullspace_gain(value, n: int, redundant: bool) -> np.ndarray:
    """D_0 of a redundant arm's self-motion (default 1 N m s/rad); must be zero on a non-redundant arm."""
    if value is None:
        value = 1.0 if redundant else 0.0
    gain = as_gain(value, "nullspace_damping", n)
    if not redundant and np.any(gain != 0):
        raise ParameterError("nullspace_damping applies to redundant arms only (n > task_dim)")
    return gain


def _infer_dim(reference, *gains) -> int:
    """Dimension of a model-free controller: from the reference unless it is a plain scalar, else from
    the first non-scalar gain, else 1."""
    if isinstance(reference, Reference):
        return reference.dim
    if callable(reference):
        return as_reference(reference).dim
    for value in (reference, *gains):
        if value is None or isinstance(value, str):
            continue
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            continue                                   # the validators then report it by name
        if arr.ndim >= 1:
            return arr.shape[0]
    return 1
