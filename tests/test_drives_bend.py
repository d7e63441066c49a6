"""The cable maker's bend rule on the drum and at the platform-end exit (issue 27, docs/actuation.md section 4),
against the maker's figures typed here once with their source, independently of the code under test:

* Loos & Co. Cableware, "Pulley or Sheave Diameters" (loosco.com): the minimum tread diameter of a pulley over
  the cable's diameter, D:d: 6x7 / 7x7 desirable 42:1, critical 28:1; 6x19 / 7x19 desirable 24:1, critical 18:1;
  D is the pulley's diameter at its groove (the tread), so the seated cable's centre runs on ``D + d``;
* the cables' diameters and breaking strengths read from anthropometry/cables.csv with the csv module;
* the motors' stall torques typed from the ROBOTIS e-Manual (XM430-W350 4.1 N*m, XM540-W150 7.3 N*m at 12 V) and
  the continuous rating of 20 % of stall (ROBOTIS selection guide, docs/actuation.md section 1).

What is measured: the smallest drum that passes for each cable (a brute force over 0.1 mm steps), the cable choice
on a drum (a brute force over the catalogue), what the bend-rule drum asks of the motors (torque = tension x the
seated radius), and that drum printed: the seated radius measured on its STL, its groove and the fleet angle.
"""
import csv
import dataclasses
import math
import pathlib

import numpy as np
import pytest

from designtool.cad import actuator_checks as ACK
from designtool.cad import geometry as g
from designtool.cad.parts import actuator as AC
from designtool.design import DesignOptions, build_design
from designtool.io.manifest import record_of
from designtool.mechanism import actuation as A
from designtool.mechanism import cables as C
from designtool.mechanism import drives as D

ROOT = pathlib.Path(__file__).resolve().parents[1]
LOOS = {"7x7": (42.0, 28.0), "7x19": (24.0, 18.0)}  # (desirable, critical) minimum tread D:d, Loos & Co.
STALL_NM = {"dynamixel-xm430-w350": 4.1, "dynamixel-xm540-w150": 7.3}  # ROBOTIS e-Manual, 12 V
RATED_SHARE = 0.2  # ROBOTIS: continuous torque about 20 % of stall
_TO_MM = {"in": 25.4, "mm": 1.0}
_TO_N = {"lbf": 4.4482216152605, "kgf": 9.80665, "N": 1.0}


def _catalogue():
    """{name: (construction, diameter mm, breaking N)} from anthropometry/cables.csv, read here."""
    with open(ROOT / "anthropometry" / "cables.csv", newline="") as f:
        return {r["name"]: (r["construction"], float(r["diameter"]) * _TO_MM[r["diameter_unit"]],
                            float(r["breaking_strength"]) * _TO_N[r["strength_unit"]]) for r in csv.DictReader(f)}


def _passes(construction, d_mm, winding_mm):
    return construction in LOOS and (winding_mm - d_mm) / d_mm >= LOOS[construction][1]


def test_the_rule_is_the_makers_figure_and_the_smallest_drum_is_found_by_brute_force():
    rows = D.load_cable_bend()
    assert {k: (v.desirable_min_ratio, v.critical_min_ratio) for k, v in rows.items()} == LOOS
    cat = _catalogue()
    cables = C.load_cables()
    for name, (con, d_mm, _) in cat.items():
        drum = D.bend_drum_mm(cables[name])
        if con not in LOOS:
            assert drum is None and not D.cable_bend_check(cables[name], 100.0).passed
            continue
        # brute force: the first multiple of 0.1 mm on which the tread passes
        first = next(k / 10 for k in range(10, 2000) if _passes(con, d_mm, k / 10))
        assert drum == pytest.approx(first, abs=1e-9), name
        assert D.cable_bend_check(cables[name], drum).passed
        assert not D.cable_bend_check(cables[name], round(drum - 0.1, 6)).passed
    # the thinnest cited 7x19 (MIL-W-83420, 1/16 in) needs 19 x 1.5875 = 30.16 mm: a 30.2 mm drum
    assert D.bend_drum_mm(cables["steel-7x19-1/16"]) == 30.2
    # today's default drum and cable fail, and the detail names the drum that would pass
    c = D.cable_bend_check(cables["steel-7x7-3/64"], 20.0)
    assert not c.passed and "FAILS" in c.detail and "34.6 mm" in c.detail


def test_the_cable_choice_on_a_drum_takes_only_a_cable_that_bends_on_it():
    cat = _catalogue()
    cables = C.load_cables()
    need = build_design().actuation.required_breaking_n  # safety factor x the peak motor-side tension
    for drum in (20.0, 30.1, 30.2, 34.6, 46.1, 60.4):
        ok = [(d, b, n) for n, (con, d, b) in cat.items() if b >= need and _passes(con, d, drum)]
        want = min(ok)[2] if ok else None
        got = C.choose_cable(need, cables, winding_diameter_mm=drum)
        assert (got.name if got else None) == want, drum
    assert C.choose_cable(need, cables, winding_diameter_mm=20.0) is None  # no cable of the table bends on 20 mm
    assert C.choose_cable(need, cables).name == "steel-7x7-3/64"  # without a drum: the thinnest strong enough
    cab, drum = C.bend_rule_drum(need, cables)
    assert (cab.name, drum) == ("steel-7x19-1/16", 30.2)


@pytest.fixture(scope="module")
def bend_design():
    """The default patient on the bend-rule drum: the 7x19 1/16 in cable on a 30.2 mm winding diameter."""
    return build_design(options=DesignOptions(actuation=A.ActuationOptions(pulley_mm=30.2, cable="steel-7x19-1/16")))


def test_what_the_bend_rule_drum_asks_of_the_motors(bend_design):
    act = bend_design.actuation
    j = act.to_json()
    assert j["cable_bend"]["passed"] and j["cable_bend"]["limit"] == 18.0
    r_m = 30.2 / 2 / 1000.0  # the seated cable's centre
    c = j["settings"]["capstan_factor"]
    rms = c * max(act.rms_tension_n) * r_m  # torque = motor-side tension x the seated radius
    peak = c * max(act.peak_tension_n) * r_m
    assert rms == pytest.approx(act.motor_choice.torque_rms_nm, rel=1e-9)
    assert peak == pytest.approx(act.motor_choice.torque_peak_nm, rel=1e-9)
    # the XM430-W350 (the printable servo) does not carry it: RMS above its continuous rating
    assert rms > RATED_SHARE * STALL_NM["dynamixel-xm430-w350"]
    assert rms <= RATED_SHARE * STALL_NM["dynamixel-xm540-w150"]
    assert act.motor_choice.motor.name == "dynamixel-xm540-w150" and bend_design.passed
    forced = build_design(options=DesignOptions(actuation=A.ActuationOptions(
        pulley_mm=30.2, cable="steel-7x19-1/16", motor="dynamixel-xm430-w350")))
    m = {k.name: k for k in forced.checks}["motor_capacity"]
    assert not m.passed and "rated torque below the RMS" in m.detail
    # the same demand on today's 20 mm drum: the XM430-W350's rated torque holds it (the 3.6 % margin of section 1)
    assert rms * 20.0 / 30.2 <= RATED_SHARE * STALL_NM["dynamixel-xm430-w350"]


def _x430_record(design):
    """The design's record with the X430 servo put in for the geometry (the only family whose drawing is typed)."""
    rec = record_of(design)
    m = A.load_motors()["dynamixel-xm430-w350"]
    doc = dict(rec.document)
    doc["actuation"] = dict(doc["actuation"], motor_choice=dict(doc["actuation"]["motor_choice"], motor=m.to_json()))
    return dataclasses.replace(rec, document=doc)


def test_the_bend_rule_drum_prints_on_its_seated_radius(bend_design):
    rec = _x430_record(bend_design)
    assert AC.refusal(record_of(bend_design)) is not None  # the XM540's unit is not printed: its drawing is not typed
    drum = next(s for s in AC.actuator_parts(rec) if s.name == "cable_drum")
    dm = g.to_trimesh(drum.solid)
    cd = _catalogue()["steel-7x19-1/16"][1]
    v = dm.vertices
    z0, z1 = AC.HUB_T_MM + 0.5, v[:, 2].max() - AC.FLANGE_T_MM - 0.5
    z1 = z0 + 0.6 * (z1 - z0)
    r = np.hypot(v[:, 0], v[:, 1])
    sel = (v[:, 2] > z0) & (v[:, 2] < z1) & (r > 6.0)
    root = float(r[sel].min())
    r_kin = rec.document["actuation"]["settings"]["pulley_mm"] / 2
    assert r_kin == 15.1 and abs(root + cd / 2 - r_kin) / r_kin <= 0.005, (root, cd)
    # the tread (root) diameter against the maker's critical 18:1, measured on the mesh
    assert 2 * root / cd >= LOOS["7x19"][1] - 1e-3
    # the groove prints without support: no face between root and core faces down steeper than 45 deg
    c = dm.triangles_center
    rc = np.hypot(c[:, 0], c[:, 1])
    band = (rc < root + 0.75 * cd + 0.05) & (rc > root - 0.01) & (c[:, 2] > AC.HUB_T_MM) & (
        c[:, 2] < v[:, 2].max() - AC.FLANGE_T_MM)
    # (45.1 deg: the float32 slivers where the 45 deg roof meets the faceted core lean 45.02 deg)
    assert band.sum() > 100 and not np.any(dm.face_normals[band, 2] < -math.sin(math.radians(45.1)))
    fleet = ACK._fleet(rec)
    assert fleet.passed and fleet.value <= 2.0
    # finding: the larger drum raises the torque, and with it the Oldham tongues' friction on the X430's horn
    radial = ACK._radial(rec)
    assert not radial.passed and radial.value > 1.0


def test_the_platform_exit_fairlead_is_sized_by_the_same_rule():
    cables = C.load_cables()
    for name, (con, d_mm, _) in _catalogue().items():
        f = D.fairlead(cables[name])
        if con not in LOOS:
            assert f is None
            continue
        R = LOOS[con][1] * d_mm / 2  # the tread radius the cable bears on: D / 2
        a = math.radians(D.EXIT_TURN_DEG)
        assert (f.tread_r_mm, f.length_mm, f.flare_mm) == pytest.approx((R, R * math.sin(a), R * (1 - math.cos(a))))
    f = D.fairlead(cables["steel-7x19-1/16"])
    assert f.tread_r_mm == pytest.approx(14.2875) and f.flare_mm == pytest.approx(1.914, abs=1e-3)
