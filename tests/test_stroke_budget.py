"""The stroke budget is what the printed drum and actuator unit carry (issue 30: docs/actuation.md "The stroke
budget"): the drum's groove is generated from the design's own stroke, so a stroke past the earlier 100 mm
budget must still give a drum whose printed groove holds it, a unit that fits the bed, passes the mesh and
strength checks, and keeps the fleet angle. Measured on a design with a 142.7 mm stroke (the tall sizes'
132.5 / 180 mm rings over a wider ROM, an X430 servo): the groove's turns counted on the drum's mesh
(a probe through the groove band), the unit's parts on the MK3S bed, the fleet angle from the drum's groove and
the Bowden stop."""
import math

import numpy as np
import pytest

from designtool.cad import actuator_checks, geometry as g, printers, strength
from designtool.cad.parts import actuator as AC
from designtool.design import DEFAULT_MAX_STROKE_MM, DesignOptions, build_design
from designtool.io.manifest import record_of
from designtool.mechanism import loads
from designtool.patient.ankle import PatientSpec
from helpers import assert_actuator_parts_print


@pytest.fixture(scope="module")
def rec():
    # the earlier 5 / 3 N*m therapy box, so that an X430 (the family with a printed unit) carries the long stroke
    o = DesignOptions(rom_deg={"talocrural": (-25.0, 25.0), "subtalar": (-18.0, 18.0)}, robot_platform_radius_mm=132.5,
                      robot_base_radius_mm=180.0, max_stroke_mm=DEFAULT_MAX_STROKE_MM,
                      load_case=loads.LoadCase(therapy_torque_nm=(5.0, 3.0)))
    return record_of(build_design(PatientSpec(height_mm=1900.0), o))


def _stroke(rec):
    c = rec.document["cables"]
    return float(max(np.asarray(c["max_length_mm"]) - np.asarray(c["min_length_mm"])))


def test_the_budget_is_past_the_long_strokes_and_the_check_can_fail(rec):
    stroke = _stroke(rec)
    assert 130.0 < stroke <= DEFAULT_MAX_STROKE_MM  # a stroke well past the earlier 100 mm budget, within this one
    chk = {c["name"]: c for c in rec.document["checks"]}["stroke_within_limits"]
    assert chk["passed"] and abs(chk["value"] - stroke) < 1e-9
    d = build_design(PatientSpec(height_mm=1900.0), DesignOptions(
        rom_deg={"talocrural": (-25.0, 25.0), "subtalar": (-18.0, 18.0)}, robot_platform_radius_mm=132.5,
        robot_base_radius_mm=180.0, max_stroke_mm=stroke - 1.0))
    assert not {c.name: c for c in d.checks}["stroke_within_limits"].passed


def test_the_printed_groove_holds_the_long_stroke(rec):
    motor, drum, cable_d, _ = AC.record_parts(rec)
    geo = AC.drum_geometry(drum, cable_d)
    stroke = _stroke(rec)
    assert 2 * math.pi * geo.winding_r * geo.working_turns >= stroke
    part = AC.drum_part(rec)
    x0 = geo.root_r + 0.3 * geo.cable_d  # a thin probe along z through the groove band meets the helix once per turn
    probe = g.box([x0 - 0.05, -0.05, AC.HUB_T_MM + 0.5], [x0 + 0.05, 0.05, AC.HUB_T_MM + geo.groove_h - 0.5])
    turns_on_mesh = len((part.solid ^ probe).decompose()) - 1
    assert abs(turns_on_mesh - geo.turns) <= 0.5 + 1e-9
    assert turns_on_mesh - geo.safety_wraps >= stroke / (math.pi * drum.diameter_mm) - 0.5


def test_the_long_stroke_unit_prints_and_keeps_its_fleet_angle(rec):
    printer = printers.get_printer()
    assert assert_actuator_parts_print(rec, printer)
    assert strength.strength_check(AC.strength(rec, printer))["passed"]
    fleet = actuator_checks._fleet(rec)
    assert fleet.passed, fleet.detail
