"""The sole plates' lap steps against the post notches (``foot._lap_cusps``, issue 30's leftover): where a notch's
round end crosses the step, the half-thickness layer met the notch at a sharp angle and left a knife edge that the
mesh's sampled wall check found in one build and not in another (0.074 mm in the woman P5's first offer of
``design --optimize``, after the parts' screen had passed it). Measured on every face of the mesh (not the build's
128 samples), with manifold3d's ray cast as ``mesh.min_wall_mm`` measures."""
import pytest

from designtool.cad import geometry as g, hardware as hw, mesh as M
from designtool.cad.parts import foot
from designtool.design import DesignOptions, build_design
from designtool.io.manifest import record_of
from designtool.patient.ankle import PatientSpec

# the woman P5's first offer of `design --optimize` at the stop of 2026-12-25 (MK3S): its fore plate's notch for
# cable 4 crosses the lap step at x = 66 mm
P5_OFFER = DesignOptions(robot_platform_radius_mm=132.5, robot_base_radius_mm=180.0,
                         anchor_angles_deg=((35.0, -130.0, 135.0, -20.0), (50.0, -145.0, 150.0, -35.0)))


def _all_faces_wall(spec):
    mesh, solid = g.mesh_and_solid(spec.solid)
    return M.min_wall_mm(mesh, samples=len(mesh.faces), solid=solid)


@pytest.fixture(scope="module")
def p5_record():
    return record_of(build_design(PatientSpec(sex="female", percentile=5), P5_OFFER))


@pytest.mark.parametrize("part", ["sole_plate_fore", "sole_plate_heel"])
def test_no_knife_edge_where_a_notch_crosses_the_lap_step(p5_record, part):
    spec = getattr(foot, part)(p5_record)
    assert _all_faces_wall(spec) >= hw.MIN_WALL_MM - 1e-3
    mesh, _ = g.mesh_and_solid(spec.solid)
    assert mesh.is_watertight and mesh.body_count == 1


def test_without_the_cusps_cut_the_knife_edge_is_there(p5_record, monkeypatch):
    """The same plate with the cut switched off: the 0.07 mm wall the build's check found (the test can fail)."""
    import manifold3d as m3

    monkeypatch.setattr(foot, "_lap_cusps", lambda *a, **k: m3.Manifold())
    assert _all_faces_wall(foot.sole_plate_fore(p5_record)) < 0.5


def test_default_plates_keep_their_walls_and_volume():
    """The default patient's plates: no notch crosses a step sharply, so nothing is cut and the walls stand."""
    rec = record_of(build_design())
    for fn in (foot.sole_plate_fore, foot.sole_plate_heel):
        spec = fn(rec)
        assert _all_faces_wall(spec) >= hw.MIN_WALL_MM - 1e-3
        sg, _, _, _, notches, _ = foot._fore_features(rec)
        cut = foot._lap_cusps(notches, sg.lap, +1, -1.0, hw.SOLE_T / 2)
        assert cut.volume() == 0.0
