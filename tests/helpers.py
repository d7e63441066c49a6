"""Assertion helpers shared by the tests (pytransform3d style), and the example count of property tests."""
import os

import numpy as np
from hypothesis import settings


def examples(n):
    """``max_examples`` of a property test: ``n`` (profile "ci", a fixed sequence), or under
    HYPOTHESIS_PROFILE=explore that profile's count (2000): a test's own ``@settings(max_examples=n)``
    overrides every profile, so the profile alone never raised it."""
    if os.environ.get("HYPOTHESIS_PROFILE") == "explore":
        return settings.get_profile("explore").max_examples
    return n


def assert_rotation_matrix(R, atol=1e-9):
    R = np.asarray(R)
    eye = np.broadcast_to(np.eye(3), R.shape)
    np.testing.assert_allclose(np.swapaxes(R, -1, -2) @ R, eye, atol=atol)
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=atol)


def assert_transform(T, atol=1e-9):
    T = np.asarray(T)
    assert_rotation_matrix(T[..., :3, :3], atol)
    np.testing.assert_allclose(T[..., 3, :], np.broadcast_to([0, 0, 0, 1.0], T.shape[:-2] + (4,)), atol=atol)


def assert_rounded_equal(value, printed, sig=3):
    """``value`` rounds to ``printed`` at ``sig`` significant figures (or the printed decimals)."""
    value = np.atleast_1d(np.asarray(value, float))
    printed = np.atleast_1d(np.asarray(printed, float))
    for v, p in zip(value, printed):
        if p == 0:
            tol = 0.5 * 10 ** -(sig - 1)
        else:
            tol = 0.5 * 10 ** (np.floor(np.log10(abs(p))) - (sig - 1))
        assert abs(v - p) <= tol * (1 + 1e-9), f"{v} does not round to {p} at {sig} significant figures"


# -- the ten builds of issue 20 (eight sizes, two printers), each made once per test session --------
TEN_BUILDS = {  # name: (PatientSpec keywords, printer)
    "default": ({}, None), "male_p5": (dict(sex="male", percentile=5.0), None), "male_p95": (dict(sex="male", percentile=95.0), None),
    "female_p5": (dict(sex="female", percentile=5.0), None), "female_p50": (dict(sex="female", percentile=50.0), None),
    "female_p95": (dict(sex="female", percentile=95.0), None), "h1400": (dict(height_mm=1400.0), None),
    "h2100_left": (dict(height_mm=2100.0, side="left"), None), "default_bed180": ({}, "bed-180"),
    "female_p5_bed180": (dict(sex="female", percentile=5.0), "bed-180"),
}


def part_set_of(spec_kw, printer=None):
    """(record, part set) of the patient ``PatientSpec(**spec_kw)`` on ``printer`` (None: the default), built
    once per test session (tests/_memo_support.py: the other test processes read the pickled result)."""
    from _memo_support import memo

    def build():
        from designtool.cad import build as B
        from designtool.design import build_design
        from designtool.io.manifest import record_of
        from designtool.patient.ankle import PatientSpec

        rec = record_of(build_design(PatientSpec(**spec_kw)))
        return rec, B.build_part_set(rec, printer)

    return memo(("part_set", tuple(sorted(spec_kw.items())), printer), build)


def optimised_build(sex, percentile):
    """(record, part set) of ``designtool design --sex SEX --percentile P --optimize --json``'s optimum (the CLI
    in a fresh process, tests/_cli_support.py), read back through the strict reader and built; once per session."""
    from _memo_support import memo

    def build():
        import json

        from designtool.cad import build as B
        from designtool.io.manifest import record_from_doc

        from _cli_support import cli

        r = cli("design", "--sex", sex, "--percentile", f"{percentile:g}", "--optimize", "--json")
        assert r.returncode == 0, r.stderr
        doc = json.loads(r.stdout)
        doc.pop("optimize")
        rec = record_from_doc(doc)
        return rec, B.build_part_set(rec)

    return memo(("optimised_build", sex, float(percentile)), build)


def ten_build(name):
    """(record, part set) of one of :data:`TEN_BUILDS` (built once per session)."""
    kw, printer = TEN_BUILDS[name]
    return part_set_of(kw, printer)


def mr_foot_poses(rec, n):
    """The foot's transform (4 x 4, shank frame) at every pose of an n x n grid over the record's ROM, by
    modern_robotics' product of exponentials of the two axes' twists (independent of designtool's kinematics)."""
    import modern_robotics as mr

    tw = lambda ax: np.concatenate([ax.omega, ax.nu])  # noqa: E731
    for a1 in np.radians(np.linspace(*rec.rom_deg["talocrural"], n)):
        for a2 in np.radians(np.linspace(*rec.rom_deg["subtalar"], n)):
            yield mr.MatrixExp6(mr.VecTose3(tw(rec.tc) * a1)) @ mr.MatrixExp6(mr.VecTose3(tw(rec.st) * a2))


def assert_actuator_parts_print(rec, printer):
    """Every printed actuator part of ``rec`` passes the mesh checks and lies on ``printer``'s bed; returns the parts."""
    from designtool.cad import geometry as g, mesh as M
    from designtool.cad.parts import actuator as AC

    parts = AC.actuator_parts(rec)
    for part in parts:
        tm, simple = g.mesh_and_solid(part.solid)
        chk = M.check_mesh(tm, solid=simple)
        assert chk["passed"], (part.name, chk)
        posed, _ = M.print_pose(tm, printer)
        assert posed is not None and M.bed_fit(M.stl_bytes(posed), printer)["fits_bed"], part.name
    return parts



def with_patients_meter(design):
    """``design`` with the Turmell-Meter's module circle of the patient's own proportions (1.3 x its platform
    circle, Turmell-Bot section 2.3), as designs were made before the meter kept the published ratio to an
    enlarged base ring (docs/meter.md, "The meter on an enlarged base ring"): a module circle that may lie
    inside the cables, the case the meter's screens and layout search must still meet."""
    import dataclasses

    from designtool.patient.ankle import SENSOR_BASE_FACTOR

    s = design.model.sensor
    own = s.with_base_radius(SENSOR_BASE_FACTOR * s.platform_radius_mm)
    return dataclasses.replace(design, model=dataclasses.replace(design.model, sensor=own))
