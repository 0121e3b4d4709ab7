"""The instructor's class view (``impedlib report --html``) in a real browser (Debian's chromium +
Playwright), served from 127.0.0.1 with every other request blocked and recorded.

It asserts what an instructor sees: one score histogram per lesson, decoded and drawn (a PNG embedded
in the page, no request for it); each exercise's pass rate; its catalogued mistakes, most common first,
with their counts; and students' folder names shown as text (a name that is an HTML tag does not become
an element, and no script runs). The page makes no request outside itself and logs no error (a
violation of its Content-Security-Policy would be one). A screenshot goes to test-artifacts/.
"""

from __future__ import annotations

import pytest
from browser_helpers import StaticServer, launch, offline_page, screenshot_path, skip_reason
from test_reports import EVIL, _class

from impedlib.grading import reports as rp

pytestmark = [
    pytest.mark.browser,
    pytest.mark.slow,
    pytest.mark.skipif(skip_reason() is not None, reason=skip_reason() or ""),
]

HOSTILE = "<img src=x onerror=alert(1)>"


def test_class_view_renders_offline_in_chromium(tmp_path):
    reps = _class()
    stats = {ls.lesson: ls for ls in rp.class_statistics(reps)}
    rp.write_class_report(reps, tmp_path / "class.html", title="Interaction control: class report")
    dialogs = []
    with StaticServer(tmp_path) as server, launch() as browser:
        context = browser.new_context(viewport={"width": 1200, "height": 900})
        page, log = offline_page(context)
        page.on("dialog", lambda d: (dialogs.append(d.message), d.dismiss()))
        page.goto(server.url + "class.html", wait_until="load")
        page.screenshot(path=str(screenshot_path("class_report.png")), full_page=True)

        assert page.title() == "Interaction control: class report"
        images = page.eval_on_selector_all(
            "img", "els => els.map(e => ({cls: e.className, ok: e.complete && e.naturalWidth > 0, "
                   "w: e.naturalWidth, src: e.src.slice(0, 22)}))")
        assert [i["cls"] for i in images] == ["histogram", "histogram"]    # lessons 02 and 03; no student <img>
        assert all(i["ok"] and i["w"] >= 300 and i["src"] == "data:image/png;base64," for i in images), images

        for lesson in ("02", "03"):
            for ex in stats[lesson].exercises:
                row = page.locator(f"#lesson-{lesson} tr[data-exercise='{ex.id}']")
                rate = row.locator("td.rate").inner_text().strip()
                assert rate == f"{100 * ex.pass_rate:.0f}% ({ex.passed}/{ex.attempts})"
                shown = row.locator("li[data-mistake]").evaluate_all(
                    "els => els.map(e => [e.dataset.mistake, Number(e.querySelector('.count').textContent)])")
                assert [tuple(x) for x in shown] == ex.mistakes.most_common()
        first = page.locator("tr[data-exercise='02.1'] li[data-mistake]").first.inner_text()
        assert first.startswith("missing gravity: 2")

        names = page.locator("#lesson-02 table.students td:first-child").all_inner_texts()
        assert sorted(names) == sorted([HOSTILE, EVIL, "ann", "bob"])
        assert "+cmd\t-broken\tinvalid: @not a notebook" in page.locator("#no-lesson table.students").inner_text()
        # a score bar is as wide as its pass rate (drawn, not just present)
        widths = page.eval_on_selector_all("#lesson-02 td.rate .bar", "els => els.map(e => e.offsetWidth)")
        assert widths[0] > 0 and widths[1] / widths[0] == pytest.approx(2.0, rel=0.05)   # 50% versus 25%
        context.close()
    assert dialogs == []
    assert log.problems() == []
    assert log.requests == [server.url + "class.html"]
