"""Every notebook in notebooks/ runs headless (nbclient, Agg backend) without error.

Each notebook runs in its own process group under a hard time limit. A kernel that hangs while
starting or answering (seen now and then with ipykernel 7 over TCP) is killed and the notebook is
run once more; an error raised by a cell fails at once, with the cell's traceback.
"""
import os
import pathlib
import signal
import subprocess
import sys

import nbformat
import pytest

NB_DIR = pathlib.Path(__file__).resolve().parent.parent / "notebooks"
NOTEBOOKS = sorted(NB_DIR.glob("*.ipynb"))
HARD_LIMIT_S = 420
RUNNER = """
import sys, nbformat
from nbclient import NotebookClient
nb = nbformat.read(sys.argv[1], as_version=4)
NotebookClient(nb, timeout=300, startup_timeout=90, kernel_name="python3",
               resources={"metadata": {"path": sys.argv[2]}}).execute()
"""


def _run(path, cwd):
    env = dict(os.environ, MPLBACKEND="Agg")
    proc = subprocess.Popen([sys.executable, "-c", RUNNER, str(path), str(cwd)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env, start_new_session=True)
    try:
        out, err = proc.communicate(timeout=HARD_LIMIT_S)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        return None, "hung"
    return proc.returncode, err


def test_there_are_notebooks():
    assert NOTEBOOKS


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_notebook_runs(path, tmp_path):
    nb = nbformat.read(path, as_version=4)
    for cell in nb.cells:
        if cell.cell_type == "code":
            assert not cell.get("outputs"), f"{path.name} is stored with outputs"
    for attempt in range(2):
        rc, err = _run(path, tmp_path)
        if rc is not None:
            break
    assert rc == 0, f"{path.name} failed:\n{err[-4000:]}"
