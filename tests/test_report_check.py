"""The report as a reader reads it (issue 35): findings first, long tables out of the print
(folded in the HTML, one line and a CSV in the PDF), failing checks marked, and the reader's
check of the rendered pair (study.report_check: page count and text by poppler, the layout in
headless Chromium, every figure and linked file). The Chromium and poppler parts are skipped
where the programs are absent (``apt install chromium poppler-utils``; .ci/run installs them).
"""

import re
import shutil

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402

from study import render, report_check  # noqa: E402
from study.render import Section  # noqa: E402

POPPLER = shutil.which("pdfinfo") and shutil.which("pdftotext")
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")

FINDINGS = [
    "On the measured trace the stabilised method scores -9.9 % / 100 Pa and the original "
    "-12.7 % / 123 Pa.",
    "About 10 % of the measured mean is a dry-phase offset that no simulation has.",
    "Still water: the time-mean probe error is 0.099 of rho g d, against a 2 % tolerance.",
]


def _sections(folder, findings=FINDINGS, rows=60, link=None):
    fig, ax = plt.subplots(figsize=(5, 2.5))
    ax.plot([0, 1], [1, 0])
    png = folder / "fig.png"
    fig.savefig(png, dpi=60)
    plt.close(fig)
    checks = pd.DataFrame(
        {
            "check": ["still water error", "dam-break noise ratio"],
            "method": ["stabilised", "stabilised"],
            "value": [0.099, 0.2],
            "tolerance": ["<= 0.02", "<= 0.333"],
            "verdict": ["FAIL", "PASS"],
        }
    )
    long = pd.DataFrame({"case": ["dambreak"] * rows, "value": np.arange(rows, dtype=float)})
    paragraphs = ["Every number is read from the tables. See Figure 1."]
    if link:
        paragraphs.append("See the file.")
    headline = Section(
        "Headline",
        paragraphs,
        [("Checks", checks), ("Verdict per case", long)],
        [(str(png), "The trace against the measurement.")],
        findings=list(findings),
        summary_tables={"Checks", "Verdict per case"},
    )
    detail = Section("Convergence", ["Rows."], [("Observed order", long), ("Short", checks)])
    return [headline, detail]


def _write(folder, sections, link=None):
    html_path, pdf_path = folder / "study.html", folder / "study.pdf"
    render.write_tables(sections, folder)
    document = render.html_document(sections, "Study (test)")
    if link:
        document = document.replace("See the file.", f"See <a href='{link}'>the file</a>.")
    html_path.write_text(document, encoding="utf-8")
    rendered = render.render_pdf(document)
    rendered.write_pdf(pdf_path)
    return html_path, pdf_path, document


def test_long_tables_fold_in_the_html_and_name_their_csv_in_the_print(tmp_path):
    sections = _sections(tmp_path)
    html_path, _, document = _write(tmp_path, sections)
    # the summary table of 60 rows is printed; the detail section's 60 rows are folded
    assert sections[0].printed("Verdict per case", sections[0].tables[1][1])
    assert not sections[1].printed("Observed order", sections[1].tables[0][1])
    assert render.long_tables(sections) == [("Observed order", sections[1].tables[0][1])]
    assert document.count("<details class='long'>") == 1
    ref = re.search(r"<p class='long-ref'>(.*?)</p>", document).group(1)
    assert "60 rows" in ref and "reports/data/tables/observed_order.csv" in ref
    written = pd.read_csv(tmp_path / "data" / "tables" / "observed_order.csv")
    assert written["value"].tolist() == list(range(60))
    # the print hides the fold and shows the one line instead
    assert re.search(r"@media print\{[^@]*details\.long\{display:none\}", render.STYLE, re.S)


def test_a_failing_check_row_is_marked_and_the_findings_lead(tmp_path):
    document = render.html_document(_sections(tmp_path), "Study (test)")
    rows = re.findall(r"<tr( class='fail')?><td class='text'>([^<]*)</td>", document)
    marked = {name for css, name in rows if css}
    assert "still water error" in marked and "dam-break noise ratio" not in marked
    assert report_check.findings(document) == FINDINGS
    # the findings come before the section's tables
    assert document.index("class='findings'") < document.index("Table 1. Checks")


def test_a_finding_is_a_sentence_with_numbers():
    assert all(report_check.is_sentence_with_numbers(f) for f in FINDINGS)
    assert report_check.carries_score(FINDINGS[0])
    assert not any(report_check.carries_score(f) for f in FINDINGS[1:])
    assert not report_check.is_sentence_with_numbers("Verdict per case")
    assert not report_check.is_sentence_with_numbers("The stabilised method is the best one.")


def test_figure_and_link_problems_are_found(tmp_path):
    sections = _sections(tmp_path, link="figures/missing.gif")
    html_path, _, document = _write(tmp_path, sections, link="figures/missing.gif")
    problems = report_check.figure_problems(document, tmp_path)
    assert problems == ["the report links figures/missing.gif, which does not exist beside it"]
    bad = document.replace("See Figure 1.", "See Figure 7.")
    assert "the text names Figure 7" in " ".join(report_check.figure_problems(bad, tmp_path))


@pytest.mark.skipif(not POPPLER, reason="pdfinfo / pdftotext absent: apt install poppler-utils")
def test_the_rendered_pair_passes_and_the_page_limit_fails(tmp_path):
    html_path, pdf_path, _ = _write(tmp_path, _sections(tmp_path))
    problems, notes = report_check.check_report(html_path, pdf_path)
    assert problems == [], problems
    pages = report_check.pdf_pages(pdf_path)
    assert 2 <= pages <= 4 and f"pdf pages: {pages} (at most 20)" in notes
    problems, _ = report_check.check_report(html_path, pdf_path, max_pages=1)
    assert f"the PDF has {pages} pages, more than 1" in problems


@pytest.mark.skipif(not POPPLER, reason="pdfinfo / pdftotext absent: apt install poppler-utils")
def test_a_headline_without_sentences_fails(tmp_path):
    sections = _sections(tmp_path, findings=["Verdict per case"])
    html_path, pdf_path, _ = _write(tmp_path, sections)
    problems, _ = report_check.check_report(html_path, pdf_path)
    assert "the headline has 1 findings, fewer than 3" in problems
    assert any(p.startswith("a finding is not a sentence") for p in problems)


@pytest.mark.skipif(not POPPLER, reason="pdfinfo / pdftotext absent: apt install poppler-utils")
def test_a_scored_report_must_state_its_scores(tmp_path):
    sections = _sections(tmp_path, findings=FINDINGS[1:] + [FINDINGS[1]])
    sections[1].tables.append(
        (report_check.SCORES_TABLE + " (ensemble medians)", sections[0].tables[0][1])
    )
    html_path, pdf_path, _ = _write(tmp_path, sections)
    problems, _ = report_check.check_report(html_path, pdf_path)
    assert any("no finding states the scores" in p for p in problems), problems
    sections = _sections(tmp_path)
    sections[1].tables.append(
        (report_check.SCORES_TABLE + " (ensemble medians)", sections[0].tables[0][1])
    )
    html_path, pdf_path, _ = _write(tmp_path, sections)
    assert report_check.check_report(html_path, pdf_path)[0] == []


@pytest.mark.skipif(CHROMIUM is None, reason="chromium absent: apt install chromium")
def test_chromium_draws_every_image_and_no_shown_table_is_too_wide(tmp_path):
    html_path, _, document = _write(tmp_path, _sections(tmp_path))
    counts = report_check.browser_counts(document)
    # the folded table is not laid out; the three printed ones are
    assert counts == {"tables": 3, "wide": 0, "images": 1, "broken": 0}
