"""The Franka Panda of the 3D play worlds and its joint-space end-effector controller.

Control scheme (why not the reference's operational-space torque controller): the reference recomputes an
OSC torque law at every physics sub-step with 40 solver sub-steps x 40 iterations per 0.02 s, which needs
tiny time steps to stay stable and costs far more than this project's budget (>= 150 control steps/s on one
core). Here each 10 Hz control step

1. turns the env action into an end-effector setpoint with the reference's P-step (`controller.py`);
2. solves one damped-least-squares differential-IK step at the measured joint configuration
   (`dq = J^+ [dx, dtheta] + N (q_posture - q) k`, proper null-space projection, joint-speed limits), so a
   setpoint at most 4 cm / 1 rad away maps to a joint target without the bias of pybullet's own IK
   null-space heuristic;
3. drives the 7 arm joints with pybullet POSITION_CONTROL motors along a straight joint-space ramp from the
   measured to the target configuration (position + velocity feed-forward), with the Panda's per-joint torque
   limits (87 N m shoulder/elbow, 12 N m wrist) as motor force bounds. Contact forces on objects are thereby
   bounded by realistic joint torques, and pybullet's velocity-level motors stay stable at large time steps.

The gripper is one scalar: 0 = open (8 cm between the fingers), 1 = closed. Both fingers are position-driven
to the same opening with a bounded force; when they close on an object they squeeze with that force.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as p
import pybullet_data

#: Robot base position (the reference's (0.4, 0.5, 0), on the table plane).
ROBOT_BASE_POSITION = (0.4, 0.5, 0.0)
#: Rest pose of the 7 arm joints (the reference's). The last joint sits mid-range, so the top-down gripper can
#: turn about +-2.9 rad either way from its neutral yaw.
REST_ARM_Q = (-np.pi / 2, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, 0.0)
ARM_JOINTS = (0, 1, 2, 3, 4, 5, 6)
FINGER_JOINTS = (9, 10)
LEFT_FINGER_LINK = 9
RIGHT_FINGER_LINK = 10
#: `panda_grasptarget`: the point between the fingertips. "End effector" means this link everywhere.
TIP_LINK = 11
ARM_LOWER = np.array([-2.9671, -1.8326, -2.9671, -3.1416, -2.9671, -0.0873, -2.9671])
ARM_UPPER = np.array([2.9671, 1.8326, 2.9671, 0.0, 2.9671, 3.8223, 2.9671])
#: Panda joint torque limits (N m), used as the position motors' force bounds.
ARM_MAX_TORQUE = np.array([87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0])
#: Panda joint speed limits (rad/s).
ARM_MAX_SPEED = np.array([2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61])
FINGER_MAX_OPENING = 0.04  # per finger (m)
FINGER_MAX_FORCE = 40.0  # N per finger
#: Top-down end-effector orientation (roll, pitch) of the block and mug worlds.
TOP_DOWN_ROLL_PITCH = (np.pi, 0.0)
#: Yaw of the top-down gripper at the rest pose (for this URDF's hand frame); primitives pick grasp yaws within
#: +-pi/2 of it (a parallel gripper is symmetric under yaw + pi).
NEUTRAL_YAW = -np.pi / 4

# Motor and IK tuning.
_POSITION_GAIN = 0.3
_VELOCITY_GAIN = 1.0
_IK_DAMPING = 0.02
_POSTURE_GAIN = 0.05


def wrap_angle(angle: float | np.ndarray) -> float | np.ndarray:
    """Wrap to [-pi, pi)."""
    return (np.asarray(angle) + np.pi) % (2 * np.pi) - np.pi


def quat_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product of xyzw quaternions."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return np.array(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ]
    )


def quat_conjugate(q: np.ndarray) -> np.ndarray:
    return np.array([-q[0], -q[1], -q[2], q[3]])


def rotation_vector_between(q_from: np.ndarray, q_to: np.ndarray) -> np.ndarray:
    """World-frame rotation vector r with exp(r) * q_from = q_to (xyzw quaternions)."""
    dq = quat_multiply(np.asarray(q_to, dtype=float), quat_conjugate(np.asarray(q_from, dtype=float)))
    if dq[3] < 0:
        dq = -dq
    sin_half = np.linalg.norm(dq[:3])
    if sin_half < 1e-12:
        return np.zeros(3)
    angle = 2.0 * np.arctan2(sin_half, dq[3])
    return dq[:3] / sin_half * angle


def top_down_quaternion(yaw: float) -> np.ndarray:
    return np.array(p.getQuaternionFromEuler((TOP_DOWN_ROLL_PITCH[0], TOP_DOWN_ROLL_PITCH[1], float(yaw))))


@dataclass
class EndEffectorState:
    """Measured state of the robot's end effector (the fingertip centre) and gripper."""

    position: np.ndarray  # (3,) m
    velocity: np.ndarray  # (3,) m/s
    quaternion: np.ndarray  # (4,) xyzw
    angular_velocity: np.ndarray  # (3,) rad/s
    gripper: float  # 0 open .. 1 closed, from the finger opening

    @property
    def euler(self) -> np.ndarray:
        """xyz Euler angles (pybullet convention) with roll in [0, 2pi): top-down (pi, 0, yaw) is far from the wrap."""
        roll, pitch, yaw = p.getEulerFromQuaternion(self.quaternion)
        return np.array([roll % (2 * np.pi), pitch, yaw])

    @property
    def yaw(self) -> float:
        return float(p.getEulerFromQuaternion(self.quaternion)[2])


class PandaRobot:
    """A fixed-base Panda in one pybullet client, with the joint-space end-effector controller."""

    def __init__(
        self, client: int, base_position: tuple[float, float, float] = ROBOT_BASE_POSITION, visuals: bool = True
    ):
        """`visuals=False` skips the visual meshes (5x faster to load; nothing to render then)."""
        self.client = client
        self.body = p.loadURDF(
            "franka_panda/panda.urdf",
            base_position,
            (0.0, 0.0, 0.0, 1.0),
            useFixedBase=True,
            flags=0 if visuals else p.URDF_IGNORE_VISUAL_SHAPES,
            physicsClientId=client,
        )
        self.posture_q = np.array(REST_ARM_Q)
        for link in (LEFT_FINGER_LINK, RIGHT_FINGER_LINK):
            p.changeDynamics(
                self.body, link, lateralFriction=1.0, spinningFriction=0.01, frictionAnchor=True,
                physicsClientId=client,
            )
        self._q_target = np.array(REST_ARM_Q)
        self._q_start = np.array(REST_ARM_Q)
        self._dq_per_s = np.zeros(7)
        self._finger_target = FINGER_MAX_OPENING

    # --- state -------------------------------------------------------------------------------------------
    def reset(self, arm_q: np.ndarray, gripper: float) -> None:
        """Teleport to a joint configuration at rest, motors holding it."""
        arm_q = np.asarray(arm_q, dtype=float)
        for joint, q in zip(ARM_JOINTS, arm_q):
            p.resetJointState(self.body, joint, float(q), 0.0, physicsClientId=self.client)
        opening = (1.0 - gripper) * FINGER_MAX_OPENING
        for joint in FINGER_JOINTS:
            p.resetJointState(self.body, joint, opening, 0.0, physicsClientId=self.client)
        self._q_start = arm_q.copy()
        self._q_target = arm_q.copy()
        self._dq_per_s = np.zeros(7)
        self._finger_target = opening
        self.apply_motors(1.0)

    def arm_q(self) -> np.ndarray:
        states = p.getJointStates(self.body, ARM_JOINTS, physicsClientId=self.client)
        return np.array([s[0] for s in states])

    def finger_q(self) -> np.ndarray:
        states = p.getJointStates(self.body, FINGER_JOINTS, physicsClientId=self.client)
        return np.array([s[0] for s in states])

    def gripper_state(self) -> float:
        """0 = fully open, 1 = fully closed."""
        return float(1.0 - self.finger_q().sum() / (2 * FINGER_MAX_OPENING))

    def end_effector_state(self) -> EndEffectorState:
        link = p.getLinkState(
            self.body, TIP_LINK, computeLinkVelocity=1, computeForwardKinematics=1, physicsClientId=self.client
        )
        return EndEffectorState(
            position=np.array(link[4]),
            velocity=np.array(link[6]),
            quaternion=np.array(link[5]),
            angular_velocity=np.array(link[7]),
            gripper=self.gripper_state(),
        )

    def tip_pose(self) -> tuple[np.ndarray, np.ndarray]:
        link = p.getLinkState(self.body, TIP_LINK, computeForwardKinematics=1, physicsClientId=self.client)
        return np.array(link[4]), np.array(link[5])

    # --- control -----------------------------------------------------------------------------------------
    def _differential_ik(self, q: np.ndarray, target_position: np.ndarray, target_quaternion: np.ndarray) -> np.ndarray:
        """One damped-least-squares step dq from configuration q (the body must be at q) toward the target pose."""
        tip_position, tip_quaternion = self.tip_pose()
        error = np.concatenate(
            [np.asarray(target_position) - tip_position, rotation_vector_between(tip_quaternion, target_quaternion)]
        )
        all_q = list(q) + list(self.finger_q())
        zeros = [0.0] * len(all_q)
        linear, angular = p.calculateJacobian(
            self.body, TIP_LINK, (0.0, 0.0, 0.0), all_q, zeros, zeros, physicsClientId=self.client
        )
        jacobian = np.vstack([np.asarray(linear)[:, :7], np.asarray(angular)[:, :7]])
        jjt = jacobian @ jacobian.T
        damped_pinv = jacobian.T @ np.linalg.inv(jjt + (_IK_DAMPING**2) * np.eye(6))
        dq = damped_pinv @ error
        # posture task in the exact null space (an undamped projector: no leak into the end-effector pose)
        null_space = np.eye(7) - np.linalg.pinv(jacobian, rcond=1e-4) @ jacobian
        dq += null_space @ (_POSTURE_GAIN * (self.posture_q - q))
        return dq

    def solve_ik(
        self, target_position: np.ndarray, target_quaternion: np.ndarray, initial_q, iterations: int = 200
    ) -> np.ndarray:
        """Kinematic IK by iterated DLS steps (teleports this robot; for reset-time use in a scratch client)."""
        q = np.array(initial_q, dtype=float)
        for _ in range(iterations):
            for joint, qi in zip(ARM_JOINTS, q):
                p.resetJointState(self.body, joint, float(qi), 0.0, physicsClientId=self.client)
            dq = self._differential_ik(q, target_position, target_quaternion)
            scale = np.max(np.abs(dq)) / 0.2
            if scale > 1.0:
                dq /= scale
            q = np.clip(q + dq, ARM_LOWER + 0.01, ARM_UPPER - 0.01)
            if np.max(np.abs(dq)) < 1e-7:
                break
        return q

    def plan_step(
        self, target_position: np.ndarray, target_quaternion: np.ndarray, gripper_setpoint: float, duration: float
    ) -> None:
        """Set the joint-space ramp of the coming control step toward an end-effector setpoint."""
        q = self.arm_q()
        dq = self._differential_ik(q, target_position, target_quaternion)
        max_dq = ARM_MAX_SPEED * duration
        scale = np.max(np.abs(dq) / max_dq)
        if scale > 1.0:
            dq /= scale
        q_target = np.clip(q + dq, ARM_LOWER + 0.01, ARM_UPPER - 0.01)
        self._q_start = q
        self._q_target = q_target
        self._dq_per_s = (q_target - q) / duration
        self._finger_target = float(np.clip(1.0 - gripper_setpoint, 0.0, 1.0) * FINGER_MAX_OPENING)

    def apply_motors(self, fraction: float) -> None:
        """Motor commands for the sub-step ending at `fraction` (0..1] of the control step."""
        q_cmd = self._q_start + fraction * (self._q_target - self._q_start)
        p.setJointMotorControlArray(
            self.body,
            ARM_JOINTS,
            p.POSITION_CONTROL,
            targetPositions=q_cmd.tolist(),
            targetVelocities=self._dq_per_s.tolist(),
            forces=ARM_MAX_TORQUE.tolist(),
            positionGains=[_POSITION_GAIN] * 7,
            velocityGains=[_VELOCITY_GAIN] * 7,
            physicsClientId=self.client,
        )
        p.setJointMotorControlArray(
            self.body,
            FINGER_JOINTS,
            p.POSITION_CONTROL,
            targetPositions=[self._finger_target] * 2,
            forces=[FINGER_MAX_FORCE] * 2,
            positionGains=[0.2] * 2,
            velocityGains=[1.0] * 2,
            physicsClientId=self.client,
        )


def pybullet_data_path() -> str:
    return pybullet_data.getDataPath()
