"""What the design app shows, as HTML: the checks table, the numbers for people, the Optimise
comparison, the motion program, the patient in words, the download buttons, the zip and the
cable-length map (docs/frontend.md). User text is escaped: data, never markup."""
from __future__ import annotations

import base64
import html
import io
import math
import pathlib
import zipfile

import numpy as np

from ..io.report import CHECK_TEXT, PROGRAM_CHECK_TEXT  # noqa: F401  (one home: the CLI prints the same words)

ZIP_DATE = (1980, 1, 1, 0, 0, 0)  # fixed member dates: the same design gives a byte-identical zip

DIRECTION_TEXT = {">=": "&ge;", "<=": "&le;", "<": "&lt;", ">": "&gt;"}

CSS = """
<style>
.dt-app { max-width: 1180px; }
.dt-app h1 { font-size: 1.6em; margin: 4px 0; }
.dt-section-title { font-weight: bold; margin-top: 6px; }
.dt-compare { border-collapse: collapse; margin: 4px 0 10px 0; }
.dt-compare th, .dt-compare td { padding: 2px 10px; text-align: left; border-bottom: 1px solid #ddd; }
.dt-compare td.dt-optimum { font-weight: bold; }
.dt-error { min-height: 34px; max-height: 34px; width: 520px; overflow: visible; font-size: 12px; line-height: 16px; }
.dt-error.dt-error-axes { min-height: 50px; max-height: none; width: auto; max-width: 1100px; }  /* 3 lines: a file name and a side */
.dt-warning-box .dt-warning { background: #fdecea; border: 1px solid #b00020; color: #5f0010; padding: 6px 10px; margin: 4px 0; }
.dt-note { color: #333; }
/* focus: a 3 px outline on every control (WCAG 2.4.7), not only a colour change */
.dt-app input:focus, .dt-app select:focus, .dt-app button:focus, .dt-app a:focus, .dt-app input:focus-visible,
.dt-app button:focus-visible, .dt-app a:focus-visible { outline: 3px solid #0b57d0 !important; outline-offset: 1px; }
/* stale: the build's progress and the program greyed out with the results (their downloads are withdrawn) */
.dt-stale-part { opacity: 0.35; filter: grayscale(1); }
.dt-error-text { color: #b00020; }
.dt-hint { color: #444; font-size: 12px; line-height: 16px; }
.dt-checks td, .dt-checks th { padding: 3px 8px; text-align: left; white-space: nowrap; }
.dt-checks td.dt-plain { white-space: normal; min-width: 10em; }
.dt-checks td.dt-detail { white-space: normal; font-size: 12px; color: #333; min-width: 12em; overflow-wrap: anywhere; }
.dt-checks { width: 100%; max-width: 1180px; }
.dt-checks-box, .dt-results-body, .dt-results { max-width: 100%; min-width: 0; }
.dt-checks td.dt-num { text-align: right; font-variant-numeric: tabular-nums; }
.dt-checks th { background: #f0f0f0; }
.dt-checks { border-collapse: collapse; }
.dt-checks tr { border-bottom: 1px solid #ddd; }
.dt-pass { color: #1a7f37; font-weight: bold; } .dt-fail { color: #b00020; font-weight: bold; }
.dt-results.dt-stale .dt-results-body { opacity: 0.35; filter: grayscale(1); pointer-events: none; }
.dt-results { position: relative; }
.dt-banner-box { position: absolute; top: 0; left: 0; right: 0; z-index: 5; }  /* over the results: nothing moves */
.dt-banner { background: #fff4ce; border: 1px solid #c9a400; padding: 6px 10px; margin: 4px 0; }
.dt-actions { background: #f4f6f8; border: 1px solid #bbb; border-radius: 4px; padding: 6px 12px; margin: 8px 0; }
.dt-status { min-height: 20px; }
.dt-optimise-button { background: #006064 !important; color: white !important; }  /* 7.3:1 on white text */
a.dt-button { display: inline-block; padding: 4px 14px; margin: 2px 6px 2px 0; border-radius: 2px; text-decoration: none;
              background: #2e7d32; color: white !important; font-weight: bold; line-height: 22px; }
a.dt-button.dt-secondary { background: #1565c0; }
.dt-legend ul li { margin: 2px 0; font-size: 13px; }
.dt-swatch { display: inline-block; width: 14px; height: 10px; margin-right: 6px; border: 1px solid #555; }
.dt-hover { min-height: 20px; font-size: 13px; }
</style>
"""



def human(v, unit=""):
    """A number for people: about four significant digits, never an exponent (2.842e-14 mm reads 0),
    nan as a dash."""
    v = float(v)
    if not math.isfinite(v):
        return "&ndash;" if v != v else ("&infin;" if v > 0 else "&minus;&infin;")
    a = abs(v)
    if a < 5e-7:
        return "0"
    if a >= 1000:
        return f"{v:,.0f}".replace(",", "&thinsp;")
    if unit == "poses" and v == int(v):
        return f"{int(v)}"
    digits = min(6, max(0, 3 - int(math.floor(math.log10(a)))))
    return f"{v:.{digits}f}".rstrip("0").rstrip(".") if digits else f"{v:.0f}"


def checks_html(checks) -> str:
    """The checks as an HTML table: plain name and id, pass/FAIL, value, the direction of the limit and the
    limit, unit, detail; each value and limit cell carries the exact float in ``data-value`` (and in its
    tooltip)."""
    rows = []
    for c in checks:
        plain, unit, direction = CHECK_TEXT.get(c.name, (c.name.replace("_", " "), "", ""))
        rows.append(
            f"<tr class='dt-check' data-name='{html.escape(c.name)}' data-passed='{str(bool(c.passed)).lower()}' "
            f"data-direction='{html.escape(direction)}'>"
            f"<td class='dt-plain'>{html.escape(plain)}<br><small><code>{html.escape(c.name)}</code></small></td>"
            f"<td class='{'dt-pass' if c.passed else 'dt-fail'}'>{'pass' if c.passed else 'FAIL'}</td>"
            f"<td class='dt-value dt-num' data-value='{float(c.value)!r}' title='{float(c.value)!r}'>{human(c.value, unit)}</td>"
            f"<td class='dt-direction'>{DIRECTION_TEXT.get(direction, '')}</td>"
            f"<td class='dt-limit dt-num' data-value='{float(c.limit)!r}' title='{float(c.limit)!r}'>{human(c.limit, unit)}</td>"
            f"<td class='dt-unit'>{html.escape(unit)}</td>"
            f"<td class='dt-detail'>{html.escape(c.detail)}</td></tr>")
    head = ("<tr><th scope='col'>check</th><th scope='col'>result</th><th scope='col'>value</th>"
            "<th scope='col'><span title='the value must be ... the limit'>must be</span></th><th scope='col'>limit</th>"
            "<th scope='col'>unit</th><th scope='col'>detail</th></tr>")
    return ("<table class='dt-checks'><caption style='text-align:left;font-weight:bold'>Design checks</caption>"
            + head + "".join(rows) + "</table>")


def cable_length_map_png(rec, n=41) -> bytes:
    """PNG of the four cable lengths over the ROM grid (eq. 51), TC across, ST up."""
    from matplotlib.figure import Figure

    L, rom = rec.layout, rec.rom_deg
    tc = np.linspace(*rom["talocrural"], n)
    st = np.linspace(*rom["subtalar"], n)
    T1, T2 = np.meshgrid(tc, st, indexing="ij")
    lengths = L.cable_lengths(np.radians(T1.ravel()), np.radians(T2.ravel())).reshape(n, n, 4)
    fig = Figure(figsize=(9, 2.6), dpi=90)
    axs = fig.subplots(1, 4, sharey=True)
    for i, ax in enumerate(axs):
        cs = ax.contourf(T1, T2, lengths[..., i], levels=12, cmap="viridis")
        fig.colorbar(cs, ax=ax, shrink=0.8)
        ax.set_title(f"cable {i + 1} [mm]", fontsize=9)
        ax.set_xlabel("TC [deg]", fontsize=8)
    axs[0].set_ylabel("ST [deg]", fontsize=8)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    return buf.getvalue()


PROGRAM_EXERCISES = ("dorsiflexion", "plantarflexion", "inversion", "eversion", "circumduction")  # csv: the CLI's --path


def plain_check(name) -> str:
    """A check in words (the checks table's plain name; the id where it has none)."""
    return CHECK_TEXT.get(name, (name.replace("_", " "),))[0]


def verdict_text(passed, failed_checks) -> str:
    """'all checks pass' or 'fails: <the failed checks in words>'."""
    return "all checks pass" if passed else "fails: " + "; ".join(plain_check(n) for n in failed_checks)


def near_limit_text(v, limit, unit, below=True):
    """``v`` with what is left to its limit, flagged when less than 1 % of the limit is left."""
    if v is None:
        return "-"
    left = (limit - v) if below else (v - limit)
    text = f"{v:.2f} {unit} ({left:.2f} {unit} {'below' if below else 'above'} the limit"
    return text + (": near the limit)" if 0 <= left < 0.01 * abs(limit) else ")")


def compare_html(doc, motors=("", "")) -> str:
    """The published heuristic and the optimum side by side (the manifest's ``optimize`` section), with the
    motor each design chooses (``motors``: heuristic, optimum) and the stroke against its limit."""
    h, o = doc["heuristic"], doc["optimum"]

    def num(v, unit="", f="{:.1f}"):
        return "-" if v is None else f.format(v) + (f" {unit}" if unit else "")

    rows = [("verdict", *(verdict_text(x["passed"], x["failed_checks"]) for x in (h, o))),
            ("motor", motors[0] or "-", motors[1] or "-"),
            ("peak cable tension", num(h["required_peak_tension_n"], "N"), num(o["required_peak_tension_n"], "N")),
            (f"margin to {h['t_max_n']:g} N", num(h["margin_n"], "N"), num(o["margin_n"], "N")),
            ("therapy box held on", num(100 * h["held_share"], "% of the ROM"), num(100 * o["held_share"], "% of the ROM")),
            (f"cable to leg clearance (at least {h['clearance_limit_mm']:g} mm)", num(h["min_clearance_mm"], "mm"),
             num(o["min_clearance_mm"], "mm")),
            (f"cable stroke (at most {h['stroke_limit_mm']:g} mm)", near_limit_text(h["max_stroke_mm"], h["stroke_limit_mm"], "mm"),
             near_limit_text(o["max_stroke_mm"], o["stroke_limit_mm"], "mm")),
            ("platform / base ring radius", f"{h['robot_platform_radius_mm']:.1f} / {h['robot_base_radius_mm']:.1f} mm",
             f"{o['robot_platform_radius_mm']:.1f} / {o['robot_base_radius_mm']:.1f} mm"),
            ("platform holes (deg about the pivot)", " ".join(f"{v:.0f}" for v in h["platform_angle_about_pivot_deg"]),
             " ".join(f"{v:.0f}" for v in o["platform_angle_about_pivot_deg"]))]
    body = "".join(f"<tr class='dt-compare-row' data-name='{html.escape(a)}'><th scope='row'>{html.escape(a)}</th>"
                   f"<td class='dt-heuristic'>{html.escape(b)}</td><td class='dt-optimum'>{html.escape(c)}</td></tr>"
                   for a, b, c in rows)
    changed = (f"<p class='dt-hint dt-motor-change'>The optimum needs another motor: {html.escape(motors[1])} instead of "
               f"{html.escape(motors[0])}.</p>" if motors[0] and motors[1] and motors[0] != motors[1] else "")
    return ("<div class='dt-section-title'>Published design and optimum (the optimum is the design shown and built)</div>"
            "<table class='dt-compare' data-heuristic-peak='{}' data-optimum-peak='{}'>"
            "<tr><th scope='col'>quantity</th><th scope='col'>published (heuristic)</th><th scope='col'>optimum</th></tr>{}"
            "</table>{}").format(h["required_peak_tension_n"] if h["required_peak_tension_n"] is not None else "",
                                 o["required_peak_tension_n"] if o["required_peak_tension_n"] is not None else "", body,
                                 changed)


def program_html(prog, design_id, download) -> str:
    """A motion program: what it does in degrees (the extreme pose the share of the ROM gives), its checks in
    words with units, and ``download`` (the CSV button, or "" when withdrawn)."""
    s, spec = prog.summary(), prog.spec
    q = np.asarray(prog.pose_deg, float)
    k = int(np.argmax(np.linalg.norm(q, axis=1)))
    reach = (f"{html.escape(spec.exercise)} to TC {q[k, 0]:+.1f} deg, ST {q[k, 1]:+.1f} deg "
             f"({spec.rom_share:g} of the range of motion on that side)")
    rows = []
    for c in prog.checks:
        plain, unit, direction = PROGRAM_CHECK_TEXT.get(c.name, (c.name.replace("_", " "), "", "<="))
        rows.append(f"<li class='dt-program-check' data-name='{html.escape(c.name)}' data-passed='{str(c.passed).lower()}'>"
                    f"<span class='{'dt-pass' if c.passed else 'dt-fail'}'>{'pass' if c.passed else 'FAIL'}</span> "
                    f"{html.escape(plain)}: {human(c.value)} {html.escape(unit)} (must be {DIRECTION_TEXT[direction]} "
                    f"{human(c.limit)})</li>")
    return (f"<div class='dt-section-title'>Motion program: {html.escape(spec.exercise)} x {spec.reps}, "
            f"{s['duration_s']:.1f} s at {spec.rate_hz:g} Hz on design {html.escape(design_id)}</div>"
            f"<p class='dt-program-reach'>Moves {reach}.</p><ul>{''.join(rows)}</ul>{download}")


def zip_bytes(folder) -> bytes:
    """Every file of a build folder in one zip (sorted names, fixed dates: deterministic)."""
    folder = pathlib.Path(folder)
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        for f in sorted(p for p in folder.rglob("*") if p.is_file()):
            info = zipfile.ZipInfo(f"{folder.name}/{f.relative_to(folder).as_posix()}", ZIP_DATE)
            info.compress_type = zipfile.ZIP_DEFLATED
            z.writestr(info, f.read_bytes())
    return buf.getvalue()


def ordinal(x) -> str:
    """'1st', '2nd', '3rd', '11th', '55th', '2.5th' of a percentile."""
    t = f"{x:g}"
    if t.isdigit() and not 11 <= int(t) % 100 <= 13:
        return t + {"1": "st", "2": "nd", "3": "rd"}.get(t[-1], "th")
    return t + "th"


def patient_text(p) -> str:
    """The patient of a design record in words: 'H = 1700 mm, male 50th percentile, right foot'."""
    who = ""
    if p.percentile is not None:
        who = f", {p.sex} {ordinal(p.percentile)} percentile"
    elif p.sex and p.sex != "unspecified":
        who = f", {p.sex}"
    axes = "" if p.axes_source in (None, "published") else f", axes from {p.axes_source.removeprefix('file:')}"
    return f"H = {p.height_mm:g} mm{who}, {p.side} foot{axes}"


def download_link(cls, name, mime, data, text):
    """A download offered as a button (an ``<a download>`` with role button: no script needed)."""
    b64 = base64.b64encode(data).decode("ascii")
    return (f"<a class='dt-button {cls}' role='button' download='{html.escape(name)}' "
            f"href='data:{mime};base64,{b64}'>{html.escape(text)}</a>")
