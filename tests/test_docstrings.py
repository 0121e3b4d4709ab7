"""The public API's docstrings follow numpydoc: every parameter documented, and paired functions point to
each other under "See Also".

The public API is every name ``impedlib`` exports at the top level and every name in the ``__all__`` of
the science subpackages (``impedlib.plants``, ``impedlib.controllers``, ``impedlib.environments``,
``impedlib.references``, ``impedlib.simulation``, ``impedlib.frequency``, ``impedlib.plotting``,
``impedlib.energy``) and of ``impedlib.grading``, with the public methods of each class. numpydoc's own
validator reads each docstring; the checks kept here are those a reader depends on: a docstring exists
(GL08), every parameter of the signature is documented (PR01), none is documented without a type (PR04) or
without a description (PR07), and no documented parameter is missing from the signature (PR02).
"""

from __future__ import annotations

import importlib
import inspect

import pytest

numpydoc_validate = pytest.importorskip("numpydoc.validate")
docscrape = pytest.importorskip("numpydoc.docscrape")

import impedlib  # noqa: E402

CHECKED_CODES = ("GL08", "PR01", "PR02", "PR04", "PR07")
MODULES_WITH_ALL = ("impedlib.plants", "impedlib.controllers", "impedlib.environments", "impedlib.references",
                    "impedlib.simulation", "impedlib.frequency", "impedlib.plotting", "impedlib.energy",
                    "impedlib.grading")

#: pairs a reader goes between; each side's "See Also" names the other
PAIRS = [
    ("impedlib.frequency.impedance", "impedlib.frequency.admittance"),
    ("impedlib.frequency.mechanical_to_electrical", "impedlib.frequency.electrical_to_mechanical"),
    ("impedlib.frequency.is_positive_real", "impedlib.frequency.coupled_stability"),
    ("impedlib.frequency.virtual_wall_is_passive", "impedlib.frequency.virtual_wall_max_stiffness"),
    ("impedlib.grading.collect", "impedlib.grading.judge"),
    ("impedlib.grading.check", "impedlib.grading.judge"),
    ("impedlib.PlanarArm.forward_dynamics", "impedlib.PlanarArm.inverse_dynamics"),
    ("impedlib.PlanarArm.end_effector", "impedlib.PlanarArm.jacobian"),
    ("impedlib.PlanarArm.mass_matrix", "impedlib.PlanarArm.coriolis_matrix"),
    ("impedlib.lyapunov_function", "impedlib.lyapunov_check"),
    ("impedlib.simulate", "impedlib.Trajectory"),
]


def _add(found: dict[str, object], dotted: str, obj: object) -> None:
    """Record ``obj`` under ``dotted`` (unless found under another name) and, for a class, each public
    method it defines itself."""
    if any(seen is obj for seen in found.values()):
        return
    found[dotted] = obj
    if inspect.isclass(obj):
        for attr, member in vars(obj).items():
            if attr.startswith("_") or not (inspect.isfunction(member) or isinstance(member, (classmethod,
                                                                                                staticmethod))):
                continue
            found.setdefault(f"{dotted}.{attr}", getattr(obj, attr))


def _is_exception(obj) -> bool:
    # exceptions: a one-line docstring is their documentation
    return isinstance(obj, type) and issubclass(obj, BaseException)


def _public_objects() -> dict[str, object]:
    found: dict[str, object] = {}
    for name in impedlib.__all__:
        obj = getattr(impedlib, name)
        if name.startswith("__") or _is_exception(obj):
            continue
        _add(found, f"impedlib.{name}", obj)
    for module_name in MODULES_WITH_ALL:
        module = importlib.import_module(module_name)
        for name in getattr(module, "__all__", []):
            obj = getattr(module, name)
            if callable(obj) and not _is_exception(obj):
                _add(found, f"{module_name}.{name}", obj)
    return found


PUBLIC = _public_objects()


def _resolve(dotted: str):
    module_name, _, rest = dotted.partition(".")
    obj = importlib.import_module(module_name)
    parts = rest.split(".")
    for i, part in enumerate(parts):
        try:
            obj = getattr(obj, part)
        except AttributeError:
            obj = importlib.import_module(".".join([module_name, *parts[: i + 1]]))
    return obj


def test_the_public_api_is_not_empty():
    assert len(PUBLIC) > 60, sorted(PUBLIC)


@pytest.mark.parametrize("name", sorted(PUBLIC))
def test_parameters_are_documented(name):
    obj = PUBLIC[name]
    result = numpydoc_validate.validate(docscrape.get_doc_object(obj))
    errors = [f"{code}: {msg}" for code, msg in result["errors"] if code in CHECKED_CODES]
    assert not errors, f"{name}: " + "; ".join(errors)


def _see_also(obj) -> set[str]:
    doc = docscrape.get_doc_object(obj)
    names = set()
    for entries, _desc in doc["See Also"]:
        for entry, _role in entries:
            names.add(entry.split(".")[-1])
    return names


@pytest.mark.parametrize("left, right", PAIRS, ids=[f"{a.split('.')[-1]}-{b.split('.')[-1]}" for a, b in PAIRS])
def test_paired_functions_point_to_each_other(left, right):
    a, b = _resolve(left), _resolve(right)
    short_a, short_b = left.split(".")[-1], right.split(".")[-1]
    assert short_b in _see_also(a), f"{left}'s See Also does not name {short_b}"
    assert short_a in _see_also(b), f"{right}'s See Also does not name {short_a}"


def test_the_validator_flags_an_undocumented_parameter():
    def f(x, y):
        """Add.

        Parameters
        ----------
        x : float
            First.
        """
        return x + y

    result = numpydoc_validate.validate(docscrape.get_doc_object(f))
    assert any(code == "PR01" for code, _ in result["errors"])


def test_the_validator_flags_a_parameter_without_type_or_description():
    def f(x, y):
        """Add.

        Parameters
        ----------
        x
            First.
        y : float
        """
        return x + y

    codes = {code for code, _ in numpydoc_validate.validate(docscrape.get_doc_object(f))["errors"]}
    assert {"PR04", "PR07"} <= codes & set(CHECKED_CODES)
