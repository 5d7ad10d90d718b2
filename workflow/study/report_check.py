"""The study report checked as a reader meets it: the PDF's page count and text (poppler's
``pdfinfo`` and ``pdftotext``), the HTML as headless Chromium renders it (every image drawn,
no table wider than the window), the headline's findings as sentences with their numbers, and
every figure and file the report refers to.

:func:`check_report` returns the problems found (empty: the report passes) and the notes of
what it measured; ``python -m study.report_check reports/study.html reports/study.pdf`` prints
them and exits 1 on a problem. The workflow's ``check_report`` rule runs it on every study.
A check whose program is absent (Debian packages ``chromium``, ``poppler-utils``) is skipped
and named in the notes.
"""

from __future__ import annotations

import argparse
import base64
import html as html_lib
import io
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

#: the PDF of a study is a document a reader reads: at most this many pages
MAX_PAGES = 20
#: the headline states at least this many findings
MIN_FINDINGS = 3

CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--window-size=1280,900",
    "--virtual-time-budget=8000",
    "--dump-dom",
]

#: measures, in the browser, each table's right edge against the window and each image
BROWSER_CHECK = """<script>
window.addEventListener('load', () => {
  const width = document.documentElement.clientWidth;
  const shown = [...document.querySelectorAll('table')]
    .filter(t => t.closest('details:not([open])') === null);
  const wide = shown.filter(t => t.getBoundingClientRect().right > width + 1).length;
  const broken = [...document.querySelectorAll('img')]
    .filter(i => !(i.complete && i.naturalWidth > 0)).length;
  const pre = document.createElement('pre');
  pre.id = 'check';
  pre.textContent = `tables ${shown.length} wide ${wide} ` +
    `images ${document.querySelectorAll('img').length} broken ${broken}`;
  document.body.appendChild(pre);
});
</script></body>"""


def findings(document: str) -> list[str]:
    """The headline's findings: the items of the first ``<ul class='findings'>``, as text."""
    match = re.search(r"<ul class='findings'>(.*?)</ul>", document, re.S)
    if not match:
        return []
    items = re.findall(r"<li>(.*?)</li>", match.group(1), re.S)
    return [html_lib.unescape(re.sub(r"<[^>]+>", "", item)).strip() for item in items]


def is_sentence_with_numbers(text: str) -> bool:
    """A finding: a sentence (a capital or digit first, a full stop last, at least eight
    words) that carries a number."""
    return bool(
        re.match(r"[A-Z0-9]", text)
        and text.rstrip().endswith(".")
        and len(text.split()) >= 8
        and re.search(r"\d", text)
    )


#: the caption of the report's table of scores against the measured trace (study.report)
SCORES_TABLE = "Scores against the measured trace"


def carries_score(text: str) -> bool:
    """Whether a finding states a score on the measured trace: the word 'measured', an
    impulse error in per cent and an RMS difference in Pa."""
    return bool(
        "measured" in text
        and re.search(r"[-+]\d+(\.\d+)? ?%", text)
        and re.search(r"\d+ Pa\b", text)
    )


def figure_problems(document: str, folder: Path) -> list[str]:
    """Every embedded image decodes, every 'Figure N' the text names exists, every file the
    report links (an animation, a table's CSV) exists beside the report."""
    from PIL import Image

    problems = []
    numbers = {int(n) for n in re.findall(r"<figure id='figure-(\d+)'>", document)}
    for kind, data in re.findall(r"src='data:image/(png|gif);base64,([^']+)'", document):
        try:
            Image.open(io.BytesIO(base64.b64decode(data))).verify()
        except Exception as error:  # noqa: BLE001 (any decoding error is the problem)
            problems.append(f"an embedded {kind} image does not decode: {error}")
    text = re.sub(r"<[^>]+>", " ", document)
    for named in sorted({int(n) for n in re.findall(r"\bFigure (\d+)\b", text)}):
        if named not in numbers:
            problems.append(f"the text names Figure {named}, which the report does not have")
    for link in re.findall(r"href='([^'#][^']*)'", document):
        if "://" in link:
            continue
        if not (folder / html_lib.unescape(link)).is_file():
            problems.append(f"the report links {link}, which does not exist beside it")
    return problems


def pdf_pages(pdf: Path) -> int | None:
    """The PDF's page count (pdfinfo), None without poppler."""
    pdfinfo = shutil.which("pdfinfo")
    if pdfinfo is None:
        return None
    out = subprocess.run([pdfinfo, str(pdf)], capture_output=True, text=True, check=True).stdout
    return int(re.search(r"^Pages:\s+(\d+)", out, re.M).group(1))


def pdf_text(pdf: Path) -> str | None:
    """The PDF's text (pdftotext), None without poppler."""
    pdftotext = shutil.which("pdftotext")
    if pdftotext is None:
        return None
    return subprocess.run(
        [pdftotext, str(pdf), "-"], capture_output=True, text=True, check=True
    ).stdout


def browser_counts(document: str) -> dict[str, int] | None:
    """The HTML as headless Chromium lays it out at 1280 px: tables shown, tables wider than
    the window, images, images not drawn. None without Chromium."""
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        return None
    with tempfile.TemporaryDirectory() as folder:
        page = Path(folder) / "report.html"
        page.write_text(document.replace("</body>", BROWSER_CHECK), encoding="utf-8")
        result = subprocess.run(
            [chromium, *CHROMIUM_FLAGS, f"--user-data-dir={folder}/profile", page.as_uri()],
            capture_output=True,
            text=True,
            timeout=300,
        )
    check = re.search(r"<pre id=\"check\">(.*?)</pre>", result.stdout)
    if not check:
        raise RuntimeError("chromium did not render the report: " + result.stderr[-1000:])
    words = check.group(1).split()
    return {words[k]: int(words[k + 1]) for k in range(0, len(words), 2)}


def _words(text: str) -> str:
    return " ".join(text.split())


def check_report(
    html_path: str | Path, pdf_path: str | Path, max_pages: int = MAX_PAGES
) -> tuple[list[str], list[str]]:
    """(problems, notes) of the report pair: the page count against ``max_pages``, the
    headline's findings (at least :data:`MIN_FINDINGS` sentences with numbers, each also in
    the PDF's text, one stating the scores where the report scores the measured trace), the
    figures and linked files, and the Chromium layout."""
    html_path, pdf_path = Path(html_path), Path(pdf_path)
    document = html_path.read_text(encoding="utf-8")
    problems, notes = [], []
    found = findings(document)
    notes.append(f"headline findings: {len(found)}")
    if len(found) < MIN_FINDINGS:
        problems.append(f"the headline has {len(found)} findings, fewer than {MIN_FINDINGS}")
    for item in found:
        if not is_sentence_with_numbers(item):
            problems.append(f"a finding is not a sentence with numbers: {item[:80]!r}")
    if SCORES_TABLE in document and not any(carries_score(item) for item in found):
        problems.append(
            "the report scores the measured trace, but no finding states the scores "
            "(an impulse error in per cent and an RMS in Pa)"
        )
    problems += figure_problems(document, html_path.parent)
    notes.append(f"figures: {len(re.findall(r'<figure id=', document))}")
    pages = pdf_pages(pdf_path)
    if pages is None:
        notes.append("pdf page count: skipped (pdfinfo absent: apt install poppler-utils)")
    else:
        notes.append(f"pdf pages: {pages} (at most {max_pages})")
        if pages > max_pages:
            problems.append(f"the PDF has {pages} pages, more than {max_pages}")
        text = _words(pdf_text(pdf_path) or "")
        for item in found:
            # the first words of each finding, as the PDF's text carries them
            head = " ".join(_words(item).split()[:6])
            if head not in text:
                problems.append(f"a finding is not in the PDF's text: {head!r}")
    counts = browser_counts(document)
    if counts is None:
        notes.append("chromium layout: skipped (chromium absent: apt install chromium)")
    else:
        notes.append("chromium: " + ", ".join(f"{k} {v}" for k, v in counts.items()))
        if counts["broken"]:
            problems.append(f"{counts['broken']} images do not draw in Chromium")
        if counts["wide"]:
            problems.append(f"{counts['wide']} tables are wider than a 1280 px window")
    return problems, notes


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("html")
    parser.add_argument("pdf")
    parser.add_argument("--max-pages", type=int, default=MAX_PAGES)
    args = parser.parse_args(argv)
    problems, notes = check_report(args.html, args.pdf, args.max_pages)
    for line in notes:
        print(line)
    for line in problems:
        print(f"PROBLEM: {line}")
    print(f"report check: {len(problems)} problems")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
