"""Helpers shared by the real-browser tests (book and JupyterLab) and the book build tests.

- :func:`chromium_path` / :data:`NO_CHROMIUM` : Debian's system Chromium, or why the tests skip;
- :func:`launch` : Playwright's Chromium launched headless on the system browser;
- :func:`offline_page` : a page whose every request outside 127.0.0.1 is blocked and recorded, with the
  console errors and page errors collected;
- :class:`StaticServer` : ``http.server`` on 127.0.0.1 and a random port, in a thread;
- :func:`built_book` : the course book built once per test run (shared by pytest-xdist workers, under a
  file lock) into the pytest temporary folder; execution is cached in ``book/_build/.jupyter_cache``.
"""

from __future__ import annotations

import contextlib
import fcntl
import functools
import http.server
import os
import shutil
import socket
import threading
import uuid
from pathlib import Path
from urllib.parse import urlsplit

ROOT = Path(__file__).resolve().parent.parent
ARTIFACTS = ROOT / "test-artifacts"

CHROMIUM_ARGS = ["--no-sandbox", "--headless", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run"]
NO_CHROMIUM = ("Debian's chromium is not installed: install it with 'apt-get install chromium' "
               "(.ci/run does this) to run the real-browser tests")


def chromium_path() -> str | None:
    """The system Chromium executable, or None."""
    for name in ("chromium", "chromium-browser"):
        path = shutil.which(name)
        if path:
            return path
    return None


def have_playwright() -> bool:
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return False
    return True


def skip_reason() -> str | None:
    """Why the browser tests cannot run here (None when they can)."""
    if chromium_path() is None:
        return NO_CHROMIUM
    if not have_playwright():
        return "the playwright package is not installed: python -m pip install playwright"
    return None


@contextlib.contextmanager
def launch():
    """Yield a headless Playwright Chromium browser (the system one; ``playwright install`` is not needed)."""
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=chromium_path(), headless=True, args=CHROMIUM_ARGS)
        try:
            yield browser
        finally:
            browser.close()


def is_local(url: str) -> bool:
    """True for URLs a page may load in the offline tests: 127.0.0.1 over http(s)/ws, data: and blob:."""
    parts = urlsplit(url)
    if parts.scheme in ("data", "blob", "about"):
        return True
    return parts.scheme in ("http", "https", "ws", "wss") and parts.hostname == "127.0.0.1"


class PageLog:
    """What a page did: console errors, uncaught page errors, blocked (outside) and failed requests."""

    def __init__(self):
        self.console_errors: list[str] = []
        self.page_errors: list[str] = []
        self.outside: list[str] = []
        self.failed: list[str] = []
        self.requests: list[str] = []

    def problems(self) -> list[str]:
        return ([f"console error: {m}" for m in self.console_errors]
                + [f"page error: {m}" for m in self.page_errors]
                + [f"request outside the site: {u}" for u in self.outside]
                + [f"failed request: {u}" for u in self.failed])


def offline_page(context, log: PageLog | None = None):
    """A new page of ``context`` that blocks (and records) every request not to 127.0.0.1."""
    log = PageLog() if log is None else log

    def route(route_obj):
        url = route_obj.request.url
        log.requests.append(url)
        if is_local(url):
            route_obj.continue_()
        else:
            log.outside.append(url)
            route_obj.abort()

    context.route("**/*", route)
    page = context.new_page()
    page.on("console", lambda msg: log.console_errors.append(f"{msg.text} ({msg.location.get('url', '')})")
            if msg.type == "error" else None)
    page.on("pageerror", lambda exc: log.page_errors.append(str(exc)))
    page.on("requestfailed", lambda req: log.failed.append(f"{req.url} ({req.failure})")
            if is_local(req.url) else None)
    return page, log


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args):  # keep pytest's output clean
        pass


class StaticServer:
    """Serve a folder over HTTP on 127.0.0.1 (random free port) in a background thread."""

    def __init__(self, directory: Path):
        handler = functools.partial(_QuietHandler, directory=str(directory))
        self.httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
        self.url = f"http://127.0.0.1:{self.httpd.server_address[1]}/"
        self.thread = threading.Thread(target=self.httpd.serve_forever, daemon=True)

    def __enter__(self):
        self.thread.start()
        return self

    def __exit__(self, *exc):
        self.httpd.shutdown()
        self.httpd.server_close()
        self.thread.join(timeout=5)


def screenshot_path(name: str) -> Path:
    ARTIFACTS.mkdir(exist_ok=True)
    return ARTIFACTS / name


# --------------------------------------------------------------------------------------------------
# the book, built once per test run


def _run_id() -> str:
    # the same for every pytest-xdist worker of one run; a fresh id for a run without xdist
    rid = os.environ.get("PYTEST_XDIST_TESTRUNUID")
    if not rid:
        rid = os.environ.setdefault("IMPEDLIB_TEST_RUN_ID", uuid.uuid4().hex)
    return rid


def course_has_lessons() -> bool:
    from impedlib.course.book import find_lessons

    return bool(find_lessons(ROOT / "lectures")) and bool(find_lessons(ROOT / "solutions"))


def run_tmp(tmp_path_factory) -> Path:
    """A temporary folder shared by every pytest-xdist worker of this run (and by no other run)."""
    base = tmp_path_factory.getbasetemp()
    return base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base


def executes_in_tests(variant: str) -> bool:
    """Whether the test build of ``variant`` executes its lessons.

    The student edition always does (its pages must show every figure). The instructor edition
    executes solutions/, which nbval already runs in the same test suite, so to keep the suite fast its
    test build skips execution and checks the folded solutions only; ``IMPEDLIB_TEST_BOOK_FULL=1``
    executes it too (``impedlib book build --instructor`` always does).
    """
    return variant == "student" or os.environ.get("IMPEDLIB_TEST_BOOK_FULL", "") not in ("", "0")


def built_book(variant: str, shared_tmp: Path) -> Path:
    """Build the ``variant`` edition once per test run into ``shared_tmp``; return the site folder.

    ``shared_tmp`` must be the same for every xdist worker: :func:`run_tmp`.
    A lock file serialises the build; a marker file with the run id says it is done. A failed build
    raises in every test that asks for it.
    """
    from impedlib.course.book import build_book

    shared_tmp.mkdir(parents=True, exist_ok=True)
    site = shared_tmp / f"book-{variant}"
    marker = shared_tmp / f"book-{variant}.done"
    failed = shared_tmp / f"book-{variant}.failed"
    with open(shared_tmp / f"book-{variant}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            rid = _run_id()
            if marker.is_file() and marker.read_text() == rid:
                return site
            if failed.is_file() and failed.read_text().startswith(rid + "\n"):
                raise RuntimeError(failed.read_text().split("\n", 1)[1])
            messages: list[str] = []
            try:
                build_book(variant, site, quiet=True, execute=executes_in_tests(variant),
                           staging=shared_tmp / f"stage-{variant}", log=messages.append)
            except Exception as exc:
                failed.write_text(f"{rid}\n{exc}")
                raise
            (shared_tmp / f"book-{variant}.log").write_text("\n".join(messages))
            marker.write_text(rid)
            return site
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)
