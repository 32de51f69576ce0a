"""Tests of the installed weirsph wheel (tests/python/run_wheel.sh builds it
from the repository and installs it into the venv before running these)."""

import csv
import json
import math
import os
import pathlib
import re
import subprocess
import threading
import time
import tomllib

import numpy as np
import pytest

import weirsph

ROOT = pathlib.Path(__file__).resolve().parents[2]
TARGET = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
if not TARGET.is_absolute():
    TARGET = ROOT / TARGET
CLI = pathlib.Path(os.environ.get("WEIRSPH_CLI", TARGET / "release" / "weirsph"))
REPORT = os.environ.get("WEIRSPH_PY_REPORT")

# Coarse resolution for everything but the CLI comparison: seconds per test.
H_OVER_DX = 10.0


def report(line):
    print(line)
    if REPORT:
        with open(REPORT, "a", encoding="utf-8") as f:
            f.write(line + "\n")


def test_the_package_is_the_installed_wheel_and_its_bindings_are_the_header():
    pkg = pathlib.Path(weirsph.__file__).resolve()
    assert ROOT / "python" not in pkg.parents, f"{pkg}: imported from the source tree, not the wheel"
    assert weirsph.__version__ == weirsph.library_version()
    cargo = tomllib.loads((ROOT / "Cargo.toml").read_text())["package"]["version"]
    assert weirsph.__version__ == cargo
    header = pathlib.Path(weirsph.header_path()).read_text(encoding="utf-8")
    assert header == (ROOT / "include" / "weirsph.h").read_text(encoding="utf-8"), \
        "the wheel's header is not the repository's: rebuild the wheel"
    names = set(re.findall(r"\b(weirsph_\w+)\(", header))
    assert {"weirsph_create", "weirsph_particles", "weirsph_volumes"} <= names
    for n in names:
        assert callable(getattr(weirsph._ffi.lib, n)), n
    assert pathlib.Path(weirsph.library_path()).parent == pkg.parent / "_native"


def test_cdef_preprocessing_keeps_declarations_and_drops_the_cplusplus_block():
    src = weirsph._ffi.cdef_source(pathlib.Path(weirsph.header_path()).read_text())
    assert "extern" not in src and "#" not in src and "/*" not in src
    assert "weirsph_advance_to(struct WeirsphSim *sim, double t);" in src
    with pytest.raises(ValueError, match="unbalanced"):
        weirsph._ffi.cdef_source("#ifdef X\nint f(void);\n")


def cli_run(out):
    return subprocess.Popen([str(CLI), "run", "--out", str(out), "--threads", "1", "--quiet"],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def test_default_scene_head_equals_the_clis_summary_bit_for_bit(tmp_path):
    """summary.json's weir head is the mean of the head sampled every
    `time.output_interval` over the last 2 s (SETTLE_WINDOW of
    src/app/weir_answer.rs) of the default scene's 3.01 s: sampled here
    through the package at the same times, summed in the same order, it
    must be the same float64, and so must every sample (series.csv, 6
    decimals) and the final head."""
    assert CLI.is_file(), f"{CLI} missing: cargo build --release"
    cli = cli_run(tmp_path)  # runs beside the Python run (2 cores)
    scene = tomllib.loads((ROOT / "examples" / "scenes" / "weir.toml").read_text())
    t_end, every = scene["time"]["t_end"], scene["time"]["output_interval"]
    samples = []
    start = time.perf_counter()
    with weirsph.Simulation() as sim:
        assert sim.dx == 0.52 / 20
        samples.append(sim.outputs())
        nxt = every
        while sim.time < t_end * (1.0 - 1e-12):  # the CLI's sampling loop
            sim.advance_to(min(nxt, t_end))
            samples.append(sim.outputs())
            nxt = min(nxt + every, t_end)
    py_s = time.perf_counter() - start
    log, _ = cli.communicate(timeout=600)
    assert cli.returncode == 0, log
    summary = json.loads((tmp_path / "summary.json").read_text())
    rows = list(csv.DictReader(open(tmp_path / "series.csv")))
    assert summary["t_end"] == t_end == samples[-1].t
    assert len(rows) == len(samples)
    for r, s in zip(rows, samples):
        assert r["t"] == f"{s.t:.6f}"
        assert r["weir_head"] == f"{s.head:.6f}", (r["t"], r["weir_head"], s.head)
        assert r["weir_discharge"] == f"{s.discharge:.6f}"
        assert int(r["fluid_particles"]) == s.fluid_particles
    t1 = samples[-1].t
    t0 = max(t1 - 2.0, 0.0)
    acc, n = 0.0, 0
    for s in samples:
        if t0 + 1e-9 < s.t <= t1 + 1e-9:
            acc += s.head
            n += 1
    head = acc / n
    assert summary["weir"]["window"] == [t0, t1]
    assert head == summary["weir"]["head"], (head, summary["weir"]["head"])
    assert head.hex() == float(summary["weir"]["head"]).hex()
    assert 0.1 < samples[-1].head < 0.4
    report(f"default scene 3.01 s: head {samples[-1].head!r} m at t_end, window mean "
           f"{head!r} m = summary.json; package {py_s:.1f} s, "
           f"CLI {summary['wall_s']:.1f} s of stepping (1 thread each)")


def run(threads=1, t_end=0.3, q=None, h_over_dx=H_OVER_DX, inside=None):
    """A weir run: outputs, particles, state at t_end, wall seconds; the
    (enter, exit) times of advance_to appended to `inside`."""
    start = time.perf_counter()
    with weirsph.Simulation("weir", h_over_dx=h_over_dx, threads=threads) as sim:
        if q is not None:
            sim.set_inflow(*q)
        enter = time.perf_counter()
        sim.advance_to(t_end)
        if inside is not None:
            inside.append((enter, time.perf_counter()))
        r = sim.outputs(), sim.particles(), sim.save_state()
    return r, time.perf_counter() - start


def same(a, b):
    (oa, pa, sa), (ob, pb, sb) = a, b
    assert oa == ob
    for f in "xzuwp":
        assert np.array_equal(getattr(pa, f), getattr(pb, f)), f
    assert sa == sb


def test_outputs_and_particles():
    with weirsph.Simulation("weir", h_over_dx=H_OVER_DX) as sim:
        sim.advance_to(0.1)
        o = sim.outputs()
        p = sim.particles()
        assert o.t == 0.1 == p.t == sim.time
        assert o.fluid_particles == len(p) > 200
        assert len(o.probes) == 0 or all(math.isfinite(v) for v in o.probes)
        for f in "xzuwp":
            a = getattr(p, f)
            assert a.dtype == np.float64 and a.shape == (len(p),)
            assert np.all(np.isfinite(a)), f
            assert not a.flags.writeable
        assert p.z.min() > -0.1 and p.z.max() < 0.9 and p.x.min() > 0.0 and p.x.max() < 2.2
        # Pressure: roughly hydrostatic under the reservoir's level.
        deep = p.z < 0.05
        assert np.median(p.p[deep & (p.x < 1.4)]) > 0.7 * 1000 * 9.81 * 0.45
        v = o.volumes
        assert abs(v.fluid / (len(p) * sim.dx ** 2) - 1) < 0.05
        assert v.inflow > 0 and v.weir > 0
        assert 0.1 < o.head < 0.4 and 0.0 < o.discharge < 1.0
        sim.advance_to(0.2)
    # The copies outlive the simulation.
    assert np.all(np.isfinite(p.x)) and len(p.x) == o.fluid_particles


def test_state_round_trip_continues_bit_exactly():
    with weirsph.Simulation("weir", h_over_dx=H_OVER_DX) as sim:
        sim.advance_to(0.1)
        state = sim.save_state()
        assert isinstance(state, bytes) and len(state) > 10000
        sim.advance_to(0.2)
        first = sim.outputs(), sim.particles(), sim.save_state()
        sim.restore_state(state)
        assert sim.time == 0.1
        sim.advance_to(0.2)
        same(first, (sim.outputs(), sim.particles(), sim.save_state()))
        with pytest.raises(weirsph.StateError) as e:
            sim.restore_state(b"junk")
        assert e.value.status == 4 and sim.time == 0.2
    with weirsph.Simulation.from_state(state) as copy:
        assert copy.time == 0.1
        copy.advance_to(0.2)
        same(first, (copy.outputs(), copy.particles(), copy.save_state()))


def test_two_instances_in_two_threads_equal_serial_runs_and_overlap():
    serial = [run(h_over_dx=20), run(q=(0.25, 0.55), h_over_dx=20)]
    serial_s = sum(s for _, s in serial)
    results = [None, None]
    inside = []

    def work(k, q):
        results[k] = run(threads=1, q=q, h_over_dx=20, inside=inside)

    start = time.perf_counter()
    ts = [threading.Thread(target=work, args=(0, None)),
          threading.Thread(target=work, args=(1, (0.25, 0.55)))]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    parallel_s = time.perf_counter() - start
    for (a, _), (b, _) in zip(serial, results):
        same(a, b)
    same(serial[0][0], run(threads=2, h_over_dx=20)[0])  # thread count changes no bit
    # Both threads were inside advance_to at once for most of the shorter
    # call (with the GIL held during the call, the second could only enter
    # after the first returned). Wall time gains need a second free core.
    (a0, a1), (b0, b1) = inside
    both = min(a1, b1) - max(a0, b0)
    shorter = min(a1 - a0, b1 - b0)
    report(f"two weir runs (H/dx 20, 0.3 s each): serial {serial_s:.2f} s, "
           f"in two Python threads {parallel_s:.2f} s ({serial_s / parallel_s:.2f}x); "
           f"both inside advance_to for {both:.2f} s of the shorter call's {shorter:.2f} s")
    assert both > 0.5 * shorter, (inside, both, shorter)


def test_the_gil_is_released_during_advance_to():
    """While one thread is inside advance_to, the main thread keeps running
    Python code (with the GIL held by the call, it would stall)."""
    sim = weirsph.Simulation("weir", h_over_dx=20)
    started, done = threading.Event(), threading.Event()

    def work():
        # Calls of 0.05 s of model time until 0.6 s of wall time have gone:
        # long enough to judge on a fast machine too (one advance_to(0.3)
        # took 0.19 s on a CI host), and almost all of it inside advance_to.
        started.set()
        t, w0 = 0.0, time.perf_counter()
        while time.perf_counter() - w0 < 0.6 and t < 2.5:  # scene ends at 3.01 s
            t += 0.05
            sim.advance_to(t)
        done.set()

    n0, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < 0.2:  # the loop's rate alone
        n0 += 1
    rate_alone = n0 / (time.perf_counter() - t0)
    th = threading.Thread(target=work)
    th.start()
    started.wait()
    n, t1 = 0, time.perf_counter()
    while not done.is_set():
        time.perf_counter()
        n += 1
    dt = time.perf_counter() - t1
    th.join()
    sim.close()
    assert dt > 0.2, f"advance_to took only {dt:.3f} s: too short to judge"
    ratio = n / dt / rate_alone
    report(f"GIL: during a {dt:.2f} s advance_to the main thread ran at "
           f"{100 * ratio:.0f} % of its own rate")
    assert ratio > 0.05, ratio


TANK = (ROOT / "examples" / "scenes" / "tank.toml").read_text()


def test_bad_inputs_raise_with_the_librarys_status_and_message(tmp_path):
    with pytest.raises(weirsph.SceneError) as e:
        weirsph.Simulation("no such")
    assert e.value.status == 3 and e.value.status_name == "WEIRSPH_SCENE_ERROR"
    assert "no such" in e.value.message and "WEIRSPH_SCENE_ERROR" in str(e.value)
    assert isinstance(e.value, weirsph.Error) and isinstance(e.value, ValueError)
    bad = TANK.replace("reference_depth = 0.5", "reference_depth = -0.5")
    assert bad != TANK
    with pytest.raises(weirsph.SceneError, match="resolution.reference_depth"):
        weirsph.Simulation(bad)
    path = tmp_path / "bad.toml"
    path.write_text(bad)
    with pytest.raises(weirsph.SceneError, match="resolution.reference_depth"):
        weirsph.Simulation(path)
    with pytest.raises(weirsph.SceneError, match="resolution.reference_depth"):
        weirsph.Simulation(str(path))
    with pytest.raises(weirsph.Error) as e:
        weirsph.Simulation(str(tmp_path / "missing.toml"))
    assert "missing.toml" in e.value.message
    with pytest.raises(weirsph.SceneError, match="max_particles"):
        weirsph.Simulation("weir", h_over_dx=2000)
    with pytest.raises(weirsph.InvalidArgument):
        weirsph.Simulation("tank", h_over_dx=float("nan"))
    with pytest.raises(TypeError):
        weirsph.Simulation(42)
    with pytest.raises(weirsph.StateError):
        weirsph.Simulation.from_state(b"junk")

    sim = weirsph.Simulation("weir", h_over_dx=H_OVER_DX)
    sim.advance_to(0.01)
    for q, h, text in [(math.nan, 0.52, "finite"), (0.203, 0.1, "below the weir crest"),
                       (10.0, 0.52, "q = 10")]:
        with pytest.raises(weirsph.InvalidArgument, match=text) as e:
            sim.set_inflow(q, h)
        assert e.value.status == 1
    with pytest.raises(weirsph.InvalidArgument, match="cannot advance"):
        sim.advance_to(0.005)
    with pytest.raises(weirsph.InvalidArgument):
        sim.set_threads(0)
    with pytest.raises((TypeError, ValueError)):
        sim.advance_to("later")
    assert sim.time == 0.01, "failed calls change nothing"
    sim.close()
    sim.close()
    with pytest.raises(weirsph.Error, match="closed"):
        sim.advance_to(1.0)
    with pytest.raises(weirsph.Error, match="closed"):
        sim.outputs()
    with weirsph.Simulation("tank", h_over_dx=H_OVER_DX) as tank:
        with pytest.raises(weirsph.InvalidArgument, match="inflow"):
            tank.set_inflow(0.2, 0.5)


def test_a_blow_up_raises_unstable_until_a_state_is_restored():
    thrown = TANK.replace("[[fluid]]\n", "[[fluid]]\nvelocity = [40.0, 0.0]\n", 1)
    assert thrown != TANK
    with weirsph.Simulation(thrown, h_over_dx=H_OVER_DX) as sim:
        start = sim.save_state()
        with pytest.raises(weirsph.Unstable) as e:
            sim.advance_to(1.0)
        assert e.value.status == 2
        with pytest.raises(weirsph.Unstable, match="stopped"):
            sim.outputs()
        sim.restore_state(start)
        assert sim.outputs().t == 0.0


def test_fmu_path_runs_in_fmpy_with_nothing_else():
    fmpy = pytest.importorskip("fmpy")
    path = weirsph.fmu_path()
    assert pathlib.Path(path).is_file() and pathlib.Path(weirsph.fmu_path(3)).is_file()
    assert pathlib.Path(path).parent == pathlib.Path(weirsph.__file__).parent / "_native"
    r = fmpy.simulate_fmu(path, stop_time=0.1, output_interval=0.05,
                          start_values={"h_over_dx": H_OVER_DX},
                          output=["weir_head", "weir_discharge"])
    assert r["time"][-1] == pytest.approx(0.1)
    assert 0.1 < r["weir_head"][-1] < 0.4
    # The FMU's head is the library's, through the same communication points.
    with weirsph.Simulation("weir", h_over_dx=H_OVER_DX) as sim:
        sim.advance_to(0.05)
        sim.advance_to(0.1)
        assert sim.outputs().head == r["weir_head"][-1]
    with pytest.raises(ValueError):
        weirsph.fmu_path(1)
