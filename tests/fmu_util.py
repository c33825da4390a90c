"""A minimal fmpy driver for tests that exercise one FMU directly (no master)."""
from __future__ import annotations

import shutil

from fmpy import extract, read_model_description
from fmpy.fmi2 import (FMU2Slave, calloc, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, free)


def _print_log(component, instance, status, category, message):
    text = message.decode(errors="replace") if isinstance(message, bytes) else str(message)
    print(f"[FMU log, status {status}] {text}", flush=True)


# Module-level callbacks (alive for the whole process) WITHOUT fmpy's logger proxy, whose
# single C-global logger dangles when whoever registered it last is collected.
CALLBACKS = fmi2CallbackFunctions()
CALLBACKS.logger = fmi2CallbackLoggerTYPE(_print_log)
CALLBACKS.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
CALLBACKS.freeMemory = fmi2CallbackFreeMemoryTYPE(free)


class Instance:
    def __init__(self, path, name="instance", params: dict | None = None):
        self.md = read_model_description(str(path))
        self.dir = extract(str(path))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate(loggingOn=True, callbacks=CALLBACKS)  # prints the FMU log
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        if params:
            self.set(params)
        self.fmu.exitInitializationMode()

    def vr(self, name):
        return self.vars[name].valueReference

    def set(self, values: dict):
        for name, value in values.items():
            t = self.vars[name].type
            if t == "Real":
                self.fmu.setReal([self.vr(name)], [float(value)])
            elif t == "Integer":
                self.fmu.setInteger([self.vr(name)], [int(value)])
            elif t == "Boolean":
                self.fmu.setBoolean([self.vr(name)], [bool(value)])
            else:
                self.fmu.setString([self.vr(name)], [str(value)])

    def get(self, names):
        return self.fmu.getReal([self.vr(n) for n in names])

    def get1(self, name):
        return self.get([name])[0]

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def coefficient_names(base, n_harm=16):
    return ([f"{base}.mean"] + [f"{base}.cos_{n}" for n in range(1, n_harm + 1)]
            + [f"{base}.sin_{n}" for n in range(1, n_harm + 1)])
