"""``impedlib grade``: grade student notebooks safely, with feedback, at class scale.

::

    impedlib grade SUBMISSION.ipynb [MORE.ipynb | FOLDER ...] [--lesson NN] [--jobs N]
                   [--timeout S] [--json PATH] [--csv FILE] [--gradescope FILE]

What it guarantees (see ``docs/grading.md`` for the instructor's guide and the list of attacks tried):

- the submission file is only read: each one runs from a copy, in a fresh kernel whose working
  directory is a temporary folder, so nothing lands beside it;
- every cell except the exercise cells is restored from the pristine lecture (``--lectures``), matched by
  cell id; check cells are replaced by grader cells;
- the verdict is computed here, by :func:`impedlib.grading.judge`, from the outputs the kernel returns:
  nothing the notebook prints or patches can raise a score;
- per-exercise and per-notebook time limits, a memory limit on the kernel, restarts after a crash;
- unreadable files get a per-submission error, the batch goes on, and the exit status is 1.

The Python entry point is :func:`grade`.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import sys
import time
from collections.abc import Callable, Iterable
from pathlib import Path

from ._grade import GradeConfig, grade_submission
from ._reports import gradescope_results, summary_table, write_csv, write_json

__all__ = ["grade", "find_submissions", "default_lectures", "add_arguments", "run", "GradeConfig"]


def default_lectures() -> Path:
    """The course's ``lectures/`` folder (found by :func:`impedlib.course.layout.course_root`).

    Examples
    --------
    >>> default_lectures().name
    'lectures'
    """
    from ..course.layout import course_root

    return course_root() / "lectures"


def find_submissions(paths: Iterable[str | os.PathLike]) -> list[Path]:
    """Expand files and folders into the list of notebooks to grade (folders: ``*.ipynb`` below them).

    Checkpoint copies (``.ipynb_checkpoints``) are skipped; a path given explicitly is always kept,
    whatever its name, so a malformed upload still gets a report.

    Examples
    --------
    >>> find_submissions([])
    []
    """
    out: list[Path] = []
    for p in paths:
        p = Path(p)
        if p.is_dir():
            out.extend(sorted(q for q in p.rglob("*.ipynb")
                              if ".ipynb_checkpoints" not in q.parts and q.is_file()))
        else:
            out.append(p)
    seen: set[Path] = set()
    unique = []
    for p in out:
        key = p.resolve() if p.exists() else p
        if key not in seen:
            seen.add(key)
            unique.append(p)
    return unique


def _preload(paths: list[Path], config: GradeConfig) -> list[Path]:
    """Read the lectures and import the lesson specs before any kernel runs; return the files to watch.

    Everything the judging needs is then in this process's memory, so a submission that rewrites
    files on disk cannot change the verdicts of this batch; the watched files (engine, lesson specs,
    lectures) are hashed after each submission to warn about such an attempt.
    """
    from . import get_exercise
    from ._grade import load_lecture
    from ._plan import SubmissionError, infer_lesson, lecture_exercises, notebook_lesson, parse_notebook

    lessons = {config.lesson} if config.lesson else set()
    if not config.lesson:
        for p in paths:
            try:
                nb = parse_notebook(p.read_bytes())
                found = notebook_lesson(nb) or infer_lesson(nb)
            except (OSError, SubmissionError):
                continue
            if found:
                lessons.add(found)
    watch = sorted(Path(__file__).resolve().parent.glob("*.py"))
    for lesson in sorted(lessons):
        try:
            lecture_path, lecture = load_lecture(config.lectures, lesson)
            for ex in lecture_exercises(lecture):
                get_exercise(ex)
        except Exception:  # noqa: BLE001 - reported per submission when it is graded
            continue
        watch.append(lecture_path)
        module = sys.modules.get(f"impedlib.grading.lessons.lesson{lesson}")
        if module is not None and getattr(module, "__file__", None):
            watch.append(Path(module.__file__))
    return watch


def _snapshot(files: list[Path]) -> dict[str, str]:
    out = {}
    for f in files:
        try:
            out[str(f)] = hashlib.sha256(f.read_bytes()).hexdigest()
        except OSError:
            out[str(f)] = "unreadable"
    return out


class _Progress:
    """A progress bar on stderr: tqdm when it is installed and stderr is a terminal, else plain lines."""

    def __init__(self, total: int, enabled: bool):
        self.total, self.done, self.enabled = total, 0, enabled
        self.bar = None
        if enabled and sys.stderr.isatty():
            try:
                from tqdm import tqdm

                self.bar = tqdm(total=total, unit="nb", file=sys.stderr, desc="grading")
            except ImportError:
                self.bar = None

    def update(self, report: dict) -> None:
        self.done += 1
        if not self.enabled:
            return
        if report.get("status") == "graded":
            what = f"{report['score']:g}/{report['max_score']:g}"
        else:
            what = f"{report.get('status')}: {report.get('error')}"
        if self.bar is not None:
            self.bar.set_postfix_str(f"{report.get('name')} {what}"[:60])
            self.bar.update(1)
        else:
            print(f"[{self.done}/{self.total}] {report.get('name')}: {what} ({report.get('elapsed', 0):.1f} s)",
                  file=sys.stderr, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def grade(submissions: Iterable[str | os.PathLike], *, lesson: str | None = None,
          lectures: str | os.PathLike | None = None, jobs: int = 1, timeout: float = 60.0,
          cell_timeout: float = 300.0, notebook_timeout: float = 1800.0, memory_limit_mb: float = 4096,
          kernel_env: dict | None = None, progress: bool = False,
          on_report: Callable[[dict], None] | None = None) -> list[dict]:
    """Grade notebooks; return one report per submission, in the order given.

    Parameters
    ----------
    submissions : iterable of path
        Notebook files (folders are expanded by :func:`find_submissions`).
    lesson : str, optional
        ``"NN"``: grade every submission as this lesson (default: each notebook's
        ``metadata.impedlib.lesson``). A notebook whose metadata names another lesson is refused.
    lectures : path, optional
        Folder of the pristine lecture notebooks (default: the course's ``lectures/``).
    jobs : int
        Submissions graded at once, each in its own kernel (driven by a worker thread).
    timeout : float
        Seconds for one exercise (its cell plus the collection of its answers).
    cell_timeout, notebook_timeout : float
        Seconds for one lecture cell, and for a whole notebook.
    memory_limit_mb : float
        Address-space limit of each kernel in MiB (0: none).
    kernel_env : dict, optional
        Extra environment variables for the kernels.
    progress : bool
        Show a progress bar on stderr.
    on_report : callable, optional
        Called with each report as soon as it is ready.

    Returns
    -------
    list of dict
        Reports (``score``, ``max_score``, ``status``, ``exercises: [{id, score, max_score, status,
        feedback}]`` ...); see :func:`impedlib.grading._grade.grade_submission`.

    Examples
    --------
    >>> reports = grade(["student.ipynb"], lesson="02")          # doctest: +SKIP
    >>> reports[0]["score"], reports[0]["exercises"][0]["status"]  # doctest: +SKIP
    (2.0, 'passed')
    """
    from .._validation import as_positive
    from ..errors import ParameterError

    paths = find_submissions(submissions)
    if jobs is None or isinstance(jobs, bool) or int(jobs) != jobs or jobs < 1:
        raise ParameterError(f"jobs must be a positive integer, got {jobs!r}")
    for name, value in (("timeout", timeout), ("cell_timeout", cell_timeout),
                        ("notebook_timeout", notebook_timeout)):
        as_positive(value, name)
    if memory_limit_mb < 0:
        raise ParameterError(f"memory_limit_mb must be >= 0, got {memory_limit_mb!r}")
    if lesson is not None:
        lesson = f"{lesson:02d}" if isinstance(lesson, int) else str(lesson)
        if len(lesson) != 2 or not lesson.isdigit():
            raise ParameterError(f"lesson must look like '02', got {lesson!r}")
    lectures = Path(lectures) if lectures is not None else default_lectures()
    config = GradeConfig(lectures=str(lectures.resolve()), lesson=lesson, timeout=float(timeout),
                         cell_timeout=float(cell_timeout), notebook_timeout=float(notebook_timeout),
                         memory_limit=int(memory_limit_mb * 2**20), kernel_env=kernel_env)
    watch = _preload(paths, config)
    before = _snapshot(watch)
    changed: list[str] = []
    bar = _Progress(len(paths), progress)
    reports: list[dict | None] = [None] * len(paths)

    def finish(i: int, rep: dict) -> None:
        if not changed:
            after = _snapshot(watch)
            changed.extend(sorted(k for k in before if before[k] != after.get(k)))
            if changed:
                print(f"impedlib grade: WARNING: the grader's files changed during the batch "
                      f"({', '.join(changed[:3])}); check the installation before trusting later runs",
                      file=sys.stderr)
        if changed:
            rep["integrity"] = f"the grader's files changed during the batch: {', '.join(changed[:3])}"
        reports[i] = rep
        bar.update(rep)
        if on_report is not None:
            on_report(rep)

    try:
        if jobs == 1 or len(paths) <= 1:
            for i, p in enumerate(paths):
                finish(i, grade_submission(p, config))
        else:
            from concurrent.futures import ThreadPoolExecutor, as_completed

            # threads, not processes: the work of a job is waiting on its own kernel process, and
            # judging is cheap; each thread drives one kernel at a time
            with ThreadPoolExecutor(max_workers=min(int(jobs), len(paths)),
                                    thread_name_prefix="impedlib-grade") as pool:
                futures = {pool.submit(grade_submission, p, config): i for i, p in enumerate(paths)}
                for fut in as_completed(futures):
                    i = futures[fut]
                    try:
                        rep = fut.result()
                    except Exception as exc:  # noqa: BLE001 - a worker that died
                        from ._grade import _base_report

                        rep = _base_report(paths[i], None)
                        rep.update(status="error", error=f"the grading worker failed: {exc!r}")
                    finish(i, rep)
    finally:
        bar.close()
    out = [rep for rep in reports if rep is not None]
    _unique_names(out)
    return out


def _unique_names(reports: list[dict]) -> None:
    """Give reports with the same file stem a longer name (``folder/stem``) so rows can be told apart."""
    stems = [r.get("name", "") for r in reports]
    for r in reports:
        if stems.count(r.get("name", "")) > 1:
            p = Path(r["submission"])
            r["name"] = f"{p.parent.name}/{p.stem}" if p.parent.name else p.stem


# ------------------------------------------------------------------------------------------------------
# command line
# ------------------------------------------------------------------------------------------------------


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``impedlib grade``."""
    parser.add_argument("submissions", nargs="+", metavar="SUBMISSION",
                        help="notebook files, or folders of them")
    parser.add_argument("--lesson", metavar="NN", default=None,
                        help="grade as this lesson (default: each notebook's metadata.impedlib.lesson)")
    parser.add_argument("--lectures", metavar="DIR", default=None,
                        help="folder of the pristine lecture notebooks (default: the course's lectures/)")
    parser.add_argument("--jobs", "-j", type=int, default=1, metavar="N",
                        help="grade N submissions at once (one kernel each)")
    parser.add_argument("--timeout", type=float, default=60.0, metavar="S",
                        help="seconds per exercise: its cell and the checking of its answer (default 60)")
    parser.add_argument("--cell-timeout", type=float, default=300.0, metavar="S",
                        help="seconds per lecture (non-exercise) cell (default 300)")
    parser.add_argument("--notebook-timeout", type=float, default=1800.0, metavar="S",
                        help="seconds per notebook (default 1800)")
    parser.add_argument("--memory-limit", type=float, default=4096, metavar="MiB",
                        help="address-space limit of each kernel, MiB (default 4096; 0 = none)")
    parser.add_argument("--json", metavar="PATH", default=None,
                        help="JSON reports: a file for one submission; for several, a folder "
                             "(one <name>.json each)")
    parser.add_argument("--csv", metavar="FILE", default=None, help="class CSV (one row per submission)")
    parser.add_argument("--gradescope", metavar="FILE", default=None,
                        help="Gradescope results.json (the best-scoring notebook counts if there are several)")
    parser.add_argument("--quiet", "-q", action="store_true", help="no progress bar and no summary table")


def _json_targets(reports: list[dict], target: Path) -> list[tuple[dict, Path]]:
    if len(reports) == 1 and not (target.is_dir() or str(target).endswith(("/", os.sep))):
        return [(reports[0], target)]
    target.mkdir(parents=True, exist_ok=True)
    used: set[str] = set()
    out = []
    for rep in reports:
        name = (rep.get("name") or "submission").replace("/", "__")
        stem, k = name, 1
        while stem in used:
            k += 1
            stem = f"{name}-{k}"
        used.add(stem)
        out.append((rep, target / f"{stem}.json"))
    return out


def _gradescope_pick(reports: list[dict], lesson: str | None) -> dict:
    if not reports:
        return {"name": "submission", "status": "invalid", "score": 0.0, "max_score": 0.0,
                "error": "no notebook (.ipynb) was found in the submission", "exercises": [], "notes": []}
    graded = [r for r in reports if r.get("status") == "graded"]
    if not graded:
        return reports[0]
    best = max(graded, key=lambda r: r.get("score", 0.0))
    if len(reports) > 1:
        best = dict(best)
        best["notes"] = list(best.get("notes", [])) + [
            f"{len(reports)} notebooks were submitted; the best-scoring one ({best['name']}) counts"]
    return best


def run(args) -> int:
    """Run ``impedlib grade`` (exit 0: all graded; 1: some could not be graded; 2: bad usage)."""
    import importlib.util

    missing = [m for m in ("jupyter_client", "ipykernel") if importlib.util.find_spec(m) is None]
    if missing:
        print(f"impedlib grade needs {' and '.join(missing)}: pip install 'impedlib[lab]'", file=sys.stderr)
        return 2
    lectures = Path(args.lectures) if args.lectures else default_lectures()
    if not lectures.is_dir():
        print(f"impedlib grade: the lectures folder {lectures} does not exist (use --lectures DIR)",
              file=sys.stderr)
        return 2
    paths = find_submissions(args.submissions)
    if not paths and not args.gradescope:
        print("impedlib grade: no notebooks to grade", file=sys.stderr)
        return 2
    try:
        t0 = time.monotonic()
        reports = grade(paths, lesson=args.lesson, lectures=lectures, jobs=args.jobs, timeout=args.timeout,
                        cell_timeout=args.cell_timeout, notebook_timeout=args.notebook_timeout,
                        memory_limit_mb=args.memory_limit, progress=not args.quiet)
        wall = time.monotonic() - t0
    except ValueError as exc:
        print(f"impedlib grade: {exc}", file=sys.stderr)
        return 2
    if args.json:
        for rep, target in _json_targets(reports, Path(args.json)):
            write_json(rep, target)
    if args.csv:
        Path(args.csv).parent.mkdir(parents=True, exist_ok=True)
        write_csv(reports, args.csv)
    if args.gradescope:
        write_json(gradescope_results(_gradescope_pick(reports, args.lesson)), Path(args.gradescope))
    if not args.quiet:
        print(summary_table(reports))
        print(f"graded in {wall:.1f} s with {args.jobs} job{'s' if args.jobs != 1 else ''}")
    if not reports:
        return 1
    ok = all(r.get("status") == "graded" and not r.get("integrity") for r in reports)
    return 0 if ok else 1
