"""Torque transmitter [0058]: what is sent reaches the arm, and is remembered for the observer."""

from __future__ import annotations

import numpy as np

from steadyarm.limiter.torque_transmitter import ArmState, HeldArm, TorqueTransmitter


def test_held_arm_applies_the_last_torque_sent() -> None:
    """A simulated arm holds the sent torque; its state reports it as the torque that acted."""
    arm = HeldArm(3, lambda tau: ArmState(np.zeros(7), np.zeros(6), tau, 0.5))
    assert np.array_equal(arm.read_state().tau_measured, np.zeros(3))
    transmitter = TorqueTransmitter(arm)
    sent = np.array([1.0, -2.0, 3.0])
    transmitter.transmit(sent)
    sent[0] = 99.0  # the caller's array may be reused: neither side keeps a reference
    assert np.array_equal(arm.torque, [1.0, -2.0, 3.0])
    assert transmitter.last_sent is not None and np.array_equal(transmitter.last_sent, arm.torque)
    assert np.array_equal(arm.read_state().tau_measured, [1.0, -2.0, 3.0])
