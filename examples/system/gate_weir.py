#!/usr/bin/env python3
"""Simulates gate_weir.ssp with two masters, fmpy's SSP support and libcosim
(libcosimpy), compares their weir heads and plots the coupled run.

    python3 examples/system/build_gate.py && python3 examples/system/make_ssp.py
    python3 examples/system/gate_weir.py [--ssp target/system/gate_weir.ssp]
        [--stop-time 6] [--step 0.0625] [--master both|fmpy|libcosim] [--out gate_weir]

Both masters run the same .ssp with the same fixed communication step and
the same parameter sets (resources/*.ssv): libcosim applies the SSD's
parameter bindings itself; fmpy.ssp.simulation.simulate_ssp parses them
(fmpy.ssp.ssd.read_ssd) but applies only a parameter_set passed as an
argument, so fmpy_parameter_set() hands it the same .ssv values, prefixed
with the component name.
"""

import argparse
import pathlib
import sys

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parents[1]
SIGNALS = ["gate.q_up", "gate.q_gate", "gate.reservoir_level", "weir.q_in", "weir.weir_head",
           "weir.weir_discharge", "weir.upstream_level", "weir.plate_force", "weir.dx"]


def fmpy_parameter_set(ssp):
    """The SSD's parameter bindings as one fmpy ParameterSet ('comp.name' names)."""
    from fmpy.ssp.ssd import Parameter, ParameterSet, read_ssd
    ssd = read_ssd(str(ssp))
    out = ParameterSet(name="gate_weir")
    for element in ssd.system.elements:
        for binding in element.parameterBindings:
            for pset in binding.parameterValues:
                for p in pset.parameters:
                    q = Parameter(name=f"{element.name}.{p.name}")
                    q.type, q.value, q.unit = p.type, p.value, getattr(p, "unit", None)
                    out.parameters.append(q)
    return out


def run_fmpy(ssp, stop_time, step):
    """fmpy.ssp: returns {'time': t, 'comp.connector': values} at t = step, 2 step, ..."""
    from fmpy.ssp.simulation import simulate_ssp
    n = int(round(stop_time / step))
    # simulate_ssp steps while time < stop_time, time accumulated by +=
    # step: half a step short of n steps gives exactly n
    res = simulate_ssp(str(ssp), stop_time=(n - 0.5) * step, step_size=step,
                       parameter_set=fmpy_parameter_set(ssp))
    # simulate_ssp stamps each row with the start of the step it recorded the outputs of
    out = {"time": res["time"] + step}
    for name in res.dtype.names[1:]:
        out[name] = np.asarray(res[name], dtype=float)
    return out


def run_libcosim(ssp, stop_time, step):
    """libcosim's fixed-step algorithm on the same .ssp; same layout as run_fmpy."""
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    log_output_level(CosimLogLevel.ERROR)
    from libcosimpy.CosimObserver import CosimObserver
    ex = CosimExecution.from_ssp_file(str(ssp), step_size=int(round(step * 1e9)))
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    refs = {}
    for info in ex.slave_infos():
        comp = info.name.decode()
        for v in ex.slave_variables(info.index):
            name = f"{comp}.{v.name.decode()}"
            if name in SIGNALS and v.type == CosimVariableType.REAL.value:
                refs[name] = (info.index, v.reference)
    n = int(round(stop_time / step))
    out = {k: np.empty(n) for k in ["time"] + list(refs)}
    for k in range(n):
        if not ex.step():
            raise RuntimeError(f"libcosim: step {k + 1} failed")
        out["time"][k] = (k + 1) * step
        for name, (idx, ref) in refs.items():
            out[name][k] = obs.last_real_values(idx, [ref])[0]
    return out


def compare(a, b, window):
    """Relative difference of the weir heads of two runs: point by point
    (max over the run) and of their means over the last `window` seconds."""
    ha, hb, t = a["weir.weir_head"], b["weir.weir_head"], a["time"]
    n = min(len(ha), len(hb))
    late = t[:n] > t[n - 1] - window - 1e-9
    mean_a, mean_b = ha[:n][late].mean(), hb[:n][late].mean()
    return {"mean_a": mean_a, "mean_b": mean_b, "rel_mean": abs(mean_a - mean_b) / abs(mean_b),
            "rel_max_point": float(np.max(np.abs(ha[:n] - hb[:n]) / np.abs(hb[:n]))),
            "rel_max_point_late": float(np.max(np.abs(ha[:n][late] - hb[:n][late]) / np.abs(hb[:n][late])))}


def plot(runs, path):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return None
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(8, 6.5))
    styles = {"libcosim": "-", "fmpy": "--"}
    for master, r in runs.items():
        ls = styles.get(master, "-")
        t = r["time"]
        ax1.plot(t, r["gate.q_up"], ls, color="tab:blue", label=f"reservoir inflow Q_up/B ({master})")
        ax1.plot(t, r["gate.q_gate"], ls, color="tab:orange", label=f"gate release = q_in ({master})")
        ax1.plot(t, r["weir.weir_discharge"], ls, color="tab:green", label=f"weir discharge ({master})")
        ax2.plot(t, r["weir.weir_head"], ls, color="tab:red", label=f"weir head ({master})")
    ax1.set_ylabel("discharge per unit width (m²/s)")
    ax2.set_ylabel("weir head (m)")
    ax2.set_xlabel("time (s)")
    ax1.legend(fontsize=7, ncol=2)
    ax2.legend(fontsize=7)
    ax1.set_title("gate_weir.ssp: reservoir + PI sluice gate → weirsph (H/Δx 10)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return path


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--ssp", default=str(ROOT / "target" / "system" / "gate_weir.ssp"))
    ap.add_argument("--stop-time", type=float, default=6.0)
    ap.add_argument("--step", type=float, default=0.0625)
    ap.add_argument("--master", choices=["both", "fmpy", "libcosim"], default="both")
    ap.add_argument("--window", type=float, default=1.0, help="comparison window at the end (s)")
    ap.add_argument("--out", default="gate_weir", help="output prefix (.png and .csv)")
    args = ap.parse_args()
    if not pathlib.Path(args.ssp).is_file():
        sys.exit(f"{args.ssp} is missing: run examples/system/make_ssp.py first")
    runs = {}
    for master, fn in (("libcosim", run_libcosim), ("fmpy", run_fmpy)):
        if args.master in ("both", master):
            runs[master] = fn(args.ssp, args.stop_time, args.step)
            r = runs[master]
            print(f"{master:9s}: peak release {r['gate.q_gate'].max():.4f} m2/s, "
                  f"peak weir head {r['weir.weir_head'].max():.4f} m, "
                  f"peak weir discharge {r['weir.weir_discharge'].max():.4f} m2/s")
    if len(runs) == 2:
        c = compare(runs["fmpy"], runs["libcosim"], args.window)
        print(f"weir head, mean over the last {args.window:g} s: fmpy {c['mean_a']:.5f} m, "
              f"libcosim {c['mean_b']:.5f} m ({100 * c['rel_mean']:.3f} %); largest point difference "
              f"{100 * c['rel_max_point']:.2f} % (last {args.window:g} s: {100 * c['rel_max_point_late']:.2f} %)")
    first = next(iter(runs.values()))
    names = list(first)
    with open(args.out + ".csv", "w") as f:
        f.write("master," + ",".join(names) + "\n")
        for master, r in runs.items():
            for i in range(len(r["time"])):
                f.write(master + "," + ",".join(repr(float(r[k][i])) for k in names) + "\n")
    p = plot(runs, args.out + ".png")
    print(f"wrote {args.out}.csv" + (f" and {p}" if p else " (matplotlib not installed: no plot)"))


if __name__ == "__main__":
    main()
