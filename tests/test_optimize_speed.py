"""The optimiser's cheap parts screen (issues 30, 32) decides as the full builders do: the part builders run
within ``cad.geometry.no_solids`` (no extrusion, no engraving, no notch solid) give every part's violations,
2D cuts, layers, joints and placements exactly as the builders with solids give them, on designs with and
without violations; ``batch.unsplittable_parts`` on them says what it says on the full parts; a design's
record and screen parts shared within ``batch.shared_screens`` leave the full build's solids whole (the
per-record memo keeps the screen's layouts apart). The optimum itself before/after is compared in
tests/benchmarks/test_bench_optimize_parts.py (against the tree before this work)."""
import dataclasses

import numpy as np
import pytest
from designtool import batch
from designtool.batch import parts_check as run
from designtool.cad import build, geometry, parts
from designtool.design import DesignOptions, build_design
from designtool.io.manifest import record_of
from designtool.patient.ankle import PatientSpec

CASES = {
    "default": (PatientSpec(), DesignOptions()),
    # the bridge at 0 / 180 deg meets the posts of cables on those lines (the screen blames them)
    "posts on the bridge": (PatientSpec(sex="female", percentile=5), dataclasses.replace(
        DesignOptions(), robot_platform_radius_mm=70.0, robot_base_radius_mm=70.0,
        anchor_angles_deg=((0.0, 180.0, 85.0, -95.0), (0.0, 180.0, 85.0, -95.0)))),
    "twisted, large base": (PatientSpec(sex="male", percentile=5), dataclasses.replace(
        DesignOptions(), robot_platform_radius_mm=132.5, robot_base_radius_mm=180.0,
        anchor_angles_deg=((-25.0, -160.0, 75.0, -55.0), (0.0, 175.0, 100.0, -80.0)))),
}


def _sig(s):
    """Everything of a part but its solid and engraving: what the screen and the split plans read."""
    layers = [(z0, h, [np.asarray(p).round(9).tolist() for p in cs.to_polygons()]) for cs, z0, h in s.layers]
    return (s.name, s.violations, s.cuts, s.ring, s.joint, s.split_centre, s.keepouts, s.joints, s.through_ok,
            s.bodies, s.quantity, [np.asarray(T).round(9).tolist() for T in s.placements], layers)


@pytest.fixture(scope="module")
def designs():
    return {k: build_design(*v) for k, v in CASES.items()}


def test_builders_without_solids_give_the_parts_checks_and_layers(designs):
    n_viol = 0
    for name, d in designs.items():
        rec = record_of(d)
        full = [b(rec) for b in parts.BUILDERS]
        with geometry.no_solids():
            lite = [b(rec) for b in parts.BUILDERS]
        assert all(s.solid.is_empty() for s in lite if s.layers)  # the mode makes no prism (a box-built part may stay)
        assert not any(s.solid.is_empty() for s in full)
        for f, s in zip(full, lite):
            assert _sig(f) == _sig(s), f"{name}: {f.name} differs without solids"
        viol = [v for s in full for v in s.violations]
        assert run.parts_violations(d) == viol
        n_viol += bool(viol)
    assert 0 < n_viol < len(designs)  # designs with and without violations both met


def test_screen_blames_the_holes_of_the_full_builders_violations(designs):
    faults = {k: batch.parts_screen(d) for k, d in designs.items()}
    assert faults["default"] == ()
    assert (1, "platform") in faults["posts on the bridge"] and (2, "platform") in faults["posts on the bridge"]
    with run.shared_screens():  # shared records and parts: the same faults
        assert {k: batch.parts_screen(d) for k, d in designs.items()} == faults


def test_unsplittable_parts_on_the_screen_parts_as_on_the_full_parts(designs):
    seen = set()
    for name, printer in (("default", None), ("twisted, large base", None), ("twisted, large base", "bed-180")):
        rec = record_of(designs[name])
        full = [b(rec) for b in parts.BUILDERS]
        got = build.unsplittable_parts(rec, printer)
        assert got == build.unsplittable_parts(rec, printer, full)
        seen.add(bool(got))
    assert seen == {False, True}  # parts that split and parts that no split brings onto the bed both met


def test_full_parts_after_a_shared_screen_keep_their_solids(designs):
    d = designs["twisted, large base"]
    meter = [parts.sensor_base, *parts.marker_arc_builders()]  # the parts made from the per-record layouts
    fresh = [b(record_of(d)).solid.volume() for b in meter]
    with run.shared_screens():
        batch.parts_screen(d)  # the screen's layouts (per record, no solids) are memoised on this record
        rec = run.record_of_design(d)
        assert run.record_of_design(d) is rec
        after = [b(rec).solid.volume() for b in meter]
    assert after == pytest.approx(fresh, rel=1e-12) and min(after) > 0.0
