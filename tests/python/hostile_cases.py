"""Hostile-caller cases against the packaged FMUs, through fmpy and raw ctypes: one case per
process, so that a crash is that case's failure (test_hostile_subprocess.py runs them).

    python tests/python/hostile_cases.py CASE fmus/MusculotendonUnit.fmu fmus/FootShank.fmu

A refused call must return fmi2Error, log an fmi2Error message naming the function (or the
argument), change no Real output and no byte of the serialized FMU state, and leave the
instance usable: after fmi2Reset it runs exactly like a new instance. Exit code 0 = passed.
"""

import ctypes
import sys
import tempfile
from ctypes import byref, c_double, c_int, c_size_t, c_uint, c_void_p
from dataclasses import dataclass
from pathlib import Path

import fmpy
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2Discard, fmi2Error

from leg_master import Leg
from master import MTU

PHASES = ("instantiated", "init", "step", "failed", "terminated")

# The phases FMI 2.0 allows each function in (section 4.2.4); "failed" = after fmi2Discard.
ALLOWED = {
    "doStep": ("step",),
    "setupExperiment": ("instantiated",),
    "enterInitializationMode": ("instantiated",),
    "exitInitializationMode": ("init",),
    "terminate": ("step", "failed"),
    "setReal": ("instantiated", "init", "step"),
    "setRealInputDerivatives": ("instantiated", "init", "step"),
    "getReal": ("init", "step", "failed", "terminated"),
    "getRealOutputDerivatives": ("step", "failed", "terminated"),
    "getRealStatus": ("step", "failed", "terminated"),
}

NULLS = ("getReal_vr", "setReal_value", "setRealInputDerivatives_order", "getFMUstate_state",
         "deSerializeFMUstate_bytes", "serializeFMUstate_bytes", "component_doStep")

UNKNOWN = ("getReal", "setReal", "setRealInputDerivatives")

# FMU state pointers a careless master may pass: freed (through a copy), never a state.
DANGLING = ("free_twice", "set_after_free", "set_foreign_pointer", "serialize_after_free")


def cases():
    out = []
    for model in ("mtu", "leg"):
        for phase in PHASES:
            for function, allowed in ALLOWED.items():
                if phase not in allowed:
                    out.append(f"state/{model}/{phase}/{function}")
        out += [f"null/{model}/{what}" for what in NULLS]
        out += [f"unknown_vr/{model}/{what}" for what in UNKNOWN]
        out += [f"dangling/{model}/{what}" for what in DANGLING]
        out.append(f"guid/{model}/wrong")
    return out


@dataclass(frozen=True)
class Extracted:
    path: Path
    unzipdir: str
    model_description: object


def extract(path):
    unzipdir = fmpy.extract(str(path), unzipdir=tempfile.mkdtemp())
    return Extracted(Path(path), unzipdir, fmpy.read_model_description(unzipdir))


class Case:
    def __init__(self, mtu_fmu, leg_fmu):
        self.fmus = {"mtu": extract(mtu_fmu), "leg": extract(leg_fmu)}

    def new(self, model, guid=None):
        cls = MTU if model == "mtu" else Leg
        return cls(self.fmus[model], guid=guid)

    @staticmethod
    def input(model):
        return "l_MT" if model == "mtu" else "F_MT"

    def reach(self, model, phase):
        x = self.new(model)
        x.model, s = model, x.slave
        if phase == "instantiated":
            return x
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        if phase == "init":
            return x
        if model == "leg":
            x.set(F_MT=3000.0)
        s.exitInitializationMode()
        s.doStep(0.0, 1e-3)
        x.time = 1e-3
        if phase == "step":
            return x
        if phase == "terminated":
            s.terminate()
            return x
        assert phase == "failed"
        if model == "mtu":  # l_MT extrapolated 0.5 m shorter within the step: below zero
            s.setRealInputDerivatives([x.vr["l_MT"]], [1], [-10.0])
            h = 0.05
        else:  # no muscle force for half a second: the ankle reaches the ground
            x.set(F_MT=0.0)
            h = 0.5
        assert status(s.doStep, x.time, h) == fmi2Discard
        return x


def status(call, *args):
    try:
        call(*args)
        return 0
    except FMICallException as e:
        return e.status


def observe(x):
    """Every Real (read first), then the serialized FMU state."""
    values = real_values(x)
    try:
        st = x.slave.getFMUstate()
        blob = bytes(x.slave.serializeFMUstate(st))
        x.slave.freeFMUstate(st)
    except FMICallException:
        blob = None
    return values, blob


def real_vrs(x):
    md = x.md
    return [v.valueReference for v in md.modelVariables if v.type == "Real"]


def real_values(x):
    try:
        return [float(v).hex() for v in x.slave.getReal(real_vrs(x))]
    except FMICallException:
        return None


def standard_run(case, x, model):
    s = x.slave
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    if model == "leg":
        x.set(F_MT=3000.0)
    s.exitInitializationMode()
    out = [real_values(x)]
    for k in range(5):
        s.doStep(k * 1e-3, 1e-3)
        out.append(real_values(x))
    return out


def assert_refused(case, x, words, call):
    before = observe(x)
    n = len(x.log())
    st = call()
    assert st == fmi2Error, f"status {st}, log {x.log()[n:]}"
    new = x.log()[n:]
    assert any(s == "Error" and all(w in m for w in words) for s, _, m in new), \
        f"no Error naming {words} in {new}"
    after = observe(x)
    assert after == before, f"the refused call changed the instance:\n{before}\n{after}"
    x.slave.reset()
    fresh = case.new(x.model)
    fresh.md = x.md
    assert standard_run(case, x, x.model) == standard_run(case, fresh, x.model), \
        "after fmi2Reset the run differs from a new instance's"


def raw(x):
    """The library again through plain ctypes, with argument types of our own (fmpy's own
    function objects keep theirs)."""
    lib = ctypes.CDLL(x.slave.dll._name)
    for name, args in {
        "fmi2GetReal": [c_void_p, c_void_p, c_size_t, c_void_p],
        "fmi2SetReal": [c_void_p, c_void_p, c_size_t, c_void_p],
        "fmi2SetRealInputDerivatives": [c_void_p, c_void_p, c_size_t, c_void_p, c_void_p],
        "fmi2GetFMUstate": [c_void_p, c_void_p],
        "fmi2SerializeFMUstate": [c_void_p, c_void_p, c_void_p, c_size_t],
        "fmi2DeSerializeFMUstate": [c_void_p, c_void_p, c_size_t, c_void_p],
        "fmi2DoStep": [c_void_p, c_double, c_double, c_int],
    }.items():
        f = getattr(lib, name)
        f.argtypes, f.restype = args, c_int
    return lib


def call_function(x, function):
    s, vr = x.slave, x.vr
    inp = Case.input(x.model)
    value = 0.30 if x.model == "mtu" else 1000.0
    out = "F_MT" if x.model == "mtu" else "l_MT"
    calls = {
        "doStep": lambda: s.doStep(x.time or 0.0, 1e-3),
        "setupExperiment": lambda: s.setupExperiment(startTime=0.0),
        "enterInitializationMode": s.enterInitializationMode,
        "exitInitializationMode": s.exitInitializationMode,
        "terminate": s.terminate,
        "setReal": lambda: s.setReal([vr[inp]], [value]),
        "setRealInputDerivatives": lambda: s.setRealInputDerivatives([vr[inp]], [1], [0.0]),
        "getReal": lambda: s.getReal(real_vrs(x)),
        "getRealOutputDerivatives": lambda: s.getRealOutputDerivatives([vr[out]], [1]),
        "getRealStatus": lambda: s.getRealStatus(2),
    }
    return status(calls[function])


def run(name, mtu_fmu, leg_fmu):
    case = Case(mtu_fmu, leg_fmu)
    parts = name.split("/")
    kind, model = parts[0], parts[1]
    md = case.fmus[model].model_description
    if kind == "guid":
        wrong = "{00000000-0000-0000-0000-000000000000}"
        try:
            case.new(model, guid=wrong)
        except Exception as e:  # fmpy raises on NULL from fmi2Instantiate
            assert "instantiate" in str(e).lower(), e
        else:
            raise AssertionError("fmi2Instantiate accepted a wrong GUID")
        from master import LOG
        assert any(wrong in m and "fmi2Instantiate" in m for _, _, _, m in LOG), LOG
        return
    phase = parts[2] if kind == "state" else "step"
    x = case.reach(model, phase)
    x.md = md
    if kind == "state":
        function = parts[3]
        fmi_name = "fmi2" + function[0].upper() + function[1:]
        assert_refused(case, x, [fmi_name], lambda: call_function(x, function))
    elif kind == "unknown_vr":
        s = x.slave
        calls = {
            "getReal": lambda: status(s.getReal, [9999]),
            "setReal": lambda: status(s.setReal, [9999], [1.0]),
            "setRealInputDerivatives": lambda: status(s.setRealInputDerivatives, [9999], [1], [0.0]),
        }
        assert_refused(case, x, ["9999"], calls[parts[2]])
    elif kind == "dangling":
        lib, c = raw(x), x.slave.component
        for name in ("fmi2FreeFMUstate", "fmi2SetFMUstate"):
            getattr(lib, name).argtypes = [c_void_p, c_void_p]
            getattr(lib, name).restype = c_int
        what = parts[2]
        buffer = (c_double * 16)()

        def dangling_call():
            if what == "set_foreign_pointer":
                return lib.fmi2SetFMUstate(c, ctypes.addressof(buffer))
            st = x.slave.getFMUstate()
            copy = c_void_p(st.value)
            x.slave.freeFMUstate(st)
            if what == "free_twice":
                return lib.fmi2FreeFMUstate(c, byref(copy))
            if what == "set_after_free":
                return lib.fmi2SetFMUstate(c, copy)
            return status(x.slave.serializeFMUstate, copy)

        assert_refused(case, x, ["not a live FMU state"], dangling_call)
    elif kind == "null":
        lib, c = raw(x), x.slave.component
        vr = (c_uint * 1)(x.vr[Case.input(model)])
        val = (c_double * 1)(0.3)
        order = None
        what = parts[2]

        def null_call():
            if what == "getReal_vr":
                return lib.fmi2GetReal(c, None, 1, val)
            if what == "setReal_value":
                return lib.fmi2SetReal(c, vr, 1, None)
            if what == "setRealInputDerivatives_order":
                return lib.fmi2SetRealInputDerivatives(c, vr, 1, order, val)
            if what == "getFMUstate_state":
                return lib.fmi2GetFMUstate(c, None)
            if what == "deSerializeFMUstate_bytes":
                st = c_void_p()
                return lib.fmi2DeSerializeFMUstate(c, None, 100, byref(st))
            if what == "serializeFMUstate_bytes":
                st = x.slave.getFMUstate()
                r = lib.fmi2SerializeFMUstate(c, st, None, 1000)
                x.slave.freeFMUstate(st)
                return r
            if what == "component_doStep":
                r = lib.fmi2DoStep(None, 0.0, 1e-3, 1)
                # Nothing to log to without a component: the instance itself logs a refusal
                # of its own so the common checks apply.
                return r if r != fmi2Error else status(x.slave.doStep, -1.0, 1e-3)
            raise KeyError(what)

        words = ["fmi2DoStep"] if what == "component_doStep" else ["NULL"]
        assert_refused(case, x, words, null_call)
    else:
        raise KeyError(name)


if __name__ == "__main__":
    run(sys.argv[1], sys.argv[2], sys.argv[3])
