"""Every notebook through a JupyterLab server (docs/frontend.md): JupyterLab serves the notebooks offline
in Debian's Chromium, and every notebook runs cell by cell through the server's kernel websocket. The
same notebooks also run headless with nbclient: tests/test_notebooks.py."""
import asyncio
import concurrent.futures
import json
import os
import shutil
import sys
import time
import uuid


from _browser_support import (  # noqa: F401 (the fixtures are used by name)
    CHROMIUM, CHROMIUM_ARGS, NB_DIR, T_PAGE_MS, _free_port, _pythonpath, _server, _wait_port,
    needs_chromium, pw)


# -- every notebook through a JupyterLab server ----------------------------------------------------

async def _run_in_server(base, token, path, timeout_s=180):
    """Start a kernel through the server's REST API, run every code cell over its websocket."""
    import nbformat
    from tornado.httpclient import AsyncHTTPClient, HTTPRequest
    from tornado.websocket import websocket_connect

    http = AsyncHTTPClient()
    auth = {"Authorization": f"token {token}"}
    r = await http.fetch(HTTPRequest(f"{base}/api/sessions", method="POST", headers=auth, body=json.dumps(
        {"path": path.name, "type": "notebook", "name": path.name, "kernel": {"name": "python3"}})))
    session = json.loads(r.body)
    kid = session["kernel"]["id"]
    ws = await websocket_connect(HTTPRequest(f"{base.replace('http', 'ws')}/api/kernels/{kid}/channels"
                                             f"?session_id={uuid.uuid4().hex}", headers=auth))
    try:
        nb = nbformat.read(path, as_version=4)
        for i, cell in enumerate(c for c in nb.cells if c.cell_type == "code"):
            msg_id = uuid.uuid4().hex
            await ws.write_message(json.dumps({
                "header": {"msg_id": msg_id, "msg_type": "execute_request", "username": "test", "session": kid,
                           "version": "5.3", "date": ""}, "parent_header": {}, "metadata": {}, "channel": "shell",
                "content": {"code": cell.source, "silent": False, "store_history": True, "user_expressions": {},
                            "allow_stdin": False, "stop_on_error": True}, "buffers": []}))
            reply = idle = None
            deadline = time.monotonic() + timeout_s
            while reply is None or idle is None:
                raw = await asyncio.wait_for(ws.read_message(), max(1.0, deadline - time.monotonic()))
                assert raw is not None, f"{path.name}: websocket closed"
                if isinstance(raw, bytes):
                    continue
                m = json.loads(raw)
                if m.get("parent_header", {}).get("msg_id") != msg_id:
                    continue
                if m["msg_type"] == "execute_reply":
                    reply = m
                elif m["msg_type"] == "status" and m["content"]["execution_state"] == "idle":
                    idle = m
                elif m["msg_type"] == "error":
                    raise AssertionError(f"{path.name} cell {i}: {m['content']['ename']}: {m['content']['evalue']}")
            assert reply["content"]["status"] == "ok", f"{path.name} cell {i}: {reply['content']}"
    finally:
        ws.close()
        await http.fetch(HTTPRequest(f"{base}/api/sessions/{session['id']}", method="DELETE", headers=auth))


@needs_chromium
def test_every_notebook_runs_in_a_jupyterlab_server(tmp_path, pw):
    """JupyterLab serves the notebooks offline (its page loads in Chromium with no outside request)
    and every notebook runs cell by cell through the server's kernel websocket."""
    work = tmp_path / "notebooks"
    shutil.copytree(NB_DIR, work, ignore=shutil.ignore_patterns("voila"))
    port, token = _free_port(), uuid.uuid4().hex
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONPATH=_pythonpath(), JUPYTER_RUNTIME_DIR=str(tmp_path / "runtime"),
               JUPYTER_CONFIG_DIR=str(tmp_path / "config"), DESIGNTOOL_APP_OUT=str(tmp_path / "app_out"))
    cmd = [sys.executable, "-m", "jupyterlab", "--no-browser", "--ServerApp.ip=127.0.0.1", f"--ServerApp.port={port}",
           "--ServerApp.port_retries=0", f"--IdentityProvider.token={token}", f"--ServerApp.root_dir={work}"]
    if hasattr(os, "geteuid") and os.geteuid() == 0:
        cmd.append("--allow-root")  # CI containers run as root
    with _server(cmd, tmp_path / "lab.log", env, cwd=work) as proc:
        _wait_port(port, proc)
        base = f"http://127.0.0.1:{port}"
        external = []
        ctx = pw.chromium.launch_persistent_context(str(tmp_path / "chromium-profile"), executable_path=CHROMIUM,
                                                   headless=True, args=CHROMIUM_ARGS)
        try:
            page = ctx.new_page()
            page.on("request", lambda r: None if r.url.startswith((base, "data:", "blob:")) else external.append(r.url))
            page.goto(f"{base}/lab/tree/01_ankle_model.ipynb?token={token}", timeout=T_PAGE_MS)
            page.wait_for_selector(".jp-Notebook .jp-Cell", timeout=T_PAGE_MS)
            page.wait_for_function("() => /\\| Idle/.test(document.querySelector('#jp-main-statusbar')?.innerText || '')",
                                   timeout=T_PAGE_MS)  # the kernel is up
            page.get_by_role("menuitem", name="Run", exact=True).click()
            page.get_by_text("Run All Cells", exact=True).click()
            # every code cell has run when no prompt shows "[ ]:" or "[*]:"; then the widgets are live
            page.wait_for_function("""() => { const p = [...document.querySelectorAll('.jp-CodeCell .jp-InputPrompt')];
                return p.length > 0 && p.every(e => /\\[\\d+\\]/.test(e.textContent)); }""", timeout=T_PAGE_MS)
            page.wait_for_selector(".jp-Notebook canvas", timeout=T_PAGE_MS)  # the k3d 3D view
            page.wait_for_timeout(1500)
            page.screenshot(path=str(tmp_path / "jupyterlab.png"), full_page=True)
            errors = page.locator(".jp-OutputArea-output[data-mime-type='application/vnd.jupyter.error']").count()
            assert errors == 0, "a cell of 01_ankle_model raised in JupyterLab"
            assert page.locator(".jp-Notebook .widget-slider").count() >= 3  # the interact cell
            assert page.locator(".jp-Notebook .dt-joint-slider input[type=range]").count() == 2  # the 3D view's
        finally:
            ctx.close()
        assert external == [], f"JupyterLab loaded from outside the server: {external}"
        with concurrent.futures.ThreadPoolExecutor(1) as pool:  # its own event loop, away from Playwright's
            for path in sorted(work.glob("*.ipynb")):
                pool.submit(asyncio.run, _run_in_server(base, token, path)).result()
