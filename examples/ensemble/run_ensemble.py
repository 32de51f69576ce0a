#!/usr/bin/env python3
"""Flood-hydrograph ensembles through the gate-controlled weir system, one
Dask distributed task per scenario.

    fmu/build.sh && python3 examples/system/build_gate.py
    python3 examples/ensemble/run_ensemble.py [--scenarios 8] [--workers 2]
        [--scheduler tcp://HOST:8786] [--csv hydrographs.csv] [--seed 1]
        [--stop-time 5] [--step 0.0625] [--h-over-dx 10] [--threshold 0.28]
        [--serial] [--out ensemble]

A scenario is a reservoir inflow hydrograph (the gate FMU's flood_* parameters:
peak, base, start, duration, shape exponent m of base + (peak - base)
sin(pi tau)^m), sampled with --seed or read from --csv (columns id, peak,
duration, shape and optionally base, start). Each runs the system of
examples/system (the gate FMU's release drives weirsph's q_in, weir_head and
upstream_level go back to the gate) under a fixed-step master on fmpy's
FMU2Slave with libcosim's exchange order (initial outputs propagated, then
all FMUs step, then all connections), so a scenario's numbers depend only
on the scenario: a LocalCluster (default: --workers processes of one thread)
or a remote scheduler (--scheduler) gives the same rows as --serial.
The FMUs travel to the workers as bytes (Client.scatter), so a cluster needs
no shared file system, only the same Python packages.

Per scenario: peak weir head, peak weir discharge, peak plate force (if the
FMU has plate_force), time with the weir head above --threshold, peak
release (the flume's inflow) and peak reservoir inflow, wall time, and the
error message if it failed (the other scenarios go on). Writes OUT.csv and
OUT.png (peak weir head against peak release, with the weir law (12)).
"""

import argparse
import csv
import hashlib
import math
import os
import pathlib
import shutil
import sys
import tempfile
import time
import zipfile

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parents[1]

COLUMNS = ["id", "peak", "base", "start", "duration", "shape", "peak_weir_head", "peak_weir_discharge",
           "peak_plate_force", "time_above_threshold", "peak_release", "peak_reservoir_inflow",
           "final_reservoir_level", "wall_s", "error"]
# the gate's parameters in every scenario (the .ssv of examples/system/make_ssp.py)
GATE = {"setpoint": 1.0, "kp": 1.0, "ki": 0.5, "area": 1.0, "width": 1.0, "q_base": 0.2, "q_max": 0.45,
        "head_max": 0.3, "k_head": 2.0, "level0": 1.0, "cd_a": 0.15}
WEIR = {"q_in": 0.2, "h_in": 0.62}


def sample_scenarios(n, seed=1):
    """n hydrographs from a seeded generator (numpy's PCG64): peak 0.25-0.6 m3/s,
    duration 2-4 s, shape exponent 1-4, base 0.2 m3/s from t = 0.5 s."""
    import numpy as np
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        out.append({"id": i, "peak": round(float(rng.uniform(0.25, 0.6)), 4), "base": 0.2, "start": 0.5,
                    "duration": round(float(rng.uniform(2.0, 4.0)), 3),
                    "shape": round(float(rng.uniform(1.0, 4.0)), 3)})
    return out


def read_scenarios(path):
    out = []
    with open(path, newline="") as f:
        for i, row in enumerate(csv.DictReader(f)):
            def num(key, default=None):
                v = (row.get(key) or "").strip()
                return float(v) if v else default  # float("nan") is kept: the FMU refuses it
            out.append({"id": int(row.get("id") or i), "peak": num("peak"), "base": num("base", 0.2),
                        "start": num("start", 0.5), "duration": num("duration"), "shape": num("shape", 2.0)})
    return out


def _fmu_dir(name, data):
    """Unpack an FMU (bytes) once per worker process, keyed by its hash."""
    digest = hashlib.sha256(data).hexdigest()[:16]
    base = pathlib.Path(tempfile.gettempdir()) / f"weirsph-ensemble-{os.getpid()}"
    d = base / f"{name}-{digest}"
    if not d.is_dir():
        tmp = pathlib.Path(tempfile.mkdtemp(dir=base.mkdir(parents=True, exist_ok=True) or base))
        with zipfile.ZipFile(__import__("io").BytesIO(data)) as z:
            z.extractall(tmp)
        os.replace(tmp, d)
    return d


class _Slave:
    def __init__(self, data, name, logs):
        from fmpy import read_model_description
        from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
        from fmpy.fmi2 import fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE
        from fmpy import calloc, free
        d = _fmu_dir(name, data)
        md = read_model_description(str(d / "modelDescription.xml"), validate=False)
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.types = {v.name: v.type for v in md.modelVariables}

        def logger(env, instance, status, category, message):
            if status >= 2:  # warnings and errors go into the row's error text
                logs.append(f"{name}: {message.decode(errors='replace')}")
        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(logger)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self._cb = cb
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=str(d), modelIdentifier=md.coSimulation.modelIdentifier,
                             instanceName=name)
        self.fmu.instantiate(callbacks=cb)
        self.instantiated = True

    def set(self, name, value):
        if self.types[name] == "Integer":
            self.fmu.setInteger([self.vr[name]], [int(value)])
        else:
            self.fmu.setReal([self.vr[name]], [float(value)])

    def get(self, names):
        return self.fmu.getReal([self.vr[n] for n in names])

    def close(self):
        if self.instantiated:
            try:
                self.fmu.terminate()
            except Exception:
                pass
            self.fmu.freeInstance()
            self.instantiated = False


def run_scenario(scenario, fmus, stop_time=5.0, step=0.0625, h_over_dx=10.0, threshold=0.28):
    """One scenario through the coupled system; returns its row (never raises)."""
    row = {k: scenario.get(k) for k in ("id", "peak", "base", "start", "duration", "shape")}
    row.update({k: float("nan") for k in COLUMNS if k not in row})
    row["error"] = ""
    logs, slaves = [], []
    t0 = time.perf_counter()
    try:
        for key in ("peak", "base", "start", "duration", "shape"):
            if scenario.get(key) is None:
                raise ValueError(f"scenario {scenario.get('id')}: {key} is missing")
        gate = _Slave(fmus["gate"], "gate", logs)
        slaves.append(gate)
        weir = _Slave(fmus["weirsph"], "weir", logs)
        slaves.append(weir)
        for s in slaves:
            s.fmu.setupExperiment(startTime=0.0)
        for k, v in GATE.items():
            gate.set(k, v)
        for k in ("peak", "base", "start", "duration", "shape"):
            gate.set("flood_" + k, scenario[k])
        weir.set("h_over_dx", h_over_dx)
        weir.set("threads", 1)
        for k, v in WEIR.items():
            weir.set(k, v)
        for s in slaves:
            s.fmu.enterInitializationMode()
            s.fmu.exitInitializationMode()
        has_force = "plate_force" in weir.vr
        wout = ["weir_head", "weir_discharge", "upstream_level"] + (["plate_force"] if has_force else [])
        # libcosim's order: initial outputs to the inputs, then step all, exchange all
        w = dict(zip(wout, weir.get(wout)))
        g = dict(zip(["q_gate", "reservoir_level", "q_up"], gate.get(["q_gate", "reservoir_level", "q_up"])))
        peaks = {"h": -math.inf, "q": -math.inf, "f": -math.inf, "r": -math.inf, "u": -math.inf}
        above = 0
        n = int(round(stop_time / step))
        for k in range(n):
            weir.set("q_in", g["q_gate"])
            gate.set("weir_head", w["weir_head"])
            gate.set("upstream_level", w["upstream_level"])
            t = k * step
            peaks["r"] = max(peaks["r"], g["q_gate"])
            weir.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=step)
            gate.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=step)
            w = dict(zip(wout, weir.get(wout)))
            g = dict(zip(["q_gate", "reservoir_level", "q_up"], gate.get(["q_gate", "reservoir_level", "q_up"])))
            peaks["h"] = max(peaks["h"], w["weir_head"])
            peaks["q"] = max(peaks["q"], w["weir_discharge"])
            peaks["u"] = max(peaks["u"], g["q_up"])
            if has_force:
                peaks["f"] = max(peaks["f"], w["plate_force"])
            if w["weir_head"] > threshold:
                above += 1
        row.update({"peak_weir_head": peaks["h"], "peak_weir_discharge": peaks["q"],
                    "peak_plate_force": peaks["f"] if has_force else float("nan"),
                    "time_above_threshold": above * step, "peak_release": peaks["r"],
                    "peak_reservoir_inflow": peaks["u"], "final_reservoir_level": g["reservoir_level"]})
    except Exception as e:  # the row carries the error; the ensemble goes on
        detail = "; ".join(logs[-3:])
        row["error"] = f"{type(e).__name__}: {e}" + (f" [{detail}]" if detail else "")
    finally:
        for s in slaves:
            try:
                s.close()
            except Exception:
                pass
    row["wall_s"] = round(time.perf_counter() - t0, 3)
    return row


def load_fmus(weirsph, gate):
    return {"weirsph": pathlib.Path(weirsph).read_bytes(), "gate": pathlib.Path(gate).read_bytes()}


def run_serial(scenarios, fmus, progress=True, **kw):
    rows = []
    for i, s in enumerate(scenarios):
        rows.append(run_scenario(s, fmus, **kw))
        if progress:
            _progress_line(i + 1, len(scenarios), rows[-1])
    return rows


def _progress_line(done, total, row):
    status = "FAILED: " + row["error"] if row["error"] else (
        f"peak head {row['peak_weir_head']:.4f} m, peak q {row['peak_weir_discharge']:.4f} m2/s")
    print(f"[{done}/{total}] scenario {row['id']} ({row['wall_s']:.1f} s): {status}", flush=True)


def run_dask(scenarios, fmus, client, progress=True, **kw):
    """One task per scenario on `client`; rows in scenario order."""
    from dask.distributed import as_completed
    mod = sys.modules[run_scenario.__module__]
    if mod.__name__ != "__main__":  # imported (tests): ship the code, workers need not import it
        import cloudpickle
        cloudpickle.register_pickle_by_value(mod)
    fmus_f = client.scatter(fmus, broadcast=True)
    futures = [client.submit(run_scenario, s, fmus_f, key=f"scenario-{s['id']}-{i}", pure=False, **kw)
               for i, s in enumerate(scenarios)]
    rows = [None] * len(futures)
    index = {f.key: i for i, f in enumerate(futures)}
    for done, fut in enumerate(as_completed(futures), 1):
        rows[index[fut.key]] = fut.result()
        if progress:
            _progress_line(done, len(futures), rows[index[fut.key]])
    return rows


def make_client(workers=None, scheduler=None):
    from dask.distributed import Client, LocalCluster
    if scheduler:
        return Client(scheduler)
    cluster = LocalCluster(n_workers=workers or os.cpu_count(), threads_per_worker=1, processes=True,
                           dashboard_address=None)
    return Client(cluster)


def write_csv(rows, path):
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS)
        w.writeheader()
        for r in rows:
            w.writerow({k: (repr(r[k]) if isinstance(r[k], float) else r[k]) for k in COLUMNS})


def rehbock_head(q, w=0.3, g=9.81):
    """Head of the weir law (12), q = 2/3 sqrt(2g) (0.611 + 0.075 h/w) h^1.5, by bisection."""
    lo, hi = 0.0, 2.0
    for _ in range(80):
        h = 0.5 * (lo + hi)
        if 2.0 / 3.0 * math.sqrt(2 * g) * (0.611 + 0.075 * h / w) * h ** 1.5 < q:
            lo = h
        else:
            hi = h
    return 0.5 * (lo + hi)


def plot(rows, path, h_over_dx):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return None
    ok = [r for r in rows if not r["error"]]
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    if ok:
        qs = [r["peak_release"] for r in ok]
        q = [min(qs) * 0.9 + i * (max(qs) * 1.1 - min(qs) * 0.9) / 100 for i in range(101)]
        ax.plot(q, [rehbock_head(x) for x in q], "k-", label="weir law (12), steady")
        sc = ax.scatter(qs, [r["peak_weir_head"] for r in ok], c=[r["duration"] for r in ok], cmap="viridis",
                        label=f"scenarios (weirsph H/Δx {h_over_dx:g})", zorder=3)
        fig.colorbar(sc, ax=ax, label="flood duration (s)")
    ax.set_xlabel("peak release into the flume, q_in (m²/s)")
    ax.set_ylabel("peak weir head (m)")
    failed = len(rows) - len(ok)
    ax.set_title(f"{len(rows)} flood scenarios" + (f" ({failed} failed)" if failed else ""))
    ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return path


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenarios", type=int, default=8, help="number of sampled scenarios (without --csv)")
    ap.add_argument("--csv", help="hydrographs: id,peak,duration,shape[,base,start]")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--workers", type=int, default=None, help="LocalCluster workers (default: all cores)")
    ap.add_argument("--scheduler", help="address of a running Dask scheduler, e.g. tcp://10.0.0.5:8786")
    ap.add_argument("--serial", action="store_true", help="a plain loop, no Dask")
    ap.add_argument("--weirsph", default=str(ROOT / "target" / "fmu" / "weirsph.fmu"))
    ap.add_argument("--gate", default=str(ROOT / "target" / "fmu" / "gate.fmu"))
    ap.add_argument("--stop-time", type=float, default=5.0)
    ap.add_argument("--step", type=float, default=0.0625)
    ap.add_argument("--h-over-dx", type=float, default=10.0)
    ap.add_argument("--threshold", type=float, default=0.28, help="weir head threshold (m)")
    ap.add_argument("--out", default="ensemble", help="output prefix (.csv, .png)")
    args = ap.parse_args()
    for f in (args.weirsph, args.gate):
        if not pathlib.Path(f).is_file():
            sys.exit(f"{f} is missing: run fmu/build.sh and examples/system/build_gate.py first")
    scenarios = read_scenarios(args.csv) if args.csv else sample_scenarios(args.scenarios, args.seed)
    fmus = load_fmus(args.weirsph, args.gate)
    kw = dict(stop_time=args.stop_time, step=args.step, h_over_dx=args.h_over_dx, threshold=args.threshold)
    t0 = time.perf_counter()
    if args.serial:
        rows = run_serial(scenarios, fmus, **kw)
        how = "serial"
    else:
        with make_client(args.workers, args.scheduler) as client:
            how = args.scheduler or f"LocalCluster of {len(client.scheduler_info()['workers'])} workers"
            t0 = time.perf_counter()  # cluster start-up not counted
            rows = run_dask(scenarios, fmus, client, **kw)
    wall = time.perf_counter() - t0
    write_csv(rows, args.out + ".csv")
    p = plot(rows, args.out + ".png", args.h_over_dx)
    failed = sum(1 for r in rows if r["error"])
    print(f"{len(rows)} scenarios ({failed} failed) on {how} in {wall:.1f} s: "
          f"{60 * len(rows) / wall:.1f} scenarios/min; wrote {args.out}.csv" + (f", {p}" if p else ""))


if __name__ == "__main__":
    main()
