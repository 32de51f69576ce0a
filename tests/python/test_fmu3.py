"""The FMI 3.0 Co-Simulation FMU (target/fmu/weirsph-fmi3.fmu) through fmpy:
validation, the model description (the FMI 2.0 variables plus the plate
loads and the arrays with their structural dimensions), and a simulation
recording the arrays, checked against hydrostatics and against each other."""

import os
import pathlib

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

from conftest import FMU_PATH, H_OVER_DX, STEP

FMU3_PATH = pathlib.Path(os.environ.get(
    "WEIRSPH_FMU3", FMU_PATH.with_name(FMU_PATH.stem + "-fmi3.fmu")))
RHO_G = 1000.0 * 9.81


@pytest.fixture(scope="module")
def fmu3():
    if not FMU3_PATH.is_file():
        pytest.fail(f"{FMU3_PATH} is missing: build it with fmu/build.sh")
    return str(FMU3_PATH)


def test_validate_fmi3(fmu3):
    assert validate_fmu(fmu3) == []


def test_model_description_fmi3(fmu3, md):
    md3 = read_model_description(fmu3)
    assert md3.fmiVersion == "3.0"
    assert md3.coSimulation.modelIdentifier == "weirsph"
    assert md3.coSimulation.canGetAndSetFMUstate and md3.coSimulation.canSerializeFMUstate
    names = {v.name: v for v in md3.modelVariables}
    # Every FMI 2.0 variable, with the same value reference.
    for v in md.modelVariables:
        assert v.name in names, v.name
        assert names[v.name].valueReference == v.valueReference, v.name
    for n in ["plate_force", "plate_moment"]:
        assert names[n].causality == "output" and names[n].type == "Float64"
        assert n in {v.name for v in md.modelVariables}, "also in the FMI 2.0 FMU"
    assert names["plate_force"].unit == "N/m"
    for array, size in [("p_face", "n_face"), ("z_face", "n_face"),
                        ("surface_z", "n_surface"), ("surface_x", "n_surface")]:
        dims = names[array].dimensions
        assert len(dims) == 1 and dims[0].valueReference == names[size].valueReference, array
        assert names[size].causality == "structuralParameter" and names[size].type == "UInt64"
        assert names[array].shape == (int(names[size].start),)
    assert names["time"].causality == "independent"


def test_simulate_fmu3_records_the_arrays(fmu3):
    outputs = ["plate_force", "plate_moment", "p_face", "z_face", "surface_z", "surface_x"]
    res = simulate_fmu(fmu3, start_time=0.0, stop_time=0.1, step_size=STEP, output_interval=STEP,
                       start_values={"h_over_dx": H_OVER_DX}, output=outputs)
    assert res["time"][-1] == pytest.approx(0.1)
    p, z = res["p_face"][-1], res["z_face"][-1]
    assert p.shape == (16,) and z.shape == (16,)
    assert np.all(np.isfinite(p)) and np.all(p >= 0.0)
    # Pressure falls with height along the face (monotone with depth).
    assert np.all(np.diff(p) <= 1e-9), p
    assert np.all(np.diff(z) > 0.0)
    dz = z[1] - z[0]
    force, moment = res["plate_force"][-1], res["plate_moment"][-1]
    # plate_force is the integral of the face pressure (finer internally).
    assert force == pytest.approx(np.sum(p) * dz, rel=0.03)
    assert moment == pytest.approx(np.sum(p * (z - (z[0] - dz / 2))) * dz, rel=0.03)
    # Bounds from hydrostatics: the face carries at most the hydrostatic
    # load of the upstream level L (head gauge; the flow accelerating over
    # the crest only lowers it) and at least that of water standing at the
    # crest w (the level at the face stays above the crest).
    level, w = res["surface_z"][-1][0], z[-1] + dz / 2
    assert RHO_G * w * w / 2 < force < 1.05 * RHO_G * (level * w - w * w / 2)
    assert p[0] <= 1.05 * RHO_G * (level - z[0])
    xs = res["surface_x"][-1]
    assert xs.shape == (8,) and np.all(np.diff(xs) > 0)
    assert np.all(res["surface_z"][-1] > z[-1]), "the reservoir stands above the crest"
