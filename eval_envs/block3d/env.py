"""The pybullet play worlds with one object: Block3D-Flat, Block3D-Platforms, Mug3D-Platforms.

`Bullet3DPlayEnv` is the shared machinery (also the base of `Playroom3DEnv`): a private pybullet DIRECT
client, the Panda with its controller, a seeded scene layout, stepping, observations, contact, exact
snapshots and TinyRenderer rendering.

Spaces (float32):

* action (5): target end-effector position (m), target yaw (rad), gripper command (0 open .. 1 closed); the
  env clips it to `action_space` and applies the reference's P-step (`controller.py`);
* `agent_pos` (15): ee position, ee velocity, ee orientation (xyz Euler, roll in [0, 2pi) so the top-down
  roll pi does not wrap), ee angular velocity, gripper state (0 open .. 1 closed), left/right finger contact
  with a manipulable body;
* `environment_state` (15): object position, velocity, orientation (xyz Euler), angular velocity, size (its
  bounding-box extents in its own frame; for the mug, handle included).

`info["contact"]`: some robot link touched the object during one of the step's physics sub-steps (at reset:
touches it now).

Exact snapshots: `reset` always rebuilds the whole simulation from a `SceneLayout` (after
`resetSimulation`), so a world is a pure function of (layout, actions since reset). `get_state()` records
exactly that and `set_state()` rebuilds and replays - exact by construction, across env instances and
processes (the snapshot is a small picklable record), at the cost of replaying the actions since the reset
(a snapshot taken right after `reset`, as the evaluation does, replays nothing). pybullet's in-memory
saveState/restoreState reproduced trajectories in our checks too, but its state ids live in one client and
die with the rebuild every reset does. A set_state to the current trajectory's own state is a no-op.

Determinism: same seed + same actions give the same trajectory bit for bit in fresh instances (DIRECT
client per env, deterministic overlapping pairs, no wall-clock or thread dependence); the reset-time IK runs
in a second, kinematics-only client so it never touches the simulation's command stream. Without a render
mode the scene is built without visual meshes (5x faster resets); this does not change the physics.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np
import pybullet as p

from eval_envs.base import PlayEnv, Primitive
from eval_envs.block3d import scene
from eval_envs.block3d.controller import CONTROL_DT, MAX_YAW_SPEED, p_step_setpoint
from eval_envs.block3d.robot import (
    LEFT_FINGER_LINK,
    NEUTRAL_YAW,
    REST_ARM_Q,
    RIGHT_FINGER_LINK,
    PandaRobot,
    pybullet_data_path,
    top_down_quaternion,
)

AGENT_POS_NAMES = (
    "ee_position_x", "ee_position_y", "ee_position_z",
    "ee_velocity_x", "ee_velocity_y", "ee_velocity_z",
    "ee_orientation_roll", "ee_orientation_pitch", "ee_orientation_yaw",
    "ee_angular_velocity_x", "ee_angular_velocity_y", "ee_angular_velocity_z",
    "gripper_state", "finger_left_contact", "finger_right_contact",
)  # fmt: skip
OBJECT_STATE_NAMES = (
    "object_position_x", "object_position_y", "object_position_z",
    "object_velocity_x", "object_velocity_y", "object_velocity_z",
    "object_orientation_roll", "object_orientation_pitch", "object_orientation_yaw",
    "object_angular_velocity_x", "object_angular_velocity_y", "object_angular_velocity_z",
    "object_size_x", "object_size_y", "object_size_z",
)  # fmt: skip
ACTION_NAMES = ("target_ee_position_x", "target_ee_position_y", "target_ee_position_z", "target_ee_yaw", "gripper_command")

#: Slices of `environment_state`.
OBJECT_POSITION = slice(0, 3)
OBJECT_VELOCITY = slice(3, 6)
OBJECT_EULER = slice(6, 9)
OBJECT_ANGULAR_VELOCITY = slice(9, 12)
OBJECT_SIZE = slice(12, 15)

ROBOT_START_HEIGHT = 0.35  # ee z at reset, above the table (reference)
SETTLE_PHYSICS_STEPS = 24  # 0.1 s of settling after building, robot holding its pose


@dataclass(frozen=True)
class ObjectLayout:
    kind: str  # "block" or "mug"
    size: tuple[float, float, float]  # extents in the object frame (m)
    mass: float
    position: tuple[float, float, float]
    quaternion: tuple[float, float, float, float]
    mug_scale: float | None = None


@dataclass(frozen=True)
class SceneLayout:
    """Everything a reset draws at random; `Bullet3DPlayEnv._build` turns it into a simulation."""

    arm_q: tuple[float, ...]
    gripper: float
    obj: ObjectLayout
    #: Extra joint positions of the playroom (drawer, cabinet); empty elsewhere.
    articulation_q: tuple[float, ...] = ()


@dataclass(frozen=True)
class Bullet3DSnapshot:
    """`get_state()` result: the reset layout and every (clipped) action since that reset."""

    env_class: str
    layout: SceneLayout
    actions: np.ndarray = field(compare=False)  # (T, action_dim) float32, read-only

    def __eq__(self, other: object) -> bool:
        return (
            isinstance(other, Bullet3DSnapshot)
            and self.env_class == other.env_class
            and self.layout == other.layout
            and self.actions.shape == other.actions.shape
            and bool(np.array_equal(self.actions, other.actions))
        )

    __hash__ = None  # type: ignore[assignment]


class Bullet3DPlayEnv(PlayEnv):
    """Shared pybullet machinery of the 3D play worlds (one manipulable object, optional edge platforms)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}
    fps = 10
    max_contact_len = 100
    agent_pos_names = AGENT_POS_NAMES
    environment_state_names = OBJECT_STATE_NAMES
    action_names = ACTION_NAMES
    primitive_names: tuple[str, ...] = ()

    #: "block" or "mug".
    object_kind = "block"
    with_platforms = False
    #: Object start xy ~ U(+-fraction) x half the play surface (reference: 0.7 flat, 0.5 with platforms).
    start_fraction = 0.7
    max_yaw_speed = MAX_YAW_SPEED

    def __init__(self, render_mode: str | None = None, render_width: int = 256, render_height: int = 256):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"unsupported render_mode {render_mode!r}")
        self.render_mode = render_mode
        self.render_width = int(render_width)
        self.render_height = int(render_height)
        self.camera = scene.Camera()
        self.client = p.connect(p.DIRECT)
        p.setAdditionalSearchPath(pybullet_data_path(), physicsClientId=self.client)
        self._closed = False
        low = np.array([scene.SURFACE.low[0] - 0.05, scene.SURFACE.low[1] - 0.05, 0.005, -np.pi, 0.0], np.float32)
        high = np.array([scene.SURFACE.high[0] + 0.05, scene.SURFACE.high[1] + 0.05, 0.45, np.pi, 1.0], np.float32)
        self.action_space = gym.spaces.Box(low, high, dtype=np.float32)
        self.observation_space = gym.spaces.Dict(
            {
                "agent_pos": gym.spaces.Box(-np.inf, np.inf, (len(self.agent_pos_names),), np.float32),
                "environment_state": gym.spaces.Box(-np.inf, np.inf, (len(self.environment_state_names),), np.float32),
            }
        )
        self.goal_environment_state = None
        self.layout: SceneLayout | None = None
        self._actions: list[np.ndarray] = []
        self.robot: PandaRobot | None = None
        self.object_id = -1
        self.table_id = -1
        self.wall_ids: list[int] = []
        self.platform_ids: list[int] = []
        self._ghost_id = -1
        self._last_contact = False

    # ------------------------------------------------------------------ layout and build
    @property
    def platforms(self) -> tuple[scene.Platform, ...]:
        return scene.edge_platforms() if self.with_platforms else ()

    @property
    def floor(self) -> scene.Rect:
        return scene.floor_rect(self.with_platforms)

    def floor_region_at(self, position: np.ndarray) -> scene.Rect | None:
        """The table-height region an object at `position` may be pushed around in (None: not on it)."""
        return self.floor if self.floor.contains(position) else None

    def static_obstacle_ids(self, exclude_platform: scene.Platform | None = None) -> list[int]:
        """Fixed bodies an object can be pushed against (walls, platforms other than its own)."""
        return self.wall_ids + [b for b, pf in zip(self.platform_ids, self.platforms) if pf is not exclude_platform]

    def object_start_region(self) -> scene.Rect:
        half = scene.SURFACE.size / 2 * self.start_fraction
        c = scene.SURFACE.center
        return scene.Rect(tuple(c - half), tuple(c + half))

    def _sample_object(self, rng: np.random.Generator) -> ObjectLayout:
        region = self.object_start_region()
        if self.object_kind == "mug":
            mug_scale = float(rng.uniform(0.05, 0.09))
            s = scene.mug_global_scaling(mug_scale)
            size = tuple(float(v) for v in scene.MUG_UNIT_EXTENTS * s)
            mass = float(rng.uniform(0.01, 0.05))
            yaw = float(rng.uniform(-np.pi, np.pi))  # full orientation range ("fo" in the mug dataset name)
            z = scene.TABLE_TOP_Z - scene.MUG_UNIT_BOTTOM * s
            # keep the whole mug (with handle) on the floor: margin = its horizontal reach from the frame origin
            margin = (scene.MUG_UNIT_EXTENTS[1] - scene.MUG_UNIT_RADIUS) * s + 0.005
        else:
            mug_scale = None
            size = tuple(float(v) for v in rng.uniform(0.025, 0.055, 3))
            mass = float(rng.uniform(0.05, 0.15))
            yaw = float(rng.uniform(-np.pi / 4, np.pi / 4))
            z = scene.TABLE_TOP_Z + size[2] / 2
            margin = float(np.hypot(size[0], size[1]) / 2 + 0.005)
        floor = self.floor
        low = np.maximum(np.array(region.low), np.array(floor.low) + margin)
        high = np.minimum(np.array(region.high), np.array(floor.high) - margin)
        xy = rng.uniform(low, high)
        quat = tuple(float(v) for v in p.getQuaternionFromEuler((0.0, 0.0, yaw)))
        return ObjectLayout(self.object_kind, size, mass, (float(xy[0]), float(xy[1]), float(z)), quat, mug_scale)

    def _sample_robot_start(self, rng: np.random.Generator) -> tuple[tuple[float, ...], float]:
        """Reference `--randomize_robot_start`: ee xy uniform over the object start region, 0.35 m up."""
        region = self.object_start_region()
        xy = rng.uniform(region.low, region.high)
        target = np.array([xy[0], xy[1], scene.TABLE_TOP_Z + ROBOT_START_HEIGHT])
        arm_q = self._kinematics_robot().solve_ik(target, top_down_quaternion(NEUTRAL_YAW), REST_ARM_Q)
        return tuple(float(q) for q in arm_q), 0.0

    def _kinematics_robot(self) -> PandaRobot:
        """A Panda in a private kinematics-only client, for reset-time IK (keeps the sim's command stream clean)."""
        if getattr(self, "_ik_robot", None) is None:
            self._ik_client = p.connect(p.DIRECT)
            p.setAdditionalSearchPath(pybullet_data_path(), physicsClientId=self._ik_client)
            self._ik_robot = PandaRobot(self._ik_client, visuals=False)
        return self._ik_robot

    def _sample_layout(self, rng: np.random.Generator) -> SceneLayout:
        obj = self._sample_object(rng)
        arm_q, gripper = self._sample_robot_start(rng)
        return SceneLayout(arm_q=arm_q, gripper=gripper, obj=obj)

    def _build(self, layout: SceneLayout) -> None:
        """(Re)create the whole simulation for `layout`; deterministic given the layout."""
        client = self.client
        p.resetSimulation(physicsClientId=client)
        scene.configure_physics(client)
        visuals = self.render_mode is not None  # visual meshes only matter to TinyRenderer (and cost 80 ms)
        self.robot = PandaRobot(client, visuals=visuals)
        self.table_id, self.wall_ids = scene.build_table(client, self.robot.body)
        self.platform_ids = scene.build_platforms(client, self.robot.body) if self.with_platforms else []
        obj = layout.obj
        if obj.kind == "mug":
            self.object_id = scene.create_mug(client, obj.mug_scale, obj.mass, obj.position, obj.quaternion, visuals)
        else:
            self.object_id = scene.create_block(client, np.array(obj.size), obj.mass, obj.position, obj.quaternion)
        self._build_extras(layout)
        self._ghost_id = scene.create_ghost(client, obj.kind, np.array(obj.size), obj.mug_scale) if visuals else -1
        self.robot.reset(np.array(layout.arm_q), layout.gripper)
        for _ in range(SETTLE_PHYSICS_STEPS):
            self.robot.apply_motors(1.0)
            self._before_physics_step()
            p.stepSimulation(physicsClientId=client)
        self.layout = layout
        self._actions = []
        self._last_contact = self._touching_interactive_bodies()

    def _build_extras(self, layout: SceneLayout) -> None:
        """Hook for worlds with more bodies (the playroom)."""

    def _before_physics_step(self) -> None:
        """Hook run before every physics step (the playroom's button latches)."""

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        self._build(self._sample_layout(self.np_random))
        return self._observation(), {"contact": self._last_contact}

    def step(self, action: np.ndarray):
        if self.layout is None:
            raise RuntimeError("call reset() before step()")
        action = np.clip(np.asarray(action, dtype=np.float32).reshape(self.action_space.shape),
                         self.action_space.low, self.action_space.high)
        contact = self._apply_action(action)
        self._actions.append(action.copy())
        return self._observation(), 0.0, False, False, {"contact": contact}

    def _apply_action(self, action: np.ndarray) -> bool:
        robot = self.robot
        ee = robot.end_effector_state()
        setpoint = p_step_setpoint(
            action[:3].astype(np.float64), float(action[3]), float(action[4]),
            ee.position, ee.yaw, ee.gripper, max_yaw_speed=self.max_yaw_speed, wrist_joint=float(robot.arm_q()[6]),
        )
        robot.plan_step(setpoint.position, top_down_quaternion(setpoint.yaw), setpoint.gripper, CONTROL_DT)
        n_sub = int(round(CONTROL_DT / scene.PHYSICS_DT))
        contact = False
        for k in range(n_sub):
            robot.apply_motors((k + 1) / n_sub)
            self._before_physics_step()
            p.stepSimulation(physicsClientId=self.client)
            contact = contact or self._touching_interactive_bodies()
        self._last_contact = self._touching_interactive_bodies()
        return bool(contact)

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            p.disconnect(physicsClientId=self.client)
            if getattr(self, "_ik_robot", None) is not None:
                p.disconnect(physicsClientId=self._ik_client)
                self._ik_robot = None

    # ------------------------------------------------------------------ contact
    def interactive_body_ids(self) -> list[int]:
        """Bodies whose contact with the robot counts as interaction."""
        return [self.object_id]

    def _touching_interactive_bodies(self) -> bool:
        body = self.robot.body
        return any(
            len(p.getContactPoints(bodyA=body, bodyB=other, physicsClientId=self.client)) > 0
            for other in self.interactive_body_ids()
        )

    def finger_contacts(self, bodies: list[int] | None = None) -> tuple[bool, bool]:
        """(left, right): each finger touches one of `bodies` (default: the interactive bodies)."""
        bodies = self.interactive_body_ids() if bodies is None else bodies
        out = []
        for link in (LEFT_FINGER_LINK, RIGHT_FINGER_LINK):
            out.append(
                any(
                    len(p.getContactPoints(bodyA=self.robot.body, bodyB=b, linkIndexA=link, physicsClientId=self.client))
                    > 0
                    for b in bodies
                )
            )
        return out[0], out[1]

    def object_touches(self, body_ids: list[int]) -> bool:
        return any(
            len(p.getContactPoints(bodyA=self.object_id, bodyB=b, physicsClientId=self.client)) > 0 for b in body_ids
        )

    # ------------------------------------------------------------------ observations
    def object_pose(self) -> tuple[np.ndarray, np.ndarray]:
        pos, quat = p.getBasePositionAndOrientation(self.object_id, physicsClientId=self.client)
        return np.array(pos), np.array(quat)

    def object_state(self) -> np.ndarray:
        pos, quat = self.object_pose()
        lin, ang = p.getBaseVelocity(self.object_id, physicsClientId=self.client)
        euler = p.getEulerFromQuaternion(quat)
        return np.concatenate([pos, lin, euler, ang, np.array(self.layout.obj.size)])

    def environment_state(self) -> np.ndarray:
        return self.object_state()

    def agent_state(self) -> np.ndarray:
        ee = self.robot.end_effector_state()
        left, right = self.finger_contacts()
        return np.concatenate(
            [ee.position, ee.velocity, ee.euler, ee.angular_velocity, [ee.gripper, float(left), float(right)]]
        )

    def _observation(self) -> dict[str, np.ndarray]:
        return {
            "agent_pos": self.agent_state().astype(np.float32),
            "environment_state": self.environment_state().astype(np.float32),
        }

    # ------------------------------------------------------------------ snapshots
    def get_state(self) -> Bullet3DSnapshot:
        actions = np.array(self._actions, dtype=np.float32).reshape(len(self._actions), self.action_space.shape[0])
        actions.setflags(write=False)
        return Bullet3DSnapshot(type(self).__name__, self.layout, actions)

    def set_state(self, state: Bullet3DSnapshot) -> dict[str, np.ndarray]:
        if not isinstance(state, Bullet3DSnapshot) or state.env_class != type(self).__name__:
            raise TypeError(f"not a {type(self).__name__} snapshot: {type(state)}")
        if not (state.layout == self.layout and state == self.get_state()):
            self._build(state.layout)
            for action in state.actions:
                self._apply_action(np.array(action, dtype=np.float32))
                self._actions.append(np.array(action, dtype=np.float32))
        return self._observation()

    # ------------------------------------------------------------------ rendering
    def render(self) -> np.ndarray | None:
        if self.render_mode != "rgb_array":  # (the scene was built without visual meshes)
            return None
        self._place_goal_markers()
        return self.camera.render(self.client, self.render_width, self.render_height)

    def _place_goal_markers(self) -> None:
        goal = self.goal_environment_state
        if goal is None:
            p.resetBasePositionAndOrientation(self._ghost_id, scene.GHOST_PARKING, (0, 0, 0, 1), physicsClientId=self.client)
            return
        goal = np.asarray(goal, dtype=np.float64)
        quat = p.getQuaternionFromEuler(goal[OBJECT_EULER])
        p.resetBasePositionAndOrientation(self._ghost_id, goal[OBJECT_POSITION].tolist(), quat, physicsClientId=self.client)

    # ------------------------------------------------------------------ primitives and success
    def sample_primitive(
        self, rng: np.random.Generator, name: str | None = None, retreat: bool = True
    ) -> Primitive | None:
        from eval_envs.block3d.primitives import sample_from_families

        return sample_from_families(self, self.primitive_families(), rng, name=name, retreat=retreat)

    def primitive_families(self) -> list:
        raise NotImplementedError

    def primitive_effect_achieved(self, name: str, start_state: np.ndarray, end_state: np.ndarray) -> bool:
        """Whether a finished primitive `name` did what its name says (between two `environment_state`s)."""
        from eval_envs.block3d.primitives import effect_achieved

        return effect_achieved(name, start_state, end_state)

    def success_score(self, primitive_name: str, environment_state: np.ndarray, goal: np.ndarray) -> float:
        from eval_envs.block3d.success import success_score

        return success_score(primitive_name, environment_state, goal)

    def is_object_upright(self, max_tilt_deg: float = 20.0) -> bool:
        """Block: resting on any face; mug: standing on its bottom."""
        _, quat = self.object_pose()
        rot = np.array(p.getMatrixFromQuaternion(quat)).reshape(3, 3)
        if self.layout.obj.kind == "mug":
            return bool(rot[2, 2] > np.cos(np.deg2rad(max_tilt_deg)))
        return bool(np.max(np.abs(rot[2, :])) > np.cos(np.deg2rad(max_tilt_deg)))



class Block3DFlatEnv(Bullet3DPlayEnv):
    """Block3D-Flat: one random block on a walled table; push in 4 directions and top-rotate both ways."""

    object_kind = "block"
    with_platforms = False
    start_fraction = 0.7
    primitive_names = (
        "push_forward", "push_backward", "push_left", "push_right", "top_rotate_left", "top_rotate_right",
    )  # fmt: skip

    def primitive_families(self) -> list:
        from eval_envs.block3d.primitives import PushFamily, TopRotateFamily

        return [PushFamily(weight=1.0), TopRotateFamily(weight=1.0, prefix="top_rotate")]


class Block3DPlatformsEnv(Bullet3DPlayEnv):
    """Block3D-Platforms: Block3D-Flat plus 4 edge platforms; push in 4 directions and lift-place in 4."""

    object_kind = "block"
    with_platforms = True
    start_fraction = 0.5
    primitive_names = (
        "push_forward", "push_backward", "push_left", "push_right",
        "lift_forward", "lift_backward", "lift_left", "lift_right",
    )  # fmt: skip

    def primitive_families(self) -> list:
        from eval_envs.block3d.primitives import LiftPlaceFamily, PushFamily

        return [PushFamily(weight=1.0), LiftPlaceFamily(weight=0.5)]


class Mug3DPlatformsEnv(Bullet3DPlayEnv):
    """Mug3D-Platforms: a random `pybullet_data` mug instead of the block; push, mug-rotate and lift-place."""

    object_kind = "mug"
    with_platforms = True
    start_fraction = 0.45  # reference: +-0.45 of the half surface on the platform env
    primitive_names = (
        "push_forward", "push_backward", "push_left", "push_right", "mug_rotate_left", "mug_rotate_right",
        "lift_forward", "lift_backward", "lift_left", "lift_right",
    )  # fmt: skip

    def primitive_families(self) -> list:
        from eval_envs.block3d.primitives import LiftPlaceFamily, PushFamily, TopRotateFamily

        return [PushFamily(weight=1.0), TopRotateFamily(weight=1.0, prefix="mug_rotate"), LiftPlaceFamily(weight=1.5)]
