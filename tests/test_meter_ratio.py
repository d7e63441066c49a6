"""docs/meter.md, "The meter on an enlarged base ring": a design whose robot base ring is larger than 0.8 x the
patient's meter module circle (Turmell-Bot section 2.3: robot radii = 0.8 x the meter's) gets its modules moved out
to r_b / 0.8, each along its own radius with its wire exits; a design within the ratio keeps the patient's meter.
Against the patient model (``build_ankle_model``) and the meter base's own cable screen."""
import numpy as np
import pytest
from designtool.cad import cable_screen as CS
from designtool.design import DesignOptions, build_design
from designtool.io.manifest import record_of
from designtool.patient.ankle import PatientSpec, build_ankle_model

from helpers import with_patients_meter

TALL = dict(robot_platform_radius_mm=132.5, robot_base_radius_mm=180.0, anchor_step_deg=5.0,
            anchor_angles_deg=((40.0, -170.0, 100.0, -50.0), (20.0, -150.0, 120.0, -70.0)))


@pytest.mark.parametrize("side", ["right", "left"])
def test_an_enlarged_base_ring_moves_the_modules_out(side):
    spec = PatientSpec(height_mm=1880.0, side=side)
    own = build_ankle_model(spec).sensor
    d = build_design(spec, DesignOptions(**TALL))
    s = d.model.sensor
    assert own.base_radius_mm < 180.0 / 0.8 - 50.0  # the case: the patient's circle (161 mm) inside the ratio's
    assert s.base_radius_mm == pytest.approx(225.0)
    r = np.hypot(s.module_centers[:, 0], s.module_centers[:, 1])
    assert np.allclose(r, 225.0)
    # each module along its own radius, its exits with it; the platform's markers untouched
    u_own = own.module_centers[:, :2] / np.linalg.norm(own.module_centers[:, :2], axis=1)[:, None]
    assert np.allclose(s.module_centers[:, :2] / r[:, None], u_own)
    assert np.allclose(s.wire_exits - s.module_centers[:, None, :], own.wire_exits - own.module_centers[:, None, :])
    assert np.array_equal(s.markers0, own.markers0) and s.platform_radius_mm == own.platform_radius_mm
    # the cables clear the meter base with the ratio's meter, and meet it with the patient's own
    assert CS.base_screen(record_of(d)) == ()
    assert CS.base_screen(record_of(with_patients_meter(d)))


def test_a_base_ring_within_the_ratio_keeps_the_patients_meter():
    spec = PatientSpec(height_mm=1750.0)
    own = build_ankle_model(spec).sensor
    for opts in (DesignOptions(), DesignOptions(robot_platform_radius_mm=110.0, robot_base_radius_mm=100.0)):
        s = build_design(spec, opts).model.sensor
        assert s.base_radius_mm == own.base_radius_mm
        assert np.array_equal(s.module_centers, own.module_centers) and np.array_equal(s.wire_exits, own.wire_exits)
