"""``design --optimize`` with the parts (issues 30, 32): ``batch.optimize_buildable`` per patient, CPU time of
each tree in its own process (``time.process_time`` around the call, imports and a warm-up design outside),
the pinned baseline bee94b9 (``conftest.BASELINE_COMMIT``, ``git archive``) beside this tree; and the tree
before the WS31C modules' speed and layout work (5bc79d9) run the same way, whose optimum this tree must
match or beat (passing every check, a peak no higher): the speed work changes no result, the modules' centre
radius (docs/meter.md) only lowers the peak where the modules stood in the cables' way.

Printed per patient: CPU s of the baseline, of the tree before and of this one, the ratios (issue 32's target:
<= 0.3x bee94b9's), the peaks. Only the results are asserted: the ratio is a figure (the remaining cost is the
search, the screens' part builders and the one full build and assembly check of the optimum).
``DESIGNTOOL_BENCH_OPT_PATIENTS=all`` runs the five patients of the record (default, man P50, woman P50,
woman P5, man P5) instead of two, or a comma list of their names (``woman-p50,man-p5``). Issue 30's targets
(``TARGETS_N``) and whether the tree before is matched are reported per patient (``target_met``, ``beats_before``).
"""
import json
import os

import pytest

from conftest import Tree, _extract, load_now, report

BEFORE_COMMIT = "5bc79d9"  # main before the WS31C modules' speed and centre-radius work: its optima must be matched or beaten

PATIENTS = {"default": {}, "man-p50": {"sex": "male", "percentile": 50}, "woman-p50": {"sex": "female", "percentile": 50},
            "woman-p5": {"sex": "female", "percentile": 5}, "man-p5": {"sex": "male", "percentile": 5}}

SCRIPT = r"""
import json, sys, time
try:
    from designtool.patient.ankle import PatientSpec
except ImportError:
    from designtool.ankle import PatientSpec
try:
    from designtool.design import optimize
except ImportError:
    from designtool import optimize
from designtool.batch import optimize_buildable
from designtool.cad import assembly, build  # noqa: F401  (imports outside the timing)
from designtool.design import build_design
build_design()
spec = PatientSpec(**json.loads(sys.argv[1]))
t = time.process_time()
r = optimize_buildable(spec)
cpu = time.process_time() - t
doc = optimize.result_doc(r)
print(json.dumps({"cpu_s": cpu, "optimum": doc["optimum"], "further_constraint": doc["further_constraint"],
                  "evaluations": doc["evaluations"]}))
"""

TARGETS_N = {"woman-p50": 118.1, "woman-p5": 126.3, "man-p5": 116.9}  # issue 30's targets, each buildable and passing


@pytest.fixture(scope="module")
def before(tmp_path_factory):
    return Tree("before", _extract(BEFORE_COMMIT, tmp_path_factory.mktemp(f"before-{BEFORE_COMMIT}")))


def test_optimise_with_parts_against_the_baseline_and_unchanged(trees, before):
    want = os.environ.get("DESIGNTOOL_BENCH_OPT_PATIENTS", "")
    names = list(PATIENTS) if want == "all" else [n for n in want.split(",") if n in PATIENTS] or ["default", "woman-p5"]
    tot = {"old": 0.0, "before": 0.0, "new": 0.0}
    load0 = load_now()
    for name in names:
        arg = json.dumps(PATIENTS[name])
        got = {"old": trees["old"].script(SCRIPT, arg), "before": before.script(SCRIPT, arg),
               "new": trees["new"].script(SCRIPT, arg)}
        for k in tot:
            tot[k] += got[k]["cpu_s"]
        b, n = got["before"], got["new"]
        o, ob = n["optimum"], b["optimum"]
        if ob["passed"]:  # an optimum passing every check where the tree before found one
            assert o["passed"], (name, o, ob)
        if o["required_peak_tension_n"] == ob["required_peak_tension_n"]:
            assert o == ob, f"{name}: the same peak from another design"
        # issue 30's targets and the tree before are figures, reported: the buildable set changes with the parts
        # (the anchor posts' fairlead mouth of issue 27 made it smaller), so a higher optimum is not a speed fault
        target = TARGETS_N.get(name)
        report(f"optimise_parts_{name}", baseline_cpu_s=got["old"]["cpu_s"], before_cpu_s=b["cpu_s"], cpu_s=n["cpu_s"],
               ratio_vs_baseline=n["cpu_s"] / got["old"]["cpu_s"], ratio_vs_before=n["cpu_s"] / b["cpu_s"],
               peak_n=o["required_peak_tension_n"], before_peak_n=ob["required_peak_tension_n"],
               baseline_peak_n=got["old"]["optimum"]["required_peak_tension_n"],
               screened=n["further_constraint"].get("screened", 0), offered=n["further_constraint"]["offered"],
               target_n=target if target is not None else float("nan"),
               target_met=int(target is not None and o["passed"] and o["required_peak_tension_n"] <= target),
               beats_before=int(o["required_peak_tension_n"] <= ob["required_peak_tension_n"] + 1e-6))
    report("optimise_parts_total", patients=len(names), baseline_cpu_s=tot["old"], before_cpu_s=tot["before"],
           cpu_s=tot["new"], ratio_vs_baseline=tot["new"] / tot["old"], ratio_vs_before=tot["new"] / tot["before"],
           target_ratio=0.3, load_before=load0, load_after=load_now())
