"""Closed-loop simulation of a plant, a controller and an environment.

The loop every lesson uses. One right-hand-side evaluation does, in this order:

1. the end effector's position and velocity from the plant's state, ``x = plant.end_effector(q)``;
2. the interaction force the environment applies on the robot, ``f_int = env(t, x, xd)``;
3. the controller's torque (or force) from the measured state and force, ``tau = controller(t, q, qd, f_int)``;
4. the plant's acceleration, ``qdd = plant.forward_dynamics(q, qd, tau, f_int)``.

``f_int`` depends only on the state, never on ``tau``, so there is no algebraic loop. Environments and
controllers may carry states of their own (a crank's angle, an admittance controller's commanded motion);
they are integrated together with the plant. One-sided contacts switch their force law when contact is
made or broken; each switch is located on the integrator's dense output inside the step and the
integration restarts there, so a stiff wall is simulated accurately without tiny fixed steps, and the
output grid never limits the step.

The package reads top-down: :func:`simulate` checks its arguments, builds the closed loop
(:mod:`._loop`: state layout, right-hand side, recorded signals), and runs the integration loop
(:mod:`._integrate`), which locates switches (:mod:`._switches`) and contact peaks (:mod:`._contacts`).
See ``CONTRIBUTING.md`` for the controller and environment protocols.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._validation import as_finite_array, as_state
from ..errors import ParameterError, ShapeError, SimulationDivergedError
from ._contacts import Contact
from ._integrate import SOLVERS, Run, integrate
from ._loop import ClosedLoop

__all__ = ["simulate", "Trajectory", "Contact"]


@dataclass
class Trajectory:
    """A simulated closed loop, sampled on a time grid.

    :func:`simulate` builds it; each parameter is also the attribute of that name.

    Parameters
    ----------
    t : ndarray
        Shape (N,). Sample times (s).
    q, qd, qdd : ndarray
        Shape (N, n). Generalized positions (rad for an arm, m for a point mass), velocities (rad/s, m/s)
        and accelerations (rad/s^2, m/s^2).
    tau : ndarray
        Shape (N, n). Control torques (N m) or forces (N) applied by the controller.
    f_int : ndarray
        Shape (N, task_dim). Force the environment applies on the robot's end effector (N).
    x, xd : ndarray
        Shape (N, task_dim). End-effector position (m) and velocity (m/s).
    kinetic, potential, energy : ndarray
        Shape (N,). The plant's kinetic, potential and total energy (J). Energy stored in the environment
        (a spring, a crank) is not included.
    z_env, z_ctrl : ndarray
        Shape (N, k). States of the environment and of the controller (k may be 0).
    events : ndarray
        Times (s) at which the environment's force law switched (contact made or broken).
    stats : dict
        Solver statistics: ``nfev``, ``nsteps``, ``nsegments``, ``nevents``, ``status``, ``message``, ``method``,
        ``rtol``, ``atol`` (and ``warning`` when the switch search stopped early).
    contacts : list of Contact
        For an environment with switching functions (``events()``, such as a :class:`~impedlib.environments.Wall`):
        each contact, the stretch between two switches over which the force is not zero, with its
        ``t_start``, ``t_end``, ``peak_force`` (the largest ``|f_int|``, N) and ``t_peak`` (s). The peak
        is located on the integrator's dense output, so it is right on any sample grid (a 10 ms grid
        misses an impact that lasts a millisecond; ``contacts`` does not). Empty for other environments.
    plant, controller, environment : object
        The objects that were simulated.

    See Also
    --------
    simulate : runs the closed loop and returns its Trajectory.

    Examples
    --------
    A 1-kg point mass pushed off at 1 m/s under a spring-damper controller, in free space:

    >>> from impedlib.plants import PointMass
    >>> traj = simulate(PointMass(1.0), lambda t, x, v, f: -100.0 * x - 20.0 * v, [0.0], [1.0], 1.0, dt=0.1)
    >>> len(traj), traj.q.shape, traj.f_int.shape, traj.contacts
    (11, (11, 1), (11, 1), [])
    >>> float(traj.energy[0]), bool(traj.energy[-1] < 1e-3)          # 1/2 m v^2 = 0.5 J, dissipated
    (0.5, True)
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    f_int: np.ndarray
    x: np.ndarray
    xd: np.ndarray
    kinetic: np.ndarray
    potential: np.ndarray
    energy: np.ndarray
    z_env: np.ndarray
    z_ctrl: np.ndarray
    events: np.ndarray
    stats: dict = field(default_factory=dict)
    contacts: list[Contact] = field(default_factory=list)
    plant: Any = None
    controller: Any = None
    environment: Any = None

    def __len__(self) -> int:
        return len(self.t)

    def __repr__(self) -> str:
        n = self.q.shape[1] if self.q.ndim == 2 else 0
        span = f"{self.t[0]:.3g}..{self.t[-1]:.3g} s" if len(self.t) else "empty"
        return (f"Trajectory({len(self.t)} samples, {span}, n={n}, events={len(self.events)}, "
                f"nfev={self.stats.get('nfev')})")


def simulate(plant, controller, q0, qd0, t_final: float, environment=None, *, dt: float | None = 0.01,
             t_eval=None, method: str = "RK45", rtol: float = 1e-8, atol: float = 1e-10,
             max_step: float = np.inf, t0: float = 0.0, divergence_limit: float = 1e6,
             max_events: int = 10_000) -> Trajectory:
    """Simulate ``plant`` under ``controller`` in contact with ``environment``.

    Parameters
    ----------
    plant : PlanarArm or PointMass
        The robot (any object with ``n``, ``task_dim``, ``forward_dynamics``, ``end_effector``,
        ``end_effector_velocity``, ``kinetic_energy`` and ``potential_energy``).
    controller : callable
        ``controller(t, q, qd, f_int) -> tau`` with ``f_int`` the measured interaction force; or a
        stateful controller (``n_states``, ``initial_state``, ``output``, ``state_derivative``).
    q0, qd0 : array_like, shape (n,)
        Initial positions (rad or m) and velocities (rad/s or m/s).
    t_final : float
        End time (s), greater than ``t0``.
    environment : None, callable or environment object, optional
        ``env(t, x, xd) -> f_int`` or an object of :mod:`impedlib.environments`. None is free space.
    dt : float, optional
        Spacing (s) of the uniform sample grid ``t0, t0 + dt, ...`` (default 0.01). Ignored when
        ``t_eval`` is given. The integrator chooses its own steps; ``dt`` only sets the output.
    t_eval : array_like, optional
        Explicit, increasing sample times within ``[t0, t_final]``.
    method : {"RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA"}, optional
        The integrator, one of scipy's ``OdeSolver`` classes by name as in :func:`scipy.integrate.solve_ivp`
        (default ``"RK45"``).
    rtol, atol : float, optional
        Relative and absolute tolerances of the integrator (default 1e-8 and 1e-10), positive; ``atol`` is in
        the unit of each state component (rad, rad/s, m, m/s, or a controller's or environment's own state).
    max_step : float, optional
        Largest step (s) the integrator may take (default no limit), positive.
    t0 : float, optional
        Start time (s).
    divergence_limit : float, optional
        The loop is declared divergent when any state component exceeds this magnitude (in its own unit;
        default 1e6), positive.
    max_events : int, optional
        At most this many contact switches are resolved by restarting the integrator; after that the
        integration goes on through switches without restarts (recorded in ``stats["warning"]``).

    Returns
    -------
    Trajectory
        The samples, the switch times (``events``) and each contact's peak force (``contacts``).

    Raises
    ------
    SimulationDivergedError
        The state became non-finite or exceeded ``divergence_limit``. Its ``time`` says when, and its
        ``trajectory`` holds the samples computed before that time.
    ParameterError, ShapeError
        Bad arguments (each message names the argument), a controller or environment built for another
        size, or one that returns an array of the wrong shape.
    Exception
        An error raised by the controller, the environment or the plant during the run (for example a
        :class:`~impedlib.errors.SingularConfigurationError`) propagates with two attributes added:
        ``time`` (s) and ``trajectory`` (the samples computed before it).

    See Also
    --------
    Trajectory : the samples and derived signals a run returns.
    impedlib.environments.Wall : a one-sided contact whose switches are located.

    Notes
    -----
    With an environment that switches its force law (one with ``events()``), each accepted step is
    tested for a sign change of the switching functions at its middle and its end, and a parabola
    through the step's start, middle and end tells whether a function crossed zero and back in between
    (then its extremum is searched on the interpolant), so a contact made and broken within one step is
    still found. The root is located on the step's interpolant and the integrator restarts just past it,
    in the new force law. The samples are read off the steps' interpolants as the steps are accepted, so
    a dense grid costs little and never shortens a step. Explicit methods (RK45, DOP853) suit one-sided
    contacts best.

    Examples
    --------
    A 1-kg point mass on a spring-damper controller, released 0.1 m from its target:

    >>> import numpy as np
    >>> from impedlib.plants import PointMass
    >>> mass = PointMass(1.0)
    >>> pd = lambda t, x, v, f: -100.0 * x - 20.0 * v
    >>> traj = simulate(mass, pd, [0.1], [0.0], 2.0, dt=0.5)
    >>> traj.t
    array([0. , 0.5, 1. , 1.5, 2. ])
    >>> bool(abs(traj.q[-1, 0]) < 1e-3)
    True

    The same mass thrown at a stiff wall: the impact peak is found on the coarse default grid.

    >>> from impedlib.environments import Wall
    >>> wall = Wall(point=0.0, normal=-1.0, stiffness=1e4)            # free space is x < 0
    >>> traj = simulate(mass, lambda t, x, v, f: np.zeros(1), [-0.01], [1.0], 0.1, wall)
    >>> (hit,) = traj.contacts
    >>> round(hit.peak_force, 3), round(hit.t_start, 6)              # k v / omega = 100 N, at 0.01 s
    (100.0, 0.01)
    """
    q0, qd0, t0, t_final = _check_state_and_span(plant, q0, qd0, t0, t_final)
    _check_options(method, rtol, atol, max_step, divergence_limit, max_events)
    grid = _sample_grid(t0, t_final, dt, t_eval)

    loop = ClosedLoop(plant, controller, environment)
    y0 = loop.initial_state(t0, q0, qd0)
    if not np.max(np.abs(y0)) < divergence_limit:
        raise ParameterError(f"the initial state already exceeds divergence_limit={divergence_limit:g}")

    run = integrate(loop, y0, grid, t0, t_final, method=method, rtol=rtol, atol=atol, max_step=max_step,
                    divergence_limit=divergence_limit, max_events=max_events)
    run.stats.update(status=0, message="the end of the time span was reached", method=method, rtol=rtol,
                     atol=atol)
    if run.diverged is not None:
        run.stats.update(status=-1, message=run.diverged.reason)
    stopped_early = run.failure is not None or run.diverged is not None
    try:
        trajectory = _trajectory(loop, run)
    except Exception:
        if not stopped_early:
            raise
        trajectory = None                # the samples of a failed run could not be recorded: report the failure
    if run.failure is not None:
        raise _with_context(run.failure, trajectory)
    if run.diverged is not None:
        t_bad = run.diverged.t
        raise SimulationDivergedError(
            f"simulation diverged at t = {t_bad:.6g} s: {run.diverged.reason}; the samples before that time "
            f"are on this exception's .trajectory", time=t_bad, trajectory=trajectory)
    return trajectory


# ------------------------------------------------------------------------------------------ validation
def _check_state_and_span(plant, q0, qd0, t0, t_final):
    """``q0, qd0`` as states of the plant's size and ``t0 < t_final`` as floats."""
    n = int(plant.n)
    q0 = as_state(q0, "q0", n)
    qd0 = as_state(qd0, "qd0", n)
    for name, value in (("q0", q0), ("qd0", qd0)):
        if value.ndim != 1:
            raise ShapeError(f"{name} must be one state of shape ({n},), got shape {value.shape}")
    for name, value in (("t_final", t_final), ("t0", t0)):
        if not isinstance(value, (int, float, np.floating, np.integer)) or not math.isfinite(value):
            raise ParameterError(f"{name} must be a finite number of seconds, got {value!r}")
    if not float(t_final) > float(t0):
        raise ParameterError(f"t_final must be greater than t0 = {float(t0)}, got {float(t_final)}")
    return q0, qd0, float(t0), float(t_final)


def _check_options(method, rtol, atol, max_step, divergence_limit, max_events) -> None:
    """The integrator's name, tolerances and step bound, the divergence limit and the switch budget."""
    if method not in SOLVERS:
        raise ParameterError(f"method must be one of {', '.join(SOLVERS)}, got {method!r}")
    if not (rtol > 0 and atol > 0):
        raise ParameterError(f"rtol and atol must be positive, got rtol={rtol!r}, atol={atol!r}")
    if not max_step > 0:
        raise ParameterError(f"max_step must be a positive number of seconds (or inf), got {max_step!r}")
    if not divergence_limit > 0:
        raise ParameterError(f"divergence_limit must be positive, got {divergence_limit!r}")
    if isinstance(max_events, bool) or not isinstance(max_events, (int, np.integer)) or max_events < 1:
        raise ParameterError(f"max_events must be a positive integer, got {max_events!r}")


def _sample_grid(t0: float, t_final: float, dt: float | None, t_eval) -> np.ndarray:
    """The output times (s): ``t_eval`` checked, or the uniform grid ``t0, t0 + dt, ... <= t_final``."""
    if t_eval is not None:
        grid = as_finite_array(t_eval, "t_eval").reshape(-1)
        if grid.size == 0:
            raise ParameterError("t_eval must hold at least one time")
        if np.any(np.diff(grid) <= 0):
            raise ParameterError("t_eval must be strictly increasing")
        if grid[0] < t0 - 1e-12 or grid[-1] > t_final + 1e-12:
            raise ParameterError(f"t_eval must lie within [t0, t_final] = [{t0}, {t_final}]")
        return np.clip(grid, t0, t_final)
    if dt is None or not (dt > 0) or not math.isfinite(dt):
        raise ParameterError(f"dt must be a positive number of seconds, got {dt!r}")
    count = int(math.floor((t_final - t0) / dt + 1e-9)) + 1
    grid = t0 + dt * np.arange(count)
    return np.minimum(grid[grid <= t_final + 1e-12], t_final)


# ------------------------------------------------------------------------------------------- results
def _trajectory(loop: ClosedLoop, run: Run) -> Trajectory:
    """The trajectory of a run: its samples and the signals recomputed from them in batches."""
    signals = loop.record(run.t, run.y)
    return Trajectory(t=run.t.copy(), **signals, events=np.asarray(run.events, dtype=float), stats=run.stats,
                      contacts=run.contacts, plant=loop.plant, controller=loop.controller,
                      environment=loop.environment)


def _with_context(failure, trajectory: Trajectory) -> Exception:
    """The error the controller, environment or plant raised, with ``time`` and ``trajectory`` on it."""
    error = failure.error
    try:
        error.time = failure.t
        error.trajectory = trajectory
    except AttributeError:  # an exception type that takes no attributes
        pass
    if hasattr(error, "add_note"):
        error.add_note(f"raised inside simulate at t = {failure.t:.6g} s; the samples before that time are on "
                       "this exception's .trajectory")
    return error
