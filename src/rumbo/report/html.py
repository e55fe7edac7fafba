"""Small HTML builders for one self-contained page: inline style, images as data URIs,
and a content-security policy that forbids every network request."""

from __future__ import annotations

import base64
import html
from collections.abc import Iterable, Sequence

__all__ = [
    "page",
    "section",
    "table",
    "figure",
    "pre",
    "paragraph",
    "items",
    "escape",
    "verdict_badge",
    "CONTENT_SECURITY_POLICY",
]

#: The page may load nothing: images are ``data:`` URIs and the style is inline.
CONTENT_SECURITY_POLICY = "default-src 'none'; img-src data:; style-src 'unsafe-inline'"

_STYLE = """
body { font-family: system-ui, sans-serif; max-width: 62rem; margin: 2rem auto; padding: 0 1rem; color: #222;
  overflow-wrap: break-word; }
h1 { margin-bottom: 0.2rem; } h2 { border-bottom: 1px solid #ccc; padding-bottom: 0.2rem; margin-top: 2.2rem; }
table { border-collapse: collapse; margin: 0.6rem 0; max-width: 100%; }
td, th { border: 1px solid #ddd; padding: 0.25rem 0.6rem; vertical-align: top; text-align: left; }
th { background: #f4f4f4; }
td { overflow-wrap: break-word; } td.long { overflow-wrap: anywhere; }
td.number { font-family: ui-monospace, monospace; }
.verdict { font-weight: bold; padding: 0.1rem 0.5rem; border-radius: 0.3rem; white-space: nowrap; }
.good { background: #d9f2d9; color: #185c18; } .marginal { background: #fff1c2; color: #6b4e00; }
.poor { background: #fbd3d0; color: #8a1710; }
figure { display: inline-block; margin: 0.4rem; vertical-align: top; width: calc(50% - 1rem); }
@media (max-width: 50rem) { figure { width: 100%; } }
#figure-heading-error-over-time { width: calc(100% - 1rem); }
figure img { max-width: 100%; height: auto; border: 1px solid #eee; }
figcaption { font-size: 0.9rem; color: #555; max-width: 36rem; }
pre { background: #f6f6f6; padding: 0.6rem; font-size: 0.85rem; white-space: pre-wrap; overflow-wrap: anywhere; }
nav a { margin-right: 0.8rem; }
"""


def escape(text: object) -> str:
    """HTML-escape any value's text."""
    return html.escape(str(text), quote=True)


def page(title: str, body: Iterable[str]) -> str:
    """A complete HTML5 document."""
    return (
        '<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        f'<meta http-equiv="Content-Security-Policy" content="{CONTENT_SECURITY_POLICY}">\n'
        '<meta name="viewport" content="width=device-width, initial-scale=1">\n'
        f"<title>{escape(title)}</title>\n<style>{_STYLE}</style>\n</head>\n<body>\n"
        + "\n".join(body)
        + "\n</body>\n</html>\n"
    )


def section(identifier: str, heading: str, body: Iterable[str]) -> str:
    """``<section id=...>`` with an ``<h2>``."""
    return f'<section id="{escape(identifier)}">\n<h2>{escape(heading)}</h2>\n' + "\n".join(body) + "\n</section>"


def paragraph(text: str, *, raw: bool = False) -> str:
    """A ``<p>``; ``raw`` keeps already-built HTML."""
    return f"<p>{text if raw else escape(text)}</p>"


def items(texts: Sequence[str]) -> str:
    """A bulleted list of plain texts."""
    return "<ul>\n" + "\n".join(f"<li>{escape(text)}</li>" for text in texts) + "\n</ul>"


#: Words longer than this may wrap anywhere in a table's cell (see :func:`table`).
LONG_WORD = 24


def table(
    header: Sequence[str], rows: Iterable[Sequence[str]], *, numeric: Sequence[int] = (), raw: Sequence[int] = ()
) -> str:
    """A table; ``numeric`` columns are monospaced, ``raw`` columns hold HTML already.

    Cells wrap between words; a cell with a word longer than :data:`LONG_WORD` characters (a path,
    a hash) may also wrap inside it (class ``long``), so that no table is wider than the page.
    """
    lines = ["<table>", "<tr>" + "".join(f"<th>{escape(cell)}</th>" for cell in header) + "</tr>"]
    for row in rows:
        cells = []
        for column, cell in enumerate(row):
            classes = ["number"] if column in numeric else []
            if column not in raw and any(len(word) > LONG_WORD for word in str(cell).split()):
                classes.append("long")
            css = f' class="{" ".join(classes)}"' if classes else ""
            cells.append(f"<td{css}>{cell if column in raw else escape(cell)}</td>")
        lines.append("<tr>" + "".join(cells) + "</tr>")
    lines.append("</table>")
    return "\n".join(lines)


def figure(png: bytes, identifier: str, caption: str) -> str:
    """An ``<img>`` with the PNG embedded as a base64 data URI, and its caption."""
    data = base64.b64encode(png).decode("ascii")
    return (
        f'<figure id="figure-{escape(identifier)}">\n<img src="data:image/png;base64,{data}" '
        f'alt="{escape(caption)}">\n<figcaption>{escape(caption)}</figcaption>\n</figure>'
    )


def pre(text: str, identifier: str | None = None) -> str:
    """Preformatted text."""
    attribute = f' id="{escape(identifier)}"' if identifier else ""
    return f"<pre{attribute}><code>{escape(text)}</code></pre>"


def verdict_badge(verdict: str) -> str:
    """A coloured verdict word (``good``, ``marginal``, ``poor``)."""
    return f'<span class="verdict {escape(verdict)}">{escape(verdict)}</span>' if verdict else ""
