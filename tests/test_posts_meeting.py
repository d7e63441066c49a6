"""The parts screen's post-overlap test (``cad.parts.ring.posts_meeting``, issue 30) against the solids: the anchor
post the build makes (``ring.anchor_post``), placed at each instance of each ring configuration, intersected pair by
pair with manifold3d (the assembly's ``no_overlap`` way); the screen must name exactly the cables whose posts share
volume, on designs whose holes are spread (none), crowded (two posts side by side), one degree either side of
the boundary."""
import itertools

import pytest

from designtool.cad import joints as J
from designtool.cad.parts import ring
from designtool.design import DesignOptions, build_design
from designtool.io.manifest import record_of


def _record(platform_deg):
    base = (30.0, -150.0, 120.0, -60.0)
    return record_of(build_design(options=DesignOptions(anchor_angles_deg=(platform_deg, base))))


def _meeting_by_solids(rec):
    spec = ring.anchor_post(rec)
    out = set()
    for config in ("fixed", "reconfigurable"):
        placed = [(a.cable, spec.solid.transform(J.affine(T))) for a, T in zip(rec.anchors, spec.instances(config))]
        for (ca, sa), (cb, sb) in itertools.combinations(placed, 2):
            if (sa ^ sb).volume() > 0.1:  # mm3
                out |= {ca, cb}
    return out


@pytest.mark.parametrize("platform_deg, expect_some", [
    ((30.0, -150.0, 120.0, -60.0), False),  # the published spread: no two posts near
    ((30.0, -150.0, 36.0, -60.0), True),  # posts 1 and 3 six degrees apart: side by side
    ((30.0, -150.0, 58.0, -60.0), True),  # 28 deg apart: the bolt bosses still meet (the boundary, at 1700 mm)
    ((30.0, -150.0, 59.0, -60.0), False),  # 29 deg apart: clear
])
def test_posts_meeting_names_the_cables_whose_post_solids_overlap(platform_deg, expect_some):
    rec = _record(platform_deg)
    truth = _meeting_by_solids(rec)
    assert bool(truth) == expect_some, truth  # the premise of each case
    assert ring.posts_meeting(rec) == truth
