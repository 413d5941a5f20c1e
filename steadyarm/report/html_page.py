"""The HTML pieces the reports are made of: the page, picture rows and tables."""

from __future__ import annotations

import html
from collections.abc import Iterable, Sequence
from pathlib import Path

TABLE_STYLE = (
    "body{font-family:sans-serif;max-width:1200px;margin:auto}"
    "table{border-collapse:collapse;font-size:12px}td,th{border:1px solid #aaa;"
    "padding:2px 5px}.bad{background:#fcc}.good{background:#cfc}"
)
"""Style of the simulation pages: compact tables, failed rows red, held rows green."""


def write_page(path: Path, title: str, body: str, style: str = "") -> Path:
    """Write an HTML page (UTF-8) with ``title`` in its head and ``body`` as its body.

    Args:
        path: The file to write (its folder must exist).
        title: The page title (plain text; escaped here).
        body: The body's HTML, written as it is.
        style: CSS for a ``<style>`` element in the head; none when empty.

    Returns:
        ``path``.
    """
    head = f"<meta charset='utf-8'><title>{html.escape(title)}</title>"
    if style:
        head += f"<style>{style}</style>"
    path.write_text(f"<html><head>{head}</head><body>{body}</body></html>")
    return path


def images(paths: Iterable[Path], attributes: str = "style='max-width:100%'") -> str:
    """``<img>`` elements for PNGs beside the page, each with ``attributes``."""
    return "".join(f"<img src='{p.name}' {attributes}>" for p in paths)


def header_cells(names: Sequence[str]) -> str:
    """A table's header cells, escaped."""
    return "".join(f"<th>{html.escape(n)}</th>" for n in names)
