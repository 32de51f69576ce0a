"""gate_weir.ssp under two masters: fmpy's SSP support and libcosim.

Short and coarse: 4 s of the flood wave at H/dx 12 (the package's 10,
overridden through its weirsph parameter set to tell it from the FMU's
default) with a 1/16 s communication step (a few seconds per master).

The step is a binary fraction so that both masters hand the FMUs the same
communication points to the last bit (fmpy accumulates t += h in seconds,
libcosim counts nanoseconds): then the two runs are the same run, bit for
bit. With h = 0.05 s the points differ in the last bit, the particle
method amplifies that, and by 6 s the mean head over the last second of
the two masters differs by 2 % (point by point by up to 17 %), which
would say nothing about the coupling.
"""

import zipfile

import numpy as np
import pytest

import gate_weir
import make_ssp

STOP, STEP, WINDOW = 4.0, 0.0625, 1.0


@pytest.fixture(scope="module")
def ssp(tmp_path_factory, weirsph_fmu, gate_fmu):
    return make_ssp.make_ssp(tmp_path_factory.mktemp("ssp") / "gate_weir.ssp", weirsph_fmu, gate_fmu,
                             stop_time=STOP, step=STEP, overrides={("weir", "h_over_dx"): "12"})


@pytest.fixture(scope="module")
def runs(ssp):
    return {"fmpy": gate_weir.run_fmpy(ssp, STOP, STEP), "libcosim": gate_weir.run_libcosim(ssp, STOP, STEP)}


def test_package_layout(ssp):
    names = set(zipfile.ZipFile(ssp).namelist())
    assert {"SystemStructure.ssd", "resources/gate.fmu", "resources/weirsph.fmu",
            "resources/gate.ssv", "resources/weir.ssv"} <= names
    # fmpy validates the .ssd and the .ssv against the SSP 1.0 schemas
    from fmpy.ssp.ssd import read_ssd
    ssd = read_ssd(str(ssp))
    assert [e.name for e in ssd.system.elements] == ["gate", "weir"]
    pset = gate_weir.fmpy_parameter_set(ssp)
    values = {p.name: p.value for p in pset.parameters}
    assert values["gate.kp"] == "1.0" and values["gate.area"] == "1.0" and values["weir.h_over_dx"] == "12.0"


def test_same_steps(runs):
    n = int(round(STOP / STEP))
    for r in runs.values():
        assert len(r["time"]) == n
        np.testing.assert_allclose(r["time"], STEP * np.arange(1, n + 1), rtol=0, atol=1e-9)
    # the flood the gate FMU computes is the same function of time in both
    # (to rounding: fmpy accumulates time in seconds, libcosim in nanoseconds)
    np.testing.assert_allclose(runs["fmpy"]["gate.q_up"], runs["libcosim"]["gate.q_up"], rtol=1e-13)


def test_masters_agree_on_weir_head(runs):
    c = gate_weir.compare(runs["fmpy"], runs["libcosim"], WINDOW)
    print(f"mean weir head over the last {WINDOW} s: fmpy {c['mean_a']:.5f}, libcosim {c['mean_b']:.5f} "
          f"({100 * c['rel_mean']:.3f} %); largest point difference {100 * c['rel_max_point']:.2f} %")
    assert c["rel_mean"] < 0.01
    assert c["rel_max_point"] < 0.01  # point by point, the whole run
    # in fact the same run: every output of every step, bit for bit
    for name in ("weir.weir_head", "weir.weir_discharge", "weir.plate_force", "gate.q_gate",
                 "gate.reservoir_level"):
        np.testing.assert_array_equal(runs["fmpy"][name], runs["libcosim"][name], err_msg=name)
    # the flood went through: the head rose well above its start (0.22 m) in both
    for r in runs.values():
        assert r["weir.weir_head"][-20:].mean() > 0.25
        assert r["gate.q_gate"].max() > 0.3


@pytest.mark.parametrize("master", ["fmpy", "libcosim"])
def test_parameter_set_applied(runs, master):
    """The reservoir's mass balance gives back the .ssv's area (1.0 m2, the
    FMU's default is 2.0); the run itself needs the .ssv's h_in (0.62 m: at
    the FMU's default 0.52 m it refuses a q_in above 0.285 m2/s, whose
    weir-law level is more than dx above h_in, and the gate releases more); level0 (1.0 m) starts the reservoir."""
    r = runs[master]
    level, q_up, q_gate = r["gate.reservoir_level"], r["gate.q_up"], r["gate.q_gate"]
    # level(k+1) - level(k) = (Q_up over the step - q_gate(k) * B) * step / A, B = 1 m
    dv = np.sum((0.5 * (q_up[1:] + q_up[:-1]) - q_gate[:-1]) * STEP)
    area = dv / (level[-1] - level[0])
    assert abs(area - 1.0) < 0.03, area
    # the gate is closed over the first step: level0 + Q_base * step / A
    assert abs(level[0] - (1.0 + 0.2 * STEP / 1.0)) < 1e-12
    assert q_gate[0] > 0.19  # and open after it
    assert q_gate.max() > 0.3


def test_weirsph_resolution_from_the_parameter_set(runs):
    """libcosim's weirsph has dx = 0.52 m / 12 (the .ssv's H/dx, not the
    FMU's default 10); fmpy's run is the same bits (test above), which it
    could not be at another resolution."""
    dx = runs["libcosim"]["weir.dx"]
    assert np.all(np.abs(dx - 0.52 / 12) < 1e-12)


def test_coupling_closes_the_loop(runs):
    """fmpy records the connectors after the exchange: weirsph's q_in is the
    gate's release it will step with."""
    r = runs["fmpy"]
    np.testing.assert_array_equal(r["weir.q_in"], r["gate.q_gate"])
