"""JupyterLab in Chromium (docs/frontend.md): the lab page loads from the server alone (no outside
request), ``01_ankle_model`` runs with Run All Cells and shows its widgets live, and no cell raises.
Every notebook through the same server's kernels: tests/test_notebooks.py (tests/_notebook_support.py)."""
from _browser_support import (  # noqa: F401 (the fixtures are used by name)
    CHROMIUM, CHROMIUM_ARGS, T_PAGE_MS, needs_chromium, pw)
from _notebook_support import lab_server


@needs_chromium
def test_jupyterlab_serves_and_runs_a_notebook_in_chromium(tmp_path, pw):
    """JupyterLab serves the notebooks offline (its page loads in Chromium with no outside request);
    Run All Cells runs 01_ankle_model in the page: every prompt numbered, no error output, the sliders live."""
    with lab_server(tmp_path) as (base, token, work):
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
