"""Motor catalogue and choice (issue 22, item 1): every row has a source, the choice against a hand
calculation and a brute force over the CSV read with the standard library, a too-weak motor fails."""
import csv
import json
import math
import subprocess
import sys

import numpy as np
import pytest

from designtool.design import DesignOptions, build_design
from designtool.mechanism import actuation as A
from designtool.patient import anthropometry

CSV = anthropometry.DATA_DIR / "motors.csv"
KGFCM = 0.0980665


def _rows():
    with open(CSV, newline="") as f:
        return list(csv.DictReader(f))


def test_every_row_has_a_source_and_the_loader_converts_units():
    rows = _rows()
    assert len(rows) >= 6
    motors = A.load_motors()
    for r in rows:
        assert len(r["source"]) > 40 and r["assumptions"].strip(), r["name"]
        f = {"N*m": 1.0, "kgf*cm": KGFCM}[r["torque_unit"]]
        m = motors[r["name"]]
        assert math.isclose(m.stall_torque_nm, float(r["stall_torque"]) * f)
        assert math.isclose(m.rated_torque_nm, float(r["rated_torque"]) * f)
    kinds = {m.kind for m in motors.values()}
    assert {"smart servo", "geared DC motor + encoder", "stepper + planetary gearbox"} <= kinds


# The maker's figures, typed once here from their sources (not read from the package's CSV files):
# XM430-W350 N-T curve: no load 46 rpm at 12 V (ROBOTIS e-Manual XM430-W350 specifications); the measured curve
# ends at about 3.0 N*m, 5 rpm, 1.8 A (the e-Manual's Performance Graph as read in forum.robotis.com/t/5827).
XM430_CURVE = ((0.0, 46.0), (3.0, 5.0))
# The old rule (issue 22): the straight line from 46 rpm to the 4.1 N*m stall, the peak within 0.5 x stall.
XM430_STALL, XM430_N0, XM430_RATED = 4.1, 46.0, 4.1 / 5  # rated: ROBOTIS selection guide, ~20 % of stall


def _speed_on(curve, tau):
    """Hand interpolation on a list of points (standard library): None beyond the last point."""
    for (t0, n0), (t1, n1) in zip(curve, curve[1:]):
        if t0 <= tau <= t1:
            return n0 + (n1 - n0) * (tau - t0) / (t1 - t0)
    return None


def test_default_patient_against_a_hand_calculation():
    d = build_design()
    act = d.actuation
    # hand: motor torque = capstan x tension x pulley radius, capstan exp(0.04 * pi / 2), radius 10 mm
    cap = math.exp(0.04 * math.pi / 2)
    peak = cap * float(np.max(act.peak_tension_n)) * 0.010
    rms = cap * float(np.max(act.rms_tension_n)) * 0.010
    ch = act.motor_choice
    assert math.isclose(ch.torque_peak_nm, peak, rel_tol=1e-12) and math.isclose(ch.torque_rms_nm, rms, rel_tol=1e-12)
    # brute force over the CSV rows (standard library): lightest that passes; the XM430-W350 on its measured
    # curve (typed above), the others (no curve typed) on the straight line within 0.5 x stall
    speed = float(np.max(act.motor_speed_peak_rpm))
    ok = []
    for r in _rows():
        f = {"N*m": 1.0, "kgf*cm": KGFCM}[r["torque_unit"]]
        stall, rated = float(r["stall_torque"]) * f, float(r["rated_torque"]) * f
        if r["name"] == "dynamixel-xm430-w350":
            n_at, limit = _speed_on(XM430_CURVE, peak), XM430_CURVE[-1][0]
        else:
            n_at, limit = float(r["no_load_speed_rpm"]) * (1 - peak / stall), 0.5 * stall
        if rated >= rms and limit >= peak and n_at is not None and n_at >= speed:
            ok.append((float(r["mass_g"]), r["name"]))
    assert ch.motor.name == min(ok)[1] == "dynamixel-xm430-w350"
    # the XM430-W350 by hand: rated 0.82 N*m, peak within 3.0 N*m, 46 - 41 / 3 x peak rpm on the measured curve
    n_hand = 46.0 - 41.0 / 3.0 * peak
    assert 0.82 >= rms and 3.0 >= peak and n_hand >= speed
    assert math.isclose(ch.verdict.speed_at_peak_rpm, n_hand, rel_tol=1e-12)
    c = {c.name: c for c in d.checks}["motor_capacity"]
    assert c.passed and math.isclose(c.limit, 3.0) and "dynamixel-xm430-w350" in c.detail and "N-T curve" in c.detail
    # supply: 12 V x sum of 2.3 A x tau_i / 4.1
    assert math.isclose(ch.electrical_peak_w, 12 * sum(2.3 * t / 4.1 for t in act.motor_torque_peak_nm))


def test_the_measured_curve_interpolated_never_extrapolated():
    m = A.load_motors()["dynamixel-xm430-w350"]
    assert m.curve == XM430_CURVE and "forum.robotis.com/t/5827" in m.curve_source
    # hand-computed points of the straight segment from (0, 46) to (3.0, 5)
    for tau, n in ((0.0, 46.0), (1.5, 25.5), (2.4, 13.2), (3.0, 5.0)):
        assert math.isclose(float(m.speed_at_rpm(tau)), n, rel_tol=1e-12), tau
    assert np.isnan(m.speed_at_rpm(3.0001)) and np.isnan(m.speed_at_rpm(np.inf))  # beyond the curve: not held
    # the old line would still give a speed there: 46 (1 - 3.2 / 4.1) = 10.1 rpm
    assert math.isclose(XM430_N0 * (1 - 3.2 / XM430_STALL), 10.098, abs_tol=1e-3)


def test_a_curve_of_several_points_from_a_file(tmp_path):
    from designtool.mechanism import drives

    p = tmp_path / "curves.csv"
    p.write_text("motor,torque_nm,speed_rpm,point,source\n" + "".join(
        f"m,{t},{n},p,a test curve\n" for t, n in ((0, 46), (1, 40), (2, 25), (3, 5))))
    c = drives.load_motor_curves(p)["m"]
    m = A.load_motors()["dynamixel-xm430-w350"]
    import dataclasses
    m2 = dataclasses.replace(m, curve=c.points)
    pts = ((0, 46), (1, 40), (2, 25), (3, 5))
    for tau, n in ((0.5, 43.0), (1.5, 32.5), (2.75, 10.0)):  # by hand
        assert math.isclose(float(m2.speed_at_rpm(tau)), n, rel_tol=1e-12) and math.isclose(_speed_on(pts, tau), n)
    assert np.isnan(m2.speed_at_rpm(3.2)) and m2.peak_limit_nm() == 3.0
    bad = tmp_path / "bad.csv"
    bad.write_text("motor,torque_nm,speed_rpm,point,source\nq,0,40,p,s\nq,1,45,p,s\n")
    with pytest.raises(ValueError, match="motor q: the points must"):
        drives.load_motor_curves(bad)


def test_the_new_rule_against_the_old_one():
    m = A.load_motors()["dynamixel-xm430-w350"]

    def old(rms, peak, speed):  # issue 22's rule, by hand
        return XM430_RATED >= rms and 0.5 * XM430_STALL >= peak and XM430_N0 * (1 - peak / XM430_STALL) >= speed

    # peak 1.8 N*m at 23 rpm: the old line gives 25.8 rpm (passes), the measured curve 21.4 rpm (fails)
    assert old(0.5, 1.8, 23.0)
    ch = A.choose_motor([0.5], [1.8], [23.0], (m,))
    assert ch.motor is None and "below the speed needed" in ch.verdicts[0].why() and "21.4 rpm" in ch.verdicts[0].why()
    # peak 2.5 N*m at 10 rpm: beyond 0.5 x stall (old: fails), within the curve at 11.8 rpm (new: passes)
    assert not old(0.5, 2.5, 10.0)
    ch = A.choose_motor([0.5], [2.5], [10.0], (m,))
    assert ch.motor is m and math.isclose(ch.verdict.speed_at_peak_rpm, 46 - 41 / 3 * 2.5)
    # beyond the curve's last point: not held, whatever the speed
    ch = A.choose_motor([0.5], [3.2], [0.0], (m,))
    assert ch.motor is None and "beyond the measured curve" in ch.verdicts[0].why()
    # the RMS within the maker's continuous figure (1/5 of stall): 0.83 N*m fails
    assert A.choose_motor([0.83], [1.0], [1.0], (m,)).motor is None


def test_the_population_screen_uses_the_same_rule():
    from designtool.design import vectorized

    spec = vectorized.motor_spec(DesignOptions(actuation=A.ActuationOptions(motor="dynamixel-xm430-w350")))
    kt, kv = spec.torque_per_n, spec.rpm_per_mm
    peak_n = np.array([1.8, 2.5, 3.2, 1.0]) / kt
    arm = np.array([23.0, 10.0, 0.0, 1.0]) / kv
    ok, _ = vectorized.motor_verdicts(spec, np.full(4, 0.5) / kt, peak_n, arm)
    assert ok.tolist() == [False, True, False, True]


def test_cable_bend_against_the_makers_figure():
    # Loos & Co., "Pulley or Sheave Diameters": 7x7 critical minimum D:d 28:1, desirable 42:1; D at the groove
    d_mm = 3 / 64 * 25.4  # the default cable, 7x7 3/64 in
    ratio = (20.0 - d_mm) / d_mm
    assert math.isclose(ratio, 15.798, abs_tol=1e-3) and ratio < 28
    c = build_design().actuation.to_json()["cable_bend"]
    assert c["name"] == "cable_bend_radius" and not c["passed"] and math.isclose(c["value"], ratio, rel_tol=1e-9)
    assert c["limit"] == 28 and "FAILS" in c["detail"] and "34.5 mm" in c["detail"]
    from designtool.mechanism import drives

    cab = A.load_cables()["steel-7x7-3/64"]
    assert drives.cable_bend_check(cab, 29 * d_mm + 1e-9).passed and not drives.cable_bend_check(cab, 29 * d_mm - 1e-6).passed
    assert not drives.cable_bend_check(A.load_cables()["dyneema-3mm"], 100.0).passed  # no maker's figure typed


def test_a_too_weak_motor_fails_naming_why():
    d = build_design(options=DesignOptions(actuation=A.ActuationOptions(motor="dynamixel-xc430-w240")))
    c = {c.name: c for c in d.checks}["motor_capacity"]
    assert not c.passed and "rated torque below the RMS" in c.detail and "dynamixel-xc430-w240" in c.detail
    # 1.9 / 5 = 0.38 N*m rated against about 0.79 N*m RMS
    assert 0.38 < d.actuation.motor_choice.torque_rms_nm


def test_motor_file_and_bad_input(tmp_path):
    rows = _rows()
    p = tmp_path / "mine.csv"
    with open(p, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerow(next(r for r in rows if r["name"] == "dynamixel-xm540-w270"))
    d = build_design(options=DesignOptions(actuation=A.ActuationOptions(motor=str(p))))
    assert d.actuation.motor_choice.motor.name == "dynamixel-xm540-w270"
    with pytest.raises(ValueError, match="motor: 'nope' is not one of"):
        A.ActuationOptions(motor="nope").checked()
    bad = tmp_path / "bad.csv"
    bad.write_text(p.read_text().replace(",10.6,2.12,", ",1.0,2.12,"))
    with pytest.raises(ValueError, match="rated_torque .* exceeds stall_torque"):
        A.ActuationOptions(motor=str(bad)).checked()
    # the default choice keeps the ids of designs made before the motor field existed
    assert "motor" not in A.ActuationOptions().to_json()


def test_cli_motor_option():
    r = subprocess.run([sys.executable, "-m", "designtool.cli", "design", "--json", "--motor", "dynamixel-xm540-w150"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert doc["actuation"]["motor_choice"]["motor"]["name"] == "dynamixel-xm540-w150"
    r = subprocess.run([sys.executable, "-m", "designtool.cli", "design", "--motor", "nope"], capture_output=True, text=True)
    assert r.returncode == 2 and "motor" in r.stderr and "Traceback" not in r.stderr


def test_a_program_checks_its_speed_on_the_measured_curve():
    """The program's available speed at each sample's torque is the hand interpolation of the XM430-W350's
    measured curve (typed above); its motor_torque limit is the curve's last point."""
    from designtool.io.manifest import record_of
    from designtool.mechanism import program as P
    from designtool.sim import mujoco as S

    pr = S.program_for(record_of(build_design()), P.ProgramSpec("dorsiflexion", rom_share=0.25, speed_deg_s=14.0,
                                                                hold_s=0.2))
    tau = pr.motor_torque_nm
    hand = np.vectorize(lambda t: _speed_on(XM430_CURVE, t))(tau).astype(float)
    assert np.allclose(pr.motor_speed_avail_rpm, hand, rtol=1e-12, atol=0)
    c = {c.name: c for c in pr.checks}
    assert c["motor_speed"].passed and "curve" in c["motor_speed"].detail
    assert c["motor_torque"].limit == XM430_CURVE[-1][0] and "measured N-T curve" in c["motor_torque"].detail


def test_the_emulated_servo_slows_on_the_same_curve():
    import os

    from designtool.robot.emulator import Emulator

    m = A.load_motors()["dynamixel-xm430-w350"]
    e = Emulator([], motor=m)
    try:
        assert math.isclose(e._speed_share(1.5), 25.5 / 46.0, rel_tol=1e-12)  # (46 - 41 / 3 x 1.5) / 46, by hand
        assert e._speed_share(3.2) == 0.0  # beyond the measured curve: stalled
        line = Emulator([], stall_torque_nm=4.1)
        try:
            assert math.isclose(line._speed_share(1.5), 1 - 1.5 / 4.1)  # no motor: the old line
        finally:
            os.close(line._master), os.close(line._slave)
    finally:
        os.close(e._master), os.close(e._slave)


def test_the_speed_rule_pairs_torque_and_speed_pose_by_pose():
    """The speed a pose needs against the curve at that pose's torque (the maker's N-T curve is the operating
    envelope: a point (torque, speed) must lie under it). Two poses, one at 2.0 N*m needing 10 rpm, one at
    0.5 N*m needing 30 rpm: each is under the XM430-W350's curve (46 rpm at 0, 5 rpm at 3.0 N*m: 18.7 and
    39.2 rpm by hand), so the motor fits; the bound pairing the largest of each (2.0 N*m at 30 rpm) does not."""
    m = A.load_motors()["dynamixel-xm430-w350"]
    by_hand = lambda tau: 46.0 - 41.0 / 3.0 * tau  # noqa: E731
    assert by_hand(2.0) > 10.0 and by_hand(0.5) > 30.0 and by_hand(2.0) < 30.0
    paired = A.choose_motor([0.5], [2.0], [30.0], (m,), pose_torque_nm=[2.0, 0.5], pose_speed_rpm=[10.0, 30.0])
    assert paired.motor is m
    assert A.choose_motor([0.5], [2.0], [30.0], (m,)).motor is None
    # one pose above the curve is enough to fail: 1.5 N*m needing 26 rpm (25.5 rpm by hand)
    assert by_hand(1.5) < 26.0
    worse = A.choose_motor([0.5], [2.0], [30.0], (m,), pose_torque_nm=[2.0, 0.5, 1.5], pose_speed_rpm=[10.0, 30.0, 26.0])
    assert worse.motor is None and "below the speed needed" in worse.verdicts[0].why()
    # a pose without a distribution (NaN) counts at the peak torque
    nan = A.choose_motor([0.5], [2.0], [30.0], (m,), pose_torque_nm=[float("nan"), 0.5], pose_speed_rpm=[12.0, 30.0])
    assert nan.motor is m and A.choose_motor([0.5], [2.0], [30.0], (m,), pose_torque_nm=[float("nan"), 0.5],
                                             pose_speed_rpm=[20.0, 30.0]).motor is None


def test_batched_exact_motor_verdicts_equal_the_patient_by_patient_ones(monkeypatch):
    """Issue 32: ``motor_capacity`` resolves the verdicts its bounds leave open with the exact tension
    distributions of many patients at once; on a sample where most are open (the XM430-W350 forced on a 21 mm
    pulley) every verdict and peak torque equals the patient-by-patient computation (one patient per batch, the
    loop it replaced), and the exact path is taken."""
    from designtool.design import vectorized
    from designtool.mechanism import envelope
    from designtool.patient import population
    from designtool.population import sizing

    p = population.load_population("us-adults").sample(400, 3)
    size = sizing.PrintedSize.scaled(1700.0, "M")
    o = DesignOptions(actuation=A.ActuationOptions(motor="dynamixel-xm430-w350", pulley_mm=21.0))
    calls = []
    real = envelope.hold_envelope
    monkeypatch.setattr(vectorized._envelope, "hold_envelope", lambda Am, *a: calls.append(len(Am)) or real(Am, *a))
    batched = sizing.accommodation(size, p, o, grid_n=7)
    n_batched = len(calls)
    monkeypatch.setattr(vectorized, "_EXACT_POSES", 1)  # one patient per batch
    single = sizing.accommodation(size, p, o, grid_n=7)
    j = batched.check_names.index("motor_capacity")
    assert len(calls) - n_batched >= 20 and n_batched < len(calls) - n_batched  # exact verdicts, fewer batches
    assert np.array_equal(batched.passed, single.passed)
    assert np.array_equal(batched.values[:, j], single.values[:, j], equal_nan=True)
    assert 0 < batched.passed[:, j].sum() < len(p)


def test_the_rated_cap_gives_the_verdicts_of_the_motor_rule():
    """Issue 32: ``motor_capacity`` decides its RMS bounds from one pass over the motors (the largest rated torque
    among those whose peak and speed rules pass); on random demands over the catalogue (near every motor's
    figures, NaN poses, unheld peaks) the verdicts equal ``motor_verdicts`` (each motor's ``motor_fits``)."""
    from designtool.design import vectorized

    spec = vectorized.motor_spec(DesignOptions())
    rng = np.random.default_rng(5)
    n, G = 4000, 9
    kt, kv = spec.torque_per_n, spec.rpm_per_mm
    rated = np.array([m.rated_torque_nm for m in spec.motors])
    rms = rng.choice(rated, n) * rng.uniform(0.8, 1.2, n) / kt
    pose = rng.uniform(0.0, 1.6, (n, G)) * rng.uniform(0.2, 1.0, (n, 1)) / kt
    pose[rng.random((n, G)) < 0.05] = np.nan  # a pose held at no corner
    peak = np.nanmax(np.where(np.isfinite(pose), pose, 0.0), 1) * rng.choice([1.0, 1.0, 1.1], n)
    peak[rng.random(n) < 0.02] = np.nan
    parm = rng.uniform(0.0, 40.0, (n, G)) * rng.uniform(0.2, 1.0, (n, 1)) / kv
    arm = parm.max(1)
    ref, tq = vectorized.motor_verdicts(spec, rms, peak, arm, pose, parm)
    cap, tq2, fin = vectorized.motor_rated_cap(spec, peak, arm, pose, parm)
    assert np.array_equal(ref, vectorized._capped(spec, cap, fin, rms)) and np.array_equal(tq, tq2, equal_nan=True)
    assert 0.2 < ref.mean() < 0.8  # both verdicts well represented
