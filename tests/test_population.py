"""Virtual populations, printed sizes and accommodation (docs/population.md).

Independent truths: ``build_design`` with the size's options re-checks sampled verdicts both ways;
the size chooser is compared with an exhaustive search; moments of the sample against the data files.
"""
import json
import subprocess
import sys

import numpy as np
import pytest

from designtool.design import vectorized
from designtool.population import sizing
from designtool.design import DesignOptions, build_design
from designtool.mechanism import loads
from designtool.patient import anthropometry, population
from designtool.patient.ankle import PUBLISHED_ANGLES, axis_directions, AxisAngles

GRID = 7  # coarse ROM grid keeps the tests fast; the same grid goes to build_design


def test_bundled_populations_read_and_published_means_match_the_preset():
    defs = population.bundled_definitions()
    assert {"us-adults", "us-men", "us-women", "turmell-published"} <= set(defs)
    pub = defs["turmell-published"].male
    a = PUBLISHED_ANGLES["published"]
    assert (pub["tc_transverse_angle"].mean, pub["tc_leg_angle"].mean, pub["st_inclination"].mean,
            pub["st_medial_deviation"].mean) == (a.tc_transverse_deg, a.tc_leg_deg, a.st_inclination_deg,
                                                 a.st_medial_deviation_deg)
    meas = anthropometry.load_ankle_measures()
    us = defs["us-adults"]
    assert us.female.get("st_inclination").mean == meas["st_inclination"].mean
    assert us.male["stature"].mean == anthropometry.stature_model("male").mean_mm
    assert us.female["stature"].sd == anthropometry.stature_model("female").sd_mm


def test_sample_moments_follow_the_definition():
    pop = population.load_population("us-adults")
    p = pop.sample(200_000, 3)
    f = p.sex == "female"
    assert abs(f.mean() - 0.5) < 0.01
    m = anthropometry.stature_model("male")
    assert abs(p.height_mm[~f].mean() - m.mean_mm) < 1.0
    assert abs(p.height_mm[~f].std() - m.sd_mm) < 1.0
    meas = anthropometry.load_ankle_measures()
    assert abs(p.st_medial_deviation_deg.mean() - meas["st_medial_deviation"].mean) < 0.1
    assert abs(p.st_offset_mm.std() - meas["Q"].sd) < 0.05
    frac = p.foot_length_mm / p.height_mm
    assert abs(frac.mean() - anthropometry.load_proportions().foot_length) < 1e-4


def test_same_seed_same_patients_and_zero_spread_is_the_mean_patient():
    pop = population.load_population("turmell-published")
    a, b = pop.sample(1000, 7), pop.sample(1000, 7)
    assert population.patients_csv(a) == population.patients_csv(b)
    z = pop.sample(50, 7, spread_scale=0.0)
    assert np.all(z.height_mm == 1753.0) and np.all(z.st_inclination_deg == 41.0)


def test_closed_form_axes_match_the_ankle_module():
    p = population.load_population("us-adults").sample(20, 1)
    w1, w2, *_ = vectorized.patient_axes(p, anthropometry.load_proportions())
    for i in range(20):
        ref = axis_directions(AxisAngles(p.tc_transverse_deg[i], p.tc_leg_deg[i], p.st_inclination_deg[i],
                                         p.st_medial_deviation_deg[i]))
        np.testing.assert_allclose(w1[i], ref[0], atol=1e-12)
        np.testing.assert_allclose(w2[i], ref[1], atol=1e-12)


@pytest.mark.parametrize("text, field", [
    ("population,quantity,sex,mean,sd,unit\n", "missing column(s) source"),
    ("population,quantity,sex,mean,sd,unit,source\nx,female_share,all,0.5,,ratio,s\nx,right_side_share,all,0.5,,ratio,s\n"
     "x,st_offset,all,5,-1,mm,s\n", "sd -1 is negative"),
    ("population,quantity,sex,mean,sd,unit,source\nx,stature,all,170,7,furlong,s\n", "unit 'furlong'"),
    ("population,quantity,sex,mean,sd,unit,source\nx,height,all,170,7,cm,s\n", "quantity"),
    ("population,quantity,sex,mean,sd,unit,source\nx,female_share,all,1.5,,ratio,s\n", "female_share"),
])
def test_bad_population_files_name_the_field(tmp_path, text, field):
    f = tmp_path / "pop.csv"
    f.write_text(text)
    with pytest.raises(ValueError, match=field.replace("(", r"\(").replace(")", r"\)")):
        population.load_population(str(f))


def test_user_population_file_with_the_same_columns(tmp_path):
    f = tmp_path / "mine.csv"
    f.write_text("population,quantity,sex,mean,sd,unit,source\n"
                 "clinic,female_share,all,1,,ratio,my clinic\nclinic,right_side_share,all,1,,ratio,my clinic\n"
                 "clinic,stature,female,160,5,cm,my clinic\n"
                 "clinic,foot_length_fraction,all,,0.005,ratio,my clinic\nclinic,foot_width_fraction,all,,0.002,ratio,x\n")
    p = population.load_population(str(f)).sample(20_000, 1)
    assert np.all(p.sex == "female") and np.all(p.side == "right")
    assert abs(p.height_mm.mean() - 1600) < 1.0 and abs(p.height_mm.std() - 50) < 1.0


def test_zero_spread_population_fits_the_published_size_fully():
    pop = population.load_population("turmell-published")
    p = pop.sample(200, 1, spread_scale=0.0)
    acc = sizing.accommodation(sizing.PrintedSize.published(), p, grid_n=GRID)
    assert acc.share == 1.0
    d = build_design(p.spec(0), sizing.PrintedSize.published().options(DesignOptions(), GRID))
    assert d.passed


def test_fitted_share_falls_with_spread():
    """Common random numbers across spread scales; allowed rise: 3 standard errors (stated MC error)."""
    pop = population.load_population("turmell-published")
    size = sizing.PrintedSize.published()
    shares = []
    for k in (0.0, 0.5, 1.0, 1.5, 2.0):
        acc = sizing.accommodation(size, pop.sample(1500, 11, spread_scale=k), grid_n=GRID)
        shares.append((acc.share, acc.share_error))
    for (a, ea), (b, eb) in zip(shares, shares[1:]):
        assert b <= a + 3 * np.hypot(ea, eb), shares
    assert shares[0][0] == 1.0 and shares[-1][0] < 0.9


def test_fifty_sampled_verdicts_recheck_with_build_design_both_ways():
    pop = population.load_population("us-adults")
    size = sizing.PrintedSize.scaled(1700.0, "M")
    p = pop.sample(3000, 5)
    acc = sizing.accommodation(size, p, grid_n=GRID)
    fit_i = np.flatnonzero(acc.fits)[:25]
    bad_i = np.flatnonzero(~acc.fits)[:25]
    assert fit_i.size == 25 and bad_i.size == 25
    opts = size.options(DesignOptions(), GRID)
    evaluated = set(acc.check_names)  # build_design checks not vectorized (if any) are in acc.not_evaluated
    assert evaluated | set(acc.not_evaluated) == set(sizing.design_check_names(opts.checked()))
    for i in fit_i:
        d = build_design(p.spec(i), opts)
        assert not set(d.failed_checks) & evaluated, (i, d.failed_checks)
    for i in bad_i:
        d = build_design(p.spec(i), opts)
        assert set(acc.failed_names(i)) == set(d.failed_checks) & evaluated, (i, acc.failed_names(i), d.failed_checks)
    # values agree too, not only verdicts
    j = list(acc.check_names).index("stroke_within_limits")
    d = build_design(p.spec(int(fit_i[0])), opts)
    stroke = [c for c in d.checks if c.name == "stroke_within_limits"][0].value
    assert abs(acc.values[fit_i[0], j] - stroke) < 1e-9


def test_chooser_matches_brute_force_on_a_small_case():
    pop = population.load_population("us-adults")
    p = pop.sample(600, 2)
    heights = np.arange(1500.0, 1900.0 + 1, 50.0)
    cands = [sizing.PrintedSize.scaled(h) for h in heights]
    F = sizing.fit_matrix(cands, p, grid_n=5)
    results, broken = sizing.choose_sizes(F, 3)
    assert broken == 0
    for k in (1, 2, 3):
        bf = sizing.brute_force_sizes(F, k)
        assert results[k - 1][0] == bf[0]
        assert F[list(results[k - 1][1])].any(0).sum() == bf[0]


def test_chooser_is_exact_on_random_interval_cases():
    rng = np.random.default_rng(0)
    for _ in range(200):
        C, N = int(rng.integers(1, 8)), int(rng.integers(1, 40))
        lo = rng.integers(0, C, N)
        hi = np.minimum(C - 1, lo + rng.integers(0, C, N))
        fit = np.zeros((C, N), bool)
        for q in range(N):
            if rng.random() < 0.8:
                fit[lo[q]:hi[q] + 1, q] = True
        res, broken = sizing.choose_sizes(fit, 3)
        assert broken == 0
        for k in range(1, min(3, C) + 1):
            assert res[k - 1][0] == sizing.brute_force_sizes(fit, k)[0]


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "designtool.cli", *args], capture_output=True, text=True)


def test_cli_sizes_and_accommodation_are_byte_identical_for_a_seed(tmp_path):
    args = ["sizes", "--population", "us-adults", "--target", "0.5", "--max-sizes", "2", "--samples", "300",
            "--seed", "4", "--grid-n", "5", "--json", "--therapy-torque-nm", "5", "3"]  # the issue-12 box
    a, b = _cli(*args), _cli(*args)
    assert a.returncode == 0, a.stderr
    assert a.stdout == b.stdout
    doc = json.loads(a.stdout)
    assert doc["reached"] and doc["share"] >= 0.5 and doc["grid"]["n"] == 5
    sizes = tmp_path / "sizes.json"
    sizes.write_text(a.stdout)
    out = tmp_path / "pts.csv"
    c = _cli("accommodation", "--size", f"{sizes}:S1", "--population", "us-adults", "--samples", "200",
             "--seed", "1", "--grid-n", "5", "--json", "--patients-out", str(out))
    assert c.returncode == 0, c.stderr
    acc = json.loads(c.stdout)
    assert acc["grid"]["n"] == 5 and 0 <= acc["share"] <= 1
    rows = out.read_text().splitlines()
    assert len(rows) == 201 and rows[0].startswith("index,sex,side,height_mm")


@pytest.mark.parametrize("args, field", [
    (["sizes", "--population", "us-adults", "--target", "0"], "target"),
    (["sizes", "--population", "us-adults", "--target", "1.5"], "target"),
    (["sizes", "--population", "us-adults", "--samples", "0"], "samples"),
    (["sizes", "--population", "us-adults", "--max-sizes", "0"], "max_sizes"),
    (["sizes", "--population", "nowhere"], "population"),
    (["accommodation", "--population", "us-adults", "--samples", "-5"], "samples"),
])
def test_cli_bad_input_exits_2_naming_the_field(args, field):
    r = _cli(*args)
    assert r.returncode == 2
    assert field in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_cli_unreachable_target_exits_1_with_the_best_share():
    r = _cli("sizes", "--population", "us-adults", "--target", "1", "--max-sizes", "1", "--samples", "200",
             "--seed", "1", "--grid-n", "5")
    assert r.returncode == 1
    assert "best" in (r.stdout + r.stderr)


def test_patients_out_rows_recheck_with_the_design_command(tmp_path):
    """A fitting and a non-fitting row of --patients-out, re-checked by `designtool design` on that size."""
    import csv

    out = tmp_path / "pts.csv"
    r = _cli("accommodation", "--population", "us-adults", "--samples", "120", "--seed", "3", "--grid-n", "5",
             "--json", "--patients-out", str(out))
    assert r.returncode == 0, r.stderr
    acc = json.loads(r.stdout)
    size, evaluated = acc["size"], set(acc["checks"])
    rows = list(csv.DictReader(out.open()))
    picked = [next(q for q in rows if q["fits"] == "yes"), next(q for q in rows if q["fits"] == "no")]
    for q in picked:
        d = _cli("design", "--json", "--height-mm", q["height_mm"], "--sex", q["sex"], "--side", q["side"], "--angles", q["tc_transverse_deg"],
                 q["tc_leg_deg"], q["st_inclination_deg"], q["st_medial_deviation_deg"], "--st-offset-mm", q["st_offset_mm"],
                 "--foot-length-mm", q["foot_length_mm"], "--foot-width-mm", q["foot_width_mm"],
                 "--robot-platform-radius-mm", repr(size["robot_platform_radius_mm"]),
                 "--robot-base-radius-mm", repr(size["robot_base_radius_mm"]), "--anchor-step-deg", "5",
                 "--slider-range-mm", repr(size["foot_length_min_mm"]), repr(size["foot_length_max_mm"]), "--grid-n", "5")
        assert d.returncode == 0, d.stderr
        recipe = q["recipe"].split()
        assert recipe[:2] == ["designtool", "design"], recipe  # a command, not a cell starting with "-"
        assert _cli("design", "--json", *recipe[2:]).stdout == d.stdout  # the recipe is the same design
        failed = sorted(c["name"] for c in json.loads(d.stdout)["checks"] if not c["passed"] and c["name"] in evaluated)
        assert failed == sorted(q["failed_checks"].split(";") if q["failed_checks"] else []), (q, failed)


def test_anchor_step_matches_the_printed_ring_holes():
    """The step a size snaps anchors to is the hole step the printed rings of that size really get
    (cad.parts.ring_step_deg doubles it on rings too small for M4 holes at that pitch)."""
    from designtool.cad import hardware, parts
    from designtool.mechanism import synthesis

    assert synthesis.RING_HOLE_PITCH_MIN_MM == hardware.M4.clearance_d + hardware.MIN_WALL_MM
    assert synthesis.RING_HOLE_STEP_DEG == 5.0  # the engraved scale of the printed rings (docs/parts.md)
    seen = set()
    for h in (1300.0, 1400.0, 1500.0, 1753.0, 1900.0, 2100.0):
        s = sizing.PrintedSize.scaled(h)
        # every snapped anchor angle is a hole of both printed rings
        for r in (s.robot_platform_radius_mm, s.robot_base_radius_mm):
            ring = parts.ring_step_deg(r)
            assert s.snap_step_deg % ring == 0, (h, r, ring, s.snap_step_deg)
            # independent: the printed pitch leaves the wall, half the step would not (unless it is the base step)
            pitch = 2 * r * np.sin(np.radians(ring) / 2)
            assert pitch - hardware.M4.clearance_d >= hardware.MIN_WALL_MM
            if ring > 5.0:
                assert 2 * r * np.sin(np.radians(ring / 2) / 2) - hardware.M4.clearance_d < hardware.MIN_WALL_MM
        seen.add(s.snap_step_deg)
    assert seen == {5.0, 10.0}, seen  # small sizes really have every second hole


def test_accommodation_of_a_design_manifest(tmp_path):
    f = tmp_path / "design.json"
    assert _cli("design", "--out", str(f)).returncode == 0
    r = _cli("accommodation", "--design", str(f), "--population", "turmell-published", "--spread-scale", "0",
             "--samples", "20", "--seed", "1", "--grid-n", "5", "--json")
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert doc["share"] == 1.0 and doc["size"]["design_height_mm"] == 1753.0
    assert abs(doc["size"]["robot_platform_radius_mm"] - sizing.PrintedSize.published().robot_platform_radius_mm) < 1e-9


def test_design_checks_not_vectorized_are_listed_or_run_per_patient(monkeypatch):
    """A build_design check the vectorized path does not know is named in ``not_evaluated``, and with
    ``per_patient=True`` build_design runs it; here stroke_within_limits plays that part."""
    p = population.load_population("us-adults").sample(80, 9)
    size = sizing.PrintedSize.scaled(1800.0)
    # the issue-12 box, so that enough patients pass the rest; the earlier 100 mm stroke budget, so that some fail it
    box = DesignOptions(load_case=loads.LoadCase((5.0, 3.0)), max_stroke_mm=100.0)
    full = sizing.accommodation(size, p, box, grid_n=5)
    monkeypatch.setattr(sizing, "CHECK_NAMES", tuple(c for c in sizing.CHECK_NAMES if c != "stroke_within_limits"))
    part = sizing.accommodation(size, p, box, grid_n=5)
    newer = set(full.not_evaluated)  # checks of a newer build_design (e.g. load checks), if any
    assert set(part.not_evaluated) == newer | {"stroke_within_limits"}
    slow = sizing.accommodation(size, p, box, grid_n=5, per_patient=True)
    assert slow.not_evaluated == () and "stroke_within_limits" in slow.check_names
    rest = part.passed.all(1)  # the per-patient checks run where every other check passes
    j, k = slow.check_names.index("stroke_within_limits"), full.check_names.index("stroke_within_limits")
    assert np.array_equal(slow.passed[rest, j], full.passed[rest, k])
    assert rest.sum() > 0 and (~full.passed[rest, k]).any() and full.passed[rest, k].any()


def test_cli_population_load_options_reach_the_envelope_check():
    """--therapy-torque-nm and --t-max-n of accommodation: a smaller box or a larger tension bound can only
    lower the share failing therapy_envelope (the required peak is monotone in the box, the check is
    required <= t_max); zero torque leaves the weight alone."""
    def fail(*extra):
        r = _cli("accommodation", "--population", "us-adults", "--samples", "60", "--seed", "2", "--grid-n", "3",
                 "--json", *extra)
        assert r.returncode == 0, r.stderr
        doc = json.loads(r.stdout)
        if extra[:1] == ("--therapy-torque-nm",):
            assert doc["load_case"]["therapy_torque_nm"] == [float(extra[1]), float(extra[2])]
        if extra[:1] == ("--t-max-n",):
            assert doc["load_case"]["t_max_n"] == float(extra[1])
        return doc["failure_shares"]["therapy_envelope"]
    base, small, none, loose = fail(), fail("--therapy-torque-nm", "5", "3"), fail("--therapy-torque-nm", "0", "0"), \
        fail("--t-max-n", "400")
    assert none <= small <= base and loose <= base and small < base
    r = _cli("accommodation", "--population", "us-adults", "--samples", "5", "--t-max-n", "nan")
    assert r.returncode == 2 and "t_max" in r.stderr.replace("-", "_")


def test_cli_bad_population_file_exits_2(tmp_path):
    f = tmp_path / "pop.csv"
    f.write_text("population,quantity,sex,mean,sd,unit,source\nx,female_share,all,0.5,,ratio,s\n"
                 "x,right_side_share,all,0.5,,ratio,s\nx,stature,all,1700,-3,mm,s\n")
    r = _cli("accommodation", "--population", str(f), "--samples", "10")
    assert r.returncode == 2 and "sd -3 is negative" in r.stderr


def test_cli_sizes_out_builds_each_size_with_the_size_table(tmp_path):
    out = tmp_path / "sizes"
    r = _cli("sizes", "--population", "us-adults", "--target", "0.3", "--max-sizes", "1", "--samples", "100",
             "--seed", "1", "--grid-n", "3", "--out", str(out), "--therapy-torque-nm", "5", "3")
    assert r.returncode == 0, r.stderr
    doc = json.loads((out / "sizes.json").read_text())
    (folder,) = (out / doc["sizes"][0]["label"]).iterdir()
    man = json.loads((folder / "manifest.json").read_text())
    assert man["size_set"]["sizes"] == doc["sizes"]
    assert abs(man["radii_mm"]["robot_platform"] - doc["sizes"][0]["robot_platform_radius_mm"]) < 1e-9
    assert "Printed size S1" in (folder / "setup_sheet.md").read_text()
    assert any(folder.glob("*.stl"))


def test_motor_capacity_is_evaluated_and_rechecks_with_build_design():
    """Issue 31 point 16: ``motor_capacity`` (the design's tenth check) is one of the population's checks; among
    patients passing every other check, sampled verdicts both ways agree with build_design one by one (the
    XM430-W350 forced on a 21 mm pulley: about half pass, most decided by the exact tension distribution)."""
    from designtool.mechanism.actuation import ActuationOptions

    pop = population.load_population("us-adults")
    size = sizing.PrintedSize.scaled(1700.0, "M")
    p = pop.sample(1500, 7)
    o = DesignOptions(actuation=ActuationOptions(motor="dynamixel-xm430-w350", pulley_mm=21.0))
    acc = sizing.accommodation(size, p, o, grid_n=GRID)
    assert "motor_capacity" in acc.check_names and "motor_capacity" not in acc.not_evaluated
    j = acc.check_names.index("motor_capacity")
    others = np.delete(acc.passed, j, 1).all(1)
    ok_i = np.flatnonzero(others & acc.passed[:, j])[:8]
    bad_i = np.flatnonzero(others & ~acc.passed[:, j])[:8]
    assert ok_i.size >= 3 and bad_i.size >= 3, (ok_i.size, bad_i.size)
    opts = size.options(o, GRID)
    for i in np.r_[ok_i, bad_i]:
        d = build_design(p.spec(int(i)), opts)
        c = next(c for c in d.checks if c.name == "motor_capacity")
        assert c.passed == bool(acc.passed[i, j]), (i, c.detail)
        assert d.passed == bool(acc.fits[i])
        assert abs(c.value - acc.values[i, j]) < 1e-6 * max(1.0, abs(c.value))  # the peak torque demand (N*m)


def test_womens_stature_sd_is_fitted_about_the_percentiles_own_median():
    """Issue 30: the NHANES 2003-2006 percentiles (63.8 / 65.6 / 68.2 in at p50 / p75 / p95, McDowell et al. 2008)
    about their own median: least squares of (p - p50) = z sd gives 67.9 mm, not 73.4 mm (about the 2015-2018 mean)."""
    from scipy.stats import norm

    z = norm.ppf([0.75, 0.95])
    dv = (np.array([65.6, 68.2]) - 63.8) * 25.4
    sd = float(z @ dv / (z @ z))
    assert abs(sd - 67.9) < 0.05
    assert abs(anthropometry.stature_model("female").sd_mm - sd) < 1e-9
    assert anthropometry.stature_model("female").mean_mm == 1613


def test_accommodation_of_a_reconfigurable_size_uses_its_hole_settings(tmp_path):
    """Issue 30: ``accommodation --size FILE:LABEL`` of a reconfigurable size evaluates each patient with the
    size's hole settings (the share equals reconfigure.fit's on the same sample, and differs from the size's
    holes ignored); a forged settings list is refused naming the field (exit 2, no traceback)."""
    from designtool.population import reconfigure

    size = sizing.PrintedSize("R1", 125.0, 125.0, 225.0, 275.0, 5.0, 1660.0)
    lib = ((25.0, -145.0, 90.0, -80.0), (145.0, -35.0, 55.0, -125.0))
    good = tmp_path / "rsizes.json"
    good.write_text(json.dumps({"sizes": [dict(size.to_doc(), hole_settings_deg=[list(s) for s in lib])]}))
    r = subprocess.run([sys.executable, "-m", "designtool.cli", "accommodation", "--size", f"{good}:R1", "--samples",
                        "200", "--seed", "3", "--grid-n", "5", "--json"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    p = population.load_population("us-adults").sample(200, 3)
    f = reconfigure.fit(reconfigure.ReconfigurableSize(size, lib), p, grid_n=5)
    assert doc["share"] == float(f.fits.mean()) > 0
    plain = sizing.accommodation(size, p, grid_n=5)
    assert plain.share != doc["share"]  # the holes matter: ignoring them gives another figure
    for forged, field in (([[1e300, "x", None, 5]], "hole_settings_deg[0][0]"), ([[1, "x", None, 5]], "[0][1]"),
                          ([[1, 2, 3]], "hole_settings_deg[0]"), ("x", "hole_settings_deg")):
        bad = tmp_path / "bad.json"
        bad.write_text(json.dumps({"sizes": [dict(size.to_doc(), hole_settings_deg=forged)]}))
        r = subprocess.run([sys.executable, "-m", "designtool.cli", "accommodation", "--size", f"{bad}:R1",
                            "--samples", "50"], capture_output=True, text=True)
        assert r.returncode == 2 and field in r.stderr and "Traceback" not in r.stderr, (forged, r.stderr)
