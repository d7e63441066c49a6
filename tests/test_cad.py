"""Printable parts: bed fit on the written bytes, print pose, assembly overlaps, joints and holes,
strength (loads from the actuation section), setup sheet, 3MF and renders, determinism, atomic
writes, bad geometry, batch, CLI.

Builds are the expensive step: each size is built once per session and shared (``default_parts`` in
conftest.py, ``sizes`` here); the folder tests write that part set instead of building it again, and
the CLI build (a fresh process) is compared byte for byte with the in-process folder."""
import copy
import io
import json
import math
import os
import struct
import subprocess
import sys

import manifold3d as m3
import numpy as np
import pytest
import trimesh

from designtool import batch
from designtool.cad import assembly as asm, build as B, geometry as g, hardware as hw, mesh, parts as P, printers, strength
from designtool.design import DesignOptions, build_design
from designtool.mechanism import loads as _loads
from designtool.io.manifest import check_schema, record_from_doc, record_of
from designtool.patient.ankle import PatientSpec

from helpers import part_set_of

SIZES = {"male_p95": dict(sex="male", percentile=95.0), "female_p95": dict(sex="female", percentile=95.0),
         "female_p5": dict(sex="female", percentile=5.0), "h2000_left": dict(height_mm=2000.0, side="left")}


def stl_vertices(data):
    """Vertices of a binary STL, parsed here (not with trimesh): 80-byte header, count, 50 bytes a facet."""
    (n,) = struct.unpack_from("<I", data, 80)
    rec = np.frombuffer(data, dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")]), count=n, offset=84)
    return rec["v"].reshape(-1, 3).astype(float)


def assert_on_bed(data, printer, what):
    v = stl_vertices(data)
    X, Y, Z = printer.bed_mm
    gm = printer.margin_mm
    lo, hi = v.min(0), v.max(0)
    assert lo[0] >= gm - 1e-3 and lo[1] >= gm - 1e-3 and hi[0] <= X - gm + 1e-3 and hi[1] <= Y - gm + 1e-3, (what, lo, hi)
    assert abs(lo[2]) < 1e-4 and hi[2] <= Z + 1e-6, (what, lo, hi)


@pytest.fixture(scope="module")
def part_set(default_parts):
    return default_parts


@pytest.fixture(scope="module")
def built(rec, part_set, tmp_path_factory):
    """The default folder, written from the shared part set (what ``B.build(rec, root, do_slice=False)``
    writes: the CLI test below checks that byte for byte)."""
    root = tmp_path_factory.mktemp("cad")
    return B.write_build(rec, part_set, root, do_slice=False)


@pytest.fixture(scope="module")
def sizes():
    """The four sizes of the issue, each built once per session (part sets, not written; tests/helpers.py:
    three of them are among the ten builds of tests/test_assembly.py)."""
    return {k: part_set_of(kw) for k, kw in SIZES.items()}


# -- bed fit -------------------------------------------------------------------------------------
@pytest.mark.parametrize("size", sorted(SIZES))
def test_four_sizes_fit_bed_less_margin_as_written(sizes, size):
    pr = printers.get_printer()
    r, parts = sizes[size]
    for p in parts:
        assert_on_bed(p.stl, pr, p.file)
        assert p.checks["passed"], (p.file, p.checks)


def test_written_files_are_on_the_bed(built):
    pr = printers.get_printer()
    m = json.loads((built / "manifest.json").read_text())
    for q in m["parts"]:
        assert_on_bed((built / q["file"]).read_bytes(), pr, q["file"])
        assert q["checks"]["fits_bed"] and q["checks"]["bed_slack_mm"] >= 0


@pytest.mark.parametrize("size", ["default", "female_p5", "female_p95"])
def test_small_bed_180(size):
    pr = printers.get_printer("bed-180")
    r, parts = part_set_of({} if size == "default" else SIZES[size], "bed-180")  # two are ten builds (helpers.py)
    for p in parts:
        assert_on_bed(p.stl, pr, p.file)
    assert max(p.segments for p in parts) >= 3  # the rings need more pieces than on the 250 x 210 bed


def test_sensor_base_splits_unequally_on_the_180_bed(rec):
    """The meter's pads stand in three of the cables' four gaps (not 120 deg apart), so the sensor base may be
    cut into unequal sectors where no equal-sector plan fits the 180 mm bed (with the WS31C modules placed from
    the cables the default design has one, k = 5; the unequal planner is asked directly, as ``_split_plans``
    asks it after the equal plans). Each cut ray keeps 2 mm from every pad and M8 hole (point-to-ray distance
    computed here), the sectors cover the ring once, and each piece (split in 2D) lies on the bed less the margin."""
    from designtool.cad import unequal_split as US

    pr = printers.get_printer("bed-180")
    s = P.sensor_base(rec)
    xy = B._layers_xy(s.layers)
    k, cuts, joints = next(US.unequal_plans(s, pr, xy, list(s.keepouts)))
    assert isinstance(cuts, tuple) and len(cuts) == k and 2 <= k <= 8
    spans = np.diff(list(cuts) + [cuts[0] + 360.0])
    assert np.all(spans > 0) and spans.sum() == pytest.approx(360.0) and np.ptp(spans) > 1.0  # unequal
    feats = [c for c in s.cuts if c.name.startswith("module pad") or c.name.startswith("meter mount")]
    assert len(feats) == 7
    for a in cuts:
        u = np.array([math.cos(math.radians(a)), math.sin(math.radians(a))])
        for f in feats:
            p = np.asarray(f.p0, float)
            d = np.linalg.norm(p - max(0.0, float(p @ u)) * u)
            assert d - f.r >= hw.MIN_WALL_MM - 1e-9, (a, f.name, d - f.r)
    pieces = g.split_profile(s.layers, s.split_centre, k, cuts, joints, P.splice_sinks(s))
    assert len(pieces) == k
    for q in pieces:
        assert mesh.print_pose(g.to_trimesh(q), pr)[0] is not None


def test_small_bed_refuses_a_large_patient_with_the_part_named(sizes):
    r, _ = sizes["male_p95"]
    with pytest.raises(ValueError, match=r"platform_bridge: failed .*fits_bed"):
        B.build_part_set(r, "bed-180")


def test_print_pose_lies_flat_on_the_largest_face(part_set):
    """The written pose is the printing pose: of all downward faces, the largest level is on z = 0."""
    for p in part_set:
        t = trimesh.load(trimesh.util.wrap_as_stream(p.stl), file_type="stl")
        down = t.face_normals[:, 2] < -0.999
        z = np.round(t.triangles_center[down, 2], 3)
        area = {lvl: t.area_faces[down][z == lvl].sum() for lvl in np.unique(z)}
        assert max(area, key=area.get) == 0.0, (p.file, sorted(area.items(), key=lambda kv: -kv[1])[:2])


def test_bed_fit_can_fail():
    pr = printers.get_printer()
    X, Y = pr.usable_mm
    big = trimesh.creation.box([X + 1.0, 10.0, 5.0])
    big.apply_translation(-big.bounds[0])
    posed, turn = mesh.print_pose(big, pr)
    assert posed is not None and turn not in (0.0, 90.0)  # fits only turned on the diagonal
    assert mesh.bed_fit(mesh.stl_bytes(posed), pr)["fits_bed"]
    huge = trimesh.creation.box([300.0, 300.0, 5.0])
    assert mesh.print_pose(huge, pr) == (None, None)
    edge = trimesh.creation.box([20.0, 20.0, 5.0])
    edge.apply_translation([12.0, 100.0, 2.5])  # x from 2 mm: inside the bed, inside the margin
    fit = mesh.bed_fit(mesh.stl_bytes(edge), pr)
    assert not fit["fits_bed"] and abs(fit["bed_slack_mm"] - (2.0 - pr.margin_mm)) < 1e-3


@pytest.mark.parametrize("printer", ["prusa-mk3s", "bed-180"])
def test_split_precheck_rejects_only_splits_that_miss_the_bed(rec, printer):
    """The cheap pre-check of a split count (before any boolean) is only a shortcut: whenever it
    rejects k sectors, building them shows a sector that fits no turn on the bed less the margin;
    and it does reject some (the shank and sensor base rings in two)."""
    pr = printers.get_printer(printer)
    rejected = 0
    for s in (b(rec) for b in P.BUILDERS):
        if s.split_centre is None:
            continue
        m = g.to_trimesh(s.solid if s.marks is None else s.solid - s.marks.solid())
        r_in, r_out = s.ring
        for k in (2, 3, 4):
            plan = g.split_plan(s.split_centre, k, list(s.cuts), s.joint, r_in, r_out, s.start_candidates, s.through_ok)
            if plan is None or not B._sector_too_big(np.asarray(m.vertices[:, :2]), s.split_centre, k, plan[0], plan[1],
                                                     pr, r_in, r_out):
                continue
            pieces = g.split_sectors(s.solid, s.split_centre, k, *plan)
            assert any(mesh.print_pose(g.to_trimesh(q), pr)[0] is None for q in pieces), (s.name, k)
            rejected += 1
    assert rejected >= 2


def test_printer_profiles_and_file(tmp_path):
    assert printers.get_printer("prusa-mk4").bed_mm == (250.0, 210.0, 220.0)
    f = tmp_path / "p.json"
    f.write_text(json.dumps({"base": "bed-220", "margin_mm": 5, "material": {"price_per_kg": 30}}))
    p = printers.get_printer(str(f))
    assert p.bed_mm == (220.0, 220.0, 250.0) and p.margin_mm == 5 and p.material.price_per_kg == 30 and p.name == "p"
    f.write_text(json.dumps({"margin_mm": 80}))
    with pytest.raises(ValueError, match="printer.margin_mm"):
        printers.get_printer(str(f))
    with pytest.raises(ValueError, match="neither a preset"):
        printers.get_printer("no-such-printer")


# -- assembly ------------------------------------------------------------------------------------
def _manifold(t):
    return m3.Manifold(m3.Mesh(np.asarray(t.vertices, np.float32), np.asarray(t.faces, np.uint32)))


DECLARED_CONTACTS = set()  # (instance, instance) pairs allowed to overlap (fastener contacts): none needed


@pytest.mark.parametrize("config", B.ASSEMBLIES)
def test_assembly_has_no_overlap(part_set, config):
    meshes = B.assembly_meshes(part_set, config)
    assert len(meshes) >= 14
    solids = [(n, _manifold(m), m.bounds) for n, m in meshes]
    bad = []
    for i in range(len(solids)):
        for j in range(i + 1, len(solids)):
            (na, a, ba), (nb, b, bb) = solids[i], solids[j]
            if np.any(ba[1] < bb[0]) or np.any(bb[1] < ba[0]):
                continue
            v = (a ^ b).volume()
            if v > 1.0 and (na, nb) not in DECLARED_CONTACTS:
                bad.append(f"{na} x {nb}: {v:.1f} mm3")
    assert not bad, bad


def test_assembly_can_see_an_overlap(part_set):
    """The overlap test fails on a stack put back the old way (slider inside the bridge)."""
    meshes = dict(B.assembly_meshes(part_set, "fixed"))
    slider = next(m for n, m in meshes.items() if n.startswith("platform_slider")).copy()
    bridge = next(m for n, m in meshes.items() if n.startswith("platform_bridge"))
    slider.apply_translation([0, 0, -5.0])
    assert (_manifold(slider) ^ _manifold(bridge)).volume() > 100.0


def test_sole_plates_on_the_sole_plane_above_the_stack(rec, part_set):
    pz = rec.platform_z_mm
    meshes = dict(B.assembly_meshes(part_set, "fixed"))
    fore = next(m for n, m in meshes.items() if n.startswith("sole_plate_fore"))
    heel = next(m for n, m in meshes.items() if n.startswith("sole_plate_heel"))
    assert abs(fore.bounds[1][2] - pz) < 1e-6 and abs(heel.bounds[0][2] - (pz - hw.SOLE_T)) < 1e-6
    for n, m in meshes.items():
        if n.startswith(("platform_ring", "platform_bridge", "platform_slider")):
            assert m.bounds[1][2] <= pz - hw.SOLE_T + 1e-6, n


@pytest.mark.parametrize("config", B.ASSEMBLIES)
def test_posts_put_the_cable_exit_at_the_anchor(rec, part_set, config):
    """The vertices of each post's cable hole on its top face are centred on the anchor point: the
    design's anchor (fixed ring) or the hole the setup sheet names (reconfigurable ring)."""
    posts = [m for n, m in B.assembly_meshes(part_set, config) if n.startswith("anchor_post")]
    assert len(posts) == 4
    r = rec.radii.robot_platform
    step = P.ring_step_deg(r)
    for a in rec.anchors:
        if config == "fixed":
            want = np.asarray(a.platform, float)
        else:
            ang = math.radians(round(a.platform_angle_about_pivot_deg / step) * step)
            want = np.array([rec.pivot_platform[0] + r * math.cos(ang), rec.pivot_platform[1] + r * math.sin(ang),
                             rec.platform_z_mm])
        found = []
        for m in posts:
            v = m.vertices
            ring = v[(np.abs(v[:, 2] - want[2]) < 1e-4) & (np.linalg.norm(v[:, :2] - want[:2], axis=1) < P.post_mouth_d(rec) / 2 + 0.5)]
            if len(ring) >= 8:
                found.append(ring[:, :2].mean(0))
        assert len(found) == 1, (a.cable, len(found))
        assert np.linalg.norm(found[0] - want[:2]) < 0.05


# -- joints and holes ----------------------------------------------------------------------------
CABLE_WORDS = ("hole", "Bowden guide", "marker", "wire exit")  # cable holes (not the posts' bolt holes)


def _ray_distance(p, centre, ang_deg):
    d = np.array([math.cos(math.radians(ang_deg)), math.sin(math.radians(ang_deg))])
    q = np.asarray(p, float) - centre
    t = max(0.0, float(q @ d))
    return float(np.linalg.norm(q - t * d))


def _check_splices(r, parts):
    specs = {s.name: s for s in (b(r) for b in P.BUILDERS)}
    seen = 0
    for p in parts:
        if p.segment != 0:
            continue
        s = specs[p.name]
        start, k = p.checks["split_start_deg"], p.segments
        c = np.asarray(s.split_centre, float)
        cables = [x for x in s.cuts if any(w in x.name for w in CABLE_WORDS) and not x.name.startswith(("position", "scale"))]
        bolts = [x for x in s.cuts if "bolt" in x.name]
        for j in range(k):
            a = start + 360.0 * j / k
            holes = g.splice_holes(s.split_centre, a, s.joint)
            d = np.array([math.cos(math.radians(a)), math.sin(math.radians(a))])
            side = [np.sign(d[0] * (h.p0[1] - c[1]) - d[1] * (h.p0[0] - c[0])) for h in holes]
            assert side.count(1.0) >= 2 and side.count(-1.0) >= 2, (p.name, a)
            for x in cables:
                wall_cut = _ray_distance(x.p0, c, a) - x.r
                assert wall_cut >= 2 * hw.MIN_WALL_MM - 1e-6, (p.name, x.name, a, wall_cut)
                for h in holes:
                    wall = float(np.linalg.norm(np.asarray(x.p0) - h.p0)) - x.r - h.r
                    assert wall >= 2 * hw.MIN_WALL_MM - 1e-6, (p.name, x.name, h.name, wall)
            for x in bolts:  # no cut through a bolt hole that is used (posts, eyelets, bridge)
                assert _ray_distance(x.p0, c, a) - x.r >= hw.MIN_WALL_MM - 1e-6, (p.name, x.name, a)
            seen += 1
    return seen


@pytest.mark.parametrize("size", sorted(SIZES))
def test_splices_have_two_bolts_a_side_and_clear_cable_holes(sizes, size):
    r, parts = sizes[size]
    assert _check_splices(r, parts) >= 6


def test_setup_sheet_holes_are_in_the_rings_and_clear(rec, sizes):
    """Every hole the setup sheet sends a cable to (nearest hole on each reconfigurable ring, every
    size) is a cable hole of the ring keeping 2 walls to any split (checked by the split plan)."""
    for r in [rec] + [r for r, _ in sizes.values()]:
        for ring, builder in (("platform", P.reconfigurable_platform_ring), ("base", P.reconfigurable_base_ring)):
            s = builder(r)
            names = {x.name: x for x in s.cuts}
            rad = P.ring_radius(r, ring)
            step = P.ring_step_deg(rad)
            for a in r.anchors:
                ang = a.platform_angle_about_pivot_deg if ring == "platform" else a.base_angle_about_pivot_deg
                hole, _ = P.nearest_position(ang, step)
                x = names[f"cable {a.cable} hole"]
                assert np.allclose(x.p0, (rad * math.cos(math.radians(hole)), rad * math.sin(math.radians(hole))))
                assert x.keep_mm == 2 * hw.MIN_WALL_MM and x.name not in s.through_ok


def test_segment_distance_to_a_point_by_brute_force():
    """The split planner's distances: a segment to a point (a hole) against dense sampling."""
    from designtool.core.geometry import segment_distance

    rng = np.random.default_rng(3)
    for _ in range(200):
        p0, p1, q = rng.normal(size=(3, 3))
        s = np.linspace(0.0, 1.0, 4001)[:, None]
        bf = np.min(np.linalg.norm(p0 + s * (p1 - p0) - q, axis=1))
        assert abs(segment_distance(p0, p1, q, q) - bf) < 1e-5


def test_clearance_holes_and_fastener_table():
    # ISO 273 medium series; ISO 4762 heads; ISO 4032 nuts (values from the standards' tables)
    assert (hw.M3.clearance_d, hw.M4.clearance_d, hw.M8.clearance_d) == (3.4, 4.5, 9.0)
    assert (hw.M4.head_d, hw.M4.head_h, hw.M8.head_d, hw.M8.head_h) == (7.0, 4.0, 13.0, 8.0)
    assert (hw.M4.nut_s, hw.M8.nut_s, hw.M8.nut_m) == (7.0, 13.0, 6.8)
    # a nut trap takes the nut across its corners: e = s / cos 30 within the ISO e(min)..s/cos30 band
    assert hw.M8.nut_trap_s / math.cos(math.radians(30)) > hw.M8.nut_e


def test_splice_bar_has_nut_traps():
    bar = g.splice_bar(P.RING_JOINT(100.0, 12.0), 100.0)
    plain = g.prism(m3.CrossSection.batch_hull([m3.CrossSection.circle(hw.M4.nut_s / 2 + 4.0, 32).translate(list(h.p0))
                                                for h in g.splice_holes((0, 0), 0.0, P.RING_JOINT(100.0, 12.0))]), hw.PLATE_T)
    removed = plain.volume() - bar.volume()
    hexa = 3 * math.sqrt(3) / 2 * (hw.M4.nut_trap_s / math.sqrt(3)) ** 2 * (hw.M4.nut_m + hw.FIT_MM)
    holes = math.pi * (hw.M4.clearance_d / 2) ** 2 * (hw.PLATE_T - hw.M4.nut_m - hw.FIT_MM)
    assert abs(removed - 4 * (hexa + holes)) / removed < 0.03


# -- strength ------------------------------------------------------------------------------------
def test_skin_section_against_numerical_integration():
    pr = printers.get_printer()
    b, h = 19.0, 30.0
    I, c = strength.skin_section(b, h, pr)
    n = 2000
    y = (np.arange(n) + 0.5) / n * h - h / 2
    x = (np.arange(n // 4) + 0.5) / (n // 4) * b - b / 2
    X, Y = np.meshgrid(x, y)
    s = min(pr.top_layers, pr.bottom_layers) * pr.layer_mm
    core = (np.abs(X) < b / 2 - pr.wall_mm) & (np.abs(Y) < h / 2 - s)
    w = np.where(core, pr.infill, 1.0)
    I_num = float(np.sum(w * Y ** 2) * (b / X.shape[1]) * (h / n))
    assert abs(I - I_num) / I_num < 2e-3 and c == h / 2


def test_bridge_stress_from_the_anchors(doc, rec):
    pr = printers.get_printer()
    loads = strength.Loads()
    res = strength.bridge(rec, pr, loads)
    u = [(np.asarray(a["base"]) - np.asarray(a["platform"])) for a in doc["anchors"]]
    P_n = sum(t * abs(v[2]) / np.linalg.norm(v) for t, v in zip(loads.cable_tension_n, u)) + loads.foot_load_n
    M = P_n * 2 * doc["radii_mm"]["robot_platform"] / 4
    I, c = strength.skin_section(P.bridge_width(rec) - hw.M8.clearance_d, P.bridge_height(rec), pr)
    assert abs(res.stress_mpa - M * c / I) < 1e-6 * res.stress_mpa


def test_strength_check_named_and_can_fail(rec):
    pr = printers.get_printer()
    # explicit loads, independent of the default therapy envelope: the CABLEankle paper's 90 N on every
    # cable (its Figure 7) passes, 400 N fails (docs/parts.md gives 2.22 for the 90 N case)
    ok = strength.strength_check(strength.evaluate(rec, pr, strength.Loads(cable_tension_n=(90.0,) * 4)))
    assert ok["name"] == "strength_safety_factor" and ok["passed"] and ok["value"] >= 2.0
    heavy = strength.strength_check(strength.evaluate(rec, pr, strength.Loads(cable_tension_n=(400.0,) * 4)))
    assert not heavy["passed"] and heavy["value"] < 2.0
    weak = printers.from_mapping({"infill": 0.1, "perimeters": 1, "material": {"yield_mpa": 8.0}})
    assert not strength.strength_check(strength.evaluate(rec, weak))["passed"]
    with pytest.raises(ValueError, match="loads.cable_tension_n"):
        strength.evaluate(rec, pr, strength.Loads(cable_tension_n=(-1.0, 1, 1, 1)))


def test_strength_loads_from_the_actuation_section(doc, rec):
    """Cable tensions of the strength check: the manifest's actuation peaks (read from the JSON here),
    an explicit input over them, t_max for a null peak, the 90 N default without the section."""
    act = doc["actuation"]
    want = tuple(c["peak_tension_n"] for c in sorted(act["cables"], key=lambda c: c["cable"]))
    L = strength.Loads.for_record(rec)
    assert L.cable_tension_n == want and L.foot_load_n == 50.0 and L.source.startswith("actuation")
    o = strength.Loads.for_record(rec, (10.0, 20.0, 30.0, 40.0), 70.0)
    assert o.cable_tension_n == (10.0, 20.0, 30.0, 40.0) and o.foot_load_n == 70.0 and o.source.startswith("input")
    assert strength.Loads.for_record(rec, foot_load_n=70.0).cable_tension_n == want
    unheld = copy.deepcopy(doc)
    unheld["actuation"]["cables"][1]["peak_tension_n"] = None
    u = strength.Loads.for_record(record_from_doc(unheld))
    assert u.cable_tension_n == (want[0], act["settings"]["t_max_n"], want[2], want[3]) and "cables 2 not held" in u.source
    old = copy.deepcopy(doc)
    del old["actuation"]
    assert strength.Loads.for_record(record_from_doc(old)) == strength.Loads()
    # the check and the build use them (and the hash tells other loads apart)
    pr = printers.get_printer()
    got = strength.bridge(rec, pr, L)
    assert got.stress_mpa == strength.evaluate(rec, pr)[0].stress_mpa != strength.bridge(rec, pr, strength.Loads()).stress_mpa
    assert B.inputs_hash(rec, pr) == B.inputs_hash(rec, pr, loads=L) != B.inputs_hash(rec, pr, loads=strength.Loads())


@pytest.mark.parametrize("height_mm", [B.BUILD_HEIGHT_RANGE_MM[0], 2000.0, B.BUILD_HEIGHT_RANGE_MM[1]])
def test_strength_holds_over_the_height_range(height_mm):
    """The bridge and ring sections grow with the span: the check passes at both ends of the range, under
    the issue-12 acceptance box 5 / 3 N*m (the cited default 10 / 4 N*m overloads the published ring:
    docs/loads.md, "What the cited envelope costs")."""
    opts = DesignOptions(load_case=_loads.LoadCase((5.0, 3.0)))
    r = record_of(build_design(PatientSpec(height_mm=height_mm), opts))
    assert strength.strength_check(strength.evaluate(r, printers.get_printer()))["passed"]


# -- folder, sheet, BOM --------------------------------------------------------------------------
def test_manifest_sheet_bom_and_plates(rec, built):
    m = json.loads((built / "manifest.json").read_text())
    check_schema(m)
    b = m["build"]
    ck = b["checks"][0]
    worst = min(r["safety_factor"] for r in b["strength"])
    assert ck["name"] == "strength_safety_factor" and ck["passed"] == (worst >= ck["limit"] == 2.0)
    assert math.isclose(ck["value"], worst, abs_tol=1e-3)
    assert {r["part"] for r in b["strength"]} >= {"platform_bridge", "platform_ring", "anchor_post", "platform_slider"}
    assert b["loads"]["cable_tension_n"] == [c["peak_tension_n"] for c in m["actuation"]["cables"]]
    assert b["plates"] == len(list((built / "plates").glob("plate_*.3mf"))) >= 2
    sheet = (built / "setup_sheet.md").read_text()
    for head in ("## Settings", "## Bill of materials", "## Print totals", "## Assembly steps"):
        assert head in sheet
    items = {r["item"]: r for r in b["bom"]}
    m4 = sum(r["quantity"] for k, r in items.items() if " M4 x " in k)
    splices = sum(q["segments"] for q in m["parts"] if q["segment"] == 1)  # one joint per segment of each split ring
    assert m4 >= 4 * splices + 2 * 4 + 2  # 4 per splice, 2 per post, the bridge
    assert items["ISO 4032 hex nut M4"]["quantity"] == m4
    peak_nm = max(c["motor_torque_peak_nm"] for c in m["actuation"]["cables"])
    motor = next(v for k, v in items.items() if k.startswith("motor "))
    assert f"at least {peak_nm:.2f} N m peak" in motor["note"]
    (sx, sy), _ = P.slider_setting_mm(rec)
    assert sx % hw.SLIDER_SCALE_MM == 0 and f"**{sx:+.0f}**" in sheet
    lo, hi = P.sole_geometry(rec).foot_range_mm
    assert lo < rec.foot.foot_length_mm < hi
    fl, _ = P.foot_length_setting(rec)
    assert f"**{fl:.0f}**" in sheet and lo <= fl <= hi


def test_every_part_passes_and_reloads(built):
    m = json.loads((built / "manifest.json").read_text())
    names = {p["name"] for p in m["parts"]}
    for required in ("platform_ring", "platform_bridge", "platform_slider", "sole_plate_heel", "sole_plate_fore", "anchor_post",
                     "shank_base", "sensor_base", "sensor_platform_a", "sensor_module", "reconfigurable_platform_ring",
                     "reconfigurable_base_ring", "base_eyelet"):
        assert required in names
    pr = printers.get_printer()
    for p in m["parts"]:
        assert p["checks"]["passed"], p
        t = trimesh.load(built / p["file"], force="mesh")
        assert t.is_watertight and t.is_winding_consistent and t.body_count == 1
        assert np.isclose(t.volume, p["volume_mm3"], rtol=1e-6)
        assert abs(p["mass_g"] - p["volume_mm3"] / 1000 * pr.material.density_g_cm3) < 1e-3
        assert p["checks"]["min_wall_mm"] is None or p["checks"]["min_wall_mm"] >= hw.MIN_WALL_MM - 1e-3


def _files(folder):
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def test_atomic(rec, part_set, tmp_path, monkeypatch):
    """A write that fails half way (after the STL files and plates) leaves nothing behind."""
    def boom(*args, **kwargs):
        raise RuntimeError("disk full")
    monkeypatch.setattr(B.export, "render_png", boom)
    with pytest.raises(RuntimeError):
        B.write_build(rec, part_set, tmp_path / "c", do_slice=False)
    assert not (tmp_path / "c").exists()  # nothing behind, not even the empty folder (issue 31, 15)


def test_without_renders(rec, part_set, built, tmp_path):
    """``renders=False`` (``--no-renders``): the same files less the PNGs, a sheet without the
    renders section; the inputs hash tells the two folders apart (and only then differs)."""
    f = B.write_build(rec, part_set, tmp_path, do_slice=False, renders=False)
    a, b = _files(built), _files(f)
    assert sorted(b) == sorted(k for k in a if not k.endswith(".png")) and any(k.endswith(".png") for k in a)
    for k in b:
        if k not in ("manifest.json", "setup_sheet.md", "setup_sheet.html", "setup_sheet.pdf"):  # the sheet's renders
            assert a[k] == b[k], k
    assert "## Renders" in a["setup_sheet.md"].decode() and "## Renders" not in b["setup_sheet.md"].decode()
    m = json.loads(b["manifest.json"])
    assert m["build"]["renders"] is False and "renders" not in json.loads(a["manifest.json"])["build"]
    pr = printers.get_printer()
    assert m["build"]["inputs_hash"] == B.inputs_hash(rec, pr, renders=False) != B.inputs_hash(rec, pr)
    assert B.is_up_to_date(rec, tmp_path, renders=False) and not B.is_up_to_date(rec, tmp_path)


def test_3mf_files_read_back(part_set, built):
    """assembly.3mf (written directly, no trimesh scene) reads back with trimesh as the assembly
    meshes and the hardware of every joint, titled as a view; each plate holds pieces on the bed less the margin."""
    want = B.assembly_meshes(part_set, "fixed") + B.hardware_meshes(part_set, "fixed")
    got = trimesh.load(built / "assembly.3mf", force="scene")
    assert len(got.geometry) == len(want)
    v = sum(m.volume for _, m in want)
    assert abs(sum(m.volume for m in got.geometry.values()) - v) < 1e-6 * v  # coordinates to 0.1 um
    import zipfile

    model = zipfile.ZipFile(built / "assembly.3mf").read("3D/3dmodel.model").decode()
    assert '<metadata name="Title">assembly view' in model and "NOT a print plate" in model
    pr = printers.get_printer()
    pieces = 0
    for f in sorted((built / "plates").glob("plate_*.3mf")):
        scene = trimesh.load(f, force="scene")
        lo, hi = scene.bounds
        assert lo[0] >= pr.margin_mm - 1e-3 and hi[0] <= pr.bed_mm[0] - pr.margin_mm + 1e-3, f.name
        assert lo[1] >= pr.margin_mm - 1e-3 and hi[1] <= pr.bed_mm[1] - pr.margin_mm + 1e-3, f.name
        pieces += len(scene.geometry)
    assert pieces == sum(p.quantity for p in part_set)


def test_render_is_a_zbuffer_view(built):
    """The PNG renders (numpy z-buffer + Pillow): the assembly and one render per part, non-empty,
    the nearer of two overlapping boxes drawn in front."""
    from PIL import Image

    from designtool.cad import export

    m = json.loads((built / "manifest.json").read_text())
    for name in {q["name"] for q in m["parts"]} | {"assembly"}:
        img = np.asarray(Image.open(built / f"render_{name}.png").convert("RGB"))
        assert (img < 250).any(axis=2).mean() > 0.02, name
    near = trimesh.creation.box([10.0, 10.0, 10.0])
    far = trimesh.creation.box([30.0, 30.0, 1.0])
    far.apply_translation([0, 0, -20.0])  # below: seen from above only where the small box does not hide it
    png = export.render_png([far, near], "t", elev=89.0, azim=0.0)
    assert png == export.render_png([far, near], "t", elev=89.0, azim=0.0)  # deterministic bytes
    img = np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)
    title_px = 22
    c = img[title_px + (img.shape[0] - title_px) // 2, img.shape[1] // 2]
    assert c[0] > c[2] + 50, c  # tab10 orange (the near box, index 1) in the middle, not the blue far plate
    assert ((img[..., 2] > img[..., 0] + 50)).mean() > 0.05  # the plate around it (blue) is drawn too


def test_palette_renders_have_the_pixels_of_rgb_renders(part_set, monkeypatch):
    """A render with at most 256 colours is written as a palette PNG: decoded, pixel for pixel the
    RGB render of the same view (forced with PALETTE_MAX = 0), in fewer bytes; the assembly too."""
    from PIL import Image

    from designtool.cad import export

    views = [([p.print_mesh], p.name, export.PART_RENDER_SIZE_PX) for p in part_set[:3]]
    views.append(([m for _, m in B.assembly_meshes(part_set)], "assembly", export.RENDER_SIZE_PX))
    pal = [export.render_png(ms, t, size=sz) for ms, t, sz in views]
    monkeypatch.setattr(export, "PALETTE_MAX", 0)
    rgb = [export.render_png(ms, t, size=sz) for ms, t, sz in views]
    modes = []
    for a, b in zip(pal, rgb):
        ia, ib = Image.open(io.BytesIO(a)), Image.open(io.BytesIO(b))
        modes.append(ia.mode)
        assert ib.mode == "RGB"
        assert np.array_equal(np.asarray(ia.convert("RGB")), np.asarray(ib))
        if ia.mode == "P":
            assert len(a) < len(b)
    assert modes[0] == "P"  # a part's view has few colours


def test_impossible_geometry_lists_every_violation(doc):
    bad = copy.deepcopy(doc)
    for a in bad["anchors"]:
        a["platform"] = list(bad["anchors"][0]["platform"])
        a["platform_angle_about_pivot_deg"] = bad["anchors"][0]["platform_angle_about_pivot_deg"]
    with pytest.raises(ValueError) as e:
        B.build_part_set(record_from_doc(bad))
    msg = str(e.value)
    assert "platform_ring" in msg and "overlap" in msg and msg.count("overlap") >= 3
    with pytest.raises(ValueError, match="bed.X"):
        mesh.bed_size((5, 210, 210))


def test_height_range_is_what_the_build_serves():
    lo, hi = B.BUILD_HEIGHT_RANGE_MM
    with pytest.raises(ValueError, match=rf"height_mm \(printed parts\).*\[{lo:.0f}, {hi:.0f}\]"):
        B.build_part_set(record_of(build_design(PatientSpec(height_mm=lo - 1.0))))
    rec = record_of(build_design(PatientSpec(height_mm=lo)))
    parts = B.build_part_set(rec)
    assert all(p.checks["passed"] for p in parts)
    assert not asm.assembly_report(rec, parts).failed  # both ring sets assemble at the range's end too


def test_batch_skips_and_reports(tmp_path):
    rows = batch.population_rows(percentiles=(50.0,), sides=("right",))[:1]  # one row: tests/test_batch.py has more
    r1 = batch.run_batch(rows, tmp_path, progress=False)
    assert all(r["status"] == "built" for r in r1)
    r2 = batch.run_batch(rows, tmp_path, progress=False)
    assert all(r["status"] == "up to date" for r in r2)


def test_build_cli_progress_umask_bad_input_and_bytes(built, tmp_path):
    env = dict(os.environ)
    r = subprocess.run([sys.executable, "-m", "designtool.cli", "build", "--bed", "10", "210", "210", "--out", str(tmp_path)],
                       capture_output=True, text=True, env=env)
    assert r.returncode == 2 and "bed.X" in r.stderr and not any(tmp_path.iterdir())
    r = subprocess.run([sys.executable, "-m", "designtool.cli", "build", "--printer", "nope", "--out", str(tmp_path)],
                       capture_output=True, text=True, env=env)
    assert r.returncode == 2 and "printer" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    r = subprocess.run([sys.executable, "-m", "designtool.cli", "build", "--no-slice", "--out", str(tmp_path)],
                       capture_output=True, text=True, env=env, preexec_fn=lambda: os.umask(0o022))
    assert r.returncode in (0, 1), r.stderr
    assert "parts" in r.stderr  # the tqdm bar
    folder = next(p for p in tmp_path.iterdir() if p.is_dir())
    checks = json.loads((folder / "manifest.json").read_text())["build"]["checks"]
    assert r.returncode == (0 if all(c["passed"] for c in checks) else 1)
    assert folder.stat().st_mode & 0o777 == 0o755 and (folder / "plates").stat().st_mode & 0o777 == 0o755
    # a fresh process builds the same bytes as the in-process part set written by write_build (deterministic)
    a, b = _files(built), _files(folder)
    assert sorted(a) == sorted(b)
    for name in a:
        assert a[name] == b[name], name


def test_mesh_checks_can_fail():
    thin = trimesh.creation.box([40.0, 30.0, 1.0])
    c = mesh.check_mesh(thin)
    assert not c["min_wall_ok"] and abs(c["min_wall_mm"] - 1.0) < 1e-6 and not c["passed"]
    two = trimesh.util.concatenate([trimesh.creation.box([10.0, 10, 10]), trimesh.creation.box([10.0, 10, 10]).apply_translation([30, 0, 0])])
    c = mesh.check_mesh(two)
    assert c["bodies"] == 2 and not c["one_body"]


def test_wall_rays_measure_slivers_not_corners(monkeypatch):
    """The wall check's rays (every face sampled here): a 1 mm slab and a 5 deg sliver (at most 1.3 mm
    thick) are thin; a block whose 24-gon hole is cut in half by a plane through its axis at 5 deg
    (as a ring split through an unused hole is) has no wall under 6 mm, yet a facet of the half hole,
    whose normal leans past the cut plane, sends a ray that grazes out through the cut face: counted
    as a wall (the rule before the exit-facing test, WALL_FACING_COS = -1) it reads a false thin wall."""
    slab, slab_s = g.mesh_and_solid(g.box([0, 0, 0], [40, 30, 1]))
    assert abs(mesh.min_wall_mm(slab, samples=10**6, solid=slab_s) - 1.0) < 1e-6
    tip = 15.0 * math.tan(math.radians(5.0))
    wm, ws = g.mesh_and_solid(g.prism(m3.CrossSection([[(0.0, 0.0), (15.0, 0.0), (15.0, tip)]]), 10.0))
    assert mesh.min_wall_mm(wm, samples=10**6, solid=ws) < tip  # measured across the sliver
    block = g.box([-20, -20, 0], [20, 20, 10]) - g.cylinder(3.0, 12.0, (0.0, 0.0), -1.0)
    half = block ^ g.prism(m3.CrossSection([[(-60.0, -60.0), (60.0, -60.0), (60.0, 0.0), (-60.0, 0.0)]]).rotate(5.0), 12.0, -1.0)
    hm, hs = g.mesh_and_solid(half)
    assert mesh.min_wall_mm(hm, samples=10**6, solid=hs) >= 10.0 - 3.0 - 1.0  # rim to the sides, 10 mm height
    monkeypatch.setattr(mesh, "WALL_FACING_COS", -1.0)
    assert mesh.min_wall_mm(hm, samples=10**6, solid=hs) < hw.MIN_WALL_MM  # the grazing ray, counted


def test_post_notches_leave_no_sliver_between_them():
    # at H = 1539.1 mm (right) two notches of one post came 0.3 mm apart: the wall check refused the patient
    from designtool.cad.build import build_part_set
    from designtool.design import build_design
    from designtool.io.manifest import design_to_doc, record_from_doc
    from designtool.patient.ankle import PatientSpec

    rec_1539 = record_from_doc(design_to_doc(build_design(PatientSpec(height_mm=1500.0 + 450.0 * 2 / 23, side="right"))))
    names = {p.name for p in build_part_set(rec_1539)}
    assert {"sole_plate_heel", "sole_plate_fore"} <= names


def test_read_back_is_what_trimesh_loads(part_set):
    """The build reads each written STL once (``mesh.load_stl``, kept as ``print_mesh``): array for
    array what trimesh's generic loader gives for the same bytes (independent path: scene, then mesh)."""
    for p in part_set[:6]:
        ref = trimesh.load(io.BytesIO(p.stl), file_type="stl", force="mesh")
        got = p.print_mesh
        assert got is p.print_mesh  # read once
        for attr in ("vertices", "faces", "face_normals"):
            assert getattr(got, attr).dtype == getattr(ref, attr).dtype, (p.file, attr)
            assert np.array_equal(getattr(got, attr), getattr(ref, attr)), (p.file, attr)
        assert got.volume == ref.volume and np.array_equal(got.bounds, ref.bounds)
        assert np.array_equal(stl_vertices(p.stl).reshape(-1, 3, 3), got.triangles.astype(np.float32))


def test_notches_united_in_2d_are_the_3d_union(rec):
    """The sole plates' notch cuts are united in 2D and extruded once (docs/batch.md): the same solid
    as manifold3d's 3D union of every notch prism and pair hull (the way it was built before)."""
    sg = P.sole_geometry(rec)
    notches = P.foot._post_notches(rec, np.array([-sg.xc, 0.0]), stretch_x=sg.travel / 2, plate_len=sg.Lf)  # the fore plate's
    h = hw.SOLE_T + hw.HEEL_WALL_H
    one = P.foot._notch_solid(notches, h)
    prisms = [n.solid(-1.0, h + 2.0) for n in notches]
    W = g._walls(list(notches), list(notches))
    pairs = list(zip(*np.nonzero(np.triu((W > 0) & (W < hw.MIN_WALL_MM), 1))))
    for i, j in pairs:
        a, b = notches[i], notches[j]
        prisms.append(g.prism(m3.CrossSection.batch_hull([g.stadium_2d(a.p0, a.p1, a.r), g.stadium_2d(b.p0, b.p1, b.r)]),
                              h + 2.0, -1.0))
    ref = m3.Manifold.batch_boolean(prisms, m3.OpType.Add)
    assert len(notches) > 10 and pairs  # hulls of close pairs included
    assert abs(one.volume() - ref.volume()) < 1e-9 * ref.volume()
    assert (one - ref).volume() < 1e-9 * ref.volume() and (ref - one).volume() < 1e-9 * ref.volume()  # coordinate rounding only
    assert np.allclose(one.bounding_box(), ref.bounding_box(), atol=1e-9)


@pytest.mark.parametrize("builder", ["platform_ring", "sensor_base", "shank_base", "reconfigurable_base_ring",
                                     "reconfigurable_platform_ring"])
def test_sectors_cut_in_2d_are_the_3d_sectors(rec, builder):
    """A prism part (``PartSpec.profile``) is split in 2D (docs/batch.md): each sector, plain and
    engraved, is the same solid as manifold3d's 3D intersection of the whole part (engraved) with the
    sector's wedge prism, the way it was cut before."""
    s = getattr(P, builder)(rec)
    assert s.profile is not None
    stack = m3.Manifold.batch_boolean([g.prism(cs, h, z0) for cs, z0, h in s.layers], m3.OpType.Add)
    assert abs(stack.volume() - s.solid.volume()) < 1e-7 * s.solid.volume()  # the layers are the solid
    assert (stack - s.solid).volume() < 1e-7 * s.solid.volume() and (s.solid - stack).volume() < 1e-7 * s.solid.volume()
    r_in, r_out = s.ring
    for k in (3, 4, 2):  # the first count with a plan (the shank base has none in 3)
        plan = g.split_plan(s.split_centre, k, list(s.cuts), s.joint, r_in, r_out, s.start_candidates, s.through_ok)
        if plan is not None:
            break
    start, joints = plan
    got = B._pieces(s, k, start, joints)
    solid = s.solid
    for li, kind, size in P.splice_sinks(s):  # pockets at the splice holes (sunk heads, nut traps), cut here in 3D
        _, z0, h = s.layers[li]
        for c in joints:
            a = math.degrees(math.atan2(c.p0[1] - s.split_centre[1], c.p0[0] - s.split_centre[0]))
            solid = solid - (g.cylinder(size / 2, h, c.p0, z0) if kind == "circle" else g.hex_prism(c.p0, size, h, z0, a))
    engraved = solid if s.marks is None else solid - s.marks.solid()
    ref_marked = g.split_sectors(engraved, s.split_centre, k, start, joints)
    ref_plain = g.split_sectors(solid, s.split_centre, k, start, joints)
    assert len(got) == k
    for (mk, pl), rm, rp in zip(got, ref_marked, ref_plain):
        for a, b in ((mk, rm), (pl, rp)):
            v = b.volume()
            assert v > 0 and abs(a.volume() - v) < 1e-7 * v
            assert (a - b).volume() < 1e-7 * v and (b - a).volume() < 1e-7 * v
            assert np.allclose(a.bounding_box(), b.bounding_box(), atol=1e-6)
    if s.marks is not None:  # the grooves are in the pieces: less material than the plain sectors
        assert sum(p.volume() - m.volume() for m, p in got) > 1.0


def test_blas_runs_on_one_thread_when_designtool_loads_numpy():
    """designtool imported before numpy: OpenBLAS starts no pool thread (the process has one thread after
    numpy's import); numpy imported first: its pool is the default (a thread more, on two CPUs); a value the
    user set is kept (issue 32: the pool only spins on our small matrices)."""
    if not hasattr(os, "sched_getaffinity") or len(os.sched_getaffinity(0)) < 2 or not os.path.isdir("/proc/self/task"):
        pytest.skip("needs two CPUs and /proc/self/task")
    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_NUM_THREADS"}
    code = "{}; import os; print(len(os.listdir('/proc/self/task')), os.environ.get('OPENBLAS_NUM_THREADS'))"
    got = {}
    for first, extra in (("import designtool, numpy", {}), ("import numpy, designtool", {}),
                         ("import designtool, numpy", {"OPENBLAS_NUM_THREADS": "2"})):
        r = subprocess.run([sys.executable, "-c", code.format(first)], capture_output=True, text=True, env={**env, **extra},
                           timeout=120)
        assert r.returncode == 0, r.stderr
        got[(first, bool(extra))] = r.stdout.split()
    assert got[("import designtool, numpy", False)] == ["1", "1"]
    threads, var = got[("import numpy, designtool", False)]
    assert int(threads) >= 2 and var == "None"
    threads, var = got[("import designtool, numpy", True)]
    assert int(threads) >= 2 and var == "2"


def test_booleans_run_on_one_thread_and_the_mask_is_restored():
    """manifold3d's pool is sized to one thread when designtool's geometry is first imported, also
    from a thread that is not the main one (a Dask worker imports it on its task thread): a fresh
    process imports it on a new thread and runs a large boolean; with the default pool
    (DESIGNTOOL_PARALLEL_BOOLEANS=1) that starts a pool thread more than serial does, and both the
    main and the calling thread keep every CPU. The build's bytes are those of the default pool
    (a ring and the bridge, STL for STL)."""
    if not hasattr(os, "sched_getaffinity") or len(os.sched_getaffinity(0)) < 2:
        pytest.skip("needs CPU affinity masks and two CPUs")
    code = ("import os, threading, hashlib\n"
            "def work():\n"
            "    n0 = len(os.listdir('/proc/self/task'))\n"
            "    import designtool.cad.geometry as g\n"
            "    import manifold3d as m3\n"
            "    from designtool.cad import build as B, parts as P\n"
            "    from designtool.design import build_design\n"
            "    from designtool.io.manifest import record_of\n"
            "    (m3.Manifold.sphere(1.0, 256) - m3.Manifold.sphere(1.0, 256).translate([0.5, 0, 0])).num_tri()\n"
            "    n1 = len(os.listdir('/proc/self/task'))\n"
            "    P.BUILDERS = (P.reconfigurable_base_ring, P.platform_bridge)\n"
            "    stl = [hashlib.sha256(p.stl).hexdigest()[:16] for p in B.build_part_set(record_of(build_design()))]\n"
            "    print(n1 - n0, len(os.sched_getaffinity(os.getpid())), len(os.sched_getaffinity(0)), *stl)\n"
            "t = threading.Thread(target=work); t.start(); t.join()\n")
    env = dict(os.environ)
    out = {}
    for par in ("0", "1"):
        env[g.PARALLEL_BOOLEANS_ENV] = par
        r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300)
        assert r.returncode == 0, r.stderr
        out[par] = r.stdout.split()
    cpus = str(len(os.sched_getaffinity(0)))
    assert out["0"][1:3] == [cpus, cpus]  # the main and the calling thread keep every CPU
    assert int(out["0"][0]) < int(out["1"][0])  # threads started by the import and a large boolean: no pool thread
    assert out["0"][3:] == out["1"][3:] and len(out["0"]) > 4
