"""HTML pieces: the page, picture rows and header cells."""

from __future__ import annotations

from pathlib import Path

from steadyarm.report.html_page import header_cells, images, write_page


def test_write_page_escapes_the_title_only(tmp_path: Path) -> None:
    """The title is escaped; the body is written as it is; a style goes into the head."""
    path = write_page(tmp_path / "p.html", "a < b", "<p>x</p>", style="p{}")
    assert path.read_text() == (
        "<html><head><meta charset='utf-8'><title>a &lt; b</title><style>p{}</style></head>"
        "<body><p>x</p></body></html>"
    )


def test_write_page_without_style_has_no_style_element(tmp_path: Path) -> None:
    """No style: no <style> element."""
    assert "<style>" not in write_page(tmp_path / "p.html", "t", "").read_text()


def test_images_name_the_files_beside_the_page() -> None:
    """Each picture by its file name, with the given attributes."""
    out = images([Path("/x/a.png"), Path("b.png")], "width='50%'")
    assert out == "<img src='a.png' width='50%'><img src='b.png' width='50%'>"


def test_header_cells_are_escaped() -> None:
    """Headings are escaped."""
    assert header_cells(["a", "b & c"]) == "<th>a</th><th>b &amp; c</th>"
