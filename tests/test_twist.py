"""Twisted cables (issue 30) reach every consumer of a design: the manifest (round trip, id), the printed
rings' holes where the cables really run, the MuJoCo model (sites, the MuJoCo tendon lengths against the
design's neutral lengths: an independent physics engine) and the default build's bytes are untouched."""
import dataclasses

import numpy as np
import pytest

from designtool.design import DesignOptions, build_design
from designtool.io.manifest import design_to_doc, record_from_doc, record_of
from designtool.patient.ankle import PatientSpec

SPEC = PatientSpec(sex="female", percentile=50)
BASE = (20.0, -155.0, 100.0, -75.0)
TW = (-5.0, 5.0, -5.0, 5.0)
PLAT = tuple(b + t for b, t in zip(BASE, TW))
OPTS = DesignOptions(robot_platform_radius_mm=120.0, robot_base_radius_mm=140.0, anchor_angles_deg=(PLAT, BASE),
                     grid_n=7)


@pytest.fixture(scope="module")
def twisted():
    return build_design(SPEC, OPTS)


def test_twisted_design_keeps_equal_neutral_lengths_and_its_id_names_the_twist(twisted):
    assert next(c for c in twisted.checks if c.name == "equal_neutral_lengths").passed
    pp, bp = twisted.layout.anchor_angles_deg("pivot")
    assert np.allclose(pp - bp, TW)
    radial = build_design(SPEC, dataclasses.replace(OPTS, anchor_angles_deg=(BASE, BASE)))
    assert radial.design_id != twisted.design_id
    rec = record_from_doc(design_to_doc(twisted))  # the strict reader: id recomputed from the inputs
    assert rec.design_id == twisted.design_id
    assert np.allclose([a.platform_angle_about_pivot_deg for a in rec.anchors], PLAT)
    assert np.allclose([a.base_angle_about_pivot_deg for a in rec.anchors], BASE)


def test_ring_holes_sit_where_the_twisted_cables_run(twisted):
    from designtool.cad.parts import ring as ring_parts

    rec = record_of(twisted)
    for ring, angles, r in (("platform", PLAT, rec.radii.robot_platform), ("base", BASE, rec.radii.robot_base)):
        cuts = {c.name: c for c in ring_parts.ring_anchor_cuts(rec, r, "fixed", ring)}
        for k, a in enumerate(angles, 1):
            c = cuts[f"cable {k} hole"]
            assert np.allclose(c.p0, (r * np.cos(np.radians(a)), r * np.sin(np.radians(a))), atol=1e-9)


def test_mujoco_tendons_of_a_twisted_design_have_its_neutral_lengths(twisted):
    mujoco = pytest.importorskip("mujoco")
    from designtool.sim import mujoco as sim

    rec = record_of(twisted)
    m = mujoco.MjModel.from_xml_string(sim.export_mjcf(rec))
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    lengths = [d.ten_length[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_TENDON, f"cable{c}")] for c in range(1, 5)]
    assert np.allclose(np.array(lengths) * 1000.0, twisted.neutral_lengths_mm, atol=1e-3)
