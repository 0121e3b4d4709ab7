r"""Control laws of the course: motion control (PD, PD + gravity, computed torque) and interaction control
(point-mass, joint-space and Cartesian impedance, admittance).

- :mod:`~impedlib.controllers.motion`: :class:`PD`, :class:`PDGravity`, :class:`ComputedTorque`;
- :mod:`~impedlib.controllers.impedance`: :class:`PointMassImpedance`, :class:`JointImpedance`,
  :class:`CartesianImpedance`;
- :mod:`~impedlib.controllers.admittance`: :class:`Admittance`;
- ``_model`` binds the terms of the controller's own model; ``_base`` holds the base class and the checks.

Every controller follows the contract of ``CONTRIBUTING.md``: it is a callable
``controller(t, q, qd, f_int) -> tau`` with ``q, qd`` of shape (n,), ``f_int`` the measured force of the
ENVIRONMENT ON the robot in task coordinates (shape (task_dim,), zeros in free space) and ``tau`` the
joint torques (for a point mass: the control force). :class:`Admittance` has an internal state and also
implements the stateful protocol (``n_states``, ``initial_state``, ``output``, ``state_derivative``).
A class with ``supports_batch = True`` (PD, PDGravity, ComputedTorque, PointMassImpedance,
JointImpedance) also takes a batch of states, ``q, qd`` of shape (N, n), and returns (N, n).

Each controller holds its OWN model (a :class:`~impedlib.plants.PlanarArm` or
:class:`~impedlib.plants.PointMass`), which may differ from the simulated plant: that is how the
lessons study model errors. All inputs are validated in the constructor; a call only checks shapes, so
that :func:`~impedlib.simulation.simulate` can call it at every right-hand-side evaluation.

Examples
--------
>>> from impedlib.controllers import PDGravity
>>> from impedlib.plants import PlanarArm
>>> ctrl = PDGravity(PlanarArm.uniform_rods(2, gravity=0.0), Kp=10.0, Kd=1.0, target=[1.0, 0.0])
>>> ctrl(0.0, [0.0, 0.0], [0.0, 0.0])
array([10.,  0.])
"""

from __future__ import annotations

from ._base import Controller
from .admittance import Admittance
from .impedance import CartesianImpedance, JointImpedance, PointMassImpedance
from .motion import PD, ComputedTorque, PDGravity

__all__ = [
    "Controller",
    "PD",
    "PDGravity",
    "ComputedTorque",
    "PointMassImpedance",
    "JointImpedance",
    "CartesianImpedance",
    "Admittance",
]
