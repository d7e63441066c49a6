"""The search of the optimiser (docs/optimize.md, steps 1-4) for one patient frame: the patient as the vectorized
checks see it (right twin), the evaluation of many candidate designs at once, candidates (radii, holes, twist)
and the pattern searches; :mod:`designtool.design.optimize` runs it and builds the optimum."""
from __future__ import annotations

import dataclasses
import itertools

import numpy as np

from . import vectorized
from .pipeline import DesignOptions
from ..mechanism import collision, envelope as _envelope, loads as _loads, synthesis
from ..patient.ankle import MIRROR, PatientSpec, build_ankle_model

_BLOCK = 20_000  # designs x poses per evaluation block
_MOTOR_CHUNK = 4  # moves whose motor rule is evaluated together (Search.best_move)
MAX_ACCEPT_TRIES = 40  # candidates built and offered to ``accept`` before giving up (optimize.optimize_design)


# -- the patient as the vectorized checks see it (right twin) ------------------------------------
@dataclasses.dataclass(frozen=True)
class PatientFrame:
    """One patient in its right-twin frame: axes (unit directions, points r1 on TC and r2 on ST), the
    platform plane, body radius, pivot (x, y), the foot's weight and the load case of the options."""

    w1: np.ndarray
    w2: np.ndarray
    q1: np.ndarray
    q2: np.ndarray
    zp: float
    body_radius_mm: float
    pivot_xy: np.ndarray
    mass_kg: float
    com_mm: np.ndarray
    gravity_dir: np.ndarray
    height_mm: float
    foot_width_mm: float
    ankle_height: float  # fraction of stature (coronal section)
    left: bool
    heuristic_radii_mm: tuple  # (platform, base) of the published scaling


def patient_frame(spec: PatientSpec, options: DesignOptions) -> PatientFrame:
    """The right-twin frame of a patient and the resolved load of ``options`` (docs/loads.md)."""
    model = build_ankle_model(spec)
    left = model.patient.side == "left"
    tc, st = (model.tc.mirrored(), model.st.mirrored()) if left else (model.tc, model.st)
    M = MIRROR if left else np.eye(3)
    s = model.sensor
    layout = synthesis.synthesize_layout(tc, st, s.platform_z_mm, s.platform_radius_mm, s.base_radius_mm, "right")
    load = _loads.patient_load(options.load_case, model.patient.height_mm, model.patient.sex, model.foot_length_mm,
                               model.ankle_height_mm, s.platform_z_mm)
    return PatientFrame(tc.omega, st.omega, M @ model.r1, M @ model.r2, float(s.platform_z_mm),
                        float(model.foot_width_mm / 2.0), layout.pivot_base[:2].copy(), float(load.foot.mass_kg),
                        M @ np.asarray(load.foot.com_mm, float), M @ np.asarray(load.foot.gravity_dir, float),
                        float(model.patient.height_mm), float(model.foot_width_mm), float(model.proportions.ankle_height),
                        left, (layout.robot_platform_radius_mm, layout.robot_base_radius_mm))


@dataclasses.dataclass(frozen=True)
class Evaluation:
    """Per candidate design (D,): required peak tension (N, inf where not held), the geometric check
    values and verdicts, and ``ok`` (every geometric check passes)."""

    peak_n: np.ndarray
    largest_finite_n: np.ndarray
    fc_all: np.ndarray
    n_bad: np.ndarray
    stroke_mm: np.ndarray
    lmin_mm: np.ndarray
    clearance_mm: np.ndarray
    arc_deg: np.ndarray
    ok: np.ndarray
    motor_ok: np.ndarray | None = None  # the motor rule (``evaluate(motor=...)``), None: not applied
    motor_torque_nm: np.ndarray | None = None  # the peak drum torque demand (N*m)

    @property
    def score(self):
        """The objective: the required peak where every geometric check (and the motor rule, when applied)
        passes, else inf."""
        return np.where(self.ok, self.peak_n, np.inf)


def evaluate(pf: PatientFrame, rp, rb, angles_rad, options: DesignOptions, grid_n, twist_rad=None,
             motor=None) -> Evaluation:
    """The checks of ``build_design`` for D candidate designs of one patient at once (robot radii rp, rb
    (D,), hole angles about the pivot (D, 4), right-twin frame) on a ``grid_n`` x ``grid_n`` ROM grid, with
    the vectorized population kernel (``vectorized.kinematic_checks``: the same formulas as the population
    verdicts, which the tests re-check against ``build_design``). ``twist_rad`` (D, 4): each platform hole's
    offset from its base hole (twisted cables; None: radial). ``motor`` (``vectorized.MotorSpec``): the motor
    rule too (``vectorized.motor_capacity``, pose by pose by ``actuation.motor_fits``: some motor of the spec
    carries the design), a constraint of ``ok`` (docs/optimize.md)."""
    o = options
    rp, rb = np.broadcast_arrays(np.asarray(rp, float).reshape(-1), np.asarray(rb, float).reshape(-1))
    ang = np.asarray(angles_rad, float).reshape(-1, 4)
    D = ang.shape[0]
    rp, rb = np.broadcast_to(rp, (D,)), np.broadcast_to(rb, (D,))
    ring = np.stack([np.cos(ang), np.sin(ang), np.zeros_like(ang)], -1)  # (D, 4, 3)
    pa = ang if twist_rad is None else ang + np.broadcast_to(np.asarray(twist_rad, float).reshape(-1, 4), ang.shape)
    pring = np.stack([np.cos(pa), np.sin(pa), np.zeros_like(pa)], -1)
    piv = np.array([pf.pivot_xy[0], pf.pivot_xy[1], 0.0])
    P0 = piv + rp[:, None, None] * pring + np.array([0.0, 0.0, pf.zp])
    B = piv + rb[:, None, None] * ring
    t1 = np.radians(np.linspace(*o.rom_deg["talocrural"], grid_n))
    t2 = np.radians(np.linspace(*o.rom_deg["subtalar"], grid_n))
    tc, st = (1000.0 * v for v in o.load_case.therapy_torque_nm)
    corners = _envelope.corners(tc, st)
    out = [np.empty(D) for _ in range(8 if motor is None else 10)]
    block = max(1, _BLOCK // (grid_n * grid_n))
    for s0 in range(0, D, block):
        k = min(block, D - s0)
        rep = lambda x: np.broadcast_to(x, (k,) + np.shape(x))  # noqa: E731
        load = (np.full(k, pf.mass_kg), rep(pf.com_mm), rep(pf.gravity_dir), corners, o.actuation.t_min_n)
        res = vectorized.kinematic_checks(rep(pf.w1), rep(pf.w2), rep(pf.q1), rep(pf.q2), P0[s0:s0 + k], B[s0:s0 + k],
                                       np.full(k, pf.zp), np.full(k, pf.body_radius_mm), t1, t2, load, motor)
        for r, v in zip(out, res):
            r[s0:s0 + k] = v
    fc_all, _, n_bad, stroke, lmin, clear, peak, finite = out[:8]
    f = synthesis.ROBOT_RADIUS_FACTOR
    arc = collision.coronal_arcs_deg(np.full(D, pf.height_mm), np.full(D, pf.foot_width_mm), rp / f, rb / f,
                                     pf.ankle_height)
    rom_max = max(abs(v) for v in o.rom_deg["talocrural"])
    ok = (fc_all.astype(bool) & (n_bad == 0) & (clear >= o.clearance_mm) & (stroke <= o.max_stroke_mm) & (lmin > 0)
          & (arc >= rom_max))
    m_ok = m_tq = None
    if motor is not None:
        m_ok, m_tq = out[8].astype(bool), out[9]
        ok = ok & m_ok
    return Evaluation(peak, finite, fc_all.astype(bool), n_bad, stroke, lmin, clear, arc, ok, m_ok, m_tq)


# -- the search ----------------------------------------------------------------------------------
def step_rad(rp, rb, base_step_deg):
    """The hole step (rad) both rings snap to at radii rp, rb (the larger ring step, synthesis.snap_step_deg)."""
    return np.radians(synthesis.snap_step_deg(rp, rb, base_step_deg))


def snap(ang, step):
    return step * np.round(ang / step)


def heuristic_angles(pf: PatientFrame):
    """The synthesis' hole angles about the pivot (right twin, eqs. 39-49), rad (4,)."""
    w1, w2 = pf.w1[None], pf.w2[None]
    q1, q2 = pf.q1[None], pf.q2[None]
    P0, _ = vectorized.anchors(w1, w2, q1, q2, np.array([pf.zp]), 100.0, 100.0, 0.0)
    v = P0[0, :, :2] - pf.pivot_xy
    return np.arctan2(v[:, 1], v[:, 0])


TWIST_PATTERNS = ((1, -1, 1, -1), (1, 1, -1, -1), (1, -1, -1, 1))  # signs of the four platform offsets (+-d)


@dataclasses.dataclass(frozen=True)
class Candidate:
    """Robot radii, the base hole angles (right twin, rad) and the twist: each platform hole at its base
    hole's angle plus ``twist_rad[i]`` (all of one size |d|, so the neutral lengths stay equal)."""

    rp: float
    rb: float
    angles_rad: tuple  # (4,) right twin, the base holes (and the platform holes of a radial cable)
    twist_rad: tuple = (0.0, 0.0, 0.0, 0.0)

    @property
    def platform_rad(self):
        return tuple(a + t for a, t in zip(self.angles_rad, self.twist_rad))

    def key(self, res):
        deg = lambda v: int(round(np.degrees(v) * 1000))  # noqa: E731
        return (round(self.rp / res), round(self.rb / res), tuple(deg(a) % 360000 for a in self.angles_rad),
                tuple(deg(t) for t in self.twist_rad))


class Search:
    """The search of :func:`optimize_design` for one patient frame (module doc, steps 1-3)."""

    def __init__(self, pf: PatientFrame, options: DesignOptions, opt, motor=None):
        """``motor``: None (no motor rule), "catalogue" (some motor of the options' candidates carries each
        design) or "printed" (some motor with a printed actuator unit does: ``design --optimize``)."""
        self.pf, self.options, self.opt = pf, options, opt
        if motor not in (None, "catalogue", "printed"):
            raise ValueError(f"motor: {motor!r} is not None, 'catalogue' or 'printed'")
        self.motor = None if motor is None else vectorized.motor_spec(options, printed=motor == "printed")
        self.base_step = options.anchor_step_deg or synthesis.RING_HOLE_STEP_DEG
        self.fixed = (options.robot_platform_radius_mm is not None, options.robot_base_radius_mm is not None)
        f = self.fixed
        self.lo = np.array([options.robot_platform_radius_mm if f[0] else opt.platform_radius_range_mm[0],
                            options.robot_base_radius_mm if f[1] else opt.base_radius_range_mm[0]])
        self.hi = np.array([options.robot_platform_radius_mm if f[0] else opt.platform_radius_range_mm[1],
                            options.robot_base_radius_mm if f[1] else opt.base_radius_range_mm[1]])
        self.count = 0
        self.max_twist = float(np.radians(opt.max_twist_deg))
        self.screen_calls = 0

    def clip(self, r):
        r = np.clip(np.asarray(r, float), self.lo, self.hi)
        free = ~np.array(self.fixed)
        res = self.opt.radius_resolution_mm
        r[free] = np.round(r[free] / res) * res
        return np.clip(r, self.lo, self.hi)

    def run(self, cands, grid_n, motor=True, count=True):
        """:func:`evaluate` of candidates (``motor`` False: without the motor rule, the geometric score only;
        ``count``: counted in the evaluations, not when the motor rule completes an evaluation)."""
        self.count += len(cands) if count else 0
        return evaluate(self.pf, np.array([c.rp for c in cands]), np.array([c.rb for c in cands]),
                        np.array([c.angles_rad for c in cands]), self.options, grid_n,
                        np.array([c.twist_rad for c in cands]), self.motor if motor else None)

    def best_move(self, moves, table, grid_n, cur_s, passes=None):
        """The move of smallest score below ``cur_s`` (first among ties, in the moves' order) that ``passes``,
        or None. The motor rule, the costly part of the score, is applied lazily: every move's geometric
        score first (the score where the motor carries the design, else inf), then the motor rule in order of
        it until a move passes; the same move as the argmin of the full scores. ``table``: key -> [geometric
        score, full score or None (not yet known)], kept across calls."""
        res = self.opt.radius_resolution_mm
        keys = [m.key(res) for m in moves]
        new = list({k: m for k, m in zip(keys, moves) if k not in table}.items())
        if new:
            ev = self.run([m for _, m in new], grid_n, motor=False)
            for (k, _), v in zip(new, ev.score):
                table[k] = [v, None if self.motor is not None and np.isfinite(v) else v]
        order = sorted(range(len(moves)), key=lambda i: table[keys[i]][0])  # stable: ties keep the moves' order
        below = [i for i in order if table[keys[i]][0] < cur_s - 1e-9]
        for n, i in enumerate(below):
            if table[keys[i]][1] is None:  # the motor rule for this move and the next few not yet known
                todo = list(dict.fromkeys(keys[j] for j in below[n:n + _MOTOR_CHUNK] if table[keys[j]][1] is None))
                ms = {keys[j]: moves[j] for j in below[n:n + _MOTOR_CHUNK]}
                for k, v in zip(todo, self.run([ms[k] for k in todo], grid_n, count=False).score):
                    table[k][1] = v
            if table[keys[i]][1] < cur_s - 1e-9 and (passes is None or passes(moves[i])):
                return moves[i], table[keys[i]][1]
        return None, None

    def make(self, rp, rb, ang, twist=None):
        """A candidate snapped to the hole grid of its rings (the twist too: one |d| for the four cables)."""
        step = step_rad(rp, rb, self.base_step)
        if twist is None:
            tw = (0.0, 0.0, 0.0, 0.0)
        else:
            tw = np.asarray(twist, float)
            d = float(snap(np.max(np.abs(tw)), step))
            tw = tuple(float(v) + 0.0 for v in np.sign(tw) * d) if d > 0 else (0.0, 0.0, 0.0, 0.0)
        return Candidate(float(rp), float(rb), tuple(float(a) for a in snap(np.asarray(ang, float), step)), tw)

    def twist_moves(self, cur, step):
        """Twist moves of a candidate: |d| one hole either way on its sign pattern, and each pattern at one hole."""
        tw = np.array(cur.twist_rad)
        d = float(np.max(np.abs(tw)))
        out = []
        if d > 0:
            pat = np.sign(tw)
            out += [self.make(cur.rp, cur.rb, cur.angles_rad, pat * (d + step))]
            out += [self.make(cur.rp, cur.rb, cur.angles_rad, pat * (d - step))] if d - step > 1e-9 else \
                [self.make(cur.rp, cur.rb, cur.angles_rad)]
        if d <= self.max_twist + 1e-9:
            for pat in TWIST_PATTERNS:
                for sg in (-1, 1):
                    out.append(self.make(cur.rp, cur.rb, cur.angles_rad, sg * np.array(pat) * max(d, step)))
        return [m for m in out if np.max(np.abs(m.twist_rad)) <= self.max_twist + 1e-9]

    def run_search(self, extra_angles=()):
        """Steps 1 (screen) and 2 (refine): [(score on the refine grid, candidate)], best first.
        ``extra_angles`` (right twin, rad) are screened too (e.g. a size's hole library)."""
        pf, opt, fixed, lo, hi = self.pf, self.opt, self.fixed, self.lo, self.hi
        res_mm = opt.radius_resolution_mm
        make, clip, run = self.make, self.clip, self.run
        hr = np.array(pf.heuristic_radii_mm, float)
        h_r = clip(np.where(fixed, lo, hr))
        grids = [np.array([lo[i]]) if fixed[i] or opt.screen_radii == 1 else np.linspace(lo[i], hi[i], opt.screen_radii)
                 for i in range(2)]
        hole = float(np.degrees(step_rad(lo[0], lo[1], self.base_step)))
        # fixed radii (a printed size): every line pair on the hole grid and twice the seeds (the screen is small)
        sstep = hole if all(fixed) else max(hole, opt.screen_step_deg)
        n_seeds = 2 * opt.seeds if all(fixed) else opt.seeds
        lines = np.radians(np.arange(0.0, 180.0 - 1e-9, sstep))
        pairs = list(itertools.combinations(range(lines.size), 2))
        cands = [make(*h_r, heuristic_angles(pf))] + [make(*h_r, a) for a in extra_angles]
        for rp, rb in itertools.product(*grids):
            r = clip(np.array([rp, rb]))
            for i, j in pairs:
                a, b = lines[i], lines[j]
                cands.append(make(r[0], r[1], (a, a + np.pi, b, b + np.pi)))
        ev = run(cands, opt.screen_grid_n)
        score = ev.score
        order = np.argsort(score, kind="stable")
        radial = [cands[k] for k in order[:n_seeds] if np.isfinite(score[k]) and k != 0]
        if self.max_twist > 0 and opt.twist_screen:  # twisted variants of the best radial designs
            tw = []
            for k in order[:opt.twist_screen]:
                c = cands[k]
                st = float(step_rad(c.rp, c.rb, self.base_step))
                ds = np.arange(1, int(self.max_twist / st + 1e-9) + 1) * st
                ds = ds[::max(1, int(np.ceil(np.radians(opt.screen_step_deg) / st)))] if ds.size else ds
                tw += [make(c.rp, c.rb, c.angles_rad, sg * np.array(pat) * d)
                       for d in ds for pat in TWIST_PATTERNS for sg in (-1, 1)]
            if tw:
                ev_t = run(tw, opt.screen_grid_n)
                cands = cands + tw
                score = np.concatenate([score, ev_t.score])
                ev = dataclasses.replace(ev, peak_n=np.concatenate([ev.peak_n, ev_t.peak_n]))
                order = np.argsort(score, kind="stable")
        self.screened = [(float(score[k]), cands[k]) for k in order[:4 * MAX_ACCEPT_TRIES]]
        seeds = [cands[0]] + [cands[k] for k in order[:n_seeds] if np.isfinite(score[k]) and k != 0]
        seeds += [c for c in radial if c not in seeds]  # the radial search's own seeds: twist only adds
        if len(seeds) == 1:  # nothing passes the geometric checks on the coarse grid: the lowest peaks
            order = np.argsort(ev.peak_n, kind="stable")
            seeds += [cands[k] for k in order[:n_seeds] if k != 0]
        span = float(max(hi - lo)) if not all(fixed) else 0.0
        results = []
        seen = {}
        for seed in seeds:
            cur, cur_s = seed, run([seed], opt.refine_grid_n).score[0]
            delta = max(span / (2 * max(opt.screen_radii - 1, 1)), res_mm)
            while True:
                nxt, v = self.best_move(self.moves(cur, delta), seen, opt.refine_grid_n, cur_s)
                if nxt is not None:
                    cur, cur_s = nxt, v
                elif delta > res_mm and not all(fixed):
                    delta = max(delta / 2.0, res_mm)
                else:
                    break
            results.append((cur_s, cur))
        results.sort(key=lambda t: t[0])  # stable: ties keep the seed order
        return results

    def moves(self, cur, delta):
        """The pattern-search moves of a candidate: each cable one hole, each line one hole, each free radius
        by +-delta, the twist (module doc, step 2)."""
        make, fixed = self.make, self.fixed
        step = step_rad(cur.rp, cur.rb, self.base_step)
        a = np.array(cur.angles_rad)
        tw = np.array(cur.twist_rad)
        twist = tw if np.any(tw) else None
        out = []
        for i in range(4):
            for sg in (-1, 1):
                b = a.copy()
                b[i] += sg * step
                out.append(make(cur.rp, cur.rb, b, twist))
        for pair in ((0, 1), (2, 3)):
            for sg in (-1, 1):
                b = a.copy()
                b[list(pair)] += sg * step
                out.append(make(cur.rp, cur.rb, b, twist))
        for i in range(2):
            if fixed[i]:
                continue
            for sg in (-1, 1):
                r = np.array([cur.rp, cur.rb])
                r[i] += sg * delta
                r = self.clip(r)
                out.append(make(r[0], r[1], a, twist))
        if self.max_twist > 0:
            out += self.twist_moves(cur, step)
        return out

    def climb(self, start, passes):
        """Pattern search on the design grid from ``start`` whose every move must satisfy ``passes``
        (step 4): the moves better than the current point in order of score, the first that passes taken."""
        res = self.opt.radius_resolution_mm
        grid_n = self.options.grid_n
        cur, cur_s = start, self.run([start], grid_n).score[0]
        span = float(max(self.hi - self.lo)) if not all(self.fixed) else 0.0
        delta = max(span / 8.0, res)
        scores = {}
        while True:
            nxt, v = self.best_move(self.moves(cur, delta), scores, grid_n, cur_s, passes)
            if nxt is not None:
                cur, cur_s = nxt, v
            elif delta > res and not all(self.fixed):
                delta = max(delta / 2.0, res)
            else:
                return cur

    def polish(self, cand):
        """Step 3: Nelder-Mead (scipy) over the free radii at the candidate's holes, objective the score on
        the design grid (inf outside the geometric checks: the simplex steps back), rounded to the radius
        resolution; the candidate itself if nothing better is found."""
        from scipy.optimize import minimize

        fixed, grid_n, res_mm = self.fixed, self.options.grid_n, self.opt.radius_resolution_mm
        free = [i for i in range(2) if not fixed[i]]
        if not free:
            return cand
        x0 = np.array([cand.rp, cand.rb])
        base = self.run([cand], grid_n).score[0]
        cache = {}

        def f(x):
            r = x0.copy()
            r[free] = x
            r = self.clip(r)
            c = self.make(r[0], r[1], np.array(cand.angles_rad), np.array(cand.twist_rad) if any(cand.twist_rad) else None)
            k = c.key(res_mm)
            if k not in cache:
                v = self.run([c], grid_n).score[0]
                cache[k] = (v if np.isfinite(v) else 1e6, c)
            return cache[k][0]

        minimize(f, x0[free], method="Nelder-Mead", options={"xatol": res_mm, "fatol": 1e-3, "maxfev": 40})
        best_v, best_c = min(cache.values(), key=lambda t: (t[0], t[1].rp, t[1].rb))
        return best_c if best_v < (base if np.isfinite(base) else 1e6) else cand
