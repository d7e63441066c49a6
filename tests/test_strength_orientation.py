"""Strength by print orientation (issue 20, fix 10): the allowable of a load case follows how its stress
runs against the layers of the print pose; the butt joints of a split ring under the ring's moment and
shear at the cut; the platform ring as a closed curved beam, with its torsion.

Independent truths: a hand derivation of the closed ring under four alternating loads (its planes of
symmetry fix the statically indeterminate moment without the stiffnesses), a hand statics of the
half-ring beam at a cut, and the issue's own figure for the cut on the 180 mm bed (11.1 N m, 98 % of
the ring's largest moment)."""
import math

import numpy as np
import pytest

from designtool.cad import hardware as hw, parts as P, printers, strength as S

PR = printers.get_printer()
X = PR.material.yield_mpa


@pytest.mark.parametrize("gj_over_ei", [0.2, S.gj_over_ei_rect(23.5, 20.0), 5.0])
def test_closed_ring_under_four_loads_by_hand(gj_over_ei):
    """Supports (up) at 0 and 180 deg, loads F (down) at 90 and 270 deg. The sections at 0 and 90 deg are
    planes of symmetry: no torsion there. From 0 deg, the shear F/2 and the support moment M0 give, at
    phi on the first quadrant, T = -M0 sin(phi) + F R / 2 (1 - cos(phi)); T(90 deg) = 0 makes M0 = F R / 2,
    so M_b = F R / 2 (cos - sin) and T = F R / 2 (1 - cos - sin), whatever GJ / EI."""
    R, F = 100.0, 10.0
    th, Mb, T = S.curved_ring_moments(R, [(-F, 90.0), (-F, 270.0)], (0.0, 180.0), gj_over_ei)
    q = th < math.pi / 2
    Mw = F * R / 2 * (np.cos(th[q]) - np.sin(th[q]))
    Tw = F * R / 2 * (1 - np.cos(th[q]) - np.sin(th[q]))
    sign = np.sign(Mb[q][0] * Mw[0])
    assert np.abs(Mb[q] - sign * Mw).max() < 1e-6 * F * R
    assert np.abs(T[q] - sign * Tw).max() < 1e-6 * F * R
    # the largest torsion, at 45 deg: F R / 2 (sqrt 2 - 1)
    assert np.abs(T).max() == pytest.approx(F * R / 2 * (math.sqrt(2) - 1), rel=1e-4)


def test_the_orientation_switch_changes_the_allowable(rec):
    """The post is printed upright and bent along z: across its layers. The same post printed on its side
    (build direction x) is bent in its layers: the same stress, the in-plane allowable."""
    loads = S.Loads.for_record(rec)
    up = S.anchor_post(rec, PR, loads)
    side = S.anchor_post(rec, PR, loads, print_up=(1.0, 0.0, 0.0))
    assert up.layers == "interlayer" and up.allow_mpa == pytest.approx(0.522 * X)
    assert side.layers == "in-plane" and side.allow_mpa == X and side.stress_mpa == up.stress_mpa
    assert side.safety_factor / up.safety_factor == pytest.approx(1 / 0.522)
    # a ring and the bridge are bent in their layers
    assert S.ring(rec, PR, loads, "fixed").layers == S.bridge(rec, PR, loads).layers == "in-plane"
    # between: 60 deg out of the layers, sigma sin^2 = 0.75 sigma across them governs: Z / 0.75
    a60, lab = S.allowable(PR.material, (0.0, math.cos(math.radians(60)), math.sin(math.radians(60))))
    assert a60 == pytest.approx(0.522 * X / 0.75) and lab.startswith("60 deg")


def test_a_smaller_post_fails_at_the_interlayer_allowable(rec, monkeypatch):
    loads = S.Loads.for_record(rec)
    assert S.anchor_post(rec, PR, loads).safety_factor >= S.MIN_SAFETY_FACTOR  # the default post holds (3.5 mm wall)
    # the bolts one hole step out (the post before its fairlead mouth stepped them out)
    monkeypatch.setattr(P, "post_footprint", lambda rec, a: P.footprint(rec.radii.robot_platform, a, hw.CABLE_HOLE_D))
    monkeypatch.setattr(P, "POST_BOSS_R", P.POST_BOSS_R - 2.0)  # 1.5 mm wall round the counterbores
    thin = S.anchor_post(rec, PR, loads)
    assert thin.layers == "interlayer" and thin.safety_factor < S.MIN_SAFETY_FACTOR
    check = S.strength_check(S.evaluate(rec, PR, loads))
    assert not check["passed"] and "anchor_post" in check["detail"]
    # printed in its layers the thin post would hold
    assert S.anchor_post(rec, PR, loads, print_up=(1.0, 0.0, 0.0)).safety_factor >= S.MIN_SAFETY_FACTOR


def _beam_by_statics(loads_half, S_len, x):
    """Moment and shear of a simply supported beam at x: R_A x - sum F (x - a) over the loads passed."""
    RA = sum(F * (S_len - a) for F, a in loads_half) / S_len
    M = RA * x - sum(F * (x - a) for F, a in loads_half if a < x)
    V = RA - sum(F for F, a in loads_half if a < x)
    return M, V


def test_splice_joint_by_hand(rec):
    """Fixed ring cut in 3 from 60 deg, 90 N on every cable: the cut moment from statics, the tie force
    M / a, a = (20 + 8) / 2 mm, the bar's width at the cut 2 x 7 + 2 x 7.5 = 29 mm, 8 mm thick (hardware.SPLICE_BAR_T)."""
    loads = S.Loads(cable_tension_n=(90.0,) * 4)
    r = rec.radii.robot_platform
    u = S.cable_directions(rec)
    angs = P.post_angles(rec, "fixed", "platform")
    cuts = [60.0, 180.0, 300.0]
    by_hand = []
    for c in cuts:
        half = 0 if c % 360 < 180 else 1
        lh = [(90.0 * abs(uz), math.radians(a % 360 - 180 * half) * r) for uz, a in zip(u[:, 2], angs)
              if (a % 360 < 180) == (half == 0)]
        by_hand.append(_beam_by_statics(lh, math.pi * r, math.radians(c % 360 - 180 * half) * r))
    M, V = S.ring_moment_at(rec, loads, "fixed", cuts)
    assert np.allclose(M, [m for m, _ in by_hand]) and np.allclose(np.abs(V), [abs(v) for _, v in by_hand])
    Mmax = max(abs(m) for m, _ in by_hand)
    res = {x.formula.split(" =")[0] + x.what.split(",")[0]: x for x in S.splice_joints(rec, PR, loads, "fixed", 60.0, 3)}
    tension = next(x for x in res.values() if x.what.startswith("bar tension"))
    t_ring = P.platform_ring_t(rec)
    tb = 8.0
    F = Mmax / ((t_ring + tb) / 2)
    width = 2 * 7.0 + 2 * 7.5
    w, s = 3 * 1.125 * 0.4, 4 * 0.2
    A_eff = width * tb - (1 - 0.4) * (width - 2 * w) * (tb - 2 * s)
    assert tension.stress_mpa == pytest.approx(F / A_eff, rel=1e-9) and tension.layers == "in-plane"
    bearing = next(x for x in res.values() if x.what.startswith("M4 bearing"))
    assert bearing.stress_mpa == pytest.approx(F / 2 / (4.0 * (tb - 3.4) + 7.0 * 3.4), rel=1e-9)
    shear = next(x for x in res.values() if x.what.startswith("M4 shear"))
    assert shear.stress_mpa == pytest.approx(F / 2 / 8.78) and shear.allow_mpa == pytest.approx(0.577 * 640.0)
    bend = next(x for x in res.values() if x.what.startswith("bar bending"))
    I, c = S.skin_section(width, tb, PR)
    assert bend.stress_mpa == pytest.approx(max(abs(v) for _, v in by_hand) * 8.0 * c / I, rel=1e-9)


def test_the_cut_on_the_180_bed_carries_what_the_issue_measured(rec):
    """Issue 20, fix 10: the default patient's fixed ring on the 180 mm bed, cut at 243.5 deg, carries
    11.1 N m, 98 % of the ring's largest moment."""
    loads = S.Loads.for_record(rec)
    M, _ = S.ring_moment_at(rec, loads, "fixed", [243.5])
    b, t = S.ring_section(rec, "fixed")
    I, c = S.skin_section(b, t, PR)
    Mmax = S.ring(rec, PR, loads, "fixed").stress_mpa * I / c
    assert abs(M[0]) / 1000 == pytest.approx(11.1, abs=0.05)
    assert abs(M[0]) / Mmax == pytest.approx(0.98, abs=0.01)


def test_evaluate_checks_the_cuts_and_the_torsion(rec, default_parts):
    splits = S.splits_of(default_parts)
    assert set(splits) >= {"platform_ring", "reconfigurable_platform_ring"}
    assert all(k == p.segments for p in default_parts if p.name in splits for _, k in [splits[p.name]])
    without = S.evaluate(rec, PR)
    with_cuts = S.evaluate(rec, PR, splits=splits)
    assert not any(r.part.endswith("_splice") for r in without)
    sp = [r for r in with_cuts if r.part.endswith("_splice")]
    assert len(sp) == 8 and {r.layers for r in sp} == {"in-plane", "steel"}
    curved = [r for r in with_cuts if r.what.startswith("closed curved ring")]
    assert len(curved) == 2 and all(math.isfinite(r.safety_factor) and r.stress_mpa > 0 for r in curved)
    # torsion of the curved ring is in the figure: the combined stress is at least the bending alone
    r = rec.radii.robot_platform
    u = S.cable_directions(rec)
    loads = S.Loads.for_record(rec)
    at = [(-T * abs(uz), a) for T, uz, a in zip(loads.cable_tension_n, u[:, 2], P.post_angles(rec, "fixed", "platform"))]
    b, t = S.ring_section(rec, "fixed")
    _, Mb, T = S.curved_ring_moments(r, at, (0.0, 180.0), S.gj_over_ei_rect(b, t))
    I, c = S.skin_section(b, t, PR)
    fixed = next(x for x in curved if x.part == "platform_ring")
    assert fixed.stress_mpa >= np.abs(Mb).max() * c / I - 1e-9 and np.abs(T).max() > 0
    js = [r.to_json() for r in with_cuts]
    assert all(isinstance(j["safety_factor"], float) and j["layers"] for j in js)
