#!/usr/bin/env python3
"""Builds gate.fmu, the reservoir + PI sluice gate FMU (FMI 2.0 Co-Simulation).

Compiles examples/system/gate.c with gcc against fmpy's official FMI 2.0
headers (fmpy/c-code), writes its modelDescription.xml and zips both:

    python3 examples/system/build_gate.py [--out target/fmu/gate.fmu]
"""

import argparse
import os
import pathlib
import subprocess
import sys
import tempfile
import zipfile

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parents[1]
GUID = "{5f0c7d52-3a4e-4c1b-9a57-6a8e2b0c1d14}"

# name, value reference, causality, variability, start, unit, description
REALS = [
    ("setpoint", 0, "parameter", "fixed", 1.0, "m", "Reservoir level set point of the PI law"),
    ("kp", 1, "parameter", "fixed", 0.5, "m/s", "Proportional gain: release per unit width per metre of level error"),
    ("ki", 2, "parameter", "fixed", 0.25, "m/s2", "Integral gain"),
    ("area", 3, "parameter", "fixed", 2.0, "m2", "Reservoir plan area"),
    ("width", 4, "parameter", "fixed", 1.0, "m", "Gate (and flume) width B: the reservoir loses q_gate*B"),
    ("q_base", 5, "parameter", "fixed", 0.2, "m2/s", "Release at zero level error and zero integral"),
    ("q_max", 6, "parameter", "fixed", 0.45, "m2/s", "Largest release per unit width"),
    ("head_max", 7, "parameter", "fixed", 0.3, "m", "Weir head above which the downstream override cuts the release"),
    ("k_head", 8, "parameter", "fixed", 2.0, "m/s", "Gain of the downstream override on weir_head - head_max"),
    ("level0", 9, "parameter", "fixed", 1.0, "m", "Initial reservoir level (above the flume bed)"),
    ("flood_base", 10, "parameter", "fixed", 0.2, "m3/s", "Reservoir inflow before and after the flood"),
    ("flood_peak", 11, "parameter", "fixed", 0.35, "m3/s", "Peak reservoir inflow"),
    ("flood_start", 12, "parameter", "fixed", 0.5, "s", "Start of the flood wave"),
    ("flood_duration", 13, "parameter", "fixed", 3.0, "s", "Duration of the flood wave"),
    ("flood_shape", 14, "parameter", "fixed", 2.0, "1", "Exponent m of Q_base + (Q_peak - Q_base) sin(pi tau)^m"),
    ("cd_a", 15, "parameter", "fixed", 0.15, "m", "Gate discharge coefficient times opening: orifice capacity cd_a sqrt(2 g dH)"),
    ("weir_head", 20, "input", "continuous", 0.0, "m", "weirsph weir_head (downstream override)"),
    ("upstream_level", 21, "input", "continuous", 0.0, "m", "weirsph upstream_level (tailwater of the gate)"),
    ("q_gate", 30, "output", "continuous", None, "m2/s", "Gate release per unit width, held over the next step: weirsph q_in"),
    ("reservoir_level", 31, "output", "continuous", None, "m", "Reservoir level"),
    ("q_up", 32, "output", "continuous", None, "m3/s", "Flood inflow into the reservoir"),
    ("reservoir_volume", 33, "output", "continuous", None, "m3", "Reservoir volume"),
    ("integral", 34, "output", "continuous", None, "m.s", "Integral of the level error"),
]
# unit name -> (m, s) exponents of its base unit
UNITS = {"m": (1, 0), "m/s": (1, -1), "m/s2": (1, -2), "m2": (2, 0), "m2/s": (2, -1), "m3": (3, 0),
         "m3/s": (3, -1), "s": (0, 1), "1": (0, 0), "m.s": (1, 1)}
INTEGERS = [("substeps", 40, "parameter", "fixed", 20, None, "Explicit substeps per communication step")]


def model_description():
    out = ['<?xml version="1.0" encoding="UTF-8"?>',
           f'<fmiModelDescription fmiVersion="2.0" modelName="gate" guid="{GUID}"',
           '  description="Reservoir with a PI-controlled sluice gate (weirsph examples/system)"',
           '  generationTool="weirsph examples/system/build_gate.py" variableNamingConvention="flat"',
           '  numberOfEventIndicators="0">',
           '  <CoSimulation modelIdentifier="gate" canHandleVariableCommunicationStepSize="true"',
           '    canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true"',
           '    canGetAndSetFMUstate="false" canSerializeFMUstate="false"/>',
           '  <UnitDefinitions>']
    for name, (m, sec) in UNITS.items():
        base = "".join(f' {k}="{v}"' for k, v in (("m", m), ("s", sec)) if v)
        out.append(f'    <Unit name="{name}"><BaseUnit{base}/></Unit>')
    out += ['  </UnitDefinitions>',
           '  <DefaultExperiment startTime="0.0" stopTime="5.0" stepSize="0.0625"/>',
           '  <ModelVariables>']
    outputs = []
    index = 0
    for kind, rows in (("Real", REALS), ("Integer", INTEGERS)):
        for name, vr, caus, var, start, unit, desc in rows:
            index += 1
            if caus == "output":
                outputs.append(index)
            attrs = f' start="{start!r}"' if start is not None else ""
            if unit:
                attrs += f' unit="{unit}"' if kind == "Real" else ""
            initial = ' initial="calculated"' if caus == "output" else ""
            out.append(f'    <ScalarVariable name="{name}" valueReference="{vr}" causality="{caus}" '
                       f'variability="{var}"{initial} description="{desc}">')
            out.append(f'      <{kind}{attrs}/>')
            out.append('    </ScalarVariable>')
    out.append('  </ModelVariables>')
    out.append('  <ModelStructure>')
    out.append('    <Outputs>')
    out += [f'      <Unknown index="{i}"/>' for i in outputs]
    out.append('    </Outputs>')
    out.append('    <InitialUnknowns>')
    out += [f'      <Unknown index="{i}"/>' for i in outputs]
    out.append('    </InitialUnknowns>')
    out.append('  </ModelStructure>')
    out.append('</fmiModelDescription>')
    return "\n".join(out) + "\n"


def headers():
    import fmpy
    return os.path.join(os.path.dirname(fmpy.__file__), "c-code")


def build(out):
    out = pathlib.Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        so = pathlib.Path(tmp) / "gate.so"
        subprocess.run(["gcc", "-std=c99", "-D_DEFAULT_SOURCE", "-O2", "-Wall", "-Wextra", "-Werror", "-fPIC",
                        "-shared", "-I", headers(), str(HERE / "gate.c"), "-o", str(so), "-lm"], check=True)
        tmp_out = out.with_suffix(".fmu.tmp")
        with zipfile.ZipFile(tmp_out, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr("modelDescription.xml", model_description())
            z.write(so, "binaries/linux64/gate.so")
            z.write(HERE / "gate.c", "sources/gate.c")
        os.replace(tmp_out, out)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=str(ROOT / "target" / "fmu" / "gate.fmu"))
    args = ap.parse_args()
    print(build(args.out))


if __name__ == "__main__":
    sys.exit(main())
