#!/usr/bin/env python3
"""How the communication step and the resolution move the coupled answer:
gate_weir.ssp under libcosim at each (H/dx, step), against the finest.

    python3 examples/system/step_study.py [--steps 0.03125,0.0625,0.125] [--h-over-dx 10,20]
        [--stop-time 6]

Prints, per run: peak weir head, mean weir head over the last second, peak
gate release, and their differences from the finest run, and wall time.
"""

import argparse
import pathlib
import tempfile
import time

import gate_weir
import make_ssp

ROOT = pathlib.Path(__file__).resolve().parents[2]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", default="0.03125,0.0625,0.125")
    ap.add_argument("--h-over-dx", default="10,20")
    ap.add_argument("--stop-time", type=float, default=6.0)
    ap.add_argument("--weirsph", default=str(ROOT / "target" / "fmu" / "weirsph.fmu"))
    ap.add_argument("--gate", default=str(ROOT / "target" / "fmu" / "gate.fmu"))
    args = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for hdx in [float(x) for x in args.h_over_dx.split(",")]:
            for step in [float(x) for x in args.steps.split(",")]:
                ssp = make_ssp.make_ssp(pathlib.Path(tmp) / f"s_{hdx}_{step}.ssp", args.weirsph, args.gate,
                                        args.stop_time, step, {("weir", "h_over_dx"): hdx})
                t0 = time.perf_counter()
                r = gate_weir.run_libcosim(ssp, args.stop_time, step)
                wall = time.perf_counter() - t0
                late = r["time"] > args.stop_time - 1.0 - 1e-9
                rows.append((hdx, step, r["weir.weir_head"].max(), r["weir.weir_head"][late].mean(),
                             r["gate.q_gate"].max(), wall))
    ref = min(rows, key=lambda x: (-x[0], x[1]))
    print("| H/Δx | step (s) | peak head (m) | mean head, last 1 s (m) | peak release (m²/s) | wall (s) |")
    print("|---|---|---|---|---|---|")
    for hdx, step, peak, mean, rel, wall in rows:
        print(f"| {hdx:g} | {step:g} | {peak:.4f} ({100 * (peak / ref[2] - 1):+.1f} %) | "
              f"{mean:.4f} ({100 * (mean / ref[3] - 1):+.1f} %) | {rel:.4f} ({100 * (rel / ref[4] - 1):+.1f} %) | "
              f"{wall:.1f} |")
    print(f"(differences against H/Δx {ref[0]:g}, step {ref[1]:g} s)")


if __name__ == "__main__":
    main()
