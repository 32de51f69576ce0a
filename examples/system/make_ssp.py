#!/usr/bin/env python3
"""Writes gate_weir.ssp (SSP 1.0) from the built FMUs.

    python3 examples/system/build_gate.py            # target/fmu/gate.fmu
    python3 examples/system/make_ssp.py [--weirsph target/fmu/weirsph.fmu]
        [--gate target/fmu/gate.fmu] [--out target/system/gate_weir.ssp]
        [--stop-time 6] [--step 0.0625] [--set weir.h_over_dx=10 --set gate.kp=1.0 ...]

The package holds SystemStructure.ssd, resources/gate.fmu, resources/weirsph.fmu
and one parameter set (.ssv) per component, resources/gate.ssv and
resources/weir.ssv, bound to its component by ssd:ParameterBinding source=.
Parameter names in a set are the component's variable names (SSP 1.0's rule
for a binding without prefix; libcosim reads them so, and
gate_weir.fmpy_parameter_set() prefixes them with the component name for fmpy).
The DefaultExperiment carries the communication step as an OSP annotation
(libcosim's fixed-step algorithm); fmpy takes the step as an argument.
"""

import argparse
import pathlib
import sys
import zipfile
from xml.sax.saxutils import quoteattr

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parents[1]

NS = ('xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" '
      'xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" '
      'xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" '
      'xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations"')

# component -> (FMU resource, [(connector, kind)])
COMPONENTS = {
    "gate": ("resources/gate.fmu", [
        ("weir_head", "input"), ("upstream_level", "input"),
        ("q_gate", "output"), ("reservoir_level", "output"), ("q_up", "output")]),
    "weir": ("resources/weirsph.fmu", [
        ("q_in", "input"),
        ("weir_head", "output"), ("weir_discharge", "output"), ("upstream_level", "output"),
        ("plate_force", "output")]),
}
CONNECTIONS = [
    ("gate", "q_gate", "weir", "q_in"),
    ("weir", "weir_head", "gate", "weir_head"),
    ("weir", "upstream_level", "gate", "upstream_level"),
]

# The parameter sets: (value, SSV type). The gate's set point, gains, reservoir
# area and flood; weirsph's resolution (coarse: H/dx 10), one thread, and its
# inflow: q_in's start (the steady state it starts in) and a fixed inflow
# depth h_in deep enough for the largest release (the FMU refuses a q_in whose
# weir-law level is more than dx above h_in).
PARAMETERS = {
    "gate": {
        "setpoint": (1.0, "Real"), "kp": (1.0, "Real"), "ki": (0.5, "Real"), "area": (1.0, "Real"),
        "width": (1.0, "Real"), "q_base": (0.2, "Real"), "q_max": (0.45, "Real"),
        "head_max": (0.3, "Real"), "k_head": (2.0, "Real"), "level0": (1.0, "Real"),
        "flood_base": (0.2, "Real"), "flood_peak": (0.35, "Real"), "flood_start": (0.5, "Real"),
        "flood_duration": (3.0, "Real"), "flood_shape": (2.0, "Real"), "cd_a": (0.15, "Real"),
        "substeps": (20, "Integer"),
    },
    "weir": {
        "h_over_dx": (10.0, "Real"), "threads": (1, "Integer"), "q_in": (0.2, "Real"), "h_in": (0.62, "Real"),
    },
}


def ssv(name, params):
    lines = ['<?xml version="1.0" encoding="UTF-8"?>',
             f'<ssv:ParameterSet {NS} version="1.0" name={quoteattr(name)}>',
             '  <ssv:Parameters>']
    for pname, (value, typ) in params.items():
        v = repr(float(value)) if typ == "Real" else str(int(value))
        lines.append(f'    <ssv:Parameter name={quoteattr(pname)}><ssv:{typ} value="{v}"/></ssv:Parameter>')
    lines += ['  </ssv:Parameters>', '</ssv:ParameterSet>']
    return "\n".join(lines) + "\n"


def ssd(stop_time, step):
    lines = ['<?xml version="1.0" encoding="UTF-8"?>',
             f'<ssd:SystemStructureDescription {NS} name="gate_weir" version="1.0">',
             '  <ssd:System name="gate_weir" description="Reservoir with a PI-controlled sluice gate '
             'releasing into the weirsph flume">',
             '    <ssd:Elements>']
    for comp, (source, connectors) in COMPONENTS.items():
        lines.append(f'      <ssd:Component name="{comp}" source="{source}" '
                     'type="application/x-fmu-sharedlibrary">')
        lines.append('        <ssd:Connectors>')
        for cname, kind in connectors:
            lines.append(f'          <ssd:Connector name="{cname}" kind="{kind}"><ssc:Real/></ssd:Connector>')
        lines.append('        </ssd:Connectors>')
        lines.append('        <ssd:ParameterBindings>')
        lines.append(f'          <ssd:ParameterBinding source="resources/{comp}.ssv"/>')
        lines.append('        </ssd:ParameterBindings>')
        lines.append('      </ssd:Component>')
    lines.append('    </ssd:Elements>')
    lines.append('    <ssd:Connections>')
    for a, ac, b, bc in CONNECTIONS:
        lines.append(f'      <ssd:Connection startElement="{a}" startConnector="{ac}" '
                     f'endElement="{b}" endConnector="{bc}"/>')
    lines += ['    </ssd:Connections>',
              '  </ssd:System>',
              f'  <ssd:DefaultExperiment startTime="0.0" stopTime="{float(stop_time)!r}">',
              '    <ssd:Annotations>',
              '      <ssc:Annotation type="com.opensimulationplatform">',
              f'        <osp:Algorithm><osp:FixedStepAlgorithm baseStepSize="{float(step)!r}"/></osp:Algorithm>',
              '      </ssc:Annotation>',
              '    </ssd:Annotations>',
              '  </ssd:DefaultExperiment>',
              '</ssd:SystemStructureDescription>']
    return "\n".join(lines) + "\n"


def parse_set(items):
    """--set comp.name=value overrides."""
    out = {}
    for item in items or []:
        key, _, value = item.partition("=")
        comp, _, name = key.partition(".")
        if comp not in PARAMETERS or not name or not value:
            raise SystemExit(f"--set {item}: expected gate.NAME=VALUE or weir.NAME=VALUE")
        out[(comp, name)] = value
    return out


def make_ssp(out, weirsph_fmu, gate_fmu, stop_time=6.0, step=0.0625, overrides=None):
    params = {c: dict(p) for c, p in PARAMETERS.items()}
    for (comp, name), value in (overrides or {}).items():
        typ = params[comp].get(name, (None, "Real"))[1]
        params[comp][name] = (float(value) if typ == "Real" else int(value), typ)
    out = pathlib.Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("SystemStructure.ssd", ssd(stop_time, step))
        z.write(gate_fmu, "resources/gate.fmu")
        z.write(weirsph_fmu, "resources/weirsph.fmu")
        for comp, p in params.items():
            z.writestr(f"resources/{comp}.ssv", ssv(comp, p))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--weirsph", default=str(ROOT / "target" / "fmu" / "weirsph.fmu"))
    ap.add_argument("--gate", default=str(ROOT / "target" / "fmu" / "gate.fmu"))
    ap.add_argument("--out", default=str(ROOT / "target" / "system" / "gate_weir.ssp"))
    ap.add_argument("--stop-time", type=float, default=6.0)
    ap.add_argument("--step", type=float, default=0.0625, help="communication step (s); 1/16 s, a binary fraction: see README")
    ap.add_argument("--set", action="append", metavar="COMP.NAME=VALUE", help="override a parameter")
    args = ap.parse_args()
    for f in (args.weirsph, args.gate):
        if not pathlib.Path(f).is_file():
            sys.exit(f"{f} is missing: run fmu/build.sh and examples/system/build_gate.py first")
    print(make_ssp(args.out, args.weirsph, args.gate, args.stop_time, args.step, parse_set(args.set)))


if __name__ == "__main__":
    main()
