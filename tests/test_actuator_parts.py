"""Printed drums and actuator unit (issue 22, item 2): the project's mesh, bed-fit and strength checks on
the sizes the printable tests use (horn-mounted Dynamixels) and a tall patient with a D-shaft geared motor;
the groove holds the longest stroke plus the safety wraps."""
import math

import numpy as np
import pytest

from designtool.cad.parts import actuator as AC
from designtool.cad import geometry as g, printers, strength
from designtool.design import DesignOptions, build_design
from designtool.patient.ankle import PatientSpec
from designtool.io.manifest import record_of
from designtool.mechanism import actuation as A
from helpers import assert_actuator_parts_print


def _rec(spec=PatientSpec(), motor=None):
    return record_of(build_design(spec, DesignOptions(actuation=A.ActuationOptions(motor=motor))))


# the sizes of tests/test_cad.py that get an X430 servo (the only family whose drawing was read: issue 27)
CASES = [pytest.param(PatientSpec(sex="male", percentile=95.0), None, id="male_p95"),
         pytest.param(PatientSpec(sex="female", percentile=95.0), None, id="female_p95"),
         pytest.param(PatientSpec(height_mm=2000.0, side="left"), None, id="h2000_left")]


@pytest.mark.parametrize("spec,motor", CASES)
def test_parts_pass_mesh_bed_and_strength_checks(spec, motor):
    rec = _rec(spec, motor)
    printer = printers.get_printer()
    for part in assert_actuator_parts_print(rec, printer):
        assert part.placements and (part.purchased or part.name == "oldham_disc")
    res = AC.strength(rec, printer)
    assert {r.part for r in res} == {"cable_drum", "actuator_unit", "horn_coupler", "oldham_disc", "drum_bridge"}
    assert strength.strength_check(res)["passed"], [(r.what, r.safety_factor) for r in res]


def test_groove_holds_the_stroke_plus_wraps_and_winds_on_the_pulley():
    rec = _rec()
    motor, drum, cable_d, peaks = AC.record_parts(rec)
    geo = AC.drum_geometry(drum, cable_d)
    stroke = max(np.asarray(rec.document["cables"]["max_length_mm"]) - rec.document["cables"]["min_length_mm"])
    assert geo.winding_r == rec.document["actuation"]["settings"]["pulley_mm"] / 2
    assert geo.groove_length_mm >= stroke + geo.safety_wraps * 2 * math.pi * geo.winding_r
    assert 2 * math.pi * geo.winding_r * geo.working_turns >= stroke
    # the printed groove: a thin probe along z through the groove band at the winding radius (between the
    # groove bottom and the core surface) meets the helix once per turn: material pieces = crossings + 1
    part = AC.drum_part(rec)
    x0 = geo.root_r + 0.3 * geo.cable_d
    probe = g.box([x0 - 0.05, -0.05, AC.HUB_T_MM + 0.5], [x0 + 0.05, 0.05, AC.HUB_T_MM + geo.groove_h - 0.5])
    pieces = len((part.solid ^ probe).decompose())
    assert abs((pieces - 1) - geo.turns) <= 0.5 + 1e-9


def test_refused_motor_families_get_no_printed_unit():
    """The X540, Pololu 37D and NEMA 17 rows have no drawing figures: no parts, and the BOM says why."""
    rec = _rec(PatientSpec(sex="female", percentile=5.0))  # chooses the XM540-W150
    assert rec.document["actuation"]["motor_choice"]["motor"]["name"] == "dynamixel-xm540-w150"
    assert AC.actuator_parts(rec) == () and "X540" in AC.refusal(rec)
