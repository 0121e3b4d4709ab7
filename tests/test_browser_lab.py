"""A lecture notebook in a real JupyterLab, driven by a real browser (Debian's chromium + Playwright).

The test starts ``jupyter lab`` on 127.0.0.1 (random port, its own token, its own config, runtime and
settings folders) in a folder the lessons were fetched into (``impedlib fetch``), opens one lecture that
has a widget, checks that it does not open as "unsaved" once its kernel is up, runs every
cell the way a student would (Run > Run All Cells; where an unsolved exercise's check stops the run,
it selects the next cell and runs it and all below), and reads what JupyterLab shows: every code
cell ran (has an execution count), and the only error outputs are those of the unsolved exercises. It then drags a
widget slider and checks that the figure under it changes, and stops the server by its process id.
No request leaves 127.0.0.1. Screenshots go to test-artifacts/.
"""

from __future__ import annotations

import json
import os
import re
import secrets
import signal
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import nbformat
import pytest
from browser_helpers import ROOT, free_port, launch, offline_page, screenshot_path, skip_reason

from impedlib.course.fetch import fetch

pytestmark = [
    pytest.mark.browser,
    pytest.mark.slow,
    pytest.mark.skipif(skip_reason() is not None, reason=skip_reason() or ""),
]

TINY = "00_tiny_widget.ipynb"  # used only while no lecture has a widget


def _has_widget(path: Path) -> bool:
    nb = nbformat.read(path, as_version=4)
    code = "\n".join(c.source for c in nb.cells if c.cell_type == "code")
    return ("interact(" in code or "interactive(" in code) and "Slider" in code


def _lectures_with_widgets() -> list[str]:
    from impedlib.course.book import find_lessons

    found = [p.name for p in find_lessons(ROOT / "lectures") if _has_widget(p)]
    return found[:1] or [TINY]  # one lecture is enough: each run costs a kernel and a browser


def _write_tiny(folder: Path) -> None:
    v4 = nbformat.v4
    nb = v4.new_notebook(cells=[
        v4.new_markdown_cell("# Tiny lesson\n\n$x(t) = e^{-t}\\cos(\\omega t)$"),
        v4.new_code_cell("import numpy as np\nimport matplotlib.pyplot as plt\nfrom ipywidgets import interact, "
                         "FloatSlider\nt = np.linspace(0, 5, 200)"),
        v4.new_code_cell("def answer():\n    raise NotImplementedError('Exercise 00.1')",
                         metadata={"tags": ["exercise"]}),
        v4.new_code_cell("answer()", metadata={"tags": ["check"]}),
        v4.new_code_cell("def show(w=2.0):\n    fig, ax = plt.subplots(figsize=(4, 3))\n"
                         "    ax.plot(t, np.exp(-t) * np.cos(w * t))\n    ax.set_ylim(-1, 1)\n    plt.show()\n\n"
                         "interact(show, w=FloatSlider(min=1.0, max=20.0, step=0.5, value=2.0));"),
    ])
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nbformat.write(nb, folder / TINY)


def _write_settings(settings: Path) -> None:
    files = {
        # every cell in the DOM (no virtual scrolling), so the test can address cells by index
        # and start the notebook's kernel without asking
        "@jupyterlab/notebook-extension/tracker.jupyterlab-settings": {"windowingMode": "none",
                                                                       "autoStartDefaultKernel": True},
        # no news or update checks
        "@jupyterlab/apputils-extension/notification.jupyterlab-settings": {"fetchNews": "false",
                                                                            "checkForUpdates": False},
    }
    for rel, data in files.items():
        path = settings / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(data))


class LabServer:
    """``jupyter lab`` on 127.0.0.1 with its own token and folders; stopped by its process id."""

    def __init__(self, notebook_dir: Path, home: Path):
        self.token = secrets.token_hex(16)
        self.port = free_port()
        self.url = f"http://127.0.0.1:{self.port}/"
        for sub in ("config", "runtime", "data", "settings", "workspaces", "ipython"):
            (home / sub).mkdir(parents=True, exist_ok=True)
        _write_settings(home / "settings")
        self.env = dict(os.environ, JUPYTER_CONFIG_DIR=str(home / "config"),
                        JUPYTER_RUNTIME_DIR=str(home / "runtime"), JUPYTER_DATA_DIR=str(home / "data"),
                        JUPYTERLAB_SETTINGS_DIR=str(home / "settings"),
                        JUPYTERLAB_WORKSPACES_DIR=str(home / "workspaces"), IPYTHONDIR=str(home / "ipython"),
                        PYTHONPATH=os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")])))
        self.cmd = [sys.executable, "-m", "jupyterlab", "--no-browser", f"--ServerApp.token={self.token}",
                    f"--port={self.port}", "--ip=127.0.0.1", "--ServerApp.port_retries=0",
                    f"--ServerApp.root_dir={notebook_dir}", "--LabApp.news_url=", "--ServerApp.open_browser=False"]
        if hasattr(os, "geteuid") and os.geteuid() == 0:
            self.cmd.append("--allow-root")
        self.log_path = home / "jupyterlab.log"
        self.proc: subprocess.Popen | None = None

    def start(self, timeout: float = 90.0) -> None:
        self._log = open(self.log_path, "w")
        self.proc = subprocess.Popen(self.cmd, env=self.env, stdout=self._log, stderr=subprocess.STDOUT,
                                     stdin=subprocess.DEVNULL)
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise RuntimeError(f"jupyter lab exited with {self.proc.returncode}:\n{self.log()}")
            try:
                req = urllib.request.Request(self.url + "api/status",
                                             headers={"Authorization": f"token {self.token}"})
                with urllib.request.urlopen(req, timeout=2) as resp:
                    if resp.status == 200:
                        return
            except OSError:
                time.sleep(0.3)
        raise RuntimeError(f"jupyter lab did not answer within {timeout} s:\n{self.log()}")

    def log(self) -> str:
        return self.log_path.read_text(errors="replace")[-4000:] if self.log_path.is_file() else ""

    def stop(self) -> int | None:
        """SIGTERM by process id (the server shuts its kernels down), SIGKILL if it will not go."""
        if self.proc is None:
            return None
        if self.proc.poll() is None:
            os.kill(self.proc.pid, signal.SIGTERM)
            try:
                self.proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.kill(self.proc.pid, signal.SIGKILL)
                self.proc.wait(timeout=10)
        self._log.close()
        return self.proc.returncode


def _menu(page, menu: str, label: str) -> None:
    """Click menu bar entry ``menu``, then its item labelled ``label`` (as a student would)."""
    dialog = page.locator(".jp-Dialog")
    if dialog.count():
        page.screenshot(path=str(screenshot_path("lab-unexpected-dialog.png")))
        raise AssertionError(f"JupyterLab shows a dialog: {dialog.first.inner_text()[:500]!r}")
    page.locator(".lm-MenuBar-item", has_text=menu).first.click()
    item = page.locator(".lm-Menu .lm-Menu-item").filter(
        has=page.locator(".lm-Menu-itemLabel").get_by_text(label, exact=True)).first
    item.wait_for(state="visible", timeout=10_000)
    item.click()


def _wait_kernel_idle(page, timeout_s: float) -> None:
    """Wait until no cell is queued or running ([*]) and the kernel has been idle for a moment."""
    deadline = time.monotonic() + timeout_s
    quiet_since = None
    while time.monotonic() < deadline:
        busy = page.evaluate("""() => {
            const prompts = Array.from(document.querySelectorAll('.jp-Notebook .jp-InputPrompt'));
            const ind = document.querySelector('.jp-Notebook-ExecutionIndicator');
            const st = ind ? ind.getAttribute('data-status') : null;
            return prompts.some(p => p.textContent.includes('*')) || (st !== null && st !== 'idle');
        }""")
        if page.locator(".jp-Dialog").count():
            page.screenshot(path=str(screenshot_path("lab-unexpected-dialog.png")))
            raise AssertionError(f"JupyterLab shows a dialog: {page.locator('.jp-Dialog').first.inner_text()[:500]!r}")
        if busy:
            quiet_since = None
        elif quiet_since is None:
            quiet_since = time.monotonic()
        elif time.monotonic() - quiet_since > 1.0:
            return
        time.sleep(0.25)
    raise AssertionError(f"the notebook was still running after {timeout_s} s")


_CELLS_JS = r"""() => Array.from(document.querySelectorAll('.jp-Notebook .jp-Cell')).map(cell => {
  const code = cell.classList.contains('jp-CodeCell');
  const prompt = code ? (cell.querySelector('.jp-InputPrompt') || {}).textContent || '' : '';
  const errors = code ? Array.from(cell.querySelectorAll(
      '.jp-OutputArea-output[data-mime-type="application/vnd.jupyter.stderr"]'))
    .map(o => o.textContent)
  .filter(t => /Traceback \(most recent call last\)|^\w*(Error|Exception)\b|^\d\d\.\d+ (unanswered|failed)\b/m.test(t))
    .map(t => t.trim().split('\n').filter(l => /(Error|Exception)\b/.test(l)).pop() || t.slice(0, 200)) : [];
  return {code, prompt: prompt.trim(), errors};
})"""


def _cells_state(page) -> list[dict]:
    """Per notebook cell, as JupyterLab shows it: code or not, its prompt ("[3]:"), its error outputs."""
    return page.evaluate(_CELLS_JS)


def _allowed_error(cell) -> bool:
    tags = cell.metadata.get("tags", [])
    return "exercise" in tags or "check" in tags


@pytest.mark.parametrize("name", _lectures_with_widgets())
def test_lecture_runs_in_jupyterlab_and_slider_updates_plot(tmp_path, name):
    course = tmp_path / "course"
    if name == TINY:
        course.mkdir()
        _write_tiny(course)
    else:
        fetch(course)  # as a student gets them (impedlib fetch)
    path = course / name
    n_code = sum(c.cell_type == "code" for c in nbformat.read(path, as_version=4).cells)

    server = LabServer(course, tmp_path / "jupyter")
    server.start()
    stem = Path(name).stem
    try:
        with launch() as browser:
            context = browser.new_context(viewport={"width": 1400, "height": 1000})
            page, log = offline_page(context)
            page.set_default_timeout(30_000)
            page.goto(f"{server.url}lab/tree/{name}?token={server.token}", wait_until="domcontentloaded")
            page.locator(".jp-NotebookPanel .jp-Notebook .jp-Cell").first.wait_for(timeout=90_000)
            page.locator('.jp-Notebook-ExecutionIndicator[data-status="idle"]').first.wait_for(timeout=90_000)
            page.wait_for_function("""() => { const k = document.querySelector('.jp-KernelName');
                                             return k && /python/i.test(k.textContent); }""", timeout=90_000)
            # the kernel has told JupyterLab its language_info: a fetched lesson is not "unsaved" by that
            page.locator('.jp-Notebook-ExecutionIndicator[data-status="idle"]').first.wait_for(timeout=90_000)
            time.sleep(2)
            dirty = page.evaluate("() => Array.from(document.querySelectorAll('.lm-TabBar-tab.jp-mod-dirty'))"
                                  ".map(t => t.textContent)")
            if name != TINY:
                assert dirty == [], f"JupyterLab opened the lesson as unsaved: {dirty}"

            # Run > Run All Cells; an unsolved exercise's check raises and stops the run (as it does for
            # a student), so continue from the first cell that has not run, until every cell has run
            _menu(page, "Run", "Run All Cells")
            source_nb = nbformat.read(path, as_version=4)
            state = []
            for _round in range(n_code + 1):
                _wait_kernel_idle(page, timeout_s=240)
                state = _cells_state(page)
                assert len(state) == len(source_nb.cells), "JupyterLab does not show every cell"
                pending = [i for i, (c, st) in enumerate(zip(source_nb.cells, state, strict=True))
                           if st["code"] and c.source.strip() and not re.fullmatch(r"\[\d+\]:", st["prompt"])]
                if not pending:
                    break
                cell = page.locator(".jp-Notebook .jp-Cell").nth(pending[0])
                cell.locator(".jp-InputPrompt").first.click()
                _menu(page, "Run", "Run Selected Cell and All Below")
            not_run = [i for i, (c, st) in enumerate(zip(source_nb.cells, state, strict=True))
                       if st["code"] and c.source.strip() and not re.fullmatch(r"\[\d+\]:", st["prompt"])]
            assert not_run == [], f"cells that never ran: {not_run}"
            errors = [(i, e) for i, st in enumerate(state) for e in st["errors"]]
            unexpected = [(i, e) for i, e in errors if not _allowed_error(source_nb.cells[i])]
            assert unexpected == [], f"error outputs outside the unsolved exercises: {unexpected}"
            if any("exercise" in c.metadata.get("tags", []) for c in source_nb.cells):
                assert errors, "the unsolved exercises' checks raised nothing: are the stubs stubs?"
                assert all("NotImplementedError" in e or "not attempted" in e or "unanswered" in e
                           for _, e in errors), f"unexpected errors in exercise cells: {errors}"
            page.screenshot(path=str(screenshot_path(f"lab-{stem}-after-run.png")))

            # a widget slider changes the figure under it
            interact = page.locator(".widget-interact", has=page.locator(".widget-hslider")).first
            interact.scroll_into_view_if_needed()
            image = interact.locator("img").first
            image.wait_for(state="visible", timeout=60_000)
            before = image.get_attribute("src")
            page.screenshot(path=str(screenshot_path(f"lab-{stem}-slider-before.png")))
            track = interact.locator(".widget-hslider .noUi-target, .widget-hslider .slider").first
            handle = interact.locator(".widget-hslider .noUi-handle").first
            box_track, box_handle = track.bounding_box(), handle.bounding_box()
            x0 = box_handle["x"] + box_handle["width"] / 2
            y0 = box_handle["y"] + box_handle["height"] / 2
            x1 = box_track["x"] + 0.8 * box_track["width"] if x0 < box_track["x"] + 0.5 * box_track["width"] \
                else box_track["x"] + 0.2 * box_track["width"]
            page.mouse.move(x0, y0)
            page.mouse.down()
            page.mouse.move(x1, y0, steps=8)
            page.mouse.up()
            page.wait_for_function(
                "([el, old]) => { const i = el.querySelector('img'); return i && i.src && i.src !== old; }",
                arg=[interact.element_handle(), before], timeout=120_000)
            after = interact.locator("img").first.get_attribute("src")
            assert after != before
            _wait_kernel_idle(page, timeout_s=120)
            page.screenshot(path=str(screenshot_path(f"lab-{stem}-slider-after.png")))
            assert log.outside == [], f"JupyterLab requested outside 127.0.0.1: {log.outside[:5]}"
            context.close()
    finally:
        pid = server.proc.pid if server.proc else None
        code = server.stop()
    assert pid is not None and code is not None, "the server did not stop"
    with pytest.raises(OSError):
        urllib.request.urlopen(server.url + "api/status", timeout=2)
