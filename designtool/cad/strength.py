"""Strength of the load-bearing printed parts: closed-form linear-elastic estimates (docs/parts.md,
"Strength"), safety factor against the printed material's yield stress.

Loads (:class:`Loads`, :meth:`Loads.for_record`): a peak tension per cable and a foot load. The
cable tensions are, in this order: the explicit input (``--cable-tension-n``); the per-cable peak
tensions of the design's ``actuation`` section (the therapy envelope, docs/loads.md; a cable whose
peak is null, the envelope not held, takes the tension bound ``t_max_n``); else, for a manifest
without that section, the CABLEankle paper's peak simulated cable tension (90 N, section 4, Figure 7)
on every cable at once. The foot load is 50 N (the resting leg) unless given (``--foot-load-n``).

Printed section: outer skin solid (perimeters at the sides, top/bottom layers), core at the infill
density; strength and stiffness of the core scaled by the density (rule of mixtures, conservative
for grid infill; Homrani et al. 2024, Polymers 16:2253 find perimeters and top/bottom layers the
dominant parameters). Bending stress at the outer (solid) fibre: ``sigma = M c / I_eff``.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..core import inputs
from . import hardware as hw
from . import parts as P

DEFAULT_CABLE_TENSION_N = 90.0  # CABLEankle paper: peak simulated cable tension (Figure 7)
DEFAULT_FOOT_LOAD_N = 50.0  # resting leg on the sole plates (design assumption, docs/parts.md)
MIN_SAFETY_FACTOR = 2.0


@dataclasses.dataclass(frozen=True)
class Loads:
    cable_tension_n: tuple = (DEFAULT_CABLE_TENSION_N,) * 4
    foot_load_n: float = DEFAULT_FOOT_LOAD_N
    source: str = "default: CABLEankle peak simulated tension 90 N per cable + 50 N foot load"

    @classmethod
    def from_options(cls, cable_tension_n=None, foot_load_n=None):
        """Loads from optional inputs (None: the default); the source says which were given."""
        if cable_tension_n is None and foot_load_n is None:
            return cls()
        T = tuple(float(t) for t in cable_tension_n) if cable_tension_n is not None else cls.cable_tension_n
        F = float(foot_load_n) if foot_load_n is not None else cls.foot_load_n
        return cls(T, F, f"input: cable tensions {', '.join(f'{t:g}' for t in T)} N, foot load {F:g} N").checked()

    @classmethod
    def for_record(cls, rec, cable_tension_n=None, foot_load_n=None):
        """Loads of the strength check of a design: explicit tensions win, else the peak tensions of
        the record's ``actuation`` section (null peaks at ``t_max_n``), else the default (module doc)."""
        act = getattr(rec, "actuation", None)
        if cable_tension_n is not None or act is None or len(act.peak_tension_n) != 4:
            return cls.from_options(cable_tension_n, foot_load_n)
        T = tuple(float(t) if math.isfinite(t) else float(act.t_max_n) for t in act.peak_tension_n)
        F = float(foot_load_n) if foot_load_n is not None else DEFAULT_FOOT_LOAD_N
        unheld = [i + 1 for i, t in enumerate(act.peak_tension_n) if not math.isfinite(t)]
        src = (f"actuation: peak cable tensions {', '.join(f'{t:.1f}' for t in T)} N over the therapy envelope"
               + (f" (cables {', '.join(map(str, unheld))} not held: t_max {act.t_max_n:g} N)" if unheld else "")
               + f", foot load {F:g} N" + (" (input)" if foot_load_n is not None else " (default)"))
        return cls(T, F, src).checked()

    def checked(self):
        if len(self.cable_tension_n) != 4:
            raise ValueError("loads.cable_tension_n: needs 4 tensions in N")
        for i, t in enumerate(self.cable_tension_n):
            inputs.in_range(f"loads.cable_tension_n[{i}]", t, 0.0, 5000.0, unit="N")
        inputs.in_range("loads.foot_load_n", self.foot_load_n, 0.0, 5000.0, unit="N")
        return self


def skin_section(b, h, printer):
    """(I_eff [mm^4], c [mm]) of a b x h rectangle bent about its horizontal axis, printed flat:
    solid skin of ``perimeters`` walls at the sides and top/bottom layers, core at the infill."""
    w = min(printer.wall_mm, b / 2)
    s = min(min(printer.top_layers, printer.bottom_layers) * printer.layer_mm, h / 2)
    full = b * h ** 3 / 12.0
    core = (b - 2 * w) * (h - 2 * s) ** 3 / 12.0
    return full - (1.0 - printer.infill) * core, h / 2.0


def cable_directions(rec):
    """Unit vectors platform anchor -> base anchor (the cable pull on the platform), neutral pose."""
    u = np.array([np.asarray(a.base) - np.asarray(a.platform) for a in rec.anchors], float)
    return u / np.linalg.norm(u, axis=1, keepdims=True)


@dataclasses.dataclass(frozen=True)
class StrengthResult:
    part: str
    what: str
    stress_mpa: float
    allow_mpa: float
    formula: str
    layers: str = "in-plane"  # how the stress runs against the layers of the print pose (:func:`allowable`)

    @property
    def safety_factor(self):
        return math.inf if self.stress_mpa <= 0 else self.allow_mpa / self.stress_mpa

    def to_json(self):
        return {"part": self.part, "what": self.what, "stress_mpa": round(self.stress_mpa, 3),
                "yield_mpa": round(self.allow_mpa, 3), "layers": self.layers, "safety_factor": round(self.safety_factor, 3),
                "formula": self.formula}


# -- allowable stress by print orientation -------------------------------------------------------
INTERLAYER_SHARE = 0.522  # FDM PLA across its layers: 22.8 MPa, 47.8 % below the filament's strength
# (Perez et al., 3D Print. Addit. Manuf. 8 (2021) 23-32, doi:10.1089/3dp.2020.0109); taken as a share
# of the in-plane yield (conservative: printed in-plane strength is itself below the filament's). docs/parts.md
PRINT_UP = (0.0, 0.0, 1.0)  # build direction in the part frame: builders put the print face on z = 0 and
# mesh.print_pose only lays a part flat or turns it upside down, so the layers stay normal to z


def allowable(material, stress_dir, print_up=PRINT_UP):
    """(allowable normal stress [MPa], label) of a normal stress along ``stress_dir`` (part frame) in a
    part built along ``print_up``: maximum-stress criterion on the layer axes, X = the in-plane yield,
    Z = INTERLAYER_SHARE X across the layers and Z for the shear along them. The stress at angle
    theta out of the layer plane has sigma cos^2 along, sigma sin^2 across, sigma sin cos along the
    interface: allow = min(X / cos^2, Z / sin^2, Z / (sin cos)). theta = 0: X ("in-plane");
    theta = 90 deg: Z ("interlayer")."""
    d = np.asarray(stress_dir, float)
    n = np.asarray(print_up, float)
    s = abs(float(d @ n)) / (np.linalg.norm(d) * np.linalg.norm(n))
    s2 = min(s * s, 1.0)
    c2 = 1.0 - s2
    X = float(material.yield_mpa)
    Z = INTERLAYER_SHARE * X
    if s2 < 1e-12:
        return X, "in-plane"
    if c2 < 1e-12:
        return Z, "interlayer"
    allow = min(X / c2, Z / s2, Z / math.sqrt(s2 * c2))
    return allow, f"{math.degrees(math.asin(math.sqrt(s2))):.0f} deg out of the layers"


def bridge(rec, printer, loads, print_up=PRINT_UP):
    """Simply supported beam between the ring bolts, centre load P = sum T_i u_z,i + F_foot:
    M = P L / 4 on the net section (width less the M8 slot)."""
    u = cable_directions(rec)
    P_n = float(np.sum(np.asarray(loads.cable_tension_n) * np.abs(u[:, 2]))) + loads.foot_load_n
    L = P.bridge_span_mm(rec)
    b = P.bridge_width(rec) - hw.M8.clearance_d
    I, c = skin_section(b, P.bridge_height(rec), printer)
    M = P_n * L / 4.0
    allow, layers = allowable(printer.material, (1.0, 0.0, 0.0), print_up)  # along the beam (x of the bridge frame)
    return StrengthResult("platform_bridge", f"bending at mid-span, P = {P_n:.0f} N, L = {L:.0f} mm",
                          M * c / I, allow, "sigma = (P L / 4) c / I_eff", layers)


def _half_ring_loads(rec, loads, config):
    """Per half ring (0: 0..180 deg, 1: 180..360 deg) the posts' vertical pulls ``(T |u_z|, x)``, x the arc
    length from the half's first bridge bolt (mm), and the half's length S = pi r."""
    r = rec.radii.robot_platform
    u = cable_directions(rec)
    out = ([], [])
    for T, uz, a in zip(loads.cable_tension_n, u[:, 2], P.post_angles(rec, config, "platform")):
        a = a % 360.0
        half = 0 if a < 180.0 else 1
        out[half].append((T * abs(uz), math.radians(a if half == 0 else a - 180.0) * r))
    return out, math.pi * r


def _beam_moment(loads_half, S, xs):
    """Bending moment (N mm) of a simply supported beam of length S under point loads (F, a), at xs."""
    M = np.zeros_like(xs, dtype=float)
    for F, a in loads_half:
        M += np.where(xs <= a, F * (S - a) * xs / S, F * a * (S - xs) / S)
    return M


def _beam_shear(loads_half, S, xs):
    """Shear force (N) of the same beam just past xs (the left reaction less the loads passed)."""
    V = np.zeros_like(xs, dtype=float)
    for F, a in loads_half:
        V += np.where(xs < a, F * (S - a) / S, -F * a / S)
    return V


def ring_moment_at(rec, loads, config, angles_deg):
    """(moment N mm, shear N) of the half-ring beams of :func:`ring` at ring angles ``angles_deg``."""
    r = rec.radii.robot_platform
    halves, S = _half_ring_loads(rec, loads, config)
    a = np.asarray(angles_deg, float) % 360.0
    half = (a >= 180.0).astype(int)
    x = np.radians(a - 180.0 * half) * r
    M = np.array([_beam_moment(halves[h], S, np.array([xx]))[0] for h, xx in zip(half, x)])
    V = np.array([_beam_shear(halves[h], S, np.array([xx]))[0] for h, xx in zip(half, x)])
    return M, V


def ring(rec, printer, loads, config, print_up=PRINT_UP):
    """Platform ring between the bridge bolts (supports at 0 and 180 deg): each half ring as a
    straight simply supported beam of the half-circumference, the posts' vertical pulls T u_z as
    point loads; the largest moment sum_i T_i a_i (S - x) / S (x >= a_i) ... on the ring section less a hole."""
    r = rec.radii.robot_platform
    worst = (0.0, None)
    halves, S = _half_ring_loads(rec, loads, config)
    for half in (0, 1):
        xs = np.linspace(0.0, S, 721)
        M = _beam_moment(halves[half], S, xs)
        k = int(np.argmax(M))
        if M[k] > worst[0]:
            worst = (float(M[k]), math.degrees(xs[k] / r) + 180.0 * half)
    b, t = ring_section(rec, config)
    I, c = skin_section(b, t, printer)
    name = "platform_ring" if config == "fixed" else "reconfigurable_platform_ring"
    at = "-" if worst[1] is None else f"{worst[1]:.0f}"
    allow, layers = allowable(printer.material, (0.0, 1.0, 0.0), print_up)  # tangential: in the ring's plane
    return StrengthResult(name, f"out-of-plane bending between the bridge bolts, max at {at} deg",
                          worst[0] * c / I, allow, "sigma = M_max c / I_eff, M from point loads T u_z", layers)


def ring_section(rec, config):
    """(radial width less an M4 hole, thickness) of a platform ring's section, mm."""
    half_w = hw.RING_HALF_WIDTH if config == "fixed" else hw.RING_HALF_WIDTH + 6.0
    return 2 * half_w - hw.M4.clearance_d, P.platform_ring_t(rec)


def anchor_post(rec, printer, loads, print_up=PRINT_UP):
    """Post as a cantilever from the ring: M = T u_h h at its base, section of the post's hull. The
    bending stress runs along the post (z of its frame): printed upright, across its layers."""
    u = cable_directions(rec)
    uh = np.linalg.norm(u[:, :2], axis=1)
    F = float(np.max(np.asarray(loads.cable_tension_n) * uh))
    h = P.stack(rec).post_h
    width = 2 * P.POST_BOSS_R
    _, b1, b2 = P.post_footprint(rec, 0.0)
    length = float(np.linalg.norm(np.asarray(b1) - b2)) + width  # hull of the two bosses
    I, c = skin_section(length - 2 * hw.M4.counterbore_d - hw.CABLE_HOLE_D, width, printer)
    allow, layers = allowable(printer.material, (0.0, 0.0, 1.0), print_up)
    return StrengthResult("anchor_post", f"bending at the base, horizontal pull {F:.0f} N at {h:.0f} mm",
                          F * h * c / I, allow, "sigma = (T u_h h) c / I_eff", layers)


def slot_joints(rec, printer, loads, print_up=PRINT_UP):
    """Slider joints (2 x M8 in a slot): bearing of the bolt on the slot wall,
    F_bolt = F_h / 2 + M_yaw / gap, sigma = F_bolt / (d t); F_h and M_yaw from the cables' horizontal pulls."""
    u = cable_directions(rec)
    T = np.asarray(loads.cable_tension_n)
    Fh_vec = (T[:, None] * u[:, :2])
    piv = rec.pivot_platform[:2]
    arms = np.array([np.asarray(a.platform[:2]) - piv for a in rec.anchors])
    M_yaw = float(np.sum(np.abs(arms[:, 0] * Fh_vec[:, 1] - arms[:, 1] * Fh_vec[:, 0])))
    F_h = float(np.sum(np.linalg.norm(Fh_vec, axis=1)))
    F_bolt = F_h / 2 + M_yaw / hw.SLIDER_BOLT_GAP
    t = min(hw.SLIDER_T - hw.M8.button_h, P.bridge_height(rec))
    allow, layers = allowable(printer.material, (1.0, 0.0, 0.0), print_up)  # horizontal bearing
    return StrengthResult("platform_slider", f"M8 bearing on the slot wall, {F_bolt:.0f} N per bolt (yaw {M_yaw / 1000:.1f} N m)",
                          F_bolt / (hw.M8.d * t), allow, "sigma = (F_h / 2 + M_yaw / gap) / (d t)", layers)


# -- butt joints at the cuts of a split ring -------------------------------------------------------
M4_STRESS_AREA_MM2 = 8.78  # ISO 898-1 tensile stress area of M4 x 0.7
BOLT_SHEAR_ALLOW_MPA = 0.577 * 640.0  # property class 8.8: R_p0.2 640 MPa (ISO 898-1), von Mises shear yield
SPLICE_BAR_END_R = hw.M4.nut_s / 2 + 4.0  # geometry.splice_bar: bosses of this radius about each bolt


def ring_joint(rec, config):
    """Splice bolts of a platform ring's butt joint, ((radius, distance from the cut), ...) per side
    (``PartSpec.joint`` of :func:`designtool.cad.parts.platform_ring` / ``reconfigurable_platform_ring``)."""
    spec = P.platform_ring(rec) if config == "fixed" else P.reconfigurable_platform_ring(rec)
    return tuple(spec.joint)


def cut_angles(start_deg, k):
    """The k cut angles (deg) of a split that starts at ``start_deg`` (``build._split``; a tuple: its cuts)."""
    if isinstance(start_deg, (tuple, list)):
        return [float(a) for a in start_deg]
    return [start_deg + 360.0 * j / k for j in range(k)]


def splice_joints(rec, printer, loads, config, start_deg, k, joint=None, print_up=PRINT_UP):
    """Butt joints of a platform ring split into k segments from ``start_deg``: at each cut the ring's
    moment M and shear V (:func:`ring_moment_at`), each check at its worst cut (the posts pull the ring towards the base, so the
    half-ring beams sag and the splice bar under the ring is on the tension side). The joint as a
    couple: the butt faces in compression at the ring's mid-depth at the most (conservative lever),
    the bar in tension at its own mid-plane, a = (t_ring + t_bar) / 2, F = M / a, taken by the n
    bolts of a side in shear. Checks (each with its own allowable):

    - bar net tension sigma = F / A_eff (the bar's width at the cut, skin + infill as :func:`skin_section`);
    - bearing of a bolt on the bar: F / n over d (t_bar - trap depth) + s trap depth (shank above the
      nut trap and the nut's flats in it);
    - bolt shear (steel): F / n / A_s against the class 8.8 shear yield;
    - bar bending from the shear force V at the cut: M_bar = V g (g the distance of the nearest bolts
      to the cut), sigma = M_bar c / I_eff of the bar."""
    joint = ring_joint(rec, config) if joint is None else joint
    name = "platform_ring" if config == "fixed" else "reconfigurable_platform_ring"
    cuts = cut_angles(start_deg, k)
    M, V = ring_moment_at(rec, loads, config, cuts)
    t_ring = P.platform_ring_t(rec)
    tb = hw.SPLICE_BAR_T  # the platform rings' splice bars (parts.PartSpec.bar_t)
    a = (t_ring + tb) / 2.0
    radii = [rr for rr, _ in joint]
    width = max(radii) - min(radii) + 2 * SPLICE_BAR_END_R
    w = min(printer.wall_mm, width / 2)
    sk = min(min(printer.top_layers, printer.bottom_layers) * printer.layer_mm, tb / 2)
    A_eff = width * tb - (1.0 - printer.infill) * (width - 2 * w) * (tb - 2 * sk)
    n = len(joint)
    trap = hw.M4.nut_m + hw.FIT_MM
    bearing_area = hw.M4.d * max(tb - trap, 0.0) + hw.M4.nut_s * min(trap, tb)
    g_min = min(gap for _, gap in joint)
    I_bar, c_bar = skin_section(width, tb, printer)
    along, layers = allowable(printer.material, (1.0, 0.0, 0.0), print_up)  # the bar's length: in its layers
    worst = {}
    for cut, Mc, Vc in zip(cuts, np.abs(M).tolist(), np.abs(V).tolist()):
        F = Mc / a
        where = f"cut at {cut % 360.0:.1f} deg of {k}: M = {Mc / 1000:.2f} N m, V = {Vc:.0f} N"
        for r in (
            StrengthResult(f"{name}_splice", f"bar tension at the butt joint, {where}", F / A_eff, along,
                           "sigma = (M / a) / A_eff, a = (t_ring + t_bar) / 2", layers),
            StrengthResult(f"{name}_splice", f"M4 bearing on the splice bar, {F / n:.0f} N per bolt, {where}",
                           F / n / bearing_area, along, "sigma = (M / a) / n / (d (t_bar - trap) + s trap)", layers),
            StrengthResult(f"{name}_splice", f"M4 shear (class 8.8), {F / n:.0f} N per bolt, {where}",
                           F / n / M4_STRESS_AREA_MM2, BOLT_SHEAR_ALLOW_MPA, "tau = (M / a) / n / A_s", "steel"),
            StrengthResult(f"{name}_splice", f"bar bending from the shear at the cut, V g = {Vc:.0f} N x {g_min:g} mm, {where}",
                           Vc * g_min * c_bar / I_bar, along, "sigma = V g c / I_eff (bar)", layers),
        ):
            key = r.formula
            if key not in worst or r.safety_factor < worst[key].safety_factor:
                worst[key] = r
    return list(worst.values())


# -- the ring as a closed curved beam: bending and torsion ------------------------------------------
PLA_POISSON = 0.33  # assumed (printed PLA: 0.33-0.36); only the split of the ring's redundants depends on it


def gj_over_ei_rect(b, t, nu=PLA_POISSON):
    """GJ / EI of a solid b x t rectangle bent about its b side (I = b t^3 / 12), G = E / (2 (1 + nu)),
    J = a c^3 (1/3 - 0.21 (c / a) (1 - c^4 / (12 a^4))), a >= c its sides (Roark's Formulas, 8th ed., Table 10.1)."""
    a, c = max(b, t), min(b, t)
    J = a * c ** 3 * (1.0 / 3.0 - 0.21 * (c / a) * (1.0 - c ** 4 / (12.0 * a ** 4)))
    return J / (2.0 * (1.0 + nu) * (b * t ** 3 / 12.0))


def curved_ring_moments(R, loads_at, supports_deg=(0.0, 180.0), gj_over_ei=None, n=1440):
    """Bending M_b (about the radial axis) and torsion T (about the tangent) of a closed circular ring
    of radius R (mm) under out-of-plane point loads ``loads_at`` ((F [N, +z], angle_deg), ...), held
    at ``supports_deg`` by a vertical force and a moment about the line through the supports (the
    bridge's clamp). Seven unknowns (three internal resultants at a cut at 0 deg, the four reactions),
    three equilibrium equations, the rest from the least complementary energy
    U = int (M_b^2 / EI + T^2 / GJ) R dtheta (Castigliano; Roark's Formulas, 8th ed., section 9.3,
    curved beams loaded normal to their plane). Returns (theta [rad], M_b [N mm], T [N mm]) at n points.
    Check: two supports and two equal loads at 90 deg from them give M_b = F R / 2 (cos - sin) and
    T = F R / 2 (1 - cos - sin) on the first quadrant, whatever the stiffness ratio (tests)."""
    if gj_over_ei is None:
        gj_over_ei = gj_over_ei_rect(1.0, 1.0)
    th = (np.arange(n) + 0.5) * 2 * np.pi / n
    e = np.stack([np.cos(th), np.sin(th), np.zeros(n)], 1)  # radial
    tg = np.stack([-np.sin(th), np.cos(th), np.zeros(n)], 1)  # tangent
    r = R * e

    def force_moment(theta_f):
        """(n, 3): moment about r(theta) of a unit +z force at theta_f, for the sections past it (0 before)."""
        p = R * np.array([math.cos(theta_f), math.sin(theta_f), 0.0])
        d = p[None, :] - r  # (r_f - r) x z = (d_y, -d_x, 0)
        m = np.stack([d[:, 1], -d[:, 0], np.zeros(n)], 1)
        return m * (th > theta_f + 1e-12)[:, None]

    # unknowns: x = [N_c (force at the cut, +z on the arc's first face), C_x, C_y (moment there),
    #                V_0, Q_0, V_1, Q_1 (supports: force, moment about the support line)]
    s0, s1 = (math.radians(a) for a in supports_deg)
    line = np.array([math.cos(s1) - math.cos(s0), math.sin(s1) - math.sin(s0), 0.0])
    line /= np.linalg.norm(line)
    cols = []
    m_cut = np.stack([-r[:, 1], -(R - r[:, 0]), np.zeros(n)], 1)  # a unit +z force at r(0)
    cols.append(m_cut)
    cols.append(np.tile([1.0, 0.0, 0.0], (n, 1)))
    cols.append(np.tile([0.0, 1.0, 0.0], (n, 1)))
    for s_ in (s0, s1):
        cols.append(force_moment(s_) if s_ > 1e-12 else np.zeros((n, 3)))  # a support at 0 acts at the cut's far face
        cols.append(np.tile(line, (n, 1)) * (th > s_ + 1e-12)[:, None] if s_ > 1e-12 else np.zeros((n, 3)))
    A = np.stack(cols, 2)  # (n, 3, 7): internal moment = -(sum of the moments of what acts on [0+, theta])
    b = np.zeros((n, 3))
    for F, a in loads_at:
        b += F * force_moment(math.radians(a % 360.0))
    Mb_A, Mb_b = -np.einsum("nk,nkj->nj", e, A), -np.einsum("nk,nk->n", e, b)
    T_A, T_b = -np.einsum("nk,nkj->nj", tg, A), -np.einsum("nk,nk->n", tg, b)
    H = Mb_A.T @ Mb_A + T_A.T @ T_A / gj_over_ei
    g_ = Mb_A.T @ Mb_b + T_A.T @ T_b / gj_over_ei
    # equilibrium of the ring: forces, moments about x and y (origin at the centre)
    pts = [(R * math.cos(s0), R * math.sin(s0)), (R * math.cos(s1), R * math.sin(s1))]
    C = np.zeros((3, 7))
    d = np.zeros(3)
    C[0, [3, 5]] = 1.0
    C[1, 3], C[1, 5] = pts[0][1], pts[1][1]
    C[2, 3], C[2, 5] = -pts[0][0], -pts[1][0]
    C[1, [4, 6]] += line[0]
    C[2, [4, 6]] += line[1]
    for F, a in loads_at:
        x, y = R * math.cos(math.radians(a)), R * math.sin(math.radians(a))
        d -= [F, F * y, -F * x]
    # the equilibrium equations solved first, the least energy over what they leave free (null space of C)
    from scipy.linalg import null_space

    X0 = np.linalg.lstsq(C, d, rcond=None)[0]
    N = null_space(C)
    z = np.linalg.solve(N.T @ H @ N, -N.T @ (H @ X0 + g_))
    X = X0 + N @ z
    return th, Mb_A @ X + Mb_b, T_A @ X + T_b


def curved_ring(rec, printer, loads, config, print_up=PRINT_UP):
    """The platform ring as a closed curved beam (:func:`curved_ring_moments`, the posts' pulls
    T |u_z| downwards, held at the bridge bolts): bending sigma = M_b c / I_eff and torsion on the
    section's skin as a closed thin wall (Bredt: tau = T / (2 A_m t_skin), the infill ignored),
    combined as sigma_eq = X sqrt((sigma / X)^2 + (tau / Z)^2) (quadratic interaction, the
    interlayer strength Z as the shear allowable: torsion shears the side walls' layer interfaces)."""
    r = rec.radii.robot_platform
    u = cable_directions(rec)
    loads_at = [(-T * abs(uz), a) for T, uz, a in zip(loads.cable_tension_n, u[:, 2], P.post_angles(rec, config, "platform"))]
    b, t = ring_section(rec, config)
    th, Mb, T = curved_ring_moments(r, loads_at, tuple(float(a) for a in P.bridge_bolt_angles(r)), gj_over_ei_rect(b, t))
    I, c = skin_section(b, t, printer)
    w = min(printer.wall_mm, b / 2)
    sk = min(min(printer.top_layers, printer.bottom_layers) * printer.layer_mm, t / 2)
    A_m = (b - w) * (t - sk)
    sigma = np.abs(Mb) * c / I
    tau = np.abs(T) / (2 * A_m * min(w, sk))
    X, _ = allowable(printer.material, (0.0, 1.0, 0.0), print_up)
    Z = INTERLAYER_SHARE * float(printer.material.yield_mpa)
    eq = X * np.sqrt((sigma / X) ** 2 + (tau / Z) ** 2)
    k = int(np.argmax(eq))
    name = "platform_ring" if config == "fixed" else "reconfigurable_platform_ring"
    return StrengthResult(name, f"closed curved ring: bending {abs(Mb[k]) / 1000:.2f} N m with torsion {abs(T[k]) / 1000:.2f} N m "
                          f"at {math.degrees(th[k]):.0f} deg (largest torsion {np.abs(T).max() / 1000:.2f} N m)",
                          float(eq[k]), X, "sigma_eq = X sqrt((M_b c / I / X)^2 + (T / (2 A_m t) / Z)^2)", "in-plane + interlayer shear")


def splits_of(parts):
    """``{part name: (split_start_deg, k)}`` of the split parts of a part set (``build.BuiltPart``s):
    the cuts :func:`evaluate` checks."""
    out = {}
    for p in parts:
        if p.segment is not None and "split_start_deg" in p.checks:
            cuts = p.checks.get("split_cuts_deg")  # an unequal split: its cut angles
            out[p.name] = (tuple(float(a) for a in cuts) if cuts else float(p.checks["split_start_deg"]), int(p.segments))
    return out


def evaluate(rec, printer, loads=None, splits=None):
    """Every estimate; the list is in the manifest (``build.strength``); ``loads`` None: :meth:`Loads.for_record`;
    ``splits``: ``{ring name: (split start deg, k)}`` (:func:`splits_of` of the part set): the butt joints of
    the split platform rings are checked too."""
    loads = (loads or Loads.for_record(rec)).checked()
    out = [bridge(rec, printer, loads), ring(rec, printer, loads, "fixed"), ring(rec, printer, loads, "reconfigurable"),
           anchor_post(rec, printer, loads), slot_joints(rec, printer, loads),
           curved_ring(rec, printer, loads, "fixed"), curved_ring(rec, printer, loads, "reconfigurable")]
    for config, name in (("fixed", "platform_ring"), ("reconfigurable", "reconfigurable_platform_ring")):
        if splits and name in splits:
            start, k = splits[name]
            out += splice_joints(rec, printer, loads, config, start, k)
    return out


def strength_check(results, limit=MIN_SAFETY_FACTOR):
    """Named check ``strength_safety_factor``: the smallest safety factor and where it is."""
    worst = min(results, key=lambda r: r.safety_factor)
    return {"name": "strength_safety_factor", "passed": bool(worst.safety_factor >= limit),
            "value": round(worst.safety_factor, 3), "limit": limit,
            "detail": f"smallest at {worst.part}: {worst.what}"}
