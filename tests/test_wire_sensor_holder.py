"""The draw-wire sensor modules made from the sensor's drawing (issue 28; docs/meter.md, "The module"), checked on
the printed module meshes as the assembly places them, with the maker's figures typed here (not read from the
code): for each of the 9 wire exits, a WS31C housing placed on the exit (its wire on the exit's axis) is searched
over every orientation (0.5 deg steps, both hands) for one where its four M2.5 spacer-nut threads stand over
four clearance holes of the floor; there the housing stands in its pocket with clearance all round and located
by the walls, no two housings meet, the M2.5 screw of the BOM engages within the thread depth through the
floor as measured on the mesh, and the exit is the identification's wire exit on the floor's underside."""
import math
import re

import numpy as np
import pytest
import trimesh

from designtool.cad import build as B
from designtool.cad import export as E
from designtool.cad.parts import meter as M

from helpers import ten_build

# ASM POSIWIRE WS31C Analog Output, outline drawing and "Mounting with spacer nuts" (CAT-WS-E-09 / CAT-WS-US-09,
# dimensions in mm; how each is read: docs/meter.md): housing 56 wide, 31 deep, 59.5 high; the wire leaves the wire
# face at "Dimension X" 6.7 mm (ranges 250 and 500 mm) from a side and 16 mm from the back; 4x M2,5 - 5 deep,
# 47 apart along the width (4.5 from the sides), 23.4 apart across the depth (centred)
W, D, H = 56.0, 31.0, 59.5
EXIT_U, EXIT_V = 6.7, 16.0
HOLES = [(4.5, 3.8), (51.5, 3.8), (4.5, 27.2), (51.5, 27.2)]
THREAD_DEPTH, M25, M25_CLEARANCE = 5.0, 2.5, 2.9  # ISO 273 medium clearance for M2.5
MIN_CLEAR, LOCATED = 0.3, 1.2  # free at 0.3 mm from the housing on every side; a wall within 1.2 mm on every side


@pytest.fixture(scope="module", params=("default", "male_p95"))  # the 250 mm and the 500 mm range
def built(request):
    rec, parts = ten_build(request.param)
    return request.param, rec, parts


def _frame(e, phi, hand):
    eu = np.array([math.cos(phi), math.sin(phi)])
    ev = hand * np.array([-math.sin(phi), math.cos(phi)])
    return e - EXIT_U * eu - EXIT_V * ev, eu, ev


def _floor_top(mesh, xy, z0):
    """The first exit of material along a vertical ray from under the floor at ``xy``."""
    loc, _, _ = mesh.ray.intersects_location([[xy[0], xy[1], z0 - 1.0]], [[0.0, 0.0, 1.0]])
    z = np.sort(loc[:, 2])
    return float(z[1]) if len(z) >= 2 else None


def _inside_2d(mesh, z, pts):
    """(n,) bool: points ``pts`` (n, 2) inside the mesh's section at height ``z`` (trimesh's plane section, crossing
    number of a ray along +x against its segments)."""
    seg = trimesh.intersections.mesh_plane(mesh, [0.0, 0.0, 1.0], [0.0, 0.0, z])[:, :, :2]  # (m, 2, 2)
    a, b = seg[None, :, 0, :], seg[None, :, 1, :]
    p = np.asarray(pts, float)[:, None, :]
    straddle = (a[..., 1] > p[..., 1]) != (b[..., 1] > p[..., 1])
    with np.errstate(divide="ignore", invalid="ignore"):
        x = a[..., 0] + (p[..., 1] - a[..., 1]) * (b[..., 0] - a[..., 0]) / (b[..., 1] - a[..., 1])
    return (np.count_nonzero(straddle & (x > p[..., 0]), axis=1) % 2) == 1


def _seat(mesh, e, z0):
    """[(phi, hand)] of the housing orientations whose four threads stand over clearance holes of the floor: each
    axis out of the floor's material and a ring 0.8 mm outside the hole's radius in it (the floor's section)."""
    cand = [(phi, hand) for hand in (1.0, -1.0) for phi in np.radians(np.arange(0.0, 360.0, 0.5))]
    axes = []
    for phi, hand in cand:
        o, eu, ev = _frame(e, phi, hand)
        axes += [o + u * eu + v * ev for u, v in HOLES]
    axes = np.array(axes)
    r = M25_CLEARANCE / 2 + 0.8
    ring = np.array([[r * math.cos(a), r * math.sin(a)] for a in np.linspace(0, 2 * math.pi, 8, endpoint=False)])
    z = z0 + 1.0
    free = ~_inside_2d(mesh, z, axes).reshape(len(cand), 4).any(axis=1)
    idx = np.flatnonzero(free)
    if not len(idx):
        return []
    pts = (axes.reshape(len(cand), 4, 1, 2)[idx] + ring[None, None]).reshape(-1, 2)
    held = _inside_2d(mesh, z, pts).reshape(len(idx), -1).all(axis=1)
    return [cand[i] for i in idx[held]]


def _box_points(o, eu, ev, z_lo, grow, n=9):
    """Points on the four side faces of the housing grown by ``grow`` (mid heights) and on its top."""
    pts = []
    for t in np.linspace(0.05, 0.95, n):
        for z in np.linspace(z_lo + 2.0, z_lo + H - 2.0, 5):
            for p in (o + (t * W) * eu - grow * ev, o + (t * W) * eu + (D + grow) * ev,
                      o - grow * eu + (t * D) * ev, o + (W + grow) * eu + (t * D) * ev):
                pts.append([p[0], p[1], z])
    return np.array(pts)


def test_the_sensors_fit_the_printed_modules(built):
    name, rec, parts = built
    rows = E.bom(rec, parts)
    screw = [r for r in rows if r["item"].startswith("ISO 4762 socket head cap screw M2.5")]
    assert len(screw) == 1 and screw[0]["quantity"] == 36, [r["item"] for r in rows]
    L = float(re.search(r"M2\.5 x (\d+)", screw[0]["item"]).group(1))
    s = M.built_sensor(rec)
    exits = np.asarray(s.wire_exits).reshape(-1, 3) + [0.0, 0.0, M.EXIT_PLANE_Z]
    mods = [m for n, m in B.assembly_meshes(parts, "fixed") if n.startswith("sensor_module")]
    assert len(mods) == 3
    housings = []
    for e in exits:
        mesh = next(m for m in mods if np.all(m.bounds[0][:2] <= e[:2]) and np.all(e[:2] <= m.bounds[1][:2]))
        z0 = float(mesh.bounds[0][2])
        assert abs(e[2] - z0) < 1e-6, (name, e, z0)  # the identification's exit is on the floor's underside
        seats = _seat(mesh, e[:2], z0)
        assert seats, (name, e)
        # one seat (within the holes' clearance, +-1.5 deg): the housing's place is defined by its holes
        assert max(abs(((p - seats[0][0] + math.pi) % (2 * math.pi)) - math.pi) for p, _ in seats) < math.radians(3.0), seats
        phi, hand = seats[len(seats) // 2]
        o, eu, ev = _frame(e[:2], phi, hand)
        centre = o + (W / 2) * eu + (D / 2) * ev
        top = _floor_top(mesh, centre, z0)
        assert top is not None, (name, e)
        # the housing stands on the floor: free inside and 0.3 mm round it, a wall within 1.2 mm on every side
        inner = np.array([[*(o + u * eu + v * ev), z] for u in np.linspace(1, W - 1, 8) for v in np.linspace(1, D - 1, 5)
                          for z in np.linspace(top + 0.5, top + H - 0.5, 6)])
        assert not mesh.contains(inner).any(), (name, e)
        assert not mesh.contains(_box_points(o, eu, ev, top, MIN_CLEAR)).any(), (name, e, "no clearance")
        walls = mesh.contains(_box_points(o, eu, ev, top, LOCATED)).reshape(9, 5, 4)
        assert walls.any(axis=(0, 1)).all(), (name, e, "a side without a wall")
        assert top + H <= float(mesh.bounds[1][2]) + 1e-6, (name, "the housing stands out of its module")
        # the screws: through the floor as measured beside each hole, into the 5 mm threads by 1.5 d .. 5 mm
        for u, v in HOLES:
            p = o + u * eu + v * ev + 2.6 * eu * (1 if u < W / 2 else -1)
            t = _floor_top(mesh, p, z0) - z0
            assert 1.5 * M25 <= L - t <= THREAD_DEPTH, (name, L, t)
        # the wire exit: the housing's wire axis runs free through the floor, on a hole of the floor
        axis = np.array([[e[0], e[1], z] for z in np.linspace(z0 - 0.5, top + 0.5, 9)])
        assert not mesh.contains(axis).any(), (name, e)
        housings.append((o, eu, ev))
    # no two housings meet (points of each inside another's outline)
    for i, (o, eu, ev) in enumerate(housings):
        pts = np.array([o + u * eu + v * ev for u in np.linspace(0, W, 15) for v in np.linspace(0, D, 8)])
        for j, (o2, eu2, ev2) in enumerate(housings):
            if i != j:
                uu, vv = (pts - o2) @ eu2, (pts - o2) @ ev2
                assert not ((uu > 0) & (uu < W) & (vv > 0) & (vv < D)).any(), (name, i, j)
