"""What the browser tests share (tests/test_browser*.py, docs/frontend.md): the servers started on a free
127.0.0.1 port in their own process group, Debian's Chromium driven through Playwright, the Voila app's
page as a module fixture, the CLI as the truth, and the page helpers.

Chromium here has no GPU: it composites every animation frame in software, and k3d's camera controls
ask for a frame at every vsync while the 3D view is shown, drawing nothing (counted: 1,200 frames in
20 s, no WebGL draw call), ~0.3 of a core for as long as the app's page is open. The app's page gets
its animation frames at most every ``FRAME_MS`` (``FRAME_JS``, an init script): the app draws the same
frames, at most that much later; every check waits for what it reads.

A CLI run that writes no file is run once per test session for the same arguments (``_cli``,
tests/_cli_support.py): the CLI gives the same output for the same input (designs are byte-identical
on a rerun), so a second run could only repeat the first.
"""
import contextlib
import csv
import io
import json
import os
import pathlib
import re
import shutil
import socket
import subprocess
import sys
import time

import numpy as np
import pytest

from _cli_support import WRITES, cli as _cli  # noqa: F401 (a run that writes nothing: once per session)

ROOT = pathlib.Path(__file__).resolve().parent.parent
NB_DIR = ROOT / "notebooks"
CHROMIUM = shutil.which("chromium") or ("/usr/bin/chromium" if os.path.exists("/usr/bin/chromium") else None)
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--disable-quic"]
HEIGHT_MM = 1700.0
T_PAGE_MS = 180_000

FRAME_MS = 100
# requestAnimationFrame through a timer of FRAME_MS (cancelAnimationFrame cancels either stage)
FRAME_JS = """(() => {
  const raf = window.requestAnimationFrame.bind(window), caf = window.cancelAnimationFrame.bind(window);
  const live = new Map(); let next = 1;
  window.requestAnimationFrame = cb => { const id = next++;
    live.set(id, setTimeout(() => live.set(id, -raf(t => { live.delete(id); cb(t); })), %d)); return id; };
  window.cancelAnimationFrame = id => { const h = live.get(id); live.delete(id);
    if (h === undefined) return; if (h < 0) caf(-h); else clearTimeout(h); };
})()""" % FRAME_MS

needs_chromium = pytest.mark.skipif(CHROMIUM is None, reason="Chromium is not installed (apt-get install chromium "
                                    "chromium-driver, as .ci/run does); browser tests skipped")


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait_port(port, proc, timeout_s=120):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout_s:
        if proc.poll() is not None:
            raise RuntimeError(f"server exited with {proc.returncode}")
        with contextlib.suppress(OSError), socket.create_connection(("127.0.0.1", port), timeout=1):
            return
        time.sleep(0.2)
    raise TimeoutError(f"nothing listens on 127.0.0.1:{port} after {timeout_s} s")


@contextlib.contextmanager
def _server(cmd, log, env, cwd=ROOT):
    """Run a server in its own process group; stop it (SIGTERM, then SIGKILL) afterwards."""
    with open(log, "w") as f:
        proc = subprocess.Popen(cmd, stdout=f, stderr=subprocess.STDOUT, env=env, cwd=cwd, start_new_session=True)
    try:
        yield proc
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, 15)
        try:
            proc.wait(20)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, 9)
            proc.wait()


def _pythonpath():
    """This checkout first, as an absolute path: the kernel runs in notebooks/, where a relative
    ``PYTHONPATH=.`` would find another installed designtool."""
    rest = [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]
    return os.pathsep.join([str(ROOT), *(str(pathlib.Path(p).resolve()) for p in rest)])


@pytest.fixture(scope="module")
def shots(tmp_path_factory):
    """Screenshots, ``axe.json`` and ``timings.json``: in ``$DESIGNTOOL_BROWSER_SHOTS`` if set, else the tmp dir."""
    keep = os.environ.get("DESIGNTOOL_BROWSER_SHOTS")
    if keep:
        pathlib.Path(keep).mkdir(parents=True, exist_ok=True)
        return pathlib.Path(keep)
    return tmp_path_factory.mktemp("screenshots")


@pytest.fixture(scope="module")
def pw():
    """One Playwright driver for the module (the sync API allows one at a time)."""
    api = pytest.importorskip("playwright.sync_api", reason="Playwright (Python) is not installed")
    if CHROMIUM is None:
        pytest.skip("Chromium is not installed; browser tests skipped")
    with api.sync_playwright() as p:
        yield p


@pytest.fixture(scope="module")
def app(tmp_path_factory, shots, pw):
    """A Voilà server on a free loopback port and a Chromium page on the app; yields a namespace."""
    tmp = tmp_path_factory.mktemp("voila")
    out = tmp / "app_out"
    out.mkdir()
    port = _free_port()
    env = dict(os.environ, DESIGNTOOL_APP_OUT=str(out), JUPYTER_PATH=str(NB_DIR), MPLBACKEND="Agg", PYTHONPATH=_pythonpath(),
               JUPYTER_RUNTIME_DIR=str(tmp / "runtime"), JUPYTER_CONFIG_DIR=str(tmp / "config"),
               JUPYTER_CONFIG_PATH=str(NB_DIR / "voila"))  # as make app: notebooks/voila/voila.py
    cmd = [sys.executable, "-m", "voila", str(NB_DIR / "app.ipynb"), "--no-browser", f"--port={port}",
           "--Voila.ip=127.0.0.1", "--template=designtool", "--ServerApp.port_retries=0"]
    with _server(cmd, tmp / "voila.log", env) as proc:
        _wait_port(port, proc)
        base = f"http://127.0.0.1:{port}"
        external = []
        ctx = pw.chromium.launch_persistent_context(str(tmp / "chromium-profile"), executable_path=CHROMIUM,
                                                    headless=True, args=CHROMIUM_ARGS, accept_downloads=True,
                                                    viewport={"width": 1280, "height": 1400})
        ctx.add_init_script(FRAME_JS)
        try:
            page = ctx.new_page()
            page.on("request", lambda r: None if r.url.startswith((base, "data:", "blob:")) else external.append(r.url))
            t0 = time.monotonic()
            page.goto(base + "/", timeout=T_PAGE_MS)
            page.get_by_role("button", name="Design").wait_for(timeout=T_PAGE_MS)
            ns = type("App", (), {})()
            ns.first_load_s = time.monotonic() - t0  # the server's first page: kernel start and imports
            ns.page, ns.out, ns.tmp, ns.external, ns.shots, ns.log = page, out, tmp, external, shots, tmp / "voila.log"
            ns.proc = proc
            yield ns
        finally:
            ctx.close()


def _set_text(page, css, value):
    """Type into a text field (the value reaches the kernel on every keystroke; no Enter)."""
    page.locator(f"{css} input").fill(str(value))


def _submit(page, css, value):
    """Type into a text field and press Enter (which runs Design)."""
    box = page.locator(f"{css} input")
    box.fill(str(value))
    box.press("Enter")


def _set_slider(page, css, value):
    """Type a value into a joint slider's number box and press Enter, as a person can."""
    box = page.locator(f"{css} input.dt-joint-number")
    box.fill(str(value))
    box.press("Enter")


def _upload(page, path):
    """Choose a file with the app's upload button, as a person does."""
    with page.expect_file_chooser(timeout=T_PAGE_MS) as chooser:
        page.locator(".dt-axes").click()
    chooser.value.set_files(str(path))


def _checks_in_page(page):
    rows = page.locator("table.dt-checks tr.dt-check")
    out = []
    for i in range(rows.count()):
        r = rows.nth(i)
        out.append({"name": r.get_attribute("data-name"), "passed": r.get_attribute("data-passed") == "true",
                    "value": float(r.locator("td.dt-value").get_attribute("data-value")),
                    "limit": float(r.locator("td.dt-limit").get_attribute("data-value"))})
    return out


def _pose_state(page):
    return json.loads(page.locator(".dt-pose-text").get_attribute("data-state"))


def _rotate(points, axis, theta_rad):
    """Rotation by ``theta`` about the line (point q, unit direction w): Rodrigues, independent of the code."""
    w, q = np.asarray(axis["omega"], float), np.asarray(axis.get("point") or np.cross(axis["omega"], axis["nu"]), float)
    w = w / np.linalg.norm(w)
    v = np.asarray(points, float) - q
    c, s = np.cos(theta_rad), np.sin(theta_rad)
    return q + v * c + np.cross(w, v) * s + np.outer(v @ w, w) * (1 - c)


def _cli_message(*args):
    """The one-line message ``designtool`` prints for bad input, without its prefix and without the
    option name argparse appends (`` (--height-mm)``): the text the app must show next to the field."""
    cli = _cli(*args)
    assert cli.returncode == 2 and cli.stderr.count("\n") == 1, cli.stderr
    return re.sub(r" \(--[a-z-]+\)$", "", cli.stderr.strip().removeprefix("designtool: error: "))


def _csv(name):
    with open(ROOT / "anthropometry" / name, newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


def _boxes(page, css):
    """Bounding boxes of every visible element matching ``css`` (layout-shift check)."""
    return page.eval_on_selector_all(css, """els => els.filter(e => e.offsetParent !== null).map(e => {
        const r = e.getBoundingClientRect(); return [Math.round(r.x), Math.round(r.y), Math.round(r.width),
        Math.round(r.height)]; })""")


def _scroll_top(page):
    page.evaluate("() => { for (const e of [document.scrollingElement, ...document.querySelectorAll('*')])"
                  " if (e && e.scrollTop) e.scrollTop = 0; }")


def _in_viewport(page, locator):
    b = locator.bounding_box()
    vp = page.viewport_size
    return b is not None and b["y"] >= 0 and b["y"] + b["height"] <= vp["height"] and b["x"] + b["width"] <= vp["width"]


def _foreground_bbox(png):
    """Fraction of the canvas width and height covered by pixels unlike the background (corner pixel)."""
    from PIL import Image

    im = np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)
    mask = np.abs(im - im[1, 1]).sum(-1) > 30
    mask[int(0.75 * mask.shape[0]):, int(0.85 * mask.shape[1]):] = False  # the axes helper in the corner
    ys, xs = np.nonzero(mask)
    return (xs.max() - xs.min()) / mask.shape[1], (ys.max() - ys.min()) / mask.shape[0], im


def _type_slowly(page, css, text, delay_ms=120, enter_after_ms=80):
    """Type ``text`` key by key into an empty field as a person does, then press Enter (issue 31, point 1)."""
    box = page.locator(f"{css} input")
    box.fill("")
    box.press_sequentially(str(text), delay=delay_ms)
    page.wait_for_timeout(enter_after_ms)
    box.press("Enter")


def _wait_status(page, text, timeout=T_PAGE_MS):
    page.wait_for_function(f"() => (document.querySelector('.dt-status')?.innerText || '').includes({text!r})",
                           timeout=timeout)


def _kernel_pids(proc):
    """The kernels of the Voila server: its child processes."""
    out = subprocess.run(["pgrep", "-P", str(proc.pid)], capture_output=True, text=True).stdout.split()
    return sorted(int(x) for x in out)


def _wait_until(pred, timeout_s=45, step_s=0.5):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout_s:
        if pred():
            return True
        time.sleep(step_s)
    return pred()


AXE_TAGS = ["wcag2a", "wcag2aa", "wcag21a", "wcag21aa"]


def _axe(page, shots=None, name="axe.json"):
    """Every WCAG 2.0/2.1 A and AA rule of axe-core (vendored) on the page; the violations."""
    if not page.evaluate("() => typeof axe !== 'undefined'"):
        page.add_script_tag(path=str(AXE))
    result = page.evaluate(f"() => axe.run(document, {{runOnly: {{type: 'tag', values: {json.dumps(AXE_TAGS)}}},"
                           " resultTypes: ['violations']})")
    found = [{"id": v["id"], "impact": v["impact"], "nodes": [n["target"] for n in v["nodes"]][:10]}
             for v in result["violations"]]
    if shots is not None:
        (shots / name).write_text(json.dumps(found, indent=1))
    return found


# the content of an element that is cut off: outside an ancestor that clips (overflow), outside the window's
# width, or covered by another element at the middle of a line box
CLIPPED_JS = """e => {
  const r = document.createRange(); r.selectNodeContents(e);
  const rects = [...r.getClientRects()].filter(q => q.width > 0 && q.height > 0);
  let c = {l: 0, t: -1e9, r: document.documentElement.clientWidth, b: 1e9};
  for (let a = e.parentElement; a && a !== document.documentElement; a = a.parentElement) {
    const s = getComputedStyle(a), b = a.getBoundingClientRect();
    if (s.overflowX !== 'visible') { c.l = Math.max(c.l, b.left); c.r = Math.min(c.r, b.right); }
    if (s.overflowY !== 'visible') { c.t = Math.max(c.t, b.top); c.b = Math.min(c.b, b.bottom); }
  }
  const bad = [];
  for (const q of rects) {
    if (q.left < c.l - 1 || q.right > c.r + 1 || q.top < c.t - 1 || q.bottom > c.b + 1) { bad.push('clipped'); continue; }
    const x = (q.left + q.right) / 2, y = (q.top + q.bottom) / 2;
    if (y < 0 || y > window.innerHeight) continue;
    const hit = document.elementFromPoint(x, y);
    if (hit && !e.contains(hit) && !hit.contains(e)) bad.push('covered by ' + hit.className);
  }
  return bad;
}"""


def _effective_opacity(locator):
    return float(locator.evaluate("e => { let o = 1; for (let a = e; a; a = a.parentElement) "
                                  "o *= parseFloat(getComputedStyle(a).opacity); return o; }"))


AXE = ROOT / "tests" / "vendor" / "axe-core" / "axe.min.js"
LABEL_RULES = {"label", "button-name", "link-name", "select-name", "input-button-name", "aria-input-field-name",
               "aria-toggle-field-name", "image-alt", "frame-title", "document-title", "html-has-lang"}
