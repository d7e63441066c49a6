"""A robot per patient (``population.per_patient.fit_each``) and the model-alone search's free climbs
(``design.optimize._free_climbs``; docs/optimize.md, "The model-alone search and the printed motor"): the first
patient of the us-adults sample (seed 1: a 1795 mm man, left foot, subtalar inclination 70 deg) has his good
designs speed-limited on the XM430-W350 with the 20 mm drum. The search with the motor rule alone ended at small
rings (365.6 N, failing); the free search's end points climbed inside the set the printed motor carries find a
design under 150 N. Checked independently of the search: the optimum rebuilt from its options alone by
``build_design`` passes every check, with a motor that has a printed unit."""
import dataclasses

from designtool.cad import build
from designtool.design import DesignOptions, build_design, optimize
from designtool.mechanism import actuation
from designtool.patient import population
from designtool.population import per_patient


def _fit_first(**kw):
    return per_patient.fit_each(population.load_population("us-adults"), 10_000, 1, 1,
                                platform_radius_max_mm=build.max_platform_radius_mm(), **kw)


def test_a_speed_limited_patient_gets_a_design_the_printed_motor_carries(monkeypatch):
    r = _fit_first()
    assert list(r.rows) == [0] and r.passed[0] and r.peak_n[0] <= 150.0, (r.peak_n, r.failed)
    spec = population.load_population("us-adults").sample(10_000, 1).spec(0)
    from designtool.population import sizing
    from designtool.population.reconfigure import search_options
    opts = dataclasses.replace(DesignOptions(), grid_n=sizing.POPULATION_GRID_N)
    o = dataclasses.replace(search_options(build.max_platform_radius_mm(), None),
                            screen_radii=optimize.OptimizeOptions().screen_radii, seeds=optimize.OptimizeOptions().seeds)
    d = optimize.optimize_design(spec, opts, o).optimum
    again = build_design(spec, d.options)  # from its options alone
    assert again.passed, again.failed_checks
    assert actuation.has_printed_unit(again.actuation.motor_choice), again.actuation.motor_choice
    assert abs(again.actuation.envelope.required_peak_n - r.peak_n[0]) < 1e-6
    # without the free climbs the same patient ends failing: the step is what finds his design
    monkeypatch.setattr(optimize, "FREE_CLIMBS", 0)
    r0 = _fit_first()
    assert not r0.passed[0] and r0.peak_n[0] > 150.0, r0.peak_n
