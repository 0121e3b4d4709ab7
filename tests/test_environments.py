"""Environments: force laws against their definitions, contact events, and closed forms (an elastic
bounce off a stiff wall; energy conservation of a mass coupled to a spring or a crank)."""

from __future__ import annotations

import numpy as np
import pytest

from impedlib.controllers import PointMassImpedance
from impedlib.environments import Crank, Environment, ExternalForce, FreeSpace, Spring, Wall
from impedlib.errors import GainError, ParameterError, ShapeError
from impedlib.plants import PointMass
from impedlib.simulation import simulate


def no_control(t, x, v, f):
    return np.zeros_like(np.asarray(x, dtype=float))


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_wall_force_law_only_pushes(dim):
    rng = np.random.default_rng(dim)
    normal = rng.normal(size=dim)
    point = rng.normal(size=dim)
    k, b = 5e3, 40.0
    wall = Wall(point, normal, k, b)
    n = normal / np.linalg.norm(normal)
    x = point + rng.normal(scale=0.02, size=(500, dim))
    xd = rng.normal(scale=2.0, size=(500, dim))
    f = wall.force(0.0, x, xd)
    d = (point - x) @ n
    push = k * d - b * (xd @ n)
    expected = np.where((d > 0) & (push > 0), push, 0.0)[:, None] * n
    np.testing.assert_allclose(f, expected, rtol=1e-12, atol=1e-12)
    assert np.all(f @ n >= 0.0)                                    # never pulls
    assert np.any(f @ n > 0.0) and np.any((d > 0) & (push < 0))    # both regimes were sampled
    # single states agree with the batch, and the callable form with force()
    np.testing.assert_allclose(wall(0.0, x[7], xd[7]), f[7], atol=1e-12)
    (g,) = wall.events()                        # one switching function, positive exactly while pushing
    gs = np.array([g(0.0, xi, vi, None) for xi, vi in zip(x, xd, strict=True)])
    np.testing.assert_allclose(gs, np.minimum(d, push / k), rtol=1e-12, atol=1e-15)
    np.testing.assert_array_equal(gs > 0, (d > 0) & (push > 0))
    assert np.any((d < 0) & (push > 0))         # approaching from outside: k d + b d' > 0 but no switch
    assert wall.penetration(x[3]) == pytest.approx(d[3])


def test_wall_1d_normal_sign():
    assert Wall(1.0, -3.0, 100.0).normal.tolist() == [-1.0]
    assert Wall(1.0, +2.0, 100.0)(0.0, [0.9], [0.0])[0] == pytest.approx(10.0)   # free space x > 1
    assert Wall(1.0, +2.0, 100.0)(0.0, [1.1], [0.0])[0] == 0.0
    (g,) = Wall(0.0, 1.0, 100.0).events()                               # no damper: the penetration
    assert g(0.0, [-0.25], [3.0], None) == pytest.approx(0.25)


def test_damped_wall_records_only_real_contact_switches():
    # F4: approaching a damped wall from outside, k d + b d' crosses zero at d = -(b/k) d' < 0; that instant
    # used to be recorded as a "contact switch". Now every recorded time must be one where the force law
    # really changes: zero force on one side, non-zero on the other.

    k, b = 1e4, 10.0
    wall = Wall(point=0.0, normal=-1.0, stiffness=k, damping=b)
    traj = simulate(PointMass(1.0), PointMassImpedance(1.0, 1e4, 200.0, reference=0.02), [-0.05], [0.0], 1.0,
                    wall, dt=1e-3)
    assert len(traj.events) >= 1
    first = traj.events[0]
    i = np.searchsorted(traj.t, first)
    # at the first switch the mass is at the wall surface (d = 0), not 1.5 mm outside it
    x_at = np.interp(first, traj.t, traj.q[:, 0])
    assert abs(x_at) < 2e-4
    assert np.all(traj.f_int[:i, 0] == 0.0) and traj.f_int[i + 1, 0] < 0.0
    # the closed loop settles in contact: K (0.02 - x) = k x with K = 1e4
    assert traj.q[-1, 0] == pytest.approx(1e4 * 0.02 / (1e4 + k), rel=1e-6)
    assert len(traj.events) == 1


def test_elastic_bounce_off_a_stiff_wall():
    m, k, v0 = 0.5, 1e5, 1.0
    wall = Wall(point=0.0, normal=-1.0, stiffness=k)                   # free space x < 0
    traj = simulate(PointMass(m), no_control, [-0.01], [v0], 0.03, wall, dt=1e-4)
    # contact lasts half a period of the wall spring, and the mass leaves with the same speed
    t_in = 0.01 / v0
    t_out = t_in + np.pi * np.sqrt(m / k)
    np.testing.assert_allclose(traj.events[:2], [t_in, t_out], atol=1e-9)
    assert traj.qd[-1, 0] == pytest.approx(-v0, rel=1e-6)                # integration error only
    assert np.max(traj.q[:, 0]) == pytest.approx(v0 * np.sqrt(m / k), rel=1e-4)   # max penetration
    assert np.all(traj.f_int[:, 0] <= 0.0)
    assert traj.stats["nfev"] < 5000                                   # events, not tiny steps


def test_spring_force_and_energy_conservation():
    K = np.array([[200.0, 30.0], [30.0, 100.0]])
    spring = Spring([0.1, -0.2], K)
    x = np.array([0.3, 0.1])
    np.testing.assert_allclose(spring(0.0, x, [5.0, 5.0]), -K @ (x - [0.1, -0.2]))
    assert spring.potential_energy(x) == pytest.approx(0.5 * (x - [0.1, -0.2]) @ K @ (x - [0.1, -0.2]))
    traj = simulate(PointMass(2.0, dim=2), no_control, [0.2, 0.0], [0.0, 1.0], 3.0, spring, dt=0.01,
                    rtol=1e-10, atol=1e-12, method="DOP853")
    energy = traj.kinetic + spring.potential_energy(traj.x)
    assert np.max(np.abs(energy - energy[0])) < 1e-7 * energy[0]
    damped = Spring(0.0, 100.0, damping=3.0)
    np.testing.assert_allclose(damped(0.0, [0.1], [2.0]), [-16.0])


def test_crank_kinematics_and_equation():
    crank = Crank([0.5, 0.1], 0.2, inertia=0.03, damping=0.01, coupling_stiffness=1e3, coupling_damping=5.0)
    z = np.array([0.7, 1.5])
    p = crank.handle_position(z)
    np.testing.assert_allclose(p, [0.5 + 0.2 * np.cos(0.7), 0.1 + 0.2 * np.sin(0.7)])
    # handle velocity is the time derivative of the handle position (finite difference)
    h = 1e-6
    fd = (crank.handle_position(z + [h * 1.5, 0.0]) - crank.handle_position(z - [h * 1.5, 0.0])) / (2 * h)
    np.testing.assert_allclose(crank.handle_velocity(z), fd, rtol=1e-8)
    x, xd = p + [0.01, -0.02], np.array([0.3, 0.1])
    f = crank.force(0.0, x, xd, z)
    np.testing.assert_allclose(f, -1e3 * (x - p) - 5.0 * (xd - crank.handle_velocity(z)))
    t_hat = np.array([-np.sin(0.7), np.cos(0.7)])
    phidd = (0.2 * t_hat @ (-f) - 0.01 * 1.5) / 0.03
    np.testing.assert_allclose(crank.state_derivative(0.0, x, xd, z), [1.5, phidd])
    radial = np.array([np.cos(0.7), np.sin(0.7)])
    assert crank.bearing_force(x, xd, z) == pytest.approx(radial @ (-f))
    batch = crank.bearing_force(np.stack([x, x]), np.stack([xd, xd]), np.stack([z, z]))
    np.testing.assert_allclose(batch, [radial @ (-f)] * 2)


def test_crank_and_free_mass_conserve_energy():
    m = 1.0
    crank = Crank([0.0, 0.0], 0.3, inertia=0.05, damping=0.0, coupling_stiffness=500.0, coupling_damping=0.0)
    x0 = crank.handle_position(crank.initial_state()) + [0.0, 0.0]
    traj = simulate(PointMass(m, dim=2), no_control, x0, [0.0, 0.6], 3.0, crank, dt=0.01,
                    rtol=1e-10, atol=1e-12, method="DOP853")
    p = crank.handle_position(traj.z_env)
    energy = (traj.kinetic + 0.5 * 0.05 * traj.z_env[:, 1] ** 2
              + 0.5 * 500.0 * np.sum((traj.x - p) ** 2, axis=1))
    assert traj.z_env[-1, 0] > 1.0                                     # the crank turned
    assert np.max(np.abs(energy - energy[0])) < 1e-7 * energy[0]
    # the penalty coupling keeps the end point near the circle
    assert np.max(np.abs(np.linalg.norm(traj.x, axis=1) - 0.3)) < 0.02


def test_external_force_and_free_space():
    push = ExternalForce(lambda t: [np.sin(t), 2.0])
    np.testing.assert_allclose(push(0.5, [0.0, 0.0], [0.0, 0.0]), [np.sin(0.5), 2.0])
    assert push.task_dim == 2
    const = ExternalForce([1.0, 2.0, 3.0])
    np.testing.assert_allclose(const(9.0, np.zeros(3), np.zeros(3)), [1.0, 2.0, 3.0])
    assert const.force(0.0, np.zeros((4, 3)), np.zeros((4, 3))).shape == (4, 3)
    traj = simulate(PointMass(2.0), no_control, [0.0], [0.0], 1.0, ExternalForce([4.0]), dt=0.5)
    np.testing.assert_allclose(traj.q[:, 0], 0.5 * 2.0 * traj.t ** 2, atol=1e-9)   # x = F t^2 / (2 m)
    np.testing.assert_allclose(FreeSpace()(0.0, [1.0, 2.0], [0.0, 0.0]), [0.0, 0.0])


def test_environment_bad_input():
    with pytest.raises(ParameterError, match="normal"):
        Wall([0.0, 0.0], [0.0, 0.0], 100.0)
    with pytest.raises(ShapeError, match="normal"):
        Wall([0.0, 0.0], [1.0, 0.0, 0.0], 100.0)
    with pytest.raises(ParameterError, match="stiffness"):
        Wall(0.0, 1.0, -5.0)
    with pytest.raises(ParameterError, match="damping"):
        Wall(0.0, 1.0, 5.0, damping=-1.0)
    with pytest.raises(ShapeError, match="point"):
        Wall([0.0] * 4, [1.0] * 4, 5.0)
    with pytest.raises(ShapeError, match="Wall"):
        Wall([0.0, 0.0], [1.0, 0.0], 5.0)(0.0, [0.0], [0.0])
    with pytest.raises(GainError, match="stiffness"):
        Spring([0.0, 0.0], [[1.0, 2.0], [2.0, 1.0]])
    with pytest.raises(ParameterError, match="anchor"):
        Spring([np.nan], 1.0)
    with pytest.raises(ParameterError, match="radius"):
        Crank([0.0, 0.0], 0.0, 1.0, 0.0)
    with pytest.raises(ShapeError, match="center"):
        Crank([0.0, 0.0, 0.0], 1.0, 1.0, 0.0)
    with pytest.raises(ParameterError, match="inertia"):
        Crank([0.0, 0.0], 1.0, -1.0, 0.0)
    with pytest.raises(ParameterError, match="coupling_stiffness"):
        Crank([0.0, 0.0], 1.0, 1.0, 0.0, coupling_stiffness=0.0)
    with pytest.raises(ShapeError, match="z"):
        Crank([0.0, 0.0], 1.0, 1.0, 0.0).handle_position([0.0, 0.0, 1.0])
    with pytest.raises(ShapeError, match="f"):
        ExternalForce([1.0, 2.0, 3.0, 4.0])
    with pytest.raises(ParameterError, match="f"):
        ExternalForce(lambda t: "push")


def test_external_force_broadcasts_batches_and_checks_later_outputs():
    push = ExternalForce(lambda t: [t, -1.0])
    f = push.force(3.0, np.zeros((4, 5, 2)), np.zeros((4, 5, 2)))
    assert f.shape == (4, 5, 2)
    np.testing.assert_array_equal(f[2, 3], [3.0, -1.0])
    calls = {"n": 0}

    def changing(t):
        calls["n"] += 1
        return [1.0] if calls["n"] == 1 else [1.0, 2.0]

    bad = ExternalForce(changing)
    with pytest.raises(ShapeError, match=r"f\(t\)"):
        bad(0.5, [0.0], [0.0])
    crank = Crank([0.0, 0.0], 0.5, 0.1, 0.0)
    with pytest.raises(ShapeError, match="single state"):
        crank.state_derivative(0.0, np.zeros((3, 2)), np.zeros((3, 2)), np.zeros((3, 2)))


@pytest.mark.parametrize("make", [
    lambda: FreeSpace(),
    lambda: Wall([0.1, 0.2], [0.3, -1.0], 5e3, 40.0),
    lambda: Wall(0.3, -1.0, 1e4),
    lambda: Spring([0.1, -0.2], [[200.0, 30.0], [30.0, 100.0]], damping=3.0),
    lambda: Crank([0.0, 0.1], 0.3, inertia=0.05, damping=0.01, coupling_stiffness=800.0, coupling_damping=4.0),
    lambda: ExternalForce(lambda t: [np.sin(t), 2.0 * t]),
    lambda: ExternalForce([1.0, -2.0]),
])
def test_batched_force_equals_single_calls(make):
    # the batch protocol simulate relies on: one call over N states equals N single calls, row by row
    env = make()
    assert env.supports_batch
    dim = env.task_dim or 2
    rng = np.random.default_rng(dim)
    centre = getattr(env, "point", np.zeros(dim))
    x = centre + rng.normal(scale=0.02, size=(40, dim))
    xd = rng.normal(scale=1.0, size=(40, dim))
    z = rng.normal(size=(40, env.n_states))
    t = np.linspace(0.0, 2.0, 40)
    batch = env.force(t, x, xd, z)
    single = np.array([env.force(t[k], x[k], xd[k], z[k] if env.n_states else None) for k in range(40)])
    assert batch.shape == (40, dim)
    np.testing.assert_allclose(batch, single, rtol=1e-13, atol=1e-13)
    if isinstance(env, Wall):
        assert np.any(batch != 0.0) and np.any(np.all(batch == 0.0, axis=1))   # both regimes were sampled


def test_external_force_one_time_per_state():
    push = ExternalForce(lambda t: [t, -t])
    np.testing.assert_array_equal(push.force([0.5, 2.0], np.zeros((2, 2)), np.zeros((2, 2))),
                                  [[0.5, -0.5], [2.0, -2.0]])
    with pytest.raises(ShapeError, match="one per state"):
        push.force([0.5, 1.0, 2.0], np.zeros((2, 2)), np.zeros((2, 2)))
    assert not Environment.supports_batch                  # a user's subclass takes single states unless it says
