"""A saved FMU state replays the simulation bit for bit; reading outputs changes nothing."""

import numpy as np

from master import OUTPUTS
from mtu_reference import SineLength

SINE = SineLength()
STEP = 1e-3
SAVE_TIME, STOP_TIME = 0.1, 0.2
RECORDED = ("F_MT", "lambda_CE")


def started(new_mtu):
    """An instance run with the sine length up to the time the state is saved."""
    mtu = new_mtu()
    mtu.initialize(SINE.length(0.0))
    mtu.run(SINE.length, SINE.rate, SAVE_TIME, STEP)
    return mtu


def run_on(mtu):
    return mtu.run(SINE.length, SINE.rate, STOP_TIME, STEP, RECORDED)


def assert_identical(replay, original):
    times, y = replay
    original_times, original_y = original
    assert np.array_equal(times, original_times)
    for name in RECORDED:
        different = np.flatnonzero(y[name] != original_y[name])
        assert different.size == 0, (
            f"{name} differs at {different.size} of {len(times)} points, first at "
            f"t = {times[different[0]]:.4f} s: {y[name][different[0]]!r} "
            f"vs {original_y[name][different[0]]!r}")


def test_restored_state_replays_the_force_bit_for_bit(new_mtu):
    mtu = started(new_mtu)
    saved = mtu.get_state()
    original = run_on(mtu)
    mtu.set_state(saved)
    assert_identical(run_on(mtu), original)
    mtu.slave.freeFMUstate(saved[0])


def test_deserialized_state_replays_the_force_bit_for_bit(new_mtu):
    mtu = started(new_mtu)
    saved = mtu.get_state()
    serialized = mtu.serialize(saved)
    mtu.slave.freeFMUstate(saved[0])
    original = run_on(mtu)
    restored = mtu.deserialize(serialized)
    mtu.set_state(restored)
    assert_identical(run_on(mtu), original)
    mtu.slave.freeFMUstate(restored[0])


def test_state_serialized_by_one_instance_replays_in_another(new_mtu):
    mtu = started(new_mtu)
    saved = mtu.get_state()
    serialized = mtu.serialize(saved)
    mtu.slave.freeFMUstate(saved[0])
    original = run_on(mtu)

    other = new_mtu()
    other.initialize(SINE.length(0.0))
    restored = other.deserialize(serialized)
    other.set_state(restored)
    assert_identical(run_on(other), original)
    other.slave.freeFMUstate(restored[0])


def test_reading_the_outputs_again_returns_the_same_values(new_mtu):
    mtu = started(new_mtu)
    readings = [mtu.get_all(OUTPUTS) for _ in range(4)]
    changed = {name: [r[name] for r in readings] for name in OUTPUTS
               if len({r[name] for r in readings}) > 1}
    assert not changed, f"fmi2GetReal four times at t = {mtu.time} s: {changed}"


def test_the_trajectory_does_not_depend_on_how_often_outputs_are_read(new_mtu):
    def final_state(reads_per_step):
        mtu = new_mtu()
        mtu.initialize(SINE.length(0.0))
        n = int(round(SAVE_TIME / STEP))
        for t in STEP * np.arange(n):
            mtu.set_length(SINE.length(t), SINE.rate(t))
            for _ in range(reads_per_step):
                mtu.get("F_MT")
            mtu.slave.doStep(t, STEP)
        return mtu.get_all(RECORDED)

    unread = final_state(0)
    for reads in (1, 2):
        assert final_state(reads) == unread, f"{reads} read(s) per step"
