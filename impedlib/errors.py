"""Exceptions raised by impedlib.

Every exception the package defines, here or in its subpackages (grading, course tooling), derives from
:class:`ImpedlibError` (``tests/test_errors.py`` checks it), and also from the built-in exception a Python
user would expect (``ValueError`` for a bad value, ``ArithmeticError`` at a singularity, ``RuntimeError``
for a diverged run), so ``except ValueError`` keeps working::

    ImpedlibError
    +-- ParameterError (ValueError)
    |   +-- ShapeError
    |   +-- GainError
    +-- SingularConfigurationError (ArithmeticError)        .q, .sigma_min
    +-- SimulationDivergedError (RuntimeError)              .time, .trajectory

Examples
--------
>>> from impedlib.errors import GainError, ImpedlibError
>>> issubclass(GainError, ValueError) and issubclass(GainError, ImpedlibError)
True
"""

from __future__ import annotations

__all__ = [
    "ImpedlibError",
    "ParameterError",
    "ShapeError",
    "GainError",
    "SingularConfigurationError",
    "SimulationDivergedError",
]


class ImpedlibError(Exception):
    """Base class of every exception raised by impedlib."""


class ParameterError(ImpedlibError, ValueError):
    """A parameter has a value that is not allowed (non-positive mass, NaN, mismatched lengths...)."""


class ShapeError(ParameterError):
    """An array argument has the wrong shape (for example a state whose last dimension is not n)."""


class GainError(ParameterError):
    """A gain is not symmetric positive (semi)definite, or has the wrong size."""


class SingularConfigurationError(ImpedlibError, ArithmeticError):
    """A task-space quantity was asked for at (or too near) a kinematic singularity.

    Attributes
    ----------
    q : numpy.ndarray
        The configuration (joint angles, rad) at which the Jacobian lost rank.
    sigma_min : float
        The smallest singular value of the Jacobian there.
    """

    def __init__(self, message: str, q=None, sigma_min: float | None = None):
        super().__init__(message)
        self.q = q
        self.sigma_min = sigma_min


class SimulationDivergedError(ImpedlibError, RuntimeError):
    """A closed loop diverged (non-finite or runaway state).

    Attributes
    ----------
    time : float
        The simulation time (s) at which divergence was detected.
    trajectory : impedlib.simulation.Trajectory or None
        What was computed up to that time, sampled like a normal result.
    """

    def __init__(self, message: str, time: float, trajectory=None):
        super().__init__(message)
        self.time = time
        self.trajectory = trajectory
