"""Grading: exercise specs, ``check`` for students, and the engine the batch grader uses.

In a lesson notebook::

    from impedlib.grading import check
    check("02.1", pd_gravity_torque)   # prints "02.1 passed: 2/2 points (...)" or raises CheckFailed

The package is layered without cycles: :mod:`.compare` (comparison, formatting, answer coercion) <-
:mod:`.model` (Case, Mistake, Exercise, CaseOutcome, Result) <- :mod:`.registry` (lesson discovery,
``get_exercise``) <- :mod:`.engine` (``collect``, ``judge``, ``check``). The collector that runs in a
grading kernel (:mod:`._collect`) and the ``extract`` functions (:mod:`.extractors`) import no spec.
``collect(id, answer)`` runs the answer on the exercise's cases in the student's kernel and returns
JSON-able outputs; ``judge(id, collected)`` compares them with the reference in a trusted process and
returns a :class:`Result`; ``check`` is both at once. Specs live in ``impedlib.grading.lessons.lessonNN``
(``EXERCISES``); see ``docs/grading_api.md``. Importing this package needs no lesson spec, so it works in a
grading kernel whose ``lessons/`` folder is masked.

Examples
--------
>>> from impedlib.grading import Exercise, Case, check
>>> ex = Exercise(id="99.1", title="triple", points=1, answer_name="triple", kind="function",
...               cases=[Case("x = 2", args=(2.0,))], reference=lambda x: 3 * x)
>>> _ = check(ex, lambda x: x * 3)
99.1 passed: 1/1 points (triple)
"""

from __future__ import annotations

from . import registry
from ._encode import decode, encode
from .compare import (
    Compare,
    SpecError,
    as_pair,
    as_scalar,
    as_vector,
    format_pair,
    format_value,
    negated,
    scaled,
    transposed,
)
from .engine import CheckFailed, check, collect, judge
from .model import Case, CaseOutcome, Exercise, Mistake, Result
from .registry import (
    UnknownExerciseError,
    all_lessons,
    get_exercise,
    lesson_exercises,
    register_lesson,
    unregister_lesson,
)

__all__ = [
    "check",
    "collect",
    "judge",
    "get_exercise",
    "lesson_exercises",
    "all_lessons",
    "register_lesson",
    "unregister_lesson",
    "Result",
    "CaseOutcome",
    "Exercise",
    "Case",
    "Mistake",
    "Compare",
    "SpecError",
    "UnknownExerciseError",
    "CheckFailed",
    "scaled",
    "negated",
    "transposed",
    "as_scalar",
    "as_vector",
    "as_pair",
    "format_value",
    "format_pair",
    "encode",
    "decode",
    "registry",
]
