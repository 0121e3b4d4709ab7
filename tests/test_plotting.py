"""Tests of impedlib.plotting: labels with units, artist counts, the data drawn, the one Bode function."""

from __future__ import annotations

import re
from types import SimpleNamespace

import control as ct
import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402

from impedlib import frequency as fr  # noqa: E402
from impedlib import plotting as pl  # noqa: E402
from impedlib.errors import ParameterError, ShapeError  # noqa: E402

UNIT = re.compile(r"\((rad|rad/s|rad/s\^2|N m|N|m|m/s|m/s\^2|J|s)\)$")


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


class FakeArm:
    """Two links of lengths 1.0 and 0.5 drawn by hand (independent of impedlib.dynamics)."""

    lengths = np.array([1.0, 0.5])
    is_angular = True

    def joint_positions(self, q):
        q = np.asarray(q, dtype=float)
        a1, a12 = q[0], q[0] + q[1]
        p1 = np.array([np.cos(a1), np.sin(a1)])
        p2 = p1 + 0.5 * np.array([np.cos(a12), np.sin(a12)])
        return np.array([[0.0, 0.0], p1, p2])


def fake_traj(n_samples=50, angular=True):
    t = np.linspace(0.0, 2.0, n_samples)
    q = np.column_stack([np.sin(t), 0.5 * np.cos(t)])
    plant = SimpleNamespace(is_angular=angular)
    return SimpleNamespace(t=t, q=q, qd=np.column_stack([np.cos(t), -0.5 * np.sin(t)]), qdd=-q,
                           tau=2 * q, f_int=np.zeros((n_samples, 2)), x=q + 1, xd=q, energy=np.exp(-t),
                           kinetic=0.5 * np.exp(-t), potential=0.5 * np.exp(-t), plant=plant)


def _labels_have_units(ax):
    assert ax.get_xlabel() and ax.get_ylabel()
    assert UNIT.search(ax.get_xlabel()), ax.get_xlabel()
    assert UNIT.search(ax.get_ylabel()), ax.get_ylabel()


def test_phase_portrait_batch_of_trajectories_and_arrays():
    trs = [fake_traj(), fake_traj(30)]
    ax = pl.plot_phase_portrait(trs, joint=1)
    _labels_have_units(ax)
    assert len(ax.get_lines()) == 3                     # 2 curves + the start markers
    np.testing.assert_allclose(ax.get_lines()[0].get_xdata(), trs[0].q[:, 1])
    starts = ax.get_lines()[-1]
    np.testing.assert_allclose(starts.get_xdata(), [trs[0].q[0, 1], trs[1].q[0, 1]])
    batch = np.random.default_rng(0).normal(size=(4, 25, 2))
    ax2 = pl.plot_phase_portrait(batch, mark_start=False)
    assert len(ax2.get_lines()) == 4
    assert ax2.get_xlabel() == "q_1 (rad)" and ax2.get_ylabel() == "dq_1/dt (rad/s)"
    ax3 = pl.plot_phase_portrait(fake_traj(angular=False))
    assert ax3.get_xlabel() == "x_1 (m)" and ax3.get_ylabel() == "dx_1/dt (m/s)"
    with pytest.raises(ShapeError):
        pl.plot_phase_portrait(np.zeros((10, 3)))
    with pytest.raises(ParameterError, match="joint"):
        pl.plot_phase_portrait(trs, joint=4)


def test_lyapunov_marks_increases():
    t = np.linspace(0, 1, 6)
    V = np.array([5.0, 4.0, 3.0, 3.5, 2.0, 1.0])
    ax = pl.plot_lyapunov(t, V)
    _labels_have_units(ax)
    assert len(ax.get_lines()) == 2
    np.testing.assert_array_equal(ax.get_lines()[1].get_xdata(), [t[3]])
    ax2 = pl.plot_lyapunov(SimpleNamespace(t=t), np.exp(-t), log=True)
    assert len(ax2.get_lines()) == 1 and ax2.get_yscale() == "log"
    with pytest.raises(ShapeError):
        pl.plot_lyapunov(t, V[:3])


def test_force_penetration():
    d = np.linspace(-1e-3, 2e-3, 30)
    f = 1e4 * np.clip(d, 0, None)
    ax = pl.plot_force_penetration(d, f, stiffness=1e4)
    _labels_have_units(ax)
    assert len(ax.get_lines()) == 2
    ref = ax.get_lines()[1]
    np.testing.assert_allclose(ref.get_ydata(), 1e4 * np.clip(ref.get_xdata(), 0, None))
    assert len(pl.plot_force_penetration(d, f).get_lines()) == 1
    with pytest.raises(ShapeError):
        pl.plot_force_penetration(d, f[:-1])


def test_plot_arm_fake_arm_with_wall_crank_target():
    arm = FakeArm()
    q = [0.3, 0.9]
    ax = pl.plot_arm(arm, q)
    _labels_have_units(ax)
    assert len(ax.get_lines()) == 3                     # links, base, end effector
    links = ax.get_lines()[0]
    np.testing.assert_allclose(np.column_stack(links.get_data()), arm.joint_positions(q))
    tip = ax.get_lines()[2]
    np.testing.assert_allclose([tip.get_xdata()[0], tip.get_ydata()[0]], arm.joint_positions(q)[-1])
    ax2 = pl.plot_arm(arm, q, wall=([1.2, 0.0], [-1.0, 0.0]), crank=([0.8, 0.4], 0.2), target=[1.0, 0.5])
    assert len(ax2.get_lines()) == 6                    # + wall, crank centre, target
    wall = ax2.get_lines()[3]
    np.testing.assert_allclose(wall.get_xdata(), [1.2, 1.2])     # vertical wall x = 1.2
    circles = [p for p in ax2.patches if isinstance(p, Circle)]
    assert len(circles) == 1 and circles[0].get_radius() == pytest.approx(0.2)
    assert ax2.get_aspect() == 1.0
    with pytest.raises(ParameterError, match="wall"):
        pl.plot_arm(arm, q, wall=5)
    with pytest.raises(ShapeError, match="target"):
        pl.plot_arm(arm, q, target=[1, 2, 3])


def test_with_real_planar_arm_and_simulation():
    il = pytest.importorskip("impedlib")
    try:
        arm = il.PlanarArm.uniform_rods(2)
        ctrl = il.PDGravity(arm, 20.0, 5.0, [0.5, 0.3])
        tr = il.simulate(arm, ctrl, [0.0, 0.0], [0.0, 0.0], 0.6, dt=0.02)
    except (AttributeError, ImportError) as exc:  # pragma: no cover - teammates' modules missing
        pytest.skip(f"dynamics/simulation not available: {exc}")
    q = np.array([0.4, -0.8])
    ax = pl.plot_arm(arm, q)
    links = np.column_stack(ax.get_lines()[0].get_data())
    # independent forward kinematics of two unit links
    p1 = np.array([np.cos(0.4), np.sin(0.4)])
    np.testing.assert_allclose(links, [[0, 0], p1, p1 + [np.cos(-0.4), np.sin(-0.4)]], atol=1e-12)
    ax = pl.plot_phase_portrait(tr, joint=1)
    np.testing.assert_array_equal(ax.get_lines()[0].get_ydata(), tr.qd[:, 1])
    envs = pytest.importorskip("impedlib.environments")
    ax = pl.plot_arm(arm, q, wall=envs.Wall([1.5, 0.0], [-1.0, 0.0], 1e4),
                     crank=envs.Crank([1.0, 0.5], 0.3, 0.01, 0.1))
    assert len(ax.get_lines()) == 5 and len(ax.patches) == 1
    np.testing.assert_allclose(ax.get_lines()[3].get_xdata(), [1.5, 1.5])


def test_phase_portrait_wraps_angles_and_breaks_curves_at_the_seam():
    t = np.linspace(0.0, 4.0, 81)
    spin = np.column_stack([-2.0 + 2.5 * t, np.full_like(t, 2.5)])      # -2 rad to 8 rad at 2.5 rad/s
    ax = pl.plot_phase_portrait(spin, wrap=True)
    x = ax.get_lines()[0].get_xdata()
    finite = x[np.isfinite(x)]
    assert np.all(finite > -np.pi) and np.all(finite <= np.pi)
    # from -2 rad to 8 rad the path crosses the seam once (at pi; 3 pi = 9.4 rad is not reached)
    assert int(np.isnan(x).sum()) == 1
    np.testing.assert_allclose(finite, np.angle(np.exp(1j * spin[:, 0])), atol=1e-12)
    ax2 = pl.plot_phase_portrait(spin)                                    # not wrapped: drawn as given
    np.testing.assert_array_equal(ax2.get_lines()[0].get_xdata(), spin[:, 0])


def test_plot_bode_returns_controlplot_with_unit_labels():
    systems = [fr.admittance(1.0, 0.4, 4.0), fr.admittance(1.0, 2.0, 4.0, name="Y_damped")]
    cplt = pl.plot_bode(systems, np.logspace(-1, 2, 50), units="m/N")
    assert isinstance(cplt, ct.ControlPlot)
    assert cplt.axes.shape == (2, 1)
    assert cplt.axes[0, 0].get_ylabel() == "Magnitude (dB re 1 m/N)"
    assert cplt.axes[1, 0].get_ylabel() == "Phase (deg)"
    assert cplt.axes[1, 0].get_xlabel() == "Frequency (rad/s)"
    assert len(cplt.lines[0, 0]) == 2
    # the plotted magnitude is 20 log10 |Y| on the given grid
    x, y = cplt.lines[0, 0][0].get_data()
    np.testing.assert_allclose(y, 20 * np.log10(np.abs(fr.phasor(systems[0], x))), rtol=1e-9)
    # and the phase that of Y(j omega), in degrees
    xp, yp = cplt.lines[1, 0][1].get_data()
    np.testing.assert_allclose(yp, np.degrees(np.angle(fr.phasor(systems[1], xp))), atol=1e-9)


def test_plot_bode_port_impedances_labels_and_legend():
    cplt = pl.plot_bode([fr.controller_port_impedance("pd", 2.0, 1e4, 50.0),
                         fr.controller_port_impedance("impedance", 2.0, 200.0, 30.0)],
                        np.logspace(-1, 3, 40), units="N s/m", label=["PD", "impedance"])
    assert cplt.axes[0, 0].get_ylabel() == "Magnitude (dB re 1 N s/m)"
    assert [ln.get_label() for ln in cplt.lines[0, 0]] == ["PD", "impedance"]


def test_plot_bode_into_given_axes_and_errors():
    fig, axs = plt.subplots(2, 1)
    cplt = pl.plot_bode(fr.impedance(1, 1, 1), ax=axs, dB=False)
    assert cplt.figure is fig and cplt.axes[0, 0] is axs[0]
    assert axs[0].get_ylabel() == "Magnitude" and axs[1].get_xlabel() == "Frequency (rad/s)"
    with pytest.raises(ParameterError, match="omega"):
        pl.plot_bode(fr.impedance(1, 1, 1), omega=[-1.0, 1.0])
    with pytest.raises(ParameterError, match="systems"):
        pl.plot_bode(["Y"])
    with pytest.raises(ParameterError, match="at least one system"):
        pl.plot_bode([])
