"""The house rules: layered imports with no cycle, a light ``--help``, a wheel that works without the
source tree, and package data identical to the documented sources (docs/architecture.md)."""
import ast
import filecmp
import json
import os
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
PKG = ROOT / "designtool"

# docs/architecture.md: core <- patient <- mechanism <- design <- population <- io <- cad, sim <- batch, robot <- cli, ui
LAYERS = {"core": 0, "patient": 1, "mechanism": 2, "design": 3, "population": 4, "io": 5, "cad": 6, "sim": 6,
          "batch": 7, "robot": 7, "cli": 8, "ui": 8}


def _module_name(path):
    rel = path.relative_to(ROOT).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _imports(path):
    """Absolute designtool module names imported anywhere in the file (top level or inside functions)."""
    name = _module_name(path)
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.split(".")[0] == "designtool"}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            if mod.split(".")[0] != "designtool":
                continue
            for a in node.names:  # "from . import x" may name a submodule
                sub = f"{mod}.{a.name}"
                out.add(sub if (PKG.parent / (sub.replace(".", "/") + ".py")).exists()
                        or (PKG.parent / sub.replace(".", "/")).is_dir() else mod)
    return out


def _layer(mod):
    parts = mod.split(".")
    if len(parts) == 1:
        return -1  # the root package (__version__ only)
    return LAYERS[parts[1]]


def _graph():
    return {_module_name(p): _imports(p) for p in PKG.rglob("*.py")}


def test_every_module_has_a_layer():
    for mod in _graph():
        if mod != "designtool":
            assert mod.split(".")[1] in LAYERS, f"{mod} is in no layer of docs/architecture.md"


def test_no_upward_import():
    bad = [f"{m} (layer {_layer(m)}) imports {t} (layer {_layer(t)})"
           for m, targets in _graph().items() for t in targets if m != "designtool" and _layer(t) > _layer(m)]
    assert not bad, "upward imports:\n" + "\n".join(bad)


def test_no_import_cycle():
    g = _graph()
    state, stack = {}, []

    def visit(m):
        state[m] = 1
        stack.append(m)
        for t in sorted(g.get(m, ())):
            if t not in g or t == m:
                continue
            if state.get(t) == 1:
                raise AssertionError("import cycle: " + " -> ".join(stack[stack.index(t):] + [t]))
            if t not in state:
                visit(t)
        stack.pop()
        state[m] = 2

    for m in sorted(g):
        if m not in state:
            visit(m)


def test_the_rule_checker_can_fail(tmp_path):
    # a synthetic upward import is seen by the same resolver
    fake = PKG / "core" / "_probe_upward.py"
    fake.write_text("from ..cad import build\n")
    try:
        assert "designtool.cad.build" in _imports(fake)
        assert _layer("designtool.cad.build") > _layer(_module_name(fake))
    finally:
        fake.unlink()


def test_argparse_and_print_only_in_cli():
    for p in PKG.rglob("*.py"):
        if _module_name(p).startswith(("designtool.cli", "designtool.ui")):
            continue
        tree = ast.parse(p.read_text())
        for node in ast.walk(tree):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                names = [a.name for a in node.names] + [getattr(node, "module", None) or ""]
                assert "argparse" not in names, f"{p} imports argparse"
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "print":
                raise AssertionError(f"{p}:{node.lineno} prints")
            if isinstance(node, ast.Attribute) and node.attr == "exit" and getattr(node.value, "id", "") == "sys":
                raise AssertionError(f"{p}:{node.lineno} calls sys.exit")


HEAVY = ("trimesh", "manifold3d", "mujoco", "sympy", "numba")


@pytest.mark.parametrize("argv", [["--help"], ["build", "--help"], ["ankle"], ["robot", "run", "--help"]])
def test_help_and_light_commands_stay_light(argv):
    code = ("import sys\nfrom designtool.cli.main import main\n"
            f"try:\n    main({argv!r})\nexcept SystemExit:\n    pass\n"
            f"print('HEAVY=' + ','.join(m for m in {HEAVY!r} if m in sys.modules))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    heavy = r.stdout.strip().splitlines()[-1]
    assert heavy.startswith("HEAVY=") and heavy == "HEAVY=", f"{argv} imported {heavy}"


def test_package_data_matches_the_documented_sources():
    src = sorted(p.name for p in (ROOT / "anthropometry").glob("*.csv"))
    shipped = sorted(p.name for p in (PKG / "patient" / "data").glob("*.csv"))
    assert src == shipped
    for name in src:
        assert filecmp.cmp(ROOT / "anthropometry" / name, PKG / "patient" / "data" / name, shallow=False), name


def test_wheel_installs_and_runs_without_the_source_tree(tmp_path):
    import shutil

    src = tmp_path / "src"  # build from a copy: setuptools writes build/ and *.egg-info beside the sources
    shutil.copytree(ROOT, src, ignore=shutil.ignore_patterns(".venv", ".git", "cad_out", "build", "*.egg-info",
                                                             "__pycache__", ".pytest_cache", ".hypothesis"))
    wheels = tmp_path / "wheels"
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w", str(wheels),
                        str(src)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-2000:]
    (whl,) = wheels.glob("designtool-*.whl")
    site = tmp_path / "site"
    r = subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target", str(site), str(whl)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-2000:]
    work = tmp_path / "elsewhere"
    work.mkdir()
    env = dict(os.environ, PYTHONPATH=str(site), MPLBACKEND="Agg")
    where = subprocess.run([sys.executable, "-c", "import designtool; print(designtool.__file__)"], capture_output=True,
                           text=True, cwd=work, env=env)
    assert where.stdout.strip().startswith(str(site)), where.stdout + where.stderr
    r = subprocess.run([sys.executable, "-m", "designtool.cli", "build", "--no-slice", "--out", str(tmp_path / "out")],
                       capture_output=True, text=True, cwd=work, env=env)
    # exit 0 if every build check passes, 1 if one fails (the folder is written either way: with the cited
    # therapy envelope the default patient's printed ring fails strength_safety_factor, docs/loads.md)
    (manifest,) = (tmp_path / "out").glob("*/manifest.json")
    checks = json.loads(manifest.read_text())["build"]["checks"]
    assert r.returncode == (0 if all(c["passed"] for c in checks) else 1), r.stderr[-2000:]
    assert len(list((tmp_path / "out").glob("*/*.stl"))) > 10
    r = subprocess.run([sys.executable, "-m", "designtool.cli", "batch", "--help"], capture_output=True, text=True,
                       cwd=work, env=env)
    assert r.returncode == 0 and "--jobs" in r.stdout


def test_a_missing_dependency_is_named_not_hidden(tmp_path):
    # a stand-in package that refuses to import shadows manifold3d for this process only
    (tmp_path / "manifold3d").mkdir()
    (tmp_path / "manifold3d" / "__init__.py").write_text("raise ModuleNotFoundError('no manifold3d', name='manifold3d')\n")
    env = dict(os.environ, PYTHONPATH=f"{tmp_path}{os.pathsep}{ROOT}")
    r = subprocess.run([sys.executable, "-m", "designtool.cli", "build", "--out", str(tmp_path / "o")], capture_output=True,
                       text=True, env=env)
    assert r.returncode == 3 and "manifold3d" in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert not (tmp_path / "o").exists()
    r = subprocess.run([sys.executable, "-m", "designtool.cli", "--help"], capture_output=True, text=True, env=env)
    assert r.returncode == 0 and "build" in r.stdout and "batch" in r.stdout


MAX_MODULE_LINES = 600  # issue 32: a module a reader can hold; the generated kernels are exempt


def test_no_module_is_too_long():
    long = {str(p.relative_to(ROOT)): n for p in PKG.rglob("*.py")
            if p.name != "_kernels.py" and (n := len(p.read_text().splitlines())) > MAX_MODULE_LINES}
    assert not long, f"modules over {MAX_MODULE_LINES} lines: {long}"


def test_no_private_name_imported_across_modules():
    """``from x import _name`` or ``module._name`` of another designtool module: a private name is its module's."""
    bad = []
    for p in PKG.rglob("*.py"):
        tree = ast.parse(p.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and (node.level or (node.module or "").startswith("designtool")):
                bad += [f"{p.relative_to(ROOT)}: from {node.module} import {a.name}" for a in node.names
                        if a.name.startswith("_") and not a.name.startswith("__") and a.name != "_kernels"]
    assert not bad, "\n".join(bad)
