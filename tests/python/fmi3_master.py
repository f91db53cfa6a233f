"""The FMI 3.0 FMUs (fmus/fmi3/) through fmpy's FMU3Slave: instances by name, and the drop jump.

FMI 3.0 has no fmi2SetRealInputDerivatives: the first derivative of an input x is the input
variable der(x) (value reference from the model description), set with fmi3SetFloat64, so the
drop jump is coupling.gauss_seidel with Fmi3Calls in place of FMI 2.0's calls.
"""

import ctypes
import itertools
import tempfile
import zipfile
from ctypes import byref

import pytest
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Slave, fmi3Boolean, fmi3Float64, fmi3Int32, fmi3ValueReference

from conftest import FMU3_PATH
from coupling import gauss_seidel

LABELS = ["OK", "Warning", "Discard", "Error", "Fatal"]

# (status label, category, message) of every message an FMI 3.0 instance logged. FMI 3.0's
# logger gets the instance environment, not the instance name, and fmpy's FMU3Slave passes
# none, so the messages of all instances land here together.
LOG = []


def _record(_environment, status, category, message):
    label = LABELS[status] if 0 <= status < len(LABELS) else str(status)
    LOG.append((label, category.decode(errors="replace") if category else "",
                message.decode(errors="replace") if message else ""))


_instance_numbers = itertools.count(1)


class Instance3:
    """One FMI 3.0 co-simulation instance of an FMU extracted by conftest.py, variables by name."""

    prefix = "fmu3-"

    def __init__(self, fmu, token=None):
        md = fmu.model_description
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.instance_name = f"{self.prefix}{next(_instance_numbers)}"
        self.slave = FMU3Slave(guid=md.guid if token is None else token,
                               modelIdentifier=md.coSimulation.modelIdentifier,
                               unzipDirectory=fmu.unzipdir, instanceName=self.instance_name)
        try:
            self.slave.instantiate(loggingOn=True, logMessage=_record)
        except Exception:
            self.slave.freeLibrary()
            raise
        self.time = None

    def get(self, name):
        return self.slave.getFloat64([self.vr[name]])[0]

    def set(self, **values):
        self.slave.setFloat64([self.vr[n] for n in values], list(values.values()))

    def free(self):
        try:
            self.slave.terminate()
        except FMICallException:
            pass  # an instance left in the error state may refuse to terminate; free it anyway
        self.slave.freeInstance()


class MTU3(Instance3):
    prefix = "mtu3-"


class Leg3(Instance3):
    prefix = "leg3-"


class Fmi3Calls:
    """coupling.gauss_seidel's calls (see coupling.Fmi2Calls) for an FMI 3.0 instance, with
    prebuilt ctypes arguments: the rate of an input x is the input der(x)."""

    def __init__(self, instance):
        self.s, self.c, self.vr = instance.slave, instance.slave.component, instance.vr
        self.one_vr = {}
        self.order = (fmi3Int32 * 1)(1)
        self.value = (fmi3Float64 * 1)()
        self.event, self.terminate, self.early = fmi3Boolean(), fmi3Boolean(), fmi3Boolean()
        self.last = fmi3Float64()

    def _one(self, name):
        if name not in self.one_vr:
            self.one_vr[name] = (fmi3ValueReference * 1)(self.vr[name])
        return self.one_vr[name]

    def enter_initialization(self, start_time):
        self.s.enterInitializationMode(startTime=start_time)

    def exit_initialization(self):
        self.s.exitInitializationMode()

    def get(self, name):
        self.s.fmi3GetFloat64(self.c, self._one(name), 1, self.value, 1)
        return self.value[0]

    def reader(self, names):
        vrs = (fmi3ValueReference * len(names))(*[self.vr[n] for n in names])
        out = (fmi3Float64 * len(names))()

        def read():
            self.s.fmi3GetFloat64(self.c, vrs, len(names), out, len(names))
            return out

        return read

    def set(self, name, x):
        self.value[0] = x
        self.s.fmi3SetFloat64(self.c, self._one(name), 1, self.value, 1)

    def set_rate(self, name, x):
        self.set(f"der({name})", x)

    def rate(self, name):
        self.s.fmi3GetOutputDerivatives(self.c, self._one(name), 1, self.order, self.value, 1)
        return self.value[0]

    def do_step(self, t, h):
        self.s.fmi3DoStep(self.c, t, h, fmi3Boolean(True), byref(self.event),
                          byref(self.terminate), byref(self.early), byref(self.last))
        if self.terminate.value or self.early.value:
            raise RuntimeError(f"fmi3DoStep at t = {t}: terminateSimulation "
                               f"{self.terminate.value}, earlyReturn {self.early.value}, "
                               f"lastSuccessfulTime {self.last.value}")


def drop_jump(leg, muscle, step, duration, record=("footAngle", "ankleAngle")):
    """leg_master.drop_jump for a fresh Leg3 and MTU3: the same loop, FMI 3.0 calls."""
    times, samples = gauss_seidel(Fmi3Calls(leg), Fmi3Calls(muscle), step, duration, record)
    leg.time = muscle.time = times[-1]
    return times, samples
