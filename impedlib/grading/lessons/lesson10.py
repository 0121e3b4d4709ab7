"""Exercise specs of lesson 10: passivity, coupled stability and the sampled virtual wall.

The robot port of exercises 10.1 and 10.2 is a mass m under the impedance law -(B v + K x) whose force
reaches the mass through a first-order actuator lag 1/(tau s + 1). Its velocity-form impedance is
Z(s) = m s + (B s + K) / (s (tau s + 1)) (N s/m), and Re Z(j omega) = (B - K tau)/(1 + omega^2 tau^2).
References use :mod:`impedlib.frequency` (interaction_port, coupled_stability, virtual_wall_max_stiffness).
"""

from __future__ import annotations

import itertools

import numpy as np

from ..compare import Compare, scaled
from ..model import Case, Exercise, Mistake

__all__ = ["EXERCISES"]


def _port(m, K, B, tau):
    from ...frequency import interaction_port

    return interaction_port(m, K=K, B=B, tau_a=tau)


def _z_direct(m, K, B, tau, s):
    return m * s + (B * s + K) / (s * (tau * s + 1.0))


# --------------------------------------------------------------------------------------------- 10.1
def _min_real_part(m, K, B, tau, omega):
    Z = _port(m, K, B, tau)
    values = np.atleast_1d(np.squeeze(np.asarray(Z(1j * np.asarray(omega, dtype=float)))))
    return float(values.real.min())


def _ex1_cases(rng) -> list[Case]:
    w1 = np.logspace(-1, 3, 200)
    w2 = np.logspace(0, 2, 50)
    fixed = [
        (2.0, 200.0, 30.0, 0.05, w1, "passive: B > K tau"),
        (2.0, 2000.0, 30.0, 0.05, w1, "not passive: B < K tau"),
        (1.0, 500.0, 20.0, 0.01, w2, "a shorter lag, another grid"),
    ]
    cases = [Case(name=f"m = {m:g} kg, K = {K:g} N/m, B = {B:g} N s/m, tau = {tau * 1e3:g} ms, "
                       f"{len(w)} frequencies {w[0]:g}..{w[-1]:g} rad/s", args=(m, K, B, tau, w),
                  description=d) for m, K, B, tau, w, d in fixed]
    for i in range(2):
        m = float(rng.uniform(0.5, 5.0))
        K = float(10 ** rng.uniform(2, 3.5))
        B = float(rng.uniform(5.0, 60.0))
        tau = float(rng.uniform(0.002, 0.08))
        w = np.logspace(-1, 3, 120)
        cases.append(Case(name=f"random #{i + 1}: m = {m:.3g} kg, K = {K:.4g} N/m, B = {B:.3g} N s/m, "
                               f"tau = {tau * 1e3:.3g} ms", args=(m, K, B, tau, w),
                          description="seeded random parameters, 120 frequencies 0.1..1000 rad/s"))
    return cases


def _w_position_form(m, K, B, tau, omega):
    s = 1j * np.asarray(omega, dtype=float)
    return float((s * _z_direct(m, K, B, tau, s)).real.min())


def _w_magnitude(m, K, B, tau, omega):
    s = 1j * np.asarray(omega, dtype=float)
    return float(np.abs(_z_direct(m, K, B, tau, s)).min())


def _w_hz(m, K, B, tau, omega):
    s = 2j * np.pi * np.asarray(omega, dtype=float)
    return float(_z_direct(m, K, B, tau, s).real.min())


def _w_no_lag(m, K, B, tau, omega):
    s = 1j * np.asarray(omega, dtype=float)
    return float(_z_direct(m, K, B, 0.0, s).real.min())


def _w_max(m, K, B, tau, omega):
    s = 1j * np.asarray(omega, dtype=float)
    return float(_z_direct(m, K, B, tau, s).real.max())


EX1 = Exercise(
    id="10.1",
    title="Smallest real part of the port impedance on a frequency grid",
    points=2,
    answer_name="min_real_part",
    kind="function",
    cases=_ex1_cases,
    reference=_min_real_part,
    compare=Compare(rtol=1e-6, atol=1e-9, units="N s/m"),
    mistakes=[
        Mistake(name="position form used",
                hint="Passivity is a property of the velocity form Z = F/V. You evaluated F/X = s Z, whose "
                     "real part has nothing to do with dissipated power (its phase reaches 180 deg).",
                wrong=_w_position_form),
        Mistake(name="|Z| instead of Re Z",
                hint="The power a port absorbs at frequency omega is proportional to Re Z(j omega), not to "
                     "|Z(j omega)|. A magnitude is never negative, so it cannot reveal a non-passive port.",
                wrong=_w_magnitude),
        Mistake(name="Hz for rad/s",
                hint="omega is in rad/s: evaluate Z at s = 1j*omega, not at s = 2j*pi*omega.",
                wrong=_w_hz),
        Mistake(name="actuator lag ignored",
                hint="The controller's force reaches the mass through the lag 1/(tau s + 1) (section 3). "
                     "Without the lag Re Z = B everywhere.",
                wrong=_w_no_lag),
        Mistake(name="maximum instead of minimum",
                hint="Passivity needs Re Z(j omega) >= 0 at EVERY frequency: return the smallest value.",
                wrong=_w_max),
    ],
    hint="Evaluate the port impedance of section 3 at s = j omega for every frequency of the grid (complex "
         "numbers, or a python-control transfer function called at 1j*omega), then reduce the real parts "
         "to one number (N s/m).",
)


# --------------------------------------------------------------------------------------------- 10.3
def _max_wall_stiffness(b, B, T):
    from ...frequency import virtual_wall_max_stiffness

    return float(virtual_wall_max_stiffness(B=B, T=T, b=b))


def _ex2_cases(rng) -> list[Case]:
    fixed = [(2.0, 0.5, 1e-3, "positive virtual damping"), (1.0, -0.3, 1e-3, "negative virtual damping"),
             (5.0, 1.0, 5e-4, "a faster sampling rate (2 kHz)"),
             (0.5, 0.8, 1e-3, "|B| > b: no stiffness is passive")]
    cases = [Case(name=f"b = {b:g} N s/m, B = {B:g} N s/m, T = {T * 1e3:g} ms", args=(b, B, T), description=d)
             for b, B, T, d in fixed]
    for i in range(2):
        b = float(rng.uniform(0.5, 10.0))
        B = float(rng.uniform(-0.8, 0.8) * b)
        T = float(rng.choice([2e-4, 5e-4, 1e-3, 2e-3]))
        cases.append(Case(name=f"random #{i + 1}: b = {b:.3g} N s/m, B = {B:.3g} N s/m, T = {T * 1e3:g} ms",
                          args=(b, B, T), description="seeded random parameters"))
    return cases


def _w_no_two(b, B, T):
    return max(0.0, (b - abs(B)) / T)


def _w_ignore_B(b, B, T):
    return 2.0 * b / T


def _w_signed_B(b, B, T):
    return max(0.0, 2.0 * (b - B) / T)


def _w_no_clamp(b, B, T):
    return 2.0 * (b - abs(B)) / T


def _w_B_added(b, B, T):
    return 2.0 * (b + abs(B)) / T


EX2 = Exercise(
    id="10.3",
    title="Largest passive stiffness of a sampled virtual wall",
    points=2,
    answer_name="max_wall_stiffness",
    kind="function",
    cases=_ex2_cases,
    reference=_max_wall_stiffness,
    compare=Compare(rtol=1e-6, atol=1e-9, units="N/m"),
    mistakes=[
        Mistake(name="missing factor 2",
                hint="Solve Colgate & Schenkel's condition b > K T/2 + |B| for K carefully: dividing by "
                     "T/2 puts a factor 2 in the answer.",
                wrong=_w_no_two),
        Mistake(name="T in ms",
                hint="T is the sampling period in seconds (1 kHz: T = 0.001 s). Using milliseconds makes "
                     "K_max 1000 times too small.",
                predicate=scaled(1e-3)),
        Mistake(name="ignoring B",
                hint="The wall's virtual damper B (in either sign) uses up part of the device damping b: "
                     "K_max = 2 (b - |B|)/T.",
                wrong=_w_ignore_B),
        Mistake(name="B instead of |B|",
                hint="A negative virtual damping does not help: the condition uses |B|, so "
                     "K_max = 2 (b - |B|)/T.",
                wrong=_w_signed_B),
        Mistake(name="negative stiffness returned",
                hint="When b <= |B| no positive stiffness is passive: return 0, not a negative number.",
                wrong=_w_no_clamp),
        Mistake(name="|B| added",
                hint="The virtual damper does not add to the physical one here: the condition is "
                     "b > K T/2 + |B|, so |B| is subtracted from b.",
                wrong=_w_B_added),
    ],
    hint="Solve the passivity condition of section 5 (Colgate & Schenkel 1997) for the stiffness K, and "
         "treat the case where no positive K satisfies it as the exercise says.",
)


# --------------------------------------------------------------------------------------------- 10.2
def _coupled_poles(m, K, B, tau, k_e):
    from ...frequency import coupled_stability

    poles = coupled_stability(_port(m, K, B, tau), (0.0, 0.0, k_e)).poles
    return np.asarray(poles, dtype=complex)


def _ex3_cases(rng) -> list[Case]:
    fixed = [(2.0, 200.0, 30.0, 0.05, 1e4, "passive port (B > K tau) against a stiff spring"),
             (2.0, 2000.0, 30.0, 0.05, 1e3, "non-passive port (B < K tau): a pole crosses into the right "
                                           "half-plane"),
             (1.0, 500.0, 20.0, 0.01, 100.0, "a soft environment")]
    cases = [Case(name=f"m = {m:g} kg, K = {K:g} N/m, B = {B:g} N s/m, tau = {tau * 1e3:g} ms, "
                       f"k_e = {k_e:g} N/m", args=(m, K, B, tau, k_e), description=d)
             for m, K, B, tau, k_e, d in fixed]
    for i in range(2):
        m = float(rng.uniform(0.5, 5.0))
        K = float(10 ** rng.uniform(2, 3.5))
        B = float(rng.uniform(5.0, 60.0))
        tau = float(rng.uniform(0.002, 0.05))
        k_e = float(10 ** rng.uniform(2, 5))
        cases.append(Case(name=f"random #{i + 1}: m = {m:.3g} kg, K = {K:.4g} N/m, B = {B:.3g} N s/m, "
                               f"tau = {tau * 1e3:.3g} ms, k_e = {k_e:.4g} N/m", args=(m, K, B, tau, k_e),
                          description="seeded random parameters"))
    return cases


def _compare_poles(expected, got, case) -> str | None:
    exp = np.atleast_1d(np.asarray(expected, dtype=complex))
    try:
        res = np.atleast_1d(np.asarray(got, dtype=complex))
    except (TypeError, ValueError):
        return "return the poles as an array of complex numbers (1/s)"
    if res.shape != exp.shape:
        return (f"expected {exp.size} poles (the coupled system is of order {exp.size}), got "
                f"{res.size}")
    scale = np.maximum(np.abs(exp), 1.0)
    best = min(np.max(np.abs(res[list(p)] - exp) / scale) for p in itertools.permutations(range(exp.size)))
    if best <= 1e-6:
        return None
    with np.printoptions(precision=4, suppress=True):
        return f"the poles differ: expected {np.sort_complex(exp)} 1/s, got {np.sort_complex(res)} 1/s"


def _roots(coeffs):
    return np.roots(coeffs).astype(complex)


def _w_sign(m, K, B, tau, k_e):
    return _roots([tau * m, m, B - tau * k_e, K - k_e])


def _w_no_lag(m, K, B, tau, k_e):
    return _roots([m, B, K + k_e])


def _w_no_env(m, K, B, tau, k_e):
    return _roots([tau * m, m, B, K])


def _w_ascending(m, K, B, tau, k_e):
    return _roots([K + k_e, B + tau * k_e, m, tau * m])


def _w_env_lagged(m, K, B, tau, k_e):
    # the environment's spring put behind the actuator lag, like the controller's
    return _roots([tau * m, m, B, K + k_e])


EX3 = Exercise(
    id="10.2",
    title="Closed-loop poles of the robot coupled to a spring",
    points=2,
    answer_name="coupled_poles",
    kind="function",
    cases=_ex3_cases,
    reference=_coupled_poles,
    compare=_compare_poles,
    mistakes=[
        Mistake(name="sign of f_int",
                hint="The spring pushes the robot back: f_int = -k_e x. It adds to the stiffness; you "
                     "subtracted it.",
                wrong=_w_sign),
        Mistake(name="actuator lag ignored",
                hint="With the lag the coupled system is of third order: multiply m s^2 + k_e by "
                     "(tau s + 1) before adding B s + K.",
                wrong=_w_no_lag),
        Mistake(name="environment ignored",
                hint="Couple the port to the spring (section 4): the spring's force acts on the mass, so "
                     "k_e must appear in the characteristic polynomial, not only the robot's terms.",
                wrong=_w_no_env),
        Mistake(name="np.roots coefficients in ascending order",
                hint="np.roots takes the coefficients from the HIGHEST power of s down to the constant; "
                     "you gave them from the constant up (that returns the reciprocals of the poles).",
                wrong=_w_ascending),
        Mistake(name="environment force lagged",
                hint="Only the controller's force passes through the actuator; the spring acts on the mass "
                     "directly, without the lag.",
                wrong=_w_env_lagged),
    ],
    hint="Write m s^2 X = (force of the lagged controller) + (force of the spring), clear the fraction and "
         "collect powers of s (section 4); np.roots wants the coefficients from the highest power down.",
)

EXERCISES = [EX1, EX2, EX3]
