"""Plants: a point mass and planar n-link arms, and the task-space maths they share.

- :mod:`impedlib.plants.point_mass`: :class:`PointMass`;
- :mod:`impedlib.plants.planar_arm`: :class:`PlanarArm` (the readable reference of M, C, g, forward
  dynamics, kinematics and the task-space terms);
- :mod:`impedlib.plants.task_space`: the one owner of the singularity test, Lambda, Jbar, N^T and mu;
- :mod:`impedlib.plants.angles`: :func:`wrap_angle`.
"""

from __future__ import annotations

from .angles import wrap_angle
from .planar_arm import PlanarArm
from .point_mass import PointMass
from .task_space import (
    TaskTerms,
    check_regular,
    dynamically_consistent_inverse,
    nullspace_projector,
    sigma_min,
    task_bias,
    task_coriolis_matrix,
    task_inertia,
    task_terms,
)

__all__ = [
    "PointMass", "PlanarArm", "wrap_angle",
    "sigma_min", "check_regular", "task_inertia", "dynamically_consistent_inverse", "nullspace_projector",
    "task_bias", "task_coriolis_matrix", "TaskTerms", "task_terms",
]
