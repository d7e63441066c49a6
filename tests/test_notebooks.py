"""Every notebook in notebooks/ runs without error through a JupyterLab server's kernels (``make lab``'s
path, tests/_notebook_support.py: a session per notebook through the REST API, every code cell over the
kernel's websocket, Agg backend), and is stored without outputs. Each notebook sits alone in a folder of
the server's root (its kernel's working directory) and has a hard limit; none is retried. The selected
notebooks start together, two kernels at a time (one per core of a 2-core runner), when the first of
them is tested. The lab page itself in Chromium: tests/test_browser_lab.py.

(They ran twice before, headless with nbclient here and again through the server in the browser test:
the same cells in the same kernel, the same truth; the server's run is kept, the path users take.)"""
import asyncio
import concurrent.futures
import os

import nbformat
import pytest

from _browser_support import NB_DIR
from _notebook_support import lab_server, run_in_server

NOTEBOOKS = sorted(NB_DIR.glob("*.ipynb"))
HARD_LIMIT_S = 180
PARALLEL = max(1, min(2, os.cpu_count() or 1))


def _run(base, token, work, path):
    """None when the notebook ran, else the reason (its error, or the hard limit)."""
    async def go():
        await asyncio.wait_for(run_in_server(base, token, f"{path.stem}/{path.name}", work / path.stem / path.name,
                                             timeout_s=HARD_LIMIT_S), HARD_LIMIT_S)

    try:
        asyncio.run(go())
    except (asyncio.TimeoutError, TimeoutError):
        return f"{path.name} did not finish within {HARD_LIMIT_S} s"
    except AssertionError as e:
        return str(e)
    return None


@pytest.fixture(scope="module")
def runs(request, tmp_path_factory):
    """Futures of the outcome of every selected notebook, started in a pool of PARALLEL on one server."""
    selected = [item.callspec.params["path"] for item in request.session.items
                if getattr(item, "originalname", None) == "test_notebook_runs" and hasattr(item, "callspec")]
    with lab_server(tmp_path_factory.mktemp("lab"), per_notebook_dirs=True) as (base, token, work), \
            concurrent.futures.ThreadPoolExecutor(PARALLEL) as pool:
        yield {p: pool.submit(_run, base, token, work, p) for p in selected}


def test_there_are_notebooks():
    assert NOTEBOOKS


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_notebook_runs(path, runs):
    nb = nbformat.read(path, as_version=4)
    for cell in nb.cells:
        if cell.cell_type == "code":
            assert not cell.get("outputs"), f"{path.name} is stored with outputs"
    fault = runs[path].result()
    assert fault is None, fault
