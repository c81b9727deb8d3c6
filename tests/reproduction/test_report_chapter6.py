"""`equivsys reproduce chapter-6`: one side-by-side table for sections VI-A,
VI-B (Table 6.1, the IMLMS frequencies, MIMO) and VI-C, with figures VI-1 to VI-18."""

import re

from equivsys.cli import main


def test_chapter_6_report(tmp_path, capsys):
    assert main(["reproduce", "chapter-6", "--out", str(tmp_path)]) == 0
    text = (tmp_path / "chapter-6.md").read_text()
    assert "VI-A b11 error at 75 s, LMS only | 0.25 | 0.25 | +0.00 | 0.15 to 0.35 |" in text
    for head in ("## VI-A", "## VI-B", "## VI-C", "## Table 6.1 in full", "## Figures"):
        assert head in text
    # every row: quantity, thesis, equivsys, difference, tolerance, verdict
    rows = [ln for ln in text.splitlines() if re.match(r"\| VI-[ABC] ", ln)]
    assert len(rows) == 6 + 11 + 8
    assert all(ln.count("|") == 7 for ln in rows)
    assert ("| VI-B Table 6.1 sigma_c, exact-1 | 0.182 | 0.184 | +0.002 | ±0.03 | reproduced |"
            in text)
    assert "| VI-C case c plant RMS change vs a | at least 30 % better | -0.377" in text
    # 3e-16 printed on the band's grid (a tenth of 1e-4): no float-noise digits
    assert "control influence of the identified mode | < 1e-4 | 0.000000 |" in text
    for k in range(1, 19):
        assert (tmp_path / f"fig-VI-{k}.png").is_file(), k
        assert f"(fig-VI-{k}.png)" in text
    assert (tmp_path / "table-6.1.md").is_file()
    assert "\n# Table 6.1" not in text  # embedded as a section, not a second title


def test_reproduce_all_runs_table_6_1_once(tmp_path, monkeypatch, capsys):
    """`reproduce all` writes every table; Table 6.1 comes from the chapter-6 run."""
    import equivsys.reproduce.table_6_1 as t61

    calls = []
    real = t61.run_table_6_1
    monkeypatch.setattr(t61, "run_table_6_1", lambda: calls.append(1) or real())
    import equivsys.reproduce.vi_b as vib

    monkeypatch.setattr(vib, "run_table_6_1", t61.run_table_6_1)
    assert main(["reproduce", "all", "--out", str(tmp_path)]) == 0
    assert len(calls) == 1
    for f in ("table-3.2.md", "table-4.1.md", "table-4.2.md", "table-6.1.md", "chapter-6.md"):
        assert (tmp_path / f).is_file(), f


def test_vi_c_figures_draw_the_output_their_title_names(tmp_path, monkeypatch):
    """Figs VI-11 to VI-18 (following the plot titles: VI-15 sensor, VI-16
    plant): each figure draws the output it is titled with."""
    import equivsys.reproduce.vi_c as vic

    calls = []

    def fake(result, t0, t1, title, output="plant", channel=0):
        from matplotlib.figure import Figure

        calls.append((title.split(":")[0], output, title))
        return Figure(figsize=(1, 1))

    monkeypatch.setattr(vic, "window_figure", fake)
    vic.vi_c_figures(tmp_path, {c: None for c in "abcd"})
    want = {"fig VI-11": "plant", "fig VI-12": "sensor", "fig VI-13": "plant",
            "fig VI-14": "sensor", "fig VI-15": "sensor", "fig VI-16": "plant",
            "fig VI-17": "plant", "fig VI-18": "sensor"}
    assert {no: out for no, out, _ in calls} == want
