import os
import sys

import pytest
from hypothesis import settings

# Property tests draw a fixed sequence in CI, so a run is reproducible (a failure shows again locally);
# HYPOTHESIS_PROFILE=explore draws fresh examples (and more of them) to look for new faults.
settings.register_profile("ci", derandomize=True, database=None)
settings.register_profile("explore", max_examples=2000, database=None)  # tests take it via helpers.examples
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

os.environ.setdefault("MPLBACKEND", "Agg")
sys.path.insert(0, os.path.dirname(__file__))


def pytest_configure(config):
    """One slice cache for the run (cad/slicer.py), shared by the xdist workers (they inherit the
    environment), removed at the end: the user's own cache is neither read nor filled by the tests.
    Likewise one memo folder of pure results (tests/_memo_support.py).
    Under xdist the files go to the workers longest first (tests/_schedule_support.py), not in xdist's
    order by test count; ``DESIGNTOOL_TEST_DURATIONS=FILE`` writes this run's seconds per file."""
    if hasattr(config, "workerinput"):
        return
    if os.environ.get("DESIGNTOOL_TEST_DURATIONS"):
        import _schedule_support

        config.pluginmanager.register(_schedule_support.Recorder(os.environ["DESIGNTOOL_TEST_DURATIONS"]),
                                      "designtool-test-durations")
    if getattr(config.option, "dist", "no") in ("loadfile", "loadscope"):
        config.option.loadscopereorder = False  # keep the order of pytest_collection_modifyitems below
    import tempfile

    import _memo_support

    if not os.environ.get(_memo_support.MEMO_ENV):  # pure results (CLI runs, part sets), once per session
        config._memo = tempfile.mkdtemp(prefix="designtool-test-memo-")
        os.environ[_memo_support.MEMO_ENV] = config._memo
    if os.environ.get("DESIGNTOOL_SLICE_CACHE"):
        return
    config._slice_cache = tempfile.mkdtemp(prefix="designtool-test-slices-")
    os.environ["DESIGNTOOL_SLICE_CACHE"] = config._slice_cache


def pytest_collection_modifyitems(config, items):
    """In an xdist worker: whole files, longest first (both workers collect the same order)."""
    if hasattr(config, "workerinput"):
        import _schedule_support

        _schedule_support.order_items(items, _schedule_support.load_table())


def pytest_unconfigure(config):
    import shutil

    for attr, env in (("_slice_cache", "DESIGNTOOL_SLICE_CACHE"), ("_memo", "DESIGNTOOL_TEST_MEMO")):
        path = getattr(config, attr, None)
        if path:
            shutil.rmtree(path, ignore_errors=True)
            os.environ.pop(env, None)


@pytest.fixture(scope="session")
def doc():
    """The default patient's design manifest (a fresh copy is not needed: tests deep-copy before editing)."""
    from designtool.design import build_design
    from designtool.io.manifest import design_to_doc

    return design_to_doc(build_design())


@pytest.fixture(scope="session")
def rec(doc):
    """The typed view of :func:`doc`."""
    from designtool.io.manifest import record_from_doc

    return record_from_doc(doc)


@pytest.fixture(scope="session")
def default_parts(rec):
    """The default patient's part set on the default printer, built once per session (the CAD and
    slicing tests share it; a build is the expensive step), in every test process (tests/_memo_support.py)."""
    from designtool.cad.build import build_part_set

    import _memo_support

    return _memo_support.memo(("default_parts", rec.design_id), lambda: build_part_set(rec))
