"""Input checks shared by every module (one place, one wording).

All functions raise :mod:`impedlib.errors` exceptions whose message names the argument.
"""

from __future__ import annotations

import numpy as np

from .errors import GainError, ParameterError, ShapeError

__all__ = [
    "as_finite_array",
    "as_positive",
    "as_nonnegative",
    "as_vector",
    "as_state",
    "as_gain",
]


def as_finite_array(value, name: str, dtype=float) -> np.ndarray:
    """Return ``value`` as a float array; raise ParameterError naming ``name`` if it is not finite."""
    try:
        arr = np.asarray(value, dtype=dtype)
    except (TypeError, ValueError) as exc:
        raise ParameterError(f"{name} must be numeric, got {value!r}") from exc
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"{name} must be finite, got {value!r}")
    return arr


def as_positive(value, name: str, size: int | None = None) -> np.ndarray:
    """Return a 1-D array of strictly positive numbers (a scalar is broadcast to ``size``)."""
    arr = as_vector(value, name, size)
    if np.any(arr <= 0):
        raise ParameterError(f"{name} must be positive, got {arr.tolist()}")
    return arr


def as_nonnegative(value, name: str, size: int | None = None) -> np.ndarray:
    """Return a 1-D array of non-negative numbers (a scalar is broadcast to ``size``)."""
    arr = as_vector(value, name, size)
    if np.any(arr < 0):
        raise ParameterError(f"{name} must be non-negative, got {arr.tolist()}")
    return arr


def as_vector(value, name: str, size: int | None = None) -> np.ndarray:
    """Return a finite 1-D float array of length ``size`` (a scalar is broadcast when ``size`` is given)."""
    arr = as_finite_array(value, name)
    if arr.ndim == 0 and size is not None:
        arr = np.full(size, float(arr))
    arr = np.atleast_1d(arr)
    if arr.ndim != 1:
        raise ShapeError(f"{name} must be a scalar or a 1-D sequence, got shape {arr.shape}")
    if size is not None and arr.shape[0] != size:
        raise ShapeError(f"{name} must have length {size}, got length {arr.shape[0]}")
    return arr


def as_state(value, name: str, n: int) -> np.ndarray:
    """Return a finite float array of shape (..., n); raise ShapeError if the last dimension is not n.

    A scalar is accepted when ``n == 1``.
    """
    arr = as_finite_array(value, name)
    if arr.ndim == 0:
        if n == 1:
            return arr.reshape(1)
        raise ShapeError(f"{name} must have last dimension {n}, got a scalar")
    if arr.shape[-1] != n:
        raise ShapeError(f"{name} must have last dimension {n}, got shape {arr.shape}")
    return arr


def as_gain(value, name: str, n: int, *, definite: str | None = "positive semidefinite",
            rtol: float = 1e-9) -> np.ndarray:
    """Return an (n, n) gain matrix from a scalar, a length-n vector (diagonal) or a matrix.

    The one place where gains are normalised: the controllers, the frequency-domain port models and the
    lesson specs all call it, so a scalar ``K``, a vector ``[K1, K2]`` and a matrix mean the same
    everywhere.

    Parameters
    ----------
    value : float, array_like of shape (n,) or (n, n)
        The gain (its units are those of the quantity: N/m, N s/m, N m/rad, ...).
    name : str
        Argument name used in error messages (for example ``"Kp"``).
    n : int
        Size of the space the gain acts on.
    definite : {"positive semidefinite", "positive definite", None}
        The property required of the (symmetric) matrix; None only normalises the shape (no symmetry or
        sign check), for callers that test such properties themselves.
    rtol : float
        Relative tolerance of the symmetry and eigenvalue tests (relative to the largest entry, at least 1).

    Returns
    -------
    numpy.ndarray, shape (n, n)
        A new array (symmetrised when ``definite`` is not None).

    Raises
    ------
    GainError
        Wrong size, not symmetric, or not (semi)definite.

    Examples
    --------
    >>> as_gain(2.0, "Kp", 2)
    array([[2., 0.],
           [0., 2.]])
    >>> as_gain([2.0, 3.0], "Kp", 2)
    array([[2., 0.],
           [0., 3.]])
    >>> as_gain([[1.0, 2.0], [0.0, 1.0]], "K", 2, definite=None)     # shape only
    array([[1., 2.],
           [0., 1.]])
    """
    if definite not in ("positive semidefinite", "positive definite", None):
        raise ParameterError(f"definite must be 'positive semidefinite', 'positive definite' or None, "
                             f"got {definite!r}")
    arr = as_finite_array(value, name)
    if arr.ndim == 0:
        mat = float(arr) * np.eye(n)
    elif arr.ndim == 1:
        if arr.shape[0] != n:
            raise GainError(f"{name} must be a scalar, a length-{n} vector or a {n}x{n} matrix, "
                            f"got a vector of length {arr.shape[0]}")
        mat = np.diag(arr)
    elif arr.ndim == 2:
        if arr.shape != (n, n):
            raise GainError(f"{name} must be a scalar, a length-{n} vector or a {n}x{n} matrix, "
                            f"got shape {arr.shape}")
        mat = arr.copy()
    else:
        raise GainError(f"{name} must be a scalar, vector or matrix, got shape {arr.shape}")
    if definite is None:
        return mat
    scale = max(1.0, float(np.max(np.abs(mat))))
    if not np.allclose(mat, mat.T, rtol=0.0, atol=rtol * scale):
        raise GainError(f"{name} must be symmetric, got {np.array2string(mat, precision=4)}")
    mat = 0.5 * (mat + mat.T)
    eig_min = float(np.linalg.eigvalsh(mat).min())
    ok = eig_min > rtol * scale if definite == "positive definite" else eig_min >= -rtol * scale
    if not ok:
        raise GainError(f"{name} must be symmetric {definite}; its smallest eigenvalue is {eig_min:.4g}")
    return mat
