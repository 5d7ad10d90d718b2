"""The study report as a reader meets it (study.render, issue 23): one HTML document, the PDF
typeset from it by WeasyPrint, checked as a machine can: every figure is there and captioned,
no table is wider than its page, the PDF text is extractable and carries the section titles.

The HTML is also rendered in headless Chromium and the PDF pages drawn to PNG with pdftoppm
(Debian packages ``chromium`` and ``poppler-utils``, ``apt install chromium poppler-utils``);
those checks are skipped, with the reason, where the programs are absent.
"""

import base64
import io
import re
import shutil
import subprocess

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402
from PIL import Image  # noqa: E402

from study import render  # noqa: E402
from study.render import Section  # noqa: E402

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
PDFTOPPM = shutil.which("pdftoppm")
PDFTOTEXT = shutil.which("pdftotext")


@pytest.fixture(scope="module")
def sections(tmp_path_factory):
    folder = tmp_path_factory.mktemp("report")
    fig, ax = plt.subplots(figsize=(6, 3))
    ax.plot([0, 1], [0, 1])
    png = folder / "line.png"
    fig.savefig(png, dpi=60)
    plt.close(fig)
    gif = folder / "moving.gif"
    frames = [Image.new("RGB", (120, 60), colour) for colour in ("red", "blue")]
    frames[0].save(gif, save_all=True, append_images=frames[1:], duration=200)
    rng = np.random.default_rng(0)
    wide = pd.DataFrame(
        rng.uniform(0, 1e5, (30, 22)), columns=[f"statistic_number_{k}_p90" for k in range(22)]
    )
    wide.insert(0, "case", "sloshing_T1.3_measured")
    landscape = wide.iloc[:, :12]
    text = pd.DataFrame(
        {
            "case": ["dambreak"],
            "verdict": ["within ensemble spread (spread from 1 of 3 spacings) " * 3],
            "value": [1234.5678],
        }
    )
    return [
        Section(
            "Headline",
            ["The verdict first.", "MISSING: no measured series for T = 1.7 s."],
            [("Verdict per case", text)],
        ),
        Section(
            "Sloshing",
            ["MISSING: the paper's spacing is not run."],
            [("Twelve columns", landscape)],
            [(str(png), "A line from two runs.")],
            [(str(gif), "Two frames.")],
        ),
        # a summary table: printed (and split) whatever its length
        Section(
            "Convergence",
            [],
            [("Twenty-three columns", wide)],
            summary_tables={"Twenty-three columns"},
        ),
        Section("Runs", ["All runs."], [("Runs", text)], appendix=True),
    ]


@pytest.fixture(scope="module")
def document(sections):
    return render.html_document(sections, "Study (test)")


@pytest.fixture(scope="module")
def pdf(sections, tmp_path_factory):
    path = tmp_path_factory.mktemp("pdf") / "study.pdf"
    render.write_pdf(sections, "Study (test)", path)
    return path


def test_contents_numbering_and_the_missing_list(document):
    for entry in ("1 Headline", "2 Sloshing", "3 Convergence", "Appendix A Runs"):
        assert entry in document
    # every MISSING paragraph in one list after the headline's tables, not in its section
    missing = document.index("What is missing")
    assert document.index("Table 1. Verdict per case") < missing < document.index("id='s-sloshing'")
    assert document.count("the paper&#x27;s spacing is not run") == 1
    assert "MISSING:" not in document


def test_every_figure_is_embedded_numbered_and_captioned(document):
    figures = re.findall(r"<figure id='figure-(\d+)'>(.*?)</figure>", document, re.S)
    assert [int(n) for n, _ in figures] == [1, 2]
    for _, body in figures:
        data = re.search(r"src='data:image/(png|gif);base64,([^']+)'", body).group(2)
        image = Image.open(io.BytesIO(base64.b64decode(data)))
        assert image.width > 0
        caption = re.search(r"<figcaption>(.*?)</figcaption>", body, re.S).group(1)
        assert len(re.sub("<[^>]+>", "", caption).split()) >= 3
    assert "figures/moving.gif" in document  # the animation is linked by its file


def test_wide_tables_are_split_and_numbers_rounded(document):
    # 23 columns split into groups of at most 12, each repeating the key column "case"
    assert "Table 3. Twenty-three columns" in document and "Table 4. Twenty-three" in document
    assert render.format_value(1234.5678) == "1235" and render.format_value(3.0) == "3"
    assert (
        render.format_value(float("nan")) == "" and render.format_value(0.000123456) == "0.0001235"
    )


def test_pdf_tables_fit_their_pages_and_landscape_where_wide(sections, pdf):
    rendered = render.render_pdf(render.html_document(sections, "Study (test)"))
    assert render.overflowing_tables(rendered) == []
    sizes = {(round(p.width), round(p.height)) for p in rendered.pages}
    assert sizes == {(794, 1123), (1123, 794)}  # A4 portrait and landscape, in CSS px
    assert pdf.stat().st_size > 10_000


def test_a_table_that_cannot_fit_stops_the_pdf(tmp_path):
    unbreakable = pd.DataFrame({f"c{k}": ["x" * 60] for k in range(8)})
    path = tmp_path / "bad.pdf"
    with pytest.raises(ValueError, match="wider than their page"):
        render.write_pdf([Section("Bad", [], [("Too wide", unbreakable)])], "T", path)
    assert not path.exists()


@pytest.mark.skipif(PDFTOTEXT is None, reason="pdftotext absent: apt install poppler-utils")
def test_pdf_text_is_extractable_with_titles_and_page_numbers(pdf):
    text = subprocess.run(
        [PDFTOTEXT, "-layout", str(pdf), "-"], capture_output=True, text=True, check=True
    ).stdout
    for title in ("Contents", "1 Headline", "2 Sloshing", "3 Convergence", "Appendix A Runs"):
        assert title in text
    pages = text.count("\f")
    assert f"page 1 of {pages}" in text and f"page {pages} of {pages}" in text


@pytest.mark.skipif(PDFTOPPM is None, reason="pdftoppm absent: apt install poppler-utils")
def test_pdf_pages_draw_to_png(pdf, tmp_path):
    subprocess.run([PDFTOPPM, "-r", "30", "-png", str(pdf), str(tmp_path / "p")], check=True)
    pages = sorted(tmp_path.glob("p-*.png"))
    assert len(pages) >= 4
    for page in pages:
        grey = np.asarray(Image.open(page).convert("L"), float)
        assert grey.std() > 5.0, page.name  # something is drawn on every page


# measures, in the browser, each table's right edge against the page's width and each image
CHECK = """<script>
window.addEventListener('load', () => {
  const width = document.documentElement.clientWidth;
  const wide = [...document.querySelectorAll('table')]
    .filter(t => t.getBoundingClientRect().right > width + 1).length;
  const broken = [...document.querySelectorAll('img')]
    .filter(i => !(i.complete && i.naturalWidth > 0)).length;
  const pre = document.createElement('pre');
  pre.id = 'check';
  pre.textContent = `tables ${document.querySelectorAll('table').length} wide ${wide} ` +
    `images ${document.querySelectorAll('img').length} broken ${broken}`;
  document.body.appendChild(pre);
});
</script></body>"""


@pytest.mark.skipif(CHROMIUM is None, reason="chromium absent: apt install chromium")
def test_html_renders_in_chromium_without_overflow(document, tmp_path):
    page = tmp_path / "study.html"
    page.write_text(document.replace("</body>", CHECK), encoding="utf-8")
    result = subprocess.run(
        [
            CHROMIUM,
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--window-size=1280,900",
            "--virtual-time-budget=5000",
            "--dump-dom",
            page.as_uri(),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    check = re.search(r"<pre id=\"check\">(.*?)</pre>", result.stdout)
    assert check, result.stderr[-2000:]
    counts = dict(zip(*[iter(check.group(1).split())] * 2, strict=True))
    assert int(counts["tables"]) == 5 and int(counts["wide"]) == 0
    assert int(counts["images"]) == 2 and int(counts["broken"]) == 0
