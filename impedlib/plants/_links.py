"""The link parameters of a planar arm in the forms the fast kernels use (private).

A :class:`Links` is built once by :class:`~impedlib.plants.PlanarArm` and handed to the kernels in
``_scalar`` (plain-float lists) and ``_batch`` (numpy arrays), so they never reach into the arm.
"""

from __future__ import annotations

import numpy as np


class Links:
    """Per-link constants of a planar arm, as float lists (``L``, ``r`` ...) and arrays (``*_arr``).

    ``mu_next[j]`` is the mass of the links beyond link j, ``i_joint[j] = I_j + m_j c_j^2`` link j's
    inertia about its joint, ``mr[j] = m_j c_j``; ``grav_coef[j] = gravity (m_j c_j + mu_next[j] L_j)`` gives
    ``g_k = sum_{j >= k} grav_coef[j] cos(phi_j)``. Call :meth:`set_gravity` when gravity changes.
    """

    def __init__(self, masses, lengths, com, inertias, damping, gravity: float):
        n = masses.shape[0]
        self.n = n
        self.masses, self.lengths, self.com, self.inertias, self.damping = masses, lengths, com, inertias, damping
        self.m = masses.tolist()
        self.L = lengths.tolist()
        self.r = com.tolist()
        self.b = damping.tolist()
        self.mr = [m * r for m, r in zip(self.m, self.r, strict=True)]
        self.i_joint = [i + m * r * r for i, m, r in zip(inertias.tolist(), self.m, self.r, strict=True)]
        self.mu_next = [float(np.sum(masses[j + 1:])) for j in range(n)]
        self.mr_arr = masses * com
        self.i_joint_arr = np.asarray(self.i_joint)
        self.mu_next_arr = np.asarray(self.mu_next)
        self.has_damping = bool(np.any(damping != 0.0))
        # M_11 of a two-link arm without its cos q2 part
        self.m11_const = (self.i_joint[0] + self.i_joint[1] + self.mu_next[0] * self.L[0] ** 2) if n == 2 else None
        # the two-link coupling m_2 c_2 L_1 (M_12 = I_2 + m_2 c_2^2 + m_2 c_2 L_1 cos q2)
        self.h2 = self.mr[1] * self.L[0] if n == 2 else None
        self.tril = np.tril_indices(n, -1)
        self.dmass_index = None                       # index arrays of the full dM/dq tensor, built on demand
        self.set_gravity(gravity)

    def set_gravity(self, gravity: float) -> None:
        """Store the gravitational acceleration (m/s^2) and the gravity-torque coefficients that use it."""
        self.gravity = float(gravity)
        self.grav_coef_arr = self.gravity * (self.mr_arr + self.mu_next_arr * self.lengths)
        self.grav_coef = self.grav_coef_arr.tolist()
