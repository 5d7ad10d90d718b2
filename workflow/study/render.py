"""Rendering of the study report: one HTML document, typeset to PDF by WeasyPrint.

The HTML page and the PDF carry the same content because the PDF *is* the HTML page, laid out
for print by WeasyPrint (the same document string, the print rules of its style sheet: A4
pages numbered "page k of n", landscape pages for wide tables, a page break before each
section with figures or wide tables; a section of text and short tables runs on).
:func:`html_document` numbers the sections, figures and tables, writes the contents list, and
collects every "MISSING:" paragraph of the sections into one list at the top, after the
headline section.

A long table (more than :data:`PRINT_ROWS` rows, unless its section keeps it as a summary
table) is not printed: the HTML shows it as a collapsible section, the PDF gives one line that
names its CSV file under ``reports/data/tables/`` (:func:`write_tables` writes them), so that the
PDF stays a document a reader reads. Findings (``Section.findings``) are sentences in a list at
the top of their section. A table row holding a ``FAIL`` cell is marked (class ``fail``: red).

Tables are made to fit: numbers are rounded to 4 significant digits (integral values without a
decimal point), column names may break after ``_`` and ``.``, a table with more than
:data:`PORTRAIT_COLUMNS` columns goes on a landscape page, and one with more than
:data:`LANDSCAPE_COLUMNS` is split into column groups that repeat its leading key columns.
:func:`overflowing_tables` checks the PDF's layout: a table box wider than its page's content
box is a defect, and the workflow's report rule and the tests fail on one.
"""

from __future__ import annotations

import base64
import html
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

#: a table with more columns goes on a landscape page
PORTRAIT_COLUMNS = 9
#: a table with more columns is split into column groups (each on a landscape page)
LANDSCAPE_COLUMNS = 12
#: columns that identify a row; repeated in every column group of a split table
KEY_COLUMNS = ("case", "method", "l0_mm", "impact", "statistic", "run", "test")
#: a table with more rows is left out of the print (the HTML folds it, the PDF names its CSV)
PRINT_ROWS = 20
#: where :func:`write_tables` writes the long tables, relative to the report's folder
TABLES_FOLDER = "data/tables"
#: a cell with this text marks its row as a failed check
FAIL = "FAIL"

MISSING = "MISSING:"


@dataclass
class Section:
    """One report section: a title, paragraphs, tables (title, DataFrame) and figures (PNG
    path, caption); ``appendix`` sections come last, lettered instead of numbered."""

    title: str
    paragraphs: list[str] = field(default_factory=list)
    tables: list[tuple[str, pd.DataFrame]] = field(default_factory=list)
    figures: list[tuple[str, str]] = field(default_factory=list)
    #: (GIF path, caption): embedded (the PDF shows the first frame) and linked by the path
    #: relative to the report's folder
    animations: list[tuple[str, str]] = field(default_factory=list)
    appendix: bool = False
    #: sentences with their numbers, listed at the top of the section
    findings: list[str] = field(default_factory=list)
    #: names of tables printed whatever their length (the section's summary tables)
    summary_tables: set[str] = field(default_factory=set)
    #: the figures before the tables (the headline's key figures)
    figures_first: bool = False

    def printed(self, name: str, table: pd.DataFrame) -> bool:
        """Whether a table goes into the print (the PDF), or only into the HTML and a CSV."""
        return name in self.summary_tables or len(table) <= PRINT_ROWS


STYLE = """
body{font-family:'DejaVu Sans',sans-serif;max-width:1100px;margin:2em auto;line-height:1.4;
  color:#222}
h1{margin-bottom:0.2em}h2{border-bottom:1px solid #ccc;padding-bottom:0.1em;margin-top:1.6em}
ul.contents{columns:2;font-size:14px;list-style:none;padding-left:0.5em}
table{border-collapse:collapse;font-size:12px;margin:0.3em 0 1.2em}
caption{caption-side:top;text-align:left;font-weight:bold;font-size:13px;padding:0.3em 0}
td,th{border:1px solid #bbb;padding:2px 5px;text-align:right;vertical-align:top}
th{background:#eee;font-weight:600}
td.text{text-align:left}
ul.missing{background:#fff3cd;padding:0.6em 0.6em 0.6em 2em;border:1px solid #e0c36a}
ul.missing li{margin:0.25em 0}
ul.findings li{margin:0.3em 0}
tr.fail td{background:#f8d7da;color:#721c24;font-weight:600}
details.long{margin:0.3em 0 1em}details.long summary{cursor:pointer;font-weight:bold;
  font-size:13px}
p.long-ref{display:none}div.scroll{overflow-x:auto}
figure{margin:1em 0;break-inside:avoid}
figcaption{font-size:13px;color:#333}img{max-width:100%}
@page{size:A4;margin:14mm 11mm 16mm 11mm;
  @bottom-center{content:"page " counter(page) " of " counter(pages);font-size:8pt;color:#555;
  font-family:'DejaVu Sans',sans-serif}}
@page wide{size:A4 landscape}
@media print{
  body{max-width:none;margin:0;font-size:9pt}
  section{break-before:page}
  section.flow{break-before:auto}
  section:first-of-type{break-before:auto}
  ul.contents{font-size:9pt}
  table{font-size:6.5pt}
  caption{font-size:8pt}
  figcaption{font-size:8pt}
  section.wide{page:wide}
  details.long{display:none}
  p.long-ref{display:block;font-size:8pt;margin:0.15em 0}
  thead{display:table-header-group}
  tr{break-inside:avoid}
}
"""


def format_value(value) -> str:
    """A table cell: floats to 4 significant digits (an integral value without decimals),
    NaN and None empty."""
    if value is None:
        return ""
    if isinstance(value, (float, np.floating)):
        if not np.isfinite(value):
            return ""
        if float(value).is_integer() and abs(value) < 1e9:
            return f"{int(value)}"
        return f"{value:.4g}"
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    return str(value)


def _header(name: str) -> str:
    # a long column name may break after _ and . (zero-width space), so it needs no more
    # width than its longest part
    text = html.escape(str(name).removeprefix("metric.").removeprefix("stability."))
    return re.sub(r"([_.])", "\\1&#8203;", text)


def column_groups(table: pd.DataFrame) -> list[pd.DataFrame]:
    """The table itself, or column groups of at most :data:`LANDSCAPE_COLUMNS` columns that
    each repeat the leading key columns (:data:`KEY_COLUMNS`) of the table."""
    if table.shape[1] <= LANDSCAPE_COLUMNS:
        return [table]
    keys = [c for c in table.columns[:4] if c in KEY_COLUMNS]
    rest = [c for c in table.columns if c not in keys]
    width = LANDSCAPE_COLUMNS - len(keys)
    return [table[keys + rest[i : i + width]] for i in range(0, len(rest), width)]


def table_html(table: pd.DataFrame, caption: str) -> str:
    """One ``<table>`` with its numbered caption."""
    head = "".join(f"<th>{_header(c)}</th>" for c in table.columns)
    rows = []
    for record in table.itertuples(index=False):
        cells = []
        for value in record:
            text = format_value(value)
            numeric = isinstance(value, (int, float, np.integer, np.floating, bool, np.bool_))
            css = "" if numeric else " class='text'"
            cells.append(f"<td{css}>{html.escape(text)}</td>")
        failed = any(str(value) == FAIL for value in record)
        rows.append(("<tr class='fail'>" if failed else "<tr>") + "".join(cells) + "</tr>")
    body = (
        f"<table><caption>{caption}</caption><thead><tr>{head}</tr></thead>"
        f"<tbody>{''.join(rows)}</tbody></table>"
    )
    return body


def table_file(name: str) -> str:
    """The CSV file of a long table, relative to the report's folder."""
    slug = re.sub(r"[^a-z0-9]+", "_", name.lower()).strip("_")[:60]
    return f"{TABLES_FOLDER}/{slug}.csv"


def long_tables(sections: list[Section]) -> list[tuple[str, pd.DataFrame]]:
    """The tables left out of the print, (name, table), in report order."""
    return [
        (name, table)
        for section in sections
        for name, table in section.tables
        if not section.printed(name, table)
    ]


def write_tables(sections: list[Section], folder: str | Path) -> list[Path]:
    """Write every long table (:func:`long_tables`) to its CSV (:func:`table_file`) under the
    report's folder; returns the paths written."""
    written = []
    for name, table in long_tables(sections):
        path = Path(folder) / table_file(name)
        path.parent.mkdir(parents=True, exist_ok=True)
        table.to_csv(path, index=False)
        written.append(path)
    return written


def _anchor(label: str) -> str:
    return "s-" + re.sub(r"[^a-z0-9]+", "-", label.lower()).strip("-")


def html_document(sections: list[Section], title: str) -> str:
    """The report as one self-contained HTML document (PNG figures inlined as base64)."""
    main = [s for s in sections if not s.appendix]
    appendix = [s for s in sections if s.appendix]
    labels = [str(k) for k in range(1, len(main) + 1)]
    labels += [f"Appendix {chr(ord('A') + k)}" for k in range(len(appendix))]
    ordered = main + appendix
    missing = [
        p.removeprefix(MISSING).strip()
        for s in ordered
        for p in s.paragraphs
        if p.startswith(MISSING)
    ]
    parts = [
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>",
        f"<title>{html.escape(title)}</title><style>{STYLE}</style></head><body>",
        f"<h1>{html.escape(title)}</h1>",
        "<nav><h2>Contents</h2><ul class='contents'>",
    ]
    for label, section in zip(labels, ordered, strict=True):
        parts.append(
            f"<li><a href='#{_anchor(section.title)}'>{html.escape(label)} "
            f"{html.escape(section.title)}</a></li>"
        )
    parts.append("</ul></nav>")
    figure_number = table_number = 0
    for k, (label, section) in enumerate(zip(labels, ordered, strict=True)):
        # a section with a wide table is laid out on landscape pages as a whole, so that its
        # heading and text stay with its tables
        wide = any(
            t.shape[1] > PORTRAIT_COLUMNS and section.printed(n, t) for n, t in section.tables
        )
        css = "wide" if wide else "portrait"
        # a portrait section of text and short tables runs on after the one before it
        if not wide and not section.figures and not section.animations:
            css += " flow"
        parts.append(f"<section class='{css}'>")
        parts.append(
            f"<h2 id='{_anchor(section.title)}'>{html.escape(label)} "
            f"{html.escape(section.title)}</h2>"
        )
        if section.findings:
            parts.append("<ul class='findings'>")
            parts += [f"<li>{html.escape(item)}</li>" for item in section.findings]
            parts.append("</ul>")
        for paragraph in section.paragraphs:
            if not paragraph.startswith(MISSING):
                parts.append(f"<p>{html.escape(paragraph)}</p>")
        tables, table_number = _tables_html(section, table_number)
        figures, figure_number = _figures_html(section, figure_number)
        if k == 0 and missing:
            tables.append("<h3>What is missing</h3><ul class='missing'>")
            tables += [f"<li>{html.escape(item)}</li>" for item in missing]
            tables.append("</ul>")
        parts += figures + tables if section.figures_first else tables + figures
        parts.append("</section>")
    parts.append("</body></html>")
    return "\n".join(parts)


def _tables_html(section: Section, number: int) -> tuple[list[str], int]:
    """The section's tables, numbered from ``number + 1``: printed ones split into column
    groups, long ones folded (HTML) with their one-line CSV reference (print)."""
    parts = []
    for name, table in section.tables:
        if not section.printed(name, table):
            number += 1
            title = f"Table {number}. {html.escape(name)}"
            where = html.escape(f"reports/{table_file(name)}")
            link = f"<a href='{html.escape(table_file(name))}'>{where}</a>"
            size = f"{len(table)} rows, {table.shape[1]} columns"
            parts.append(
                f"<details class='long'><summary>{title} ({size}; CSV: {link})</summary>"
                f"<div class='scroll'>{table_html(table, title)}</div></details>"
                f"<p class='long-ref'>{title}: {size}, in the HTML report and in {where}.</p>"
            )
            continue
        for group in column_groups(table):
            number += 1
            parts.append(table_html(group, f"Table {number}. {html.escape(name)}"))
    return parts, number


def _figures_html(section: Section, number: int) -> tuple[list[str], int]:
    """The section's figures and animations, embedded and numbered from ``number + 1``."""
    parts = []
    for png, caption in section.figures:
        number += 1
        data = base64.b64encode(Path(png).read_bytes()).decode("ascii")
        parts.append(
            f"<figure id='figure-{number}'><img src='data:image/png;base64,{data}' "
            f"alt='Figure {number}'><figcaption><b>Figure {number}.</b> "
            f"{html.escape(caption)}</figcaption></figure>"
        )
    for gif, caption in section.animations:
        number += 1
        data = base64.b64encode(Path(gif).read_bytes()).decode("ascii")
        link = html.escape(f"figures/{Path(gif).name}")
        parts.append(
            f"<figure id='figure-{number}'><img src='data:image/gif;base64,{data}' "
            f"alt='Figure {number}'><figcaption><b>Figure {number}.</b> "
            f"{html.escape(caption)} Animation: <a href='{link}'>{link}</a> (the PDF "
            "shows its first frame).</figcaption></figure>"
        )
    return parts, number


def write_html(sections: list[Section], title: str, path: str | Path) -> str:
    """Write the report's HTML page; returns the document."""
    document = html_document(sections, title)
    Path(path).write_text(document, encoding="utf-8")
    return document


def render_pdf(document: str):
    """The WeasyPrint layout of the document for print (``weasyprint.Document``)."""
    import weasyprint

    return weasyprint.HTML(string=document).render()


def write_pdf(sections: list[Section], title: str, path: str | Path) -> None:
    """Typeset the same HTML document to PDF (WeasyPrint); fails on a table wider than its
    page (:func:`overflowing_tables`), leaving no PDF behind."""
    rendered = render_pdf(html_document(sections, title))
    problems = overflowing_tables(rendered)
    if problems:
        raise ValueError("report tables wider than their page: " + "; ".join(problems))
    rendered.write_pdf(path)


def _boxes(box):
    yield box
    for child in getattr(box, "children", []) or []:
        yield from _boxes(child)


def overflowing_tables(rendered) -> list[str]:
    """Tables of a WeasyPrint layout wider than their page's content box (1 px tolerance):
    ``"page k: <caption> (w px > c px)"`` for each."""
    problems = []
    for number, page in enumerate(rendered.pages, start=1):
        root = page._page_box
        content = root.width  # the page box's content width (page size less the margins)
        left = root.content_box_x()
        for box in _boxes(root):
            if type(box).__name__ != "TableBox":
                continue
            right = box.border_box_x() + box.border_width()
            if right - left > content + 1.0:
                caption = _caption_text(box)
                problems.append(
                    f"page {number}: {caption} ({right - left:.0f} px > {content:.0f} px)"
                )
    return problems


def _caption_text(table_box) -> str:
    wrapper = getattr(table_box, "element", None)
    if wrapper is not None:
        caption = wrapper.find("caption") if hasattr(wrapper, "find") else None
        if caption is not None:
            return "".join(caption.itertext())[:60]
    return "table"
