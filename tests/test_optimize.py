"""Optimal synthesis (issue 21, docs/optimize.md) against independent truth: a brute force over radii and
hole pairs with ``build_design`` itself (the vertex solver, the per-design checks), an LP per pose-corner
written here (scipy's HiGHS, not the project's enumeration), the mirror of a left foot, byte-identical
CLI output and the heuristic's note."""
import dataclasses
import itertools
import json
import subprocess
import sys

import numpy as np
import pytest
from scipy.optimize import linprog

from designtool.design import optimize
from designtool.core import chain
from designtool.design import DesignOptions, build_design
from designtool.mechanism import synthesis
from designtool.patient.ankle import PatientSpec

GEOMETRIC = ("force_closure", "equal_neutral_lengths", "no_singularity", "clearance", "coronal_arc_covers_rom",
             "stroke_within_limits")
SMALL = DesignOptions(grid_n=7)  # a coarse ROM grid keeps the brute force small
WOMAN50 = PatientSpec(sex="female", percentile=50)
LEFT_MAN = PatientSpec(sex="male", percentile=95, side="left")


def _geometric_ok(d):
    return all(c.passed for c in d.checks if c.name in GEOMETRIC)


def _printed_carries(d):
    """The motor rule of the search, by build_design's own path (size_actuators -> choose_motor, pose by pose):
    some motor with a printed unit (motor_geometry.csv read here) carries the design."""
    printed = _printed_motors()
    return any(v.passed for v in d.actuation.motor_choice.verdicts if v.motor.name in printed)


@pytest.fixture(scope="module")
def optimised():
    return {name: optimize.optimize_design(spec, SMALL) for name, spec in (("woman50", WOMAN50), ("left95", LEFT_MAN))}


def lp_peak(A, b, t_min):
    """min t s.t. A T = -b, t_min <= T_i <= t, by HiGHS (inf when infeasible)."""
    n = A.shape[1]
    r = linprog(np.r_[np.zeros(n), 1.0], A_ub=np.c_[np.eye(n), -np.ones(n)], b_ub=np.zeros(n),
                A_eq=np.c_[A, np.zeros(A.shape[0])], b_eq=-b, bounds=[(t_min, None)] * n + [(None, None)],
                method="highs", options={"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10})
    assert r.status in (0, 2), r.message
    return r.fun if r.status == 0 else np.inf


def independent_peak(d):
    """The required peak of a design re-derived here: at every grid pose the moment arms of the layout
    (A_ji = xi_j o $_i), the weight's moments from the foot's CoM moved by the PoE, the four box corners,
    and one LP per pose-corner."""
    L = d.layout
    n = d.options.grid_n
    t1, t2 = synthesis.rom_grid(d.options.rom_deg, n)
    A = np.swapaxes(L.moment_arms(t1, t2), -1, -2)  # (P, 2, 4)
    load = d.actuation.load
    c = chain.points_fast(L.tc.twist, L.st.twist, np.asarray(load.foot.com_mm)[None], t1, t2)[:, 0]
    F = load.foot.mass_kg * 9.81 * np.asarray(load.foot.gravity_dir)  # N (9810 mm/s^2 x kg / 1000)
    X = L.spatial_twists(t1, t2)  # (P, 2, 6) (omega, v)
    b = np.einsum("pji,pi->pj", X[..., :3], np.cross(c, F)) + np.einsum("pji,i->pj", X[..., 3:], F)
    a, s = (1000.0 * v for v in load.therapy_torque_nm)
    t_min = d.actuation.options.t_min_n
    return max(lp_peak(A[p], b[p] + np.array(k), t_min)
               for p in range(len(A)) for k in ((a, s), (a, -s), (-a, s), (-a, -s)))


def test_optimum_passes_and_beats_the_heuristic(optimised):
    r = optimised["woman50"]
    assert r.optimum.passed and not r.heuristic.passed  # the 50th-percentile woman: heuristic 160.9 N fails
    assert r.optimum.actuation.envelope.required_peak_n < r.heuristic.actuation.envelope.required_peak_n - 20
    step = r.hole_step_deg
    pp, bp = r.optimum.layout.anchor_angles_deg("pivot")
    tw = (pp - bp + 180.0) % 360.0 - 180.0  # twisted cables: each platform hole +-d from its base hole
    assert np.allclose(np.abs(tw), np.abs(tw[0]))  # one |d| for the four cables
    assert np.abs(tw[0]) <= r.options.max_twist_deg + 1e-9
    assert next(c for c in r.optimum.checks if c.name == "equal_neutral_lengths").passed
    assert np.ptp(r.optimum.neutral_lengths_mm) < 1e-6
    for v in (pp, bp):
        assert np.allclose(np.round(v / step) * step, v, atol=1e-6)  # on the hole grid


def test_twist_zero_is_the_radial_search(optimised):
    """max_twist_deg 0: radial cables only (both holes of a cable at one angle), no better than with twist."""
    r0 = optimize.optimize_design(WOMAN50, SMALL, optimize.OptimizeOptions(max_twist_deg=0.0))
    pp, bp = r0.optimum.layout.anchor_angles_deg("pivot")
    assert np.allclose(pp, bp)
    assert (optimised["woman50"].optimum.actuation.envelope.required_peak_n
            <= r0.optimum.actuation.envelope.required_peak_n + 1e-9)


def test_unequal_twist_fails_equal_neutral_lengths():
    """The check can fail: platform holes offset by different |d| give unequal neutral lengths."""
    base = (30.0, -150.0, 120.0, -60.0)
    d = build_design(WOMAN50, dataclasses.replace(SMALL, robot_platform_radius_mm=120.0, robot_base_radius_mm=120.0,
                                                  anchor_angles_deg=((40.0, -160.0, 120.0, -60.0), base)))
    assert not next(c for c in d.checks if c.name == "equal_neutral_lengths").passed
    ok = build_design(WOMAN50, dataclasses.replace(SMALL, robot_platform_radius_mm=120.0, robot_base_radius_mm=120.0,
                                                   anchor_angles_deg=((40.0, -160.0, 110.0, -50.0), base)))
    assert next(c for c in ok.checks if c.name == "equal_neutral_lengths").passed


def test_brute_force_over_radii_holes_and_twist_never_beats_the_optimiser(optimised):
    """Radii x line pairs (30 deg) x twist (0 and 30 deg, every sign pattern), each built and checked by
    build_design: the best design passing the geometric checks and carried by a motor with a printed unit (the
    search's motor rule, here by build_design's own verdicts) is never more than 0.5 N better than the optimiser's."""
    radii = (80.0, 120.0, 160.0)
    lines = np.arange(0.0, 180.0, 30.0)
    twists = [np.zeros(4)] + [sg * 30.0 * np.array(p) for p in optimize.TWIST_PATTERNS for sg in (-1, 1)]
    best = np.inf
    for rp, rb in itertools.product(radii, radii):
        for a, b in itertools.combinations(lines, 2):
            base = np.array((a, a + 180.0, b, b + 180.0))
            for tw in twists:
                row = lambda v: tuple(float((x + 180.0) % 360.0 - 180.0) for x in v)  # noqa: E731
                d = build_design(WOMAN50, dataclasses.replace(SMALL, robot_platform_radius_mm=rp, robot_base_radius_mm=rb,
                                                              anchor_angles_deg=(row(base + tw), row(base))))
                if _geometric_ok(d) and _printed_carries(d):
                    best = min(best, d.actuation.envelope.required_peak_n)
    o = optimised["woman50"].optimum
    assert _geometric_ok(o) and _printed_carries(o)
    assert np.isfinite(best)
    assert o.actuation.envelope.required_peak_n <= best + 0.5, (o.actuation.envelope.required_peak_n, best)


def test_brute_force_over_radii_and_hole_pairs_never_beats_the_optimiser(optimised):
    """Every radius pair of a coarse grid x every pair of lines through the pivot on a 30 deg grid, each
    built and checked by build_design: the best design passing the geometric checks and carried by a motor
    with a printed unit is never more than 0.5 N better than the optimiser's."""
    radii = (80.0, 120.0, 160.0)
    lines = np.arange(0.0, 180.0, 30.0)
    for name, spec in (("woman50", WOMAN50), ("left95", LEFT_MAN)):
        best = np.inf
        for rp, rb in itertools.product(radii, radii):
            for a, b in itertools.combinations(lines, 2):
                ang = tuple((v + 180.0) % 360.0 - 180.0 for v in (a, a + 180.0, b, b + 180.0))
                if spec.side == "left":
                    ang = tuple(-v for v in ang)
                d = build_design(spec, dataclasses.replace(SMALL, robot_platform_radius_mm=rp,
                                                           robot_base_radius_mm=rb, anchor_angles_deg=(ang, ang)))
                if _geometric_ok(d) and _printed_carries(d):
                    best = min(best, d.actuation.envelope.required_peak_n)
        o = optimised[name].optimum
        assert _geometric_ok(o) and _printed_carries(o)
        assert np.isfinite(best)
        assert o.actuation.envelope.required_peak_n <= best + 0.5, (name, o.actuation.envelope.required_peak_n, best)


def test_independent_lp_rederives_each_optimised_peak(optimised):
    for r in optimised.values():
        for d in (r.optimum, r.heuristic):
            assert abs(independent_peak(d) - d.actuation.envelope.required_peak_n) <= 1e-6


def test_headline_design_on_the_default_grid_passes_and_its_peak_rederives():
    r = optimize.optimize_design(WOMAN50)
    d = r.optimum
    assert d.passed and d.options.grid_n == synthesis.GRID_N
    assert abs(independent_peak(d) - d.actuation.envelope.required_peak_n) <= 1e-6


def test_left_foot_is_the_mirror_of_its_right_twin(optimised):
    left = optimised["left95"].optimum
    right = optimize.optimize_design(dataclasses.replace(LEFT_MAN, side="right"), SMALL).optimum
    pl, _ = left.layout.anchor_angles_deg("pivot")
    pr, _ = right.layout.anchor_angles_deg("pivot")
    assert np.allclose(pl, -pr, atol=1e-9)
    assert left.layout.robot_platform_radius_mm == right.layout.robot_platform_radius_mm
    assert abs(left.actuation.envelope.required_peak_n - right.actuation.envelope.required_peak_n) < 1e-6


def test_a_printed_size_keeps_its_radii_and_uses_its_holes():
    opts = dataclasses.replace(SMALL, robot_platform_radius_mm=70.0, robot_base_radius_mm=100.0, anchor_step_deg=5.0)
    r = optimize.optimize_design(WOMAN50, opts)
    L = r.optimum.layout
    assert (L.robot_platform_radius_mm, L.robot_base_radius_mm) == (70.0, 100.0)
    assert r.hole_step_deg == 10.0  # a 70 mm ring prints every second 5 deg hole (synthesis.ring_step_deg)
    pp, _ = L.anchor_angles_deg("pivot")
    assert np.allclose(np.round(pp / 10.0) * 10.0, pp, atol=1e-6)
    assert optimize._rank(r.optimum) <= optimize._rank(r.heuristic)


def test_unequal_holes_fail_the_equal_neutral_lengths_check():
    ang = (10.0, -170.0, 90.0, -90.0)
    d = build_design(WOMAN50, dataclasses.replace(SMALL, robot_platform_radius_mm=120.0, robot_base_radius_mm=120.0,
                                                  anchor_angles_deg=(ang, (20.0, -170.0, 90.0, -90.0))))
    c = {c.name: c for c in d.checks}["equal_neutral_lengths"]
    assert not c.passed and c.value > 1.0


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "designtool.cli", *args], capture_output=True, text=True)


def test_cli_optimize_json_is_strict_byte_identical_and_passes():
    """Two processes give the same bytes: the session's run of ``design --optimize --json`` (made once and read by the
    browser, app and assembly tests too, tests/_cli_support.py) and a fresh one here."""
    from _cli_support import cli as session_cli

    args = ("design", "--sex", "female", "--percentile", "50", "--optimize", "--json")
    a, b = session_cli(*args), _cli(*args)
    assert a.returncode == 0, a.stderr
    assert a.stdout == b.stdout
    doc = json.loads(a.stdout, parse_constant=lambda c: pytest.fail(f"non-strict JSON constant {c}"))
    assert all(c["passed"] for c in doc["checks"])
    o = doc["optimize"]
    assert o["optimum"]["passed"] and not o["heuristic"]["passed"]
    assert o["optimum"]["design_id"] == doc["design_id"]
    # the heuristic alone says what the optimiser's search finds (cheap: design checks, no parts: issue 30)
    h = _cli("design", "--sex", "female", "--percentile", "50", "--grid-n", "9")
    assert h.returncode == 0
    from designtool.batch import optimize_note

    note = optimize_note(WOMAN50, DesignOptions(grid_n=9))
    assert note.optimum.passed and "parts not built" in h.stderr
    assert f"finds a design passing every check at {note.optimum.actuation.envelope.required_peak_n:.1f} N" in h.stderr


def test_printer_option_on_design_and_sizes_is_checked_before_any_work():
    for args in (("design", "--optimize", "--printer", "no-such-printer"),
                 ("sizes", "--reconfigure", "--printer", "no-such-printer")):
        r = _cli(*args)
        assert r.returncode == 2 and "printer" in r.stderr and "Traceback" not in r.stderr, r.stderr
    r = _cli("design", "--printer", "prusa-mk4")  # without --optimize the printer has nothing to bound
    assert r.returncode == 2 and "printer" in r.stderr


def _structure_and_gravity(d, n):
    """On the n x n ROM grid of design ``d``: (t1, t2, A (P, 2, 4) the structure matrix from the layout's moment
    arms, bg (P, 2) the foot's weight as a load on the two axes (reciprocal product with the spatial twists),
    the load): the tests' own path to the statics, beside the envelope module's."""
    L = d.layout
    t1, t2 = synthesis.rom_grid(d.options.rom_deg, n)
    A = np.swapaxes(L.moment_arms(t1, t2), -1, -2)
    load = d.actuation.load
    c = chain.points_fast(L.tc.twist, L.st.twist, np.asarray(load.foot.com_mm)[None], t1, t2)[:, 0]
    F = load.foot.mass_kg * 9.81 * np.asarray(load.foot.gravity_dir)
    X = L.spatial_twists(t1, t2)
    bg = np.einsum("pji,pi->pj", X[..., :3], np.cross(c, F)) + np.einsum("pji,i->pj", X[..., 3:], F)
    return t1, t2, A, bg, load


def test_rms_tie_break_is_the_least_squares_min_peak_distribution():
    """Where the min-peak distribution is not unique, the reported one is the least-squares one: checked at
    every pose-corner of a coarse grid against scipy (linprog for t*, then SLSQP for min |T|^2 with
    A T = -b, t_min <= T <= t*)."""
    from scipy.optimize import minimize

    d = build_design(PatientSpec(), SMALL)
    t1, t2, A, bg, load = _structure_and_gravity(d, 7)
    e = d.actuation.envelope
    worst = 0.0
    for p in range(len(A)):
        for k, corner in enumerate(e.corners_nmm):
            b = bg[p] + corner
            t = lp_peak(A[p], b, 1.0)
            r = minimize(lambda x: x @ x, np.full(4, t), jac=lambda x: 2 * x, method="SLSQP",
                         constraints=[{"type": "eq", "fun": lambda x: A[p] @ x + b}], bounds=[(1.0, t + 1e-9)] * 4,
                         options={"ftol": 1e-15, "maxiter": 1000})
            worst = max(worst, float(np.abs(r.x - e.tensions_n[p, k]).max()))
    assert worst < 2e-3, worst  # N, on peaks of about 100 N: SLSQP's own convergence (1.004e-3 in one full run, under 1e-3 in others)


def test_population_file_digest_is_recorded(tmp_path):
    import hashlib

    from designtool.patient import population

    f = tmp_path / "mine.csv"
    f.write_text("population,quantity,sex,mean,sd,unit,source\n"
                 "clinic,female_share,all,1,,ratio,my clinic\nclinic,right_side_share,all,1,,ratio,my clinic\n"
                 "clinic,stature,female,160,5,cm,my clinic\n"
                 "clinic,foot_length_fraction,all,,0.005,ratio,my clinic\nclinic,foot_width_fraction,all,,0.002,ratio,x\n")
    doc = population.load_population(str(f)).to_doc()
    assert doc["file"] == {"name": "mine.csv", "sha256": hashlib.sha256(f.read_bytes()).hexdigest()}
    assert "file" not in population.load_population("us-adults").to_doc()


def test_sizes_out_writes_the_best_set_when_the_target_is_missed(tmp_path):
    out = tmp_path / "sz"
    r = _cli("sizes", "--population", "us-adults", "--samples", "60", "--seed", "1", "--grid-n", "5",
             "--target", "0.999", "--max-sizes", "1", "--out", str(out), "--json")
    assert r.returncode == 1 and "not reached" in r.stderr
    doc = json.loads((out / "sizes.json").read_text())
    assert doc["reached"] is False and doc == json.loads(r.stdout)
    assert doc["best_by_count"][0]["share"] == doc["share"]  # the figures agree
    assert sorted(p.name for p in out.iterdir()) == ["sizes.json"]  # no parts for a missed target


def test_reconfigurable_verdicts_recheck_with_build_design_both_ways():
    """Sampled verdicts of a reconfigurable size re-decided one by one: a fitted patient's recipe (size + hole
    setting) passes every check of build_design; for a patient not fitted, every setting of the library and
    the heuristic's holes fail; the optimiser with the size's radii (designtool design --optimize) passes
    every fitted patient too (it searches every hole; it may also fit some the library does not)."""
    from designtool.population import reconfigure, sizing
    from designtool.patient import population

    size = sizing.PrintedSize("T", 125.0, 125.0, 225.0, 275.0)
    lib = ((25.0, -145.0, 90.0, -80.0), (10.0, -165.0, 95.0, -80.0), (145.0, -35.0, 55.0, -125.0))
    rs = reconfigure.ReconfigurableSize(size, lib)
    p = population.load_population("us-adults").sample(80, 4)
    f = reconfigure.fit(rs, p, grid_n=5)
    opts = size.options(DesignOptions(), 5)
    inside = ~f.failed[:, 0]
    fitted, missed = np.flatnonzero(f.fits)[:5], np.flatnonzero(inside & ~f.fits)[:5]
    assert len(fitted) >= 3 and len(missed) >= 3
    for i in fitted:
        spec = p.spec(int(i))
        k = int(f.setting[i])
        if k == 0:
            d = build_design(spec, opts)
        else:
            ang = tuple(-v if spec.side == "left" else v for v in lib[k - 1])
            d = build_design(spec, dataclasses.replace(opts, anchor_angles_deg=(ang, ang)))
        assert d.passed, (i, d.failed_checks)
        assert optimize.optimize_design(spec, opts).optimum.passed
    for i in missed:
        spec = p.spec(int(i))
        for s in lib:
            ang = tuple(-v if spec.side == "left" else v for v in s)
            assert not build_design(spec, dataclasses.replace(opts, anchor_angles_deg=(ang, ang))).passed


def test_reconfigured_sizes_beat_the_scaled_sizes_on_the_same_sample(monkeypatch):
    from designtool.population import reconfigure, sizing
    from designtool.patient import population

    monkeypatch.setattr(reconfigure, "TRAIN_OPTIMISED", 2)  # a small training set keeps the test short
    monkeypatch.setattr(reconfigure, "TRAIN_SAMPLE", 40)
    pop = population.load_population("us-adults")
    kw = dict(grid_n=5, candidate_step_mm=150.0)
    plain = sizing.size_set(pop, 0.95, 1, 100, 2, **kw)
    rec = reconfigure.size_set(pop, 0.95, 1, 100, 2, **kw)
    assert rec.share > plain.share + 0.2
    assert rec.best_by_count[-1][1] == rec.share  # the figures agree
    again = reconfigure.size_set(pop, 0.95, 1, 100, 2, **kw)
    assert json.dumps(again.doc, sort_keys=True) == json.dumps(rec.doc, sort_keys=True)  # deterministic


def test_hole_search_fits_are_real_and_only_add():
    """The per-patient hole search only adds fits, and each added fit's own holes pass build_design."""
    from designtool.population import reconfigure, sizing
    from designtool.patient import population

    rs = reconfigure.ReconfigurableSize(sizing.PrintedSize("T", 125.0, 125.0, 225.0, 275.0),
                                        ((25.0, -145.0, 90.0, -80.0),))
    p = population.load_population("us-adults").sample(120, 5)
    a = reconfigure.fit(rs, p, grid_n=5)
    b = reconfigure.fit(rs, p, grid_n=5, search_rounds=3)
    assert np.all(b.fits[a.fits]) and b.fits.sum() > a.fits.sum()
    assert np.all(b.setting[b.fits & ~a.fits] == 2)  # the patient's own holes: after the library's one setting
    opts = rs.size.options(DesignOptions(), 5)
    for i in np.flatnonzero(b.fits & ~a.fits)[:3]:
        spec = p.spec(int(i))
        ang = tuple(float(-v if spec.side == "left" else v) for v in b.holes_deg[i])
        assert build_design(spec, dataclasses.replace(opts, anchor_angles_deg=(ang, ang))).passed


def test_batch_optimize_builds_the_optimum_with_the_heuristic_beside_it(tmp_path):
    csv = tmp_path / "p.csv"
    csv.write_text("patient_id,side,sex,percentile\nw50,right,female,50\n")
    args = ("batch", "--patients", str(csv), "--optimize", "--no-renders", "--quiet", "--out", str(tmp_path / "o"))
    r = _cli(*args)
    assert r.returncode == 0, r.stderr + r.stdout
    (m,) = list((tmp_path / "o" / "w50").glob("*/manifest.json"))
    doc = json.loads(m.read_text())
    o = doc["optimize"]
    assert o["optimum"]["passed"] and not o["heuristic"]["passed"] and o["optimum"]["design_id"] == doc["design_id"]
    assert all(c["passed"] for c in doc["checks"])
    again = _cli(*args)
    assert again.returncode == 0 and "up to date" in again.stdout  # same rows, same design and bytes
    # the rerun takes the built optimum of the same request (batch.run.built_optimum) without searching again;
    # another request, another bed, renders asked for, a changed file or a forged manifest is not taken for it
    from designtool.batch.run import built_optimum
    from designtool.cad import hardware as hw

    folder = tmp_path / "o" / "w50"
    heuristic_id = o["heuristic"]["design_id"]
    rec = built_optimum(folder, heuristic_id, hw.DEFAULT_BED_MM, renders=False)
    assert rec is not None and rec.design_id == doc["design_id"]
    assert built_optimum(folder, build_design(PatientSpec(sex="female", percentile=55)).design_id, hw.DEFAULT_BED_MM,
                         renders=False) is None
    assert built_optimum(folder, heuristic_id, (200.0, 200.0, 200.0), renders=False) is None
    assert built_optimum(folder, heuristic_id, hw.DEFAULT_BED_MM, renders=True) is None
    assert built_optimum(folder, heuristic_id, hw.DEFAULT_BED_MM, renders=False, validated=True) is None
    text = m.read_text()
    forged = json.loads(text)
    forged["optimize"]["settings"]["seeds"] = 3  # another search
    m.write_text(json.dumps(forged))
    assert built_optimum(folder, heuristic_id, hw.DEFAULT_BED_MM, renders=False) is None
    m.write_text(text)
    stl = next(m.parent.glob("*.stl"))
    stl.write_bytes(stl.read_bytes() + b" ")
    assert built_optimum(folder, heuristic_id, hw.DEFAULT_BED_MM, renders=False) is None


# -- the motor rule inside the search (issues 27, 30): independent recomputation -----------------
def _csv_rows(name):
    import csv

    from designtool.patient import anthropometry

    with open(anthropometry.DATA_DIR / name, newline="") as f:
        return list(csv.DictReader(f))


def _printed_motors():
    """Motor names whose family has a printed actuator unit (motor_geometry.csv, read with the standard library)."""
    return {m for r in _csv_rows("motor_geometry.csv") if r["printable"] == "yes" for m in r["motors"].split(";")}


def _maker(name):
    """(rated N*m, peak limit N*m, speed at a torque in rpm or None beyond the figures) from the CSV rows as typed:
    motor_curves.csv's points where the motor has some (interpolated, not held beyond the last), else the line
    from the no-load speed to stall within 0.5 x stall (docs/actuation.md, the stated derating)."""
    r = next(r for r in _csv_rows("motors.csv") if r["name"] == name)
    f = {"N*m": 1.0, "kgf*cm": 0.0980665}[r["torque_unit"]]
    stall, rated, n0 = float(r["stall_torque"]) * f, float(r["rated_torque"]) * f, float(r["no_load_speed_rpm"])
    pts = sorted((float(c["torque_nm"]), float(c["speed_rpm"])) for c in _csv_rows("motor_curves.csv") if c["motor"] == name)
    if pts:
        def speed(tau):
            if tau > pts[-1][0]:
                return None
            return float(np.interp(tau, [p[0] for p in pts], [p[1] for p in pts]))
        return rated, pts[-1][0], speed
    return rated, 0.5 * stall, lambda tau: n0 * max(0.0, 1.0 - tau / stall)


def independent_motor_demand(d):
    """Per pose of the design's grid, re-derived here: the min-peak tensions of every box corner (HiGHS LP for
    t*, then the least-squares distribution among them by SLSQP, the tie-break of the sizing), motor torque =
    capstan exp(mu wrap) x tension x drum radius; the cable speed from finite differences of the cable lengths,
    |dL/dtheta_j| x joint speed about TC or ST; (RMS N*m, peak N*m, per pose torque N*m, per pose rpm)."""
    from scipy.optimize import minimize

    L = d.layout
    n = d.options.grid_n
    t1, t2, A, bg, load = _structure_and_gravity(d, n)
    a, s = (1000.0 * v for v in load.therapy_torque_nm)
    o = d.actuation.options
    t_min = o.t_min_n
    T = np.full((len(A), 4, 4), np.nan)
    for p in range(len(A)):
        for k, corner in enumerate(((a, s), (a, -s), (-a, s), (-a, -s))):
            b = bg[p] + np.array(corner)
            lp = linprog(np.r_[np.zeros(4), 1.0], A_ub=np.c_[np.eye(4), -np.ones(4)], b_ub=np.zeros(4),
                         A_eq=np.c_[A[p], np.zeros(2)], b_eq=-b, bounds=[(t_min, None)] * 4 + [(None, None)],
                         method="highs")
            if lp.status != 0:
                continue
            t = lp.fun
            r = minimize(lambda x: x @ x, lp.x[:4], jac=lambda x: 2 * x, method="SLSQP",
                         constraints=[{"type": "eq", "fun": lambda x: A[p] @ x + b, "jac": lambda x: A[p]}],
                         bounds=[(t_min, t + 1e-9)] * 4, options={"ftol": 1e-13, "maxiter": 200})
            T[p, k] = r.x
    cap = float(np.exp(o.sheath_friction * np.radians(o.sheath_wrap_deg)))
    r_m = o.pulley_mm / 2000.0
    tq = cap * T * r_m
    h = 1e-6
    dL1 = (L.cable_lengths(t1 + h, t2) - L.cable_lengths(t1 - h, t2)) / (2 * h)  # (P, 4) mm/rad
    dL2 = (L.cable_lengths(t1, t2 + h) - L.cable_lengths(t1, t2 - h)) / (2 * h)
    v = np.maximum(np.abs(dL1), np.abs(dL2)).max(1) * np.radians(o.joint_speed_deg_s)  # (P,) mm/s
    rpm = v / (o.pulley_mm / 2.0) * 60.0 / (2 * np.pi)
    with np.errstate(invalid="ignore"):
        rms = float(np.nanmax(np.sqrt(np.nanmean(tq ** 2, axis=(0, 1)))))
    return rms, float(np.nanmax(tq)), np.nanmax(tq, axis=(1, 2)), rpm


def carried_by(demand, name, tol=1e-6):
    """The maker's figures of motor ``name`` carry the demand: RMS within rated, the peak within the limit, every
    pose's speed within the speed at that pose's torque (a relative tolerance for the LP's rounding)."""
    rms, peak, ptq, rpm = demand
    rated, limit, speed = _maker(name)
    if rms > rated * (1 + tol) or peak > limit * (1 + tol):
        return False
    return all(speed(t) is not None and speed(t) >= n * (1 - tol) for t, n in zip(ptq, rpm) if np.isfinite(t))


def test_the_optimum_s_printed_motor_carries_it_by_an_independent_path(optimised):
    """The search ranks candidates by "a motor with a printed unit carries it" (docs/optimize.md): each optimum's
    chosen motor has a printed unit and carries the demand re-derived here (LP tensions x drum radius,
    finite-difference cable speeds, against the maker's figures typed in the CSV files). The check can fail: the
    optimum the search found for the 50th-percentile man before the motor was in its objective (r 132.5 mm, holes
    of that run) needs more speed at its torque than either X430 gives."""
    printed = _printed_motors()
    assert printed and "dynamixel-xm540-w150" not in printed
    for name, r in optimised.items():
        d = r.optimum
        m = d.actuation.motor_choice.motor
        assert d.passed and m is not None and m.name in printed, (name, m)
        assert carried_by(independent_motor_demand(d), m.name), name
    old = build_design(PatientSpec(sex="male", percentile=50), dataclasses.replace(
        SMALL, robot_platform_radius_mm=132.5, robot_base_radius_mm=132.5,
        anchor_angles_deg=((20.0, -165.0, 85.0, -80.0), (15.0, -160.0, 90.0, -85.0))))
    demand = independent_motor_demand(old)
    assert not any(carried_by(demand, p) for p in printed)
    assert carried_by(demand, "dynamixel-xm540-w150")  # the motor that design got, which has no printed unit
    assert old.actuation.motor_choice.motor.name not in printed


def test_the_lazy_motor_rule_picks_the_move_the_full_scores_pick():
    """``Search.best_move`` applies the motor rule lazily (geometric scores first, then the motor in their order):
    from points where the motor rule rejects some moves, its move is the argmin of the full scores (every move
    evaluated with the motor rule), below any current score; without a motor rule the geometric argmin."""
    from designtool.design import search

    spec = PatientSpec(sex="male", percentile=50)
    o = SMALL.checked()
    pf = search.patient_frame(spec, o)
    s = search.Search(pf, o, optimize.OptimizeOptions(), motor="printed")
    free = search.Search(pf, o, optimize.OptimizeOptions())
    rejected = found = skipped = 0
    for rp, rb, ang in ((132.5, 132.5, (15.0, -160.0, 90.0, -85.0)), (120.0, 150.0, (10.0, -165.0, 90.0, -80.0)),
                        (100.0, 100.0, (30.0, -150.0, 120.0, -60.0)), (120.0, 120.0, (35.0, -140.0, 120.0, -50.0))):
        cur = s.make(rp, rb, np.radians(ang))
        moves = s.moves(cur, 8.0)
        full = s.run(moves, 7).score
        geo = s.run(moves, 7, motor=False).score
        rejected += int(np.sum(np.isfinite(geo) & ~np.isfinite(full)))
        k = int(np.argmin(full))
        skipped += int(np.isfinite(full[k]) and int(np.argmin(geo)) != k)  # the geometric best is not carried
        for cut in (np.inf, float(full[k]) + 1.0, float(full[k])):  # the last: nothing strictly below
            m, v = s.best_move(moves, {}, 7, cut)
            if np.isfinite(full[k]) and full[k] < cut - 1e-9:
                assert m == moves[k] and v == full[k]
                found += 1
            else:
                assert m is None
        m, v = free.best_move(moves, {}, 7, np.inf)
        assert m == moves[int(np.argmin(geo))]
    assert rejected >= 3 and found >= 2 and skipped >= 1  # the motor rule decides some moves, some are carried


def test_a_manifest_of_the_search_inside_the_screen_reads_back():
    """``design --optimize --out`` writes the optimiser's counts with ``screened`` (the search inside the parts'
    screen): ``build --design`` reads it back (the section recomputed from its inputs); a forged count is refused
    naming the field. Here the screen and the build constraint accept everything (cheap), so counts are made."""
    from designtool.design import optimize as O
    from designtool.io.manifest import check_manifest, design_to_doc, verified_doc

    res = O.optimize_design(PatientSpec(sex="female", percentile=50.0), DesignOptions(grid_n=9),
                            accept=lambda d: True, screen=lambda d: ())
    fc = res.accept
    assert fc["screened"] > 0 and fc["offered"] >= 1
    doc = json.loads(json.dumps(dict(check_manifest(design_to_doc(res.optimum)), optimize=O.result_doc(res))))
    assert verified_doc(doc)["optimize"]["further_constraint"] == fc
    bad = json.loads(json.dumps(doc))
    bad["optimize"]["further_constraint"]["screened"] = -1
    with pytest.raises(ValueError, match="optimize.further_constraint"):
        verified_doc(bad)
