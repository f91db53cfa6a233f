"""Both FMUs carry the derivative at the end of a step into the next one (first same as last).
What they carry is part of the FMU state: a state saved between fmi2SetReal and fmi2DoStep
replays bit for bit, and a refused value changes no later result, not even in the last bit."""

import math

from fmpy.fmi1 import FMICallException

from mtu_reference import SineLength

SINE = SineLength()
MTU_STEP, LEG_STEP = 1e-4, 1e-3


def mtu_run(mtu, t, n, refuse=False):
    out = []
    for _ in range(n):
        mtu.set_length(SINE.length(t), SINE.rate(t))
        if refuse:
            try:
                mtu.set(l_MT=float("nan"))
            except FMICallException:
                pass
        mtu.slave.doStep(t, MTU_STEP)
        t += MTU_STEP
        out.append((mtu.get("F_MT"), mtu.get("lambda_CE")))
    return out


def force(t):
    return 4000.0 + 3000.0 * math.sin(30.0 * t), 90000.0 * math.cos(30.0 * t)


def leg_run(leg, t, n, refuse=False):
    out = []
    for _ in range(n):
        leg.set_force(*force(t))
        if refuse:
            try:
                leg.set(F_MT=float("inf"))
            except FMICallException:
                pass
        leg.slave.doStep(t, LEG_STEP)
        t += LEG_STEP
        out.append((leg.get("theta1"), leg.get("omega1"), leg.get("GRF"), leg.get("der(omega1)")))
    return out


def test_mtu_state_saved_between_set_and_step_replays_bit_for_bit(new_mtu):
    mtu = new_mtu()
    mtu.initialize(SINE.length(0.0))
    mtu_run(mtu, 0.0, 500)
    t = 500 * MTU_STEP
    mtu.set_length(SINE.length(t), SINE.rate(t))
    saved = mtu.get_state()
    serialized = mtu.serialize(saved)
    original = mtu_run(mtu, t, 300)

    mtu.set_state(saved)
    assert mtu_run(mtu, t, 300) == original
    other = new_mtu()
    other.initialize(SINE.length(0.0))
    restored = other.deserialize(serialized)
    other.set_state(restored)
    assert mtu_run(other, t, 300) == original
    mtu.slave.freeFMUstate(saved[0])
    other.slave.freeFMUstate(restored[0])


def test_mtu_refused_values_change_no_later_bit(new_mtu):
    plain, refusing = new_mtu(), new_mtu()
    for mtu in (plain, refusing):
        mtu.initialize(SINE.length(0.0))
    assert mtu_run(refusing, 0.0, 300, refuse=True) == mtu_run(plain, 0.0, 300)


def test_leg_state_saved_between_set_and_step_replays_bit_for_bit(new_leg):
    leg = new_leg()
    leg.initialize(*force(0.0))
    leg_run(leg, 0.0, 40)
    t = 40 * LEG_STEP
    leg.set_force(force(t)[0] + 5.0, force(t)[1])  # a force the last step did not end with
    saved = leg.slave.getFMUstate()
    serialized = leg.slave.serializeFMUstate(saved)
    original = leg_run(leg, t, 60)

    leg.slave.setFMUstate(saved)
    assert leg_run(leg, t, 60) == original
    other = new_leg()
    other.initialize(*force(0.0))
    restored = other.slave.deSerializeFMUstate(serialized)
    other.slave.setFMUstate(restored)
    assert leg_run(other, t, 60) == original
    leg.slave.freeFMUstate(saved)
    other.slave.freeFMUstate(restored)


def test_leg_refused_values_change_no_later_bit(new_leg):
    plain, refusing = new_leg(), new_leg()
    for leg in (plain, refusing):
        leg.initialize(*force(0.0))
    assert leg_run(refusing, 0.0, 60, refuse=True) == leg_run(plain, 0.0, 60)


def test_leg_first_stage_uses_the_force_set_after_the_step(new_leg):
    # der(omega1) depends on F_MT (the model description's Derivatives); GRF does not.
    leg = new_leg()
    leg.initialize(*force(0.0))
    leg_run(leg, 0.0, 10)
    before = leg.get("der(omega1)"), leg.get("GRF")
    leg.set_force(force(0.01)[0] + 1000.0, 0.0)
    after = leg.get("der(omega1)"), leg.get("GRF")
    assert after[0] != before[0] and after[1] == before[1]
