"""The design app's logic and its serving, without a browser (issue 31, points 1, 3, 5, 8, 9; the browser
tests are in test_browser.py): the text field's messages, the refusal of a failing design as the CLI's,
the Voila configuration, the setup sheet's date, ``make lab`` as root, notebook 08's optimum marker."""
import datetime
import html
import io
import json
import os
import pathlib
import re
import subprocess
import time
import types

import pytest

from _cli_support import cli as _cli  # a run that writes nothing: once per session, shared with the browser tests

ROOT = pathlib.Path(__file__).resolve().parent.parent


def test_enter_designs_the_text_it_carries(tmp_path):
    """Point 1: the front end sends each keystroke and the Enter as comm messages carrying the text; the
    kernel designs the text of the Enter even when the keystroke before it was the last one it saw."""
    from designtool.ui.app import DesignApp

    a = DesignApp(out_root=tmp_path)
    a.mode.value = "percentile"
    a.percentile._handle(a.percentile, {"event": "value", "value": "5"}, [])  # the first key
    a.percentile._handle(a.percentile, {"event": "submit", "value": "55"}, [])  # Enter, with the field's text
    want = json.loads(_cli("design", "--sex", "female", "--percentile", "55", "--json").stdout)["design_id"]
    assert a.record is not None and a.record.design_id == want
    assert a.percentile.value == "55" and "female 55th percentile" in a.status.value
    a.percentile._handle(a.percentile, {"event": "submit", "value": 55}, [])  # not text: ignored
    assert a.percentile.value == "55"


def test_failing_design_is_refused_as_the_cli_refuses_it(tmp_path):
    """Point 3: Build parts and Make program refuse a design failing its checks as ``designtool build`` and
    ``program`` refuse it without --force, naming each check with its value and limit, and say what
    Optimise finds (the CLI's note); "build anyway" builds it and the document records it (``forced``)."""
    from designtool.ui.app import DesignApp

    a = DesignApp(out_root=tmp_path / "app")
    a.height.value = "1700"
    rec = a.design()
    cli = _cli("design", "--height-mm", "1700", "--json")
    failed = [c for c in json.loads(cli.stdout)["checks"] if not c["passed"]]
    assert failed and not rec.passed  # the premise (docs/loads.md: 152 N against 150 N)
    note = re.search(r"designtool: note: (.*)", cli.stderr).group(1)
    assert html.escape(note.replace("--optimize", "Optimise")) in a.warning.value
    assert a.build() is None and a.program() is None and not (tmp_path / "app").exists()
    refused = _cli("build", "--height-mm", "1700", "--no-slice", "--out", str(tmp_path / "cli"))
    assert refused.returncode == 1 and not (tmp_path / "cli").exists()
    for c in failed:
        assert f"{c['name']}: {c['value']:.4g}, limit {c['limit']:.4g}" in a.warning.value
        assert f"{c['name']} ({c['value']:.4g}, limit {c['limit']:.4g})" in refused.stderr
    a.force.value = True
    prog = a.program()
    assert prog is not None
    forced = _cli("program", "--height-mm", "1700", "--force", "--out", str(tmp_path / "prog"))
    assert forced.returncode == 0, forced.stderr
    import base64

    m = re.search(r"href='data:text/csv;base64,([^']+)'", a.program_out.value)
    assert base64.b64decode(m.group(1)) == (tmp_path / "prog" / "program.csv").read_bytes()


def test_voila_config_shuts_kernels_down():
    """Point 5: the configuration ``make app`` and the browser tests load (notebooks/voila/voila.py): the
    unload shutdown gets its ``_xsrf`` cookie (the prelaunch hook reads the handler's token, which makes
    tornado set the cookie), and kernels whose page is gone are culled."""
    from traitlets.config.loader import PyFileConfigLoader

    path = ROOT / "notebooks" / "voila" / "voila.py"
    cfg = PyFileConfigLoader(path.name, str(path.parent)).load_config()
    mkm = cfg.MappingKernelManager
    assert 0 < mkm.cull_idle_timeout <= 3600 and 0 < mkm.cull_interval <= mkm.cull_idle_timeout
    assert mkm.cull_connected is False
    read = []

    class Handler:
        @property
        def xsrf_token(self):
            read.append(True)
            return b"token"

    assert cfg.VoilaConfiguration.prelaunch_hook(Handler(), notebook=None, cwd=".") is None and read == [True]
    make = subprocess.run(["make", "-n", "app"], capture_output=True, text=True, cwd=ROOT).stdout
    assert f"JUPYTER_CONFIG_PATH={ROOT}/notebooks/voila" in make


def test_make_lab_as_root_allows_root():
    """Point 9: JupyterLab refuses to run as root without --allow-root; ``make lab`` passes it as root only."""
    out = subprocess.run(["make", "-n", "lab"], capture_output=True, text=True, cwd=ROOT).stdout
    (line,) = [ln for ln in out.splitlines() if "jupyter lab" in ln]
    assert ("--allow-root" in line) == (os.geteuid() == 0), line


def _contrast(a, b):
    """WCAG 2 contrast ratio of two sRGB colours (0..1)."""
    def lum(c):
        c = [x / 12.92 if x <= 0.03928 else ((x + 0.055) / 1.055) ** 2.4 for x in c[:3]]
        return 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]
    hi, lo = sorted((lum(a), lum(b)), reverse=True)
    return (hi + 0.05) / (lo + 0.05)


def test_notebook_08_optimum_marker_is_visible():
    """Point 9: the optimum's marker on the landscape (blank, white, where a check fails, and the optimum sits
    at the stroke limit, next to it): its face or edge stands out from white (3:1, WCAG 1.4.11)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.colors as mc
    import matplotlib.pyplot as plt

    nb = json.loads((ROOT / "notebooks" / "08_optimal_synthesis.ipynb").read_text())
    lines = [ln for c in nb["cells"] if c["cell_type"] == "code" for ln in "".join(c["source"]).splitlines()
             if 'label="optimum"' in ln and "ax.plot" in ln]
    assert len(lines) == 1, lines
    fig, ax = plt.subplots()
    layout = types.SimpleNamespace(robot_base_radius_mm=100.0, robot_platform_radius_mm=120.0)
    exec(lines[0].strip(), {"ax": ax, "o": types.SimpleNamespace(layout=layout)})
    line = ax.lines[-1]
    white = (1.0, 1.0, 1.0)
    best = max(_contrast(mc.to_rgb(line.get_markerfacecolor()), white), _contrast(mc.to_rgb(line.get_markeredgecolor()), white))
    plt.close(fig)
    assert best >= 3.0, f"the optimum marker has contrast {best:.2f}:1 on white"


def test_sheet_date_is_source_date_epoch_or_today(monkeypatch):
    """Point 8: the sheet's date; SOURCE_DATE_EPOCH (reproducible builds) fixes it."""
    from designtool.cad import export

    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1700000000")
    assert export.sheet_date() == datetime.datetime.fromtimestamp(1700000000, datetime.timezone.utc).strftime("%Y-%m-%d") \
        == "2023-11-14"
    monkeypatch.delenv("SOURCE_DATE_EPOCH")
    before = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d")
    got = export.sheet_date()
    assert got in (before, datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d"))


def test_setup_sheet_states_date_patient_verdict_and_optimised(rec, default_parts):
    """Point 8: the sheet's text (cad.export.setup_sheet, rendered to HTML and PDF) of a design that fails
    and of the optimiser's, by the checks of the record and the document's chosen holes."""
    from designtool.cad import build, export

    parts_json = [{"name": p.name, "file": f"{p.name}.stl", "quantity": 1, "checks": {"passed": True}} for p in default_parts[:3]]
    b = {"totals": {"sliced": False, "solid_mass_g": 1.0}, "bom": [], "checks": [{"value": 3.0, "limit": 2.0, "detail": "x"}],
         "assembly": "fixed", "plates": 0}
    printer = build.printers.get_printer(None)
    md = export.setup_sheet(rec, default_parts, parts_json, b, printer, renders=False)
    fails = [c for c in rec.checks if not c.passed]
    assert re.search(r"^Date: \d{4}-\d\d-\d\d \(UTC\)\.$", md, re.M)
    assert f"H = {rec.patient.height_mm:.1f} mm, {rec.patient.side} foot" in md
    if fails:
        assert "FAILS its design checks" in md and all(c.name in md for c in fails)
    else:
        assert "Verdict: all design checks pass" in md
    assert "not optimised" in md
    doc = dict(rec.document, inputs=dict(rec.document["inputs"], anchors_deg=[[0, 90, 180, 270]] * 2))
    md2 = export.setup_sheet(_with_doc(rec, doc), default_parts, parts_json, b, printer, renders=False)
    assert "Design: **optimised**" in md2


def _with_doc(rec, doc):
    import dataclasses

    return dataclasses.replace(rec, document=doc)


def test_pdf_sheet_keeps_file_names_whole():
    """Point 8: the PDF's table columns take their widths from their content, so a file name is never broken
    mid-word (the text read back with pypdf)."""
    import pypdf

    from designtool.io import sheet

    names = ["reconfigurable_platform_ring_splice.stl", "sole_plate_heel_with_ruler.stl", "anchor_post_x4.stl"]
    md = ("# Setup sheet\n\n## Parts\n\n| part | file | qty | print time | filament [g] | checks |\n|---|---|---|---|---|---|\n"
          + "".join(f"| {n[:-4]} | {n} | 1 | - | - | pass |\n" for n in names))
    text = "\n".join(p.extract_text() for p in pypdf.PdfReader(io.BytesIO(sheet.sheet_pdf(md, ROOT))).pages)
    words = set(text.split())
    assert all(n in words for n in names), text


def test_run_panel_runs_the_program_on_the_simulated_robot_and_stops(tmp_path):
    """Issue 29, the operator's view: Make program offers the program to the Run panel, which runs it through
    the controller on the simulated servo bus (dynamixel-sdk against the pty emulator) to the last cycle; the
    STOP button stops a run before its end; a program that is no longer the form's cannot be run."""
    from designtool.ui.app import DesignApp

    a = DesignApp(out_root=tmp_path)
    a.height.value = "1753"
    rec = a.design()
    assert rec is not None and rec.passed
    a.rom_share.value = "0.1"
    prog = a.program()
    assert prog is not None and not a.run_panel.start_button.disabled
    run = a.run_panel.start()
    res = a.run_panel.wait(timeout=300)
    s = run.poll()
    assert res is not None and res.status == "done", s
    assert s["cycle"] == s["cycles"] == len(prog.time_s) and "done" in a.run_panel.state.value
    assert a.run_panel.stop_button.disabled and not a.run_panel.start_button.disabled
    run = a.run_panel.start()
    while run.poll()["state"] in ("ready", "homing"):
        time.sleep(0.05)
    a.run_panel.stop_button.click()
    res = a.run_panel.wait(timeout=120)
    assert res is not None and res.status != "done" and run.poll()["cycle"] < run.poll()["cycles"]
    assert "stop" in run.poll()["message"].lower()
    a.rom_share.value = "0.2"  # the program settings change: the program shown is withdrawn
    assert a.run_panel.start_button.disabled and a.run_panel.start() is None
