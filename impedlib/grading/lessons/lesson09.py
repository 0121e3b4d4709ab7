"""Exercise specs of lesson 09: impedance control of an n-link arm (joint and task space).

Conventions (docs/conventions.md): planar arm in the vertical x-y plane, gravity along -y, joint 1 from +x,
relative joint angles; ``x = f(q)`` is the tip position, ``x' = J q'``, ``tau = J^T F``. The arms in the
cases have no joint friction. References are built from :class:`impedlib.dynamics.PlanarArm`'s model
functions (gravity, Jacobian, mass matrix). Cases with n = 2 come first (the wrong laws still run there
and are recognised); a 3-link arm (J is 2 x 3) follows, where shapes expose a transposed Jacobian.
"""

from __future__ import annotations

import numpy as np

from ..compare import Compare, negated
from ..model import Case, Exercise, Mistake

__all__ = ["EXERCISES"]


def _spd(rng, lo, hi, d=2):
    a = rng.normal(size=(d, d))
    qmat, _ = np.linalg.qr(a)
    return qmat @ np.diag(rng.uniform(lo, hi, size=d)) @ qmat.T


def _arms():
    from ...dynamics import PlanarArm

    arm2a = PlanarArm.uniform_rods(2, mass=1.0, length=0.5)
    arm2b = PlanarArm(masses=[2.0, 0.8], lengths=[0.6, 0.4], com=[0.3, 0.15], inertias=[0.06, 0.012])
    arm3 = PlanarArm.uniform_rods(3, mass=0.8, length=0.4)
    return arm2a, arm2b, arm3


def _configs():
    return [np.array([0.4, 1.2]), np.array([-0.7, 2.0]), np.array([0.3, 0.6, -0.9])]


# --------------------------------------------------------------------------------------------- 09.2
def _stiffness_torque(arm, q, qd, x_d, K, D):
    J = arm.jacobian(q)
    x = arm.end_effector(q)
    F = -(K @ (x - x_d)) - D @ (J @ qd)
    return arm.gravity(q) + J.T @ F


def _ex1_cases(rng) -> list[Case]:
    arm2a, arm2b, arm3 = _arms()
    qa, qb, q3 = _configs()
    K1 = np.array([[400.0, 100.0], [100.0, 200.0]])
    D1 = np.array([[30.0, 5.0], [5.0, 20.0]])
    specs = [
        ("2 uniform rods (1 kg, 0.5 m)", arm2a, qa, np.array([0.5, -0.3]), np.array([0.55, 0.75]), K1, D1),
        ("2 links (2 kg, 0.8 kg)", arm2b, qb, np.array([-0.4, 0.9]), None, np.diag([800.0, 300.0]),
         np.diag([40.0, 25.0])),
        ("3 uniform rods (0.8 kg, 0.4 m)", arm3, q3, np.array([0.2, -0.5, 0.8]), None, K1, D1),
    ]
    cases = []
    for i, (label, arm, q, qd, x_d, K, D) in enumerate(specs):
        if x_d is None:
            x_d = arm.end_effector(q) + np.array([0.05, -0.04])
        cases.append(Case(name=f"fixed #{i + 1}: {label}, q = {np.round(q, 3).tolist()} rad",
                          args=(arm, q, qd, x_d, K, D),
                          description=f"n = {arm.n}, target {np.round(x_d, 3).tolist()} m, moving joints"))
    for i in range(2):
        arm = arm2b if i == 0 else arm3
        q = rng.uniform(-1.5, 1.5, arm.n)
        q[1] = rng.choice([-1.0, 1.0]) * rng.uniform(0.4, 2.4)
        qd = rng.uniform(-1.0, 1.0, arm.n)
        x_d = arm.end_effector(q) + rng.uniform(-0.1, 0.1, 2)
        cases.append(Case(name=f"random #{i + 1}: n = {arm.n}, q = {np.round(q, 3).tolist()} rad",
                          args=(arm, q, qd, x_d, _spd(rng, 100.0, 1000.0), _spd(rng, 5.0, 50.0)),
                          description="seeded random configuration, velocity, target and gains"))
    return cases


def _validate_torque(got, case) -> str | None:
    n = case.args[0].n
    arr = np.asarray(got)
    if arr.shape != (n,):
        return f"return one torque per joint, shape ({n},) (N m); got shape {arr.shape}"
    return None


def _w_J_not_JT(arm, q, qd, x_d, K, D):
    J = arm.jacobian(q)
    F = -(K @ (arm.end_effector(q) - x_d)) - D @ (J @ qd)
    return arm.gravity(q) + J @ F


def _w_pinv_not_JT(arm, q, qd, x_d, K, D):
    J = arm.jacobian(q)
    F = -(K @ (arm.end_effector(q) - x_d)) - D @ (J @ qd)
    return arm.gravity(q) + np.linalg.pinv(J) @ F


def _w_no_gravity(arm, q, qd, x_d, K, D):
    return _stiffness_torque(arm, q, qd, x_d, K, D) - arm.gravity(q)


def _w_sign_error(arm, q, qd, x_d, K, D):
    J = arm.jacobian(q)
    F = -(K @ (x_d - arm.end_effector(q))) - D @ (J @ qd)
    return arm.gravity(q) + J.T @ F


def _w_joint_gains(arm, q, qd, x_d, K, D):
    return arm.gravity(q) - K @ (arm.end_effector(q) - x_d) - D @ qd


def _w_joint_damping(arm, q, qd, x_d, K, D):
    J = arm.jacobian(q)
    return arm.gravity(q) - J.T @ (K @ (arm.end_effector(q) - x_d)) - D @ qd


def _w_damping_sign(arm, q, qd, x_d, K, D):
    J = arm.jacobian(q)
    F = -(K @ (arm.end_effector(q) - x_d)) + D @ (J @ qd)
    return arm.gravity(q) + J.T @ F


def _w_gravity_sign(arm, q, qd, x_d, K, D):
    return _stiffness_torque(arm, q, qd, x_d, K, D) - 2.0 * arm.gravity(q)


EX1 = Exercise(
    id="09.2",
    title="Cartesian stiffness torque for a constant target",
    points=3,
    answer_name="cartesian_stiffness_torque",
    kind="function",
    cases=_ex1_cases,
    reference=_stiffness_torque,
    validate=_validate_torque,
    compare=Compare(rtol=1e-6, atol=1e-9, units="N m"),
    mistakes=[
        Mistake(name="J instead of J^T",
                hint="A task-space force F maps to joint torques through the TRANSPOSED Jacobian, "
                     "tau = J^T F (power: F . x' = F . J q' = (J^T F) . q'). J F only has the right shape "
                     "for n = 2, and is still wrong there.",
                wrong=_w_J_not_JT),
        Mistake(name="inverse Jacobian instead of J^T",
                hint="J^-1 (or pinv(J)) maps tip VELOCITIES back to joint velocities; FORCES map to "
                     "torques with the transpose (section 3: the power F . x' equals tau . q').",
                wrong=_w_pinv_not_JT),
        Mistake(name="missing gravity term",
                hint="Add g(q) (arm.gravity(q)): without it the arm sags until the Cartesian spring holds "
                     "its weight, and the tip settles below the target.",
                wrong=_w_no_gravity),
        Mistake(name="sign of the position error",
                hint="x~ = x - x_d (tip minus target); the spring force is -K x~, pulling the tip back to "
                     "the target.",
                wrong=_w_sign_error),
        Mistake(name="task gains used as joint gains",
                hint="K and D act in task space (N/m, N s/m): compute the task force F = -K x~ - D x' with "
                     "x' = J q', then map it with J^T. Applying K to the task error directly as a joint "
                     "torque mixes units and directions.",
                wrong=_w_joint_gains),
        Mistake(name="joint-space damping",
                hint="D is a task-space damping: damp the tip velocity x' = J q' and map with J^T "
                     "(-J^T D J q'), not the joint velocities directly.",
                wrong=_w_joint_damping),
        Mistake(name="sign of the damping",
                hint="A damper resists motion: its force on the tip opposes the tip velocity x' = J q'. "
                     "Your damping term has the sign that feeds energy in.",
                wrong=_w_damping_sign),
        Mistake(name="sign of gravity compensation",
                hint="arm.gravity(q) is the torque that HOLDS the arm still; add it (+g), do not subtract it.",
                wrong=_w_gravity_sign),
    ],
    hint="Build it in two steps (section 4): first the task-space force of a spring and damper at the "
         "tip (position error x - x_d, tip velocity x' = J q'), then map that force to joint torques "
         "(section 3) and add the gravity compensation. Check the shape: one torque per joint.",
)


# --------------------------------------------------------------------------------------------- 09.1
def _task_inertia(M, J):
    return np.linalg.inv(J @ np.linalg.solve(M, J.T))


def _mj_cases(rng) -> list[Case]:
    arm2a, arm2b, arm3 = _arms()
    qa, qb, q3 = _configs()
    cases = []
    for i, (label, arm, q) in enumerate([("2 uniform rods", arm2a, qa), ("2 links (2 kg, 0.8 kg)", arm2b, qb),
                                         ("3 uniform rods", arm3, q3)]):
        cases.append(Case(name=f"fixed #{i + 1}: {label} at q = {np.round(q, 3).tolist()} rad",
                          args=(arm.mass_matrix(q), arm.jacobian(q)),
                          description=f"M ({arm.n} x {arm.n}) and J (2 x {arm.n}) of a real arm"))
    for i, arm in enumerate((arm2b, arm3)):
        q = rng.uniform(-1.5, 1.5, arm.n)
        q[1] = rng.choice([-1.0, 1.0]) * rng.uniform(0.4, 2.4)
        cases.append(Case(name=f"random #{i + 1}: n = {arm.n}, q = {np.round(q, 3).tolist()} rad",
                          args=(arm.mass_matrix(q), arm.jacobian(q)),
                          description="seeded random configuration"))
    return cases


def _validate_2x2(got, case) -> str | None:
    arr = np.asarray(got)
    if arr.shape != (2, 2):
        return f"return a (2, 2) matrix; got shape {arr.shape}"
    return None


def _w_no_outer_inverse(M, J):
    return J @ np.linalg.solve(M, J.T)


def _w_transposed(M, J):
    return np.linalg.inv(J.T @ np.linalg.solve(M, J))


def _w_M_not_Minv(M, J):
    return np.linalg.inv(J @ M @ J.T)


def _w_pinv(M, J):
    Jp = np.linalg.pinv(J)
    return Jp.T @ M @ Jp


EX2 = Exercise(
    id="09.1",
    title="Task-space inertia Lambda = (J M^-1 J^T)^-1",
    points=2,
    answer_name="task_space_inertia",
    kind="function",
    cases=_mj_cases,
    reference=_task_inertia,
    validate=_validate_2x2,
    compare=Compare(rtol=1e-6, atol=1e-9, units="kg"),
    mistakes=[
        Mistake(name="forgetting the inverse",
                hint="J M^-1 J^T is the task-space MOBILITY (inverse inertia, 1/kg); Lambda is its inverse.",
                wrong=_w_no_outer_inverse),
        Mistake(name="J^T M^-1 J instead of J M^-1 J^T",
                hint="The product must be 2 x 2 for a 2-D task: J (2 x n) M^-1 (n x n) J^T (n x 2). You "
                     "transposed the Jacobians.",
                wrong=_w_transposed),
        Mistake(name="M instead of M^-1 inside",
                hint="Lambda = (J M^-1 J^T)^-1: the mass matrix is inverted inside the product, and the "
                     "product inverted again. (J M J^T)^-1 is not the same.",
                wrong=_w_M_not_Minv),
        Mistake(name="pseudo-inverse congruence for a redundant arm",
                hint="J^-T M J^-1 equals (J M^-1 J^T)^-1 only for a square, invertible J. For a redundant "
                     "arm (n > 2) use the definition (J M^-1 J^T)^-1; the pseudo-inverse gives another "
                     "matrix.",
                wrong=_w_pinv),
    ],
    hint="Follow the definition of section 3 factor by factor and check the shapes: the task-space "
         "inertia of a 2-D task is 2 x 2 whatever n is. Only the definition works for a redundant arm.",
)


# --------------------------------------------------------------------------------------------- 09.3
def _joint_stiffness(J, K):
    return J.T @ K @ J


def _js_cases(rng) -> list[Case]:
    arm2a, arm2b, arm3 = _arms()
    qa, qb, q3 = _configs()
    K1 = np.array([[400.0, 100.0], [100.0, 200.0]])
    cases = [
        Case(name=f"fixed #1: 2 uniform rods at q = {qa.tolist()} rad, full K", args=(arm2a.jacobian(qa), K1),
             description="square, non-symmetric J"),
        Case(name=f"fixed #2: 2 links at q = {qb.tolist()} rad, diagonal K",
             args=(arm2b.jacobian(qb), np.diag([1000.0, 250.0])), description="square, non-symmetric J"),
        Case(name=f"fixed #3: 3 uniform rods at q = {q3.tolist()} rad", args=(arm3.jacobian(q3), K1),
             description="J is 2 x 3: the joint stiffness is 3 x 3"),
    ]
    for i, arm in enumerate((arm2b, arm3)):
        q = rng.uniform(-1.5, 1.5, arm.n)
        cases.append(Case(name=f"random #{i + 1}: n = {arm.n}, q = {np.round(q, 3).tolist()} rad",
                          args=(arm.jacobian(q), _spd(rng, 100.0, 2000.0)),
                          description="seeded random configuration and stiffness"))
    return cases


def _validate_joint_square(got, case) -> str | None:
    n = case.args[0].shape[1]
    arr = np.asarray(got)
    if arr.shape != (n, n):
        return f"return the ({n}, {n}) joint stiffness (N m/rad); got shape {arr.shape}"
    return None


def _w_JKJT(J, K):
    return J @ K @ J.T


def _w_K_inverse(J, K):
    return J.T @ np.linalg.inv(K) @ J


def _w_elementwise(J, K):
    return J.T @ np.diag(np.diag(K)) @ J


EX3 = Exercise(
    id="09.3",
    title="Equivalent joint stiffness of a Cartesian spring",
    points=1,
    answer_name="joint_stiffness",
    kind="function",
    cases=_js_cases,
    reference=_joint_stiffness,
    validate=_validate_joint_square,
    compare=Compare(rtol=1e-6, atol=1e-9, units="N m/rad"),
    mistakes=[
        Mistake(name="sign of the stiffness",
                hint="A stiffness matrix is positive semidefinite: the spring answers dF = -K dx and the "
                     "joints feel tau = -K_q dq, so the minus sign belongs to the force law, not to K_q.",
                predicate=negated()),
        Mistake(name="J K J^T instead of J^T K J",
                hint="A small joint motion dq moves the tip by dx = J dq; the spring pushes with F = -K dx, "
                     "which the joints feel as J^T F (section 5). K_q must be n x n.",
                wrong=_w_JKJT),
        Mistake(name="compliance instead of stiffness",
                hint="Use the stiffness K itself, not its inverse (the compliance, m/N).",
                wrong=_w_K_inverse),
        Mistake(name="off-diagonal stiffness dropped",
                hint="Keep the whole matrix K; its off-diagonal terms couple the x and y directions.",
                wrong=_w_elementwise),
    ],
    hint="Follow a small joint motion through the chain of section 5: joint motion -> tip motion -> "
         "spring force -> joint torque, and check the shape (n, n).",
)

EXERCISES = [EX1, EX2, EX3]
