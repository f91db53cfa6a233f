"""A tiny co-simulation master for the MusculotendonUnit FMU: variables by name, a fixed-step loop.

Every instance logs through one recorder, so a test can read what the FMU said.
"""

import itertools
from ctypes import byref

import numpy as np
from fmpy import calloc, free
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
from fmpy.logging import addLoggerProxy

# The outputs the FMU promises, in the order of its interface description.
OUTPUTS = ("F_MT", "lambda_MT", "lambda_M", "lambda_CE", "lambda_SE", "lambda_T", "phi_T",
           "phi_SE", "phi_PE", "phi_CE", "v_CE", "epsilon_T", "l_CE")

LABELS = ["OK", "Warning", "Discard", "Error", "Fatal", "Pending"]

# (instance name, status label, category, message) of every message any instance logged.
LOG = []


def _record(_environment, instance_name, status, category, message):
    label = LABELS[status] if 0 <= status < len(LABELS) else str(status)
    LOG.append((instance_name.decode(errors="replace") if instance_name else "", label,
                category.decode(errors="replace") if category else "",
                message.decode(errors="replace") if message else ""))


# fmpy's native proxy formats the variadic message and forwards it to one process-wide Python
# logger, so both the callback and the struct must live as long as the process.
_LOGGER = fmi2CallbackLoggerTYPE(_record)
CALLBACKS = fmi2CallbackFunctions()
CALLBACKS.logger = _LOGGER
CALLBACKS.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
CALLBACKS.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
addLoggerProxy(byref(CALLBACKS))

_instance_numbers = itertools.count()


class Instance:
    """One co-simulation instance of an FMU extracted by conftest.py, variables by name.

    Subclasses name the instances (`prefix`) and add the calls of their model."""

    prefix = "fmu"

    def __init__(self, fmu, guid=None):
        md = fmu.model_description
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.instance_name = f"{self.prefix}{next(_instance_numbers)}"
        self.slave = FMU2Slave(guid=md.guid if guid is None else guid,
                               modelIdentifier=md.coSimulation.modelIdentifier,
                               unzipDirectory=fmu.unzipdir, instanceName=self.instance_name)
        try:
            self.slave.instantiate(callbacks=CALLBACKS, loggingOn=True)
        except Exception:
            self.slave.freeLibrary()
            raise
        self.time = None  # the current communication point, once initialized

    # --- variables

    def get(self, name):
        return self.slave.getReal([self.vr[name]])[0]

    def get_all(self, names):
        return dict(zip(names, self.slave.getReal([self.vr[n] for n in names])))

    def set(self, **values):
        self.slave.setReal([self.vr[n] for n in values], list(values.values()))

    def get_integer(self, name):
        return self.slave.getInteger([self.vr[name]])[0]

    def set_integer(self, **values):
        self.slave.setInteger([self.vr[n] for n in values], list(values.values()))

    def log(self):
        return [entry[1:] for entry in LOG if entry[0] == self.instance_name]

    # --- life cycle

    def step(self, step_size):
        """One step from the current time, with the inputs as they are."""
        self.slave.doStep(self.time, step_size)
        self.time += step_size

    def get_state(self):
        return self.slave.getFMUstate(), self.time

    def set_state(self, saved):
        state, self.time = saved
        self.slave.setFMUstate(state)

    def serialize(self, saved):
        state, time = saved
        return self.slave.serializeFMUstate(state), time

    def deserialize(self, serialized):
        blob, time = serialized
        return self.slave.deSerializeFMUstate(blob), time

    def free(self):
        try:
            self.slave.terminate()
        except FMICallException:
            pass  # an instance left in the error state may refuse to terminate; free it anyway
        self.slave.freeInstance()


class MTU(Instance):
    """One instance of the musculotendon-unit FMU."""

    prefix = "mtu"

    def set_length(self, l_MT, rate):
        """l_MT and its time derivative: inside a step the FMU extrapolates l_MT linearly."""
        self.set(l_MT=l_MT)
        self.slave.setRealInputDerivatives([self.vr["l_MT"]], [1], [rate])

    def force_rate(self):
        return self.slave.getRealOutputDerivatives([self.vr["F_MT"]], [1])[0]

    def initialize(self, l_MT, start_time=0.0, tolerance=None, **start_values):
        """Sets start values in initialization mode; the FMU solves the equilibrium on exit."""
        self.slave.setupExperiment(tolerance=tolerance, startTime=start_time)
        self.slave.enterInitializationMode()
        self.set(l_MT=l_MT, **start_values)
        self.slave.exitInitializationMode()
        self.time = start_time

    def run(self, length, rate, stop_time, step_size, names=("F_MT",), with_force_rate=False):
        """Fixed steps from the current time to stop_time, prescribing l_MT = length(t).

        At every communication point the inputs are set first and the outputs read after, so
        each sample sees the exact l_MT(t). Returns the times and {name: samples}, with
        "dF_MT/dt" from fmi2GetRealOutputDerivatives if asked for.
        """
        n = int(round((stop_time - self.time) / step_size))
        times = self.time + step_size * np.arange(n + 1)
        samples = {name: np.empty(n + 1) for name in names}
        if with_force_rate:
            samples["dF_MT/dt"] = np.empty(n + 1)
        for k, t in enumerate(times):
            self.set_length(length(t), rate(t))
            for name, value in self.get_all(names).items():
                samples[name][k] = value
            if with_force_rate:
                samples["dF_MT/dt"][k] = self.force_rate()
            if k < n:
                self.slave.doStep(t, step_size)
        self.time = times[-1]
        return times, samples
