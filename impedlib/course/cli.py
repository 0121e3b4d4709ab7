"""The ``impedlib`` command line.

Sub-commands live in the module that owns the idea; this file only dispatches. Each command module
exposes ``add_arguments(parser)`` and ``run(args) -> int``.

    impedlib lab                 open the course (lectures/) in JupyterLab
    impedlib course build|check  generate lectures/ from solutions/, or check they are in step
    impedlib grade ...           grade student submissions
    impedlib gradescope ...      build a Gradescope autograder bundle for a lesson
    impedlib book ...            build the course book
"""

from __future__ import annotations

import argparse
import importlib
import sys

from .. import __version__

# command -> (module, one-line help)
COMMANDS = {
    "lab": ("impedlib.course.lab", "open the course notebooks (lectures/) in JupyterLab"),
    "course": ("impedlib.course.build", "generate lectures/ from solutions/ (build) or check they are in step"),
    "grade": ("impedlib.grading.runner", "grade student notebooks safely, with feedback"),
    "gradescope": ("impedlib.grading.gradescope", "build a Gradescope autograder bundle for a lesson"),
    "book": ("impedlib.course.book", "build the course book (static HTML, works offline)"),
}


def build_parser(selected: str | None = None) -> argparse.ArgumentParser:
    """Build the parser; only the ``selected`` command's module is imported (keeps start-up fast)."""
    parser = argparse.ArgumentParser(prog="impedlib", description="impedlib: the impedance-control course.")
    parser.add_argument("--version", action="store_true", help="print the version and exit")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (module_name, help_text) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        if name != selected:
            continue
        try:
            module = importlib.import_module(module_name)
        except ImportError as exc:  # a command whose optional dependencies are missing
            p.set_defaults(_unavailable=f"'impedlib {name}' is unavailable: {exc}")
            continue
        module.add_arguments(p)
        p.set_defaults(_run=module.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    selected = next((a for a in argv if not a.startswith("-")), None)
    parser = build_parser(selected)
    args = parser.parse_args(argv)
    if args.version:
        print(__version__)
        return 0
    if args.command is None:
        parser.print_help()
        return 2
    if getattr(args, "_unavailable", None):
        print(args._unavailable, file=sys.stderr)
        return 2
    return int(args._run(args) or 0)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
