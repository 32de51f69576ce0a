#!/usr/bin/env python3
"""The weirsph C API from Python via ctypes (no FMU needed).

    cargo build --release
    python3 examples/python/ctypes_example.py [--lib target/release/libweirsph.so] [--scene weir]
"""

import argparse
import ctypes as C
import math
import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[2]


class Outputs(C.Structure):
    """WeirsphOutputs of include/weirsph.h."""
    _fields_ = [("t", C.c_double), ("weir_head", C.c_double), ("weir_discharge", C.c_double),
                ("upstream_level", C.c_double), ("outflow_discharge", C.c_double),
                ("fluid_particles", C.c_uint64), ("probe_count", C.c_uint64)]


def load(path):
    lib = C.CDLL(str(path))
    sim_p = C.c_void_p
    sig = {
        "weirsph_version": ([], C.c_char_p),
        "weirsph_status_name": ([C.c_int], C.c_char_p),
        "weirsph_create": ([C.c_char_p, C.c_double, C.POINTER(sim_p), C.c_char_p, C.c_size_t], C.c_int),
        "weirsph_create_from_state": ([C.c_char_p, C.c_size_t, C.POINTER(sim_p), C.c_char_p, C.c_size_t], C.c_int),
        "weirsph_free": ([sim_p], None),
        "weirsph_last_error": ([sim_p], C.c_char_p),
        "weirsph_set_threads": ([sim_p, C.c_uint32], C.c_int),
        "weirsph_set_inflow": ([sim_p, C.c_double, C.c_double], C.c_int),
        "weirsph_advance_to": ([sim_p, C.c_double], C.c_int),
        "weirsph_outputs": ([sim_p, C.POINTER(Outputs)], C.c_int),
        "weirsph_probe_pressure": ([sim_p, C.c_size_t, C.POINTER(C.c_double)], C.c_int),
        "weirsph_state_size": ([sim_p, C.POINTER(C.c_size_t)], C.c_int),
        "weirsph_save_state": ([sim_p, C.c_char_p, C.c_size_t, C.POINTER(C.c_size_t)], C.c_int),
        "weirsph_restore_state": ([sim_p, C.c_char_p, C.c_size_t], C.c_int),
    }
    for name, (args, res) in sig.items():
        f = getattr(lib, name)
        f.argtypes, f.restype = args, res
    return lib


class WeirsphError(RuntimeError):
    pass


class Simulation:
    """A thin Pythonic wrapper around one WeirsphSim handle."""

    def __init__(self, lib, scene="weir", h_over_dx=10.0, state=None):
        self.lib, self.sim = lib, C.c_void_p()
        err = C.create_string_buffer(512)
        if state is None:
            s = lib.weirsph_create(scene.encode(), h_over_dx, C.byref(self.sim), err, len(err))
        else:
            s = lib.weirsph_create_from_state(state, len(state), C.byref(self.sim), err, len(err))
        if s != 0:
            raise WeirsphError(f"{lib.weirsph_status_name(s).decode()}: {err.value.decode()}")

    def _check(self, status):
        if status != 0:
            name = self.lib.weirsph_status_name(status).decode()
            raise WeirsphError(f"{name}: {self.lib.weirsph_last_error(self.sim).decode()}")

    def set_threads(self, n):
        self._check(self.lib.weirsph_set_threads(self.sim, n))

    def set_inflow(self, q, h_in):
        self._check(self.lib.weirsph_set_inflow(self.sim, q, h_in))

    def advance_to(self, t):
        self._check(self.lib.weirsph_advance_to(self.sim, t))

    def outputs(self):
        o = Outputs()
        self._check(self.lib.weirsph_outputs(self.sim, C.byref(o)))
        probes = []
        for i in range(o.probe_count):
            p = C.c_double()
            self._check(self.lib.weirsph_probe_pressure(self.sim, i, C.byref(p)))
            probes.append(p.value)
        return {name: getattr(o, name) for name, _ in Outputs._fields_} | {"probes": probes}

    def save_state(self):
        size = C.c_size_t()
        self._check(self.lib.weirsph_state_size(self.sim, C.byref(size)))
        buf = C.create_string_buffer(size.value)
        written = C.c_size_t()
        self._check(self.lib.weirsph_save_state(self.sim, buf, size.value, C.byref(written)))
        return buf.raw[:written.value]

    def restore_state(self, data):
        self._check(self.lib.weirsph_restore_state(self.sim, data, len(data)))

    def close(self):
        if self.sim:
            self.lib.weirsph_free(self.sim)
            self.sim = C.c_void_p()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--lib", default=ROOT / "target" / "release" / "libweirsph.so")
    ap.add_argument("--scene", default="weir")
    ap.add_argument("--h-over-dx", type=float, default=10.0)
    args = ap.parse_args()
    lib = load(args.lib)
    print("weirsph", lib.weirsph_version().decode())

    with Simulation(lib, args.scene, args.h_over_dx) as sim:
        sim.set_threads(2)
        try:
            sim.set_inflow(0.22, 0.52)
        except WeirsphError as e:
            print("no inflow:", e)
        for k in range(1, 5):
            sim.advance_to(0.05 * k)
            o = sim.outputs()
            print(f"t = {o['t']:.2f} s  head = {o['weir_head']:.4f} m  "
                  f"q_weir = {o['weir_discharge']:.4f} m2/s  particles = {o['fluid_particles']}")
        state = sim.save_state()
        sim.advance_to(0.3)
        first = sim.outputs()
        sim.restore_state(state)
        sim.advance_to(0.3)
        assert sim.outputs() == first, "rollback must reproduce the run"
        with Simulation(lib, state=state) as copy:
            copy.advance_to(0.3)
            assert copy.outputs() == first
        print(f"state of {len(state)} bytes: rollback and copy reproduce t = 0.3 s bit-exactly")
        try:
            sim.set_inflow(math.nan, 0.5)
        except WeirsphError as e:
            print("rejected as expected:", e)
    try:
        Simulation(lib, "no-such-scene")
    except WeirsphError as e:
        print("rejected as expected:", e)


if __name__ == "__main__":
    main()
