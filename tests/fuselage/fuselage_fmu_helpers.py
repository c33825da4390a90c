"""Small fmpy driver for the fuselage FMU tests (independent of the master)."""
from __future__ import annotations

import shutil
import tempfile

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave, calloc, fmi2CallbackAllocateMemoryTYPE, \
    fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, free


class FuselageFmu:
    def __init__(self, path, mode="periodic", omega=40.42, harmonics=16, logging=True):
        self.md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.dir = extract(str(path), tempfile.mkdtemp(prefix="fus_fmu_"))
        self.messages = []

        def logger(component, instance, status, category, message):
            self.messages.append(message.decode() if isinstance(message, bytes) else str(message))
        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(logger)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        # No fmpy.logging.addLoggerProxy: it keeps ONE logger per process in a C global, which
        # dangles once this (short-lived) callback is collected and crashes the next FMU that
        # logs. pythonfmu sends finished text, so the proxy's printf formatting is not needed.
        self._callbacks = cb        # keep the ctypes callbacks alive
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName="fuselage")
        self.fmu.instantiate(loggingOn=logging, callbacks=cb)
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.fmu.setString([self.vr["mode"]], [mode])
        self.fmu.setReal([self.vr["omega"]], [omega])
        self.fmu.setInteger([self.vr["harmonics"]], [harmonics])
        self.fmu.exitInitializationMode()

    def set(self, values: dict):
        names = list(values)
        self.fmu.setReal([self.vr[n] for n in names], [float(values[n]) for n in names])

    def get(self, names):
        return self.fmu.getReal([self.vr[n] for n in names])

    def close(self):
        try:
            self.fmu.terminate()
            self.fmu.freeInstance()
        finally:
            shutil.rmtree(self.dir, ignore_errors=True)
