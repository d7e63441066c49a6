"""Optimal synthesis: the robot radii and anchor holes that minimise the required peak tension of one
patient under the therapy envelope, subject to every design check (docs/optimize.md).

Design space (what the model leaves free once the patient's axes are given): the robot platform and
base ring radii ``r_p``, ``r_b`` (rings centred on the pivot, eqs. 33-38) and the angle of each cable's
hole about the pivot on the base ring, and the twist: each platform hole at its base hole's angle plus
+-d, one |d| for the four cables (signs of ``search.TWIST_PATTERNS``), so the four neutral lengths stay
equal (d = 0: radial cables, as the synthesis makes them), on the ring's hole grid (``synthesis.snap_step_deg``, 5 deg on
rings above 74.5 mm). The platform plane (the sole) and the base plane (z = 0 of the shank frame) are
the anatomy's; the pretension changes the stiffness only, not the required peak (docs/loads.md).

Objective: the required peak tension ``max over poses and box corners of t*(b)`` (the closed form
``envelope.box_peak_tensions`` on the structure matrix, the value the vertex solver of
``designtool design`` returns), infinite for a design that fails a geometric check (force closure, no
singularity, clearance, coronal arc, stroke) on the evaluation grid or that no motor with a printed unit
carries (the motor rule of ``motor_capacity``, ``search.evaluate(motor=...)``; docs/optimize.md).

Search (deterministic, no random numbers):

1. *screen*: every unordered pair of lines through the pivot (cables 1, 2 at the two ends of the first
   line, 3, 4 of the second, as the synthesis places them; swapping the lines or the ends of a line only
   renumbers the cables, so an unordered pair of distinct lines is one design) on a coarse angle grid,
   times a grid of radii, on a coarse ROM grid, plus the heuristic's own holes;
2. *refine*: from the best screened seeds, a pattern search on the hole grid and the radii (every cable
   one hole either way, each line turned by one hole, each radius by +-delta, delta halved to the radius
   resolution), best improvement first, on the population ROM grid;
3. *polish*: ``scipy.optimize.minimize`` (Nelder-Mead) over the two radii at the best holes on the
   design's ROM grid, rounded to the radius resolution; the optimum is then built by
   ``build_design`` with the chosen radii and holes, whose checks are the verdict;
4. *inside the buildable set* (a ``screen`` given, ``design --optimize``): the results in order until four
   pass the parts' cheap screen and every design check, then a pattern search on the design grid whose
   every move passes the screen (holes a screen blamed are avoided), then the full ``accept``;
5. *without the motor rule* (a ``screen`` given): when the search without the motor rule finds a peak more
   than ``FREE_PASS_MARGIN_N`` below step 4's optimum, step 4 again from its results (the full ``accept``
   still asks for a printed unit): a carried design may lie beyond designs the printed motor does not carry.
   The end points of steps 4 and 5 are built in full only after both climbs, best first (one full build when
   the best passes: the result of building step 4's first, then step 5's better ones).

Twisted cables (``max_twist_deg`` > 0): the best radial screened designs are screened again with every
twist of the grid, and the pattern searches move the twist too.

A left foot is optimised as its right twin and mirrored (hole angle -> -angle), as the synthesis does.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from . import vectorized
from ..core import inputs
from ..patient.ankle import PatientSpec
from .pipeline import ROBOT_RADIUS_RANGE_MM, Design, DesignOptions, build_design
from .search import (MAX_ACCEPT_TRIES, TWIST_PATTERNS, Candidate, Evaluation, PatientFrame, Search,  # noqa: F401
                     evaluate, patient_frame, step_rad)

METHOD = ("optimize/3: screen line pairs x radii x twist, pattern search on the hole grid, Nelder-Mead on the radii, "
          "pattern search inside the parts' screen; a motor with a printed unit carries every candidate")
GEOMETRIC_CHECKS = ("force_closure", "no_singularity", "clearance", "coronal_arc_covers_rom", "stroke_within_limits")


@dataclasses.dataclass(frozen=True)
class OptimizeOptions:
    """Bounds and resolution of the search. Radii in mm; a radius the design options fix (a printed size)
    is not searched. ``screen_step_deg`` is the angle grid of the screening (a multiple of the hole step)."""

    platform_radius_range_mm: tuple = (60.0, 180.0)
    base_radius_range_mm: tuple = (60.0, 180.0)
    radius_resolution_mm: float = 0.5
    screen_radii: int = 5  # radii per ring in the screening grid
    screen_step_deg: float = 10.0
    screen_grid_n: int = 5
    refine_grid_n: int = vectorized.POPULATION_GRID_N
    seeds: int = 4
    max_twist_deg: float = 30.0  # largest |d| of twisted cables (0: radial cables only, the search of optimize/1)
    twist_screen: int = 40  # best radial screened designs whose twisted variants are screened too

    def checked(self):
        rng = []
        for name in ("platform_radius_range_mm", "base_radius_range_mm"):
            v = getattr(self, name)
            if not isinstance(v, (list, tuple)) or len(v) != 2:
                raise ValueError(f"{name}: needs two numbers LO HI (mm)")
            lo = inputs.in_range(f"{name} lo", v[0], *ROBOT_RADIUS_RANGE_MM, unit="mm")
            rng.append((lo, inputs.in_range(f"{name} hi", v[1], lo, ROBOT_RADIUS_RANGE_MM[1], unit="mm")))
        return OptimizeOptions(rng[0], rng[1],
                               inputs.in_range("radius_resolution_mm", self.radius_resolution_mm, 0.01, 10, unit="mm"),
                               inputs.integer("screen_radii", self.screen_radii, 1, 20),
                               inputs.in_range("screen_step_deg", self.screen_step_deg, 1, 90, unit="deg"),
                               inputs.integer("screen_grid_n", self.screen_grid_n, 2, 21),
                               inputs.integer("refine_grid_n", self.refine_grid_n, 2, 51),
                               inputs.integer("seeds", self.seeds, 1, 20),
                               inputs.in_range("max_twist_deg", self.max_twist_deg, 0, 90, unit="deg"),
                               inputs.integer("twist_screen", self.twist_screen, 0, 1000))

    def to_json(self):
        return {k: list(v) if isinstance(v, tuple) else v for k, v in dataclasses.asdict(self).items()}


@dataclasses.dataclass(frozen=True)
class OptimizeResult:
    """The heuristic design and the optimum beside it, the search settings and the evaluation count."""

    heuristic: Design
    optimum: Design
    options: OptimizeOptions
    evaluations: int
    hole_step_deg: float
    fixed_radii: tuple  # (platform fixed?, base fixed?)
    accept: dict | None = None  # candidates offered to / rejected by the caller's further constraint

    @property
    def improved(self):
        return _rank(self.optimum) < _rank(self.heuristic)


def _rank(d: Design):
    """Order of designs: every check passing first, then every geometric check, then the lowest peak."""
    geo = all(c.passed for c in d.checks if c.name != "therapy_envelope" and c.name != "cable_strength")
    peak = d.actuation.envelope.required_peak_n
    return (not d.passed, not geo, peak if np.isfinite(peak) else np.inf)


MAX_STARTS = 4  # screened starting points of the constrained search, each climbed and built in full
MAX_SCREEN_CALLS = 60  # cheap parts screens (``screen``) of the constrained local search (8 / 120 measured: the same
# four named optima at 1.3-1.6 x the CPU, docs/optimize.md "The optima with the meter outside the enlarged base ring")
FREE_PASS_MARGIN_N = 0.5  # step 5 runs when the search without the motor rule beats step 4's optimum by more
BAD_HOLE_BUCKET_MM = 5.0  # a hole a screen blamed is avoided on rings within this bucket of radius


def optimize_design(spec: PatientSpec = PatientSpec(), options: DesignOptions = DesignOptions(),
                    opt: OptimizeOptions = OptimizeOptions(), accept=None, screen=None, free_screen=None) -> OptimizeResult:
    """The heuristic design of ``options`` and the optimum over the radii, holes and twist (module doc).

    ``accept(design) -> bool`` is a further constraint a higher layer knows (the printed parts build and
    assemble: ``batch.parts_buildable``). ``screen(design) -> faults`` is its cheap part (the parts' builders
    without meshing: ``batch.parts_screen``): the (cable, ring) holes at fault, ``((0, ""),)`` for a fault of no
    hole, empty when the design passes: with it the search runs *inside* the screened set (module
    doc, step 4): the unconstrained results in order until four pass the screen and every design check,
    then a pattern search from it whose every move must pass the screen too, then ``accept``; without it the
    candidates are offered best first until one passing every check is accepted (at most
    :data:`MAX_ACCEPT_TRIES` builds). ``free_screen``: the screen of step 5 (the parts alone, where
    ``screen`` also refuses a motor without a printed unit; ``accept`` asks for it at the end)."""
    options = options.checked()
    opt = opt.checked()
    if options.anchor_angles_deg is not None:
        raise ValueError("anchor_angles_deg: the optimiser chooses the holes; do not give them with --optimize")
    heuristic = build_design(spec, options)
    pf = patient_frame(spec, options)
    s = Search(pf, options, opt, motor="printed")  # the printed motor carries it (docs/optimize.md)
    results = s.run_search()
    if screen is None:
        results = _free_climbs(s, pf, options, opt, results)
    ok = (lambda d: True) if accept is None else accept
    built = {}  # (radii, holes) of the options -> Design: a candidate the screen built is not built again below

    def design_of(cand):  # the same options (the rest is ``options``): the same design
        o = _options_of(cand, options, pf.left)
        k = (o.robot_platform_radius_mm, o.robot_base_radius_mm, o.anchor_angles_deg)
        if k not in built:
            built[k] = build_design(spec, o)
        return built[k]

    best, rejected, tried = None, 0, set()
    queue = [c for _, c in results[:2]]
    queue += [c for _, c in results[2:]] + ([c for v, c in s.screened if np.isfinite(v)] if accept else [])
    if screen is not None:
        # 4. the climbs inside the screened set (screens only); then 5. the search without the motor rule, when its
        # best is better: a design the printed motor carries can lie beyond candidates it does not carry (the woman
        # P50: 107.5 N there, 124.8 N climbing inside the carried set); ``accept`` still asks for the printed unit, so
        # only a carried end point is taken. The end points are built in full (``accept``) only after both climbs,
        # best first: one full build when the best passes (the result of accepting step 4's first, then step 5's
        # better ones)
        res = opt.radius_resolution_mm
        pts4 = _climbed(s, queue, screen, design_of)
        free = Search(pf, options, opt)
        free_results = free.run_search()
        state = {"rejected": 0, "tried": set(), "done": set()}

        def offer(points, better_than=None):  # the first ``accept`` takes, of those ranked before ``better_than``
            for c, d in points:
                if better_than is not None and better_than.passed and not _rank(d) < _rank(better_than):
                    break  # sorted: none after it is better either
                k = c.key(res)
                if k in state["done"]:
                    continue
                state["done"].add(k)
                state["tried"].add(k)
                if ok(d):
                    return d
                state["rejected"] += 1
            return None

        def bar(d):
            return _rank(d)[2] if d is not None and d.passed else np.inf

        def step5():
            fq = [c for _, c in free_results] + [c for v, c in free.screened if np.isfinite(v)]
            out = _climbed(free, fq, screen if free_screen is None else free_screen, design_of)
            s.screen_calls += free.screen_calls
            return out

        lead = pts4[0][1] if pts4 else None
        pts5 = step5() if free_results and free_results[0][0] < bar(lead) - FREE_PASS_MARGIN_N else None
        best = offer(pts5, lead) if pts5 is not None and lead is not None and lead.passed else None
        if best is None:
            best4 = offer(pts4)
            if best4 is not None and best4 is not lead:  # step 4's first end point refused: its bar is the accepted one's
                if pts5 is None and free_results and free_results[0][0] < bar(best4) - FREE_PASS_MARGIN_N:
                    pts5 = step5()
            b2 = offer(pts5, best4) if pts5 is not None else None
            best = b2 if b2 is not None and b2.passed else best4
        rejected, tried = state["rejected"], state["tried"]
        queue = [] if best is not None and best.passed else queue  # else: the ranked list as before
    for k, cand in enumerate(queue):
        if k >= 2 and (best is not None and best.passed or k >= MAX_ACCEPT_TRIES):
            break
        if k < 2:  # 3. polish the radii of the best two on the design grid
            cand = s.polish(cand)
        if cand.key(opt.radius_resolution_mm) in tried:
            continue
        tried.add(cand.key(opt.radius_resolution_mm))
        d = design_of(cand)
        if not ok(d):
            rejected += 1
            continue
        if best is None or _rank(d) < _rank(best):
            best = d
    if best is None or (_rank(heuristic) <= _rank(best) and ok(heuristic)):
        best = heuristic
    step = float(np.degrees(step_rad(best.layout.robot_platform_radius_mm, best.layout.robot_base_radius_mm,
                                      s.base_step)))
    return OptimizeResult(heuristic, best, opt, s.count, step, s.fixed,
                          None if accept is None and screen is None else {"offered": len(tried), "rejected": rejected,
                                                                          "screened": s.screen_calls})


FREE_CLIMBS = 4  # the search without the motor rule: its best end points climbed inside the carried set (model alone)


def _free_climbs(s, pf, options, opt, results):
    """Step 5 without the parts (the model alone: ``fit_each``, ``batch --optimize`` without parts): when the
    search without the motor rule ends better than the search with it by more than :data:`FREE_PASS_MARGIN_N`,
    its :data:`FREE_CLIMBS` best end points are climbed inside the set the printed motor carries
    (:meth:`Search.climb`, every move scored with the motor rule) and merged into ``results`` by their score on
    the refine grid. The motor rule cuts the set the screen's coarse grid sees: a patient whose good designs are
    speed-limited on the XM430-W350 can have no carried design among the screened seeds, and the climbs from the
    lowest peaks then end at small rings (docs/optimize.md, "The model-alone search and the printed motor")."""
    free = Search(pf, options, opt).run_search()
    best = results[0][0] if results else np.inf
    if not free or not free[0][0] < best - FREE_PASS_MARGIN_N:
        return results
    res = opt.radius_resolution_mm
    seen = {c.key(res) for _, c in results}
    ends = []
    for _, c in free[:FREE_CLIMBS]:
        e = s.climb(c, lambda _c: True)
        if e.key(res) not in seen:
            seen.add(e.key(res))
            ends.append((float(s.run([e], opt.refine_grid_n).score[0]), e))
    return sorted(results + ends, key=lambda t: t[0])  # stable: ties keep the search's own first


def _climbed(s, queue, screen, design_of):
    """Step 4 (module doc): the climbs inside the set ``screen`` accepts (``design_of(candidate)``: its design,
    built once), screens only: [(candidate, design)] of the end points and their starts, best first (ties keep
    the starts' order); the caller offers them to the full build."""
    res = s.opt.radius_resolution_mm
    memo = {}
    bad = set()  # (ring, radius bucket, hole angle) a screen blamed: a candidate with such a hole is not screened

    def holes(c):
        return [(ring, int(round(r / BAD_HOLE_BUCKET_MM)), int(round(np.degrees(a))) % 360)
                for ring, r, angs in (("platform", c.rp, c.platform_rad), ("base", c.rb, c.angles_rad)) for a in angs]

    def passes(c):
        k = c.key(res)
        if k not in memo:
            if s.screen_calls >= MAX_SCREEN_CALLS or any(h in bad for h in holes(c)):
                return False
            s.screen_calls += 1
            d = design_of(c)
            geo = all(ch.passed for ch in d.checks if ch.name not in ("therapy_envelope", "cable_strength",
                                                                         "motor_capacity"))
            faults = tuple(screen(d)) if geo else ()
            hs = holes(c)
            for cable, ring in faults:  # the blamed holes (cable 1..4 of this foot = of its right twin)
                if 1 <= cable <= 4 and ring in ("platform", "base"):
                    bad.add(hs[(0 if ring == "platform" else 4) + cable - 1])
            memo[k] = (geo and not faults, d)
        return memo[k][0]

    starts, seen = [], set()
    for c in queue:
        if len(starts) >= MAX_STARTS or s.screen_calls >= MAX_SCREEN_CALLS // 2:
            break
        if c.key(res) in seen:
            continue
        seen.add(c.key(res))
        if passes(c):
            starts.append(c)
    # every start climbed first (screens only), then the end points (else their starts) best first
    points = []
    for c in starts:
        for cur in dict.fromkeys([s.climb(c, passes), c]):
            if cur.key(res) not in {p.key(res) for p in points}:
                points.append(cur)
    points.sort(key=lambda p: _rank(memo[p.key(res)][1]))  # stable: ties keep the starts' order
    return [(p, memo[p.key(res)][1]) for p in points]


def _options_of(cand: Candidate, options: DesignOptions, left: bool) -> DesignOptions:
    """Design options with the candidate's radii and holes (mirrored for a left foot), in degrees: the
    platform row is the base row plus the twist (equal rows for radial cables)."""
    def row(v):
        deg = np.degrees(np.array(v))
        deg = (deg + 180.0) % 360.0 - 180.0
        if left:
            deg = -deg
        return tuple(round(float(x), 6) + 0.0 for x in deg)

    base = row(cand.angles_rad)
    plat = row(cand.platform_rad) if any(cand.twist_rad) else base
    return dataclasses.replace(options, robot_platform_radius_mm=round(cand.rp, 6),
                               robot_base_radius_mm=round(cand.rb, 6), anchor_angles_deg=(plat, base))


# -- summaries -----------------------------------------------------------------------------------
def design_summary(d: Design) -> dict:
    """Peak, margin, clearance and stroke of a design beside its verdicts (strict-JSON ready)."""
    e = d.actuation.envelope
    peak = e.required_peak_n
    fin = np.isfinite(peak)
    L = d.layout
    pp, bp = L.anchor_angles_deg("pivot")
    stroke = float(np.max(d.max_lengths_mm - d.min_lengths_mm))
    return {"design_id": d.design_id, "passed": bool(d.passed), "failed_checks": list(d.failed_checks),
            "required_peak_tension_n": float(peak) if fin else None, "t_max_n": e.t_max_n,
            "margin_n": float(e.t_max_n - peak) if fin else None, "held_share": e.held_share,
            "min_clearance_mm": float(d.clearance.min_clearance_mm), "clearance_limit_mm": float(d.options.clearance_mm),
            "max_stroke_mm": stroke, "stroke_limit_mm": float(d.options.max_stroke_mm),
            "coronal_arc_deg": float(d.coronal.arc_deg),
            "robot_platform_radius_mm": float(L.robot_platform_radius_mm),
            "robot_base_radius_mm": float(L.robot_base_radius_mm),
            "platform_angle_about_pivot_deg": [round(float(v), 6) for v in pp],
            "base_angle_about_pivot_deg": [round(float(v), 6) for v in bp]}


def result_doc(r: OptimizeResult) -> dict:
    """The ``optimize`` section of a manifest: method, bounds, the heuristic and the optimum side by side."""
    return {"method": METHOD, "objective": "required peak tension under the therapy envelope (N), every design "
                                           "check passing", "settings": r.options.to_json(),
            "fixed_radii": {"platform": r.fixed_radii[0], "base": r.fixed_radii[1]},
            "hole_step_deg": r.hole_step_deg, "evaluations": r.evaluations, "improved": bool(r.improved),
            "further_constraint": r.accept,
            "heuristic": design_summary(r.heuristic), "optimum": design_summary(r.optimum)}


def heuristic_note(r: OptimizeResult) -> str:
    """One line for a heuristic design that fails a check: does the optimiser find a passing design, at what peak."""
    h, o = r.heuristic, r.optimum
    hp = h.actuation.envelope.required_peak_n
    op = o.actuation.envelope.required_peak_n
    g = lambda v: f"{v:.1f} N" if np.isfinite(v) else "not held"  # noqa: E731
    head = f"the heuristic design fails {', '.join(h.failed_checks)} (peak {g(hp)})"
    who = "--optimize" if r.accept is not None else "the optimiser's search (design checks, parts not built: --optimize builds them)"
    if o.passed:
        return f"{head}; {who} finds a design passing every check at {g(op)}"
    return f"{head}; {who} finds no design passing every check (best {g(op)}, failing {', '.join(o.failed_checks)})"


# -- landscapes and fronts (notebook 08) ---------------------------------------------------------
def landscape(spec: PatientSpec, options: DesignOptions, platform_mm, base_mm, angles_deg, grid_n=None):
    """Score (required peak where every geometric check passes, else inf) over a grid of radii at fixed
    hole angles (deg about the pivot, this foot's frame): (len(platform_mm), len(base_mm))."""
    options = options.checked()
    pf = patient_frame(spec, options)
    ang = np.radians(np.asarray(angles_deg, float)) * (-1.0 if pf.left else 1.0)
    RP, RB = np.meshgrid(np.asarray(platform_mm, float), np.asarray(base_mm, float), indexing="ij")
    ev = evaluate(pf, RP.ravel(), RB.ravel(), np.broadcast_to(ang, (RP.size, 4)), options, grid_n or options.grid_n)
    return ev.score.reshape(RP.shape), ev


def pareto_front(*objectives):
    """Indices of the non-dominated points when every objective is minimised (ties kept), in order of the
    first objective."""
    X = np.stack([np.asarray(o, float) for o in objectives], -1)
    ok = np.all(np.isfinite(X), -1)
    idx = np.flatnonzero(ok)
    front = [i for i in idx if not np.any(np.all(X[idx] <= X[i], -1) & np.any(X[idx] < X[i], -1))]
    return np.array(sorted(front, key=lambda i: tuple(X[i])), int)
