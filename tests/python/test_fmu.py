"""FMI 2.0 Co-Simulation tests of target/fmu/weirsph.fmu with fmpy.

Run with tests/python/run.sh (builds the FMU first), or
    WEIRSPH_FMU=path/to/weirsph.fmu .venv/bin/python -m pytest tests/python
"""

import json
import math
import pathlib
import shutil
import subprocess
import sys
import urllib.parse
from ctypes import byref

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
from fmpy.logging import addLoggerProxy
from fmpy.validation import validate_fmu

from conftest import FMU_PATH, H_OVER_DX, STEP, Instance

HERE = pathlib.Path(__file__).resolve().parent


def _default_scene_has_inflow():
    """`has_inflow` of the default scene (an FMU calculated parameter)."""
    if not FMU_PATH.is_file():
        return False
    import tempfile

    from fmpy import extract

    with tempfile.TemporaryDirectory() as d:
        unzipdir = extract(str(FMU_PATH), unzipdir=d)
        inst = Instance(read_model_description(unzipdir), unzipdir, "detect")
        value = inst.get("has_inflow")
        inst.free()
    return bool(value)


HAS_INFLOW = _default_scene_has_inflow()
needs_inflow = pytest.mark.skipif(
    not HAS_INFLOW, reason="the FMU's default scene has no inflow boundary (has_inflow = false)")


def errors_in(inst, since, text):
    return [m for s, c, m in inst.messages[since:] if s >= 3 and c == "logStatusError" and text in m]


def test_validate(fmu_path):
    assert validate_fmu(fmu_path) == []


def test_model_description(md):
    names = {v.name: v for v in md.modelVariables}
    expected = ["q_in", "h_in", "weir_head", "weir_discharge", "upstream_level", "outflow_discharge",
                "fluid_particles", "h_over_dx", "weir_height", "weir_x", "flume_length",
                "hydrostatic_correction", "threads", "scene", "has_inflow", "plate_force", "plate_moment"]
    expected += [f"p_probe_{k}" for k in range(1, 5)]
    expected += [f"probe_{k}_{c}" for k in range(1, 5) for c in "xz"]
    for n in expected:
        assert n in names, n
    assert len({v.valueReference for v in md.modelVariables}) == len(md.modelVariables)
    assert names["q_in"].causality == "input" and names["q_in"].unit == "m2/s"
    assert names["weir_head"].causality == "output" and names["weir_head"].unit == "m"
    assert names["p_probe_1"].unit == "Pa"
    assert names["plate_force"].unit == "N/m" and names["plate_moment"].unit == "N.m/m"
    assert "n_face" not in names, "structural parameters are FMI 3.0 only"
    assert names["fluid_particles"].type == "Integer"
    assert names["hydrostatic_correction"].type == "Boolean"
    assert names["threads"].type == "Integer"
    assert names["scene"].type == "String"
    cs = md.coSimulation
    assert cs.modelIdentifier == "weirsph"
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate
    assert cs.canHandleVariableCommunicationStepSize


def hydrograph(t_end, base=0.203):
    t = np.linspace(0.0, t_end, 6)
    q = base * (1.0 + 0.3 * np.sin(math.pi * t / t_end))
    h = np.full_like(t, 0.52)
    return np.array(list(zip(t, q, h)),
                    dtype=[("time", np.float64), ("q_in", np.float64), ("h_in", np.float64)])


def test_simulate_with_a_hydrograph_input(fmu_path):
    messages = []
    outputs = ["weir_head", "weir_discharge", "upstream_level", "outflow_discharge",
               "p_probe_1", "p_probe_2", "p_probe_3", "p_probe_4", "fluid_particles", "fluid_volume"]
    res = simulate_fmu(fmu_path, start_time=0.0, stop_time=0.2, step_size=STEP, output_interval=STEP,
                       input=hydrograph(0.2), start_values={"h_over_dx": H_OVER_DX}, output=outputs,
                       logger=lambda *a: messages.append(a))
    assert len(res) == 11
    assert res["time"][-1] == pytest.approx(0.2)
    for name in outputs:
        assert np.all(np.isfinite(res[name])), name
    assert np.all(res["fluid_particles"] > 0)
    if HAS_INFLOW:
        assert np.all(res["upstream_level"] > 0.0)
    else:
        assert np.all(res["fluid_particles"] == res["fluid_particles"][0])
        assert any(b"ignored" in a[4] for a in messages), messages


def test_two_instances_in_one_process_give_identical_outputs(md, unzipdir):
    a = Instance(md, unzipdir, "a")
    b = Instance(md, unzipdir, "b", params={"threads": 2})
    for k in range(8):
        q = 0.203 + 0.01 * k
        a.set(q_in=q)
        b.set(q_in=q)
        a.step()
        b.step()
        assert a.outputs() == b.outputs(), k
    assert a.time == b.time
    a.free()
    b.free()


def test_fmu_state_rollback_reproduces_outputs(md, unzipdir):
    inst = Instance(md, unzipdir, "rollback")
    for _ in range(3):
        inst.step()
    state = inst.fmu.getFMUstate()
    t0, before = inst.time, inst.outputs()

    def continue_run():
        rows = []
        for k in range(4):
            inst.set(q_in=0.25 - 0.01 * k)
            inst.step(STEP * (1 + k % 2))  # variable communication steps
            rows.append(inst.outputs())
        return rows

    first = continue_run()
    inst.fmu.setFMUstate(state)
    inst.time = t0
    assert inst.fmu.getRealStatus(2) == t0  # fmi2LastSuccessfulTime
    assert inst.outputs() == before
    assert continue_run() == first
    inst.fmu.freeFMUstate(state)
    inst.free()


def test_serialize_restore_in_a_fresh_process(md, unzipdir, tmp_path):
    inst = Instance(md, unzipdir, "serialize")
    for _ in range(3):
        inst.step()
    inst.set(q_in=0.22)
    state = inst.fmu.getFMUstate()
    data = inst.fmu.serializeFMUstate(state)
    inst.fmu.freeFMUstate(state)
    expected = []
    for _ in range(3):
        inst.step()
        expected.append([x.hex() if isinstance(x, float) else x for x in inst.outputs()])
    inst.free()
    state_file = tmp_path / "state.bin"
    state_file.write_bytes(data)
    out = subprocess.run([sys.executable, str(HERE / "restore_child.py"), unzipdir, str(state_file),
                          "3", repr(STEP)], cwd=HERE, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout.strip().splitlines()[-1]) == expected


def test_bad_inputs_are_rejected_with_a_logged_reason(md, unzipdir):
    inst = Instance(md, unzipdir, "bad_inputs")
    inst.step()
    for name, value in [("q_in", math.nan), ("q_in", -0.1), ("q_in", math.inf), ("q_in", 1e6),
                        ("h_in", 0.0), ("h_in", -1.0), ("h_in", math.nan)]:
        n = len(inst.messages)
        with pytest.raises(FMICallException):
            inst.set(**{name: value})
        assert errors_in(inst, n, name), (name, value, inst.messages[n:])
    # Rejected values changed nothing: the instance steps on, outputs stay finite.
    assert inst.get("q_in") == 0.203
    inst.step()
    assert all(math.isfinite(x) for x in inst.outputs())
    if HAS_INFLOW:
        # Within the declared ranges, refused by the scene for the pair: the
        # reservoir that the weir law (12) gives for q_in floods the inflow.
        inst.set(q_in=0.5)
        refused_at_step(inst, "spill back")
    inst.free()


def refused_at_step(inst, reason):
    """The next doStep is refused with `reason` in the log and the time kept;
    then q_in back to 0.203 m²/s steps again."""
    n, t = len(inst.messages), inst.time
    with pytest.raises(FMICallException):
        inst.fmu.doStep(inst.time, STEP)
    assert errors_in(inst, n, reason), inst.messages[n:]
    assert inst.fmu.getRealStatus(2) == t
    inst.set(q_in=0.203)
    inst.step()


# ------------------------------------------------- declared ranges (min/max)

def declared(md, name):
    """(min, max) of a variable as modelDescription.xml declares them."""
    v = next(v for v in md.modelVariables if v.name == name)
    assert v.min is not None and v.max is not None, name
    return float(v.min), float(v.max)


def refused_by_set(inst, name, value, text):
    n = len(inst.messages)
    with pytest.raises(FMICallException):
        inst.set(**{name: value})
    found = errors_in(inst, n, name)
    assert found and text in found[0], (name, value, inst.messages[n:])


def uninitialized(md, unzipdir, name):
    inst = Instance(md, unzipdir, name, init=False)
    inst.fmu.setupExperiment(startTime=0.0)
    inst.set(h_over_dx=H_OVER_DX)
    return inst


def initialize(inst):
    inst.fmu.enterInitializationMode()
    inst.fmu.exitInitializationMode()


@needs_inflow
def test_q_in_range(md, unzipdir):
    lo, hi = declared(md, "q_in")
    h_lo, h_hi = declared(md, "h_in")
    # The default scene's: (12) with the reservoir 15 % below the top (0.68).
    assert lo == 0.0 and 0.3 < hi < 1.0, (lo, hi)
    inst = uninitialized(md, unzipdir, "q_range")
    for x in (hi + 1e-6, lo - 1e-6, 10.0):
        refused_by_set(inst, "q_in", x, f"outside its declared range [{lo:g}, {hi:g}]")
    for x in (math.nan, math.inf):
        refused_by_set(inst, "q_in", x, "finite")
    # Just inside: the largest discharge with the deepest inflow, which the
    # reservoir (12) holds for it needs.
    inst.set(q_in=hi, h_in=h_hi)
    initialize(inst)
    inst.step()
    inst.set(q_in=lo)
    inst.step()
    assert all(math.isfinite(x) for x in inst.outputs())
    refused_by_set(inst, "q_in", hi + 1e-6, "declared range")
    # Depends on h_in: the largest discharge over the default depth is
    # refused at the step with the reason, and nothing changes.
    inst.set(q_in=hi, h_in=0.52)
    refused_at_step(inst, "raise h_in")
    inst.free()


def low_reservoir_scene(unzipdir):
    """The default scene with its reservoir at rest at the weir crest."""
    text = (pathlib.Path(unzipdir) / "resources" / "scene.toml").read_text()
    for old, new in [("x = [0.2, 1.5]\nz = [0.0, 0.52]", "x = [0.2, 1.5]\nz = [0.0, 0.3]"),
                     ('start = "discharge_law"', 'start = "still"'), ("depth = 0.52", "depth = 0.3")]:
        assert old in text, old
        text = text.replace(old, new)
    return text


@needs_inflow
def test_h_in_range(md, unzipdir):
    lo, hi = declared(md, "h_in")
    # The default scene's: the weir crest to the domain top less 15 %.
    assert 0.0 < lo < 0.52 < hi < 0.9, (lo, hi)
    inst = uninitialized(md, unzipdir, "h_range")
    for x in (hi + 1e-6, lo - 1e-6, 5e-324, 0.0, 10.0):
        refused_by_set(inst, "h_in", x, f"outside its declared range [{lo:g}, {hi:g}]")
    refused_by_set(inst, "h_in", math.nan, "finite")
    inst.set(h_in=hi)  # just inside: the deepest inflow works
    initialize(inst)
    inst.step()
    # The shallowest is accepted by fmi2SetReal, but depends on q_in: with
    # q_in = 0.203 the weir law (12) holds the reservoir at 0.52 m, which
    # floods it: refused at the step with the reason, nothing changes.
    inst.set(h_in=lo)
    n, t = len(inst.messages), inst.time
    with pytest.raises(FMICallException):
        inst.fmu.doStep(inst.time, STEP)
    assert errors_in(inst, n, "discharge law (12)"), inst.messages[n:]
    assert errors_in(inst, n, "spill back"), inst.messages[n:]
    assert inst.fmu.getRealStatus(2) == t
    inst.set(h_in=0.52)
    inst.step()
    inst.free()
    # With the reservoir at rest at the crest, the crest-deep inflow works.
    low = Instance(md, unzipdir, "h_low", params={"scene": low_reservoir_scene(unzipdir),
                                                   "q_in": 0.0, "h_in": lo})
    low.step()
    assert all(math.isfinite(x) for x in low.outputs())
    low.free()


def test_h_over_dx_range(md, unzipdir):
    lo, hi = declared(md, "h_over_dx")
    # 2 (what a scene accepts) to the finest within the default scene's
    # particle budget (275 for the weir).
    assert lo == 2.0 and 100.0 < hi < 1000.0, (lo, hi)
    inst = uninitialized(md, unzipdir, "res_range")
    for x in (hi + 1e-6, lo - 1e-6, 0.0, 2000.0):
        refused_by_set(inst, "h_over_dx", x, f"outside its declared range [{lo:g}, {hi:g}]")
    refused_by_set(inst, "h_over_dx", math.inf, "finite")
    inst.set(h_over_dx=hi)  # just inside: accepted (not built here: about 200 000 particles)
    inst.set(h_over_dx=lo)  # the coarsest: builds and steps
    initialize(inst)
    inst.step()
    assert inst.get("dx") == pytest.approx(0.52 / lo)
    inst.free()
    # Another scene's budget is checked at fmi2ExitInitializationMode: the
    # paper's longer domain reaches it before the declared maximum. Refused
    # with the reason, before anything is allocated; the instance stays in
    # Initialization Mode and takes a corrected value.
    paper = uninitialized(md, unzipdir, "res_budget")
    paper.set(scene="weir-paper", h_over_dx=hi)
    paper.fmu.enterInitializationMode()
    n = len(paper.messages)
    with pytest.raises(FMICallException):
        paper.fmu.exitInitializationMode()
    assert errors_in(paper, n, "max_particles"), paper.messages[n:]
    assert errors_in(paper, n, "resolution.h_over_dx"), paper.messages[n:]
    paper.set(h_over_dx=H_OVER_DX)
    paper.fmu.exitInitializationMode()
    paper.step()
    paper.free()


def test_wrong_call_orders_return_errors(md, unzipdir):
    inst = Instance(md, unzipdir, "order", init=False)
    vr = inst.vars["weir_head"].valueReference
    checks = []

    def expect_error(text, call, *args, **kwargs):
        n = len(inst.messages)
        with pytest.raises(FMICallException):
            call(*args, **kwargs)
        checks.append((text, errors_in(inst, n, text)))

    expect_error("not allowed", inst.fmu.doStep, 0.0, STEP)
    expect_error("not allowed", inst.fmu.getReal, [vr])  # getters: from Initialization Mode
    expect_error("not allowed", inst.fmu.exitInitializationMode)
    inst.init()
    expect_error("differs", inst.fmu.doStep, 0.5, STEP)
    expect_error("> 0", inst.fmu.doStep, 0.0, 0.0)
    expect_error("> 0", inst.fmu.doStep, 0.0, -STEP)
    expect_error("> 0", inst.fmu.doStep, 0.0, math.nan)
    expect_error("after initialization", inst.set, h_over_dx=12.0)
    expect_error("cannot be set", inst.set, weir_head=1.0)
    expect_error("unknown value reference", inst.fmu.getReal, [999999])
    expect_error("Integer variable", inst.fmu.getReal, [inst.vars["fluid_particles"].valueReference])
    expect_error("not supported", inst.fmu.getDirectionalDerivative, [vr], [0], [1.0])
    expect_error("not supported", inst.fmu.setRealInputDerivatives, [0], [1], [0.0])
    expect_error("not supported", inst.fmu.getRealOutputDerivatives, [vr], [1])
    expect_error("not allowed", inst.fmu.enterInitializationMode)
    assert all(found for _, found in checks), checks
    # Nothing was damaged: step, terminate, reset, initialize again.
    inst.step()
    assert inst.fmu.getRealStatus(2) == STEP
    inst.fmu.terminate()
    expect_error("not allowed", inst.fmu.doStep, inst.time, STEP)
    inst.fmu.reset()
    inst.time = 0.0
    inst.init()
    inst.step()
    inst.free()


def test_instantiate_checks_guid_and_fmu_type(md, unzipdir):
    messages = []
    callbacks = fmi2CallbackFunctions()
    logger = fmi2CallbackLoggerTYPE(lambda env, name, status, cat, msg: messages.append((status, msg)))
    callbacks.logger = logger
    addLoggerProxy(byref(callbacks))
    fmu = FMU2Slave(guid="{00000000-0000-0000-0000-000000000000}", unzipDirectory=unzipdir,
                    modelIdentifier="weirsph", instanceName="guid")
    with pytest.raises(Exception, match="instantiate"):
        fmu.instantiate(callbacks=callbacks)
    assert any(status == 3 and b"GUID" in msg for status, msg in messages), messages
    messages.clear()
    # Model Exchange is not supported.
    c = fmu.fmi2Instantiate(b"me", 0, md.guid.encode(), None, byref(callbacks), 0, 0)
    assert not c
    assert any(b"Co-Simulation only" in msg for _, msg in messages), messages
    fmu.freeLibrary()


def test_resource_locations(md, unzipdir, tmp_path):
    """fmuResourceLocation as file:///, file:/, file://localhost/, percent-encoded,
    with or without trailing slash; the scene in resources/ is used."""
    copy = tmp_path / "with space" / "fmu"
    shutil.copytree(unzipdir, copy)
    scene = copy / "resources" / "scene.toml"
    text = scene.read_text()
    i = text.find("[[probe]]")
    if i < 0:
        pytest.skip("the default scene has no probe")
    j = text.find("\nx = ", i)
    k = text.find("\n", j + 1)
    scene.write_text(text[:j] + "\nx = 0.123" + text[k:])
    res = str(copy / "resources")
    quoted = urllib.parse.quote(res)
    forms = [pathlib.Path(res).as_uri(), pathlib.Path(res).as_uri() + "/", "file:" + quoted,
             "file://localhost" + quoted + "/", "file://" + res]
    vr = md.modelVariables[[v.name for v in md.modelVariables].index("probe_1_x")].valueReference
    for uri in forms + [None]:
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=str(copy), modelIdentifier="weirsph",
                        instanceName="res")
        # NULL callbacks pointer: must be tolerated.
        fmu.component = fmu.fmi2Instantiate(b"res", 1, md.guid.encode(),
                                            None if uri is None else uri.encode(), None, 0, 1)
        assert fmu.component, uri
        # Getters are allowed from Initialization Mode on (FMI 2.0 state table).
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        x = fmu.getReal([vr])[0]
        assert x == (0.123 if uri else pytest.approx(float(md.modelVariables[
            [v.name for v in md.modelVariables].index("probe_1_x")].start))), uri
        fmu.freeInstance()


def test_null_logger_is_tolerated(md, unzipdir):
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier="weirsph", instanceName="nolog")
    callbacks = fmi2CallbackFunctions()  # all NULL
    fmu.instantiate(callbacks=callbacks, loggingOn=True)
    fmu.setDebugLogging(True, [])
    fmu.setDebugLogging(True, ["logInfo", "logStatusWarning"])
    with pytest.raises(FMICallException):
        fmu.setDebugLogging(True, ["noSuchCategory"])
    fmu.setupExperiment(startTime=0.0)
    fmu.setReal([fmu_vr(md, "h_over_dx")], [H_OVER_DX])
    with pytest.raises(FMICallException):
        fmu.setReal([fmu_vr(md, "q_in")], [math.nan])
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fmu.doStep(0.0, STEP)
    with pytest.raises(FMICallException):
        fmu.doStep(0.0, STEP)
    fmu.terminate()
    fmu.freeInstance()


def fmu_vr(md, name):
    return next(v.valueReference for v in md.modelVariables if v.name == name)


def test_many_instances(md, unzipdir):
    alive = [Instance(md, unzipdir, f"alive{k}") for k in range(4)]
    for inst in alive:
        inst.step()
    assert len({inst.outputs() for inst in alive}) == 1
    for k in range(12):
        Instance(md, unzipdir, f"short{k}", init=(k % 3 == 0)).free()
    for inst in alive:
        inst.step()
        inst.free()


def test_parameters_scene_threads_and_start_time(md, unzipdir):
    a = Instance(md, unzipdir, "threads1", start_time=10.0)
    b = Instance(md, unzipdir, "threads_tunable", start_time=10.0)
    b.set(threads=2)  # tunable: allowed between steps, results unchanged
    for _ in range(3):
        a.step()
        b.step()
    assert a.outputs() == b.outputs()
    assert a.time == pytest.approx(10.0 + 3 * STEP)
    with pytest.raises(FMICallException):
        a.fmu.doStep(0.0, STEP)
    assert a.get("dx") > 0.0
    assert a.get("fluid_volume") == pytest.approx(a.get("fluid_particles") * a.get("dx") ** 2)
    a.free()
    b.free()
    bad = Instance(md, unzipdir, "bad_scene", init=False)
    bad.fmu.setupExperiment(startTime=0.0)
    bad.set(scene="no-such-scene")
    bad.fmu.enterInitializationMode()
    n = len(bad.messages)
    with pytest.raises(FMICallException):
        bad.fmu.exitInitializationMode()
    assert errors_in(bad, n, "no-such-scene"), bad.messages[n:]
    bad.free()
    tank = Instance(md, unzipdir, "tank", params={"scene": "tank", "hydrostatic_correction": False})
    tank.step()
    assert tank.get("p_probe_1") > 1000.0  # bed probe of the still tank
    assert tank.get("p_probe_4") == 0.0  # the tank has one probe
    assert not tank.get("has_inflow")
    assert not tank.get("hydrostatic_correction")
    tank.free()


BLOW_UP_SCENE = """name = "blowup"
[resolution]
reference_depth = 0.5
h_over_dx = 10.0
[time]
t_end = 1.0
[domain]
x = [-0.1, 1.1]
z = [-0.1, 0.8]
[[fluid]]
x = [0.0, 1.0]
z = [0.0, 0.5]
velocity = [40.0, 0.0]
[[wall]]
x = [-1.0, 2.0]
z = [-1.0, 0.0]
[[wall]]
x = [-1.0, 0.0]
z = [-1.0, 0.75]
[[wall]]
x = [1.0, 2.0]
z = [-1.0, 0.75]
"""


def test_solver_failure_is_an_error_and_a_state_restores(md, unzipdir):
    inst = Instance(md, unzipdir, "blowup", params={"scene": BLOW_UP_SCENE})
    state = inst.fmu.getFMUstate()
    before = inst.outputs()
    n = len(inst.messages)
    with pytest.raises(FMICallException):
        inst.fmu.doStep(0.0, 0.5)
    assert errors_in(inst, n, "stopped"), inst.messages[n:]
    assert inst.outputs() == before  # never NaN: the last good values
    with pytest.raises(FMICallException):
        inst.fmu.doStep(0.0, 0.5)
    inst.fmu.setFMUstate(state)
    inst.fmu.freeFMUstate(state)
    inst.fmu.doStep(0.0, 1e-5)
    inst.free()


# ---------------------------------------------------------------- weir scene

GATE_TARGET_RISE = 0.02   # set point: head of the open-loop start + 2 cm
GATE_STEP = 0.05
GATE_T_OPEN = 1.0         # open loop at q = 0.203 to measure the natural head
GATE_T_END = 7.0
KP, KI = 1.0, 1.5         # m/s, 1/s (dq/dh of the weir law is about 1.4 m/s)


def run_gate_controller(md, unzipdir):
    inst = Instance(md, unzipdir, "gate")
    q0, q, integral = 0.203, 0.203, 0.0
    rows, target = [], None
    while inst.time < GATE_T_END - 1e-9:
        head = inst.get("weir_head")
        if inst.time >= GATE_T_OPEN - 1e-9:
            if target is None:
                heads = [h for t, h, _ in rows if t >= GATE_T_OPEN - 0.4]
                target = float(np.mean(heads)) + GATE_TARGET_RISE
            e = target - head
            u = q0 + KP * e + KI * integral
            q = min(max(u, 0.0), 0.6)
            if q == u:  # anti-windup: integrate only while not saturated
                integral += e * GATE_STEP
        inst.set(q_in=q)
        rows.append((inst.time, head, q))
        inst.step(GATE_STEP)
    inst.free()
    return target, rows


@needs_inflow
def test_gate_controller_settles_at_its_set_point(md, unzipdir):
    target, rows = run_gate_controller(md, unzipdir)
    late = [(h, q) for t, h, q in rows if t >= GATE_T_END - 1.5]
    heads = np.array([h for h, _ in late])
    # The late head's mean and its largest deviation follow the run's last
    # bits (the reservoir sloshes by about 1 cm at H/Δx 10): six runs with
    # the set point moved by 0, ±1e-7 and ±2e-7 m and +3e-7 m read means
    # −3.0 to +1.2 mm off the target and largest deviations of 1.17–1.61 cm
    # (2026-12-17); the same six with the partial list rebuilds of
    # 2026-12-23 read −3.3 to +3.3 mm and 0.97–2.04 cm. So 5 mm and 2.5 cm.
    assert abs(heads.mean() - target) < 0.005, (target, heads.mean())
    assert np.abs(heads - target).max() < 0.025
    assert np.mean([q for _, q in late]) > 0.203  # a higher head needs more inflow


BALANCE_T0, BALANCE_T_END, BALANCE_STEP = 0.3, 4.0, 0.01


def run_balance(md, unzipdir):
    """Weir scene fed a hydrograph q_in(t); rows of (t, q_in during the step
    ending at t, fluid_particles, fluid_volume, inflow_volume, outflow_volume)."""
    inst = Instance(md, unzipdir, "balance")
    rows = []
    while inst.time < BALANCE_T_END - 1e-9:
        q = 0.203 * (1.0 + 0.25 * math.sin(2.0 * math.pi * inst.time / BALANCE_T_END))
        inst.set(q_in=q)
        inst.step(BALANCE_STEP)
        rows.append((inst.time, q) + tuple(inst.get(n) for n in (
            "fluid_particles", "fluid_volume", "inflow_volume", "outflow_volume")))
    column = round(inst.get("h_in") / inst.get("dx"))
    inst.free()
    return rows, column


@needs_inflow
def test_volume_balance(md, unzipdir):
    """∫q_in − Δoutflow_volume − Δfluid_volume within 1 % of ∫q_in, and the
    discharge fed by the importer is what entered (∫q_in = Δinflow_volume
    within 1 %). The buffer particles enter the fluid a whole column at a
    time, so the window runs between two column entries (jumps of the
    particle count)."""
    rows, column = run_balance(md, unzipdir)
    jumps = [i for i in range(1, len(rows))
             if rows[i][2] - rows[i - 1][2] >= column / 2 and rows[i][0] >= BALANCE_T0]
    assert len(jumps) >= 2, "no inflow column entered in the window"
    a, b = jumps[0], jumps[-1]
    fed = sum(r[1] * BALANCE_STEP for r in rows[a + 1:b + 1])
    entered = rows[b][4] - rows[a][4]
    left = rows[b][5] - rows[a][5]
    stored = rows[b][3] - rows[a][3]
    assert abs(fed - entered) < 0.01 * fed, (fed, entered)
    residual = fed - left - stored
    assert abs(residual) < 0.01 * fed, (fed, left, stored, residual)


def test_the_readme_fmpy_example_runs_and_raises_the_head(fmu_path, tmp_path):
    """The README's five-line fmpy example, run as written (against the FMU
    under test): q_in steps from 0.203 to 0.30 m²/s over the first second,
    so after 3 s the weir head has risen from (12)'s 0.22 m towards 0.286 m
    and the weir passes more than the old inflow (at the FMU's default
    H/Δx 10)."""
    readme = (HERE.parents[1] / "README.md").read_text()
    code = readme.split("```python\n", 1)[1].split("```", 1)[0]
    code = code.replace('"target/fmu/weirsph.fmu"', repr(str(fmu_path)))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=tmp_path, timeout=300)
    assert out.returncode == 0, out.stderr
    # The FMU's log (e.g. the under-resolved-head warning at H/dx 10) may
    # come first on stdout; the example's print is the last line.
    head, discharge = (float(v) for v in out.stdout.strip().splitlines()[-1].split())
    assert 0.23 < head < 1.1 * 0.286, head
    assert discharge > 0.203, discharge
