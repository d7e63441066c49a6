"""The Turmell-Meter mounted on the robot (issue 28; docs/meter.md), checked on the meshes and the files,
independently of the meter's code: every meter part is held by a screw that passes through a hole in it and
in a part it is chained to the robot by; the cables (straight lines from the base anchor to the moved
platform anchor, the PoE by modern_robotics) keep clear of every meter part over the ROM; no meter part lies
on or over the sole plates; the BOM lists the bought sensors with the catalogue's sources; the geometry a
recording is read with is the built one (its wire exits and marker eyelets are holes of the meshes)."""
import csv
import math
import pathlib

import modern_robotics as mr
import numpy as np
import pytest
import trimesh
from scipy.spatial import Delaunay

from designtool.cad import assembly as A
from designtool.cad import build as B
from designtool.cad import export as E
from designtool.cad import hardware as hw
from designtool.cad.parts import meter as M

from helpers import optimised_build, ten_build

ROOT = pathlib.Path(__file__).resolve().parents[1]
SIZES = ("default", "female_p5", "male_p95", "h2100_left", "female_p5_optimised")  # issue 28's builds
CONFIGS = ("fixed", "reconfigurable")
RINGS = ("shank_base", "reconfigurable_base_ring", "platform_ring", "reconfigurable_platform_ring")
METER = ("sensor_base", "sensor_module", "sensor_platform", "reconfigurable_sensor_platform")


def _is_meter(name):
    return name.split("#")[0].startswith(METER) and "_splice" not in name


@pytest.fixture(scope="module", params=SIZES)
def built(request):
    if request.param == "female_p5_optimised":  # design --optimize's optimum: its cables must clear the meter too
        rec, parts = optimised_build("female", 5.0)
    else:
        rec, parts = ten_build(request.param)
    return request.param, rec, parts


def _screws(parts, config):
    """(axis point, axis unit vector, s range) of every screw of a configuration, from its mesh (the shank
    of a screw is its longest extent; hardware meshes as the assembly file has them)."""
    out = []
    for name, m in B.hardware_meshes(parts, config):
        if "screw" not in name:
            continue
        ext = m.bounds[1] - m.bounds[0]
        k = int(np.argmax(ext))
        u = np.eye(3)[k]
        c = m.bounds.mean(0)
        out.append((name, c, u, (m.bounds[0][k], m.bounds[1][k])))
    return out


def _passes_through(mesh, c, u, span, d):
    """True when the screw (axis through c along u over span) passes through a hole of ``mesh``: at some level
    inside the part, the axis is outside its material and a ring 1.5 mm outside the clearance hole inside it."""
    k = int(np.argmax(np.abs(u)))
    lo, hi = max(span[0], mesh.bounds[0][k]), min(span[1], mesh.bounds[1][k])
    if hi - lo < 0.5:
        return False
    e1 = np.eye(3)[(k + 1) % 3]
    e2 = np.eye(3)[(k + 2) % 3]
    r = d / 2 + 1.5
    for s in np.linspace(lo + 0.2, hi - 0.2, 5):
        p = c.copy()
        p[k] = s
        ring = np.array([p + r * (math.cos(a) * e1 + math.sin(a) * e2) for a in np.linspace(0, 2 * math.pi, 12, endpoint=False)])
        inside = mesh.contains(np.vstack([p[None], ring]))
        if not inside[0] and inside[1:].sum() >= 9:
            return True
    return False


def test_every_meter_part_is_fastened_to_the_robot(built):
    """A graph of the part instances joined by the screws through them: every meter instance reaches a ring."""
    name, rec, parts = built
    for config in CONFIGS:
        meshes = dict(B.assembly_meshes(parts, config))
        screws = _screws(parts, config)
        edges = {}
        for sname, c, u, span in screws:
            size = sname.split(" / ")[-1].split()[-3]  # "... M4 x 30"
            d = hw.FASTENERS[size].d
            hit = [n for n, m in meshes.items() if _near(m, c, u, span) and _passes_through(m, c, u, span, d)]
            for a in hit:
                edges.setdefault(a, set()).update(h for h in hit if h != a)
        meter = [n for n in meshes if _is_meter(n)]
        assert len(meter) >= 1 + 3 + 3, (name, config, meter)
        for n in meter:
            seen, todo = {n}, [n]
            while todo:
                x = todo.pop()
                for y in edges.get(x, ()):
                    if y not in seen:
                        seen.add(y)
                        todo.append(y)
            assert any(s.split("#")[0].split("_seg")[0] in RINGS for s in seen), (name, config, n, sorted(edges.get(n, ())))


def _near(mesh, c, u, span):
    k = int(np.argmax(np.abs(u)))
    lo, hi = mesh.bounds
    o = [i for i in range(3) if i != k]
    return all(lo[i] - 1 <= c[i] <= hi[i] + 1 for i in o) and span[1] >= lo[k] and span[0] <= hi[k]


def _twist(axis):
    return np.concatenate([axis.omega, axis.nu])


def _poe(rec, t1, t2):
    return mr.MatrixExp6(mr.VecTose3(_twist(rec.tc) * t1)) @ mr.MatrixExp6(mr.VecTose3(_twist(rec.st) * t2))


def _anchors(rec, config):
    return A.cable_ends(rec, config)


def _tube_points(a, b, r, n=40, k=8):
    """Points on the axis a-b and on circles of radius r about it (the cable's surface plus the clearance)."""
    d = (b - a) / np.linalg.norm(b - a)
    e1 = np.cross(d, [0.0, 0.0, 1.0] if abs(d[2]) < 0.9 else [1.0, 0.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(d, e1)
    s = np.linspace(0.03, 0.97, n)[:, None]
    axis = a + s * (b - a)
    ring = [axis + r * (math.cos(t) * e1 + math.sin(t) * e2) for t in np.linspace(0, 2 * math.pi, k, endpoint=False)]
    return np.vstack([axis] + ring)


def test_cables_clear_every_meter_part_over_the_rom(built):
    """Points of each straight cable, on its axis and on a tube of the cable's radius + 1 mm, against the meter's
    meshes (ray-parity inside test, each part on its own: a point inside any part fails) over a 5 x 5 ROM grid:
    the shank-side parts in the shank frame, the marker arcs in the platform frame (the cable moved into it by
    the inverse PoE). Only the points in a part's bounding box (+ 1 mm) are tested against that part."""
    name, rec, parts = built
    cable_r = (rec.actuation.cable_diameter_mm if rec.actuation and rec.actuation.cable_diameter_mm else hw.CABLE_D_MM) / 2
    tc, st = rec.rom_deg["talocrural"], rec.rom_deg["subtalar"]
    for config in CONFIGS:
        meshes = [(n, m) for n, m in B.assembly_meshes(parts, config) if _is_meter(n)]
        arc = lambda n: n.split("#")[0].endswith(("_a", "_b", "_c"))  # noqa: E731
        shank = [(n, m) for n, m in meshes if not arc(n)]
        foot = [(n, m) for n, m in meshes if arc(n)]
        assert shank and foot, (name, config, [n for n, _ in meshes])
        base, plat = _anchors(rec, config)
        on_shank, on_foot = [], []
        for a1 in np.linspace(*tc, 5):
            for a2 in np.linspace(*st, 5):
                T = _poe(rec, math.radians(a1), math.radians(a2))
                Ti = mr.TransInv(T)
                for i in range(4):
                    pts = _tube_points(base[i], T[:3, :3] @ plat[i] + T[:3, 3], cable_r + 1.0)
                    on_shank.append(pts)
                    on_foot.append((Ti[:3, :3] @ pts.T).T + Ti[:3, 3])
        for group, pts in ((shank, np.vstack(on_shank)), (foot, np.vstack(on_foot))):
            for n, mesh in group:  # part by part: the parity of a concatenation is even where two parts overlap
                lo, hi = mesh.bounds
                near = pts[np.all((pts >= lo - 1) & (pts <= hi + 1), axis=1)]
                assert not len(near) or not mesh.contains(near).any(), (name, config, n)


def test_nothing_of_the_meter_under_the_sole(built):
    """No meter vertex within the sole plates' plan (their convex hull) from the plates' underside to 60 mm over
    their top (the heel cup and the foot; the meter's base rings the shank far above)."""
    name, rec, parts = built
    for config in CONFIGS:
        ms = B.assembly_meshes(parts, config)
        soles = [m for n, m in ms if n.startswith("sole_plate")]
        z0 = min(m.bounds[0][2] for m in soles)
        z1 = max(m.bounds[1][2] for m in soles) + 60.0
        hull = Delaunay(np.vstack([m.vertices[:, :2] for m in soles]))
        for n, m in ms:
            if not _is_meter(n):
                continue
            v = m.vertices[(m.vertices[:, 2] >= z0 - 1e-6) & (m.vertices[:, 2] <= z1)]
            assert not len(v) or not (hull.find_simplex(v[:, :2]) >= 0).any(), (name, config, n)


def _catalogue():
    with open(ROOT / "anthropometry" / "sensors.csv", newline="") as f:
        return {r["name"]: r for r in csv.DictReader(f)}


def test_bom_lists_the_sensors_and_the_acquisition_hardware(built):
    name, rec, parts = built
    rows = E.bom(rec, parts)
    cat = _catalogue()
    by = {r["item"]: r for r in rows}
    wire = [r["item"] for r in rows if r["item"].startswith("ASM POSIWIRE WS31C")]
    assert len(wire) == 1, (name, [r["item"] for r in rows])
    chosen = next(k for k, c in cat.items() if f"{c['maker']} {c['model']}" == wire[0])
    for key, n in ((chosen, 9), ("fsr-402", 3), ("adc-ads1115", 3), ("mcu-arduino-mega-2560", 1)):
        c = cat[key]
        item = f"{c['maker']} {c['model']}"
        assert item in by, (name, item, sorted(by))
        assert by[item]["quantity"] == n == int(c["per_robot"])
        assert c["source"] and c["source"] in by[item]["note"]
    # the wire sensor's range covers the longest wire + 20 mm (wires measured here: exits to markers by the PoE), the
    # shortest WS31C range that does (the finest counts per mm), at most 150 g (nine on the shank)
    longest = 0.0
    for config in CONFIGS:
        s = M.built_sensor(rec, config)
        z = np.array([0.0, 0.0, M.EXIT_PLANE_Z])
        for a1 in np.linspace(*rec.rom_deg["talocrural"], 9):
            for a2 in np.linspace(*rec.rom_deg["subtalar"], 9):
                T = _poe(rec, math.radians(a1), math.radians(a2))
                mk = (T[:3, :3] @ (np.asarray(s.markers0) + z).T).T + T[:3, 3] - z
                longest = max(longest, float(np.linalg.norm(mk[:, None] - np.asarray(s.wire_exits), axis=-1).max()))
    fits = sorted(float(c["range_mm"]) for c in cat.values() if c["model"].startswith("POSIWIRE WS31C")
                  and float(c["range_mm"]) >= longest + 20.0 and float(c["mass_g"]) <= 150.0)
    assert fits and float(cat[chosen]["range_mm"]) == fits[0], (name, longest, chosen)
    # the sensors' M2.5 screws: 4 each
    assert sum(r["quantity"] for r in rows if r["item"].startswith("ISO 4762 socket head cap screw M2.5")) == 36
    # the meter's four M8 bolts and spacers (the same four move to the reconfigurable ring)
    assert sum(r["quantity"] for r in rows if r["item"].startswith("ISO 4762 socket head cap screw M8")) == 4
    assert any(r["item"].startswith("round spacer M8") and r["quantity"] == 4 for r in rows), [r["item"] for r in rows]


def test_the_identification_geometry_is_the_built_one(built):
    """The wire exits are holes of the sensor modules' floors at the exits' plane (their underside); the markers are
    the eyelets of the arcs (the geometry a recording is read with, M.built_sensor)."""
    name, rec, parts = built
    for config in CONFIGS:
        s = M.built_sensor(rec, config)
        ms = B.assembly_meshes(parts, config)
        base = trimesh.util.concatenate([m for n, m in ms if n.startswith("sensor_module")])
        assert abs(base.bounds[0][2] - M.EXIT_PLANE_Z) < 1e-6, (name, base.bounds)
        ex = np.asarray(s.wire_exits).reshape(-1, 3) + [0.0, 0.0, M.EXIT_PLANE_Z + 1.0]
        assert not base.contains(ex).any(), (name, config)
        ring = np.vstack([ex + [r * math.cos(a), r * math.sin(a), 0.0] for a in np.linspace(0, 2 * math.pi, 8, endpoint=False)
                          for r in (M.NOZZLE_HOLE_D / 2 + 1.0,)])
        assert base.contains(ring).mean() > 0.9, (name, config)
        arcs = trimesh.util.concatenate([m for n, m in ms if n.split("#")[0].endswith(("_a", "_b", "_c")) and _is_meter(n)])
        mk = np.asarray(s.markers0) + [0.0, 0.0, M.EXIT_PLANE_Z + 1.0]
        assert not arcs.contains(mk).any()
        around = np.vstack([mk + [3.0 * math.cos(a), 3.0 * math.sin(a), 0.0] for a in np.linspace(0, 2 * math.pi, 8, endpoint=False)])
        assert arcs.contains(around).all(), (name, config)
