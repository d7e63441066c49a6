"""The design app's logic without a browser (docs/frontend.md; these run everywhere): form parsing, the
CLI's messages, numbers for people, the 3D view's pose and parts, the setup sheet, Optimise, the axes
upload and the motion program, each against the CLI or an independent computation. The app in
Chromium: tests/test_browser.py."""
import csv
import io
import json
import os
import re
import subprocess
import zipfile

import numpy as np
import pytest

from _browser_support import (  # noqa: F401 (the fixtures are used by name)
    ROOT, _cli, _cli_message, _rotate)


def test_form_parsing_names_the_field():
    from designtool.ui import app as A

    assert A.patient_spec({"mode": "height", "height_mm": " 1700 ", "sex": "male", "percentile": "5"}).height_mm == 1700.0
    spec = A.patient_spec({"mode": "percentile", "height_mm": "1700", "sex": "male", "percentile": "5"})
    assert (spec.height_mm, spec.sex, spec.percentile) == (None, "male", 5.0)
    with pytest.raises(ValueError, match=re.escape("height_mm: 'tall' is not a number (allowed [1000, 2500] mm)")):
        A.patient_spec({"mode": "height", "height_mm": "tall"})
    with pytest.raises(ValueError, match=r"^height_mm: a number is required"):
        A.patient_spec({"mode": "height", "height_mm": " "})
    with pytest.raises(ValueError, match=r"^axes file a\.json: "):
        A.patient_spec({"mode": "height", "height_mm": "1700"}, ("a.json", b"{not json"))
    assert A.field_of("height_mm: 5000 mm is outside the allowed range [1000, 2500] mm") == "height_mm"
    assert A.field_of("axes file a.json.talocrural: needs 'omega' and 'nu'") == "axes"
    assert A.field_of("rom_deg.talocrural: ...") == "rom"


def test_messages_are_the_clis():
    """One source: the app's message for each bad text equals the CLI's (without argparse's option name)."""
    from designtool.ui import app as A

    for form, args in (({"mode": "height", "height_mm": "tall"}, ("--height-mm", "tall")),
                       ({"mode": "height", "height_mm": "2500.0000001"}, ("--height-mm", "2500.0000001")),
                       ({"mode": "percentile", "sex": "male", "percentile": "abc"}, ("--sex", "male", "--percentile", "abc"))):
        with pytest.raises(ValueError) as e:
            A.build_design(A.patient_spec(form))
        assert str(e.value) == _cli_message("design", *args)


def test_numbers_for_people():
    from designtool.ui.app import human

    for v in (2.842170943040401e-14, 1e-6, 0.731, 34.2187654321987, 152.34, 1234.5, 5.0, 0.0):
        text = human(v).replace("&thinsp;", "")
        assert not re.search(r"e[-+]?\d", text), text
        assert abs(float(text) - v) <= max(5e-4 * abs(v), 5e-7), (v, text)


def test_bad_input_shows_the_cli_line_and_builds_nothing(tmp_path):
    from designtool.ui.app import DesignApp

    a = DesignApp(tmp_path)
    a.height.value = "5000"
    assert a.build() is None and a.design() is None
    assert _cli_message("design", "--height-mm", "5000") in a.errors["height_mm"].value
    assert a.build_button.disabled and a.download.value == "" and list(tmp_path.iterdir()) == []
    a.mode.value, a.percentile.value = "percentile", "100"
    assert a.design() is None and "percentile" in a.errors["percentile"].value
    a.percentile.value = ""
    assert a.design() is None and "a number is required" in a.errors["percentile"].value


def test_checks_table_and_zip_are_exact_and_deterministic(tmp_path):
    from designtool.ui.app import checks_html, zip_bytes
    from designtool.design import Check

    c = Check("clearance", True, 34.2187654321987, 5.0, "smallest distance (mm)")
    cells = re.findall(r"data-value='([^']*)'", checks_html([c]))
    assert [float(v) for v in cells] == [c.value, c.limit]
    (tmp_path / "d").mkdir()
    (tmp_path / "d" / "b.stl").write_bytes(b"solid b")
    (tmp_path / "d" / "a.md").write_text("a")
    z1 = zip_bytes(tmp_path / "d")
    os.utime(tmp_path / "d" / "a.md", (0, 0))
    assert zip_bytes(tmp_path / "d") == z1
    assert zipfile.ZipFile(io.BytesIO(z1)).namelist() == ["d/a.md", "d/b.stl"]


def test_gitignore_keeps_notebook_checkpoints_out():
    """JupyterLab writes notebooks/.ipynb_checkpoints/ as soon as a notebook opens (point 8)."""
    r = subprocess.run(["git", "check-ignore", "-q", "notebooks/.ipynb_checkpoints/app-checkpoint.ipynb"], cwd=ROOT)
    if r.returncode == 128:
        pytest.skip("not a git checkout")
    assert r.returncode == 0


def test_view_pose_matches_an_independent_rotation(doc, rec):
    from designtool.ui.view3d import DesignView

    v = DesignView(rec)
    v.set_pose(-12.0, 7.5)
    P = np.array([a["platform"] for a in doc["anchors"]])
    B = np.array([a["base"] for a in doc["anchors"]])
    moved = _rotate(_rotate(P, doc["axes"]["subtalar"], np.radians(7.5)), doc["axes"]["talocrural"], np.radians(-12.0))
    np.testing.assert_allclose(v.state()["cable_length_mm"], np.linalg.norm(moved - B, axis=1), rtol=1e-9)
    np.testing.assert_allclose(np.asarray(v.cables.vertices).reshape(4, 2, 3)[:, 1], moved, atol=1e-3)  # float32
    # the cable numbers sit at the middle of their cables, numbered as the manifest's anchors
    np.testing.assert_allclose([np.asarray(t.position, float) for t in v.cable_labels], (moved + B) / 2, atol=1e-3)
    assert [t.text for t in v.cable_labels] == [str(a["cable"]) for a in doc["anchors"]]
    with pytest.raises(ValueError, match="^talocrural_deg: "):
        v.set_pose(40.0, 0.0)


def test_view_shows_the_parts_in_place(rec, default_parts):
    """The printed parts in the 3D view are the assembly of one configuration in the shank frame
    (the STL files are in their print pose): the fore plate's top on the sole plane, each anchor
    inside a post's footprint; foot parts move with the foot, the shank ring does not."""
    from designtool.ui.view3d import DesignView, foot_transform

    v = DesignView(rec)
    v.add_parts(default_parts)
    names = v.state()["parts"]
    assert {"platform_ring", "anchor_post", "sole_plate_fore", "shank_base"} <= set(names)
    assert not {"reconfigurable_platform_ring", "base_eyelet"} & set(names)  # the fixed-ring assembly only
    other = DesignView(rec)
    other.add_parts(default_parts, "reconfigurable")
    assert {"reconfigurable_platform_ring", "base_eyelet"} <= set(other.state()["parts"])
    assert "platform_ring" not in other.state()["parts"]
    fore = np.asarray(v.parts["sole_plate_fore"].vertices, float)
    assert abs(fore[:, 2].max() - rec.platform_z_mm) < 1e-3
    posts = np.asarray(v.parts["anchor_post"].vertices, float)
    for a in rec.anchors:
        near = posts[np.linalg.norm(posts[:, :2] - a.platform[:2], axis=1) < 10.0]
        assert len(near) and near[:, 2].max() >= a.platform[2] - 1e-3, a.cable
    v.set_pose(10.0, -5.0)
    np.testing.assert_allclose(np.asarray(v.parts["platform_ring"].model_matrix), foot_transform(rec, 10.0, -5.0),
                               atol=1e-5)
    np.testing.assert_allclose(np.asarray(v.parts["shank_base"].model_matrix), np.eye(4), atol=1e-7)


def test_setup_sheet_renders_every_table_and_image(tmp_path):
    """The printable sheet of a Markdown sheet: every Markdown table row becomes an HTML row with the same
    cells (parsed with the standard library's HTML parser), every render is embedded, the bytes are the
    same on a second run, the PDF has one image per render."""
    import base64
    from html.parser import HTMLParser

    from designtool.io import sheet
    from PIL import Image

    for name, colour in (("render_assembly.png", "red"), ("step_1.jpg", "blue")):
        Image.new("RGB", (40, 30), colour).save(tmp_path / name)
    Image.new("RGB", (4, 3), "green").save(tmp_path.parent / "outside.png")
    md = ("# Setup sheet - design abc\n\n## Anchors\n\n| cable | platform hole |\n|---|---|\n| 1 | 145 |\n| 2 | 325 |\n\n"
          "Text with <b>markup</b> & more.\n\n## Renders\n\n![assembly](render_assembly.png)\n![step](step_1.jpg)\n"
          "![outside](../outside.png)\n")
    (tmp_path / "setup_sheet.md").write_text(md)

    class Cells(HTMLParser):
        def __init__(self):
            super().__init__()
            self.rows, self.imgs, self.cell = [], [], None

        def handle_starttag(self, tag, attrs):
            if tag == "tr":
                self.rows.append([])
            elif tag in ("td", "th"):
                self.cell = ""
            elif tag == "img":
                self.imgs.append(dict(attrs))

        def handle_endtag(self, tag):
            if tag in ("td", "th"):
                self.rows[-1].append(self.cell.strip())
                self.cell = None

        def handle_data(self, data):
            if self.cell is not None:
                self.cell += data

    page = sheet.sheet_html(md, tmp_path)
    p = Cells()
    p.feed(page)
    assert p.rows == [["cable", "platform hole"], ["1", "145"], ["2", "325"]]
    assert [i["alt"] for i in p.imgs] == ["assembly", "step", "outside"]
    for i, name in zip(p.imgs, ("render_assembly.png", "step_1.jpg")):
        assert base64.b64decode(i["src"].split(",", 1)[1]) == (tmp_path / name).read_bytes()
    assert p.imgs[2]["src"] == "../outside.png"  # nothing outside the build folder is read
    assert "<b>markup</b>" not in page and "&lt;b&gt;markup&lt;/b&gt;" in page  # Markdown text is escaped
    paths = sheet.write_sheets(tmp_path)
    assert [q.name for q in paths] == ["setup_sheet.html", "setup_sheet.pdf"]
    again = (sheet.sheet_html(md, tmp_path), sheet.sheet_pdf(md, tmp_path))
    assert again == (paths[0].read_text(), paths[1].read_bytes())
    assert len(re.findall(rb"/Subtype\s*/Image", again[1])) == 2


def test_optimise_shows_both_and_builds_the_optimum(tmp_path):
    """Optimise (the app's logic, no browser): the heuristic and the optimum side by side as the CLI's
    ``design --optimize --json`` gives them; the optimum is the design shown, and Build parts builds it."""
    from designtool.ui.app import DesignApp

    a = DesignApp(out_root=tmp_path)
    a.mode.value = "percentile"
    a.sex.value, a.percentile.value = "female", "50"
    res = a.optimise()
    cli = json.loads(_cli("design", "--sex", "female", "--percentile", "50", "--optimize", "--json").stdout)
    assert res is not None and a.record.design_id == cli["design_id"] and a.record.passed
    opt, heu = cli["optimize"]["optimum"], cli["optimize"]["heuristic"]
    assert f"data-optimum-peak='{opt['required_peak_tension_n']!r}'" in a.compare.value
    assert f"data-heuristic-peak='{heu['required_peak_tension_n']!r}'" in a.compare.value
    assert not heu["passed"] and opt["passed"] and "fails: cable tension for the therapy torques" in a.compare.value
    assert "therapy_envelope" not in a.compare.value  # verdicts in words (issue 31, point 4)
    motor = {x: re.search(rf"data-name='motor'>.*?<td class='dt-{x}'>([^<]*)<", a.compare.value).group(1)
             for x in ("heuristic", "optimum")}
    heuristic_doc = json.loads(_cli("design", "--sex", "female", "--percentile", "50", "--json").stdout)
    assert motor == {"heuristic": heuristic_doc["actuation"]["motor_choice"]["motor"]["model"],
                     "optimum": cli["actuation"]["motor_choice"]["motor"]["model"]}
    assert f"{opt['max_stroke_mm']:.2f} mm ({opt['stroke_limit_mm'] - opt['max_stroke_mm']:.2f} mm below the limit" \
        in a.compare.value
    folder = a.build()
    assert folder is not None and folder.name == cli["design_id"]


def test_axes_upload_is_read_as_the_cli_reads_it(tmp_path):
    """An uploaded axes file goes through the strict JSON reader and must state the form's side
    (issue 24): a left-foot file for a right-foot design is refused, naming both sides."""
    from designtool.ui.app import patient_spec

    axes = tmp_path / "axes.json"
    r = _cli("meter", "--height-mm", "1700", "--side", "left", "--seed", "3", "--save-axes", str(axes))
    assert r.returncode == 0, r.stderr
    form = {"mode": "height", "height_mm": "1700", "side": "right"}
    with pytest.raises(ValueError, match=r"left.*right|right.*left"):
        patient_spec(form, ("axes.json", axes.read_bytes()))
    assert patient_spec(dict(form, side="left"), ("axes.json", axes.read_bytes())).side == "left"
    with pytest.raises(ValueError, match=r"axes file a\.json"):
        patient_spec(dict(form, side="left"), ("a.json", axes.read_bytes().replace(b'"left"', b'"left\\u0000"')))


def test_motion_program_is_the_clis(tmp_path):
    """Make program (issue 22) on the design shown: the CSV offered is ``designtool program``'s, byte
    for byte, and its checks are listed; a bad repetition count is refused with the CLI's message."""
    import base64

    from designtool.ui.app import DesignApp

    a = DesignApp(out_root=tmp_path)
    a.height.value = "1753"
    assert a.design() is not None
    # every program field at its default gives the CLI's program with every option at its default
    # (issue 31, point 4: the app had 10 repetitions, the CLI 1)
    assert a.program() is not None
    assert _cli("program", "--height-mm", "1753", "--out", str(tmp_path / "cli0")).returncode == 0
    m = re.search(r"href='data:text/csv;base64,([^']+)'", a.program_out.value)
    cli0 = (tmp_path / "cli0" / "program.csv").read_bytes()
    assert base64.b64decode(m.group(1)) == cli0
    # the share of the ROM in degrees: the extreme pose of the CLI's CSV; the checks in words with units
    rows = list(csv.DictReader(io.StringIO(cli0.decode())))
    k = max(range(len(rows)), key=lambda i: float(rows[i]["talocrural_deg"]) ** 2 + float(rows[i]["subtalar_deg"]) ** 2)
    assert f"TC {float(rows[k]['talocrural_deg']):+.1f} deg, ST {float(rows[k]['subtalar_deg']):+.1f} deg" \
        in a.program_out.value
    assert not re.search(r"\b(inside_rom|motor_speed|tension_bounds|drum_capacity):", a.program_out.value)
    assert "deg beyond the ROM" in a.program_out.value
    a.exercise.value, a.rom_share.value, a.reps.value = "inversion", "0.25", "2"
    prog = a.program()
    assert prog is not None
    r = _cli("program", "--height-mm", "1753", "--exercise", "inversion", "--rom-share", "0.25", "--reps", "2",
             "--out", str(tmp_path / "cli"))
    assert r.returncode == 0, r.stderr
    m = re.search(r"href='data:text/csv;base64,([^']+)'", a.program_out.value)
    assert base64.b64decode(m.group(1)) == (tmp_path / "cli" / "program.csv").read_bytes()
    assert a.program_out.value.count("dt-program-check") == len(prog.checks) >= 5
    a.reps.value = "0"
    assert a.program() is None and "reps" in a.errors["other"].value + "".join(e.value for e in a.errors.values())
