"""``geometry.split_plan``'s vectorized prefilter of the splice bolts' walls (``_splice_walls_ok``, issue 32's
speed) never changes a plan: on random rings with random holes and slots, the plan with the prefilter equals the
plan of the one-start-at-a-time check alone (the prefilter replaced by "every start passes"), and the prefilter
does remove starts (so the comparison is not vacuous)."""
import numpy as np
import pytest
from designtool.cad import geometry as g


def _case(rng):
    r_in, r_out = rng.uniform(90, 140), 0.0
    r_out = r_in + rng.uniform(18, 30)
    cuts = []
    for i in range(int(rng.integers(4, 14))):
        a = rng.uniform(0, 360)
        r = rng.uniform(r_in + 4, r_out - 4)
        p = g.polar((0.0, 0.0), r, a)
        if rng.random() < 0.3:
            q = g.polar((0.0, 0.0), r, a + rng.uniform(2, 8))
            cuts.append(g.Cut(f"slot {i}", (float(p[0]), float(p[1])), (float(q[0]), float(q[1])), 2.2))
        else:
            cuts.append(g.hole(f"hole {i}", p, rng.choice([3.4, 4.5, 8.4])))
    rm = (r_in + r_out) / 2
    joint = ((rm, 8.0),) if rng.random() < 0.5 else ((rm - 5, 7.0), (rm + 5, 7.0))
    return cuts, joint, r_in, r_out


def test_the_prefilter_never_changes_a_plan(monkeypatch):
    rng = np.random.default_rng(7)
    removed, plans = [0], 0
    real = g._splice_walls_ok

    def counting(*a):
        ok = real(*a)
        removed[0] += int((~ok).sum())
        return ok

    starts = np.arange(0.0, 360.0 / 2, 0.5)
    for _ in range(60):
        cuts, joint, r_in, r_out = _case(rng)
        k = int(rng.integers(2, 5))
        monkeypatch.setattr(g, "_splice_walls_ok", counting)
        with_pf = g.split_plan((0.0, 0.0), k, cuts, joint, r_in, r_out, starts)
        monkeypatch.setattr(g, "_splice_walls_ok", lambda c, s, *a: np.ones(len(s), bool))
        without = g.split_plan((0.0, 0.0), k, cuts, joint, r_in, r_out, starts)
        assert (with_pf is None) == (without is None)
        if with_pf is not None:
            plans += 1
            assert with_pf[0] == without[0]
            assert [h.p0 for h in with_pf[1]] == [h.p0 for h in without[1]]
    assert plans >= 10 and removed[0] > 0, (plans, removed)


@pytest.mark.parametrize("joint_d", [None, 9.0])
def test_the_prefilter_is_the_wall_rule(joint_d):
    """One start: the prefilter's verdict is the walls of ``splice_holes`` (radius ``joint_d`` / 2 when given)
    against the features, by ``geometry._walls``."""
    import dataclasses
    rng = np.random.default_rng(3)
    seen = set()
    for _ in range(40):
        cuts, joint, r_in, r_out = _case(rng)
        s = float(rng.uniform(0, 180))
        holes = [h for j in range(3) for h in g.splice_holes((0.0, 0.0), s + 360.0 * j / 3, joint)]
        if joint_d is not None:
            holes = [dataclasses.replace(h, r=joint_d / 2) for h in holes]
        keep = np.array([max(c.keep_mm, 2.0) for c in cuts])
        truth = bool(np.all(g._walls(holes, cuts) >= keep[None, :]))
        q0 = np.array([[c.p0[0], c.p0[1], 0.0] for c in cuts])
        q1 = np.array([[c.p1[0], c.p1[1], 0.0] for c in cuts])
        rad = np.array([c.r for c in cuts])
        got = bool(g._splice_walls_ok((0.0, 0.0), np.array([s]), 3, joint, joint_d, q0, q1, rad, keep)[0])
        assert got == truth
        seen.add(truth)
    assert seen == {True, False}, seen
