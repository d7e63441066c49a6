"""The whole device (issue 20; docs/parts.md, "Joints" and "Assembly checks"): every screw, washer,
nut and spacer is a solid placed by the joint model, and the digital assembly is checked as a whole
for the ten builds of the issue (eight sizes, two printers). Each check is also shown failing on an
assembly broken on purpose (a bar moved, a bolt too short, a cut on a screw, a nut off its face, ...)."""
import dataclasses
import functools
import math
import re

import numpy as np
import pytest
import trimesh

from designtool.cad import assembly as A
from designtool.cad import build as B
from designtool.cad import export as E
from designtool.cad import hardware as hw
from designtool.cad import joints as J
from designtool.cad import parts as P
from designtool.cad import printers, strength
from designtool.design import build_design
from designtool.io.manifest import record_of
from designtool.patient.ankle import PatientSpec

from helpers import TEN_BUILDS as BUILDS, ten_build

_REPORTS = {}


def built(name):
    """(record, part set, assembly report) of one of the ten builds (each made once per session)."""
    rec, parts = ten_build(name)
    if name not in _REPORTS:
        _REPORTS[name] = A.assembly_report(rec, parts)
    return rec, parts, _REPORTS[name]


def _failed(report):
    return [f"{cfg} {c.name}: {c.detail}" for cfg, c in report.failed]


@pytest.mark.parametrize("name", sorted(BUILDS))
def test_every_build_assembles(name):
    """Every assembly check and the cable paths (Turmell-Meter off) pass; the parts' strength holds
    with the joints at the cuts and the print orientation; no part needs supports."""
    rec, parts, report = built(name)
    assert not _failed(report), _failed(report)
    for cfg in A.CONFIGS:
        actuator = {"motor_radial_load", "fleet_angle", "motor_fit"} if any(p.name == "actuator_unit" for p in parts) else set()
        assert {c.name for c in report.checks[cfg]} == {"fastener_holes", "fastener_length", "fastener_seating", "splice_contact",
                                                        "no_overlap", "cut_clearance", "cable_clearance", "meter_fastened",
                                                        "meter_off_sole", "cable_clearance_with_meter"} | actuator
        assert all(c.passed for c in report.checks[cfg])
    pr = printers.get_printer(BUILDS[name][1])
    res = strength.evaluate(rec, pr, B.build_loads(rec), splits=strength.splits_of(parts))
    chk = strength.strength_check(res)
    assert chk["passed"], chk["detail"]
    assert not [p.file for p in parts if p.checks.get("supports") and p.body != "actuator"]  # the drum's are costed


@pytest.mark.parametrize("name", ["default", "h2100_left"])
def test_bom_and_setup_sheet_are_the_joints(name):
    """The BOM's screw, nut and washer counts and the setup sheet's steps are the joint model's,
    counted here from the hardware solids of the two assemblies (names of the 3MF view objects)."""
    rec, parts, _ = built(name)
    bom = {r["item"]: r["quantity"] for r in E.bom(rec, parts)}
    for p in parts:  # the bought screws of the drums and actuator unit are theirs, not the joint model's
        for item, n, _note in p.purchased:
            bom[item] -= n * p.quantity
    bom = {k: v for k, v in bom.items() if v}
    seen = {}  # screw -> the positions it takes in either configuration (a screw that moves rings is one screw)
    for cfg in A.CONFIGS:
        for n, _m in B.hardware_meshes(parts, cfg):
            group, jname, item = n.split(" / ")
            if "screw" in item:
                seen.setdefault((group, jname, item), set()).add(cfg)
    screws = {}
    for (_, _, item) in seen:
        screws[item] = screws.get(item, 0) + 1
    assert {k: v for k, v in bom.items() if "screw" in k} == screws
    assert sum(v for k, v in bom.items() if "hex nut" in k) == sum(screws.values())
    for cfg in A.CONFIGS:
        steps = E.assembly_steps(parts, cfg)
        counted = sum(int(m) for s in steps for m in re.findall(r"(\d+) x ISO [\d-]+ [a-z ]*screw", s))
        assert counted == sum(1 for n, _ in B.hardware_meshes(parts, cfg) if "screw" in n.split(" / ")[2])
    text = "\n".join(E.assembly_steps(parts, "fixed"))
    assert "four M4" not in text and re.search(r"Bridge to the platform ring: 2 x ISO 4762", text)
    assert rec.actuation is not None and any(k == f"steel cable {rec.actuation.cable_diameter_mm:.2f} mm" for k in bom)


# -- the hardware solids against the ISO tables --------------------------------------------------
def _poly(n):
    return n / (2 * math.pi) * math.sin(2 * math.pi / n)  # area of a regular n-gon / area of its circle


def test_hardware_solids_have_the_iso_volumes():
    """Screw (ISO 4762 head dk x k + shank), nut (ISO 4032 s, m, bore d), washer (ISO 7089 d1, d2, h)
    and spacer volumes from the tables' figures, computed here (48- and 6-gons)."""
    j = J.joint("g", "n", "M4", "socket", (0, 0, 0), (0, 0, -1), ("a", "b"), 20.0, washer_head=True, spacers=((2.0, 14.0),))
    f = hw.M4
    items = dict(j.items())
    k = _poly(2 * J.SEGMENTS)
    screw = items[j.bom_item].volume()
    want = k * math.pi * ((f.head_d / 2) ** 2 * f.head_h + (f.d / 2) ** 2 * j.length_mm)
    assert abs(screw - want) < 1e-6 * want
    nut = items["ISO 4032 hex nut M4"].volume()
    want_nut = (math.sqrt(3) / 2 * f.nut_s ** 2 - _poly(J.SEGMENTS) * math.pi * (f.d / 2) ** 2) * f.nut_m
    assert abs(nut - want_nut) < 1e-6 * want_nut
    washers = [s for n, s in j.items() if n.startswith("ISO 7089")]
    assert len(washers) == 2  # under the head and under the nut
    want_w = k * math.pi * ((f.washer_d2 / 2) ** 2 - (f.washer_d1 / 2) ** 2) * f.washer_h
    assert all(abs(w.volume() - want_w) < 1e-6 * want_w for w in washers)
    assert (f.washer_d2, f.washer_d1, f.washer_h) == (9.0, 4.3, 0.8)  # ISO 7089 M4 (docs/parts.md)


# the lengths of ISO 4762:2004 and ISO 7380-1:2011 Table 1 per thread (bd_warehouse and FreeCAD Fasteners'
# tabulations of the standards: anthropometry/fastener_lengths.csv cites them; typed here again, not read from it)
TABLE = {("M4", "socket"): (6, 8, 10, 12, 16, 20, 25, 30, 35, 40), ("M4", "button"): (6, 8, 10, 12, 16, 20, 25, 30, 35, 40),
         ("M8", "socket"): (10, 12, 16, 20, 25, 30, 35, 40, 45, 50, 55, 60, 65, 70, 80),
         ("M8", "button"): (12, 16, 20, 25, 30, 35, 40, 45, 50, 55, 60, 65, 70, 80)}


@pytest.mark.parametrize("size, head", [("M4", "socket"), ("M4", "button"), ("M8", "button"), ("M8", "socket")])
def test_stock_length_is_the_shortest_that_engages_the_nut(size, head):
    """Brute force over grips: the joint takes the shortest length of its standard's table whose tip is a pitch
    past the nut (washers included), and none shorter would be; a grip beyond the table is refused."""
    f = hw.FASTENERS[size]
    for grip in np.linspace(3.0, 80.0, 78):
        for wh, wn in ((False, True), (True, True), (False, False)):
            need = (f.washer_h if wh else 0) + grip + (f.washer_h if wn else 0) + f.nut_m + f.pitch
            fits = [L for L in TABLE[(size, head)] if L >= need - 1e-9]
            if not fits:
                with pytest.raises(ValueError, match="no ISO"):
                    J.joint("g", "n", size, head, (0, 0, 0), (0, 0, 1), ("a",), grip, washer_head=wh, washer_nut=wn)
                continue
            j = J.joint("g", "n", size, head, (0, 0, 0), (0, 0, 1), ("a",), grip, washer_head=wh, washer_nut=wn)
            assert j.length_mm == fits[0]
            assert j.tip_s - j.nut_span[1] >= f.pitch - 1e-9


def test_probe_contains_is_trimesh_contains():
    """The point probe of the checks against trimesh's own ray test, on a ring with holes."""
    rec, parts, _ = built("default")
    ring = next(p for p in parts if p.name == "platform_ring").part_mesh.copy()
    rng = np.random.default_rng(3)
    lo, hi = ring.bounds
    pts = rng.uniform(lo - 2.0, hi + 2.0, (3000, 3))
    assert np.array_equal(A.contains(ring, pts), ring.contains(pts))


# -- each check fails on an assembly broken on purpose -----------------------------------------
def _report_of(rec, parts, *checks):
    """{config: [Check]} of the named checks only (all when none is named) of a part set."""
    if not checks:
        return A.check_assembly(parts)
    joints = A.all_joints(parts)
    items = A.part_items(parts)
    hardware = A.hardware_items(joints)
    run = {"fastener_holes": lambda: A.check_fastener_holes(joints, items), "fastener_length": lambda: A.check_fastener_length(joints),
           "fastener_seating": lambda: A.check_fastener_seating(joints, items),
           "splice_contact": lambda: A.check_splice_contact(parts, items), "no_overlap": lambda: A.check_overlaps(items, hardware),
           "cut_clearance": lambda: A.check_cut_clearance(parts, joints)}
    found = [run[c]() for c in checks]
    return {c: [f.result(c) for f in found] for c in A.CONFIGS}


def _names_failing(checks):
    return {c.name for c in checks if not c.passed}


def _with_joint(parts, pred, change):
    """The part set with the first joint matching ``pred`` changed by ``change``."""
    out, done = [], False
    for p in parts:
        js = list(p.joints)
        for i, j in enumerate(js):
            if not done and pred(j):
                js[i] = change(j)
                done = True
        out.append(dataclasses.replace(p, joints=tuple(js)))
    assert done
    return out


def test_a_bar_moved_is_seen():
    rec, parts, _ = built("default")
    out = []
    for p in parts:
        if p.name == "platform_ring_splice":
            inst = list(p.instances)
            inst[0] = (inst[0][0], P.translation(0, 0, -3.0) @ inst[0][1])  # one bar 3 mm below its ring
            p = dataclasses.replace(p, instances=tuple(inst))
        out.append(p)
    got = _report_of(rec, out, "splice_contact", "no_overlap")["fixed"]
    assert {"splice_contact", "no_overlap"} <= _names_failing(got)  # off its ring, and its nut traps off the nuts


def test_a_bolt_too_short_is_seen():
    rec, parts, _ = built("default")
    bad = _with_joint(parts, lambda j: j.group.startswith("anchor posts") and j.config == "fixed",
                      lambda j: dataclasses.replace(j, length_mm=j.length_mm - 5))
    assert _names_failing(_report_of(rec, bad)["fixed"]) == {"fastener_length"}


def test_a_screw_off_its_hole_is_seen():
    rec, parts, _ = built("default")
    bad = _with_joint(parts, lambda j: j.group.startswith("bridge") and j.config == "fixed",
                      lambda j: dataclasses.replace(j, face=(j.face[0], j.face[1] + 4.0, j.face[2])))
    got = _report_of(rec, bad, "no_overlap")["fixed"]
    assert "no_overlap" in _names_failing(got)
    assert "bridge to the platform ring / bridge bolt" in next(c.detail for c in got if c.name == "no_overlap")


def test_a_screw_through_a_part_it_does_not_clamp_is_seen():
    rec, parts, _ = built("default")
    bad = _with_joint(parts, lambda j: j.group.startswith("anchor posts") and j.config == "fixed",
                      lambda j: dataclasses.replace(j, clamped=("anchor_post", "anchor_post")))
    got = _report_of(rec, bad, "fastener_holes")["fixed"]
    assert "fastener_holes" in _names_failing(got)
    assert "which it does not clamp" in next(c.detail for c in got if c.name == "fastener_holes")


def test_a_nut_off_its_face_is_seen():
    rec, parts, _ = built("default")
    bad = _with_joint(parts, lambda j: j.group.startswith("slider"), lambda j: dataclasses.replace(j, grip_mm=j.grip_mm + 2.0))
    got = _report_of(rec, bad, "fastener_seating")
    assert "fastener_seating" in _names_failing(got["fixed"]) and "fastener_seating" in _names_failing(got["reconfigurable"])


def test_a_cut_on_a_screw_is_seen():
    """The platform ring's cut put on an anchor-post bolt (the angle the check reads from the pieces)."""
    rec, parts, _ = built("default")
    j = next(j for p in parts for j in p.joints if j.group.startswith("anchor posts") and j.config == "fixed")
    piv = rec.pivot_platform
    ang = math.degrees(math.atan2(j.face[1] - piv[1], j.face[0] - piv[0]))
    out = [dataclasses.replace(p, checks=dict(p.checks, split_start_deg=ang)) if p.name == "platform_ring" else p for p in parts]
    assert "cut_clearance" in _names_failing(_report_of(rec, out, "cut_clearance")["fixed"])


def test_parts_that_overlap_are_seen():
    rec, parts, _ = built("default")
    out = [dataclasses.replace(p, instances=tuple((c, P.translation(0, 0, -3.0) @ T) for c, T in p.instances))
           if p.name == "platform_slider" else p for p in parts]
    got = _report_of(rec, out, "no_overlap")["fixed"]
    assert "no_overlap" in _names_failing(got)
    assert "platform_bridge#1 x platform_slider#1" in next(c.detail for c in got if c.name == "no_overlap")


def test_cable_paths_see_the_turmell_meter():
    """The meter's layout keeps the cables clear of it (issue 28: enforced); with the modules turned to the
    paper's layout (A at 180 deg, B at -60, C at 60: a module within 15 deg of a cable) the check sees them."""
    rec, parts, report = built("default")
    assert report.meter["fixed"].passed and next(c for c in report.checks["fixed"] if c.name == "cable_clearance_with_meter").passed
    lay = P.meter_layout(rec).angles_deg
    turned = []
    for p in parts:
        if p.name == "sensor_module":
            inst = tuple((c, P.translation(0, 0, 0, [180.0, -60.0, 60.0][k % 3] - lay[k % 3]) @ T) for k, (c, T) in enumerate(p.instances))
            p = dataclasses.replace(p, instances=inst, joints=())
        turned.append(p)
    paths = A.cable_paths(rec, turned, "fixed")
    assert not paths.check(meter=True).passed and "sensor_module" in paths.check(meter=True).detail
    assert paths.check(meter=False).passed


def test_cable_paths_are_straight_segments_of_the_design():
    """The cable ends of a configuration are the design's anchors (fixed) or the holes the posts and
    eyelets stand on (reconfigurable); at the neutral pose the segment lengths are the design's
    neutral cable lengths (fixed)."""
    rec, parts, _ = built("default")
    base, plat = A.cable_ends(rec, "fixed")
    neutral = next(q for q in rec.poses if q.talocrural_deg == 0 and q.subtalar_deg == 0)
    np.testing.assert_allclose(np.linalg.norm(plat - base, axis=1), neutral.cable_length_mm, atol=1e-6)
    rb, rp = A.cable_ends(rec, "reconfigurable")
    step = P.ring_step_deg(rec.radii.robot_platform)
    ang = np.degrees(np.arctan2(rp[:, 1] - rec.pivot_platform[1], rp[:, 0] - rec.pivot_platform[0]))
    assert np.allclose((ang / step) - np.round(ang / step), 0.0, atol=1e-9)


def test_build_refuses_an_assembly_that_fails(tmp_path, monkeypatch):
    """write_build runs the assembly checks before writing: a failing one ends in a named error and
    no folder."""
    rec, parts, _ = built("default")
    bad = _with_joint(parts, lambda j: j.group.startswith("anchor posts"), lambda j: dataclasses.replace(j, length_mm=j.length_mm - 5))
    with pytest.raises(ValueError, match=r"assembly fails fastener_length"):
        B.write_build(rec, bad, tmp_path, do_slice=False, renders=False)
    assert not any(tmp_path.iterdir())


def test_an_optimised_design_reads_back_builds_and_assembles(tmp_path):
    """``design --optimize``'s manifest (other radii, holes chosen) is read back whole (recomputed from its
    inputs, the chosen holes among them), and its parts build and pass every assembly check. The manifest
    is the CLI's (``design --optimize --json`` in a fresh process, tests/_cli_support.py: the same run as
    tests/test_browser*.py compare the app's Optimise with, made once per session)."""
    import json

    from designtool.io.manifest import record_from_doc

    from _cli_support import cli

    r = cli("design", "--sex", "female", "--percentile", "50", "--optimize", "--json")
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert doc.pop("optimize")["optimum"]["passed"] and all(c["passed"] for c in doc["checks"])
    assert doc["radii_mm"] != json.loads(cli("design", "--sex", "female", "--percentile", "50", "--json").stdout)["radii_mm"]
    rec = record_from_doc(doc)
    assert rec.design_id == doc["design_id"]
    parts = B.build_part_set(rec)
    report = A.assembly_report(rec, parts)
    assert not _failed(report), _failed(report)
