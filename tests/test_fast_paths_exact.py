"""The fast paths of issue 32's design and population speed work give the same bits as the numpy calls they
replace (the outputs must stay byte-identical: docs/batch.md, "Issue 32"): each is compared with the plain numpy
expression as raw bits (signed zeros and NaN included), on random arrays, arrays full of zeros and infinities,
and broadcast or transposed layouts."""
import numpy as np
import pytest

from designtool.core import screws
from designtool.core.geometry import segment_distance_from, segment_terms, segment_distance_xyz
from designtool.design import build_design
from designtool.mechanism import actuation, statics, sweeps, synthesis, turmell
from designtool.patient.ankle import PatientSpec
from designtool.population import sizing


def _bits(x):
    return np.ascontiguousarray(np.asarray(x, float)).view(np.int64)


def _same(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return a.shape == b.shape and np.array_equal(_bits(a), _bits(b))


def _arrays(rng, shape, finite=False):
    """Random wide-range and zero-laden (+-0, +-inf unless ``finite``) arrays of ``shape``."""
    special = [0.0, -0.0, 1.0, -2.5, 1e-300] + ([] if finite else [np.inf, -np.inf])
    return [rng.normal(size=shape) * 10.0 ** rng.uniform(-8, 8, size=shape), rng.choice(special, size=shape)]


@pytest.fixture(scope="module")
def rng():
    return np.random.default_rng(32)


def test_cross3_is_np_cross(rng):
    with np.errstate(invalid="ignore", over="ignore"):
        for a in _arrays(rng, (50, 4, 3)):
            for b in _arrays(rng, (50, 4, 3)):
                assert _same(screws.cross3(a, b), np.cross(a, b))
                assert _same(screws.cross3(a[:, :1], b[:1]), np.cross(a[:, :1], b[:1]))  # broadcast
                assert _same(screws.cross3(a.transpose(1, 0, 2), b[:, 0]), np.cross(a.transpose(1, 0, 2), b[:, 0]))


def test_norm3_is_np_linalg_norm(rng):
    with np.errstate(invalid="ignore", over="ignore"):
        for a in _arrays(rng, (200, 4, 3)):
            assert _same(screws.norm3(a), np.linalg.norm(a, axis=-1))
            assert _same(screws.norm3(a.transpose(1, 0, 2)), np.linalg.norm(a.transpose(1, 0, 2), axis=-1))


def test_reciprocal_product_is_the_two_np_sums(rng):
    """``np.sum`` over a last axis of three adds ((0 + x0) + x1) + x2: the written-out product must agree on
    the sign of a zero too (all -0 terms)."""
    def plain(a, b):
        return np.sum(a[..., :3] * b[..., 3:], -1) + np.sum(b[..., :3] * a[..., 3:], -1)

    with np.errstate(invalid="ignore", over="ignore"):
        for a in _arrays(rng, (300, 4, 6), finite=True):  # screws refuses non-finite screws
            for b in _arrays(rng, (300, 4, 6), finite=True):
                assert _same(screws.reciprocal_product(a, b), plain(a, b))
                aa, bb = a[:, :, None, :], b[:, None, :2, :]  # the moment-arm broadcast of Layout.kinematics
                assert _same(screws.reciprocal_product(aa, bb), plain(aa, bb))
                assert _same(screws.reciprocal_product(a[0, 0], b[0, 1]), plain(a[0, 0], b[0, 1]))


def test_segment_terms_split_is_segment_distance(rng):
    p0, p1, q0, q1 = ([rng.normal(size=(4, 20, 30)) for _ in range(3)] for _ in range(4))
    q1[0][:, :, :5] = q0[0][:, :, :5]  # some degenerate (point) capsules
    q1[1][:, :, :5] = q0[1][:, :, :5]
    q1[2][:, :, :5] = q0[2][:, :, :5]
    terms = segment_terms(p0, p1)
    assert _same(segment_distance_from(p0, *terms, q0, q1), segment_distance_xyz(p0, p1, q0, q1))


def test_force_closure_network_is_the_sorted_gap_test(rng):
    """The four-cable sorting network against the np.sort gap test it replaces, on random, closing and
    degenerate (zero and parallel columns, ties of angles) structure matrices."""
    A = rng.normal(size=(4000, 2, 4))
    A[::5, :, 1] = 0.0
    A[::7, :, 2] = A[::7, :, 0]
    A[::11] = np.round(A[::11])
    tol = 1e-9
    ang = np.sort(np.arctan2(A[..., 1, :], A[..., 0, :]), axis=-1)
    gaps = np.diff(np.concatenate([ang, ang[..., :1] + 2 * np.pi], -1), axis=-1)
    ref = np.all(np.hypot(A[..., 0, :], A[..., 1, :]) > tol, -1) & (gaps.max(-1) < np.pi - tol)
    got = statics.force_closure_planar(A, tol)
    assert np.array_equal(got, ref) and 0.05 < ref.mean() < 0.95


def test_layout_kinematics_is_the_layout_methods():
    """One pass over the chain gives the numbers of each method (and sweeps.structure) bit for bit, on the
    ROM grid of a left and a right design and at neutral."""
    for spec in (PatientSpec(), PatientSpec(height_mm=2000.0, side="left")):
        d = build_design(spec)
        lay = d.layout
        t1, t2 = synthesis.rom_grid(d.options.rom_deg, 9)
        for a, b in ((t1, t2), (0.0, 0.0)):
            k = lay.kinematics(a, b)
            assert _same(k.anchors, lay.platform_anchor_positions(np.atleast_1d(a), np.atleast_1d(b)))
            assert _same(k.lengths, lay.cable_lengths(a, b))
            assert _same(k.moments, lay.moment_arms(a, b))
            assert _same(k.twists, lay.spatial_twists(a, b))
            x = np.stack(np.broadcast_arrays(np.atleast_1d(a), np.atleast_1d(b)), -1)
            A, W, X = sweeps.structure(turmell.TurmellBot(lay, d.options.rom_deg), x)
            assert _same(k.structure, A) and _same(k.wrenches, W) and _same(k.twists, X)
            assert _same(np.asarray(d.neutral_lengths_mm), lay.cable_lengths(0.0, 0.0)[0])


def test_population_cable_choice_is_choose_cable(rng):
    """The vectorized cable choice of ``cable_strength`` against ``choose_cable`` patient by patient, needs
    from below the weakest to beyond the strongest cable, NaN and infinity included."""
    opts = sizing.PrintedSize.published().options()
    o = opts.actuation.checked()
    cables = actuation.load_cables()
    strengths = [c.breaking_strength_n for c in cables.values()]
    largest = rng.uniform(0.0, 1.2 * max(strengths), 400) / (o.safety_factor * o.capstan_factor)
    largest[::9] = np.nan
    largest[::13] = np.inf
    largest[1] = min(strengths) / (o.safety_factor * o.capstan_factor)  # exactly a table strength (or its rounding)
    got_ok, got_s = sizing.population_load_checks(np.ones(400), largest, opts)["cable_strength"]
    need = o.safety_factor * o.capstan_factor * largest
    for i, r in enumerate(need):
        cab = actuation.choose_cable(r, cables) if np.isfinite(r) else None
        assert _same(got_s[i], np.nan if cab is None else cab.breaking_strength_n), i
        assert got_ok[i] == (cab is not None and bool(np.isfinite(r) and cab.breaking_strength_n >= r)), i
    assert got_ok.any() and not got_ok.all()
