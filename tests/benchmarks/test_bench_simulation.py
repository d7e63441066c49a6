"""MuJoCo: export plus a 5 x 5 static validation."""
from conftest import report, timeit
from designtool import manifest, simulation as S


def test_export_and_validate():
    doc = manifest.build_design().to_json()
    t = timeit(lambda: S.validate_design(doc, grid=5), repeat=3)
    report("mujoco", export_plus_5x5_validation_s=t)
    assert t < 10.0
