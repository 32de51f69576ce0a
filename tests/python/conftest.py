"""Shared fixtures and helpers of the FMU tests (pytest + fmpy)."""

import os
import pathlib
from ctypes import byref

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
from fmpy.logging import addLoggerProxy

ROOT = pathlib.Path(__file__).resolve().parents[2]
FMU_PATH = pathlib.Path(os.environ.get("WEIRSPH_FMU", ROOT / "target" / "fmu" / "weirsph.fmu"))

# Coarse resolution: every test runs in seconds.
H_OVER_DX = 10.0
STEP = 0.02


@pytest.fixture(scope="session")
def fmu_path():
    if not FMU_PATH.is_file():
        pytest.fail(f"{FMU_PATH} is missing: build it with fmu/build.sh")
    return str(FMU_PATH)


@pytest.fixture(scope="session")
def md(fmu_path):
    return read_model_description(fmu_path)


@pytest.fixture(scope="session")
def unzipdir(fmu_path, tmp_path_factory):
    return extract(fmu_path, unzipdir=str(tmp_path_factory.mktemp("weirsph_fmu")))


@pytest.fixture(scope="session")
def has_inflow(md, unzipdir):
    """Whether the FMU's default scene has an inflow boundary (the
    calculated parameter `has_inflow`, known after initialization)."""
    inst = Instance(md, unzipdir, "probe_inflow")
    value = inst.get("has_inflow")
    inst.free()
    return value


class Instance:
    """An FMU2Slave with a log-capturing logger and name-based access."""

    def __init__(self, md, unzipdir, name="weirsph", params=None, init=True,
                 start_time=0.0, logging_on=True, guid=None):
        self.md = md
        self.vars = {v.name: v for v in md.modelVariables}
        self.messages = []  # (status, category, message)
        self.fmu = FMU2Slave(guid=guid or md.guid, unzipDirectory=unzipdir,
                             modelIdentifier=md.coSimulation.modelIdentifier,
                             instanceName=name)
        self.callbacks = fmi2CallbackFunctions()
        self._logger = fmi2CallbackLoggerTYPE(self._log)  # keep a reference
        self.callbacks.logger = self._logger
        # fmpy's native proxy formats the variadic message; it needs the
        # componentEnvironment passed back by the FMU.
        addLoggerProxy(byref(self.callbacks))
        self.fmu.instantiate(callbacks=self.callbacks, loggingOn=logging_on)
        self.time = start_time
        if init:
            self.init(params)

    def _log(self, env, instance_name, status, category, message):
        self.messages.append((status, category.decode(), message.decode()))

    def log_text(self):
        return "\n".join(m for _, _, m in self.messages)

    def init(self, params=None):
        values = {"h_over_dx": H_OVER_DX}
        values.update(params or {})
        self.fmu.setupExperiment(startTime=self.time)
        self.set(**values)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def set(self, **values):
        for name, value in values.items():
            v = self.vars[name]
            setter = {"Real": self.fmu.setReal, "Integer": self.fmu.setInteger,
                      "Boolean": self.fmu.setBoolean, "String": self.fmu.setString}[v.type]
            setter([v.valueReference], [value])

    def get(self, name):
        v = self.vars[name]
        getter = {"Real": self.fmu.getReal, "Integer": self.fmu.getInteger,
                  "Boolean": self.fmu.getBoolean, "String": self.fmu.getString}[v.type]
        return getter([v.valueReference])[0]

    def outputs(self):
        """All outputs, in model-description order."""
        return tuple(self.get(v.name) for v in self.md.modelVariables if v.causality == "output")

    def step(self, h=STEP):
        self.fmu.doStep(currentCommunicationPoint=self.time, communicationStepSize=h)
        self.time += h

    def free(self):
        self.fmu.freeInstance()
