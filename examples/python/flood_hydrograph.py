#!/usr/bin/env python3
"""A flood hydrograph through the weirsph FMU with fmpy's simulate_fmu.

The inflow q_in(t) rises from the design discharge to a peak and recedes;
the weir head and the discharges are plotted (matplotlib) or, without
matplotlib, written as CSV. Needs a scene with an inflow boundary (the
default `weir`); coarse resolution and a short horizon keep it fast.

    fmu/build.sh
    python3 examples/python/flood_hydrograph.py [--fmu target/fmu/weirsph.fmu]
        [--stop-time 4] [--h-over-dx 10] [--peak 0.30] [--h-in 0.6] [--scene weir] [--out PREFIX]
"""

import argparse
import pathlib
import sys

import numpy as np
from fmpy import simulate_fmu

ROOT = pathlib.Path(__file__).resolve().parents[2]
OUTPUTS = ["q_in", "weir_head", "weir_discharge", "upstream_level", "outflow_discharge",
           "fluid_particles", "has_inflow"]


def hydrograph(stop, base, peak, h_in):
    """Triangular flood: base until 10 %, peak at 40 %, back to base at 80 % of the horizon."""
    t = np.array([0.0, 0.1, 0.4, 0.8, 1.0]) * stop
    q = np.array([base, base, peak, base, base])
    h = np.full_like(t, h_in)
    return np.array(list(zip(t, q, h)),
                    dtype=[("time", np.float64), ("q_in", np.float64), ("h_in", np.float64)])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--fmu", default=str(ROOT / "target" / "fmu" / "weirsph.fmu"))
    ap.add_argument("--stop-time", type=float, default=4.0)
    ap.add_argument("--step", type=float, default=0.02)
    ap.add_argument("--h-over-dx", type=float, default=10.0)
    ap.add_argument("--base", type=float, default=0.203, help="design discharge (m2/s)")
    ap.add_argument("--peak", type=float, default=0.30, help="peak discharge (m2/s)")
    ap.add_argument("--h-in", type=float, default=0.6,
                    help="inflow depth (m): at most one particle spacing below the reservoir level that the "
                         "weir law (12) gives for the peak (0.585 m for 0.30 m2/s over the 0.3 m weir), "
                         "else the FMU refuses the step (the reservoir would spill back over the inflow)")
    ap.add_argument("--scene", default=None, help="scene parameter (default: the FMU's)")
    ap.add_argument("--out", default="flood_hydrograph", help="output prefix (.png or .csv)")
    args = ap.parse_args()

    start = {"h_over_dx": args.h_over_dx}
    if args.scene:
        start["scene"] = args.scene
    res = simulate_fmu(args.fmu, stop_time=args.stop_time, step_size=args.step,
                       output_interval=args.step, input=hydrograph(args.stop_time, args.base, args.peak, args.h_in),
                       start_values=start, output=OUTPUTS)
    if not res["has_inflow"][-1]:
        sys.exit("the scene has no inflow boundary: q_in has no effect (use --scene weir)")
    t, head = res["time"], res["weir_head"]
    i = int(np.argmax(head))
    print(f"peak inflow {args.peak:.3f} m2/s at t = {0.4 * args.stop_time:.2f} s; "
          f"peak head {head[i]:.4f} m at t = {t[i]:.2f} s; "
          f"peak weir discharge {res['weir_discharge'].max():.4f} m2/s")

    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        path = pathlib.Path(args.out + ".csv")
        with path.open("w") as f:
            f.write(",".join(["time"] + OUTPUTS) + "\n")
            for row in res:
                f.write(",".join(repr(float(x)) for x in row) + "\n")
        print(f"matplotlib not available: wrote {path}")
        return
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
    ax1.plot(t, res["q_in"], label="q_in (inflow)")
    ax1.plot(t, res["weir_discharge"], label="weir discharge")
    ax1.plot(t, res["outflow_discharge"], label="outflow discharge")
    ax1.set_ylabel("discharge (m²/s)")
    ax1.legend()
    ax2.plot(t, head, color="C3")
    ax2.set_ylabel("weir head (m)")
    ax2.set_xlabel("time (s)")
    fig.suptitle(f"weirsph FMU: flood hydrograph (H/dx = {args.h_over_dx:g})")
    path = pathlib.Path(args.out + ".png")
    fig.savefig(path, dpi=120)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
