"""Printability of each pose (issue 20, fix 7): the overhang check on analytic solids whose overhang
area and unsupported span are known by hand, the pose it chooses, the fore sole plate of the ten builds
of the issue on the bed without an unsupported overhang (measured on the written STL), and a
PrusaSlicer slice with supports where the check asks for them.

Spans by hand: a roof held all round spans its width (the diameter of its largest inscribed circle); a
ledge of length L held on one side spans 2 L; a roof with a hole through it is held only at its outer
wall (the hole's wall runs up from it)."""
import math

import manifold3d as m3
import numpy as np
import pytest

from designtool.cad import build as B, geometry as g, hardware as hw, mesh, printers, slicer
from designtool.design import build_design
from designtool.io.manifest import record_of
from designtool.patient.ankle import PatientSpec

PR = printers.get_printer()
LIMIT = PR.max_bridge_span_mm
# resolution of a span: the bisection step plus the round offsets' polygon (mesh.SPAN_CIRCLE_SEGMENTS)
SPAN_TOL = lambda span: 2 * mesh.SPAN_TOL_MM + 0.006 * span  # noqa: E731


def _box(lo, hi):
    return m3.Manifold.cube(list(np.subtract(hi, lo))).translate(list(lo))


def _cantilever(L=40.0):
    """A 20 x 20 x 10 block with a 5 mm slab on top reaching L beyond it (+x): a ledge of L x 20."""
    return g.to_trimesh(_box((0, 0, 0), (20, 20, 10)) + _box((0, 0, 10), (20 + L, 20, 15)))


def _pocket_roof(w, length=30.0, depth=3.0):
    """A 60 x 40 x 10 block with a w x length pocket from the bed, depth mm deep: a roof held all round."""
    return g.to_trimesh(_box((0, 0, 0), (60, 40, 10)) - _box((15, 20 - w / 2, -1), (15 + length, 20 + w / 2, depth)))


def test_a_cantilever_fails_with_its_area_and_span():
    L = 40.0
    m = mesh.lay_flat(_cantilever(L))
    ov = mesh.overhang(m, PR)
    assert ov.regions == 1 and abs(ov.area_mm2 - L * 20.0) < 1e-6
    # held at the block's wall (x = 20, y 0..20); the farthest points are the free corners, L away
    assert abs(ov.max_span_mm - 2 * L) <= SPAN_TOL(2 * L), ov
    assert not ov.passed and ov.unsupported_area_mm2 == pytest.approx(L * 20.0)
    # a short ledge passes: 2 x 10 mm < the bridge limit
    short = mesh.overhang(mesh.lay_flat(_cantilever(10.0)), PR)
    assert short.passed and abs(short.max_span_mm - 20.0) <= SPAN_TOL(20.0)


def test_the_pose_turns_a_cantilever_upside_down():
    posed, turn = mesh.print_pose(_cantilever(40.0), PR)
    chk = mesh.pose_checks(posed)
    assert chk["supports"] is False and chk["unsupported_overhang_mm2"] == 0.0
    # measured again on the STL as written: the slab (60 x 20) lies on the bed, nothing overhangs
    back = mesh.load_stl(mesh.stl_bytes(posed))
    on_bed = (back.face_normals[:, 2] < -0.999) & (back.triangles_center[:, 2] < 1e-4)
    assert back.area_faces[on_bed].sum() == pytest.approx(60.0 * 20.0, rel=1e-6)
    assert mesh.overhang(back, PR).area_mm2 == 0.0 and mesh.bed_fit(back, PR)["fits_bed"]


def test_a_part_that_overhangs_both_ways_keeps_its_pose_with_supports():
    """An I section: slabs top and bottom, 20 mm ledges either side of a middle post, both poses alike."""
    ibeam = g.to_trimesh(_box((0, 0, 0), (60, 20, 5)) + _box((20, 0, 5), (40, 20, 25)) + _box((0, 0, 25), (60, 20, 30)))
    posed, turn = mesh.print_pose(ibeam, PR)
    chk = mesh.pose_checks(posed)
    assert chk["supports"] is True and chk["unsupported_overhang_mm2"] == pytest.approx(2 * 20.0 * 20.0)
    assert abs(chk["max_bridge_span_mm"] - 40.0) <= SPAN_TOL(40.0)
    assert np.allclose(posed.extents, [60.0, 20.0, 30.0]) and turn == 0.0


@pytest.mark.parametrize("w, ok", [(LIMIT - 1.0, True), (LIMIT + 1.0, False)])
def test_a_pocket_roof_spans_its_width(w, ok):
    ov = mesh.overhang(mesh.lay_flat(_pocket_roof(w)), PR)
    assert ov.regions == 1 and abs(ov.area_mm2 - w * 30.0) < 1e-6
    assert abs(ov.max_span_mm - w) <= SPAN_TOL(w), ov
    assert ov.passed is ok


def test_a_round_roof_and_a_roof_with_a_hole():
    """A 20 mm round pocket (64 facets) spans its inscribed diameter; a 6 mm hole through its roof frees
    the inner edge: the roof is held at its outer wall only and spans 2 (R - r)."""
    D, d, n = 20.0, 6.0, 64
    block = _box((-30, -30, 0), (30, 30, 10))
    pocket = m3.Manifold.cylinder(4.0, D / 2, D / 2, n).translate([0, 0, -1])
    round_roof = mesh.overhang(mesh.lay_flat(g.to_trimesh(block - pocket)), PR)
    inscribed = D * math.cos(math.pi / n)
    assert abs(round_roof.max_span_mm - inscribed) <= SPAN_TOL(inscribed), round_roof
    hole = m3.Manifold.cylinder(12.0, d / 2, d / 2, n).translate([0, 0, -1])
    ring_roof = mesh.overhang(mesh.lay_flat(g.to_trimesh(block - pocket - hole)), PR)
    want = 2 * (D / 2 * math.cos(math.pi / n) - d / 2)  # from the hole's edge to the pocket wall, twice
    assert abs(ring_roof.max_span_mm - want) <= SPAN_TOL(want) + 0.1, ring_roof


def test_printer_overhang_fields_are_checked():
    assert PR.overhang_limit_deg == 45.0 and PR.max_bridge_span_mm == 25.0
    with pytest.raises(ValueError, match=r"printer.overhang_limit_deg"):
        printers.from_mapping({"overhang_limit_deg": 95})
    with pytest.raises(ValueError, match=r"printer.max_bridge_span_mm"):
        printers.from_mapping({"max_bridge_span_mm": -1})
    # a stricter printer: the 20 mm FSR pocket roofs of the fore plate are then too long
    strict = printers.from_mapping({"max_bridge_span_mm": 15.0})
    assert not mesh.overhang(mesh.lay_flat(_pocket_roof(18.0)), strict).passed


TEN = {"default": (PatientSpec(), "prusa-mk3s"), "male_p5": (PatientSpec(sex="male", percentile=5.0), "prusa-mk3s"),
       "male_p95": (PatientSpec(sex="male", percentile=95.0), "prusa-mk3s"),
       "female_p5": (PatientSpec(sex="female", percentile=5.0), "prusa-mk3s"),
       "female_p50": (PatientSpec(sex="female", percentile=50.0), "prusa-mk3s"),
       "female_p95": (PatientSpec(sex="female", percentile=95.0), "prusa-mk3s"),
       "h1400": (PatientSpec(height_mm=1400.0), "prusa-mk3s"), "h2100_left": (PatientSpec(height_mm=2100.0, side="left"), "prusa-mk3s"),
       "default_bed180": (PatientSpec(), "bed-180"), "female_p5_bed180": (PatientSpec(sex="female", percentile=5.0), "bed-180")}


@pytest.mark.parametrize("build", sorted(TEN))
def test_the_fore_plate_prints_without_an_unsupported_overhang(build):
    """The ten builds of the issue (part sets, not written or sliced): the fore plate's tongue lies on
    the bed (its top face is the bed face) and the only roofs left are its FSR pockets, tail channels
    and the slot's head recess (<= 2.4 mm above the bed), all under the bridge limit; every other part
    of the robot prints without supports too, and a part that needs them (the cable drum's helical
    groove) is marked for the slicer, which prints and costs them."""
    from helpers import ten_build

    sp, prn = TEN[build]
    pr = printers.get_printer(prn)
    _, parts = ten_build(build)
    for p in parts:
        ov = mesh.overhang(p.print_mesh, pr)
        assert ov.passed or p.checks["supports"], (build, p.file, ov)
        assert ov.passed or p.body == "actuator", (build, p.file, ov)
    (fore,) = [p for p in parts if p.name == "sole_plate_fore"]
    top_z = fore.part_mesh.bounds[1][2]
    up = (fore.part_mesh.face_normals[:, 2] > 0.999) & (fore.part_mesh.triangles_center[:, 2] > top_z - 1e-6)
    t = fore.print_mesh
    down = t.face_normals[:, 2] < -0.999
    on_bed = down & (t.triangles_center[:, 2] < 1e-4)
    assert t.area_faces[on_bed].sum() == pytest.approx(fore.part_mesh.area_faces[up].sum(), rel=1e-4)
    roofs = down & ~on_bed
    assert t.triangles_center[roofs, 2].max() <= hw.M4.button_h + hw.FIT_MM + 1e-3
    # before: the builder's pose held the tongue 5 mm over the bed (the 3,183-5,950 mm2, on the 50 mm
    # step of the 24 mm travel; the tongue's underside grows with the step: docs/parts.md "Sole plates' foot-length travel")
    before = mesh.overhang(mesh.lay_flat(fore.part_mesh), pr)
    k = hw.LAP_LEN / 50.0
    assert not before.passed and 3000.0 < before.unsupported_area_mm2 < 6100.0 * k


def test_the_build_records_the_overhang_check(default_parts):
    """``checks`` of every part carries the overhang entries once build._posed merges
    ``mesh.pose_checks`` (the hook in /work/notes/issue-20p.md); skipped before that hook is in."""
    if "overhang_area_mm2" not in default_parts[0].checks:
        pytest.skip("build._posed does not merge mesh.pose_checks yet (lead's hook)")
    for p in default_parts:
        want = mesh.overhang(p.print_mesh, PR)
        assert p.checks["supports"] is (not want.passed)
        assert p.checks["overhang_area_mm2"] == pytest.approx(want.area_mm2, abs=0.5)


def test_config_ini_supports_only_when_asked():
    plain, sup = slicer.config_ini(PR), slicer.config_ini(PR, supports=True)
    assert "support_material" not in plain
    assert "support_material = 1\n" in sup and "support_material_threshold = 45\n" in sup and "dont_support_bridges = 0\n" in sup


@pytest.mark.skipif(slicer.find() is None, reason="prusa-slicer not installed")
def test_a_part_that_needs_supports_slices_with_them(tmp_path):
    """The I section (no pose without a ledge): PrusaSlicer with the check's ``supports`` prints support
    material, and the grams it adds are the support sections' filament (read from the G-code roles)."""
    ibeam = g.to_trimesh(_box((0, 0, 0), (60, 20, 5)) + _box((20, 0, 5), (40, 20, 25)) + _box((0, 0, 25), (60, 20, 30)))
    posed, _ = mesh.print_pose(ibeam, PR)
    assert mesh.pose_checks(posed)["supports"]
    f = tmp_path / "ibeam.stl"
    f.write_bytes(mesh.stl_bytes(posed))
    bare = slicer.slice_stl(f, PR)
    sup = slicer.slice_stl(f, PR, supports=mesh.pose_checks(posed)["supports"], keep_gcode=tmp_path / "ibeam.gcode")
    assert bare["ok"] and sup["ok"] and sup["supports"] and not bare["supports"]
    assert bare["support_filament_mm"] == 0.0 and sup["support_filament_mm"] > 100.0 and sup["support_g"] > 0.3
    # the supports are counted in the slicer's own totals: more grams, more time
    assert sup["filament_g"] > bare["filament_g"] and sup["print_time_s"] > bare["print_time_s"]
    # the roles read from the G-code add up to the slicer's own "filament used [mm]"
    roles = slicer.filament_by_role_mm((tmp_path / "ibeam.gcode").read_text())
    assert abs(sum(roles.values()) - sup["filament_mm"]) <= 1e-3 * sup["filament_mm"], roles
    assert sup["support_filament_mm"] == pytest.approx(roles["Support material"] + roles.get("Support material interface", 0.0), abs=0.01)
