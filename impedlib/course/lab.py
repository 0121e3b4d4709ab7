"""``impedlib lab``: open the course's student notebooks in JupyterLab.

JupyterLab refuses to run as root unless told ``--allow-root``; containers and CI machines often are
root, so this command adds the flag when the effective user is root.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from .layout import course_root


def lab_command(notebook_dir: Path, extra: list[str] | None = None, *, is_root: bool | None = None) -> list[str]:
    """The JupyterLab command line that opens ``notebook_dir`` (adds ``--allow-root`` for root)."""
    if is_root is None:
        is_root = hasattr(os, "geteuid") and os.geteuid() == 0
    cmd = [sys.executable, "-m", "jupyterlab", f"--notebook-dir={notebook_dir}"]
    if is_root:
        cmd.append("--allow-root")
    return cmd + list(extra or [])


def add_arguments(parser) -> None:
    parser.add_argument("--dir", default=None, help="folder to open (default: the course's lectures/)")
    parser.add_argument("--instructor", action="store_true", help="open solutions/ instead of lectures/")
    parser.add_argument("--dry-run", action="store_true", help="print the command instead of running it")
    parser.add_argument("jupyter_args", nargs="*", help="extra arguments passed to JupyterLab (after --)")


def run(args) -> int:
    if args.dir is not None:
        target = Path(args.dir)
    else:
        target = course_root() / ("solutions" if args.instructor else "lectures")
    if not target.is_dir():
        print(f"impedlib lab: folder {target} does not exist", file=sys.stderr)
        return 2
    cmd = lab_command(target.resolve(), args.jupyter_args)
    if args.dry_run:
        print(" ".join(cmd))
        return 0
    try:
        return subprocess.call(cmd)
    except KeyboardInterrupt:
        return 0
