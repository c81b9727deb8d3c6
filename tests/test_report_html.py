"""``report.html`` in a real headless browser: every image loads, every table row is there.

The report of the quick reproduction subset (Tables 3.2, 4.1 and 4.2, section III-A-1 and
chapter IV; a few seconds) is opened by Debian's chromium through ``/usr/bin/chromedriver``
(selenium). Every ``<img>`` must have decoded (``naturalWidth > 0``), and every row of every
Markdown table of the reproduction pages must be a row of the page, coloured by the verdict
that :mod:`equivsys.reproduce.verdicts` gives it. Skipped only when the browser is missing
outside CI; under ``CI=true`` a missing browser fails.
"""

import os
import shutil
from pathlib import Path

import pytest
from matplotlib.figure import Figure

from equivsys.reproduce.report_page import write_report
from equivsys.reproduce.table_3_2 import table_3_2
from equivsys.reproduce.tables_4 import table_4_1, table_4_2
from equivsys.reproduce.verdicts import verdicts

CHROMEDRIVER = "/usr/bin/chromedriver"


def _browser():
    have = Path(CHROMEDRIVER).exists() and (shutil.which("chromium") is not None)
    try:
        from selenium import webdriver
    except ImportError:
        webdriver = None
    if not have or webdriver is None:
        if os.environ.get("CI") == "true":
            pytest.fail("CI=true but chromium, chromium-driver or selenium is missing")
        pytest.skip("chromium/chromedriver/selenium not installed")
    from selenium.webdriver.chrome.service import Service

    opts = webdriver.ChromeOptions()
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage"):
        opts.add_argument(a)
    return webdriver.Chrome(service=Service(CHROMEDRIVER), options=opts)


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    pages = {"table-3.2": table_3_2(out), "table-4.1": table_4_1(out),
             "table-4.2": table_4_2(out)}
    fig = Figure(figsize=(3, 2))
    fig.subplots().plot([0, 1], [1, 0])
    png = out / "table-3.2-check.png"
    fig.savefig(png)
    return write_report(out, pages, [png]), pages


def test_report_is_self_contained(report):
    path, _ = report
    text = path.read_text()
    assert "src='data:image/png;base64," in text
    assert "src='http" not in text and "src='/" not in text and "href='http" not in text


def test_every_image_loads_and_every_row_is_there_in_a_browser(report):
    path, pages = report
    driver = _browser()
    try:
        driver.get(path.as_uri())
        images = driver.find_elements("css selector", "img")
        assert len(images) >= 2  # the verdict chart and the given figure
        for img in images:
            assert driver.execute_script(
                "return arguments[0].complete && arguments[0].naturalWidth", img) > 0
        rows = driver.find_elements("css selector", "tr.row")
        seen = [(r.get_attribute("class").split()[0],
                 [td.text for td in r.find_elements("css selector", "td")][:-1])
                for r in rows]
        expected = [(v.verdict, list(v.cells)) for t, text in pages.items()
                    for _, judged in verdicts(t, text) for v in judged]
        assert len(expected) > 10
        assert seen == expected
        colours = {r.get_attribute("class").split()[0]: r.find_element(
            "css selector", "td").value_of_css_property("background-color") for r in rows}
        assert len(set(colours.values())) == len(colours)  # one colour per verdict
        errata = driver.find_elements("css selector", "tr.erratum")
        assert errata and all("Erratum:" in e.text for e in errata)
    finally:
        driver.quit()


def test_verdict_chart_is_readable():
    """Trial finding 10: the verdict chart has integer ticks (rows are counted), a legend of
    the verdicts that occur outside the plot, and one bar per table that does not fill it."""
    from equivsys.report.html import verdict_chart

    counts = {"table-3.2": {"reproduced": 3}, "table-4.1": {"reproduced": 5, "open": 2}}
    fig = verdict_chart(counts)
    ax = fig.axes[0]
    fig.draw_without_rendering()  # runs the constrained layout
    ticks = [t for t in ax.get_xticks() if ax.get_xlim()[0] <= t <= ax.get_xlim()[1]]
    assert ticks and all(float(t).is_integer() for t in ticks)
    assert [t.get_text() for t in fig.legends[0].get_texts()] == ["reproduced", "open"]
    legend = fig.legends[0].get_window_extent()
    axes = ax.get_window_extent()
    assert legend.y1 <= axes.y0 or legend.x0 >= axes.x1  # outside the axes
    assert [t.get_text() for t in ax.get_yticklabels()] == list(counts)
    bar = ax.patches[0].get_window_extent()
    assert bar.height < 0.4 * axes.height
