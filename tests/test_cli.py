import json
import subprocess
import sys

import pytest

from designtool import cli


def run(*args):
    return subprocess.run([sys.executable, "-m", "designtool.cli", *args], capture_output=True, text=True)


def test_help_and_version():
    r = run("--help")
    assert r.returncode == 0 and "ankle" in r.stdout
    r = run("--version")
    assert r.returncode == 0 and "designtool" in r.stdout


def test_ankle_json(capsys):
    assert cli.main(["ankle", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["patient"]["axes_variant"] == "published"
    assert round(d["sensor"]["platform_radius_mm"], 2) == 115.70
    assert len(d["sensor"]["markers0"]) == 3


@pytest.mark.parametrize("args,field", [
    (["--height-mm", "900"], "height_mm"),
    (["--side", "up"], "side"),
    (["--sex", "x", "--percentile", "50"], "sex"),
    (["--sex", "male", "--percentile", "120"], "percentile"),
    (["--axes-variant", "bogus"], "axes_variant"),
    (["--height-mm", "nan"], "height_mm"),
])
def test_ankle_bad_input_exit_2(args, field):
    r = run("ankle", *args)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and field in lines[0]
    assert r.stdout == ""
