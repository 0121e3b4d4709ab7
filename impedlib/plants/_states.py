"""Argument helpers shared by the plants: the fast single-state test and leading-dimension broadcasting."""

from __future__ import annotations

import math

import numpy as np

from ..errors import ShapeError


def fast_vector(value, n):
    """Return ``value`` as a list of n finite numbers when it plainly is one (fast path), else None.

    None means "not obviously valid": the caller then takes the general, fully checked path, which
    raises the documented error if the value is really bad.
    """
    tv = type(value)
    if tv is np.ndarray:
        if value.shape != (n,) or value.dtype.kind != "f":
            return None
        lst = value.tolist()
    elif tv is list or tv is tuple:
        if len(value) != n:
            return None
        lst = value
    else:
        return None
    try:
        total = sum(lst)
    except TypeError:
        return None
    # a sum of plain numbers is a (numpy) float or an int; anything else (arrays, complex) takes the slow path
    if not isinstance(total, (float, int)) or not math.isfinite(total):
        return None
    return lst


def as_floats(value):
    """A 1-D numpy array or sequence as a list of floats (for the float kernels)."""
    return value.tolist() if type(value) is np.ndarray else [float(v) for v in value]


def broadcast_states(arrays, names):
    """Broadcast the leading (batch) dimensions of arrays whose last dimension is fixed.

    Returns the broadcast views and the common leading shape; raises ShapeError naming the arguments.
    """
    try:
        lead = np.broadcast_shapes(*(a.shape[:-1] for a in arrays))
    except ValueError:
        shapes = ", ".join(f"{nm} {a.shape}" for nm, a in zip(names, arrays, strict=False))
        raise ShapeError(f"the leading (batch) dimensions of {', '.join(names[:len(arrays)])} do not "
                         f"broadcast together: shapes {shapes}") from None
    return [np.broadcast_to(a, lead + a.shape[-1:]) for a in arrays], lead


def scalarize(x):
    """A 0-d result as a float, anything else as a float array."""
    x = np.asarray(x, dtype=float)
    return float(x) if x.ndim == 0 else x
