"""The front end in a real browser: the Voilà design app driven in Debian's Chromium through
Playwright (docs/frontend.md). Every notebook through a JupyterLab server: tests/test_browser_lab.py;
the app's logic without a browser: tests/test_browser_logic.py; what they share: tests/_browser_support.py.

Voilà and JupyterLab are started from the test on a free 127.0.0.1 port. Every request the page makes
must go to that server (no CDN). Truth for the checks table is ``designtool design --json``, for the
parts ``designtool build``, for the pose an independent Rodrigues rotation of the manifest's anchors.
Screenshots of each step go to the test's tmp dir. Skipped, saying so, only where Chromium or
Playwright is not installed (``.ci/run`` installs chromium and chromium-driver).
"""
import io
import json
import os
import pathlib
import re
import time
import zipfile

import numpy as np

from _browser_support import (  # noqa: F401 (the fixtures are used by name)
    CLIPPED_JS, HEIGHT_MM, ROOT, T_PAGE_MS, _axe, _boxes, _checks_in_page, _cli, _cli_message, _csv,
    _effective_opacity, _foreground_bbox, _in_viewport, _kernel_pids, _pose_state, _rotate,
    _scroll_top, _set_slider, _set_text, _submit, _type_slowly, _upload, _wait_status, _wait_until,
    app, needs_chromium, pw, shots)


# -- point 1: no silent default patient; optional fields show what an empty field stands for ----------

@needs_chromium
def test_empty_height_is_refused_and_defaults_are_shown(app):
    page = app.page
    assert page.locator(".dt-height input").input_value() == ""  # no pre-filled patient
    page.get_by_role("button", name="Design").click()
    err = page.locator(".dt-error-height_mm .dt-error-text")
    err.wait_for(timeout=T_PAGE_MS)
    assert err.inner_text() == _cli_message("design", "--height-mm", "")
    assert "[1000, 2500] mm" in err.inner_text()
    assert page.locator("table.dt-checks").count() == 0
    assert page.get_by_role("button", name="Build parts").is_disabled()
    assert list(app.out.iterdir()) == []
    # the empty torque fields show the values of anthropometry/therapy.csv and who is cited for them
    rows = {r["quantity"]: r for r in _csv("therapy.csv")}
    tc, st = rows["therapy_torque_tc"], rows["therapy_torque_st"]
    ph = {k: page.locator(f".dt-therapy_torque_nm-{k} input").get_attribute("placeholder") for k in ("tc", "st")}
    assert ph["tc"].split()[0] == f"{float(tc['value']):g}" == "10" and ph["st"].split()[0] == f"{float(st['value']):g}" == "4"
    hint = page.locator(".dt-load-defaults").inner_text()
    for r in (tc, st):
        assert r["source"].split()[0] in hint and re.search(r"\((\d{4})\)", r["source"]).group(1) in hint
    # body mass: mean BMI (body_mass.csv, men for a patient given by height) x H^2, shown as the height is typed
    bmi = {r["sex"]: float(r["value"]) for r in _csv("body_mass.csv") if r["statistic"] == "mean_bmi"}
    _set_text(page, ".dt-height", HEIGHT_MM)
    want = f"{bmi['male'] * (HEIGHT_MM / 1000) ** 2:.1f}"
    page.wait_for_function(f"() => (document.querySelector('.dt-body_mass_kg input')?.placeholder || '').startsWith('{want}')",
                           timeout=T_PAGE_MS)
    assert want in page.locator(".dt-mass-estimate").inner_text()
    placeholders = page.eval_on_selector_all(".dt-app input", "els => els.map(e => e.placeholder)")
    assert not any(p.strip().lower() == "default" for p in placeholders), placeholders
    # sex + percentile: an empty percentile is refused too
    page.get_by_role("button", name="sex + percentile").click()
    page.get_by_role("button", name="Design").click()
    perr = page.locator(".dt-error-percentile .dt-error-text")
    perr.wait_for(timeout=T_PAGE_MS)
    assert perr.inner_text() == _cli_message("design", "--sex", "male", "--percentile", "")
    page.get_by_role("button", name="height", exact=True).click()
    # issue 31, point 6: after the mode switch the percentile's message is hidden with its field; the status
    # must not send the clinician to a red field that cannot be seen
    page.wait_for_function("""() => !/marked in red/.test(document.querySelector('.dt-status')?.innerText || '')
        || [...document.querySelectorAll('.dt-error-text')].some(e => e.offsetParent !== null)""", timeout=15_000)


# -- point 4 (and Enter runs Design, point 6): the checks table --------------------------------------

@needs_chromium
def test_design_step_matches_the_cli(app):
    page = app.page
    _submit(page, ".dt-height", HEIGHT_MM)  # Enter, not the button
    page.wait_for_selector("table.dt-checks tr.dt-check", timeout=T_PAGE_MS)
    page.wait_for_selector(".dt-view canvas", timeout=T_PAGE_MS)
    page.wait_for_timeout(1500)  # let WebGL draw a frame
    page.screenshot(path=str(app.shots / "1_design.png"), full_page=True)
    cli = _cli("design", "--height-mm", f"{HEIGHT_MM:g}", "--json")
    assert cli.returncode in (0, 1), cli.stderr
    doc = json.loads(cli.stdout)
    want = [{k: c[k] for k in ("name", "passed", "value", "limit")} for c in doc["checks"]]
    assert _checks_in_page(page) == want
    assert "Design " + doc["design_id"] in page.locator(".dt-status").inner_text()
    assert app.external == [], f"the page loaded from outside the server: {app.external}"


@needs_chromium
def test_enter_designs_the_patient_in_the_field(app):
    """Issue 31, point 1: "55" typed at 120 ms a key and Enter 80 ms later designs the 55th percentile (it
    designed the 5th: the Enter reached the kernel before the last keystroke); "1700" typed fast and Enter at
    once designs 1700 mm. Truth: the design id of ``designtool design`` for the same patient."""
    page = app.page
    page.get_by_role("button", name="sex + percentile").click()
    page.locator(".dt-sex select").select_option("female")
    page.wait_for_timeout(300)
    want = json.loads(_cli("design", "--sex", "female", "--percentile", "55", "--json").stdout)["design_id"]
    before = re.search(r"Design ([0-9a-f]+)", page.locator(".dt-status").inner_text()).group(1)  # 1700 mm
    _type_slowly(page, ".dt-percentile", "55")
    page.wait_for_function(f"() => /Design [0-9a-f]+/.test(document.querySelector('.dt-status').innerText)"
                           f" && !document.querySelector('.dt-status').innerText.includes('{before}')", timeout=T_PAGE_MS)
    status = page.locator(".dt-status").inner_text()
    assert want in status and "female 55th percentile" in status, status
    assert page.locator(".dt-percentile input").input_value() == "55"
    page.get_by_role("button", name="height", exact=True).click()
    want = json.loads(_cli("design", "--height-mm", f"{HEIGHT_MM:g}", "--json").stdout)["design_id"]
    _type_slowly(page, ".dt-height", f"{HEIGHT_MM:g}", delay_ms=15, enter_after_ms=0)
    _wait_status(page, want)
    assert page.locator(".dt-error-height_mm").inner_text().strip() == ""
    assert f"H = {HEIGHT_MM:g} mm" in page.locator(".dt-status").inner_text()


@needs_chromium
def test_checks_table_reads_for_people(app):
    """Plain names beside the ids, a unit and the direction of each limit, numbers without exponents on
    one line. Truth for the direction: the CLI's pass flag must follow from value (direction) limit."""
    page = app.page
    doc = json.loads(_cli("design", "--height-mm", f"{HEIGHT_MM:g}", "--json").stdout)
    ops = {"\u2265": np.greater_equal, "\u2264": np.less_equal, "<": np.less, ">": np.greater}
    rows = page.locator("table.dt-checks tr.dt-check")
    assert rows.count() == len(doc["checks"])
    for i, c in enumerate(doc["checks"]):
        r = rows.nth(i)
        plain = r.locator("td.dt-plain").inner_text()
        assert c["name"] in plain and len(plain.replace(c["name"], "").strip()) > 5, plain  # a name beside the id
        assert r.locator("td.dt-unit").inner_text().strip(), c["name"]
        op = r.locator("td.dt-direction").inner_text().strip()
        assert op in ops, (c["name"], op)
        if not (c["name"] == "cable_strength" and not np.isfinite(c["value"])):
            assert bool(ops[op](c["value"], c["limit"])) == c["passed"], (c["name"], op, c["value"], c["limit"])
        for cell, exact in (("td.dt-value", c["value"]), ("td.dt-limit", c["limit"])):
            loc = r.locator(cell)
            text = loc.inner_text().strip()
            assert not re.search(r"\de[-+]?\d", text), (c["name"], text)
            if np.isfinite(exact):
                shown = float(text.replace("\u2009", "").replace(",", ""))
                assert abs(shown - exact) <= max(5e-4 * abs(exact), 1e-6), (c["name"], text, exact)
            line = float(loc.evaluate("e => parseFloat(getComputedStyle(e).lineHeight) || 18"))
            assert loc.evaluate("e => e.getClientRects().length") == 1
            assert loc.evaluate("e => e.scrollWidth <= e.clientWidth + 1"), (c["name"], text)
            assert loc.evaluate("e => { const r = document.createRange(); r.selectNodeContents(e);"
                                " return r.getClientRects().length; }") == 1, (c["name"], text, line)  # one line


# -- point 5: the 3D view -----------------------------------------------------------------------------

@needs_chromium
def test_3d_view_has_a_legend_numbers_and_fills_its_canvas(app):
    page = app.page
    legend = page.locator(".dt-legend").inner_text()
    for words in ("TC axis", "ST axis", "base ring", "platform ring", "cables 1-4"):
        assert words in legend, words
    view = page.locator(".dt-view")
    labels = view.evaluate("e => [...e.querySelectorAll('*')].filter(x => x.children.length === 0)"
                           ".map(x => x.textContent.trim())")
    assert {"1", "2", "3", "4", "TC", "ST"} <= set(labels), labels
    canvas = page.locator(".dt-view canvas").first
    canvas.scroll_into_view_if_needed()
    page.wait_for_timeout(500)
    fx, fy, _ = _foreground_bbox(canvas.screenshot())
    assert max(fx, fy) >= 0.6, f"the robot covers only {fx:.0%} x {fy:.0%} of its canvas"


@needs_chromium
def test_slider_moves_the_3d_view(app):
    page = app.page
    canvas = page.locator(".dt-view canvas").first
    before_png = canvas.screenshot()
    before = _pose_state(page)
    assert before["pose_deg"] == [0.0, 0.0]
    _set_slider(page, ".dt-slider-talocrural", "15")
    _set_slider(page, ".dt-slider-subtalar", "-10")
    page.wait_for_function("() => { const e = document.querySelector('.dt-pose-text');"
                           " return e && JSON.parse(e.dataset.state).pose_deg[1] === -10; }", timeout=T_PAGE_MS)
    page.wait_for_timeout(1500)
    after_png = canvas.screenshot()
    canvas.screenshot(path=str(app.shots / "2_view3d_canvas.png"))
    after = _pose_state(page)
    assert after["pose_deg"] == [15.0, -10.0]
    # cable lengths at the pose from the manifest: p' = R_TC(15) R_ST(-10) p (PoE, space frame)
    doc = json.loads(_cli("design", "--height-mm", f"{HEIGHT_MM:g}", "--json").stdout)
    P = np.array([a["platform"] for a in doc["anchors"]])
    B = np.array([a["base"] for a in doc["anchors"]])
    moved = _rotate(_rotate(P, doc["axes"]["subtalar"], np.radians(-10)), doc["axes"]["talocrural"], np.radians(15))
    np.testing.assert_allclose(after["cable_length_mm"], np.linalg.norm(moved - B, axis=1), rtol=1e-9)
    assert after["cable_length_mm"] != before["cable_length_mm"]
    from PIL import Image

    a = np.asarray(Image.open(io.BytesIO(before_png)).convert("RGB"), float)
    b = np.asarray(Image.open(io.BytesIO(after_png)).convert("RGB"), float)
    assert a.shape == b.shape and np.abs(a - b).max() > 0, "the 3D view did not redraw after the slider moved"
    # the slider is a labelled native range input: found by its label, moved by the keyboard (one step)
    rng = page.get_by_label("TC [deg]", exact=True)
    rng.focus()
    page.keyboard.press("ArrowRight")
    page.wait_for_function("() => JSON.parse(document.querySelector('.dt-pose-text').dataset.state).pose_deg[0] === 15.5",
                           timeout=T_PAGE_MS)


# -- points 2, 3 and 6 (errors do not shift the layout) ----------------------------------------------

@needs_chromium
def test_bad_input_greys_out_the_last_design_with_the_cli_message(app):
    page = app.page
    design_id = re.search(r"Design ([0-9a-f]+)", page.locator(".dt-status").inner_text()).group(1)
    _scroll_top(page)
    layout = ".dt-app input, .dt-app button, .dt-app select, .dt-legend, table.dt-checks"
    before = _boxes(page, layout)
    for text, args in (("tall", ("--height-mm", "tall")), ("2500.0000001", ("--height-mm", "2500.0000001"))):
        _submit(page, ".dt-height", text)
        err = page.locator(".dt-error-height_mm .dt-error-text")
        page.wait_for_function(f"() => (document.querySelector('.dt-error-height_mm')?.innerText || '').includes({text!r})",
                               timeout=T_PAGE_MS)
        assert err.inner_text() == _cli_message("design", *args)
        _scroll_top(page)
        assert _boxes(page, layout) == before, "the error moved the form or the results"
    assert "2500.0000001 mm is outside" in err.inner_text()
    page.screenshot(path=str(app.shots / "4_stale.png"), full_page=True)
    banner = page.locator(".dt-banner").inner_text()
    assert design_id in banner and f"H = {HEIGHT_MM:g} mm" in banner
    body = page.locator(".dt-results-body")
    assert float(body.evaluate("e => getComputedStyle(e).opacity")) < 0.5
    assert page.get_by_role("button", name="Build parts").is_disabled()
    assert page.locator("a.dt-zip").count() == 0
    _submit(page, ".dt-height", HEIGHT_MM)
    page.wait_for_function("() => !document.querySelector('.dt-banner')", timeout=T_PAGE_MS)
    assert float(body.evaluate("e => getComputedStyle(e).opacity")) == 1.0
    assert page.locator(".dt-error-height_mm").inner_text().strip() == ""


# -- point 6: the page speaks to the clinician --------------------------------------------------------

@needs_chromium
def test_layout_for_the_clinician(app):
    page = app.page
    text = page.locator("body").inner_text()
    for word in ("served by", "Voil", "designtool.ui", "app.ipynb", "/tmp", "/work", ".py"):
        assert word not in text, f"the page shows {word!r}"
    _scroll_top(page)
    for name in ("Design", "Build parts"):
        assert _in_viewport(page, page.get_by_role("button", name=name)), f"{name} is out of sight after Design"
    # no label or placeholder cut off
    # (a button's scrollWidth hides its ellipsis: measure the text with the element's font instead)
    cut = page.eval_on_selector_all(".dt-app .widget-label, .dt-app button", """els => {
        const c = document.createElement('canvas').getContext('2d');
        return els.filter(e => e.offsetParent !== null && e.textContent.trim()).filter(e => {
            const s = getComputedStyle(e); c.font = s.font;
            const room = e.getBoundingClientRect().width - parseFloat(s.paddingLeft) - parseFloat(s.paddingRight)
                - parseFloat(s.borderLeftWidth) - parseFloat(s.borderRightWidth);
            const icons = [...e.querySelectorAll('i')].reduce((a, i) => a + i.getBoundingClientRect().width + 4, 0);
            const clips = s.overflowX !== 'visible' || s.textOverflow === 'ellipsis';
            return clips && c.measureText(e.textContent.trim()).width + icons > room + 1; }).map(e => e.textContent.trim()); }""")
    assert cut == [], f"labels cut off: {cut}"
    cut = page.eval_on_selector_all(".dt-app input[type=text], .dt-app input:not([type])", """els => {
        const c = document.createElement('canvas').getContext('2d');
        return els.filter(e => e.offsetParent !== null && e.placeholder).filter(e => {
            const s = getComputedStyle(e); c.font = s.font;
            const room = e.clientWidth - parseFloat(s.paddingLeft) - parseFloat(s.paddingRight);
            return c.measureText(e.placeholder).width > room; }).map(e => e.placeholder); }""")
    assert cut == [], f"placeholders cut off: {cut}"


# -- point 7 (and the download as a button): build, zip, setup sheet ----------------------------------

def _md_table(md, heading):
    """The rows of the first Markdown table after ``## heading`` (independent of the HTML renderer)."""
    part = md.split(f"## {heading}", 1)[1]
    rows = [ln for ln in part.splitlines() if ln.startswith("|")]
    rows = [r for r in rows if not set(r) <= set("|-")]
    end = next((i for i, r in enumerate(rows) if i and r.count("|") != rows[0].count("|")), len(rows))
    return [[c.strip() for c in r.strip("|").split("|")] for r in rows[:end]]


@needs_chromium
def test_build_parts_zip_and_setup_sheet_equal_the_cli_build(app, tmp_path):
    import trimesh

    import datetime

    page = app.page
    # issue 31, point 3: with the cited therapy envelope (docs/loads.md) a 1700 mm patient's design fails
    # therapy_envelope (152 N against 150 N); designtool build refuses it without --force, and so must the app
    design = _cli("design", "--height-mm", f"{HEIGHT_MM:g}", "--json")
    failed = [c for c in json.loads(design.stdout)["checks"] if not c["passed"]]
    assert failed, "the premise: the 1700 mm design fails a check"
    note = re.search(r"designtool: note: (.*)", design.stderr).group(1)  # the CLI's note after a failing design
    warning = page.locator(".dt-warning").first.inner_text(timeout=20_000)
    assert "Optimise" in warning and re.findall(r"\d+\.\d N", note) and all(
        peak in warning for peak in re.findall(r"\d+\.\d N", note)), (warning, note)
    before = sorted(p.name for p in app.out.iterdir())
    page.get_by_role("button", name="Build parts").click()
    refused = page.locator(".dt-refused")
    refused.wait_for(timeout=T_PAGE_MS)
    cli_refused = _cli("build", "--height-mm", f"{HEIGHT_MM:g}", "--no-slice", "--out", str(tmp_path / "refused"))
    assert cli_refused.returncode == 1 and "fails its checks" in cli_refused.stderr
    assert not (tmp_path / "refused").exists() or not any((tmp_path / "refused").iterdir())
    for c in failed:  # the check, its value and its limit, as the CLI's refusal gives them
        assert c["name"] in refused.inner_text() and f"{c['value']:.4g}, limit {c['limit']:.4g}" in refused.inner_text()
    assert page.locator("a.dt-zip").count() == 0 and sorted(p.name for p in app.out.iterdir()) == before
    page.get_by_label(re.compile("^build anyway")).check()
    page.get_by_role("button", name="Build parts").click()
    page.wait_for_selector("a.dt-zip", timeout=T_PAGE_MS)
    page.screenshot(path=str(app.shots / "3_build.png"), full_page=True)
    download = page.get_by_role("button", name=re.compile("^Download all files"))
    assert _in_viewport(page, download), "the download is out of sight"
    with page.expect_download(timeout=T_PAGE_MS) as dl:
        download.click()
    zpath = tmp_path / "parts.zip"
    dl.value.save_as(zpath)
    # --force, as "build anyway" (the parts do not depend on the checks)
    cli = _cli("build", "--height-mm", f"{HEIGHT_MM:g}", "--no-slice", "--force", "--out", str(tmp_path / "cli"))
    (folder,) = (tmp_path / "cli").iterdir()
    checks = json.loads((folder / "manifest.json").read_text())["build"]["checks"]
    assert cli.returncode == (0 if all(c["passed"] for c in checks) else 1), cli.stderr
    want = {p.name: p.read_bytes() for p in folder.glob("*.stl")}
    with zipfile.ZipFile(zpath) as z:
        got = {pathlib.PurePosixPath(n).name: z.read(n) for n in z.namelist() if n.endswith(".stl")}
        names = {pathlib.PurePosixPath(n).name: n for n in z.namelist()}
        md = z.read(names["setup_sheet.md"]).decode()
        pdf = z.read(names["setup_sheet.pdf"])
        zip_html = z.read(names["setup_sheet.html"])
    assert {"assembly.3mf", "setup_sheet.md", "setup_sheet.html", "setup_sheet.pdf", "manifest.json"} <= set(names)
    assert sorted(got) == sorted(want) and want
    for name, data in got.items():
        assert data == want[name], f"{name} differs from designtool build"
        mesh = trimesh.load(io.BytesIO(data), file_type="stl")
        assert mesh.is_watertight, f"{name} is not watertight"
    cli_md = (folder / "setup_sheet.md").read_text()  # the same sheet: both built although the checks fail
    assert [ln for ln in md.splitlines() if ln] == [ln for ln in cli_md.splitlines() if ln]
    assert folder.name in page.locator(".dt-status").inner_text()
    # the printable sheet: its own button; opened alone (file://) it shows the hole table and every render
    with page.expect_download(timeout=T_PAGE_MS) as dl:
        page.get_by_role("button", name=re.compile("^Setup sheet to print")).click()
    html_path = tmp_path / "setup_sheet.html"
    dl.value.save_as(html_path)
    assert html_path.read_bytes() == zip_html
    sheet_page = page.context.new_page()
    try:
        sheet_page.goto(html_path.as_uri())
        table = sheet_page.locator("table", has=sheet_page.locator("th", has_text="platform hole"))
        cells = table.evaluate("t => [...t.rows].map(r => [...r.cells].map(c => c.innerText.trim()))")
        assert cells == _md_table(md, "Anchors") and len(cells) == 5  # header + cables 1-4
        imgs = sheet_page.evaluate("() => [...document.images].map(i => [i.alt, i.complete && i.naturalWidth > 0])")
        renders = re.findall(r"!\[([^\]]*)\]\(render_[^)]+\.png\)", md)
        assert [a for a, _ in imgs] == renders and all(ok for _, ok in imgs) and renders
        printed = sheet_page.pdf(format="A4")  # the browser's print of the page
        assert printed.startswith(b"%PDF") and len(re.findall(rb"/Type\s*/Page[^s]", printed)) >= 2
        sheet_page.screenshot(path=str(app.shots / "6_setup_sheet.png"), full_page=True)
        html_text = sheet_page.locator("body").inner_text()
    finally:
        sheet_page.close()
    # issue 31, point 8: both sheets state the date, the patient, the verdict and that this design is not
    # the optimised one (the PDF read back with pypdf, independent of fpdf2 that writes it)
    import pypdf

    pdf_text = "\n".join(pg.extract_text() for pg in pypdf.PdfReader(io.BytesIO(pdf)).pages)
    today = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d")
    for name, text in (("html", html_text), ("pdf", pdf_text)):
        t = " ".join(text.split())
        assert f"Date: {today}" in t, name
        assert f"H = {HEIGHT_MM:.1f} mm, right foot" in t, name
        assert "FAILS its design checks" in t and all(c["name"] in t for c in failed), name
        assert "Built with --force although these design checks fail" in t, name
        assert "not optimised" in t, name
    assert pdf.startswith(b"%PDF-") and len(re.findall(rb"/Type\s*/Page[^s]", pdf)) >= 2
    assert len(re.findall(rb"/Subtype\s*/Image", pdf)) == len(renders)
    # the same renderer on the CLI's build folder gives the same bytes (what designtool build will write)
    from designtool.io import sheet

    assert sheet.sheet_html(md, folder).encode() == zip_html and sheet.sheet_pdf(md, folder) == pdf


@needs_chromium
def test_hovering_a_part_names_it(app):
    page = app.page
    canvas = page.locator(".dt-view canvas").first
    canvas.scroll_into_view_if_needed()
    page.wait_for_timeout(1000)
    _, _, im = _foreground_bbox(canvas.screenshot())
    parts = set(_pose_state(page)["parts"])
    assert parts
    grey = np.argwhere(np.abs(im - np.array([0xB0, 0xB0, 0xB0])).sum(-1) < 40)  # a shank part's colour, shaded
    green = np.argwhere(np.abs(im - np.array([0x9A, 0xCD, 0x32])).sum(-1) < 60)
    box = canvas.bounding_box()
    hovered = None
    for pts in (grey, green):
        for y, x in pts[:: max(1, len(pts) // 8)][:8]:
            page.mouse.move(box["x"] + x * box["width"] / im.shape[1], box["y"] + y * box["height"] / im.shape[0], steps=2)
            page.wait_for_timeout(300)
            m = re.search(r"part: (\S+)", page.locator(".dt-hover").inner_text())
            if m:
                hovered = m.group(1)
                break
        if hovered:
            break
    assert hovered in parts, f"hovering the parts showed no part name ({hovered!r})"


@needs_chromium
def test_a_change_after_build_greys_the_build_and_withdraws_the_program(app):
    """Issue 31, point 2: after Build and Make program, a change of the patient greys the progress bar, the
    "built N parts" line and the program, and withdraws the program's CSV as it withdraws the zip."""
    page = app.page
    page.get_by_role("button", name="Make program").click()  # "build anyway" is still ticked (program --force)
    page.wait_for_selector("a.dt-program-csv", timeout=T_PAGE_MS)
    assert "built" in page.locator(".dt-progress-label").inner_text()
    _set_text(page, ".dt-height", "1750")
    page.wait_for_selector(".dt-banner", timeout=T_PAGE_MS)
    page.wait_for_function("() => !document.querySelector('a.dt-program-csv')", timeout=15_000)
    assert page.locator("a.dt-zip").count() == 0
    for css in (".dt-progress", ".dt-progress-label", ".dt-program"):
        assert _effective_opacity(page.locator(css).first) < 0.5, css
    _submit(page, ".dt-height", HEIGHT_MM)
    page.wait_for_function("() => !document.querySelector('.dt-banner')", timeout=T_PAGE_MS)
    assert _effective_opacity(page.locator(".dt-progress").first) == 1.0


@needs_chromium
def test_bad_height_shows_the_cli_message_and_builds_nothing(app):
    page = app.page
    before = sorted(p.name for p in app.out.iterdir())
    message = _cli_message("design", "--height-mm", "5000")
    _set_text(page, ".dt-height", "5000")
    page.get_by_role("button", name="Build parts").click()  # Build designs again from the form first
    err = page.locator(".dt-error-height_mm .dt-error-text")
    err.wait_for(timeout=T_PAGE_MS)
    page.screenshot(path=str(app.shots / "4_bad_height.png"), full_page=True)
    assert err.inner_text() == message
    assert page.locator("a.dt-zip").count() == 0
    assert page.locator(".dt-results.dt-stale table.dt-checks").count() == 1  # the last design, greyed out
    page.get_by_role("button", name="Design").click()
    page.wait_for_timeout(1000)
    assert err.inner_text() == message
    assert sorted(p.name for p in app.out.iterdir()) == before, "bad input built something"


@needs_chromium
def test_axes_file_upload_designs_as_the_cli(app, tmp_path):
    page = app.page
    axes = tmp_path / "axes.json"
    meter = _cli("meter", "--height-mm", f"{HEIGHT_MM:g}", "--seed", "3", "--save-axes", str(axes))
    assert meter.returncode == 0, meter.stderr
    cli = _cli("design", "--height-mm", f"{HEIGHT_MM:g}", "--axes", str(axes), "--json")
    assert cli.returncode in (0, 1), cli.stderr
    doc = json.loads(cli.stdout)
    _set_text(page, ".dt-height", HEIGHT_MM)
    _upload(page, axes)
    # issue 31, point 6: the upload shows the file's name (the button only counts files: "(1)")
    page.wait_for_function("() => (document.querySelector('.dt-axes-name')?.innerText || '').includes('axes.json')",
                           timeout=15_000)
    page.get_by_role("button", name="Design").click()
    page.wait_for_function(f"() => (document.querySelector('.dt-status')?.innerText || '').includes('{doc['design_id']}')",
                           timeout=T_PAGE_MS)
    page.screenshot(path=str(app.shots / "5_axes_file.png"), full_page=True)
    want = [{k: c[k] for k in ("name", "passed", "value", "limit")} for c in doc["checks"]]
    assert _checks_in_page(page) == want
    bad = tmp_path / "bad.json"
    bad.write_text('{"talocrural": {"omega": [0, 0, 1]}}')
    message = _cli_message("design", "--axes", str(bad))
    _upload(page, bad)
    page.get_by_role("button", name="Design").click()
    err = page.locator(".dt-error-axes .dt-error-text")
    err.wait_for(timeout=T_PAGE_MS)
    assert err.inner_text() == message  # both name the file by its name
    # issue 31, point 6: a left foot's file for the right foot: the whole message, nothing cut off or covered
    left = tmp_path / "left_foot_axes.json"
    assert _cli("meter", "--height-mm", f"{HEIGHT_MM:g}", "--side", "left", "--seed", "3", "--save-axes",
                str(left)).returncode == 0
    message = _cli_message("design", "--height-mm", f"{HEIGHT_MM:g}", "--axes", str(left))
    _upload(page, left)
    page.wait_for_function("() => (document.querySelector('.dt-axes-name')?.innerText || '').includes('left_foot_axes.json')",
                           timeout=15_000)
    page.get_by_role("button", name="Design").click()
    page.wait_for_function("(m) => (document.querySelector('.dt-error-axes')?.innerText || '').trim() === m", arg=message,
                           timeout=T_PAGE_MS)
    err.scroll_into_view_if_needed()
    assert err.evaluate(CLIPPED_JS) == [], message
    page.get_by_role("button", name="published axes").click()
    page.wait_for_function("() => !document.querySelector('.dt-axes-name')", timeout=15_000)


# -- accessibility: axe-core (vendored from npm) on the built page ------------------------------------

@needs_chromium
def test_accessibility_axe_focus_and_a_narrow_window(app):
    """Issue 31, point 7: axe-core (vendored), every WCAG 2.0/2.1 A and AA rule, on the app after a design
    that fails its checks (warning, "build anyway", the Optimise note shown): no violation at all; every
    control shows a focus outline of 2 px or more; at 800 px the checks table is readable (no cell cut off)."""
    page = app.page
    _submit(page, ".dt-height", HEIGHT_MM)
    page.wait_for_function("() => !document.querySelector('.dt-banner')", timeout=T_PAGE_MS)
    page.locator(".dt-warning").first.wait_for(timeout=T_PAGE_MS)
    found = _axe(page, app.shots)
    assert found == [], f"axe (WCAG 2.0/2.1 A + AA): {found}"
    for target in (page.locator(".dt-height input"), page.get_by_role("button", name="Design"),
                   page.get_by_role("button", name="Optimise"), page.locator(".dt-side select")):
        target.focus()
        width, style = target.evaluate("e => { const s = getComputedStyle(e); return [parseFloat(s.outlineWidth), s.outlineStyle]; }")
        assert width >= 2 and style != "none", (target, width, style)
    page.set_viewport_size({"width": 800, "height": 1400})
    try:
        page.wait_for_timeout(800)
        cells = page.locator("table.dt-checks td")
        cut = []
        for i in range(cells.count()):
            cell = cells.nth(i)
            cell.scroll_into_view_if_needed()
            bad = cell.evaluate(CLIPPED_JS)
            if bad:
                cut.append((cell.inner_text()[:40], bad))
        page.screenshot(path=str(app.shots / "7_800px.png"), full_page=True)
        assert cut == [], f"checks table cut off at 800 px: {cut}"
    finally:
        page.set_viewport_size({"width": 1280, "height": 1400})
    assert app.external == [], app.external


@needs_chromium
def test_reload_shuts_the_kernel_down_and_stops_a_build(app):
    """Issue 31, point 5: a page visit's kernel ends with the page: a reload shuts the old kernel down (Voila's
    unload beacon, refused with 403 '_xsrf' before), and a reload in the middle of Build parts stops the build
    (its kernel is gone and no build folder is completed)."""
    page = app.page
    (old,) = _kernel_pids(app.proc)
    page.reload(timeout=T_PAGE_MS)
    page.get_by_role("button", name="Design").wait_for(timeout=T_PAGE_MS)
    assert _wait_until(lambda: old not in _kernel_pids(app.proc) and len(_kernel_pids(app.proc)) == 1), \
        f"the old kernel {old} still runs after a reload: {_kernel_pids(app.proc)}"
    assert "'_xsrf' argument missing" not in app.log.read_text()
    want = json.loads(_cli("design", "--height-mm", "1753", "--json").stdout)
    assert all(c["passed"] for c in want["checks"])  # builds without "build anyway"
    _submit(page, ".dt-height", "1753")
    _wait_status(page, want["design_id"])
    (building,) = _kernel_pids(app.proc)
    page.get_by_role("button", name="Build parts").click()
    page.wait_for_function("() => /^2\\/4/.test(document.querySelector('.dt-progress-label')?.innerText || '')",
                           timeout=T_PAGE_MS)
    page.reload(timeout=T_PAGE_MS)
    page.get_by_role("button", name="Design").wait_for(timeout=T_PAGE_MS)
    assert _wait_until(lambda: building not in _kernel_pids(app.proc)), "the building kernel still runs"
    time.sleep(2)
    assert not (app.out / want["design_id"] / "manifest.json").exists()
    assert not (app.out / f"{want['design_id']}.zip").exists()


# -- the clinician's whole path, timed (figures in the closing note; no timing is asserted) ------------

@needs_chromium
def test_clinician_path_timed(app, tmp_path):
    """A new session: patient by sex + percentile, Design, read three values, move a joint, Build,
    download, open the setup sheet. The times go to ``timings.json`` beside the screenshots. The patient is
    the 50th-percentile woman, whose heuristic design fails (the Optimise path a clinician takes): the CLI's
    ``design --optimize`` of her is the one tests/test_browser_logic.py and tests/test_assembly.py read too
    (made once per session, tests/_cli_support.py)."""
    page = app.page
    t = {}
    t0 = time.monotonic()
    page.reload(timeout=T_PAGE_MS)
    page.get_by_role("button", name="Design").wait_for(timeout=T_PAGE_MS)
    t["interactive_s"] = time.monotonic() - t0
    page.get_by_role("button", name="sex + percentile").click()
    page.locator(".dt-sex select").select_option("female")
    _set_text(page, ".dt-percentile", "50")
    t1 = time.monotonic()
    page.get_by_role("button", name="Design").click()
    page.wait_for_selector("table.dt-checks tr.dt-check", timeout=T_PAGE_MS)
    page.wait_for_selector(".dt-view canvas", timeout=T_PAGE_MS)
    t["design_s"] = time.monotonic() - t1
    t4 = time.monotonic()
    page.get_by_role("button", name="Optimise").click()
    page.wait_for_selector("table.dt-compare", timeout=T_PAGE_MS)
    page.wait_for_selector(".dt-view canvas", timeout=T_PAGE_MS)
    t["optimise_s"] = time.monotonic() - t4
    cli = json.loads(_cli("design", "--sex", "female", "--percentile", "50", "--optimize", "--json").stdout)
    table = page.locator("table.dt-compare")
    assert float(table.get_attribute("data-optimum-peak")) == cli["optimize"]["optimum"]["required_peak_tension_n"]
    assert float(table.get_attribute("data-heuristic-peak")) == cli["optimize"]["heuristic"]["required_peak_tension_n"]
    # the optimum beats the heuristic inside the buildable set (the Turmell-Meter's base in the screen: issue 30)
    assert cli["optimize"]["improved"] is True
    assert float(table.get_attribute("data-optimum-peak")) < float(table.get_attribute("data-heuristic-peak")) - 1.0
    # issue 31, point 4: the motors (the CLI's heuristic design and its --optimize design), the stroke to 0.01 mm
    # against its limit, the verdicts in words (no check id)
    heuristic = json.loads(_cli("design", "--sex", "female", "--percentile", "50", "--json").stdout)
    row = lambda name: [table.locator(f"tr[data-name='{name}'] td.dt-{k}").inner_text() for k in ("heuristic", "optimum")]  # noqa: E731
    assert row("motor") == [heuristic["actuation"]["motor_choice"]["motor"]["model"],
                            cli["actuation"]["motor_choice"]["motor"]["model"]]
    stroke = row(f"cable stroke (at most {cli['optimize']['optimum']['stroke_limit_mm']:g} mm)")
    assert stroke[1].startswith(f"{cli['optimize']['optimum']['max_stroke_mm']:.2f} mm ("), stroke
    assert not any("_" in v for v in row("verdict")), row("verdict")
    found = _axe(page, app.shots, "axe_optimise.json")  # the comparison table, the optimum shown
    assert found == [], f"axe (WCAG 2.0/2.1 A + AA) after Optimise: {found}"
    status = page.locator(".dt-status").inner_text()
    assert cli["design_id"] in status and "female 50th percentile" in status  # value 1: which design, for whom
    clearance = next(c for c in _checks_in_page(page) if c["name"] == "clearance")
    assert clearance["value"] == next(c for c in cli["checks"] if c["name"] == "clearance")["value"]  # value 2
    _set_slider(page, ".dt-slider-talocrural", "10")
    page.wait_for_function("() => JSON.parse(document.querySelector('.dt-pose-text').dataset.state).pose_deg[0] === 10",
                           timeout=T_PAGE_MS)
    assert len(_pose_state(page)["cable_length_mm"]) == 4  # value 3: the cable lengths at the pose
    t2 = time.monotonic()
    page.get_by_role("button", name="Build parts").click()
    page.wait_for_selector("a.dt-zip", timeout=T_PAGE_MS)
    t["build_s"] = time.monotonic() - t2
    t3 = time.monotonic()
    with page.expect_download(timeout=T_PAGE_MS) as dl:
        page.get_by_role("button", name=re.compile("^Download all files")).click()
    dl.value.save_as(tmp_path / "parts.zip")
    t["download_s"] = time.monotonic() - t3
    with page.expect_download(timeout=T_PAGE_MS) as dl:
        page.get_by_role("button", name=re.compile("^Setup sheet to print")).click()
    dl.value.save_as(tmp_path / "sheet.html")
    sheet_page = page.context.new_page()
    sheet_page.goto((tmp_path / "sheet.html").as_uri())
    assert cli["design_id"] in sheet_page.title()
    sheet_text = " ".join(sheet_page.locator("body").inner_text().split())
    sheet_page.close()
    # issue 31, point 8: the sheet of the optimum says so, with the patient and the verdict
    assert "Design: optimised" in sheet_text
    assert "female 50th percentile" in sheet_text
    assert "Verdict: all design checks pass" in sheet_text
    t["total_s"] = time.monotonic() - t0
    t["first_page_interactive_s"] = app.first_load_s
    t["loadavg_1min"] = os.getloadavg()[0]
    (app.shots / "timings.json").write_text(json.dumps(t, indent=1))
    print("clinician path:", json.dumps({k: round(v, 2) for k, v in t.items()}))
    assert zipfile.ZipFile(tmp_path / "parts.zip").testzip() is None
    assert app.external == [], app.external
