"""Property-based fuzz of the input boundary (issue 14).

1. CLI arguments: a subcommand with a few options, each drawn from good values and hostile ones
   (NaN, inf, 400-digit integers, empty strings, directories, files where folders are wanted, ...).
   Every run ends in exit 0 with strict JSON output, or exit 2 with one line ``designtool: error:``
   naming one of the options given; never a traceback, never a file written on error.
2. Manifests: a valid manifest with one mutation at a random JSON path (drop a key, NaN, inf, a huge
   or negative number, a wrong type, deep nesting). ``load_manifest`` either returns a record or raises
   one-line ``ValueError`` naming the option and, for value faults, the path; the CLI then exits 2 and
   writes nothing.

Runs in-process (``designtool.cli.main``) with bounded examples and no deadline, so it stays fast.
"""
from __future__ import annotations

import contextlib
import io
import json
import os
import tempfile
import warnings

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from designtool.cli.main import main
from designtool.io.manifest import load_manifest
from helpers import examples

HUGE = "9" * 400
INTS = ["0", "1", "3", "-1", "2.5", "abc", "", HUGE, "-" + HUGE, "1e3", " 7", "0x10"]
FLOATS = ["0", "1", "-1", "20", "nan", "inf", "-inf", "1e400", "abc", "", "1e-320", HUGE]
NAMES = ["bogus", "", "NaN", "male", "right", "lying", "published", "rigid", "min-max", "all"]
PATHS_IN = ["", "{dir}", "{missing}", "{loop}", "{file}/x", "{notjson}", "{nan_json}", "{deep_json}", "{long}"]
PATHS_OUT = ["", "{dir}", "{file}/x", "{link}", "{new}"]
DIRS_OUT = ["", "{file}", "{file}/x", "{newdir}"]

# subcommand -> option -> pool (nargs is the count of values the option takes)
SPACE = {
    "ankle": {"--height-mm": FLOATS, "--sex": NAMES, "--percentile": FLOATS, "--side": NAMES,
              "--axes-variant": NAMES, "--axes": PATHS_IN, "--population": PATHS_IN},
    "statics": {"--samples": INTS, "--mass-kg": FLOATS, "--pulley-mm": FLOATS, "--t-min-n": FLOATS,
                "--t-max-n": FLOATS, "--mode": NAMES, "--objective": NAMES, "--posture": NAMES,
                "--battery-mah": FLOATS, "--battery-v": FLOATS, "--mechanism": PATHS_IN},
    "meter": {"--samples": INTS, "--noise-mm": FLOATS, "--seed": INTS, "--resolution-mm": FLOATS, "--method": NAMES,
              "--save-axes": PATHS_OUT},
    "design": {"--height-mm": FLOATS, "--rom-tc": FLOATS, "--clearance-mm": FLOATS, "--max-stroke-mm": FLOATS,
               "--out": PATHS_OUT, "--pose": FLOATS, "--foot-length-mm": FLOATS, "--foot-width-mm": FLOATS,
               "--st-offset-mm": FLOATS, "--robot-platform-radius-mm": FLOATS, "--anchor-step-deg": FLOATS,
               "--slider-range-mm": FLOATS, "--grid-n": INTS},
    "simulate": {"--grid": INTS, "--posture": NAMES, "--design": PATHS_IN, "--mjcf-out": PATHS_OUT},
    "build": {"--design": PATHS_IN, "--out": DIRS_OUT, "--bed": FLOATS, "--height-mm": FLOATS},
    "batch": {"--jobs": INTS, "--percentiles": FLOATS, "--out": DIRS_OUT, "--population": PATHS_IN,
              "--patients": PATHS_IN, "--retries": INTS, "--scheduler": ["", "bogus", "{missing}"]},
    # issue 13: population options (heavy when valid: fuzzed with a surely bad value only)
    "sizes": {"--samples": INTS, "--seed": INTS, "--target": FLOATS, "--max-sizes": INTS, "--spread-scale": FLOATS,
              "--female-share": FLOATS, "--grid-n": INTS, "--candidate-step-mm": FLOATS, "--out": DIRS_OUT,
              "--population": NAMES + PATHS_IN},
    "accommodation": {"--samples": INTS, "--seed": INTS, "--slider-travel-mm": FLOATS, "--design": PATHS_IN,
                      "--patients-out": PATHS_OUT, "--population": NAMES + PATHS_IN},
}
NARGS = {"--rom-tc": 2, "--pose": 2, "--bed": 3, "--slider-range-mm": 2}
CHEAP_OK = {"ankle", "statics"}  # subcommands whose success is cheap enough to let through
# values that are wrong for every option of their pool; a heavy subcommand is fuzzed only with one of them
BAD = {"2.5", "abc", "", HUGE, "-" + HUGE, "1e3", "0x10", "nan", "inf", "-inf", "1e400", "bogus", "NaN",
       *PATHS_IN, "{file}", "{file}/x", "{link}"}  # "{dir}" is a good --out folder; "{new}", "{newdir}" are good


def _setup(work):
    os.mkdir(os.path.join(work, "dir"))
    with open(os.path.join(work, "file"), "w") as fh:
        fh.write("plain\n")
    os.symlink("loop", os.path.join(work, "loop"))
    os.symlink("file", os.path.join(work, "link"))
    with open(os.path.join(work, "notjson"), "w") as fh:
        fh.write("{not json")
    with open(os.path.join(work, "nan_json"), "w") as fh:
        fh.write('{"talocrural": {"point": [0, 0, NaN], "direction": [0, 1, 0]}}')
    with open(os.path.join(work, "deep_json"), "w") as fh:
        fh.write("[" * 5000 + "]" * 5000)


def _fill(v, work):
    return (v.replace("{dir}", f"{work}/dir").replace("{missing}", f"{work}/missing.json").replace("{loop}", f"{work}/loop")
            .replace("{file}", f"{work}/file").replace("{notjson}", f"{work}/notjson").replace("{link}", f"{work}/link")
            .replace("{nan_json}", f"{work}/nan_json").replace("{deep_json}", f"{work}/deep_json")
            .replace("{newdir}", f"{work}/newdir").replace("{new}", f"{work}/new/out.json")
            .replace("{long}", "x" * 300))  # over NAME_MAX: ENAMETOOLONG


def _snapshot(root):
    out = {}
    for dp, dns, fns in os.walk(root):
        for n in dns + fns:
            p = os.path.join(dp, n)
            st_ = os.lstat(p)  # folders by mode only: a write probe (created and removed) touches their mtime
            out[os.path.relpath(p, root)] = (st_.st_mode,) if os.path.isdir(p) and not os.path.islink(p) else \
                (st_.st_mode, st_.st_size, st_.st_mtime_ns)
    return out


def _run(argv, work):
    out, err = io.StringIO(), io.StringIO()
    cwd = os.getcwd()
    os.chdir(work)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), \
                warnings.catch_warnings(record=True) as w:
            warnings.simplefilter("always", RuntimeWarning)  # shown once per process otherwise: count each
            try:
                code = main(argv)
            except SystemExit as e:
                code = e.code
    finally:
        os.chdir(cwd)
    runtime = [f"{x.category.__name__}: {x.message}" for x in w if issubclass(x.category, RuntimeWarning)]
    return code, out.getvalue(), err.getvalue() + "".join(f"{r}\n" for r in runtime)


@st.composite
def cli_case(draw):
    sub = draw(st.sampled_from(sorted(SPACE)))
    opts = draw(st.lists(st.sampled_from(sorted(SPACE[sub])), min_size=1, max_size=3, unique=True))
    chosen = [(o, draw(st.lists(st.sampled_from(SPACE[sub][o]), min_size=NARGS.get(o, 1), max_size=NARGS.get(o, 1))))
              for o in opts]
    return sub, chosen


def _surely_bad(chosen):
    return any(v in BAD for _, vals in chosen for v in vals)


@settings(max_examples=examples(120), deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(cli_case())
def test_cli_arguments_exit_cleanly(case):
    sub, chosen = case
    assume(sub in CHEAP_OK or _surely_bad(chosen))  # a valid heavy run is covered by the corpus
    with tempfile.TemporaryDirectory() as work:
        _setup(work)
        argv = [sub]
        for o, vals in chosen:
            vals = [_fill(v, work) for v in vals]
            argv += [f"{o}={vals[0]}"] if len(vals) == 1 else [o, *vals]
        if sub == "statics":
            argv += ["--samples=3"] if "--samples" not in dict(chosen) else []
        argv += ["--json"] if sub in ("ankle", "statics") else []
        before = _snapshot(work)
        code, out, err = _run(argv, work)
        after = _snapshot(work)
    assert "Traceback" not in err
    if code == 0:
        assert sub in CHEAP_OK, (argv, "a surely bad value was accepted")
        json.loads(out, parse_constant=lambda c: pytest.fail(f"non-strict JSON constant {c}"))
        return
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and lines[0].startswith("designtool: error: "), (argv, code, err)
    named = {o[2:].replace("-", "_") for o, _ in chosen} | {"design", "population", "axes", "mechanism", "sex"}
    assert any(n in lines[0].replace("-", "_") for n in named), (argv, lines[0])
    assert after == before, f"files changed on error: {argv}"


# -- manifests ------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def valid_doc(tmp_path_factory):
    p = tmp_path_factory.mktemp("fuzz") / "valid.json"
    # a measured foot and a fixed size: the id inputs of issue 13 (inputs.foot_mm, inputs.size) are fuzzed too
    assert main(["design", "--foot-length-mm", "270", "--robot-platform-radius-mm", "95", "--out", str(p)]) == 0
    return json.loads(p.read_text())


def _paths(obj, prefix=()):
    yield prefix
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from _paths(v, (*prefix, i))


SENTINEL = "__fuzz_slot__"
TOKENS = {"nan": "NaN", "inf": "Infinity", "neginf": "-Infinity", "huge": HUGE, "big": "1e400", "neg": "-5",
          "zero": "0", "str": '"x"', "null": "null", "list": "[]", "obj": "{}", "true": "true",
          "deep": "[" * 200 + "]" * 200, "e300": "-1e300"}  # e300: finite, its square overflows


def _mutations(valid_doc):
    """Every (path, action) of the valid manifest: each key dropped, each value replaced by each token."""
    for path in (p for p in _paths(valid_doc) if p):
        for action in ("drop", *TOKENS):
            yield path, action


def _mutated_doc(valid_doc, path, action):
    return json.loads(_mutated_text(valid_doc, path, action), parse_constant=lambda c: None)


_SLOT = {}  # the last (valid_doc, path) and its text with the sentinel there: the tokens of a path share it


def _mutated_text(valid_doc, path, action):
    """The manifest's text with one mutation. Only the containers on ``path`` are copied (shallow), the
    rest is shared with ``valid_doc``, which is never changed: the same text as a deep copy mutated."""
    if action != "drop" and _SLOT.get("doc") is valid_doc and _SLOT.get("path") == path:
        return _SLOT["text"].replace(f'"{SENTINEL}"', TOKENS[action])
    doc = parent = valid_doc.copy()
    for k in path[:-1]:
        parent[k] = parent[k].copy()
        parent = parent[k]
    if action == "drop":
        del parent[path[-1]]
        return json.dumps(doc)
    parent[path[-1]] = SENTINEL
    _SLOT.update(doc=valid_doc, path=path, text=json.dumps(doc))
    return _SLOT["text"].replace(f'"{SENTINEL}"', TOKENS[action])


@pytest.mark.filterwarnings("error::RuntimeWarning")  # an overflow warning is a second stderr line in the CLI
def test_every_manifest_mutation_is_refused_by_name_or_accepted(valid_doc, tmp_path):
    """Exhaustive (not sampled: a random sample of 150 once missed ``checks[5].limit -> null`` for a
    whole CI run): all ~7,000 single mutations. Each is accepted with the same id, or refused with one
    line ``design: ...``; every 25th refusal is also fed to the CLI, which exits 2 and writes nothing."""
    f = tmp_path / "m.json"
    faults, refused, accepted = [], 0, []
    for path, action in _mutations(valid_doc):
        # a new file each time: truncating and rewriting one file makes ext4 flush it to disk (auto_da_alloc),
        # ~4 ms a case, a third of the sweep
        f.unlink(missing_ok=True)
        f.write_text(_mutated_text(valid_doc, path, action))
        try:
            rec = load_manifest(str(f), "design")
        except ValueError as e:
            msg = str(e)
            if "\n" in msg or not msg.startswith("design: ") or "malformed" in msg:
                faults.append(f"{path} -> {action}: message {msg!r}")
                continue
            refused += 1
            if refused % 25 == 0:
                before = _snapshot(str(tmp_path))
                code, out, err = _run(["simulate", "--design", str(f), "--grid", "2",
                                       "--mjcf-out", str(tmp_path / "m.xml")], str(tmp_path))
                if code != 2 or len(err.strip().splitlines()) != 1 or "Traceback" in err \
                        or _snapshot(str(tmp_path)) != before:
                    faults.append(f"{path} -> {action}: CLI exit {code}: {err.strip()[:200]}")
            continue
        except Exception as e:  # noqa: BLE001
            faults.append(f"{path} -> {action}: {type(e).__name__}: {e}")
            continue
        # accepted: the mutation did not touch anything the record depends on, or kept it valid
        if json.loads(f.read_text()) != valid_doc:  # not a replacement by an equal value ([] -> [], null -> null)
            accepted.append((path, action))
        if not (rec.design_id == valid_doc["design_id"] or action == "drop"):
            faults.append(f"{path} -> {action}: accepted with id {rec.design_id}")
    # issue 24: derived fields are recomputed on read, so only fields no design quantity depends on may change
    # (the version string, the percentile beside the height), values within round-off of the original (a
    # 1e-14 mm coordinate -> 0) and the tension distributions an LP chooses among equal optima (type only)
    from designtool.io.manifest import lp_chosen, first_difference

    lp = [(p, a) for p, a in accepted if lp_chosen(p)]
    derived_accepted = [(p, a) for p, a in accepted if p[0] not in ("designtool_version", "patient")
                        and not lp_chosen(p) and first_difference(_mutated_doc(valid_doc, p, a), valid_doc)]
    print(f"manifest sweep: {len(list(_mutations(valid_doc)))} cases, {refused} refused by name, {len(accepted)} "
          f"accepted with a changed value ({len(lp)} on LP-chosen fields, {len(derived_accepted)} beyond round-off "
          f"on other derived fields), {len(faults)} faults; the other accepted paths: "
          f"{sorted(set(p[:2] for p, a in accepted if not lp_chosen(p)))}")
    assert not derived_accepted, derived_accepted[:10]
    assert refused > 1000, refused  # the sweep really mutates what the checks read
    assert not faults, f"{len(faults)} faults, first: " + "; ".join(faults[:8])


