"""Former home of the plants; the code now lives in :mod:`impedlib.plants`.

This module only re-exports the plants so that ``from impedlib.dynamics import PlanarArm`` (and
``PointMass``, ``wrap_angle``) keeps working. New code should import from :mod:`impedlib.plants` (or from
the top-level ``impedlib``).

Examples
--------
>>> from impedlib.dynamics import PlanarArm
>>> from impedlib.plants import PlanarArm as Same
>>> PlanarArm is Same
True
"""

from __future__ import annotations

from .plants.angles import _wrap_unchecked, wrap_angle
from .plants.planar_arm import PlanarArm
from .plants.point_mass import PointMass

__all__ = ["wrap_angle", "PointMass", "PlanarArm"]

# private helper still imported from here by controllers and energy (kept until they import plants.angles)
_wrap_unchecked = _wrap_unchecked
