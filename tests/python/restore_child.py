"""Child process of test_serialize_restore_in_a_fresh_process: restores a
serialized FMU state into a new instance and continues stepping.

usage: restore_child.py UNZIPDIR STATE_FILE STEPS STEP
prints the outputs after each step as JSON (floats as hex strings)."""

import json
import pathlib
import sys

from fmpy import read_model_description

from conftest import Instance


def main():
    unzipdir, state_file, steps, h = sys.argv[1], sys.argv[2], int(sys.argv[3]), float(sys.argv[4])
    md = read_model_description(unzipdir)
    inst = Instance(md, unzipdir, "restored")
    state = inst.fmu.deSerializeFMUstate(pathlib.Path(state_file).read_bytes())
    inst.fmu.setFMUstate(state)
    inst.fmu.freeFMUstate(state)
    inst.time = inst.fmu.getRealStatus(2)  # fmi2LastSuccessfulTime
    rows = []
    for _ in range(steps):
        inst.step(h)
        rows.append([x.hex() if isinstance(x, float) else x for x in inst.outputs()])
    inst.free()
    print(json.dumps(rows))


if __name__ == "__main__":
    main()
