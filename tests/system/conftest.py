import os
import pathlib
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "examples" / "system"))
sys.path.insert(0, str(ROOT / "examples" / "ensemble"))


@pytest.fixture(scope="session")
def weirsph_fmu():
    fmu = pathlib.Path(os.environ.get("WEIRSPH_FMU", ROOT / "target" / "fmu" / "weirsph.fmu"))
    if not fmu.is_file():
        pytest.fail(f"{fmu} is missing: run fmu/build.sh first")
    return fmu


@pytest.fixture(scope="session")
def gate_fmu(tmp_path_factory):
    import build_gate
    return build_gate.build(tmp_path_factory.mktemp("gate") / "gate.fmu")
