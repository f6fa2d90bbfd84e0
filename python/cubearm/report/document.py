"""The run report: report.md and a self-contained report.html (figures embedded).

The Markdown is the small subset this package writes (headings, paragraphs, lists, pipe tables,
images), so the HTML conversion is a few lines here rather than another dependency. A line
``<!-- cubearm:NAME -->`` (invisible in the Markdown) is replaced in the HTML by the block
``NAME`` given to :func:`to_html` (the interactive 3D view).
"""

from __future__ import annotations

import base64
import html
import re
from pathlib import Path

from .._io import write_atomic

_IMG = re.compile(r"!\[([^\]]*)\]\(([^)]+)\)")
_BLOCK = re.compile(r"<!-- cubearm:([\w-]+) -->")


def _inline(text: str) -> str:
    t = html.escape(text)
    t = re.sub(r"\*\*(.+?)\*\*", r"<b>\1</b>", t)
    return re.sub(r"`(.+?)`", r"<code>\1</code>", t)


def to_html(markdown: str, folder: Path, title: str, blocks: dict[str, str] | None = None) -> str:
    """Converts the report's Markdown to HTML, embedding each image file found in ``folder`` and
    each HTML block of ``blocks`` at its ``<!-- cubearm:NAME -->`` line."""
    out = [f"<!doctype html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title>",
           "<style>body{font-family:sans-serif;max-width:1000px;margin:2em auto;padding:0 1em}"
           "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:2px 6px;font-size:90%}"
           "img{max-width:100%}</style></head><body>"]
    lines = markdown.splitlines()
    i = 0
    while i < len(lines):
        line = lines[i]
        if line.startswith("#"):
            level = len(line) - len(line.lstrip("#"))
            out.append(f"<h{level}>{_inline(line[level:].strip())}</h{level}>")
        elif line.startswith("|"):
            rows = []
            while i < len(lines) and lines[i].startswith("|"):
                cells = [c.strip() for c in lines[i].strip().strip("|").split("|")]
                if not all(set(c) <= set("-: ") for c in cells):
                    rows.append(cells)
                i += 1
            out.append("<table>")
            for k, cells in enumerate(rows):
                tag = "th" if k == 0 else "td"
                out.append("<tr>" + "".join(f"<{tag}>{_inline(c)}</{tag}>" for c in cells) + "</tr>")
            out.append("</table>")
            continue
        elif _BLOCK.fullmatch(line.strip()):
            m = _BLOCK.fullmatch(line.strip())
            assert m is not None
            if blocks and m.group(1) in blocks:
                out.append(blocks[m.group(1)])
        elif _IMG.fullmatch(line.strip()):
            m = _IMG.fullmatch(line.strip())
            assert m is not None
            f = folder / m.group(2)
            if f.exists():
                data = base64.b64encode(f.read_bytes()).decode()
                out.append(f"<p><img alt='{html.escape(m.group(1))}' src='data:image/png;base64,{data}'></p>")
        elif line.startswith("- "):
            out.append("<ul>")
            while i < len(lines) and lines[i].startswith("- "):
                out.append(f"<li>{_inline(lines[i][2:])}</li>")
                i += 1
            out.append("</ul>")
            continue
        elif line.strip():
            out.append(f"<p>{_inline(line)}</p>")
        i += 1
    out.append("</body></html>")
    return "\n".join(out)


def write_report(folder: Path, markdown: str, title: str = "cubearm report",
                 blocks: dict[str, str] | None = None) -> tuple[Path, Path]:
    """Writes ``report.md`` and ``report.html`` (with ``blocks``, see :func:`to_html`) into
    ``folder`` (each whole or not at all)."""
    md = write_atomic(folder / "report.md", markdown)
    page = write_atomic(folder / "report.html", to_html(markdown, folder, title, blocks))
    return md, page
