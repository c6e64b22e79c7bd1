"""Forward kinematics of the Franka Panda: known poses, invariances, the Jacobian, bad input."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from rrc.envs.arm.kinematics import (
    DH_A,
    DH_D,
    FLANGE_D,
    JOINT_LOWER,
    JOINT_UPPER,
    forward_kinematics,
    forward_kinematics_with_jacobian,
    joint_frames,
    within_joint_limits,
)

angles = arrays(np.float64, 7, elements=st.floats(-3.0, 3.0))


def rotation_z(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def test_zero_configuration_matches_the_dh_table_by_hand():
    # At q = 0 the arm stands upright: the d offsets of joints 1, 3 and 5 stack along +z and the
    # a offsets of joints 4, 5 and 7 along +x. The alphas turn the last frame's z axis down, so
    # the flange hangs d_flange below joint 7's origin.
    expected = np.array([DH_A[3] + DH_A[4] + DH_A[6], 0.0,
                         DH_D[0] + DH_D[2] + DH_D[4] - FLANGE_D])
    np.testing.assert_allclose(expected, [0.088, 0.0, 0.926])
    np.testing.assert_allclose(forward_kinematics(np.zeros(7)), expected, atol=1e-12)


@settings(max_examples=30, deadline=None)
@given(angles)
def test_quarter_turn_of_the_base_joint_rotates_the_flange_about_z(q):
    turned = q + np.array([np.pi / 2, 0, 0, 0, 0, 0, 0])
    np.testing.assert_allclose(forward_kinematics(turned), rotation_z(np.pi / 2) @
                               forward_kinematics(q), atol=1e-12)


def test_quarter_turn_of_joint_two_swings_the_arm_about_its_axis():
    # joint 2 sits on the base axis at the shoulder height d1; turning it a quarter turn rotates
    # everything downstream by 90 degrees in the plane normal to its axis, lengths kept
    pivot = np.array([0.0, 0.0, DH_D[0]])
    axis = joint_frames(np.zeros(7))[1, :3, 2]
    before = forward_kinematics(np.zeros(7)) - pivot
    after = forward_kinematics(np.array([0, np.pi / 2, 0, 0, 0, 0, 0])) - pivot
    assert abs(abs(axis[1]) - 1.0) < 1e-12  # the shoulder axis is horizontal, along y
    np.testing.assert_allclose(np.linalg.norm(after), np.linalg.norm(before))
    assert abs(before @ after) < 1e-12
    np.testing.assert_allclose(np.cross(before, after) / np.linalg.norm(before) ** 2,
                               np.sign(np.cross(before, after) @ axis) * axis, atol=1e-12)


@settings(max_examples=30, deadline=None)
@given(angles, st.floats(-3.0, 3.0))
def test_the_flange_lies_on_the_last_joint_axis(q, turn):
    moved = q.copy()
    moved[6] += turn
    np.testing.assert_allclose(forward_kinematics(moved), forward_kinematics(q), atol=1e-12)


def test_batched_over_leading_axes_equals_one_at_a_time():
    rng = np.random.default_rng(0)
    configurations = rng.uniform(JOINT_LOWER, JOINT_UPPER, size=(3, 4, 7))
    batched = forward_kinematics(configurations)
    assert batched.shape == (3, 4, 3)
    for index in np.ndindex(3, 4):
        np.testing.assert_allclose(batched[index], forward_kinematics(configurations[index]))


@settings(max_examples=20, deadline=None)
@given(angles)
def test_jacobian_matches_central_differences(q):
    _, jacobian = forward_kinematics_with_jacobian(q)
    step = 1e-6
    numeric = np.stack([(forward_kinematics(q + step * e) - forward_kinematics(q - step * e))
                        / (2 * step) for e in np.eye(7)], axis=-1)
    np.testing.assert_allclose(jacobian, numeric, atol=1e-8)


def test_joint_limits_are_the_published_ones():
    assert within_joint_limits((JOINT_LOWER + JOINT_UPPER) / 2)
    assert not within_joint_limits(np.zeros(7))  # q4 must stay below -0.0698
    np.testing.assert_allclose(JOINT_UPPER[[0, 1, 3, 5]], [2.8973, 1.7628, -0.0698, 3.7525])
    np.testing.assert_allclose(JOINT_LOWER[[3, 5]], [-3.0718, -0.0175])


@pytest.mark.parametrize("shape", [(6,), (2, 8), ()])
def test_wrong_number_of_joints_is_a_clear_error(shape):
    with pytest.raises(ValueError, match="7 joints"):
        forward_kinematics(np.zeros(shape))
