r"""Admittance control: an admittance outer loop commanding a stiff inner position loop.

Notation (docs/conventions.md): task error :math:`\tilde x = x - x_d`, ``f_int`` the force of the
environment on the robot.
"""

from __future__ import annotations

import numpy as np

from .._validation import as_gain
from ..references import as_reference
from ._base import Controller, _force, _impedance_gains, _nullspace_gain, _states
from ._model import _task_model

__all__ = ["Admittance"]


class Admittance(Controller):
    r"""Admittance control: an admittance outer loop commands a motion x_c that a stiff inner position
    loop tracks (docs/conventions.md, "Controllers at a glance").

    Outer loop, the controller's state :math:`z = (x_c, \dot x_c)` (task space), integrated by
    :func:`~impedlib.simulation.simulate`:

    .. math:: \Lambda_d(\ddot x_c - \ddot x_d) + D(\dot x_c - \dot x_d) + K(x_c - x_d) = F_{int}.

    (the course notes write :math:`\Lambda_d\ddot x_c`; the two agree for a setpoint. With the
    :math:`\ddot x_d` term the commanded error :math:`x_c - x_d` has exactly the target impedance of the
    impedance laws, and a moving reference is followed without lag in free space.)

    Inner loop, task-space computed torque with the model (F_int is NOT fed forward, it is a disturbance
    the stiff loop rejects): :math:`a_x = \ddot x_c - K_{d,i}(\dot x - \dot x_c) - K_{p,i}(x - x_c)`,
    :math:`\tau = M J^{-1}(a_x - \dot J\dot q) + C\dot q + B\dot q + g`. Its closed loop is
    :math:`\ddot e_i + K_{d,i}\dot e_i + K_{p,i}e_i = \Lambda^{-1}(q) F_{int}`, :math:`e_i = x - x_c`,
    so in a static contact :math:`e_i = K_{p,i}^{-1}\Lambda^{-1}F_{int}`: small for a stiff inner loop.
    The robot then behaves like the admittance above, up to that inner-loop error.

    The inner loop is itself a spring of apparent stiffness :math:`\Lambda(q) K_{p,i}` (N/m) in series
    with the admittance's K: the default ``inner_Kp`` = 2500 1/s^2 gives only about 830-3400 N/m on the
    course's arm of two 1-kg, 0.5-m rods at elbow angles 1.4-1.6 rad (eigenvalues of :math:`\Lambda`
    0.33 and 1.33-1.35 kg there; the larger one grows toward a singularity), so in a stiff
    contact the steady force is below :math:`K\,\delta` (series springs
    :math:`1/K + 1/(\Lambda K_{p,i})`, plus the environment's). Raise ``inner_Kp`` to approach the
    ideal admittance.

    Works for a PointMass (J = I) and a PlanarArm. On a redundant arm (n > 2) the inner loop commands
    :math:`\ddot q = \bar J(a_x - \dot J\dot q) + M^{-1}N^T\tau_0` with the dynamically consistent
    inverse and the null-space damping :math:`\tau_0 = -D_0\dot q` (see :class:`CartesianImpedance`).

    Parameters
    ----------
    model : PlanarArm or PointMass
        The controller's model.
    stiffness, damping : float, array_like (d,) or (d, d)
        K (N/m) and D (N s/m) of the admittance, symmetric positive semidefinite.
    inertia : float or array_like
        Lambda_d (kg), symmetric positive definite.
    reference : array_like, Reference or callable
        Task-space reference x_d(t) (m).
    inner_Kp, inner_Kd : float, array_like or None
        Inner-loop gains (1/s^2, 1/s). Defaults: 2500 (50 rad/s) and critical damping 2 sqrt(inner_Kp).
    nullspace_damping : float, array_like or None, optional
        D_0 (N m s/rad) of a redundant arm's self-motion (default 1.0 when n > task_dim).

    Examples
    --------
    >>> from impedlib.plants import PointMass
    >>> plant = PointMass(1.0, dim=1)
    >>> ctrl = Admittance(plant, stiffness=100.0, damping=20.0, inertia=2.0, reference=0.0)
    >>> z0 = ctrl.initial_state(0.0, [0.0], [0.0])
    >>> ctrl.state_derivative(0.0, [0.0], [0.0], [4.0], z0)      # x_c'' = F / Lambda_d
    array([0., 2.])
    """

    supports_batch = False        # stateful, with per-state task-space terms: single calls of output()

    def __init__(self, model, stiffness, damping, inertia, reference, inner_Kp=2500.0, inner_Kd=None, *,
                 nullspace_damping=None):
        ops = self._ops = _task_model(model, "Admittance")
        self.model, self.n, self.task_dim = model, ops.n, ops.task_dim
        d = self.task_dim
        self.redundant = ops.n > d
        self.nullspace_damping = _nullspace_gain(nullspace_damping, ops.n, self.redundant)
        self.reference = as_reference(reference, "reference", dim=d)
        self.K, self.D, self.inertia, self._Ld_inv = _impedance_gains(stiffness, damping, inertia, d,
                                                                       inertia_required=True)
        self.inner_Kp = as_gain(inner_Kp, "inner_Kp", d, definite="positive definite")
        if inner_Kd is None:
            w, V = np.linalg.eigh(self.inner_Kp)
            inner_Kd = (V * (2.0 * np.sqrt(w))) @ V.T
        self.inner_Kd = as_gain(inner_Kd, "inner_Kd", d)
        self.n_states = 2 * d

    def initial_state(self, t0, q0, qd0) -> np.ndarray:
        """Start the commanded motion at the robot: :math:`x_c = x(q_0)`, :math:`\\dot x_c = J\\dot q_0`.

        Parameters
        ----------
        t0 : float
            Initial time (s).
        q0, qd0 : array_like, shape (n,)
            Initial joint angles (rad) and rates (rad/s) (position and velocity of a point mass).

        Returns
        -------
        numpy.ndarray, shape (2 task_dim,)
            z0 = (x(q0), J(q0) qd0).

        Examples
        --------
        >>> from impedlib.plants import PointMass
        >>> ctrl = Admittance(PointMass(1.0, dim=2), 100.0, 20.0, 1.0, reference=[0.0, 0.0])
        >>> ctrl.initial_state(0.0, [0.1, 0.2], [1.0, 0.0])
        array([0.1, 0.2, 1. , 0. ])
        """
        q0 = np.asarray(q0, dtype=float)
        return np.concatenate([self._ops.fk(q0), self._ops.J(q0) @ np.asarray(qd0, dtype=float)])

    def _commanded_acceleration(self, t, f_int, z):
        d = self.task_dim
        x_c, v_c = z[:d], z[d:]
        x_d, v_d, a_d = self.reference(t)
        f = _force(f_int, d)
        return x_c, v_c, a_d + self._Ld_inv @ (f - self.D @ (v_c - v_d) - self.K @ (x_c - x_d))

    def state_derivative(self, t, q, qd, f_int, z) -> np.ndarray:
        """:math:`\\dot z = (\\dot x_c, \\ddot x_c)` from the admittance equation.

        Parameters
        ----------
        t : float
            Time (s).
        q, qd : array_like, shape (n,)
            Joint angles (rad) and rates (rad/s), or position (m) and velocity (m/s) of a point mass.
        f_int : array_like, shape (task_dim,) or None
            Measured force of the environment on the robot (N).
        z : array_like, shape (2 task_dim,)
            The controller's state (x_c, xd_c) (m, m/s).

        Returns
        -------
        numpy.ndarray, shape (2 task_dim,)
            dz/dt (m/s, m/s^2).

        Examples
        --------
        >>> from impedlib.plants import PointMass
        >>> ctrl = Admittance(PointMass(1.0), stiffness=100.0, damping=20.0, inertia=2.0, reference=0.0)
        >>> ctrl.state_derivative(0.0, [0.0], [0.0], [0.0], [0.1, 0.5])   # (-20 * 0.5 - 100 * 0.1) / 2
        array([  0.5, -10. ])
        """
        z = np.asarray(z, dtype=float)
        _, v_c, a_c = self._commanded_acceleration(t, f_int, z)
        return np.concatenate([v_c, a_c])

    def output(self, t, q, qd, f_int, z) -> np.ndarray:
        """Joint torques of the inner loop tracking :math:`x_c`.

        Parameters
        ----------
        t : float
            Time (s).
        q, qd : array_like, shape (n,)
            Joint angles (rad) and rates (rad/s), or position (m) and velocity (m/s) of a point mass.
        f_int : array_like, shape (task_dim,) or None
            Measured force of the environment on the robot (N).
        z : array_like, shape (2 task_dim,)
            The controller's state (x_c, xd_c) (m, m/s).

        Returns
        -------
        numpy.ndarray, shape (n,)
            tau (N m, or N for a point mass).

        Examples
        --------
        >>> from impedlib.plants import PointMass
        >>> ctrl = Admittance(PointMass(2.0), 100.0, 20.0, 1.0, reference=0.0, inner_Kp=400.0, inner_Kd=40.0)
        >>> ctrl.output(0.0, [0.01], [0.0], [0.0], [0.0, 0.0])     # m (-400 * 0.01)
        array([-8.])
        """
        q, qd = _states(q, qd, self.n)
        x_c, v_c, a_c = self._commanded_acceleration(t, f_int, np.asarray(z, dtype=float))
        ops = self._ops
        J = ops.J(q)
        a_x = a_c - self.inner_Kd @ (J @ qd - v_c) - self.inner_Kp @ (ops.fk(q) - x_c)
        if self.redundant:
            J, (m_inv, _, jbar), NT = ops.redundant_terms(q, "Admittance")
            null_tau = NT @ -(self.nullspace_damping @ qd)                 # N^T tau_0
            qdd = jbar @ (a_x - ops.Jdot(q, qd) @ qd) + m_inv @ null_tau
        else:
            qdd = ops.solve_J(J, a_x - ops.Jdot(q, qd) @ qd, q, "Admittance")
        return ops.inverse_dynamics(q, qd, qdd)

    def __call__(self, t, q, qd, f_int=None):
        """Not available: Admittance has an internal state (use :meth:`output` with ``z``).

        Raises
        ------
        TypeError
            Always; simulate() calls :meth:`output` and :meth:`state_derivative` instead.
        """
        raise TypeError("Admittance has an internal state: simulate() calls output(t, q, qd, f_int, z) and "
                        "state_derivative(...); to evaluate it by hand pass z (see initial_state)")
