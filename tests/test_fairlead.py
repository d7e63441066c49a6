"""The anchor post's fairlead (issue 27: "a fairlead or radiused exit where the cable turns ... the cable's bend
radius checked against the cable maker's figure") and the base eyelet's wall down to 1280 mm, measured on the
parts' STL meshes, independently of the code that made them: the mouth's profile read off the mesh's vertices,
the cable's exit turn over the ROM by modern_robotics' PoE on a finer grid than the builder's, the walls on the
mesh's own sections; the cable maker's figure typed here with its source (docs/actuation.md section 4)."""
import math

import numpy as np
import pytest
import trimesh

from designtool.cad import geometry as g
from designtool.cad import hardware as hw
from designtool.cad import mesh as M
from designtool.cad import parts as P
from designtool.cad.parts import common as PC
from designtool.cad.parts import fairlead as FL
from designtool.design import build_design
from designtool.io.manifest import record_of
from designtool.mechanism import cables as C
from designtool.patient.ankle import PatientSpec

# Loos & Co. Cableware, "Pulley or Sheave Diameters": 7x7 critical minimum tread diameter 28:1 (D:d); the cable
# in use, 3/64 in 7x7 (cables.csv: MIL-DTL-83420 / Loos): d = 3/64 in
LOOS_7X7_CRITICAL = 28.0
CABLE_3_64_MM = 3.0 / 64.0 * 25.4
MIN_TREAD_R_MM = LOOS_7X7_CRITICAL * CABLE_3_64_MM / 2  # the radius the cable may bear on: 16.67 mm
WALL_MM = 2.0  # the printable minimum (docs/parts.md)

PATIENTS = {"default": {}, "female_p5": dict(sex="female", percentile=5.0), "male_p95": dict(sex="male", percentile=95.0),
            "h1400": dict(height_mm=1400.0)}


@pytest.fixture(scope="module")
def records():
    return {k: record_of(build_design(PatientSpec(**kw))) for k, kw in PATIENTS.items()}


def _stl_mesh(solid):
    """The part as its STL file holds it (binary STL written and read back: float32, merged vertices)."""
    return M.load_stl(M.stl_bytes(g.to_trimesh(solid)))


@pytest.fixture(scope="module")
def posts(records):
    return {k: _stl_mesh(P.anchor_post(r).solid) for k, r in records.items()}


def _max_exit_turn_deg(rec, n=29):
    """The largest angle between the post's hole (the platform's z axis: the post turns with it) and the cable
    toward its base eyelet over an n x n ROM grid, PoE by modern_robotics."""
    from helpers import mr_foot_poses

    worst = 0.0
    for config in PC.CONFIGS:
        base, plat = PC.cable_ends(rec, config)
        for T in mr_foot_poses(rec, n):
            for i in range(4):
                d = T[:3, :3].T @ (base[i] - (T[:3, :3] @ plat[i] + T[:3, 3]))
                worst = max(worst, math.degrees(math.acos(d[2] / np.linalg.norm(d))))
    return worst


def _profile(mesh, r_max=5.0):
    """(z, radius) of the post's cable hole read off the mesh: the vertices within ``r_max`` of its axis (the part
    frame's z axis), one radius per level (asserted: the same at every vertex of a level, a surface of revolution)."""
    v = mesh.vertices
    rho = np.hypot(v[:, 0], v[:, 1])
    near = v[rho < r_max]
    zs = np.unique(np.round(near[:, 2], 3))
    out = []
    for z in zs:
        at = np.hypot(*near[np.abs(near[:, 2] - z) < 2e-3][:, :2].T)
        assert at.max() - at.min() < 2e-3, (z, at.min(), at.max())
        out.append((z, float(at.mean())))
    return np.array(out)


def _seg_distance(points, segs):
    """Least distance from (k, 2) points to (s, 2, 2) segments."""
    a, ab = segs[:, 0], segs[:, 1] - segs[:, 0]
    t = (np.einsum("pj,sj->ps", points, ab) - np.einsum("sj,sj->s", a, ab)) / np.einsum("sj,sj->s", ab, ab)
    t = np.clip(t, 0.0, 1.0)
    return float(np.linalg.norm(a[None] + t[..., None] * ab[None] - points[:, None], axis=2).min())


def _circumradius(p, q, r):
    a, b, c = np.linalg.norm(q - r), np.linalg.norm(p - r), np.linalg.norm(p - q)
    area2 = abs((q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]))
    return math.inf if area2 < 1e-12 else a * b * c / (2 * area2)


@pytest.mark.parametrize("name", sorted(PATIENTS))
def test_the_cable_leaves_the_post_tangent_to_a_mouth_of_the_makers_radius(records, posts, name):
    """The post's mouth, measured on its STL: a surface of revolution about the hole, tangent to the hole's wall
    where it starts, every bend of its profile (circle through three neighbouring vertices) at least the cable
    maker's critical radius, and sloping at the top further than the largest turn the cable makes over the ROM
    (29 x 29 poses, either ring): at every pose the cable leaves tangent to the radiused surface, over no edge."""
    mesh, rec = posts[name], records[name]
    top = mesh.vertices[:, 2].max()
    prof = _profile(mesh)
    prof = prof[prof[:, 0] <= top + 1e-6]
    throat = prof[0, 1]
    assert throat == pytest.approx(hw.CABLE_HOLE_D / 2, abs=0.02)
    mouth = prof[prof[:, 1] > throat + 1e-4]
    start = prof[len(prof) - len(mouth) - 1]
    pts = np.vstack([start, mouth])[:, ::-1]  # (radius, z) from the throat's last level up to the top
    assert len(pts) >= 10
    slopes = np.degrees(np.arctan2(np.diff(pts[:, 0]), np.diff(pts[:, 1])))  # from vertical
    assert slopes[0] < 2.0  # tangent to the hole's wall (the first facet within 2 deg of it)
    assert np.all(np.diff(slopes) > 0)  # a convex bend all the way: no kink back, no edge inside the mouth
    # the tread: a circle fitted to the whole profile (least squares, Kasa), and no local bend much sharper than it
    # (three vertices 4 facets apart, about 1.2 mm: the float32 STL resolves that to about 0.5 %; an edge reads ~0)
    A = np.column_stack([pts[:, 0], pts[:, 1], np.ones(len(pts))])
    sol = np.linalg.lstsq(A, -(pts ** 2).sum(axis=1), rcond=None)[0]
    R = math.sqrt(sol[0] ** 2 / 4 + sol[1] ** 2 / 4 - sol[2])
    assert R >= MIN_TREAD_R_MM * (1 - 1e-4), R
    s = 4
    bends = [_circumradius(pts[k], pts[k + s], pts[k + 2 * s]) for k in range(len(pts) - 2 * s)]
    assert min(bends) >= 0.98 * MIN_TREAD_R_MM, min(bends)
    turn = _max_exit_turn_deg(rec)
    assert 20.0 < turn < 40.0  # the cable really turns (else the test shows nothing)
    assert slopes[-1] >= turn, (slopes[-1], turn)  # the steepest exit still leaves on the torus, below the top edge
    # the flare the bend rule asks for over that turn is in the mouth (not only a radius: the depth too)
    need = MIN_TREAD_R_MM * (1 - math.cos(math.radians(turn)))
    assert pts[-1, 0] - throat >= need - 1e-2


@pytest.mark.parametrize("name", sorted(PATIENTS))
def test_the_post_keeps_its_walls_round_the_mouth(posts, name):
    """The wall between the mouth and the counterbores, and to the post's side, on horizontal sections of the
    STL through the mouth (the section's segments within the mouth's top radius against every other segment);
    and the build's wall check over every face."""
    mesh = posts[name]
    top = mesh.vertices[:, 2].max()
    prof = _profile(mesh)
    r_top = prof[prof[:, 0] <= top + 1e-6][-1, 1]
    worst = math.inf
    for dz in (0.05, 1.0, 3.0, 6.0):
        segs = trimesh.intersections.mesh_plane(mesh, [0, 0, 1], [0, 0, top - dz])[:, :, :2]
        rho = np.hypot(segs[..., 0], segs[..., 1]).max(axis=1)
        inner, other = segs[rho <= r_top + 0.05], segs[rho > r_top + 0.05]
        assert len(inner) and len(other)
        worst = min(worst, _seg_distance(inner.reshape(-1, 2), other))
    assert worst >= WALL_MM, worst
    assert M.min_wall_mm(mesh, samples=len(mesh.faces)) >= WALL_MM - 1e-3


def test_a_turn_past_the_posts_bound_keeps_the_walls_and_is_said(records):
    """A design whose cables lean further than the posts are sized for (a reconfigurable size's 132.5 / 180 mm
    rings: the largest turn, by modern_robotics, past 35 deg) keeps the mouth at the bound: the walls stay >= 2 mm
    on the mesh, the part builds, and its description names how far the cable passes the mouth (an open limitation,
    not a refused design); the default's post says nothing of it."""
    from designtool.design import DesignOptions

    row = (30.0, -145.0, 85.0, -90.0)
    rec = record_of(build_design(PatientSpec(height_mm=1560.0), DesignOptions(
        robot_platform_radius_mm=132.5, robot_base_radius_mm=180.0, anchor_angles_deg=(row, row))))
    turn = _max_exit_turn_deg(rec)
    assert turn > PC.POST_TURN_BOUND_DEG + 1.0, turn  # else this case shows nothing
    post = P.anchor_post(rec)
    assert post.violations == ()
    mesh = _stl_mesh(post.solid)
    assert M.min_wall_mm(mesh, samples=len(mesh.faces)) >= WALL_MM - 1e-3
    said = post.description.split("the cable turns up to ")[1]
    assert abs(float(said.split(" deg")[0]) - turn) < 1.0  # the 21 x 21 builder's grid against this 29 x 29 one
    assert "past the fairlead mouth's 35 deg" in said
    assert "turns up to" not in P.anchor_post(records["default"]).description


def test_the_screen_sees_the_same_post(records):
    """Without solids (the optimiser's parts screen) the post reports the same checks and makes no mesh."""
    rec = records["male_p95"]
    full = P.anchor_post(rec)
    with g.no_solids():
        bare = P.anchor_post(rec)
    assert bare.violations == full.violations and bare.solid.num_vert() == 0


# -- the base eyelet down to 1280 mm (BUILD_HEIGHT_RANGE_MM) ---------------------------------------------------
@pytest.mark.parametrize("height_mm", [1280.0, 1330.0, 1390.0, 1753.0])
def test_base_eyelet_keeps_2_mm_from_its_bowden_socket(height_mm):
    """The eyelet's wall (every face of its STL) and, on a section through the Bowden socket and the counterbores
    (4.7-10 mm up), the socket's edge to every other edge: >= 2 mm from 1280 mm up (1.41 mm at 1280 before the
    bolts stepped out)."""
    rec = record_of(build_design(PatientSpec(height_mm=height_mm)))
    mesh = _stl_mesh(P.base_eyelet(rec).solid)
    assert M.min_wall_mm(mesh, samples=len(mesh.faces)) >= WALL_MM - 1e-3
    segs = trimesh.intersections.mesh_plane(mesh, [0, 0, 1], [0, 0, 7.0])[:, :, :2]
    rho = np.hypot(segs[..., 0], segs[..., 1]).max(axis=1)
    sock, other = segs[rho <= hw.BOWDEN_HOLE_D / 2 + 0.05], segs[rho > hw.BOWDEN_HOLE_D / 2 + 0.05]
    assert len(sock) and len(other)
    d = _seg_distance(sock.reshape(-1, 2), other)
    assert d >= WALL_MM, d


def test_the_post_with_its_mouth_slices(records, tmp_path):
    """The default post in its print pose (upright: the mouth widens upward) has no overhang; its top 12 mm, the
    mouth and the counterbores beside it (the rest of the post is the prism it was), sliced by PrusaSlicer on the
    MK3S profile: on the bed, filament laid (the whole post slices in about 50 s on a loaded machine, too long
    for this suite; `designtool build` slices it)."""
    from designtool.cad import printers, slicer

    if slicer.find() is None:
        pytest.skip("prusa-slicer not installed")
    pr = printers.get_printer()
    solid = P.anchor_post(records["default"]).solid
    posed, _turn = M.print_pose(g.to_trimesh(solid), pr)
    assert posed is not None and M.overhang(posed, pr).entries()["supports"] is False
    (x0, y0, z0), (x1, y1, z1) = solid.bounding_box()[:3], solid.bounding_box()[3:]
    cut = solid ^ g.box((x0 - 1, y0 - 1, z1 - 12.0), (x1 + 1, y1 + 1, z1 + 1))
    head, _turn = M.print_pose(g.to_trimesh(cut.translate([0.0, 0.0, -(z1 - 12.0)])), pr)
    assert head is not None and head.is_watertight
    f = tmp_path / "anchor_post_head.stl"
    f.write_bytes(M.stl_bytes(head))
    r = slicer.slice_stl(f, pr)
    assert r["ok"] is True and r["on_bed"] and r["filament_g"] > 0, r
