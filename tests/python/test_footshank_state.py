"""FootShank FMU states through fmpy, as test_mtu_state.py does for the muscle: a saved state
replays the rest of a run bit for bit (in the same or another instance, also serialized);
damaged blobs, the muscle's blobs and blobs of the leg's own format with a flipped byte are
refused with fmi2Error and leave the instance as it was."""

import math

import pytest
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2Error

from leg_master import LEG_OUTPUTS
from mtu_reference import L_MT_START

STEP = 1e-3
RECORDED = LEG_OUTPUTS + ("time", "F_MT")


def force(t):
    """A 5 Hz swing of the muscle force around 3000 N, and its derivative."""
    w = 2 * math.pi * 5
    return 3000.0 + 1000.0 * math.sin(w * t), 1000.0 * w * math.cos(w * t)


def started(new_leg, steps=40):
    leg = new_leg()
    leg.initialize(F_MT=force(0.0)[0], rate=force(0.0)[1])
    run_on(leg, steps)
    return leg


def run_on(leg, steps):
    """steps steps with the force swing; every recorded output, as exact floats, after each."""
    out = []
    for _ in range(steps):
        leg.set_force(*force(leg.time))
        leg.step(STEP)
        out.append(tuple(float(v).hex() for v in leg.get_all(RECORDED).values()))
    return out


def blob_of(leg):
    st = leg.slave.getFMUstate()
    blob = bytes(leg.slave.serializeFMUstate(st))
    leg.slave.freeFMUstate(st)
    return blob


def test_restored_state_replays_the_leg_bit_for_bit(new_leg):
    leg = started(new_leg)
    saved, t = leg.slave.getFMUstate(), leg.time
    original = run_on(leg, 80)
    leg.slave.setFMUstate(saved)
    leg.time = t
    assert run_on(leg, 80) == original
    leg.slave.freeFMUstate(saved)


def test_deserialized_state_replays_the_leg_in_another_instance(new_leg):
    leg = started(new_leg)
    blob, t = blob_of(leg), leg.time
    original = run_on(leg, 80)
    other = new_leg()
    st = other.slave.deSerializeFMUstate(blob)
    other.slave.setFMUstate(st)
    other.slave.freeFMUstate(st)
    other.time = t
    assert run_on(other, 80) == original
    assert blob_of(other) == blob_of(leg)


def test_reading_the_leg_outputs_changes_no_byte_of_its_state(new_leg):
    leg = started(new_leg)
    before = blob_of(leg)
    for _ in range(3):
        leg.get_all(RECORDED)
    assert blob_of(leg) == before


def assert_refused_blob(leg, blob, what):
    before = blob_of(leg)
    with pytest.raises(FMICallException) as refusal:
        leg.slave.deSerializeFMUstate(blob)
    assert refusal.value.status == fmi2Error, what
    assert blob_of(leg) == before, what


def test_every_flipped_byte_and_every_truncation_is_refused(new_leg):
    leg = started(new_leg, steps=5)
    blob = blob_of(leg)
    for k in range(len(blob)):
        damaged = bytearray(blob)
        damaged[k] ^= 0x01
        assert_refused_blob(leg, bytes(damaged), f"byte {k} flipped")
    for k in range(len(blob)):
        assert_refused_blob(leg, blob[:k], f"first {k} bytes")
    assert any(s == "Error" and "checksum" in m for s, _, m in leg.log())
    leg.step(STEP)  # still usable


def test_a_muscle_state_is_refused_by_the_leg(new_leg, new_mtu):
    mtu = new_mtu()
    mtu.initialize(L_MT_START)
    st = mtu.slave.getFMUstate()
    muscle_blob = bytes(mtu.slave.serializeFMUstate(st))
    mtu.slave.freeFMUstate(st)
    leg = started(new_leg, steps=5)
    assert_refused_blob(leg, muscle_blob, "the muscle's state")
    assert any(s == "Error" and "MusculotendonUnit" in m for s, _, m in leg.log()), leg.log()
    # And the other way round.
    before = mtu.get_all(("F_MT",))
    with pytest.raises(FMICallException) as refusal:
        mtu.slave.deSerializeFMUstate(blob_of(leg))
    assert refusal.value.status == fmi2Error
    assert mtu.get_all(("F_MT",)) == before
