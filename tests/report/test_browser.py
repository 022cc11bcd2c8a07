"""The report in a real browser (headless Chromium over its DevTools protocol): no console
errors, every plot rendered, a click on a design candidate draws its lap, and a screenshot
of real size. Chromium must be installed (``apt-get install -y chromium``; .ci/run does):
without it this test fails and names the binary it looked for."""

from __future__ import annotations

import struct

import pytest

from hev_gym.apps.browser import BrowserMissing, Page, find_chromium


def _png_size(data: bytes) -> tuple[int, int]:
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    return struct.unpack(">II", data[16:24])


def test_chromium_is_installed():
    try:
        find_chromium()
    except BrowserMissing as e:
        pytest.fail(str(e))


def test_the_report_renders_in_chromium_without_console_errors(runs, tmp_path):
    url = (runs / "report.html").resolve().as_uri()
    with Page(url, width=1200, height=900) as page:
        n_divs = page.evaluate("document.querySelectorAll('div.plotly-graph-div').length")
        rendered = page.evaluate(
            "Array.from(document.querySelectorAll('div.plotly-graph-div'))"
            ".filter(d => d.querySelector('svg.main-svg') && d._fullLayout).length")
        points = page.evaluate(
            "Array.from(document.querySelectorAll('div.plotly-graph-div'))"
            ".map(d => d.querySelectorAll('.scatterlayer .trace, .contourlayer .contour').length)")
        assert n_divs >= 7 and rendered == n_divs, (n_divs, rendered)
        assert all(p > 0 for p in points), points
        # a click on a candidate of the scatter draws that candidate's lap
        before = page.evaluate("document.getElementById('candidate-label-0').textContent")
        page.evaluate("document.getElementById('candidates-0').emit('plotly_click', "
                      "{points: [{customdata: 1}]}), true")
        label = page.evaluate("document.getElementById('candidate-label-0').textContent")
        assert label != before and label.startswith("generation 1, candidate 0")
        assert page.evaluate("document.getElementById('candidate-lap-0').data[0].x.length") > 20
        shot = page.screenshot(tmp_path / "report.png")
        assert page.evaluate("document.getElementById('report-errors').textContent") == ""
        assert page.console_errors == [] and page.exceptions == [], (page.console_errors, page.exceptions)
    data = shot.read_bytes()
    w, h = _png_size(data)
    assert w == 1200 and h > 3000 and len(data) > 200_000


def test_the_browser_check_sees_a_broken_page(tmp_path):
    page_file = tmp_path / "broken.html"
    page_file.write_text("<html><body><script>console.error('bad data');"
                         "undefinedFunction();</script></body></html>")
    with Page(page_file.resolve().as_uri()) as page:
        page.evaluate("1")
        assert page.console_errors == ["bad data"]
        assert len(page.exceptions) == 1 and "undefinedFunction" in page.exceptions[0]
