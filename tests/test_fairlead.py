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
WIDE_ROW = (30.0, -145.0, 85.0, -90.0)  # a reconfigurable size's holes on its 132.5 / 180 mm rings: the cables lean 40+ deg
DESIGNS = {  # name: (PatientSpec keywords, DesignOptions keywords) of the designs whose posts are measured
    **{k: (kw, {}) for k, kw in PATIENTS.items()},
    "wide_1560": (dict(height_mm=1560.0), dict(robot_platform_radius_mm=132.5, robot_base_radius_mm=180.0,
                                               anchor_angles_deg=(WIDE_ROW, WIDE_ROW))),
    "default_r115": ({}, dict(robot_platform_radius_mm=115.0)),  # a 30 deg turn on a ring where a 35 deg mouth needs 2 steps
    # unequal rings and a 25 deg twist (the woman P50's 113.46 N design of docs/optimize.md): the cables turn 60 deg
    "twisted_107_180": (dict(sex="female", percentile=50.0), dict(
        robot_platform_radius_mm=107.0, robot_base_radius_mm=180.0,
        anchor_angles_deg=((25.0, -150.0, 75.0, -100.0), (0.0, -175.0, 100.0, -75.0)))),
}
# ISO 4762 M4 socket head: dk 7.0 mm (docs/parts.md's table), counterbored at dk + 0.4; the 3 mm cable hole
M4_COUNTERBORE_D = 7.0 + 0.4
CABLE_HOLE_D = 3.0


SERVED_SWEEP_DEG = 90.0  # the mouth's cap raised to a quarter torus: the posts measured here serve their whole turn


@pytest.fixture(scope="module", autouse=True)
def every_turn_served():
    """The default caps the sweep at 35 deg (fairlead.MAX_SWEEP_DEG, the lead's decision: docs/parts.md); the
    tests of this module measure the post sized for the design's whole turn, as with the cap at 90 deg. The
    default cap is tested by test_the_default_cap_names_the_turn_past_it (its own records)."""
    from designtool.cad.parts import fairlead

    mp = pytest.MonkeyPatch()
    mp.setattr(fairlead, "MAX_SWEEP_DEG", SERVED_SWEEP_DEG)
    yield
    mp.undo()


@pytest.fixture(scope="module")
def records(every_turn_served):
    from designtool.design import DesignOptions

    return {k: record_of(build_design(PatientSpec(**kw), DesignOptions(**opt))) for k, (kw, opt) in DESIGNS.items()}


def _stl_mesh(solid):
    """The part as its STL file holds it (binary STL written and read back: float32, merged vertices)."""
    return M.load_stl(M.stl_bytes(g.to_trimesh(solid)))


@pytest.fixture(scope="module")
def posts(records):
    return {k: _stl_mesh(P.anchor_post(r).solid) for k, r in records.items()}


_TURNS = {}


def _max_exit_turn_deg(rec, n=29):
    """The largest angle between the post's hole (the platform's z axis: the post turns with it) and the cable
    toward its base eyelet over an n x n ROM grid, PoE by modern_robotics."""
    from helpers import mr_foot_poses

    if (id(rec), n) in _TURNS:
        return _TURNS[id(rec), n][1]
    worst = 0.0
    for config in PC.CONFIGS:
        base, plat = PC.cable_ends(rec, config)
        for T in mr_foot_poses(rec, n):
            for i in range(4):
                d = T[:3, :3].T @ (base[i] - (T[:3, :3] @ plat[i] + T[:3, 3]))
                worst = max(worst, math.degrees(math.acos(d[2] / np.linalg.norm(d))))
    _TURNS[id(rec), n] = (rec, worst)  # (the record kept: its id stays its own)
    return worst


def _mouth_r_max(rec):
    """A radius past the mouth's top and short of every other surface of the post (its walls are >= 2 mm): the flare
    the bend rule asks for over the measured turn and the builder's 2 deg margin, plus 1 mm."""
    return CABLE_HOLE_D / 2 + MIN_TREAD_R_MM * (1 - math.cos(math.radians(_max_exit_turn_deg(rec) + 2.0))) + 1.0


def _profile(mesh, r_max):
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


@pytest.mark.parametrize("name", sorted(DESIGNS))
def test_the_cable_leaves_the_post_tangent_to_a_mouth_of_the_makers_radius(records, posts, name):
    """The post's mouth, measured on its STL: a surface of revolution about the hole, tangent to the hole's wall
    where it starts, every bend of its profile (circle through three neighbouring vertices) at least the cable
    maker's critical radius, and sloping at the top further than the largest turn the cable makes over the ROM
    (29 x 29 poses, either ring): at every pose the cable leaves tangent to the radiused surface, over no edge."""
    mesh, rec = posts[name], records[name]
    top = mesh.vertices[:, 2].max()
    prof = _profile(mesh, _mouth_r_max(rec))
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
    assert 20.0 < turn < 65.0  # the cable really turns (else the test shows nothing)
    assert slopes[-1] >= turn, (slopes[-1], turn)  # the steepest exit still leaves on the torus, below the top edge
    # the flare the bend rule asks for over that turn is in the mouth (not only a radius: the depth too)
    need = MIN_TREAD_R_MM * (1 - math.cos(math.radians(turn)))
    assert pts[-1, 0] - throat >= need - 1e-2


@pytest.mark.parametrize("name", sorted(DESIGNS))
def test_the_post_keeps_its_walls_round_the_mouth(records, posts, name):
    """The wall between the mouth and the counterbores, and to the post's side, on horizontal sections of the
    STL through the mouth (the section's segments within the mouth's top radius against every other segment);
    and the build's wall check over every face."""
    mesh = posts[name]
    top = mesh.vertices[:, 2].max()
    prof = _profile(mesh, _mouth_r_max(records[name]))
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


def _tangential_half_width(mesh):
    """Half the post's extent along the ring (the part frame's y: the cable hole on the z axis, the bolts either
    side along the ring's chord), from the STL's vertices."""
    return float(np.abs(mesh.vertices[:, 1]).max())


def _bolt_offset_mm(rec):
    """The bolts' distance from the cable hole along the ring: the chord of the fewest ring hole steps (5 deg on
    these rings, synthesis.RING_HOLE_STEP_DEG) that keep 2 mm from an M4 counterbore to a mouth of top diameter ``d``
    (the bend rule's flare over the turn measured here plus the builder's 2 deg margin), computed here."""
    turn = _max_exit_turn_deg(rec)
    d = CABLE_HOLE_D + 2.0 * MIN_TREAD_R_MM * (1 - math.cos(math.radians(turn + 2.0)))
    r = rec.radii.robot_platform
    n = next(n for n in range(1, 9) if 2 * r * math.sin(math.radians(5.0 * n) / 2) >= M4_COUNTERBORE_D / 2 + d / 2 + WALL_MM)
    return r * math.sin(math.radians(5.0 * n)), n


def test_the_post_is_sized_for_the_design_s_own_turn(records, posts):
    """The posts are sized per design (issue 27's open limitation, issue 30's lever): a design whose cables lean past
    the old 35 deg bound (a reconfigurable size's 132.5 / 180 mm rings, the largest turn by modern_robotics) gets a
    mouth that serves it -- the tangency and the walls are measured by the two tests above on its STL -- and its bolts
    two hole steps out, where a 35 deg mouth left the cable over the rim; a 30 deg turn on a 115 mm ring keeps a
    one-step post where a 35 deg mouth needs two. Measured on the STL: the post's extent along the ring is the bolt
    offset computed here from the turn plus a bolt's boss; nothing says the cable leaves over a rim."""
    wide, narrow = records["wide_1560"], records["default_r115"]
    assert _max_exit_turn_deg(wide) > 35.0 + 1.0  # else this case shows nothing
    assert _max_exit_turn_deg(narrow) < 33.0
    # a 35 deg mouth (the bound the posts were sized for) needs two steps on the 115 mm ring
    d35 = CABLE_HOLE_D + 2.0 * MIN_TREAD_R_MM * (1 - math.cos(math.radians(35.0)))
    assert 2 * 115.0 * math.sin(math.radians(5.0) / 2) < M4_COUNTERBORE_D / 2 + d35 / 2 + WALL_MM
    boss_r = M4_COUNTERBORE_D / 2 + 3.5  # a bolt's boss: the counterbore and the post's 3.5 mm wall (docs/parts.md)
    for name, steps in (("wide_1560", 2), ("default_r115", 1)):
        off, n = _bolt_offset_mm(records[name])
        assert n == steps, (name, n)
        assert _tangential_half_width(posts[name]) == pytest.approx(off + boss_r, abs=0.05), name
        post = P.anchor_post(records[name])
        assert post.violations == ()
        assert "turns up to" not in post.description and "past the fairlead mouth" not in post.description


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


def test_the_default_cap_names_the_turn_past_it(monkeypatch):
    """With the default cap (35 deg) the 1560 mm size's post, whose cables turn 40+ deg, keeps the 35 deg mouth:
    narrower than the served one, and its description (BOM, setup sheet) names the excess, from the turn measured
    here by modern_robotics' PoE."""
    from designtool.cad.parts import fairlead
    from designtool.design import DesignOptions

    monkeypatch.setattr(fairlead, "MAX_SWEEP_DEG", 35.0)
    kw, opt = DESIGNS["wide_1560"]
    rec = record_of(build_design(PatientSpec(**kw), DesignOptions(**opt)))
    turn = _max_exit_turn_deg(rec)
    assert turn > 35.0 + fairlead.FAIRLEAD_MARGIN_DEG
    post = P.anchor_post(rec)
    words = post.description.split("the cable turns up to ")[1]
    named_turn = float(words.split(" deg")[0])
    assert abs(named_turn - turn) < 0.5, (named_turn, turn)
    assert "past the fairlead mouth's 35 deg" in post.description
    r_max = _mouth_r_max(rec)  # past the widest (served) mouth, short of the post's other surfaces
    capped = _profile(_stl_mesh(post.solid), r_max)[:, 1].max()  # the mouth's top radius, read off the STL
    cap_r = CABLE_HOLE_D / 2 + MIN_TREAD_R_MM * (1 - math.cos(math.radians(35.0)))  # the bend rule's torus at 35 deg
    assert abs(capped - cap_r) < 0.05, (capped, cap_r)
    monkeypatch.setattr(fairlead, "MAX_SWEEP_DEG", SERVED_SWEEP_DEG)
    served_post = P.anchor_post(record_of(build_design(PatientSpec(**kw), DesignOptions(**opt))))
    served = _profile(_stl_mesh(served_post.solid), r_max)[:, 1].max()
    assert served > capped + 0.5 and "past the fairlead mouth" not in served_post.description
