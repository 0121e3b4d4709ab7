"""Test-only lesson 98: three tiny exercises on a mass-spring-damper (imported as
``impedlib.grading.lessons.lesson98`` through the finder in ``site/sitecustomize.py``).

Closed forms: spring force F = -k x (N); damping ratio zeta = b / (2 sqrt(k m)); natural frequency
omega_n = sqrt(k / m) (rad/s).
"""

import math

import numpy as np

from impedlib.grading import Case, Compare, Exercise, Mistake, scaled

EXERCISES = [
    Exercise(
        id="98.1", title="spring force", points=2, answer_name="spring_force", kind="function",
        cases=[Case("k = 100 N/m, x = 0.01 m", args=(100.0, 0.01), description="a small stretch"),
               Case("k = 50 N/m, x = -0.2 m", args=(50.0, -0.2), description="a compression"),
               Case("k = 10 N/m, x = [0.1, -0.3] m", args=(10.0, np.array([0.1, -0.3])),
                    description="a vector of displacements")],
        reference=lambda k, x: -k * np.asarray(x) if np.ndim(x) else -k * x,
        compare=Compare(rtol=1e-9, atol=1e-12, units="N"),
        mistakes=[Mistake("sign", hint="The spring pulls back toward rest: F = -k x, not k x.",
                          wrong=lambda k, x: k * np.asarray(x) if np.ndim(x) else k * x)],
    ),
    Exercise(
        id="98.2", title="damping ratio", points=1, answer_name="zeta", kind="value",
        reference=lambda: 2.0 / (2.0 * math.sqrt(4.0 * 1.0)),
        compare=Compare(rtol=1e-6),
        mistakes=[Mistake("missing factor 2", hint="zeta = b / (2 sqrt(k m)): do not forget the 2.",
                          wrong=lambda: 2.0 / math.sqrt(4.0 * 1.0))],
    ),
    Exercise(
        id="98.3", title="natural frequency", points=1, answer_name="natural_frequency", kind="function",
        cases=[Case("m = 1 kg, k = 4 N/m", args=(1.0, 4.0)), Case("m = 2 kg, k = 50 N/m", args=(2.0, 50.0))],
        reference=lambda m, k: math.sqrt(k / m),
        compare=Compare(rtol=1e-6, units="rad/s"),
        mistakes=[Mistake("hertz", hint="omega_n is in rad/s; you returned Hz (divided by 2 pi).",
                          predicate=scaled(1 / (2 * math.pi)))],
    ),
]
