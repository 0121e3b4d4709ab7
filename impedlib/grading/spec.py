"""The old home of the grading spec, kept so ``from impedlib.grading.spec import Exercise`` still works.

The spec now lives in :mod:`.compare` (comparison, formatting, answer coercion), :mod:`.model` (the
dataclasses) and :mod:`.engine` (collect, judge, check); import from :mod:`impedlib.grading` instead.
"""

from __future__ import annotations

from .compare import (  # noqa: F401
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
from .engine import check, collect, judge  # noqa: F401
from .model import Case, Exercise, Mistake, Result  # noqa: F401
