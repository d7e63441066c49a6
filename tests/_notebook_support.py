"""Notebooks run through a JupyterLab server's kernels (``make lab``'s path), shared by
tests/test_notebooks.py (every notebook, two kernels at a time) and tests/test_browser_lab.py (the lab
page in Chromium): the server on a free 127.0.0.1 port in its own process group, each notebook started
as a session through the REST API and run cell by cell over the kernel's websocket."""
import asyncio
import contextlib
import json
import os
import shutil
import sys
import time
import uuid

from _browser_support import NB_DIR, _free_port, _pythonpath, _server, _wait_port


@contextlib.contextmanager
def lab_server(tmp, per_notebook_dirs=False):
    """JupyterLab serving a copy of notebooks/ (``tmp/notebooks``; with ``per_notebook_dirs`` each
    notebook alone in a folder of its own, the kernel's working directory); yields (base, token, work)."""
    work = tmp / "notebooks"
    if per_notebook_dirs:
        work.mkdir(parents=True)
        for nb in sorted(NB_DIR.glob("*.ipynb")):
            (work / nb.stem).mkdir()
            shutil.copy2(nb, work / nb.stem / nb.name)
    else:
        shutil.copytree(NB_DIR, work, ignore=shutil.ignore_patterns("voila"))
    port, token = _free_port(), uuid.uuid4().hex
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONPATH=_pythonpath(), JUPYTER_RUNTIME_DIR=str(tmp / "runtime"),
               JUPYTER_CONFIG_DIR=str(tmp / "config"), DESIGNTOOL_APP_OUT=str(tmp / "app_out"))
    cmd = [sys.executable, "-m", "jupyterlab", "--no-browser", "--ServerApp.ip=127.0.0.1", f"--ServerApp.port={port}",
           "--ServerApp.port_retries=0", f"--IdentityProvider.token={token}", f"--ServerApp.root_dir={work}"]
    if hasattr(os, "geteuid") and os.geteuid() == 0:
        cmd.append("--allow-root")  # CI containers run as root
    with _server(cmd, tmp / "lab.log", env, cwd=work) as proc:
        _wait_port(port, proc)
        yield f"http://127.0.0.1:{port}", token, work


async def run_in_server(base, token, relpath, nb_path, timeout_s=180):
    """Start a kernel for ``relpath`` (under the server's root) through the REST API, run every code cell
    of ``nb_path`` over its websocket; an ``error`` message or a reply not ``ok`` raises AssertionError."""
    import nbformat
    from tornado.httpclient import AsyncHTTPClient, HTTPRequest
    from tornado.websocket import websocket_connect

    name = nb_path.name
    http = AsyncHTTPClient()
    auth = {"Authorization": f"token {token}"}
    r = await http.fetch(HTTPRequest(f"{base}/api/sessions", method="POST", headers=auth, body=json.dumps(
        {"path": relpath, "type": "notebook", "name": name, "kernel": {"name": "python3"}})))
    session = json.loads(r.body)
    kid = session["kernel"]["id"]
    ws = await websocket_connect(HTTPRequest(f"{base.replace('http', 'ws')}/api/kernels/{kid}/channels"
                                             f"?session_id={uuid.uuid4().hex}", headers=auth))
    try:
        nb = nbformat.read(nb_path, as_version=4)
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
                assert raw is not None, f"{name}: websocket closed"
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
                    raise AssertionError(f"{name} cell {i}: {m['content']['ename']}: {m['content']['evalue']}")
            assert reply["content"]["status"] == "ok", f"{name} cell {i}: {reply['content']}"
    finally:
        ws.close()
        await http.fetch(HTTPRequest(f"{base}/api/sessions/{session['id']}", method="DELETE", headers=auth))
