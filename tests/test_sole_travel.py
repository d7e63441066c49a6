"""The sole plates' foot-length travel is the printed size's foot range (issue 30: the share a size reports
counts a foot only where its plates reach it). Measured on the meshes: the heel plate's two lap bolts found
by rays through the plate, the fore plate's length from its mesh, and, for feet across the size's whole
range, the bolts must run free in the fore plate's tongue slot (rays through the fore plate at the bolt's
shank hit nothing). With the earlier 24 mm travel (+/- 12 mm) the ends of the 40 mm range are refused."""
import numpy as np
import pytest
import trimesh

from designtool.cad import geometry as g, hardware as hw, parts as P
from designtool.design import build_design
from designtool.io.manifest import record_of
from designtool.patient.ankle import PatientSpec
from designtool.population import sizing


def _through(mesh, xs, ys):
    """True where a vertical ray at (x, y) passes the mesh without meeting it."""
    xs, ys = np.broadcast_arrays(np.asarray(xs, float), np.asarray(ys, float))
    z0 = mesh.bounds[0][2] - 5.0
    origins = np.stack([xs.ravel(), ys.ravel(), np.full(xs.size, z0)], -1)
    hit = mesh.ray.intersects_any(origins, np.tile([0.0, 0.0, 1.0], (xs.size, 1)))
    return ~hit.reshape(xs.shape)


def _lap_bolts(heel):
    """x of the holes through the heel plate on its centre line in front of the slider bolts (its step)."""
    x_max = heel.bounds[1][0]
    xs = np.arange(x_max - hw.LAP_LEN, x_max, 0.05)
    free = np.concatenate([[False], _through(heel, xs, np.zeros_like(xs)), [False]])
    edges = np.flatnonzero(np.diff(free.astype(int)))  # rises and falls in turn (closed at both ends)
    runs = [(xs[a], xs[b - 1]) for a, b in zip(edges[::2], edges[1::2])]
    return [0.5 * (a + b) for a, b in runs if a > xs[0] and b - a > hw.M4.clearance_d * 0.8]  # whole holes only


@pytest.mark.parametrize("spec", [PatientSpec(), PatientSpec(sex="female", percentile=5), PatientSpec(height_mm=2100, side="left")],
                         ids=["default", "female_p5", "h2100_left"])
def test_the_fore_plate_reaches_every_foot_of_the_size_range(spec):
    rec = record_of(build_design(spec))
    heel = g.to_trimesh(P.sole_plate_heel(rec).solid)
    fore = g.to_trimesh(P.sole_plate_fore(rec).solid)
    bolts = _lap_bolts(heel)
    assert len(bolts) == 2, bolts
    lf = fore.bounds[1][0] - fore.bounds[0][0]  # the fore plate's length, from its mesh
    foot = rec.foot.foot_length_mm
    half = sizing.DEFAULT_SLIDER_TRAVEL_MM / 2  # the size's range about its design foot (population.sizing)
    shank = 0.45 * 4.0  # a little under the M4 shank's radius, all round the bolt's axis
    ring = np.array([(0.0, 0.0)] + [(shank * np.cos(a), shank * np.sin(a)) for a in np.linspace(0, 2 * np.pi, 8, endpoint=False)])
    for L in np.linspace(foot - half, foot + half, 9):
        xf = L - lf + hw.HEEL_WALL_T  # the fore plate's rear edge (heel frame) for foot length L (heel cup inside to tip)
        for xb in bolts:
            u = xb - xf
            assert _through(fore, u + ring[:, 0], ring[:, 1]).all(), (L, xb, u)
    # a foot beyond the range meets the tongue (the slot ends): the test sees the travel's limit
    beyond = []
    for L in (foot - half - 4.0, foot + half + 4.0):
        xf = L - lf + hw.HEEL_WALL_T
        beyond.append(all(_through(fore, xb - xf + ring[:, 0], ring[:, 1]).all() for xb in bolts))
    assert not all(beyond)


def test_the_published_size_range_is_the_default_plates_range():
    """``PrintedSize.published()`` (the design stature of the default patient) has the foot range the
    default design's plates have."""
    size = sizing.PrintedSize.published()
    rec = record_of(build_design())
    lo, hi = P.sole_geometry(rec).foot_range_mm
    assert np.isclose(size.foot_length_min_mm, lo, atol=1e-6) and np.isclose(size.foot_length_max_mm, hi, atol=1e-6)


@pytest.mark.parametrize("args", [["--reconfigure"], ["--out", "OUT"]], ids=["reconfigure", "out"])
def test_a_share_of_built_sizes_counts_only_the_plates_own_travel(tmp_path, args):
    """Where parts are built (``--out``, or every setting of ``--reconfigure``), a slider travel other than the
    plates' 40 mm (typed here from docs/parts.md) would count feet the plates cannot take: refused before any
    work, exit 2, naming the option; nothing written."""
    import subprocess
    import sys

    out = tmp_path / "out"
    argv = [a if a != "OUT" else str(out) for a in args]
    r = subprocess.run([sys.executable, "-m", "designtool.cli.main", "sizes", "--samples", "20", "--slider-travel-mm", "60",
                        *argv], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, r.stderr
    assert "slider_travel_mm" in r.stderr and "40 mm" in r.stderr and "Traceback" not in r.stderr
    assert not out.exists()
