"""A :class:`~auvctl.report.document.Document` as one self-contained HTML page (no script, no dependency).

Every text is escaped with :func:`html.escape`; a better cell is ``<strong>``, a dim one (a run
that did not complete) has class ``dim``; figures are ``<img>`` tags with their pixel size.
"""

from __future__ import annotations

import html

from auvctl.report.document import (
    Align,
    Block,
    BulletList,
    Cell,
    Code,
    Document,
    Figure,
    Heading,
    Inline,
    Paragraph,
    Quote,
    Table,
)

STYLE = (
    "body{font-family:sans-serif;max-width:60em;margin:2em auto;padding:0 1em}"
    "table{border-collapse:collapse;font-size:0.85em}td,th{border:1px solid #ccc;padding:2px 6px}"
    ".r{text-align:right}.dim{color:#999}blockquote{color:#555;border-left:3px solid #ccc;"
    "margin-left:0;padding-left:1em}img{max-width:100%;height:auto}"
)


def _e(text: str) -> str:
    return html.escape(text, quote=True)


def inlines(parts: tuple[Inline, ...]) -> str:
    """A run of text and code spans.

    Parameters
    ----------
    parts : tuple of (str or Code)
        The inlines; strings are escaped, :class:`~auvctl.report.document.Code` parts become
        ``<code>`` elements.

    Returns
    -------
    str
        The parts' HTML, concatenated.
    """
    return "".join(f"<code>{_e(p.text)}</code>" if isinstance(p, Code) else _e(p) for p in parts)


def _cell(c: Cell, align: Align) -> str:
    cls = " ".join(k for k, on in (("r", align is Align.RIGHT), ("dim", c.dim)) if on)
    attr = f' class="{cls}"' if cls else ""
    text = f"<strong>{_e(c.text)}</strong>" if c.better and c.text else _e(c.text)
    return f"<td{attr}>{text}</td>"


def _table(t: Table) -> str:
    right = ' class="r"'
    head = "".join(f"<th{right if a is Align.RIGHT else ''}>{_e(h)}</th>" for h, a in zip(t.head, t.align))
    rows = "\n".join("<tr>" + "".join(_cell(c, a) for c, a in zip(row, t.align)) + "</tr>" for row in t.rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>\n{rows}\n</tbody></table>"


def block(b: Block) -> str:
    """One block as HTML.

    Parameters
    ----------
    b : Block
        A heading, paragraph, quote, bullet list, table or figure.

    Returns
    -------
    str
        Its element: ``<h1>``...``<h6>``, ``<p>``, ``<blockquote>``, ``<ul>``, ``<table>`` (better
        cells ``<strong>``, dim ones of class ``dim``), or a ``<figure>`` with a sized ``<img>``.

    Raises
    ------
    TypeError
        ``b`` is not one of the block types.
    """
    if isinstance(b, Heading):
        return f"<h{b.level}>{_e(b.text)}</h{b.level}>"
    if isinstance(b, Paragraph):
        return f"<p>{inlines(b.parts)}</p>"
    if isinstance(b, Quote):
        return f"<blockquote>{_e(b.text)}</blockquote>"
    if isinstance(b, BulletList):
        return "<ul>" + "".join(f"<li>{inlines(item)}</li>" for item in b.items) + "</ul>"
    if isinstance(b, Table):
        return _table(b)
    if isinstance(b, Figure):
        return f'<figure><img src="{_e(b.src)}" alt="{_e(b.alt)}" width="{b.width}" height="{b.height}"></figure>'
    raise TypeError(f"not a block: {type(b).__name__}")


def render_html(doc: Document) -> str:
    """The document as an HTML page, ending with a newline.

    Parameters
    ----------
    doc : Document
        The report (:func:`~auvctl.report.contents.report_document`); its ``title`` is the page's
        ``<title>``.

    Returns
    -------
    str
    """
    out = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f"<title>{_e(doc.title)}</title>",
        f"<style>{STYLE}</style>",
        "</head><body>",
        *(block(b) for b in doc.blocks),
        "</body></html>",
    ]
    return "\n".join(out) + "\n"


__all__ = ["STYLE", "block", "inlines", "render_html"]
