"""The forefoot FSR pockets move clear of the anchor posts' notches (issue 30: large rings put posts under the
metatarsal heads, and the fixed pockets refused those hole settings). Measured on the fore plate's mesh with
vertical rays: the 20 mm pocket is there (its floor 1 mm under the top), a 2 mm band of full-thickness plate
surrounds it (bar its tail channel to the front), it lies within FSR_SHIFT_MAX_MM of its nominal place, and at
that nominal place a notch cuts through the plate (so the move was needed). The ten standard builds keep their
nominal pockets (their STL files unchanged)."""
import math

import numpy as np
import pytest

from designtool.cad import geometry as g, hardware as hw
from designtool.cad.parts import foot
from designtool.design import DesignOptions, build_design
from designtool.io.manifest import record_of
from designtool.patient.ankle import PatientSpec

# a tall size's ring (132.5 / 180 mm) with a post under each forefoot FSR's nominal place (found by a sweep of
# hole settings at H_s 1640 and 1760 mm: both refused with the fixed pockets)
CASES = {"h1760_radial": (1760.0, (10.0, -155.0, 110.0, -75.0), (10.0, -155.0, 110.0, -75.0)),
         "h1640_twisted": (1640.0, (20.0, -165.0, 100.0, -65.0), (10.0, -155.0, 110.0, -75.0))}


def _top_hits(mesh, pts):
    """z of the first surface a downward ray meets at each (x, y); nan where it meets none."""
    pts = np.asarray(pts, float)
    z0 = mesh.bounds[1][2] + 5.0
    origins = np.column_stack([pts, np.full(len(pts), z0)])
    loc, idx, _ = mesh.ray.intersects_location(origins, np.tile([0.0, 0.0, -1.0], (len(pts), 1)), multiple_hits=True)
    out = np.full(len(pts), np.nan)
    for z, i in zip(loc[:, 2], idx):
        out[i] = z if np.isnan(out[i]) else max(out[i], z)
    return out


def _disc(c, r, n=9):
    xs = np.linspace(-r, r, n)
    return [(c[0] + x, c[1] + y) for x in xs for y in xs if math.hypot(x, y) <= r]


def _band(c, r0, r1, skip_tail, n=48):
    return [(c[0] + r * math.cos(a), c[1] + r * math.sin(a)) for r in np.linspace(r0, r1, 3)
            for a in np.linspace(0, 2 * math.pi, n, endpoint=False)
            if not (skip_tail and math.cos(a) > 0 and abs(r * math.sin(a)) < hw.FSR_TAIL_W / 2 + 0.5)]


@pytest.fixture(scope="module", params=sorted(CASES))
def case(request):
    h, plat, base = CASES[request.param]
    o = DesignOptions(robot_platform_radius_mm=132.5, robot_base_radius_mm=180.0, anchor_step_deg=5.0,
                      anchor_angles_deg=(plat, base))
    rec = record_of(build_design(PatientSpec(height_mm=h), o))
    spec = foot.sole_plate_fore(rec)
    return rec, spec, g.to_trimesh(spec.solid)


def test_moved_pockets_keep_their_walls_on_the_mesh(case):
    rec, spec, mesh = case
    assert not spec.violations, spec.violations
    sg = foot.sole_geometry(rec)
    t = hw.SOLE_T
    r = hw.FSR_POCKET_D / 2
    moved = 0
    for i, (c, sy) in enumerate(zip(foot.forefoot_fsr_places(rec), (1, -1))):
        nominal = (sg.Lf - foot.FOREFOOT_FSR_BACK_MM, sy * sg.W / 4)
        shift = math.dist(c, nominal)
        assert shift <= foot.FSR_SHIFT_MAX_MM + 1e-9
        floor = _top_hits(mesh, _disc(c, r - 0.4))
        np.testing.assert_allclose(floor, t - hw.FSR_POCKET_DEPTH, atol=0.05, err_msg=f"FSR {i + 1}: no pocket floor")
        wall = _top_hits(mesh, _band(c, r + 0.3, r + hw.MIN_WALL_MM - 0.2, skip_tail=True))
        np.testing.assert_allclose(wall, t, atol=0.05, err_msg=f"FSR {i + 1}: the 2 mm wall round the pocket is cut")
        if shift > 0:
            moved += 1
            # the nominal place: a notch through the plate within the pocket and its wall
            at_nominal = _top_hits(mesh, _disc(nominal, r + hw.MIN_WALL_MM, n=25))
            assert np.isnan(at_nominal).any(), f"FSR {i + 1} moved {shift:.1f} mm though its nominal place is clear"
    assert moved >= 1


def test_the_same_setting_was_refused_with_fixed_pockets(case, monkeypatch):
    rec, _, _ = case
    monkeypatch.setattr(foot, "FSR_SHIFT_MAX_MM", 0.0)
    with g.no_solids():
        viol = foot.sole_plate_fore(rec).violations
    assert any("forefoot FSR" in v and "post notch" in v for v in viol), viol
