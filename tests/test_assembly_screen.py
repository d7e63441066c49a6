"""The assembly checks' screens (issue 32) never hide an overlap: against manifold3d's own boolean on a
plate with a clearance hole, an M4 screw (head, washer, nut) moved across the hole, tilted and sunk into
solid material is put apart by ``assembly.surely_apart`` only where the boolean finds no shared volume
(and it is put apart where it truly clears, so the screen is not vacuous); the cable capsules'
screen keeps every capsule that meets a solid; the batched probes agree with one query at a time."""
import math

import manifold3d as m3
import numpy as np
import pytest
import trimesh
from designtool.cad import assembly as A
from designtool.cad import joints as J
from designtool.cad import probe


def _part(solid, name="plate"):
    m = solid.to_mesh()
    mesh = trimesh.Trimesh(np.asarray(m.vert_properties[:, :3], float), np.asarray(m.tri_verts, np.int64))
    return A.Item(name, name, solid, A._bbox(solid), frozenset(A.CONFIGS), None, "platform", mesh)


def _screw(x, y, z, axis=(0.0, 0.0, -1.0), grip=6.0):
    j = J.joint("g", f"at {x:.2f} {y:.2f}", "M4", "socket", (x, y, z), axis, ("plate",), grip, washer_head=True)
    return A.hardware_items([j])


@pytest.fixture(scope="module")
def plate():
    hole = m3.Manifold.cylinder(10.0, 2.2, 2.2, 48).translate([20.0, 20.0, -2.0])
    return _part(m3.Manifold.cube([40.0, 40.0, 6.0]) - hole)


def _check(part, items):
    apart = A.surely_apart(part, items)
    vols = [(h.solid ^ part.solid).volume() for h in items]
    for h, a, v in zip(items, apart, vols):
        assert not (a and v > 1e-9), f"{h.name}: screened apart but shares {v:.3g} mm3"
    return apart, vols


def test_screen_never_hides_an_overlap(plate):
    n_apart = n_overlap = 0
    for dx in np.linspace(0.0, 1.5, 7):  # the shank clears the 4.4 mm hole up to 0.2 mm off centre
        for tilt_deg in (0.0, 2.0, 8.0):
            t = math.radians(tilt_deg)
            items = _screw(20.0 + dx, 20.0, 6.0, axis=(math.sin(t), 0.0, -math.cos(t)))
            apart, vols = _check(plate, items)
            n_apart += sum(apart)
            n_overlap += sum(v > 1e-9 for v in vols)
    assert n_apart >= 10 and n_overlap >= 10  # both outcomes met: the screen decides, the boolean is still asked


def test_centred_screw_is_screened_and_blind_shank_is_not(plate):
    apart, vols = _check(plate, _screw(20.0, 20.0, 6.0))  # head and washer on the top face, nut under the plate
    assert all(apart) and max(vols) <= 1e-9
    block = _part(m3.Manifold.cube([40.0, 40.0, 60.0]))  # no hole: the shank ends inside the material
    apart, vols = _check(block, _screw(20.0, 20.0, 60.0, grip=6.0))
    assert not all(apart) and max(vols) > 1.0


def test_cable_screen_keeps_every_capsule_that_meets(plate):
    rng = np.random.default_rng(3)
    caps = [A._capsule(rng.uniform(-10, 50, 3), rng.uniform(-10, 50, 3) + [0, 0, 20], 1.2) for _ in range(40)]
    solids = [A._capsule_solid(*c[:3], 1.2) for c in caps]
    for c, sol in zip(caps, solids):  # the box holds the solid
        lo, hi = A._bbox(sol)
        assert np.all(np.array(c[3][0]) <= lo) and np.all(np.array(c[3][1]) >= hi)
    boxes = (np.array([c[3][0] for c in caps]), np.array([c[3][1] for c in caps]))
    kept = set(A.capsule_candidates(plate, caps, boxes, 1.2).tolist())
    meets = {k for k, sol in enumerate(solids) if (sol ^ plate.solid).volume() > 1e-9}
    assert meets <= kept and meets and len(kept) < len(caps)


def test_batched_probes_equal_single_queries(plate):
    rng = np.random.default_rng(5)
    other = _part(m3.Manifold.sphere(8.0, 32).translate([30.0, 10.0, 3.0]), "ball")
    queries = [([plate, other][: 1 + k % 2], rng.uniform(-5, 45, (50, 3)) * [1, 1, 0.2]) for k in range(12)]
    batched = probe.inside_many(queries)
    for (items, pts), got in zip(queries, batched):
        want = np.zeros(len(pts), bool)
        for it in items:
            want |= it.mesh.contains(pts)
        assert np.array_equal(got, want)


def _tube_points(a, b, r, n_axis, n_ring):
    """Points on the cable from ``a`` to ``b``: its axis (n_axis points) and n_ring lines on its surface (radius r)."""
    d = (b - a) / np.linalg.norm(b - a)
    e1 = np.cross(d, [1.0, 0.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(d, e1)
    axis = a + np.linspace(0.0, 1.0, n_axis)[:, None] * (b - a)
    return np.vstack([axis] + [axis + r * (math.cos(t) * e1 + math.sin(t) * e2)
                               for t in np.linspace(0, 2 * math.pi, n_ring, endpoint=False)])


def test_meter_cable_screen_misses_no_cable_the_meter_base_meets():
    """The optimiser's cheap screen of the cables against the Turmell-Meter's base (``cad.cable_screen``)
    against the base's own mesh: each cable as a tube of its radius + the build's 2 mm clearance over a 5 x 5
    ROM grid (PoE by modern_robotics), points inside the mesh by trimesh. Every cable the mesh meets is one
    the screen blames (the screen may blame more: it covers the splice-bar layer too); the default design is
    clear in both; a man P50 candidate of the optimiser (rings 141 / 146 mm) with the meter of before the published
    ratio was kept (its module circle inside the cables) meets it with every cable, with the ratio kept none."""
    from designtool.cad import cable_screen as CS
    from designtool.cad import hardware as hw
    from designtool.cad.parts import meter as M
    from designtool.design import DesignOptions, build_design
    from designtool.io.manifest import record_of
    from designtool.patient.ankle import PatientSpec

    from helpers import mr_foot_poses, with_patients_meter

    def truth(rec):
        spec = M.sensor_base(rec)
        m = spec.solid.to_mesh()
        mesh = trimesh.Trimesh(np.asarray(m.vert_properties[:, :3], float), np.asarray(m.tri_verts, np.int64))
        mesh.apply_transform(spec.placements[0])
        r = (rec.actuation.cable_diameter_mm or hw.CABLE_D_MM) / 2 + A.CABLE_CLEARANCE_MM
        hit = set()
        for config in A.CONFIGS:
            base, plat = A.cable_ends(rec, config)
            for T in mr_foot_poses(rec, 5):
                for i in range(4):
                    pts = _tube_points(base[i], T[:3, :3] @ plat[i] + T[:3, 3], r, 400, 12)
                    lo, hi = mesh.bounds
                    near = pts[np.all((pts >= lo - 0.1) & (pts <= hi + 0.1), axis=1)]
                    if len(near) and mesh.contains(near).any():
                        hit.add(i + 1)
        return hit

    default = record_of(build_design())
    assert truth(default) == set() and CS.cable_screen(default) == ()
    row = (10.0, -165.0, 90.0, -85.0)
    d = build_design(PatientSpec(sex="male", percentile=50), DesignOptions(
        robot_platform_radius_mm=141.0, robot_base_radius_mm=146.0, anchor_angles_deg=(row, row)))
    built = record_of(d)
    assert built.radii.sensor_base == pytest.approx(146.0 / 0.8)
    assert truth(built) == set() and CS.base_screen(built) == ()  # the ratio's meter: clear, and the screen says so
    cand = record_of(with_patients_meter(d))  # the patient's own module circle, inside the cables' band
    assert cand.radii.sensor_base < built.radii.sensor_base - 20.0
    met = truth(cand)
    assert met, "the candidate's cables should meet the meter's base (else this test shows nothing)"
    assert met <= set(CS.cable_screen(cand)), (met, CS.cable_screen(cand))


def _tube_hits(rec, meshes, n=5):
    """{cable} whose tube (radius + the build's 2 mm clearance) over the n x n ROM grid (PoE by modern_robotics)
    has a point inside one of ``meshes`` (trimesh)."""
    from designtool.cad import hardware as hw

    from helpers import mr_foot_poses

    r = (rec.actuation.cable_diameter_mm or hw.CABLE_D_MM) / 2 + A.CABLE_CLEARANCE_MM
    hit = set()
    for config in A.CONFIGS:
        base, plat = A.cable_ends(rec, config)
        for T in mr_foot_poses(rec, n):
            for i in range(4):
                if i + 1 in hit:
                    continue
                pts = _tube_points(base[i], T[:3, :3] @ plat[i] + T[:3, 3], r, 300, 16)
                for mesh in meshes:
                    lo, hi = mesh.bounds
                    near = pts[np.all((pts >= lo - 0.1) & (pts <= hi + 0.1), axis=1)]
                    if len(near) and mesh.contains(near).any():
                        hit.add(i + 1)
                        break
    return hit


def test_meter_module_screen_misses_no_cable_a_module_meets():
    """The sensor modules' part of the cable screen (``parts.meter_module.clearances``, the exact plan distance
    of the cable segments from the module's outline) against the module's own mesh placed about the shank
    axis (centre on the sensor base radius at angle a, turned by a + 180 + turn): every cable whose tube meets a
    module (trimesh) is one the screen blames, at the paper's layout (A 180, B -60, C 60 deg, not turned: the
    cables meet it, else this shows nothing) and at the layout the meter chose from the cables (1400 mm
    patient: nothing meets it, the screen blames nothing)."""
    from designtool.cad import cable_screen as CS
    from designtool.cad.parts import meter as M
    from designtool.cad.parts import meter_module as MM
    from designtool.design import build_design
    from designtool.io.manifest import record_of
    from designtool.patient.ankle import PatientSpec

    rec = record_of(build_design(PatientSpec(height_mm=1400.0)))
    m = M.sensor_module(rec).solid.to_mesh()
    mesh = trimesh.Trimesh(np.asarray(m.vert_properties[:, :3], float), np.asarray(m.tri_verts, np.int64))
    rb = rec.radii.sensor_base
    layers, plan = M.module_cable_layers(rec), M.module_plan(rec)

    def placed(a, t):
        c, s = math.cos(math.radians(a + 180.0 + t)), math.sin(math.radians(a + 180.0 + t))
        T = np.array([[c, -s, 0, rb * math.cos(math.radians(a))], [s, c, 0, rb * math.sin(math.radians(a))],
                      [0, 0, 1, M.EXIT_PLANE_Z], [0, 0, 0, 1.0]])
        return mesh.copy().apply_transform(T)

    def screen(a, t):
        return {i + 1 for i in np.flatnonzero(MM.clearances(plan, layers, rb, [a], [t])[0, 0, :4] < 0)}

    paper = [(180.0, 0.0), (-60.0, 0.0), (60.0, 0.0)]
    for a, t in paper:
        met = _tube_hits(rec, [placed(a, t)])
        assert met <= screen(a, t), (a, t, met, screen(a, t))
    assert _tube_hits(rec, [placed(a, t) for a, t in paper]), "the paper's layout should meet a cable"
    lay = M.meter_layout(rec)
    assert not lay.problems and any(t != 0.0 for t in lay.turns_deg)
    chosen = list(zip(lay.angles_deg, lay.turns_deg))
    assert _tube_hits(rec, [placed(a, t) for a, t in chosen]) == set()
    assert CS.module_screen(rec) == () and all(not screen(a, t) for a, t in chosen)


# the woman P50 design of docs/meter.md whose module B meets cable 4 and the sole zone on the sensor base radius
LOW_WOMAN = ((132.5, 165.0), ((30.0, -155.0, 85.0, -65.0), (25.0, -150.0, 90.0, -70.0)))


@pytest.fixture(scope="module")
def moved():
    from designtool.cad.parts import meter as M
    from designtool.design import DesignOptions, build_design
    from designtool.io.manifest import record_of
    from designtool.patient.ankle import PatientSpec

    from helpers import with_patients_meter

    (rp, rb), rows = LOW_WOMAN
    rec = record_of(with_patients_meter(build_design(PatientSpec(sex="female", percentile=50), DesignOptions(
        robot_platform_radius_mm=rp, robot_base_radius_mm=rb, anchor_angles_deg=rows))))
    return rec, M.meter_layout(rec)


def _mesh(solid, T=None):
    m = solid.to_mesh()
    mesh = trimesh.Trimesh(np.asarray(m.vert_properties[:, :3], float), np.asarray(m.tri_verts, np.int64))
    return mesh if T is None else mesh.apply_transform(T)


def test_a_module_leaves_the_sensor_base_radius_when_the_cables_need_it(moved):
    """docs/meter.md, "The module's centre radius": on the sensor base radius no layout of the woman P50 design at
    r 132.5 / 165 with the patient's own meter (``helpers.with_patients_meter``: the module circle inside the cables)
    keeps the rule (its layout with every centre there has problems); the layout moves a module
    outward, within its pad's reach of the base's band, and keeps it. On the meshes, independently of the layout's
    code: the module part placed at each chosen centre (its own mesh, the meter's turn convention) is clear of every
    cable tube over the ROM (PoE by modern_robotics, trimesh), none is over the sole plates' plan, the sensor base's
    mesh holds a pad under each module centre (material on the straight line from the band's centre line to it) and
    the wire exits the identification reads are holes in the placed modules' floors, on the module radius about
    their centre."""
    from designtool.cad import hardware as hw
    from designtool.cad.parts import foot
    from designtool.cad.parts import meter as M
    from designtool.cad.parts import meter_module as MM
    from designtool.mechanism import sensing

    rec, lay = moved
    rb = rec.radii.sensor_base
    plans = tuple(MM.ModulePlan(rec.radii.sensor_module, u) for u in sorted(set(MM.SENSOR.exit_u_mm.values())))
    layers = M.module_cable_layers(rec)
    at_rb = sensing.meter_layout(M.arc_radius(rec, "fixed"), rb, rec.radii.sensor_module, 0.0,
                                 [M.polar_angle(a.base[:2]) for a in rec.anchors], M._blocked(rec),
                                 clearance=lambda a, t: MM.clearances_fast(plans, layers, rb, a, t), turns_deg=MM.TURNS_DEG)
    assert at_rb.problems, "on the sensor base radius the layout should fail (else this test shows nothing)"
    assert not lay.problems, lay.problems
    radii = np.hypot(*np.asarray(lay.sensor.module_centers)[:, :2].T)
    reach = rec.radii.sensor_module + hw.MODULE_PAD_R_EXTRA - hw.SENSOR_RING_HALF_WIDTH
    assert radii.max() > rb + 1.0 and np.all(radii >= rb - 1e-9) and np.all(radii <= rb + reach + 1e-9), radii
    spec = M.sensor_module(rec)
    placed = [_mesh(spec.solid, T) for T in spec.placements]
    for T, c in zip(spec.placements, np.asarray(lay.sensor.module_centers)):
        assert np.allclose(T[:2, 3], c[:2]), (T[:2, 3], c)
    assert _tube_hits(rec, placed) == set()
    # nothing over the sole plates' plan (their outline at the patient's setting)
    sg, (ox, oy) = foot.sole_geometry(rec), foot.sole_origin(rec)
    x1 = ox + sg.xf_lo + sg.travel / 2 + sg.Lf
    for m in placed:
        v = m.vertices
        over = (v[:, 0] > ox) & (v[:, 0] < x1) & (np.abs(v[:, 1] - oy) < sg.W / 2)
        assert not over.any()
    # the pad joins the band: material of the base on the line from the band's centre line to each module centre
    base = M.sensor_base(rec)
    bm = _mesh(base.solid, base.placements[0])
    z = float(bm.bounds.mean(0)[2])
    for c, r in zip(np.asarray(lay.sensor.module_centers)[:, :2], radii):
        u = c / np.linalg.norm(c)
        line = np.array([[*(u * s), z] for s in np.linspace(rb, r, 7)])
        assert bm.contains(line).all(), (c, r)
    # the exits: holes of the placed floors, on the module radius about their centre
    exits = np.asarray(lay.sensor.wire_exits)
    assert np.allclose(np.linalg.norm(exits[..., :2] - np.asarray(lay.sensor.module_centers)[:, None, :2], axis=-1),
                       rec.radii.sensor_module)
    floors = trimesh.util.concatenate(placed)
    ex = exits.reshape(-1, 3) + [0.0, 0.0, M.EXIT_PLANE_Z + 1.0]
    assert not floors.contains(ex).any()
    ring = np.vstack([ex + [(M.NOZZLE_HOLE_D / 2 + 1.0) * math.cos(a), (M.NOZZLE_HOLE_D / 2 + 1.0) * math.sin(a), 0.0]
                      for a in np.linspace(0, 2 * math.pi, 8, endpoint=False)])
    assert floors.contains(ring).mean() > 0.9


def test_the_moved_modules_recording_gives_the_patients_axes(moved):
    """A noise-free recording of the moved meter (wire lengths from the built exits to the built markers, the foot
    turned about the patient's axes by modern_robotics' PoE) read back by ``meter_data.identify_recording`` gives
    the patient's two axes (directions within 0.05 deg, points on the lines within 0.05 mm)."""
    import modern_robotics as mr

    from designtool.cad.parts import meter as M
    from designtool.mechanism import meter_data

    rec, lay = moved
    s = M.built_sensor(rec)
    z = np.array([0.0, 0.0, M.EXIT_PLANE_Z])
    tw = lambda ax: np.concatenate([ax.omega, ax.nu])  # noqa: E731
    rows, phases = [], []
    for joint, ax in (("neutral", None), ("talocrural", rec.tc), ("subtalar", rec.st)):
        for a in (np.zeros(3) if ax is None else np.radians(np.linspace(-15.0, 15.0, 25))):
            T = np.eye(4) if ax is None else mr.MatrixExp6(mr.VecTose3(tw(ax) * a))
            mk = (T[:3, :3] @ (np.asarray(s.markers0) + z).T).T + T[:3, 3] - z
            rows.append(np.linalg.norm(mk[:, None] - np.asarray(s.wire_exits), axis=-1))
            phases.append(joint)
    ident = meter_data.identify_recording(np.array(rows), np.array(phases), s, M.EXIT_PLANE_Z)
    for est, true in ((ident.talocrural, rec.tc), (ident.subtalar, rec.st)):
        w = np.asarray(est.omega) * np.sign(float(np.dot(est.omega, true.omega)))
        assert math.degrees(math.acos(min(1.0, float(np.dot(w, true.omega))))) < 0.05
        q = np.asarray(true.point) - np.asarray(est.point)
        assert np.linalg.norm(q - np.dot(q, w) * w) < 0.05


def test_fast_layout_lookup_is_the_per_turn_lookup():
    """``meter_module.clearances_fast`` (all turns at once, one sort per layer) against its first form, turn by turn
    through scipy's ``map_coordinates`` and ``np.minimum.at``: the same table to rounding on the default design and
    on the moved design's cables, on centre radii on and off the sensor base radius."""
    from designtool.cad.parts import meter as M
    from designtool.cad.parts import meter_module as MM
    from designtool.design import DesignOptions, build_design
    from designtool.io.manifest import record_of
    from designtool.patient.ankle import PatientSpec

    (rp, rb), rows = LOW_WOMAN
    for rec in (record_of(build_design()), record_of(build_design(PatientSpec(sex="female", percentile=50), DesignOptions(
            robot_platform_radius_mm=rp, robot_base_radius_mm=rb, anchor_angles_deg=rows)))):
        plans = tuple(MM.ModulePlan(rec.radii.sensor_module, u) for u in sorted(set(MM.SENSOR.exit_u_mm.values())))
        layers = M.module_cable_layers(rec)
        ang, turns = np.arange(0.0, 360.0, 5.0), np.array(MM.TURNS_DEG[::6])
        for r in (rec.radii.sensor_base, rec.radii.sensor_base + 20.0):
            a = MM.clearances_fast(plans, layers, r, ang, turns)
            b = MM.clearances_fast_reference(plans, layers, r, ang, turns)
            assert a.shape == b.shape and np.abs(a - b).max() < 1e-9
            assert (a < MM.CLEARANCE_CAP_MM).any()
            # the bound-pruned table (the layout's search): the same best placement, value and nearest cable, and
            # nowhere below the full table
            for lo in range(0, 360, 90):
                sel = (ang >= lo) & (ang < lo + 90)
                full, best = a[:, sel], MM.clearances_fast(plans, layers, r, ang[sel], turns, best_only=True)
                i, j = np.unravel_index(np.argmax(full.min(-1)), full.shape[:2])
                assert (i, j) == np.unravel_index(np.argmax(best.min(-1)), best.shape[:2])
                assert np.array_equal(full[i, j], best[i, j]) and (best >= full - 1e-9).all()


def test_meter_off_sole_is_scipys_point_in_hull():
    """``meter_checks.off_sole`` (the sole plates' hull as half-planes) against scipy's Delaunay
    ``find_simplex`` of the same hull (the test it replaced, issue 32): a meter part (a small cube) put at
    random places over two sole plates is under the foot exactly where one of its corners in the zone lies in
    the triangulated hull; a part below the plates' underside or above the zone is never under the foot."""
    from scipy.spatial import ConvexHull, Delaunay
    from designtool.cad import meter_checks as MC

    soles = [_part(m3.Manifold.cube([80.0, 60.0, 5.0]), "sole_plate_heel"),
             _part(m3.Manifold.cube([70.0, 50.0, 5.0]).rotate([0.0, 0.0, 25.0]).translate([60.0, 40.0, 0.0]), "sole_plate_fore")]
    xy = np.vstack([s.mesh.vertices[:, :2] for s in soles])
    hull = Delaunay(xy[ConvexHull(xy).vertices])
    rng = np.random.default_rng(3)
    seen = set()
    for x, y, z in zip(rng.uniform(-30, 150, 120), rng.uniform(-30, 120, 120), rng.uniform(-20, 80, 120)):
        cube = _part(m3.Manifold.cube([4.0, 4.0, 4.0]).translate([x, y, z]), "sensor_module")
        chk = MC.off_sole(soles + [cube], "fixed")
        v = cube.mesh.vertices
        v = v[(v[:, 2] >= -1e-6) & (v[:, 2] <= 5.0 + MC.HEEL_ZONE_MM)]
        truth = bool(len(v)) and bool((hull.find_simplex(v[:, :2]) >= 0).any())
        assert chk.passed == (not truth), (x, y, z)
        seen.add(truth)
    assert seen == {True, False}  # both verdicts met: the test can fail either way


def test_polar_field_is_the_least_distance_to_every_polygon():
    """``meter_module.polar_field`` (each polygon asked only for the points its bounding circle may bring nearer,
    issue 32) is, value for value, the least of ``point_distance`` over every polygon of every plan at every cell
    (the brute force), on the sensor modules' two plans of the default design."""
    from designtool.cad.parts import meter_module as MM
    from designtool.design import build_design
    from designtool.io.manifest import record_of

    rec = record_of(build_design())
    plans = tuple(MM.ModulePlan(rec.radii.sensor_module, u) for u in sorted(set(MM.SENSOR.exit_u_mm.values())))
    fields = MM.polar_field.__wrapped__(plans)
    n_rho, n_psi = fields[0].shape
    rho = np.arange(n_rho) * MM.FIELD_RHO_MM
    psi = np.radians(np.arange(n_psi) * MM.FIELD_PSI_DEG)
    X = np.stack([rho[:, None] * np.cos(psi)[None], rho[:, None] * np.sin(psi)[None]], -1).reshape(-1, 2)
    for k, field in enumerate(fields):
        brute = np.min([MM.point_distance(X, V) for p in plans for V in p.layers[k][2]], axis=0)
        assert np.array_equal(field.ravel(), brute), k
        assert (field == 0).any() and (field > 0).any()
