"""The Turmell-Meter's layout on the robot (issue 28; docs/meter.md, "Layout chosen from the cables"): the module
angles, turns and centre radii chosen from the cable geometry, and the sensor geometry they give (the markers and
wire exits the identification reads). Re-exported by :mod:`designtool.mechanism.sensing`."""
from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np

from ..patient.ankle import SensorGeometry

# -- the meter's layout on the robot (issue 28; docs/meter.md) --------------------------------
LAYOUT_STEP_DEG = 0.5  # grid of the module angles searched


@dataclasses.dataclass(frozen=True)
class MeterLayout:
    """The Turmell-Meter as built on a robot: the module (and marker) angles chosen from the cable
    angles, the sensor geometry at those angles (markers on the marker plane ``marker_z_mm``), and the
    least angular distance from a module to a cable (``clearance_deg``)."""

    angles_deg: tuple  # modules A, B, C (= markers A, B, C), shank frame about z
    sensor: SensorGeometry
    clearance_deg: float  # least |module angle - cable angle|
    problems: tuple = ()  # why no layout keeps the rules (empty when it does)
    turns_deg: tuple = (0.0, 0.0, 0.0)  # each module turned about its centre (exit 1 toward the centre at 0)
    clearance_mm: float | None = None  # least plan clearance of a module from a cable (the ``clearance`` rule)
    centre_radii_mm: tuple | None = None  # each module centre's radius about the shank axis (None: the base radius)

    def centre_radius_mm(self, k):
        """Module ``k``'s centre radius (mm) about the shank axis."""
        return float(self.sensor.base_radius_mm if self.centre_radii_mm is None else self.centre_radii_mm[k])


def sensor_at(platform_radius_mm, base_radius_mm, module_radius_mm, marker_z_mm, angles_deg, platform_centre=(0.0, 0.0),
              turns_deg=(0.0, 0.0, 0.0), centre_radii_mm=None):
    """A :class:`SensorGeometry` with the modules and markers at ``angles_deg`` (the exits as
    :func:`designtool.patient.ankle.sensor_geometry`: one wire exit toward the centre, two at
    +-120 deg from it on the module radius; each module turned by ``turns_deg`` about its centre), the module
    centres on the base radius or on ``centre_radii_mm`` (one per module: the exits move with them)."""
    ang = np.radians(np.asarray(angles_deg, float))
    ring = np.stack([np.cos(ang), np.sin(ang), np.zeros(3)], -1)
    markers = platform_radius_mm * ring + np.array([platform_centre[0], platform_centre[1], marker_z_mm])
    centers = base_radius_mm * ring if centre_radii_mm is None else np.asarray(centre_radii_mm, float)[:, None] * ring
    exits = []
    for i, a in enumerate(ang):
        back = a + np.pi + math.radians(turns_deg[i])  # the first exit toward the centre (turned)
        exits.append([centers[i] + module_radius_mm * np.array([np.cos(back + w), np.sin(back + w), 0.0])
                      for w in (0.0, 2 * np.pi / 3, -2 * np.pi / 3)])
    return SensorGeometry(platform_radius_mm, base_radius_mm, module_radius_mm, marker_z_mm, markers, markers.mean(0),
                          centers, np.asarray(exits))


def _ang_dist(a, b):
    return np.abs((np.asarray(a, float) - np.asarray(b, float) + 180.0) % 360.0 - 180.0)


CENTRE_MARGIN_MM = 1.0  # a module leaves the base radius for the nearest centre radius clear by this (the fast field's error)


def meter_layout(platform_radius_mm, base_radius_mm, module_radius_mm, marker_z_mm, cable_angles_deg,
                 blocked_deg=(), min_cable_deg=20.0, min_spread_deg=60.0, platform_centre=(0.0, 0.0),
                 clearance=None, turns_deg=(0.0,), min_clearance_mm=0.0, centre_radii_mm=None, retry=False):
    """The modules' angles chosen from the cable geometry (docs/meter.md): one module in each of three
    of the four gaps between the cables (the paper's sizing rule, "the cables must be smaller than the
    base and platform used by the draw-wire sensors", kept by keeping the meter out of the cables'
    way), the three at least ``min_spread_deg`` apart, none where ``blocked_deg`` ((centre, half width)
    pairs: the sole plates above a marker's wire) says. Without ``clearance`` each module stands at the
    angle farthest from the cables' angles (``min_cable_deg``); with it -- ``clearance(angles (n,), turns
    (m,)) -> (m, n, cables)`` mm, the module's plan clearance from each cable over the ROM -- at the angle
    and turn (of ``turns_deg``) farthest from the cables themselves, and ``min_clearance_mm`` is the rule.
    ``centre_radii_mm`` (with ``clearance``): the module centres' radii a module may stand on, the first (the
    sensor base radius) preferred; ``clearance(angles, turns, radius)`` and ``blocked_deg(radius)`` are then asked
    per radius: the layout with every centre on the first radius when it keeps the rule, else each gap's module
    on the first radius whose best place there keeps it (by ``CENTRE_MARGIN_MM`` off the first radius), else on
    the radius of its best place; ``retry`` (the base radius's layout failed the exact measure): every radius,
    the first too, by ``CENTRE_MARGIN_MM``.
    ``problems`` says why when no choice keeps the rule."""
    if centre_radii_mm is not None:
        rb = float(centre_radii_mm[0])
        first = meter_layout(platform_radius_mm, base_radius_mm, module_radius_mm, marker_z_mm, cable_angles_deg,
                             blocked_deg(rb) if callable(blocked_deg) else blocked_deg, min_cable_deg, min_spread_deg,
                             platform_centre, lambda a, t: clearance(a, t, rb), turns_deg, min_clearance_mm)
        if not retry and (not first.problems or len(centre_radii_mm) == 1):  # the base radius keeps the rule: as before
            return first
        return _layout_over_radii(platform_radius_mm, base_radius_mm, module_radius_mm, marker_z_mm, cable_angles_deg,
                                  blocked_deg, min_spread_deg, platform_centre, clearance, turns_deg, min_clearance_mm,
                                  tuple(float(r) for r in centre_radii_mm), CENTRE_MARGIN_MM if retry else 0.0)
    cab = np.sort(np.asarray(cable_angles_deg, float) % 360.0)
    grid = np.arange(0.0, 360.0, LAYOUT_STEP_DEG)
    d_cab = np.min(_ang_dist(grid[:, None], cab[None, :]), axis=1)
    score = d_cab.copy()
    free = np.ones(len(grid), bool)
    for c, half in blocked_deg:
        d = _ang_dist(grid, c)
        free &= d >= half
        score = np.where(d < half, -1.0, np.minimum(score, d - half))
    turns = np.asarray(turns_deg, float)
    gaps = []
    for k in range(len(cab)):
        lo, hi = cab[k], cab[(k + 1) % len(cab)] + (360.0 if k == len(cab) - 1 else 0.0)
        inside = ((grid - lo) % 360.0 < hi - lo)
        if clearance is None:
            if inside.any() and score[inside].max() >= 0:
                i = np.flatnonzero(inside)[np.argmax(score[inside])]
                gaps.append((float(score[i]), float(grid[i]), float(d_cab[i]), 0.0, None))
            continue
        idx = np.flatnonzero(inside & free)
        if not len(idx):
            continue
        best = _best_placement(clearance, grid, idx[::4], turns, np.arange(len(turns))[::3])  # coarse: 2 deg, 15 deg
        near = idx[_ang_dist(grid[idx], best[1]) <= 4 * LAYOUT_STEP_DEG]  # then fine about the best
        tn = np.flatnonzero(_ang_dist(turns, best[3]) <= 7.5)
        best = max(best, _best_placement(clearance, grid, near, turns, tn), key=lambda t: t[0])
        gaps.append((best[0], best[1], float(d_cab[int(round(best[1] / LAYOUT_STEP_DEG)) % len(grid)]), best[3], best[4]))
    trio, problems = _three_modules(gaps, len(cab), min_spread_deg)
    angs = [t[1] for t in trio]
    clear = float(min(_ang_dist(a, c) for a in angs for c in cab))
    clear_mm = None
    if clearance is None and clear < min_cable_deg:
        problems.append(f"a module stands {clear:.1f} deg from a cable (needs {min_cable_deg:g})")
    if clearance is not None:
        clear_mm = float(min(t[0] for t in trio))
        for name, t in zip("ABC", trio):
            if t[0] < min_clearance_mm:
                problems.append(f"module {name} at {t[1]:.1f} deg stands {t[0]:.1f} mm from cable {t[4]} at best "
                                f"(needs {min_clearance_mm:g} mm more than the cable's radius and clearance)")
    turned = tuple(float(t[3]) for t in trio)
    angs = tuple(((a + 180.0) % 360.0) - 180.0 for a in angs)
    return MeterLayout(angs, sensor_at(platform_radius_mm, base_radius_mm, module_radius_mm, marker_z_mm, angs, platform_centre,
                                       turned), clear, tuple(problems), turned, clear_mm)


def _gap_best(clearance, grid, idx, turns):
    """(score, angle, -, turn, nearest cable) of the best place in one gap: coarse (2 deg, 15 deg), then fine about it."""
    best = _best_placement(clearance, grid, idx[::4], turns, np.arange(len(turns))[::3])
    near = idx[_ang_dist(grid[idx], best[1]) <= 4 * LAYOUT_STEP_DEG]
    tn = np.flatnonzero(_ang_dist(turns, best[3]) <= 7.5)
    return max(best, _best_placement(clearance, grid, near, turns, tn), key=lambda t: t[0])


def _layout_over_radii(platform_radius_mm, base_radius_mm, module_radius_mm, marker_z_mm, cable_angles_deg, blocked_deg,
                       min_spread_deg, platform_centre, clearance, turns_deg, min_clearance_mm, radii, first_margin_mm=0.0):
    """:func:`meter_layout` with each module's centre radius chosen too (its docstring)."""
    cab = np.sort(np.asarray(cable_angles_deg, float) % 360.0)
    grid = np.arange(0.0, 360.0, LAYOUT_STEP_DEG)
    d_cab = np.min(_ang_dist(grid[:, None], cab[None, :]), axis=1)
    turns = np.asarray(turns_deg, float)
    free = {}
    for r in radii:
        f = np.ones(len(grid), bool)
        for c, half in (blocked_deg(r) if callable(blocked_deg) else blocked_deg):
            f &= _ang_dist(grid, c) >= half
        free[r] = f
    gaps = []
    for k in range(len(cab)):
        lo, hi = cab[k], cab[(k + 1) % len(cab)] + (360.0 if k == len(cab) - 1 else 0.0)
        inside = ((grid - lo) % 360.0 < hi - lo)
        tried = []
        for j, r in enumerate(radii):
            idx = np.flatnonzero(inside & free[r])
            if not len(idx):
                continue
            b = _gap_best(lambda a, t: clearance(a, t, r), grid, idx, turns)
            tried.append((b, r))
            if b[0] >= min_clearance_mm + (first_margin_mm if j == 0 else CENTRE_MARGIN_MM):
                break
        if not tried:
            continue
        b, r = tried[-1] if tried[-1][0][0] >= min_clearance_mm else max(tried, key=lambda t: t[0][0])
        gaps.append((b[0], b[1], float(d_cab[int(round(b[1] / LAYOUT_STEP_DEG)) % len(grid)]), b[3], b[4], r))
    trio, problems = _three_modules(gaps, len(cab), min_spread_deg, (radii[0],))
    angs = [t[1] for t in trio]
    clear = float(min(_ang_dist(a, c) for a in angs for c in cab))
    for name, t in zip("ABC", trio):
        if t[0] < min_clearance_mm:
            problems.append(f"module {name} at {t[1]:.1f} deg stands {t[0]:.1f} mm from cable {t[4]} at best "
                            f"(needs {min_clearance_mm:g} mm more than the cable's radius and clearance)")
    turned = tuple(float(t[3]) for t in trio)
    rads = tuple(float(t[5]) for t in trio)
    angs = tuple(((a + 180.0) % 360.0) - 180.0 for a in angs)
    return MeterLayout(angs, sensor_at(platform_radius_mm, base_radius_mm, module_radius_mm, marker_z_mm, angs, platform_centre,
                                       turned, rads), clear, tuple(problems), turned, float(min(t[0] for t in trio)), rads)


def _three_modules(gaps, n_cables, min_spread_deg, tail=()):
    """The three gaps (score, angle, ...) whose worst score is best among those at least ``min_spread_deg`` apart,
    as modules A, B, C in order of angle from the back of the foot (180 deg, the paper's A), and the problems:
    when no three are that far apart, the three best (evenly spaced fillers ``(0, angle, 0, 0, None) + tail`` for
    missing gaps) and the problem named."""
    best, problems = None, []
    for trio in itertools.combinations(gaps, 3):
        angs = sorted(t[1] for t in trio)
        if min(_ang_dist(angs[i], angs[(i + 1) % 3]) for i in range(3)) < min_spread_deg:
            continue
        key = min(t[0] for t in trio)
        if best is None or key > best[0]:
            best = (key, trio)
    if best is None:
        problems.append(f"no three of the {len(gaps)} free gaps between the {n_cables} cables are {min_spread_deg:g} deg apart")
        trio = tuple(sorted(gaps, key=lambda t: t[0], reverse=True)[:3]) or tuple(
            (0.0, a, 0.0, 0.0, None) + tail for a in (180.0, 300.0, 60.0))
        while len(trio) < 3:
            trio = trio + ((0.0, (trio[-1][1] + 120.0) % 360.0, 0.0, 0.0, None) + tail,)
    else:
        trio = best[1]
    return sorted(trio, key=lambda t: (t[1] - 180.0) % 360.0), problems


def _best_placement(clearance, grid, idx, turns, tn):
    """(score mm, angle, -, turn, nearest cable) of the best of the angles ``grid[idx]`` and turns ``turns[tn]``."""
    if not len(idx) or not len(tn):
        return (-math.inf, float(grid[idx[0]]) if len(idx) else 0.0, 0.0, float(turns[0]), None)
    c = np.asarray(clearance(grid[idx], turns[tn]), float)  # (turns, angles, cables)
    least = c.min(-1)
    t, i = np.unravel_index(int(np.argmax(least)), least.shape)
    return (float(least[t, i]), float(grid[idx[i]]), 0.0, float(turns[tn[t]]), int(np.argmin(c[t, i])) + 1)
