"""Library shortcuts: does an answer call the library function that the exercise asks the student to write?

An exercise lists such names in ``Exercise.shortcuts`` (``"PDGravity"``, ``"impedlib.energy.pd_gravity_lyapunov"``).
Two detectors share one matching rule, a name equal to a shortcut's last component (``PDGravity``,
``pd_gravity_lyapunov``), whether it is used directly, as an attribute (``impedlib.PDGravity``) or imported
(``from impedlib import PDGravity as P``):

- :func:`shortcuts_in_answer` inspects a live answer (its code object, nested functions, closures and the
  functions and objects its globals name). ``check`` uses it in the student's kernel and warns.
- :func:`shortcuts_in_source` reads source code with :mod:`ast` without running it. The grade uses it on
  the exercise cell, in the trusted process, and gives 0 points when it finds one.
- :func:`shortcuts_reachable` follows the answer's name through every cell that ran before the grade
  collected it (the answer typed in a new cell, a helper of the student's), also with :mod:`ast` only.

Examples
--------
>>> shortcuts_in_source("from impedlib import PDGravity as P\\ndef f(q):\\n    return P(1, 2)(0, q)",
...                     ("PDGravity",))
['PDGravity']
>>> shortcuts_in_source("def f(q):\\n    return 2 * q", ("PDGravity",))
[]
"""

from __future__ import annotations

import ast
import importlib
import inspect
import types
from collections.abc import Iterable
from typing import Any

__all__ = ["shortcuts_in_answer", "shortcuts_in_source", "shortcuts_reachable", "shortcut_feedback"]

_MAX_DEPTH = 6


def _last(name: str) -> str:
    return name.rsplit(".", 1)[-1]


def _resolve(name: str) -> Any:
    """The object a shortcut names (``PDGravity`` is looked up on :mod:`impedlib`), or None."""
    parts = name.split(".")
    if len(parts) == 1:
        parts = ["impedlib", parts[0]]
    for cut in range(len(parts) - 1, 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:cut]))
        except ImportError:
            continue
        try:
            for attr in parts[cut:]:
                obj = getattr(obj, attr)
        except AttributeError:
            return None
        return obj
    return None


def _code_names(code: types.CodeType) -> set[str]:
    names = set(code.co_names) | set(code.co_varnames) | set(code.co_freevars)
    for const in code.co_consts:
        if isinstance(const, types.CodeType):
            names |= _code_names(const)
    return names


def _functions_of(obj: Any) -> list[types.FunctionType]:
    """The Python functions behind a callable: itself, a bound method's function, a class's methods."""
    if isinstance(obj, types.MethodType):
        obj = obj.__func__
    if isinstance(obj, types.FunctionType):
        return [obj]
    if isinstance(obj, type):
        return [v for v in vars(obj).values() if isinstance(v, types.FunctionType)]
    call = inspect.getattr_static(type(obj), "__call__", None)
    return [call] if isinstance(call, types.FunctionType) else []


def shortcuts_in_answer(answer: Any, shortcuts: Iterable[str]) -> list[str]:
    """The shortcuts a live answer uses (in the order of ``shortcuts``).

    Looks at the answer's code, the code of nested functions, closure cells, and recursively at the
    user functions its globals name (a helper defined in another cell); a global bound to a shortcut's
    object under another name counts too.

    Parameters
    ----------
    answer : callable
        The student's function (anything else uses nothing).
    shortcuts : iterable of str
        ``Exercise.shortcuts``.

    Returns
    -------
    list of str

    Examples
    --------
    >>> from impedlib import PDGravity
    >>> def answer(q):
    ...     return PDGravity
    >>> shortcuts_in_answer(answer, ("PDGravity", "ComputedTorque"))
    ['PDGravity']
    """
    shortcuts = tuple(shortcuts)
    if not shortcuts:
        return []
    wanted = {_last(s): s for s in shortcuts}
    targets = {}
    for s in shortcuts:
        obj = _resolve(s)
        if obj is not None:
            targets[id(obj)] = s
    found: set[str] = set()
    seen: set[int] = set()
    todo = [(fn, 0) for fn in _functions_of(answer)]
    own_module = todo[0][0].__module__ if todo else None
    while todo:
        fn, depth = todo.pop()
        if id(fn) in seen or depth > _MAX_DEPTH:
            continue
        seen.add(id(fn))
        names = _code_names(fn.__code__)
        found |= {wanted[n] for n in names if n in wanted}
        values = [fn.__globals__.get(n) for n in names if n in fn.__globals__]
        values += [c.cell_contents for c in (fn.__closure__ or ()) if _has_contents(c)]
        for value in values:
            if id(value) in targets:
                found.add(targets[id(value)])
            for inner in _functions_of(value) if not isinstance(value, type) or \
                    getattr(value, "__module__", None) == own_module else []:
                if inner.__module__ == own_module:   # the student's helpers, not the library's insides
                    todo.append((inner, depth + 1))
    return [s for s in shortcuts if s in found]


def _has_contents(cell: types.CellType) -> bool:
    try:
        cell.cell_contents  # noqa: B018 - an empty cell raises
    except ValueError:
        return False
    return True


def shortcuts_in_source(source: str, shortcuts: Iterable[str]) -> list[str]:
    """The shortcuts a cell's source names, read with :mod:`ast` (nothing is run).

    A name, an attribute or an imported name equal to a shortcut's last component counts. IPython magics
    and shell lines (``%time``, ``!ls``) are blanked first; source that still does not parse is scanned
    for the bare words instead.

    Parameters
    ----------
    source : str
        Python source (one or more cells, joined).
    shortcuts : iterable of str
        ``Exercise.shortcuts``.

    Returns
    -------
    list of str

    Examples
    --------
    >>> shortcuts_in_source("import impedlib\\ntau = impedlib.PDGravity(1, 1)", ["PDGravity"])
    ['PDGravity']
    """
    shortcuts = tuple(shortcuts)
    if not shortcuts:
        return []
    wanted = {_last(s): s for s in shortcuts}
    lines = [("" if line.lstrip().startswith(("%", "!")) else line) for line in source.splitlines()]
    text = "\n".join(lines)
    found: set[str] = set()
    try:
        tree = ast.parse(text)
    except (SyntaxError, ValueError):
        words = set(text.replace(".", " ").replace("(", " ").split())
        found = {wanted[w] for w in words if w in wanted}
    else:
        for node in ast.walk(tree):
            if isinstance(node, ast.Name):
                name = node.id
            elif isinstance(node, ast.Attribute):
                name = node.attr
            elif isinstance(node, ast.alias):
                name = _last(node.name)
            else:
                continue
            if name in wanted:
                found.add(wanted[name])
    return [s for s in shortcuts if s in found]


def _parse(source: str) -> ast.Module | None:
    lines = [("" if line.lstrip().startswith(("%", "!")) else line) for line in source.splitlines()]
    try:
        return ast.parse("\n".join(lines))
    except (SyntaxError, ValueError):
        return None


def _definitions(sources: Iterable[str]) -> tuple[dict[str, list[ast.AST]], dict[str, str]]:
    """Top-level bindings of the cells, in order: name -> the nodes that bound it; alias -> imported name."""
    defs: dict[str, list[ast.AST]] = {}
    aliases: dict[str, str] = {}
    for source in sources:
        tree = _parse(source)
        if tree is None:
            continue
        for node in tree.body:
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                defs.setdefault(node.name, []).append(node)
            elif isinstance(node, (ast.Assign, ast.AnnAssign, ast.AugAssign)):
                targets = node.targets if isinstance(node, ast.Assign) else [node.target]
                for target in targets:
                    for name in ast.walk(target):
                        if isinstance(name, ast.Name):
                            defs.setdefault(name.id, []).append(node.value if node.value is not None else node)
            elif isinstance(node, (ast.Import, ast.ImportFrom)):
                for alias in node.names:
                    if alias.asname:
                        aliases[alias.asname] = _last(alias.name)
    return defs, aliases


def shortcuts_reachable(sources: Iterable[str], answer_name: str, shortcuts: Iterable[str]) -> list[str]:
    """The shortcuts the answer reaches through the cells that ran before it was collected (``ast`` only).

    Starts at every top-level binding of ``answer_name`` and follows each name it uses to that name's own
    top-level bindings (functions, classes, assignments) in ``sources``; a name bound by
    ``import ... as alias`` stands for what it imports. A shortcut that is merely imported, or used by
    a cell the answer does not reach (an exploration cell), does not count.

    Parameters
    ----------
    sources : iterable of str
        The code cells that ran before the grade collected the answer, in order.
    answer_name : str
        The name the exercise's answer is bound to (``Exercise.answer_name``).
    shortcuts : iterable of str
        ``Exercise.shortcuts``.

    Returns
    -------
    list of str
        The shortcuts reached, in the order of ``shortcuts``.

    Examples
    --------
    >>> cells = ["from impedlib import PDGravity as P", "def helper(q):\\n    return P(1, 2)(0, q)",
    ...          "def pd_gravity_torque(q):\\n    return helper(q)", "PDGravity  # exploring"]
    >>> shortcuts_reachable(cells, "pd_gravity_torque", ["PDGravity"])
    ['PDGravity']
    >>> shortcuts_reachable(cells[:1] + cells[3:], "pd_gravity_torque", ["PDGravity"])
    []
    """
    shortcuts = tuple(shortcuts)
    if not shortcuts:
        return []
    wanted = {_last(s): s for s in shortcuts}
    defs, aliases = _definitions(sources)
    found: set[str] = set()
    seen: set[str] = set()
    todo = [answer_name]
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        for node in defs.get(name, []):
            for sub in ast.walk(node):
                used = sub.id if isinstance(sub, ast.Name) else sub.attr if isinstance(sub, ast.Attribute) else None
                if used is None:
                    continue
                used = aliases.get(used, used)
                if used in wanted:
                    found.add(wanted[used])
                elif used in defs and used not in seen:
                    todo.append(used)
    return [s for s in shortcuts if s in found]


def shortcut_feedback(names: Iterable[str], *, graded: bool) -> str:
    """The sentence that tells the student which shortcut was found and what it costs.

    Examples
    --------
    >>> shortcut_feedback(["PDGravity"], graded=True)[:52]
    'your answer uses the library shortcut PDGravity, whi'
    """
    names = ", ".join(names)
    cost = "so it earns 0 points" if graded else "so the grade will give it 0 points"
    return (f"your answer uses the library shortcut {names}, which this exercise asks you to write "
            f"yourself, {cost}; write the computation with numpy instead")
