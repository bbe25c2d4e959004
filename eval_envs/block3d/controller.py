"""Online action post-processing of the 3D worlds: env action (targets) -> bounded end-effector setpoint.

The env action is what a policy outputs and what the datasets store: an end-effector *target* position (m),
a target yaw (rad; roll/pitch fixed top-down) and a gripper command (0 open .. 1 closed). Inside the env,
each control step moves the setpoint a bounded P-step from the *measured* pose toward that target, as the
reference's `Block3DLearningUtils.default_online_action_postproc_fn` does:

* position: step = clip_norm(Kp * (target - ee), 0.4 m/s) * dt with Kp = (30, 30, 10);
* yaw: step = clip(30 * wrap(target - yaw), 10 rad/s) * dt (5 rad/s in the playroom); the error is turned
  the long way round when the short way would run the wrist joint into its limit (a parallel gripper's yaw
  range is about +-2.9 rad, less than a full turn);
* gripper: step = clip(20 * (command - gripper), 150/255 per s) * dt, result clipped to [0, 250/255]
  (the reference works in 0..255 units and clips the setpoint at 250).

Deviation: with dt = 0.1 the reference's gains give Kp * dt = 3, i.e. a setpoint that overshoots the target
3x when close to it. There the operational-space torque controller lagged behind the setpoint, which kept the
loop stable; our joint controller tracks the setpoint within the step, so each axis' step is additionally
capped at that axis' remaining error. Far from the target the motion (speed clip, direction weighted by Kp)
is the reference's; near it the setpoint lands exactly on the target instead of overshooting.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from eval_envs.block3d.robot import ARM_LOWER, ARM_UPPER, wrap_angle

CONTROL_DT = 0.1
POSITION_GAIN = np.array([30.0, 30.0, 10.0])
MAX_LINEAR_SPEED = 0.4  # m/s
YAW_GAIN = 30.0
MAX_YAW_SPEED = 10.0  # rad/s (block and mug worlds)
PLAYROOM_MAX_YAW_SPEED = 5.0  # rad/s
GRIPPER_GAIN = 20.0
MAX_GRIPPER_SPEED = 150.0 / 255.0  # per s
MAX_GRIPPER_SETPOINT = 250.0 / 255.0


@dataclass(frozen=True)
class Setpoint:
    """Where the controller should bring the end effector by the end of the control step."""

    position: np.ndarray
    yaw: float
    gripper: float


def _capped_step(error: np.ndarray, gain: np.ndarray | float, dt: float) -> np.ndarray:
    """gain * error * dt, each component no larger than the error itself (no overshoot)."""
    step = np.asarray(gain) * error * dt
    return np.where(np.abs(step) > np.abs(error), error, step)


def wrist_feasible_yaw_error(yaw_error: float, wrist_joint: float) -> float:
    """Turn the short way unless the wrist (last joint; top-down yaw moves it by -1 rad per rad) would run
    past its limit; then turn the long way round, which it can."""
    margin = 0.1
    low, high = ARM_LOWER[6] + margin, ARM_UPPER[6] - margin
    if low <= wrist_joint - yaw_error <= high:
        return yaw_error
    other = yaw_error - np.sign(yaw_error) * 2 * np.pi
    return float(other) if low <= wrist_joint - other <= high else yaw_error


def p_step_setpoint(
    target_position: np.ndarray,
    target_yaw: float,
    gripper_command: float,
    ee_position: np.ndarray,
    ee_yaw: float,
    gripper_state: float,
    max_yaw_speed: float = MAX_YAW_SPEED,
    dt: float = CONTROL_DT,
    wrist_joint: float | None = None,
) -> Setpoint:
    """The reference's clipped P-step from the measured pose toward the action's targets.

    The yaw error is the wrapped (shortest) one, except when `wrist_joint` is given and turning that way
    would drive the wrist into its joint limit (`wrist_feasible_yaw_error`).
    """
    position_step = _capped_step(np.asarray(target_position) - ee_position, POSITION_GAIN, dt)
    norm = float(np.linalg.norm(position_step))
    max_norm = MAX_LINEAR_SPEED * dt
    if norm > max_norm:
        position_step *= max_norm / norm
    yaw_error = float(wrap_angle(target_yaw - ee_yaw))
    if wrist_joint is not None:
        yaw_error = wrist_feasible_yaw_error(yaw_error, wrist_joint)
    yaw_step = float(np.clip(_capped_step(np.array(yaw_error), YAW_GAIN, dt), -max_yaw_speed * dt, max_yaw_speed * dt))
    gripper_error = float(gripper_command - gripper_state)
    gripper_step = float(
        np.clip(_capped_step(np.array(gripper_error), GRIPPER_GAIN, dt), -MAX_GRIPPER_SPEED * dt, MAX_GRIPPER_SPEED * dt)
    )
    return Setpoint(
        position=ee_position + position_step,
        yaw=ee_yaw + yaw_step,
        gripper=float(np.clip(gripper_state + gripper_step, 0.0, MAX_GRIPPER_SETPOINT)),
    )
