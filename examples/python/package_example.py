#!/usr/bin/env python3
"""weirsph from Python through the package (no FMU, no library path).

    bash python/build_wheel.sh                  # -> target/wheel/weirsph-*.whl
    pip install target/wheel/weirsph-*.whl
    python3 examples/python/package_example.py [--scene weir] [--h-over-dx 10]

Runs a coarse weir, raises the inflow, reads the outputs and the fluid
particles (numpy), rolls back to a saved state, copies the simulation into a
second one from the state bytes, and shows the errors the library raises.
"""

import argparse
import math

import numpy as np

import weirsph


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scene", default="weir", help="built-in name, TOML file or TOML text")
    ap.add_argument("--h-over-dx", type=float, default=10.0, help="resolution H/dx (10: coarse)")
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args()
    print("weirsph", weirsph.__version__, "from", weirsph.library_path())

    with weirsph.Simulation(args.scene, h_over_dx=args.h_over_dx, threads=args.threads) as sim:
        try:
            sim.set_inflow(0.22, 0.53)
        except weirsph.InvalidArgument as e:  # e.g. the tank has no inflow
            print("no inflow:", e.message)
        for k in range(1, 5):
            sim.advance_to(0.05 * k)
            o = sim.outputs()
            print(f"t = {o.t:.2f} s  head = {o.head:.4f} m  q_weir = {o.discharge:.4f} m2/s  "
                  f"fluid volume = {o.volumes.fluid:.4f} m2  particles = {o.fluid_particles}")

        p = sim.particles()  # numpy copies: x, z, u, w, p of the fluid particles
        deepest = np.argmin(p.z)
        print(f"{len(p)} fluid particles: top z = {p.z.max():.3f} m, fastest "
              f"{np.hypot(p.u, p.w).max():.3f} m/s, p = {p.p[deepest]:.0f} Pa at the deepest")

        state = sim.save_state()
        sim.advance_to(0.3)
        first = sim.outputs()
        sim.restore_state(state)
        sim.advance_to(0.3)
        assert sim.outputs() == first, "rollback must reproduce the run"
        with weirsph.Simulation.from_state(state) as copy:
            copy.advance_to(0.3)
            assert copy.outputs() == first
        print(f"state of {len(state)} bytes: rollback and copy reproduce t = 0.3 s bit-exactly")

        try:
            sim.set_inflow(math.nan, 0.5)
        except weirsph.InvalidArgument as e:
            print("rejected as expected:", e)
    try:
        weirsph.Simulation("no-such-scene")
    except weirsph.SceneError as e:
        print("rejected as expected:", e)
    print("FMU in the package:", weirsph.fmu_path())


if __name__ == "__main__":
    main()
