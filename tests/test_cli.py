"""The console script and the course-opening command."""

from __future__ import annotations

import subprocess
import sys

import impedlib
from impedlib.course import cli
from impedlib.course.lab import lab_command


def test_python_m_impedlib_version():
    out = subprocess.run([sys.executable, "-m", "impedlib", "--version"], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == impedlib.__version__


def test_help_lists_every_command(capsys):
    assert cli.main([]) == 2
    text = capsys.readouterr().out
    for name in cli.COMMANDS:
        assert name in text


def test_lab_command_adds_allow_root_only_for_root(tmp_path):
    as_root = lab_command(tmp_path, is_root=True)
    as_user = lab_command(tmp_path, is_root=False)
    assert "--allow-root" in as_root and "--allow-root" not in as_user
    assert f"--notebook-dir={tmp_path}" in as_user
    assert as_user[:3] == [sys.executable, "-m", "jupyterlab"]


def test_lab_dry_run_opens_lectures(capsys, tmp_path):
    (tmp_path / "lectures").mkdir()
    assert cli.main(["lab", "--dir", str(tmp_path / "lectures"), "--dry-run"]) == 0
    assert "lectures" in capsys.readouterr().out


def test_lab_missing_folder_is_an_error(capsys, tmp_path):
    assert cli.main(["lab", "--dir", str(tmp_path / "nope"), "--dry-run"]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_lazy_exports_resolve():
    # every name in the lazy table exists in the module that is said to define it
    import importlib

    for name, module in impedlib._EXPORTS.items():
        mod = importlib.import_module(f"impedlib.{module}")
        assert hasattr(mod, name), f"impedlib.{module} does not define {name}"


def test_ci_runs_the_readme_test_command_verbatim():
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    readme = (root / "README.md").read_text(encoding="utf-8")
    quick = readme.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    commands = [line for line in quick.splitlines() if line.startswith("python -m pip install")]
    assert len(commands) == 2, "the quick start must hold exactly two commands"
    lab, test = commands
    assert "impedlib lab" in lab and "pytest" in test
    ci_lines = (root / ".ci" / "run").read_text(encoding="utf-8").splitlines()
    assert test in ci_lines
