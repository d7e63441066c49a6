"""The setup sheet as a printable page: ``setup_sheet.md`` (written by :func:`designtool.cad.export.setup_sheet`)
rendered as one self-contained HTML file (the renders embedded as PNG data URIs, print CSS for A4) and as
a PDF (fpdf2: pure Python, no TeX, no browser).

Both take the Markdown text and the folder its ``render_*.png`` images are in, so they render whatever
steps, hole table and bill of materials the sheet holds. Same Markdown and images -> byte-identical
HTML and PDF (fixed PDF dates and ids). :func:`write_sheets` writes both next to the Markdown of a build
folder (temp file + rename).
"""
from __future__ import annotations

import base64
import datetime
import functools
import html
import pathlib
import re

from . import files

HTML_NAME, PDF_NAME, MD_NAME = "setup_sheet.html", "setup_sheet.pdf", "setup_sheet.md"
IMAGE_ZLIB_LEVEL = 3  # the renders' deflate level in the PDF (sheet_pdf)
PDF_DATE = datetime.datetime(2000, 1, 1, tzinfo=datetime.timezone.utc)  # fixed: the same sheet, the same bytes

PRINT_CSS = """
@page { size: A4; margin: 14mm 12mm; }
body { font-family: "DejaVu Sans", Arial, sans-serif; font-size: 10.5pt; color: #111; max-width: 190mm; margin: 0 auto; }
h1 { font-size: 17pt; margin: 0 0 4pt; } h2 { font-size: 13pt; margin: 14pt 0 4pt; border-bottom: 1px solid #999; }
table { border-collapse: collapse; margin: 4pt 0; page-break-inside: auto; }
tr { page-break-inside: avoid; }
th, td { border: 1px solid #888; padding: 2pt 5pt; text-align: left; vertical-align: top; }
th { background: #eee; }
td:not(:last-child) { white-space: nowrap; }
img { max-width: 48%; height: auto; margin: 2pt; border: 1px solid #ddd; page-break-inside: avoid; }
img[alt="assembly"] { max-width: 100%; display: block; }
.dt-print { float: right; font-size: 11pt; padding: 4pt 10pt; }
@media print { .dt-print { display: none; } }
"""


# user text in the sheet's Markdown (issue 31, 13): every character that can start Markdown markup (a link
# or image "[", emphasis, code, raw HTML "<", an entity "&", a table cell "|") is backslash-escaped, so that a
# printer named "![t](http://evil.example/t.png)" is that text on every sheet, never an image or a link
_MD_SPECIAL = re.compile(r"([\\`*_\[\]<>|&])")


def md_text(text) -> str:
    """``text`` (any user or data text: a printer or material name, a file name, a BOM note) as Markdown that
    renders as exactly that text on one line (CommonMark backslash escapes).

    >>> md_text("![t](http://e/t.png) a|b")
    '!\\\\[t\\\\](http://e/t.png) a\\\\|b'
    """
    return _MD_SPECIAL.sub(r"\\\1", " ".join(str(text).split()))


def _is_remote(url):
    return "://" in url or url.startswith(("/", "\\", "data:")) or re.match(r"[A-Za-z][A-Za-z0-9+.-]*:", url) is not None


@functools.lru_cache(maxsize=1)
def _markdown():
    """Markdown -> HTML with raw HTML escaped, links as their text (the sheet links nowhere) and images only
    of relative file names (a remote image becomes its alt text): the page loads nothing from outside."""
    import mistune

    class SheetRenderer(mistune.HTMLRenderer):
        def link(self, text, url, title=None):
            return text

        def image(self, text, url, title=None):
            return html.escape(text) if _is_remote(url) else super().image(text, url, title)

    return mistune.create_markdown(renderer=SheetRenderer(escape=True), plugins=["table"])


IMAGE_TYPES = {".png": "image/png", ".jpg": "image/jpeg", ".jpeg": "image/jpeg", ".svg": "image/svg+xml"}


def _local_image(folder, src):
    """The file of ``folder`` an image reference names (a plain file name or a path below the folder,
    of a known image type), or None: nothing outside the build folder is read."""
    if folder is None or "://" in src or src.startswith(("/", "data:")) or ".." in pathlib.PurePosixPath(src).parts:
        return None
    path = pathlib.Path(folder) / src
    return path if path.suffix.lower() in IMAGE_TYPES and path.is_file() else None


def _title(markdown_text):
    m = re.search(r"^# (.+)$", markdown_text, re.M)
    return m.group(1).strip() if m else "Setup sheet"


def sheet_html(markdown_text: str, folder=None) -> str:
    """The sheet as one HTML page: Markdown tables as tables, every image the Markdown references in
    ``folder`` (``![..](render_X.png)``, or any other PNG/JPEG/SVG there) embedded as a data URI (the page
    opens and prints alone), a Print button hidden when printed."""
    body = _markdown()(markdown_text)

    def embed(m):
        path = _local_image(folder, html.unescape(m.group(2)))
        if path is None:
            return m.group(0)
        data = base64.b64encode(path.read_bytes()).decode("ascii")
        return f"{m.group(1)}data:{IMAGE_TYPES[path.suffix.lower()]};base64,{data}{m.group(3)}"

    body = re.sub(r'(<img src=")([^"]+)(")', embed, body)
    title = html.escape(_title(markdown_text))
    return ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            f"<title>{title}</title>\n<style>{PRINT_CSS}</style>\n</head>\n<body>\n"
            "<button class=\"dt-print\" type=\"button\" onclick=\"window.print()\">Print</button>\n"
            f"<main>\n{body}</main>\n</body>\n</html>\n")


def _font_files():
    """DejaVu Sans (regular, bold, oblique) from matplotlib's own data: Unicode text with no system font."""
    import matplotlib

    d = pathlib.Path(matplotlib.get_data_path()) / "fonts" / "ttf"
    return {"": d / "DejaVuSans.ttf", "B": d / "DejaVuSans-Bold.ttf", "I": d / "DejaVuSans-Oblique.ttf",
            "BI": d / "DejaVuSans-BoldOblique.ttf"}


@functools.lru_cache(maxsize=1)
def _markdown_ast():
    import mistune

    return mistune.create_markdown(renderer=None, plugins=["table"])


def _runs(children, style=""):
    """[(text, style)] of inline tokens: every token's text as it is typed (HTML in it stays text),
    ``style`` "", "B", "I" or "BI" from the Markdown's strong / emphasis."""
    out = []
    for t in children or ():
        kind = t["type"]
        if kind in ("text", "codespan", "inline_html", "block_html"):
            out.append((t.get("raw", ""), style))
        elif kind == "softbreak":
            out.append((" ", style))
        elif kind == "linebreak":
            out.append(("\n", style))
        elif kind == "strong":
            out += _runs(t.get("children"), "".join(sorted(set(style + "B"))))
        elif kind == "emphasis":
            out += _runs(t.get("children"), "".join(sorted(set(style + "I"))))
        else:  # link, image (alt text) and anything else: their text
            out += _runs(t.get("children"), style) if t.get("children") else [(t.get("raw", ""), style)]
    merged = []  # adjacent runs of one style as one run: a line breaks at a space, never between tokens of a word
    for text, st in out:
        if merged and merged[-1][1] == st and "\n" not in (text, merged[-1][0]):
            merged[-1] = (merged[-1][0] + text, st)
        else:
            merged.append((text, st))
    return merged


def _plain(children):
    return "".join(text for text, _ in _runs(children))


class _Page:
    """The sheet drawn on an fpdf2 document token by token (mistune's AST): headings, paragraphs and
    lists as text runs (``FPDF.write``), tables as bordered cells drawn directly (widths from the text,
    long cells wrapped, the header repeated on a new page), images two to a row. Text is only ever
    drawn as text: no markup of the sheet reaches a parser."""

    PAD, LINE, SIZE = 1.0, 4.2, 9

    def __init__(self, pdf, family, folder):
        self.pdf, self.family, self.folder = pdf, family, folder
        self._widths_mm, self._font = {}, None
        self.width = pdf.w - pdf.l_margin - pdf.r_margin

    def font(self, style="", size=None):
        key = (style, self.SIZE if size is None else size)
        if key != self._font:
            self.pdf.set_font(self.family, *key)
            self._font = key

    def blocks(self, tokens):
        for t in tokens:
            kind = t["type"]
            if kind == "heading":
                self.heading(t)
            elif kind == "paragraph" and any(c["type"] == "image" for c in t.get("children", ())):
                self.images([c for c in t["children"] if c["type"] == "image"])
            elif kind in ("paragraph", "block_text", "block_code", "block_html"):
                self.paragraph(t.get("children") or [{"type": "text", "raw": t.get("raw", "")}])
            elif kind == "list":
                self.list(t)
            elif kind == "table":
                self.table(t)
            elif kind == "block_quote":
                self.blocks(t.get("children", ()))
            elif kind == "thematic_break":
                y = self.pdf.get_y() + 1
                self.pdf.line(self.pdf.l_margin, y, self.pdf.l_margin + self.width, y)
                self.pdf.set_y(y + 2)

    def heading(self, t):
        pdf, level = self.pdf, t["attrs"]["level"]
        size = {1: 16, 2: 12.5}.get(level, 10.5)
        pdf.ln(2 if level == 1 else 3)
        self.font("B", size)
        pdf.multi_cell(self.width, size * 0.45, _plain(t.get("children")), new_x="LMARGIN", new_y="NEXT")
        if level == 2:
            y = pdf.get_y() + 0.5
            pdf.set_draw_color(150)
            pdf.line(pdf.l_margin, y, pdf.l_margin + self.width, y)
            pdf.set_draw_color(0)
            pdf.set_y(y + 1.5)
        self.font()

    def sw(self, text, style=""):
        """Width (mm) of ``text`` in ``style`` at the body size (the font's own advance widths, cached)."""
        key = (text, style)
        if key not in self._widths_mm:
            self.font(style)
            f = self.pdf.current_font
            self._widths_mm[key] = f.get_text_width(text, self.pdf.font_size_pt, None)[1] / self.pdf.k
        return self._widths_mm[key]

    def _line_break(self):
        """The baseline y of the next line of text (a new page when it would not fit)."""
        pdf = self.pdf
        if pdf.get_y() + self.LINE > pdf.page_break_trigger:
            pdf.add_page()
        return pdf.get_y() + 0.5 * self.LINE + 0.3 * pdf.font_size

    def flow(self, runs, x0):
        """Text runs [(text, style)] set as lines from ``x0`` to the right margin (words moved down)."""
        pdf, right = self.pdf, self.pdf.l_margin + self.width
        words = []  # (text, style, space before it: (width, style) or None)
        gap = None
        for text, style in runs:
            for k, part in enumerate(text.replace("\n", " \n ").split(" ")):
                if k:
                    gap = (self.sw(" ", style), style)
                if part == "\n":
                    words.append(("\n", style, None))
                    gap = None
                elif part:
                    words.append((part, style, gap))
                    gap = None
        lines, line, x = [], [], x0
        for text, style, space in words:
            if text == "\n":
                lines.append(line)
                line, x = [], x0
                continue
            w = self.sw(text, style)
            pre = space[0] if space and line else 0.0
            if line and x + pre + w > right + 1e-6:
                lines.append(line)
                line, x, pre = [], x0, 0.0
            line.append((x + pre, text, style, bool(pre) and space[1] == style))
            x += pre + w
        lines.append(line)
        for line in lines:
            y = self._line_break()
            for x, text, style in _line_runs(line):
                self.font(style)
                pdf.text(x, y, text)
            pdf.set_y(pdf.get_y() + self.LINE)
        self.font()

    def paragraph(self, children, after=1.5):
        self.flow(_runs(children), self.pdf.l_margin)
        self.pdf.set_y(self.pdf.get_y() + after)

    def list(self, t, indent=0.0):
        pdf = self.pdf
        ordered, lm = t["attrs"].get("ordered"), pdf.l_margin + indent
        for n, item in enumerate(t.get("children", ()), start=t["attrs"].get("start") or 1):
            first = True
            for child in item.get("children", ()):
                if child["type"] == "list":
                    self.list(child, indent + 6)
                    continue
                if first:
                    y = self._line_break()
                    pdf.text(lm + 1, y, f"{n}." if ordered else "-")
                    first = False
                self.flow(_runs(child.get("children") or []), lm + 6)
                pdf.set_y(pdf.get_y() + 0.4)
        pdf.set_y(pdf.get_y() + 1)

    def _wrap(self, text, w, style=""):
        """Lines of ``text`` no wider than ``w`` (words moved down; a word too long for a line cut)."""
        out, w = [], w + 1e-6  # a column as wide as its text holds it

        def sw(x):
            return self.sw(x, style)

        for para in text.split("\n"):
            line = ""
            for word in para.split(" "):
                cand = word if not line else f"{line} {word}"
                if sw(cand) <= w or not line and not word:
                    line = cand
                    continue
                if line:
                    out.append(line)
                while sw(word) > w and len(word) > 1:
                    k = max(1, int(len(word) * w / sw(word)))
                    while k > 1 and sw(word[:k]) > w:
                        k -= 1
                    out.append(word[:k])
                    word = word[k:]
                line = word
            out.append(line)
        return out

    def _widths(self, rows):
        """Column widths filling the text width: each its widest cell's (in the cell's own style); when
        that is too wide, the last column (the notes) wraps in what the others leave, or, with less than
        a quarter of the width left for it, the widest columns share what the narrow ones leave."""
        pad = 2 * self.PAD + 0.4
        n = max(len(r) for r in rows)
        natural = [0.0] * n
        for r in rows:
            for i, (text, style) in enumerate(r):
                natural[i] = max(natural[i], max(self.sw(x, style) for x in text.split("\n")) + pad)
        if sum(natural) <= self.width:
            extra = (self.width - sum(natural)) / n
            return [w + extra for w in natural]
        if n > 1 and sum(natural[:-1]) <= 0.75 * self.width:
            return natural[:-1] + [self.width - sum(natural[:-1])]
        fixed, free = {}, set(range(n))
        while free:
            share = (self.width - sum(fixed.values())) / len(free)
            small = {i for i in free if natural[i] <= share}
            if not small:
                break
            for i in small:
                fixed[i] = natural[i]
            free -= small
        share = (self.width - sum(fixed.values())) / max(len(free), 1)
        return [fixed.get(i, share) for i in range(n)]

    def table(self, t):
        pdf = self.pdf
        head = [c for part in t["children"] if part["type"] == "table_head" for c in part["children"]]
        body = [row["children"] for part in t["children"] if part["type"] == "table_body" for row in part["children"]]
        head_row = [(_plain(c.get("children")), "B") for c in head]
        rows = [[(_plain(c.get("children")), "") for c in r] for r in body]
        self.font()
        widths = self._widths([head_row] + rows)
        pdf.set_line_width(0.2)
        pdf.set_draw_color(136)
        pdf.set_fill_color(238)
        if head_row:
            self._row(head_row, widths, fill=True)
        for r in rows:
            if not self._row(r, widths, fill=False, dry=True) and head_row:
                pdf.add_page()
                self._row(head_row, widths, fill=True)
            self._row(r, widths, fill=False)
        pdf.set_draw_color(0)
        self.font()
        pdf.ln(2)

    def _row(self, cells, widths, fill, dry=False):
        """Draw one row of cells at the current y (a new page first when it does not fit); ``dry``:
        only whether it fits on this page."""
        pdf, pad, lh = self.pdf, self.PAD, self.LINE
        lines = []
        for i, w in enumerate(widths):
            text, style = cells[i] if i < len(cells) else ("", "")
            lines.append((self._wrap(text, w - 2 * pad - 0.4, style), style))
        h = max(len(ls) for ls, _ in lines) * lh + 2 * pad
        if dry:
            return pdf.get_y() + h <= pdf.page_break_trigger
        if pdf.get_y() + h > pdf.page_break_trigger:
            pdf.add_page()
        x, y = pdf.l_margin, pdf.get_y()
        for (ls, style), w in zip(lines, widths):
            pdf.rect(x, y, w, h, style="DF" if fill else "D")
            self.font(style)
            for k, line in enumerate(ls):
                if line:
                    pdf.text(x + pad + 0.2, y + pad + (k + 0.5) * lh + 0.3 * pdf.font_size, line)
            x += w
        pdf.set_xy(pdf.l_margin, y + h)
        return True

    def images(self, imgs):
        """The images of a paragraph in rows (the assembly 150 mm wide, each other 85 mm), a new page
        when a row does not fit; images outside the folder, missing or SVG are left out."""
        pdf, gap = self.pdf, 2.0
        placed = []
        for t in imgs:
            path = _local_image(self.folder, t["attrs"]["url"])
            if path is None or path.suffix.lower() == ".svg":
                continue
            from PIL import Image

            with Image.open(path) as im:
                wpx, hpx = im.size
            w = 150.0 if _plain(t.get("children")) == "assembly" else 85.0
            placed.append((path, w, w * hpx / wpx))
        x, row_h = pdf.l_margin, 0.0
        for path, w, h in placed:
            if x > pdf.l_margin and x + w > pdf.l_margin + self.width + 1e-6:  # next row
                pdf.set_y(pdf.get_y() + row_h + gap)
                x, row_h = pdf.l_margin, 0.0
            if x == pdf.l_margin and pdf.get_y() + h > pdf.page_break_trigger:
                pdf.add_page()
            pdf.image(str(path), x, pdf.get_y(), w, h)
            x, row_h = x + w + gap, max(row_h, h)
        if placed:
            pdf.set_y(pdf.get_y() + row_h + gap)


def _line_runs(line):
    """The words of a set line [(x, text, style, spaced)] as runs of one style each: a word set after a space
    of its own style (``spaced``) joins the run before it with a space (which advances by the font's space
    width, the gap :meth:`_Page.flow` set them apart by), so that a line costs a text operator per run, not
    per word; a word set without a space, or after one of another style, starts a run at its own x."""
    runs = []
    for x, text, style, spaced in line:
        if runs and spaced and runs[-1][2] == style:
            runs[-1][1].append(text)
        else:
            runs.append((x, [text], style))
    return [(x, " ".join(words), style) for x, words, style in runs]


def _latin1(text):
    try:
        text.encode("latin-1")
    except UnicodeEncodeError:
        return False
    return True


def sheet_pdf(markdown_text: str, folder=None) -> bytes:
    """The sheet as an A4 PDF drawn directly from the Markdown's tokens (:class:`_Page`: headings,
    paragraphs, lists, tables, images; no HTML parser). Text in Latin-1 is set in the PDF's built-in
    Helvetica (no font file to read and embed); any other text in DejaVu Sans (from matplotlib's data,
    subset into the file)."""
    from fpdf import image_parsing

    # the renders are re-encoded by fpdf2 (decoded, rows padded, deflated): at zlib level 3 instead of the
    # default 6 the sheet takes about 20 % less CPU and its file is about 20 % larger (flat render backgrounds
    # deflate well at any level); fpdf2 reads the level from a module setting, restored on the way out
    level, image_parsing.SETTINGS.compression_level = image_parsing.SETTINGS.compression_level, IMAGE_ZLIB_LEVEL
    try:
        return _sheet_pdf(markdown_text, folder)
    finally:
        image_parsing.SETTINGS.compression_level = level


def _sheet_pdf(markdown_text, folder):
    from fpdf import FPDF

    pdf = FPDF(format="A4", unit="mm")
    pdf.set_creation_date(PDF_DATE)
    pdf.set_title(_title(markdown_text))
    pdf.set_producer("designtool")
    pdf.file_id = lambda: -1  # no /ID entry (fpdf2 would derive it from the time): deterministic bytes
    family = "helvetica"
    if not _latin1(markdown_text):
        family = "dejavu"
        for style, path in _font_files().items():
            pdf.add_font("dejavu", style, str(path))
    pdf.set_margins(12, 12, 12)
    pdf.set_auto_page_break(True, 12)
    pdf.add_page()
    page = _Page(pdf, family, None if folder is None else pathlib.Path(folder))
    page.font()
    page.blocks(_markdown_ast()(markdown_text))
    return bytes(pdf.output())


def write_sheets(folder, pdf=True):
    """Write ``setup_sheet.html`` (and ``setup_sheet.pdf``) next to ``setup_sheet.md`` in a build folder;
    returns the paths written."""
    folder = pathlib.Path(folder)
    md = (folder / MD_NAME).read_text(encoding="utf-8")
    out = [folder / HTML_NAME]
    files.atomic_write_text(out[0], sheet_html(md, folder))
    if pdf:
        out.append(folder / PDF_NAME)
        files.atomic_write_bytes(out[1], sheet_pdf(md, folder))
    return out
