"""Angles: wrapping joint angles to (-pi, pi] (configuration errors of an arm live on the torus)."""

from __future__ import annotations

import numpy as np

from .._validation import as_finite_array

__all__ = ["wrap_angle"]

_TWO_PI = 2.0 * np.pi


def wrap_angle(x):
    """Wrap angles to the interval (-pi, pi].

    Parameters
    ----------
    x : float or array_like
        Angles (rad), any shape.

    Returns
    -------
    float or numpy.ndarray
        ``x`` shifted by multiples of 2 pi into (-pi, pi]; same shape as ``x``. Both pi and -pi map to pi;
        an angle already in (-pi, pi] is returned exactly as given.

    Raises
    ------
    ParameterError
        If ``x`` is not finite.

    Examples
    --------
    >>> import numpy as np
    >>> float(wrap_angle(3 * np.pi / 2))
    -1.5707963267948966
    >>> wrap_angle([np.pi, -np.pi, 0.0])
    array([3.14159265, 3.14159265, 0.        ])
    >>> wrap_angle(0.1)
    0.1
    """
    arr = as_finite_array(x, "x")
    out = _wrap_unchecked(arr)
    if out.ndim == 0:
        return float(out)
    return out


def _wrap_unchecked(arr: np.ndarray) -> np.ndarray:
    """:func:`wrap_angle` for a float array, without checks (shared by controllers and energy).

    Angles already in (-pi, pi] are returned unchanged (exactly: the shift by 2 pi would round them).
    """
    inside = (arr > -np.pi) & (arr <= np.pi)
    if inside.all():
        return arr
    out = np.pi - np.mod(np.pi - arr, _TWO_PI)
    # np.mod can round up to exactly 2 pi for tiny negative arguments
    out = np.where(out <= -np.pi, out + _TWO_PI, out)
    return np.where(inside, arr, out)
