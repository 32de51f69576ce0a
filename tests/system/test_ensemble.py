"""The Dask ensemble: 8 flood scenarios (and a bad one) on a 2-worker
LocalCluster against a serial loop, bit for bit; errors stay in their rows.

Short and coarse: 3 s of simulated time at H/dx 10 per scenario.
"""

import csv
import math
import subprocess
import sys

import pytest

import run_ensemble as ens

KW = dict(stop_time=3.0, step=0.0625, h_over_dx=10.0, threshold=0.25)


@pytest.fixture(scope="module")
def scenarios():
    s = ens.sample_scenarios(8, seed=3)
    # a bad hydrograph among them: a negative peak
    s.insert(3, {"id": 99, "peak": -0.3, "base": 0.2, "start": 0.5, "duration": 2.0, "shape": 2.0})
    return s


@pytest.fixture(scope="module")
def fmus(weirsph_fmu, gate_fmu):
    return ens.load_fmus(weirsph_fmu, gate_fmu)


@pytest.fixture(scope="module")
def serial(scenarios, fmus):
    return ens.run_serial(scenarios, fmus, progress=False, **KW)


@pytest.fixture(scope="module")
def distributed(scenarios, fmus):
    from dask.distributed import Client, LocalCluster
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        assert len(client.scheduler_info()["workers"]) == 2
        import io
        import contextlib
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            rows = ens.run_dask(scenarios, fmus, client, progress=True, **KW)
        return rows, buf.getvalue()


def _key(row):
    return {k: repr(v) for k, v in row.items() if k != "wall_s"}


def test_dask_equals_serial_bit_for_bit(serial, distributed):
    rows, _ = distributed
    assert [r["id"] for r in rows] == [r["id"] for r in serial]
    for a, b in zip(rows, serial):
        assert _key(a) == _key(b)
    ok = [r for r in serial if not r["error"]]
    assert len(ok) == 8
    for r in ok:  # floats compared through repr: every bit
        assert math.isfinite(r["peak_weir_head"]) and r["peak_weir_head"] > 0.2
        assert r["peak_weir_discharge"] > 0.18
        assert r["peak_plate_force"] > 1000.0  # N/m on the 0.3 m plate under ~0.5 m of water
        assert 0.0 <= r["time_above_threshold"] <= KW["stop_time"]
    # a larger flood gives a larger release and head
    lo = min(ok, key=lambda r: r["peak"])
    hi = max(ok, key=lambda r: r["peak"])
    assert hi["peak_release"] > lo["peak_release"]


def test_bad_scenario_reports_its_error(serial, distributed):
    for rows in (serial, distributed[0]):
        bad = [r for r in rows if r["error"]]
        assert [r["id"] for r in bad] == [99]
        assert "fmi2ExitInitializationMode" in bad[0]["error"]
        assert "bad hydrograph" in bad[0]["error"] and "flood_peak -0.3" in bad[0]["error"]
        assert math.isnan(bad[0]["peak_weir_head"])
        # the scenarios after it ran
        assert all(not r["error"] for r in rows[4:])


def test_progress_lines(distributed):
    _, out = distributed
    lines = [l for l in out.splitlines() if l.startswith("[")]
    assert len(lines) == 9
    assert lines[-1].startswith("[9/9]")
    assert sum("FAILED" in l for l in lines) == 1


def test_csv_and_figure(tmp_path, serial):
    ens.write_csv(serial, tmp_path / "e.csv")
    with open(tmp_path / "e.csv") as f:
        rows = list(csv.DictReader(f))
    assert [int(r["id"]) for r in rows] == [r["id"] for r in serial]
    assert float(rows[0]["peak_weir_head"]) == serial[0]["peak_weir_head"]  # repr round-trips
    assert rows[3]["error"].startswith("FMICallException")
    p = ens.plot(serial, tmp_path / "e.png", 10.0)
    if p is not None:
        assert (tmp_path / "e.png").stat().st_size > 10000


def test_weir_law_head():
    # (12) at h = 0.22 m over w = 0.3 m: q = 2/3 sqrt(2g) (0.611 + 0.055) 0.22^1.5
    q = 2 / 3 * math.sqrt(2 * 9.81) * (0.611 + 0.075 * 0.22 / 0.3) * 0.22 ** 1.5
    assert abs(ens.rehbock_head(q) - 0.22) < 1e-12


def test_cli_csv_bad_rows(tmp_path, weirsph_fmu, gate_fmu):
    """NaN and negative hydrographs from a CSV: two error rows, exit 0."""
    (tmp_path / "h.csv").write_text("id,peak,duration,shape\n0,nan,3,2\n1,0.4,-1,2\n")
    r = subprocess.run([sys.executable, str(ens.HERE / "run_ensemble.py"), "--csv", str(tmp_path / "h.csv"),
                        "--serial", "--weirsph", str(weirsph_fmu), "--gate", str(gate_fmu),
                        "--out", str(tmp_path / "o")], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    with open(tmp_path / "o.csv") as f:
        rows = list(csv.DictReader(f))
    assert "flood_peak is not finite" in rows[0]["error"]
    assert "flood_duration -1" in rows[1]["error"]
    assert "2 failed" in r.stdout
