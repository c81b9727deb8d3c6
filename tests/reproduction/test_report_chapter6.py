"""`equivsys reproduce chapter-6` writes the VI-A rows and figures VI-1 to VI-4."""

from equivsys.cli import main


def test_chapter_6_report(tmp_path, capsys):
    assert main(["reproduce", "chapter-6", "--out", str(tmp_path)]) == 0
    text = (tmp_path / "chapter-6.md").read_text()
    assert "VI-A b11 error at 75 s, LMS only | 0.2500 | 0.2470" in text
    for fig in ("fig-VI-1.png", "fig-VI-2.png", "fig-VI-3.png", "fig-VI-4.png"):
        assert (tmp_path / fig).is_file()
