"""The report printed to PDF by Debian's headless Chromium and read back with pypdf (issue 22: "a
sign-off block that a PDF print keeps on one page with the verdict").

On US Letter (Chromium's default paper) and on A4: the verdict line, the document control (source
revision, mission SHA-256, ...) and the whole sign-off block (heading, header row, every role's
row) are on one page; no figure is split (each image is drawn once, wholly inside one page, and
its whole caption, from its title to its "(SVG, PNG)" links, is on the image's page). The figures
are also printed alone after four different spaces (a user's mission moves them against the page
breaks), on Letter and on A4 landscape (figures taller than a landscape page).

The checks are shown to fail: on a page built to break them, on the report rendered with its print
rules (``@media print`` of ``templates/report.css``) removed, and on the figures without the rule
that keeps a figure whole.

Skipped only where Chromium is missing and the environment variable CI is not set, like
tests/test_report_browser.py (whose report, ``report_for_browser`` of conftest.py, it prints).
"""

import copy
import json
import re
from html.parser import HTMLParser
from pathlib import Path

import jinja2
import numpy as np
import pytest
from pypdf import PdfReader
from pypdf.generic import ContentStream

from safesep.report.htmlreport import render_html
from safesep.report.envelope import ENVELOPE_FIGURES
from safesep.report.operations import OPERATIONS_FIGURES
from safesep.report.run import FIGURES as _BASE_FIGURES
from safesep.report.solar import SOLAR_FIGURES

#: The built-in report's figures, in the page's order: the base ones (the added sections' among them, the
#: conjunctions' Pc against scale last), then the solar envelope's (issue 30, the mission has drag), the
#: solar scenarios' (issue 26) and its operations plan's (issue 33).
FIGURES = {**_BASE_FIGURES, **ENVELOPE_FIGURES, **SOLAR_FIGURES, **OPERATIONS_FIGURES}

from test_report_browser import browse

#: A page break between two lines of text, in the joined text of a document's pages.
PAGE_BREAK = "\f"
#: An image may reach this far past its page's edge [pt] (rounding of the PDF's matrices).
EDGE_TOLERANCE_PT = 0.5
#: CSS that sets the paper, added to a copy of the page (None: Chromium's default, US Letter).
PAPERS = {"letter": None, "a4": "@page { size: A4; }"}
#: Smallest printed text [pt]: fine print. Chromium shrinks a whole print to fit its widest
#: element; the report's Inputs grid once made it 65 %, with text at 4.6 pt.
MIN_PRINT_PT = 6.0
#: The end of every figure's caption (its links).
CAPTION_END = "(SVG, PNG)"


def print_to_pdf(page, tmp_path, paper_css=None):
    """``page`` (a path) printed by headless Chromium; returns the PDF's path. With
    ``paper_css`` a copy of the page next to it, with that style added, is printed."""
    page = Path(page)
    if paper_css is not None:
        copy = page.with_name(f".print-{len(list(page.parent.glob('.print-*')))}-{page.name}")
        copy.write_text(page.read_text(encoding="utf-8").replace("</head>", f"<style>{paper_css}</style></head>"),
                        encoding="utf-8")
        page = copy
    pdf = tmp_path / f"{page.stem}-{len(list(tmp_path.glob('*.pdf')))}.pdf"
    try:
        browse(page, tmp_path, f"--print-to-pdf={pdf}", "--no-pdf-header-footer")
    finally:
        if paper_css is not None:
            page.unlink()
    assert pdf.is_file() and pdf.stat().st_size > 0, "Chromium wrote no PDF"
    return pdf


def _times(m, n):
    """The product m n of two PDF matrices [a b c d e f] (m applied first)."""
    a, b, c, d, e, f = m
    A, B, C, D, E, F = n
    return [a * A + b * C, a * B + b * D, c * A + d * C, c * B + d * D, e * A + f * C + E, e * B + f * D + F]


def image_boxes(reader, page):
    """[(x0, y0, x1, y1)] [pt] of every image drawn on ``page`` (of ``reader``), in the order drawn:
    the unit square through the current matrix at each ``Do`` of an image XObject."""
    xobjects = page["/Resources"].get("/XObject", {})
    ctm, stack, out = [1, 0, 0, 1, 0, 0], [], []
    for operands, op in ContentStream(page.get_contents(), reader).operations:
        if op == b"q":
            stack.append(ctm)
        elif op == b"Q":
            ctm = stack.pop()
        elif op == b"cm":
            ctm = _times([float(x) for x in operands], ctm)
        elif op == b"Do":
            xobject = xobjects[operands[0]].get_object()
            assert xobject["/Subtype"] == "/Image", "a form XObject: its images are not located"
            corners = [_times([1, 0, 0, 1, x, y], ctm)[4:] for x, y in ((0, 0), (1, 0), (0, 1), (1, 1))]
            xs, ys = [p[0] for p in corners], [p[1] for p in corners]
            out.append((min(xs), min(ys), max(xs), max(ys)))
    return out


def _text_sizes_pt(page):
    """The smallest printed size [pt] of the text on ``page``: font size through the text and the
    current matrices."""
    sizes = [float("inf")]

    def seen(text, cm, tm, font, size):
        if text.strip():
            a, b, c, d, _, _ = _times([float(x) for x in tm], [float(x) for x in cm])
            sizes.append(float(size) * abs(a * d - b * c) ** 0.5)

    page.extract_text(visitor_text=seen)
    return min(sizes)


#: The running footer of every printed page (``@page`` margin boxes): "page x of y".
PAGE_OF = re.compile(r"page (\d+) of (\d+)")


class Printed:
    """A printed PDF as the checks read it: each page's text (whitespace runs as one space), the
    pages' text joined by :data:`PAGE_BREAK`, the same without whitespace and without the running
    footer (``bare``: the layout checks), each page's box and its images' boxes, and the smallest
    printed text [pt]."""

    def __init__(self, pdf):
        reader = PdfReader(pdf)
        self.texts = [" ".join(p.extract_text().split()) for p in reader.pages]
        self.joined = PAGE_BREAK.join(self.texts)
        self.bare = PAGE_BREAK.join(re.sub(r"\s", "", PAGE_OF.sub("", t)) for t in self.texts)
        self.boxes = [[float(x) for x in p.mediabox] for p in reader.pages]
        self.images = [image_boxes(reader, p) for p in reader.pages]
        self.smallest_text_pt = min(_text_sizes_pt(p) for p in reader.pages)

    def pages_of(self, text):
        """The pages (0-based) where ``text`` begins, one per occurrence."""
        return [self.joined[:m.start()].count(PAGE_BREAK) for m in re.finditer(re.escape(text), self.joined)]

    def page_of(self, text):
        """The one page of ``text``, which must occur once in the document."""
        pages = self.pages_of(text)
        assert len(pages) == 1, f"{text!r} occurs {len(pages)} times in the printed text"
        return pages[0]


def sign_off_problems(printed, status, roles):
    """What keeps the verdict line, the document control and the whole sign-off block (heading,
    header row, each of ``roles`` in order) off one page: [] where nothing does."""
    page = printed.page_of(f"Verdict: {status}")
    text = printed.texts[page]
    problems = []
    at = 0
    for part in ("Document control", "Sign-off", "role name date signature", *roles):
        found = text.find(part, at)
        if found < 0:
            problems.append(f"{part!r} is not on the verdict's page {page + 1} after the part before it")
        else:
            at = found + len(part)
    return problems


def figure_problems(printed, titles):
    """Figures split across pages, for figures whose captions begin with ``titles`` (in the
    page's order; a title may repeat): [] where none is. An image split over a page break is drawn on both pages,
    each time past the page's edge; the whole images are paired with the titles in order."""
    problems, whole = [], []
    t = EDGE_TOLERANCE_PT
    for page, boxes in enumerate(printed.images):
        x0, y0, x1, y1 = printed.boxes[page]
        for box in boxes:
            if box[0] < x0 - t or box[1] < y0 - t or box[2] > x1 + t or box[3] > y1 + t:
                problems.append(f"an image runs past page {page + 1}'s edge")
            else:
                whole.append(page)
    if len(whole) != len(titles):
        problems.append(f"{len(whole)} whole images for {len(titles)} figures")
        whole = [None] * len(titles)
    at = 0
    for title, page in zip(titles, whole):
        start = printed.joined.find(title + ".", at)
        end = printed.joined.find(CAPTION_END, start)
        if start < 0 or end < 0:
            problems.append(f"{title}: its caption is not in the printed text")
            continue
        at = end
        caption_page = printed.joined[:start].count(PAGE_BREAK)
        if page is not None and caption_page != page:
            problems.append(f"{title}: image on page {page + 1}, caption on page {caption_page + 1}")
        if PAGE_BREAK in printed.joined[start:end]:
            problems.append(f"{title}: its caption runs over a page break")
    return problems


class _Layout(HTMLParser):
    """The headings (h2, h3) and the table rows (their cells' text) of a page, in order."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.headings, self.rows = [], []
        self._heading = self._row = self._cell = None
        self._skip = 0

    def handle_starttag(self, tag, attrs):
        if tag in ("style", "script"):
            self._skip += 1
        elif tag in ("h2", "h3"):
            self._heading = []
        elif tag == "tr":
            self._row = []
        elif tag in ("td", "th") and self._row is not None:
            self._cell = []

    def handle_endtag(self, tag):
        if tag in ("style", "script"):
            self._skip -= 1
        elif tag in ("h2", "h3") and self._heading is not None:
            self.headings.append("".join(self._heading))
            self._heading = None
        elif tag in ("td", "th") and self._cell is not None:
            self._row.append("".join(self._cell))
            self._cell = None
        elif tag == "tr" and self._row is not None:
            self.rows.append(self._row)
            self._row = None

    def handle_data(self, data):
        if not self._skip:
            for part in (self._heading, self._cell):
                if part is not None:
                    part.append(data)


def layout_of(html):
    """(headings, rows) of a page (:class:`_Layout`)."""
    p = _Layout()
    p.feed(html)
    return p.headings, p.rows


def orphan_problems(printed, headings):
    """Headings printed as the last text of a page, away from what they head: [] where none is."""
    problems = []
    for h in headings:
        bare = re.sub(r"\s", "", h)
        for m in re.finditer(re.escape(bare), printed.bare):
            rest = printed.bare[m.end():]
            if PAGE_BREAK in rest and rest.split(PAGE_BREAK, 1)[0] == "":
                problems.append(f"heading {h.strip()!r} is the last line of page "
                                f"{printed.bare[:m.start()].count(PAGE_BREAK) + 1}")
    return problems


#: Characters of a row's start and end that locate it in the printed text.
ROW_FRAGMENT = 16


def split_row_problems(printed, rows):
    """Table rows printed over a page break (their first and last characters on different
    pages), each row located after the one before it: ([problems], rows not located)."""
    text = printed.bare.replace(PAGE_BREAK, "")
    page_at = np.cumsum([ch == PAGE_BREAK for ch in printed.bare])[[i for i, ch in enumerate(printed.bare)
                                                                     if ch != PAGE_BREAK]]
    problems, missing, at = [], 0, 0
    for cells in rows:
        row = re.sub(r"\s", "", "".join(cells))
        if len(row) < 2 * ROW_FRAGMENT:
            continue
        start = text.find(row[:ROW_FRAGMENT], at)
        end = -1 if start < 0 else text.find(row[-ROW_FRAGMENT:], start, start + len(row) + 40)
        if end < 0:
            missing += 1
            continue
        first, last = page_at[start], page_at[end + ROW_FRAGMENT - 1]
        if first != last:
            problems.append(f"table row {cells[0].strip()[:40]!r} split over pages {first + 1} and {last + 1}")
        at = start + 1
    return problems, missing


class _FigureTitles(HTMLParser):
    def __init__(self):
        super().__init__()
        self.titles, self._in_figure = [], False

    def handle_starttag(self, tag, attrs):
        if tag == "figure":
            self._in_figure = True
        elif tag == "img" and self._in_figure:
            self.titles.append(dict(attrs)["alt"])

    def handle_endtag(self, tag):
        if tag == "figure":
            self._in_figure = False


def figure_titles(html):
    """The titles of the page's figures (their images' alt text, the caption's bold start), in order."""
    p = _FigureTitles()
    p.feed(html)
    return p.titles


#: Spaces [CSS px] put before the report's figures, each after a page break, so that every figure
#: also meets a page break at other heights than in the report (a user's mission moves them).
FIGURE_OFFSETS_PX = (0, 240, 480, 720)
#: Papers of the figure check at those spaces.
FIGURE_PAPERS = ("letter", "A4 landscape")
#: Added to a page, takes away the rule that keeps a figure whole (for the check that can fail).
NO_FIGURE_RULE = "<style>@media print { figure { break-inside: auto !important; } }</style>"


def figures_page(report, out, extra_head=""):
    """A copy (at ``out``) of ``report`` whose body is only its figures (their own markup and the
    report's CSS), once after each space of :data:`FIGURE_OFFSETS_PX`; returns their titles."""
    html = Path(report).read_text(encoding="utf-8")
    figures = "".join(re.findall(r"<figure\b.*?</figure>", html, re.S))
    body = "".join(f'<div style="break-before: page; height: {h}px"></div>{figures}' for h in FIGURE_OFFSETS_PX)
    head = html[:html.index("</head>")] + extra_head + "</head>"
    Path(out).write_text(f"{head}<body><main>{body}</main></body></html>", encoding="utf-8")
    return figure_titles(figures) * len(FIGURE_OFFSETS_PX)


def cover_only(html):
    """The report page ``html`` cut after its cover (header, verdict, document control, sign-off):
    the sign-off checks read only the first pages, and a shorter page prints faster."""
    end = html.index("<nav>")
    assert "Sign-off" in html[:end], "the cover ends after the contents' start"
    return html[:end] + "</main></body></html>"


def summary_of(report):
    return json.loads((Path(report).parent / "summary.json").read_text(encoding="utf-8"))


def roles_of(summary):
    return [r["role"] for r in summary["document"]["sign_off"]]


@pytest.fixture(scope="module", params=list(PAPERS))
def printed(request, report_for_browser, tmp_path_factory):
    """(the report printed on each paper, its summary, its figures' titles)."""
    pdf = print_to_pdf(report_for_browser, tmp_path_factory.mktemp("print"), PAPERS[request.param])
    return Printed(pdf), summary_of(report_for_browser), figure_titles(report_for_browser.read_text(encoding="utf-8"))


# --- the checks can fail -------------------------------------------------------------------------

#: A 40 x 30 pixel grey PNG.
def _png():
    import io

    from matplotlib.figure import Figure

    buf = io.BytesIO()
    fig = Figure(figsize=(0.4, 0.3), dpi=100)
    fig.savefig(buf, format="png", facecolor="0.5")
    return buf.getvalue()


def test_the_checks_see_a_sign_off_pushed_off_and_split_figures(tmp_path):
    """A page with the sign-off one page below the verdict, a figure whose caption runs over a
    page break and one whose image is taller than a page."""
    import base64

    src = "data:image/png;base64," + base64.b64encode(_png()).decode("ascii")
    long_caption = " ".join(["a long caption line"] * 12 + ["<br>"] * 60)
    page = tmp_path / "bad.html"
    page.write_text(
        "<!DOCTYPE html><html><head><meta charset='utf-8'></head><body>"
        "<div>Verdict: FAIL</div><div>Document control</div><div style='height:1200px'></div>"
        "<table><caption>Sign-off</caption><tr><th>role</th><th>name</th><th>date</th><th>signature</th></tr>"
        "<tr><td>Prepared</td></tr><tr><td>Checked</td></tr><tr><td>Approved</td></tr></table>"
        f"<figure><img alt='Figure 1: long caption' src='{src}' style='width:400px;height:800px'>"
        f"<figcaption><b>Figure 1: long caption.</b> {long_caption} {CAPTION_END}</figcaption></figure>"
        f"<figure><img alt='Figure 2: tall image' src='{src}' style='width:400px;height:1500px'>"
        f"<figcaption><b>Figure 2: tall image.</b> {CAPTION_END}</figcaption></figure>"
        "</body></html>", encoding="utf-8")
    printed = Printed(print_to_pdf(page, tmp_path))
    assert sign_off_problems(printed, "FAIL", ["Prepared", "Checked", "Approved"]) == [
        "'Sign-off' is not on the verdict's page 1 after the part before it",
        "'role name date signature' is not on the verdict's page 1 after the part before it",
        "'Prepared' is not on the verdict's page 1 after the part before it",
        "'Checked' is not on the verdict's page 1 after the part before it",
        "'Approved' is not on the verdict's page 1 after the part before it"]
    assert figure_problems(printed, figure_titles(page.read_text(encoding="utf-8"))) == [
        "an image runs past page 5's edge", "an image runs past page 6's edge", "1 whole images for 2 figures",
        "Figure 1: long caption: its caption runs over a page break"]


#: Rules of the report's print CSS that keep headings and table rows whole (the old CSS lacked them).
KEEP_RULES = re.compile(r"h2, h3, caption, thead \{ break-after: avoid; \}|tr \{ break-inside: avoid; \}")


def _report_css():
    return jinja2.PackageLoader("safesep.report", "templates").get_source(jinja2.Environment(), "report.css")[0]


def _layout_trap(css):
    """A page (with ``css``) that puts a heading and a tall table row across a page break at many
    heights: each variant after a forced page break, after a spacer of its own height."""
    words = " ".join(["a line of filler text"] * 40)
    body = []
    for i, h in enumerate(range(0, 1000, 100)):  # a table longer than a page, of rows four lines tall
        rows = "".join(f"<tr><td>row {i}.{j} begins</td><td>{words} row {i}.{j} ends</td></tr>" for j in range(24))
        body.append(f'<div style="break-before: page; height: {h}px"></div>'
                    f"<h2>Heading {i} of the trap</h2><p>Body {i} {words}</p><table>{rows}</table>")
    return (f"<!DOCTYPE html><html><head><meta charset='utf-8'><style>{css}</style></head><body><main>"
            + "".join(body) + "</main></body></html>")


def test_the_checks_see_an_orphaned_heading_and_a_split_table_row(tmp_path):
    """The trap printed with the report's CSS less the rules that keep headings and rows whole
    (the old CSS) has orphaned headings and split rows, and the checks name them; with the
    report's CSS it has none."""
    css = _report_css()
    old = KEEP_RULES.sub("", css)
    assert old != css and len(KEEP_RULES.findall(css)) == 2
    results = {}
    for name, sheet in (("old", old), ("new", css)):
        page = tmp_path / f"trap-{name}.html"
        page.write_text(_layout_trap(sheet), encoding="utf-8")
        headings, rows = layout_of(page.read_text(encoding="utf-8"))
        printed = Printed(print_to_pdf(page, tmp_path))
        split, missing = split_row_problems(printed, rows)
        results[name] = (orphan_problems(printed, headings), split, missing)
    orphans, split, missing = results["old"]
    assert orphans and all("of the trap' is the last line of page" in p for p in orphans), orphans
    assert split and all("split over pages" in p for p in split), split
    assert missing == 0
    assert results["new"] == ([], [], 0)


def test_no_heading_is_orphaned_and_no_table_row_split(printed, report_for_browser):
    pdf, _, _ = printed
    headings, rows = layout_of(report_for_browser.read_text(encoding="utf-8"))
    assert len(headings) > 15 and len(rows) > 200
    assert orphan_problems(pdf, headings) == []
    split, missing = split_row_problems(pdf, rows)
    assert split == []
    assert missing <= len(rows) // 20  # rows whose printed text differs from the page's (a glyph order) are few


def test_every_page_prints_the_document_identifier_and_page_x_of_y(printed):
    pdf, summary, _ = printed
    n = len(pdf.texts)
    for i, text in enumerate(pdf.texts):
        assert f"page {i + 1} of {n}" in text, i
        assert summary["document"]["identifier"] in text, i


def _without_print_rules(css):
    """``css`` without its ``@media print { ... }`` block (nested braces allowed)."""
    start = css.index("@media print")
    depth, i = 0, css.index("{", start)
    while True:
        depth += {"{": 1, "}": -1}.get(css[i], 0)
        i += 1
        if depth == 0:
            return css[:start] + css[i:]


def test_the_figure_check_fails_without_the_rule_that_keeps_a_figure_whole(report_for_browser, tmp_path):
    titles = figures_page(report_for_browser, tmp_path / "figures.html", NO_FIGURE_RULE)
    problems = figure_problems(Printed(print_to_pdf(tmp_path / "figures.html", tmp_path)), titles)
    assert any("caption on page" in p or "over a page break" in p for p in problems), problems


def test_the_checks_fail_on_the_report_without_its_print_rules(report_for_browser, tmp_path):
    """The report rendered from its own summary and figures with templates/report.css less its
    ``@media print`` rules (its cover printed): the sign-off leaves the verdict's page."""
    summary = summary_of(report_for_browser)
    figures = report_for_browser.parent / "figures"
    images = {stem: (figures / f"{stem}.png").read_bytes() for stem in summary["figures"]}
    css = jinja2.PackageLoader("safesep.report", "templates").get_source(jinja2.Environment(), "report.css")[0]
    broken = _without_print_rules(css)
    assert "break-inside" not in broken
    page = tmp_path / "report.html"
    page.write_text(cover_only(render_html(summary, images, jinja2.DictLoader({"report.css": broken}))),
                    encoding="utf-8")
    printed = Printed(print_to_pdf(page, tmp_path))
    assert sign_off_problems(printed, summary["verdict"]["status"], roles_of(summary)) != []


# --- the report ----------------------------------------------------------------------------------

def test_the_sign_off_stays_with_the_verdict_when_every_judged_event_fails(report_for_browser, tmp_path):
    """Room on the cover (US Letter, the shorter paper) for a user's mission that fails more than
    the built-in one: as many reasons as judged events, each as long as the longest real one."""
    summary = copy.deepcopy(summary_of(report_for_browser))
    figures = report_for_browser.parent / "figures"
    images = {stem: (figures / f"{stem}.png").read_bytes() for stem in summary["figures"]}
    reasons = summary["verdict"]["reasons"]
    assert reasons, "the built-in mission's verdict gives its reasons"
    reasons += [max(reasons, key=len)] * (len(summary["verdict"]["events"]) - len(reasons))
    assert len(reasons) == 7  # every judged event's reason: the early phase's among them (issue 30)
    page = tmp_path / "report.html"
    page.write_text(cover_only(render_html(summary, images)), encoding="utf-8")
    printed = Printed(print_to_pdf(page, tmp_path))
    assert sign_off_problems(printed, summary["verdict"]["status"], roles_of(summary)) == []


def test_the_verdict_document_control_and_whole_sign_off_are_on_one_page(printed):
    pdf, summary, _ = printed
    assert roles_of(summary) == ["Prepared", "Checked", "Approved"]
    assert sign_off_problems(pdf, summary["verdict"]["status"], roles_of(summary)) == []
    assert pdf.page_of("Sign-off") == pdf.page_of(f"Verdict: {summary['verdict']['status']}") == 0


def test_the_truth_models_error_bound_is_in_the_verdict_in_detail(printed):
    """Issue 31: how the truth model carried the verdict's releases (its expansion and the error
    bound measured in the run) is printed with the verdict's evidence, after the sign-off."""
    pdf, summary, _ = printed
    text = summary["verdict"]["truth_expansion"]
    assert "within the accuracy contract (1 cm, 1 s)" in text
    page = pdf.page_of("releases carried by the truth model")
    assert page is not None and page >= pdf.page_of("Sign-off")


def test_the_report_prints_at_its_natural_size(printed):
    """Nothing wider than the paper, so that Chromium does not shrink the whole print: the smallest
    text (subscripts of the cover's 10 px) stays above fine print."""
    pdf, _, _ = printed
    assert pdf.smallest_text_pt >= MIN_PRINT_PT


def test_the_document_control_fields_are_printed(printed):
    pdf, summary, _ = printed
    doc = summary["document"]
    page = pdf.page_of("Document control")
    bare = re.sub(r"\s", "", pdf.texts[page])  # a hash or a command may wrap
    for value in (doc["source_revision"], doc["mission_sha256"], doc["generated_at_utc"], doc["command"],
                  f"safesep{doc['safesep_version']}"):
        assert re.sub(r"\s", "", value) in bare, value
    assert re.fullmatch(r"[0-9a-f]{64}", doc["mission_sha256"])
    assert f"source revision {doc['source_revision']}" in pdf.texts[page]


def test_no_figure_is_split_across_pages(printed):
    pdf, summary, titles = printed
    assert len(titles) == len(summary["figures"]) == len(FIGURES)
    for title in titles:
        pdf.page_of(title + ".")  # each caption found once, so that the pairing below is sound
    assert figure_problems(pdf, titles) == []


@pytest.mark.parametrize("paper", FIGURE_PAPERS)
def test_no_figure_is_split_wherever_a_page_break_meets_it(report_for_browser, tmp_path, paper):
    """The report's figures after each space of FIGURE_OFFSETS_PX, on a portrait and on a landscape
    paper (where the tallest figures are taller than the page without ``max-height``)."""
    titles = figures_page(report_for_browser, tmp_path / "figures.html", f"<style>@page {{ size: {paper}; }}</style>")
    assert len(titles) == len(FIGURES) * len(FIGURE_OFFSETS_PX)
    assert figure_problems(Printed(print_to_pdf(tmp_path / "figures.html", tmp_path)), titles) == []
