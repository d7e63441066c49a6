"""Where no design passes, the reason and the nearest option (issue 30; designtool/batch/advice.py). The lever
the advice names is checked by an independent rebuild: the failing optimum's own holes and radii, with the
tension limit the advice gives, pass every check (and one newton less does not)."""
import dataclasses
import math

import pytest

from designtool.batch import advice
from designtool.design import DesignOptions, build_design
from designtool.design.optimize import optimize_design
from designtool.patient.ankle import PatientSpec


@pytest.fixture(scope="module")
def failing():
    """The optimiser (the model's search, no parts: seconds) for the default patient held to a 70 N cable
    limit, which no design of the search reaches (asserted; 90 N was reached once the stroke budget became 150 mm)."""
    spec = PatientSpec()
    opts = DesignOptions()
    opts = dataclasses.replace(opts, actuation=dataclasses.replace(opts.actuation, t_max_n=70.0))
    res = optimize_design(spec, opts)
    assert not res.optimum.passed and tuple(res.optimum.failed_checks) == ("therapy_envelope",)
    return spec, opts, res


def test_the_tension_lever_is_true_of_the_design_it_names(failing):
    spec, opts, res = failing
    a = advice.advise(res, spec, opts)
    text = a.text()
    assert "no buildable design passing every check" in text and "therapy_envelope" in text
    lever = next(s for s in a.levers if "cable tension limit" in s)
    need = int(lever.split("at least ")[1].split(" N")[0])
    o = res.optimum
    same = dataclasses.replace(o.options, actuation=dataclasses.replace(o.options.actuation, t_max_n=float(need)))
    again = build_design(spec, same)
    assert again.layout.robot_platform_radius_mm == pytest.approx(o.layout.robot_platform_radius_mm)
    assert again.passed, again.failed_checks  # the named figure passes the very design
    less = build_design(spec, dataclasses.replace(same, actuation=dataclasses.replace(same.actuation, t_max_n=need - 1.0)))
    assert "therapy_envelope" in less.failed_checks  # and it is the nearest whole newton
    assert math.isfinite(a.peak_n) and need == math.ceil(a.peak_n)


def test_a_passing_optimum_has_no_advice():
    res = optimize_design(PatientSpec(), DesignOptions())
    assert res.optimum.passed and advice.advise(res, PatientSpec()) is None


def test_the_parts_faults_are_grouped_by_kind():
    v = ["sole_plate_fore: forefoot FSR 1 pocket and post notch 1.1 overlap (min wall 2.0 mm)",
         "sole_plate_fore: forefoot FSR 1 pocket and post notch 1.2 overlap (min wall 2.0 mm)",
         "sensor_base: no Turmell-Meter layout keeps the cables clear"]
    kinds = advice._kinds(v)
    assert kinds == ((v[0], 2), (v[2], 1))
