#!/usr/bin/env python3
"""A PI controller on the inflow holding a target weir head, with fmpy's FMU2Slave.

Each communication step the controller reads `weir_head`, sets `q_in` and
steps the FMU. It first runs open loop at the design discharge to measure
the natural head, then raises the set point by --rise. Prints the loop and
plots it (matplotlib) or writes CSV. Needs a scene with an inflow boundary
(the default `weir`).

    fmu/build.sh
    python3 examples/python/gate_controller.py [--fmu target/fmu/weirsph.fmu]
        [--stop-time 7] [--h-over-dx 10] [--rise 0.02] [--kp 1.0] [--ki 1.5] [--out PREFIX]
"""

import argparse
import pathlib
import sys

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

ROOT = pathlib.Path(__file__).resolve().parents[2]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--fmu", default=str(ROOT / "target" / "fmu" / "weirsph.fmu"))
    ap.add_argument("--stop-time", type=float, default=7.0)
    ap.add_argument("--step", type=float, default=0.05)
    ap.add_argument("--open-loop", type=float, default=1.0, help="open-loop time (s)")
    ap.add_argument("--h-over-dx", type=float, default=10.0)
    ap.add_argument("--q0", type=float, default=0.203, help="design discharge (m2/s)")
    ap.add_argument("--rise", type=float, default=0.02, help="set point above the natural head (m)")
    ap.add_argument("--kp", type=float, default=1.0, help="proportional gain (m/s)")
    ap.add_argument("--ki", type=float, default=1.5, help="integral gain (1/s)")
    ap.add_argument("--q-max", type=float, default=0.6)
    ap.add_argument("--out", default="gate_controller", help="output prefix (.png or .csv)")
    args = ap.parse_args()

    md = read_model_description(args.fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipdir = extract(args.fmu)
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="gate")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.setReal([vr["h_over_dx"]], [args.h_over_dx])
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    if not fmu.getBoolean([vr["has_inflow"]])[0]:
        sys.exit("the scene has no inflow boundary: the controller cannot act")

    t, q, integral, target = 0.0, args.q0, 0.0, None
    rows = []  # (t, head, target, q_in)
    print("    t (s)   head (m)  target (m)  q_in (m2/s)")
    while t < args.stop_time - 1e-9:
        head = fmu.getReal([vr["weir_head"]])[0]
        if t >= args.open_loop - 1e-9:
            if target is None:
                natural = [h for (s, h, _, _) in rows if s >= args.open_loop - 0.4]
                target = sum(natural) / len(natural) + args.rise
            e = target - head
            u = args.q0 + args.kp * e + args.ki * integral
            q = min(max(u, 0.0), args.q_max)
            if q == u:  # anti-windup
                integral += e * args.step
        fmu.setReal([vr["q_in"]], [q])
        rows.append((t, head, target, q))
        if len(rows) % max(1, round(0.25 / args.step)) == 1:
            print(f"{t:9.2f} {head:10.4f} {target if target else float('nan'):11.4f} {q:12.4f}")
        fmu.doStep(currentCommunicationPoint=t, communicationStepSize=args.step)
        t += args.step
    fmu.terminate()
    fmu.freeInstance()

    late = [h for (s, h, _, _) in rows if s >= args.stop_time - 1.5]
    print(f"set point {target:.4f} m; mean head over the last 1.5 s {sum(late) / len(late):.4f} m")
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        path = pathlib.Path(args.out + ".csv")
        with path.open("w") as f:
            f.write("time,weir_head,target,q_in\n")
            for s, h, tg, qq in rows:
                f.write(f"{s!r},{h!r},{'' if tg is None else repr(tg)},{qq!r}\n")
        print(f"matplotlib not available: wrote {path}")
        return
    ts = [r[0] for r in rows]
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
    ax1.plot(ts, [r[1] for r in rows], label="weir head")
    ax1.plot(ts, [r[2] if r[2] is not None else float("nan") for r in rows], "--", label="set point")
    ax1.set_ylabel("head (m)")
    ax1.legend()
    ax2.plot(ts, [r[3] for r in rows], color="C2")
    ax2.set_ylabel("q_in (m²/s)")
    ax2.set_xlabel("time (s)")
    fig.suptitle(f"weirsph FMU: PI inflow control (kp = {args.kp}, ki = {args.ki})")
    path = pathlib.Path(args.out + ".png")
    fig.savefig(path, dpi=120)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
