"""``designtool batch``: designs and parts for a clinic's range of patient sizes.

Rows: every sex in the stature data x percentiles (default 5, 50, 95) x side (right, left). Rows
run in worker processes (``--jobs``) with a tqdm progress bar; a row whose outputs are complete and
up to date is skipped; a failing row is reported and the others carry on; the run ends with a
summary table and exit status 1 if any row failed.
"""
from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import sys

from .. import anthropometry, validate
from . import hardware as hw

DEFAULT_PERCENTILES = (5.0, 50.0, 95.0)


@dataclasses.dataclass(frozen=True)
class Row:
    label: str
    sex: str
    percentile: float
    side: str
    population: str | None = None


def population_rows(population=None, percentiles=DEFAULT_PERCENTILES, sides=("right", "left")):
    stats = anthropometry.load_stature(population)
    sexes = [s for s in anthropometry.SEXES if any(r.sex == s for r in stats)]
    if not sexes:
        raise ValueError("population: no rows for male or female")
    rows = []
    for sex in sexes:
        for p in percentiles:
            validate.in_range("percentile", p, 0, 100, lo_open=True, hi_open=True)
            for side in sides:
                rows.append(Row(f"{sex}-p{p:g}-{side}", sex, float(p), side, population))
    return rows


def run_row(row: Row, out_root, bed, do_slice, do_validate):
    """Worker: design + parts (+ MuJoCo validation) for one row; returns a status dict."""
    from ..ankle import PatientSpec
    from ..manifest import build_design
    from .build import build, is_up_to_date

    try:
        doc = build_design(PatientSpec(sex=row.sex, percentile=row.percentile, side=row.side,
                                       population=row.population)).to_json()
        if do_validate:
            from ..simulation import validate_design

            doc["validation"] = validate_design(doc).to_json()
        if is_up_to_date(doc, out_root, bed):
            return {"row": row.label, "design_id": doc["design_id"], "status": "up to date", "error": ""}
        build(doc, out_root, bed, do_slice)
        ok = doc.get("validation", {}).get("passed", True)
        return {"row": row.label, "design_id": doc["design_id"], "status": "built" if ok else "built, validation FAILED",
                "error": "" if ok else doc["validation"].get("reason", "")}
    except Exception as e:  # a failing row is reported, the batch carries on
        return {"row": row.label, "design_id": "", "status": "FAILED", "error": f"{type(e).__name__}: {e}"}


def run_batch(rows, out_root, bed=hw.DEFAULT_BED_MM, jobs=1, do_slice=False, do_validate=False, progress=True):
    from tqdm import tqdm

    jobs = int(validate.in_range("jobs", jobs, 1, 64))
    results = []
    bar = tqdm(total=len(rows), disable=not progress, file=sys.stderr, desc="batch")
    if jobs == 1:
        for r in rows:
            results.append(run_row(r, out_root, bed, do_slice, do_validate))
            bar.update()
    else:
        with cf.ProcessPoolExecutor(max_workers=jobs) as ex:
            futs = {ex.submit(run_row, r, out_root, bed, do_slice, do_validate): r for r in rows}
            for f in cf.as_completed(futs):
                results.append(f.result())
                bar.update()
    bar.close()
    order = {r.label: i for i, r in enumerate(rows)}
    return sorted(results, key=lambda x: order[x["row"]])


def add_cli(sub, name):
    from .build import DEFAULT_OUT

    q = sub.add_parser(name, help="designs and parts for a range of patient sizes, in parallel")
    q.add_argument("--population", metavar="FILE", help="stature CSV (columns of anthropometry/stature.csv)")
    q.add_argument("--percentiles", type=float, nargs="+", default=list(DEFAULT_PERCENTILES))
    q.add_argument("--jobs", type=int, default=1)
    q.add_argument("--out", metavar="DIR", default=str(DEFAULT_OUT))
    q.add_argument("--bed", type=float, nargs=3, metavar=("X", "Y", "Z"), default=list(hw.DEFAULT_BED_MM))
    q.add_argument("--slice", action="store_true", help="slice every part with PrusaSlicer")
    q.add_argument("--validate", action="store_true", help="run the MuJoCo static validation and record it")
    q.set_defaults(func=cmd_batch)


def cmd_batch(a):
    from .build import validate_bed

    bed = validate_bed(a.bed)
    rows = population_rows(a.population, tuple(a.percentiles))
    res = run_batch(rows, a.out, bed, a.jobs, a.slice, a.validate)
    print(f"{'row':24s} {'design':13s} status")
    for r in res:
        print(f"{r['row']:24s} {r['design_id']:13s} {r['status']}" + (f"  ({r['error']})" if r["error"] else ""))
    failed = [r for r in res if r["status"].startswith("FAILED") or "FAILED" in r["status"]]
    print(f"{len(res) - len(failed)} ok, {len(failed)} failed")
    return 1 if failed else 0
