"""Invalid calls are refused with fmi2Error, and the instance stays usable afterwards."""

import math

import pytest
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2Error

from master import MTU, OUTPUTS
from mtu_reference import L_MT_START

STEP = 1e-3
NAN, INF = float("nan"), float("inf")


def assert_refused(call, *args):
    """fmpy raises FMICallException for any status above fmi2Warning; we want fmi2Error."""
    with pytest.raises(FMICallException) as refusal:
        call(*args)
    assert refusal.value.status == fmi2Error, str(refusal.value)


def assert_still_usable(mtu, outputs_before):
    """The refused call changed no output, and a valid step still works."""
    # To rounding: that reading outputs leaves them bit for bit alone is test_mtu_state's job.
    after = mtu.get_all(OUTPUTS)
    assert all(math.isclose(after[n], outputs_before[n], rel_tol=1e-12, abs_tol=1e-12)
               for n in OUTPUTS), (after, outputs_before)
    mtu.step(STEP)
    after = mtu.get_all(OUTPUTS)
    assert all(math.isfinite(v) for v in after.values()), after


@pytest.fixture
def running(new_mtu):
    """An instance one step into a simulation from the start length."""
    mtu = new_mtu()
    mtu.initialize(L_MT_START)
    mtu.step(STEP)
    return mtu


@pytest.mark.parametrize("l_MT", [NAN, INF, -INF, 0.0, -L_MT_START],
                         ids=["nan", "inf", "-inf", "zero", "negative"])
def test_unphysical_length_is_refused(running, l_MT):
    before = running.get_all(OUTPUTS)
    assert_refused(lambda: running.set(l_MT=l_MT))
    assert_still_usable(running, before)


def test_a_slack_length_and_zero_activation_are_ordinary_use(running):
    # Shorter than l_T0 + l_Mopt (λ_SE0 + λ_CEmin) = 0.2500 m the unit is slack.
    running.set(l_MT=0.2, activation=0.0)
    running.step(STEP)
    after = running.get_all(OUTPUTS)
    assert all(math.isfinite(v) for v in after.values()), after
    assert after["F_MT"] >= 0.0 and running.get("alpha") == 0.01


@pytest.mark.parametrize("activation", [-0.1, 1.5, NAN])
def test_activation_outside_zero_to_one_is_refused(running, activation):
    before = running.get_all(OUTPUTS)
    assert_refused(lambda: running.set(activation=activation))
    assert running.get("activation") == 1.0
    assert_still_usable(running, before)


@pytest.mark.parametrize("name", ["F_iso", "l_Mopt", "l_T0"])
@pytest.mark.parametrize("factor", [0.0, -1.0, NAN], ids=["zero", "negative", "nan"])
def test_nonpositive_muscle_parameter_is_refused_during_initialization(new_mtu, name, factor):
    clean = new_mtu()
    clean.initialize(L_MT_START)
    mtu = new_mtu()
    mtu.slave.setupExperiment(startTime=0.0)
    mtu.slave.enterInitializationMode()
    default = mtu.get(name)
    assert_refused(lambda: mtu.set(**{name: factor * default}))
    assert mtu.get(name) == default
    mtu.set(l_MT=L_MT_START)
    mtu.slave.exitInitializationMode()
    mtu.time = 0.0
    # As if the refused value had never been set.
    assert_still_usable(mtu, clean.get_all(OUTPUTS))


def test_fixed_parameter_cannot_change_after_initialization(running):
    before = running.get_all(OUTPUTS)
    assert_refused(lambda: running.set(F_iso=8000.0))
    assert running.get("F_iso") == 7000.0
    assert_still_usable(running, before)


@pytest.mark.parametrize("mode", ["instantiated", "initialization_mode"])
def test_step_before_initialization_is_refused(new_mtu, mode):
    mtu = new_mtu()
    if mode == "initialization_mode":
        mtu.slave.setupExperiment(startTime=0.0)
        mtu.slave.enterInitializationMode()
    assert_refused(mtu.slave.doStep, 0.0, STEP)
    if mode == "instantiated":
        mtu.slave.setupExperiment(startTime=0.0)
        mtu.slave.enterInitializationMode()
    mtu.set(l_MT=L_MT_START)
    mtu.slave.exitInitializationMode()
    mtu.time = 0.0
    assert_still_usable(mtu, mtu.get_all(OUTPUTS))


def test_unknown_value_reference_is_refused(running):
    unknown = 9999
    assert unknown not in running.vr.values()
    before = running.get_all(OUTPUTS)
    assert_refused(running.slave.getReal, [unknown])
    assert_refused(running.slave.setReal, [unknown], [1.0])
    assert_still_usable(running, before)


@pytest.mark.parametrize("step", [0.0, -STEP], ids=["zero", "negative"])
def test_step_size_must_be_positive(running, step):
    before = running.get_all(OUTPUTS)
    assert_refused(running.slave.doStep, running.time, step)
    assert_still_usable(running, before)


@pytest.mark.parametrize("offset", [0.5 * STEP, -0.5 * STEP], ids=["ahead", "behind"])
def test_step_must_start_at_the_current_time(running, offset):
    before = running.get_all(OUTPUTS)
    assert_refused(running.slave.doStep, running.time + offset, STEP)
    assert_still_usable(running, before)


def test_instantiation_with_a_wrong_guid_fails(fmu):
    wrong = "{00000000-0000-0000-0000-000000000000}"
    assert fmu.model_description.guid != wrong
    with pytest.raises(Exception, match="Failed to instantiate model"):  # fmpy, on NULL
        MTU(fmu, guid=wrong)


DAMAGE = {
    "truncated_by_one_byte": lambda blob: blob[:-1],
    "truncated_to_half": lambda blob: blob[:len(blob) // 2],
    "empty": lambda blob: b"",
    "all_bits_inverted": lambda blob: bytes(b ^ 0xFF for b in blob),
}


@pytest.mark.parametrize("damage", DAMAGE)
def test_damaged_serialized_state_is_refused(running, damage):
    saved = running.get_state()
    blob, _ = running.serialize(saved)
    running.slave.freeFMUstate(saved[0])
    before = running.get_all(OUTPUTS)
    assert_refused(running.slave.deSerializeFMUstate, DAMAGE[damage](blob))
    assert_still_usable(running, before)


def test_refusal_of_nan_length_is_logged_with_name_and_value(running):
    assert_refused(lambda: running.set(l_MT=NAN))
    log = running.log()
    assert any(status == "Error" and "l_MT" in message and "nan" in message.lower()
               for status, _, message in log), f"log of {running.instance_name}: {log}"


# The documented longest length of the default unit, l_T0 · 1.10 + l_Mopt · 2.0 (l_MT's
# description): 0.22 m · 1.10 + 0.08 m · 2.0 = 0.4020 m.
LONGEST = 0.22 * 1.10 + 0.08 * 2.0


def refusal_message(mtu):
    said = [message for status, _, message in mtu.log() if status == "Error"]
    assert len(said) == 1, mtu.log()
    return said[0]


def assert_few_digits(message):
    """No number is written with dozens of digits (a float's full expansion)."""
    for number in "".join(c if c.isdigit() or c == "." else " " for c in message).split():
        assert sum(c.isdigit() for c in number) <= 10, (number, message)


@pytest.mark.parametrize("phase", ["initialization_mode", "step_mode"])
def test_a_length_in_millimetres_for_metres_is_refused_with_the_longest_length(new_mtu, phase):
    mtu = new_mtu()
    mtu.slave.setupExperiment(startTime=0.0)
    mtu.slave.enterInitializationMode()
    if phase == "step_mode":
        mtu.set(l_MT=L_MT_START)
        mtu.slave.exitInitializationMode()
        mtu.time = 0.0
    before = mtu.get_all(OUTPUTS)
    assert_refused(lambda: mtu.set(l_MT=L_MT_START * 1000.0))
    said = refusal_message(mtu)
    assert "l_MT = 302.8 m is longer than the longest physical length 0.4020 m" in said, said
    assert "lengths are in metres" in said, said
    assert_few_digits(said)
    after = mtu.get_all(OUTPUTS)
    assert all(after[n] == before[n] for n in OUTPUTS), (after, before)
    if phase == "initialization_mode":
        mtu.slave.exitInitializationMode()
        mtu.time = 0.0
    assert_still_usable(mtu, mtu.get_all(OUTPUTS))


def test_a_length_just_inside_the_longest_is_accepted(running):
    running.set(l_MT=LONGEST * (1 - 1e-9))
    assert running.get("l_MT") == LONGEST * (1 - 1e-9)
