"""Batch: designs and parts for many patients, run as tasks on ``dask.distributed`` (docs/batch.md).

Rows come from a patient list (:func:`read_patients`, a CSV checked as a whole before any work) or
from the stature grid (:func:`population_rows`: every sex x percentile x side). Each row is one task
(:func:`run_row`) that designs the patient's robot and builds its parts with the same code as
``designtool build``, into ``<out>/<patient_id>/<design_id>/`` (so the files are byte-identical to
``designtool build --no-slice --out <out>/<patient_id>`` whatever the worker count). :func:`run_batch` runs the
rows in this process (one job, no scheduler), on a ``LocalCluster`` of ``jobs`` worker processes with
one thread each (loopback only, started and closed here), or on an existing scheduler
(``tcp://HOST:PORT`` or a scheduler file). Results stream back as they finish; a row whose outputs
are complete and up to date is skipped; a row that raises an input or geometry error is reported and
the others carry on; an unexpected exception is retried (Dask ``retries``); a worker that dies is
replaced and its row rerun, and a row that kills :data:`ALLOWED_FAILURES` + 1 workers is marked failed
(Dask ``allowed-failures``). :func:`write_index` writes ``batch_index.csv`` and ``batch_index.json``.
"""
from __future__ import annotations

import dataclasses
import json
import math
import os
import pathlib
import re
import sys

from ..cad import hardware as hw
from ..core import inputs
from ..patient import anthropometry
from ..patient.ankle import SEXES, PatientSpec, resolve_height  # noqa: F401
from .parts_check import (buildable_settings, optimize_buildable, optimize_note, parts_buildable, parts_screen,  # noqa: F401
                          parts_violations, record_of_design, shared_screens, size_setting_builds)

DEFAULT_PERCENTILES = (5.0, 50.0, 95.0)
ALLOWED_FAILURES = 1  # a row may kill one worker (it is rerun); the second death marks it failed
# The local cluster's housekeeping, less often than Dask's defaults (20 ms, 100 ms, 500 ms): its rows are
# CPU-bound tasks of about a second, and the checks of an idle 2-worker cluster took 10 % of a core
# (6 % with these; docs/batch.md)
LOCAL_CLUSTER_CONFIG = {"distributed.admin.tick.interval": "200ms", "distributed.worker.memory.monitor-interval": "1s",
                        "distributed.admin.system-monitor.interval": "2s"}
DEFAULT_RETRIES = 1  # reruns of a row after an unexpected exception (not input or geometry errors)
PEAK_TENSION_GRID_N = 5  # ROM grid of the peak tension in the index (corners and neutral pose on it)
MAX_ROWS = 100_000

# a patient id names a folder: 1-64 portable characters, starting with a letter or digit
SAFE_ID = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]{0,63}")
_RESERVED = {"con", "prn", "aux", "nul", *(f"com{i}" for i in range(10)), *(f"lpt{i}" for i in range(10))}
COLUMNS = ("patient_id", "side", "height_mm", "sex", "percentile", "axes_file", "therapy_torque_nm", "size")
INDEX_FIELDS = ("patient_id", "line", "design_id", "status", "checks_passed", "checks_failed", "peak_tension_n",
                "pla_mass_g", "print_time_s", "folder", "error")


def check_patient_id(value):
    """A patient id that is safe as one folder name on any OS (no separators, no ``..``, no leading
    dot or dash, no device names, at most 64 characters); raises ``ValueError`` naming the rule."""
    v = value if isinstance(value, str) else ""
    if not SAFE_ID.fullmatch(v) or v.endswith(".") or v.split(".")[0].lower() in _RESERVED:
        raise ValueError(f"patient_id: {value!r} is not a safe folder name (1 to 64 of A-Z a-z 0-9 . _ -, starting "
                         "with a letter or digit, not ending with a dot, not a device name such as CON or NUL)")
    return v


@dataclasses.dataclass(frozen=True)
class Row:
    """One patient of a batch. ``line`` is the CSV line (None for the stature grid)."""

    patient_id: str
    spec: PatientSpec
    line: int | None = None
    size: str | None = None
    options: object = None  # DesignOptions; None: the defaults
    optimize: bool = False  # the optimal synthesis (designtool.optimize) instead of the heuristic design

    @property
    def label(self):
        return self.patient_id


@dataclasses.dataclass(frozen=True)
class BadRow:
    """A CSV row that failed its input checks (named by line and field)."""

    patient_id: str
    line: int
    error: str


def population_rows(population=None, percentiles=DEFAULT_PERCENTILES, sides=("right", "left")):
    """The stature grid: every sex in the data x percentile x side (duplicates once), ids ``male-p50-right``."""
    stats = anthropometry.load_stature(population)
    sexes = [s for s in anthropometry.SEXES if any(r.sex == s for r in stats)]
    if not sexes:
        raise ValueError("population: no rows for male or female")
    rows, seen = [], set()
    for sex in sexes:
        for p in percentiles:
            p = inputs.in_range("percentile", p, 0, 100, lo_open=True, hi_open=True)
            for side in sides:
                pid = f"{sex}-p{p:g}-{side}"
                if pid not in seen:
                    seen.add(pid)
                    spec = PatientSpec(sex=sex, percentile=p, side=side, population=population)
                    try:  # a percentile whose stature no design takes is refused before any row runs
                        resolve_height(spec)
                    except ValueError as e:
                        raise ValueError(f"percentiles: {p!r} for sex {sex}: {e}") from None
                    rows.append(Row(pid, spec))
    return rows


def _number(field, text):
    return inputs.parse_number(field, text)  # the one number grammar (JSON's, issue 24)


def _patient_of(rec, base, population):
    """The checked :class:`PatientSpec` of one CSV record (dict of stripped strings)."""
    from ..io.axes import load_axes

    side = inputs.one_of("side", rec.get("side") or "", ("right", "left"))
    height = rec.get("height_mm") or None
    sex = rec.get("sex") or None
    pct = rec.get("percentile") or None
    if height is not None and (sex is not None and pct is not None):
        raise ValueError("height_mm: give either height_mm or sex + percentile, not both")
    if height is None and pct is None:
        raise ValueError("height_mm: give height_mm (1000..2500 mm) or sex + percentile")
    if sex is not None:
        inputs.one_of("sex", sex, SEXES)
    spec = PatientSpec(height_mm=None if height is None else _number("height_mm", height), sex=sex,
                       percentile=None if pct is None else _number("percentile", pct), side=side,
                       population=population)
    resolve_height(spec)  # the same checks as the build (ranges named)
    axes_file = rec.get("axes_file") or None
    if axes_file is not None:
        p = pathlib.Path(axes_file)
        path = p if p.is_absolute() else base / p
        if not os.path.isfile(path):  # os.path: False, not OSError, for a name too long for the file system
            raise ValueError(f"axes_file: {axes_file!r} is not a file (paths are relative to the CSV's folder)")
        # the manifest records the path as written in the CSV: the same as `designtool build --axes` from there
        # a file of the other foot is refused (issue 24); a side-less file is still read (older lists)
        spec = dataclasses.replace(spec, axes_variant="explicit", axes=load_axes(path, side=side, require_side=False),
                                   axes_source=f"file:{axes_file}")
    return spec


def _options_of(rec):
    """DesignOptions of a CSV record (its ``therapy_torque_nm``, ``"TC ST"`` in N*m), or None for the
    defaults. Columns whose feature this version lacks are refused, never silently ignored."""
    size = rec.get("size") or None
    if size is not None:
        raise ValueError(f"size: {size!r}: this version has no size sets (designtool sizes)")
    text = rec.get("therapy_torque_nm") or None
    if text is None:
        return None
    try:
        from ..mechanism import loads
    except ImportError:
        raise ValueError("therapy_torque_nm: not supported by this version (needs the therapy-load design "
                         "option)") from None
    from ..design import DesignOptions

    vals = [v for v in re.split(r"[\s;]+", text) if v]
    if len(vals) != 2:
        raise ValueError(f"therapy_torque_nm: needs two numbers 'TC ST' in N*m (as --therapy-torque-nm), got {text!r}")
    options = DesignOptions(load_case=loads.LoadCase(therapy_torque_nm=tuple(_number("therapy_torque_nm", v)
                                                                           for v in vals)))
    options.checked()  # ranges named (therapy_torque_nm.tc, .st)
    return options


def read_patients(path, population=None):
    """Read and check a patient CSV as a whole: ``(rows, bad)``; every bad row is named by its line,
    field and allowed range. Columns: ``patient_id``, ``side``, ``height_mm`` or ``sex`` + ``percentile``,
    optional ``axes_file`` (relative to the CSV), ``therapy_torque_nm``, ``size``. A file-level
    problem (unreadable, no header, unknown column, no rows) raises ``ValueError``."""
    path = pathlib.Path(path)
    header, records = anthropometry.read_csv(path, "patients")  # the one CSV reader: encoding, NUL, quotes
    unknown = [h for h in header if h not in COLUMNS]
    if unknown or not {"patient_id", "side"} <= set(header):
        raise ValueError(f"patients: {path.name} line 1: columns must include patient_id and side and be among "
                         f"{', '.join(COLUMNS)} (got {', '.join(header)})")
    rows, bad, seen = [], [], {}
    base = path.parent
    for line, values in records:
        if not any(v.strip() for v in values):
            continue
        k = header.index("patient_id")
        pid = values[k].strip() if k < len(values) else ""
        try:
            if len(values) != len(header):
                raise ValueError(f"columns: {len(values)} values for {len(header)} columns")
            rec = {h: v.strip() for h, v in zip(header, values)}
            pid = check_patient_id(rec["patient_id"])
            if pid.lower() in seen:
                raise ValueError(f"patient_id: {pid!r} repeats line {seen[pid.lower()]} (ids are compared without case)")
            seen[pid.lower()] = line
            options = _options_of(rec)
            rows.append(Row(pid, _patient_of(rec, base, population), line, options=options))
        except ValueError as e:
            bad.append(BadRow(pid, line, f"{path.name} line {line}: {e}"))
        if len(rows) + len(bad) > MAX_ROWS:
            raise ValueError(f"patients: {path.name}: more than {MAX_ROWS} rows")
    if not rows and not bad:
        raise ValueError(f"patients: {path.name}: no patient rows")
    return rows, bad


# -- one row (runs on a worker) -----------------------------------------------------------------
def _peak_tension_n(rec):
    """Peak cable tension (N): the required peak tension of the design's ``therapy_envelope`` check
    when it has one, else the largest min-norm tension under the documented foot load over a
    :data:`PEAK_TENSION_GRID_N` square grid of the ROM."""
    import numpy as np

    from ..mechanism import sweeps, turmell

    env = [c.value for c in rec.checks if c.name == "therapy_envelope"]
    if env:
        return round(float(env[0]), 3) if math.isfinite(env[0]) else None

    mech = turmell.TurmellBot(rec.layout, rec.rom_deg)
    x, shape = turmell.pose_grid(rec.rom_deg, PEAK_TENSION_GRID_N)
    w = sweeps.workspace(mech, x, turmell.default_load(rec.platform_z_mm, rec.foot.ankle_height_mm), shape)
    t = w.max_tension_n
    return round(float(np.nanmax(t)), 3) if np.isfinite(t).any() else None


def _summary(row, rec, folder, status, error=""):
    """The index entry of a built (or up-to-date) row, read back from its folder's manifest."""
    from ..io.jsonio import read_json

    m = read_json("build manifest", folder / "manifest.json")
    parts = m.get("parts", [])
    times = [(q.get("slicer") or {}).get("print_time_s") for q in parts]
    failed = [c.name for c in rec.checks if not c.passed]
    return {"patient_id": row.patient_id, "row": row.patient_id, "line": row.line, "design_id": rec.design_id,
            "status": status, "checks_passed": sum(c.passed for c in rec.checks), "checks_failed": ";".join(failed),
            "peak_tension_n": _peak_tension_n(rec),
            "pla_mass_g": round(sum(q["mass_g"] * q["quantity"] for q in parts), 1),
            "print_time_s": sum(t * q["quantity"] for t, q in zip(times, parts)) if parts and all(
                isinstance(t, (int, float)) for t in times) else None,
            "folder": f"{row.patient_id}/{rec.design_id}", "error": error}


def _refused(row, rec, failed):
    """The index entry of a design that fails its checks and was not built (no ``force``)."""
    return {**failed_entry(row, f"design {rec.design_id} fails its checks: {', '.join(failed)}; --force builds it anyway",
                           "checks FAILED, not built"),
            "design_id": rec.design_id, "checks_passed": sum(c.passed for c in rec.checks),
            "checks_failed": ";".join(failed), "peak_tension_n": _peak_tension_n(rec)}


def failed_entry(row, error, status="FAILED"):
    return {"patient_id": row.patient_id, "row": row.patient_id, "line": row.line, "design_id": "", "status": status,
            "checks_passed": None, "checks_failed": "", "peak_tension_n": None, "pla_mass_g": None,
            "print_time_s": None, "folder": "", "error": error}


def patient_folder(out_root, patient_id):
    """``out_root/<patient_id>``, refusing an id that would leave ``out_root``."""
    root = pathlib.Path(out_root).resolve()
    folder = (root / check_patient_id(patient_id)).resolve()
    if folder.parent != root:
        raise ValueError(f"patient_id: {patient_id!r} does not name a folder inside {root}")
    return folder


def built_optimum(folder, heuristic_id, bed, renders=True, force=False, validated=False):
    """The record of an optimum already built in ``folder`` for this request, or None: a manifest whose
    ``optimize`` section names the heuristic design ``heuristic_id`` (the patient and options of the row: the
    design id is their digest) and the optimiser settings a search would use now, read through the strict
    reader, built complete from the same inputs (``cad.build.is_up_to_date``: the version, hardware, printer,
    renders and the whole document), refused or forced as a new run would be. The search is deterministic, so
    a rerun of a batch does not search again what it built (it would find the same optimum: issue 30); any
    change of the request, the version or the files means a new search."""
    from ..cad.build import is_up_to_date
    from ..io.jsonio import read_json
    from ..io.manifest import record_from_doc

    settings = json.loads(json.dumps(buildable_settings().to_json()))  # as a manifest holds them (lists, not tuples)
    for m in sorted(pathlib.Path(folder).glob("*/manifest.json")):
        try:
            doc = read_json("build manifest", m)
            o = doc.get("optimize") if isinstance(doc, dict) else None
            if not (isinstance(o, dict) and isinstance(o.get("heuristic"), dict)
                    and o["heuristic"].get("design_id") == heuristic_id and o.get("settings") == settings
                    and ("validation" in doc) == bool(validated)):
                continue
            rec = record_from_doc({k: v for k, v in doc.items() if k not in ("parts", "build")})
        except ValueError:
            continue
        failed = [c.name for c in rec.checks if not c.passed]
        if (failed and not force) or (doc.get("forced") or []) != failed or rec.design_id != m.parent.name:
            continue
        if is_up_to_date(rec, folder, bed, renders=renders):
            return rec
    return None


def run_row(row: Row, out_root, bed=hw.DEFAULT_BED_MM, do_slice=False, do_validate=False, renders=True,
            force=False):
    """Design + parts (+ MuJoCo validation) of one row into ``out_root/<patient_id>/<design_id>/``;
    returns its index entry. A design that fails its checks is not built unless ``force`` (as
    ``designtool build``; the forced checks are recorded in its manifest, ``forced``). Input and geometry
    errors (``ValueError``) give a FAILED entry; any other exception propagates (the batch retries it)."""
    from ..cad.build import build, is_up_to_date
    from ..design import build_design
    from ..io.manifest import design_to_doc, record_from_doc

    try:
        folder = patient_folder(out_root, row.patient_id)
        if row.optimize:  # the optimum, with the heuristic beside it in the manifest (docs/optimize.md)
            from ..design import DesignOptions
            from ..design.optimize import result_doc

            options = DesignOptions() if row.options is None else row.options
            prior = built_optimum(folder, build_design(row.spec, options).design_id, bed, renders, force, do_validate)
            if prior is not None:  # this request's optimum, built complete from the same inputs: not searched again
                return _summary(row, prior, folder / prior.design_id, "up to date")
            res = optimize_buildable(row.spec, options)
            doc = dict(design_to_doc(res.optimum), optimize=result_doc(res))
        else:
            doc = design_to_doc(build_design(row.spec) if row.options is None else build_design(row.spec, row.options))
        validation = None
        if do_validate:
            from ..sim.mujoco import check_statics

            validation = check_statics(record_from_doc(doc))
            doc["validation"] = validation.to_json()
        rec = record_from_doc(doc)
        failed = [c.name for c in rec.checks if not c.passed]
        if failed and not force:
            return _refused(row, rec, failed)
        if failed:
            rec = dataclasses.replace(rec, document=dict(rec.document, forced=failed))
        if is_up_to_date(rec, folder, bed, renders=renders):
            return _summary(row, rec, folder / rec.design_id, "up to date")
        path = build(rec, folder, bed, do_slice, renders=renders)
        ok = validation is None or validation.passed
        return _summary(row, rec, path, "built" if ok else "built, validation FAILED",
                        "" if ok else validation.reason)
    except ValueError as e:
        return failed_entry(row, f"ValueError: {str(e).splitlines()[0]}")


# -- the batch ----------------------------------------------------------------------------------
def warm():
    """Import the whole build stack (``client.run(warm)`` readies every worker before timing)."""
    from ..cad import build  # noqa: F401
    from ..io import manifest  # noqa: F401
    from ..mechanism import turmell  # noqa: F401

    return True


def _dashboard_available():
    import importlib.util

    return importlib.util.find_spec("bokeh") is not None


# a Dask scheduler address: protocol://host:port (distributed's comm protocols; host a name, IPv4 or [IPv6])
SCHEDULER_ADDRESS_RE = re.compile(r"(tcp|tls|ucx|ws|wss)://(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9.-]+):[0-9]{1,5}")


def scheduler_address(scheduler):
    """The address of ``--scheduler``: ``tcp://HOST:PORT`` as given, or the ``address`` of a scheduler JSON file
    (what ``dask scheduler --scheduler-file`` writes), read with the strict reader. A garbage file, a file
    without an address or an address of another form is one ``ValueError`` naming ``scheduler`` and the file
    (issue 24: distributed's own reader ended in an AssertionError traceback)."""
    from ..io.jsonio import read_json

    s = str(scheduler)
    where = ""
    if "://" not in s:
        if not os.path.isfile(s):
            raise ValueError(f"scheduler: {s!r} is neither an address tcp://HOST:PORT nor a scheduler file")
        doc = read_json("scheduler", s)
        addr = doc.get("address") if isinstance(doc, dict) else None
        if not isinstance(addr, str):
            raise ValueError(f"scheduler: {s}: no \"address\" string (a scheduler file of dask scheduler "
                             "--scheduler-file holds one)")
        where, s = f"{scheduler}: ", addr
    m = SCHEDULER_ADDRESS_RE.fullmatch(s)
    if not m or not 0 < int(s.rsplit(":", 1)[1]) < 65536:
        raise ValueError(f"scheduler: {where}{s[:60]!r} is not an address PROTOCOL://HOST:PORT (e.g. tcp://10.0.0.5:8786)")
    return s


def open_client(jobs=1, scheduler=None):
    """``(client, cluster)``: a Dask client on ``scheduler`` (``tcp://HOST:PORT`` or a scheduler JSON
    file; cluster None) or on a new ``LocalCluster`` of ``jobs`` processes x 1 thread on 127.0.0.1."""
    import logging

    import dask
    from distributed import Client, LocalCluster

    if scheduler:
        address = scheduler_address(scheduler)
        try:
            client = Client(address, timeout="20s")
        except (OSError, ValueError, TypeError, AssertionError) as e:  # unreachable, refused, not a scheduler
            raise ValueError(f"scheduler: cannot connect to {address!r} within 20 s ({type(e).__name__})") from None
        return client, None
    with dask.config.set({"distributed.scheduler.allowed-failures": ALLOWED_FAILURES, **LOCAL_CLUSTER_CONFIG}):
        cluster = LocalCluster(n_workers=jobs, threads_per_worker=1, processes=True, host="127.0.0.1",
                               dashboard_address="127.0.0.1:0" if _dashboard_available() else None,
                               silence_logs=logging.ERROR)
    return Client(cluster), cluster


def dashboard_link(client, cluster):
    """The dashboard address when there is one (Dask serves it only with bokeh installed), else None."""
    def has_bokeh():  # nested: pickled by value, so the scheduler needs no designtool
        import importlib.util

        return importlib.util.find_spec("bokeh") is not None

    try:
        if not client.scheduler_info().get("services", {}).get("dashboard"):
            return None
        ok = _dashboard_available() if cluster is not None else client.run_on_scheduler(has_bokeh)
        return client.dashboard_link if ok else None
    except Exception:  # noqa: BLE001 - no dashboard is not an error
        return None


def _priority(row):
    """Dask priority of a row (higher runs first; rows are also submitted in this order, as a free
    worker takes the first task that arrives): its stature in mm, a proxy of its build's cost
    (larger rings are split into more pieces), so the longest builds start first and the run does not end
    on one long build with the other workers idle (longest-processing-time-first scheduling); rows
    whose stature cannot be resolved here go last (they fail fast in their task)."""
    try:
        return int(round(resolve_height(row.spec)[0]))
    except ValueError:
        return 0


def _order(results, rows):
    order = {r.patient_id: i for i, r in enumerate(rows)}
    return sorted(results, key=lambda x: order[x["patient_id"]])


def run_batch(rows, out_root, bed=hw.DEFAULT_BED_MM, jobs=1, do_slice=False, do_validate=False, progress=True,
              scheduler=None, retries=DEFAULT_RETRIES, client=None, on_start=None, renders=True, force=False):
    """Run every row; returns their index entries in row order. One job and no scheduler: in this
    process. Else on Dask (see :func:`open_client`; an existing ``client`` is used as given and not
    closed). ``on_start(message)`` is told the scheduler and dashboard once the cluster is up. ``force``:
    build designs that fail their checks too (:func:`run_row`)."""
    from tqdm import tqdm

    jobs = inputs.integer("jobs", jobs, 1, 256)
    retries = inputs.integer("retries", retries, 0, 10)
    out_root = pathlib.Path(out_root).resolve()
    results = []
    if client is None and jobs == 1 and not scheduler:
        out_root.mkdir(parents=True, exist_ok=True)
        bar = tqdm(total=len(rows), disable=not progress, file=sys.stderr, desc="batch", unit="patient")
        for r in rows:
            results.append(run_row(r, out_root, bed, do_slice, do_validate, renders, force))
            bar.update()
        bar.close()
        return results
    from distributed import as_completed

    own = client is None
    cluster = bar = None
    if own:
        client, cluster = open_client(jobs, scheduler)
    try:
        out_root.mkdir(parents=True, exist_ok=True)
        if on_start is not None:
            link = dashboard_link(client, cluster)
            on_start(f"dask scheduler {client.scheduler.address}" + (f", dashboard {link}" if link else ""))
        bar = tqdm(total=len(rows), disable=not progress, file=sys.stderr, desc="batch", unit="patient")
        futures = {}
        prio = [_priority(r) for r in rows]
        for i in sorted(range(len(rows)), key=lambda i: (-prio[i], i)):  # tallest first (a free worker takes the first)
            r = rows[i]
            f = client.submit(run_row, r, out_root, bed, do_slice, do_validate, renders, force, key=f"row-{i}-{r.patient_id}",
                              pure=False, retries=retries, priority=prio[i])
            futures[f] = r
        for f in as_completed(list(futures)):
            r = futures.pop(f)
            try:
                results.append(f.result())
            except Exception as e:  # noqa: BLE001 - the row failed after its retries, or killed its workers
                name = type(e).__name__
                why = ("its worker died twice while building it" if name == "KilledWorker" else str(e).splitlines()[0]
                       if str(e) else "")
                results.append(failed_entry(r, f"{name}: {why}"))
            f.release()
            bar.update()
    finally:
        if bar is not None:
            bar.close()
        if own:
            client.close()
            if cluster is not None:
                cluster.close()
    return _order(results, rows)


# -- the index ----------------------------------------------------------------------------------
def index_entries(results, bad=()):
    """Index rows: the results and the bad CSV rows (status ``invalid``), in CSV line order."""
    out = [{k: r.get(k) for k in INDEX_FIELDS} for r in results]
    out += [{**{k: None for k in INDEX_FIELDS}, "patient_id": b.patient_id, "line": b.line, "design_id": "",
             "status": "invalid", "checks_failed": "", "folder": "", "error": b.error} for b in bad]
    return sorted(out, key=lambda e: (e["line"] is None, e["line"] or 0))


def write_index(out_root, results, bad=()):
    """``batch_index.csv`` and ``batch_index.json`` at the top of ``out_root`` (atomic writes); returns the entries."""
    from ..io.csvtext import csv_text
    from ..io.files import atomic_write_text
    from ..io.jsonio import dumps

    entries = index_entries(results, bad)
    root = pathlib.Path(out_root)  # every cell through the one CSV writer: a refused id is text, not a formula
    atomic_write_text(root / "batch_index.csv", csv_text(INDEX_FIELDS, ([e[k] for k in INDEX_FIELDS] for e in entries)))
    atomic_write_text(root / "batch_index.json", dumps({"schema": "designtool.batch_index/1", "rows": entries}))
    return entries
