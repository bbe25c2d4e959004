"""Scripted primitives of the 3D worlds (reference `ReachMoveRetreatPrimitive` and its subclasses, §3.3).

Every primitive is a `StagedPrimitive`: a readable list of `Stage`s (rise -> reach -> motion -> wait ->
retreat), each a target end-effector pose + gripper command held until a completion test passes or the
stage times out. `act()` returns exactly the env action (the targets); the env's P-step turns it into a
bounded motion, so data actions are what a learned policy has to output ("uniform velocity" mode of the
reference: each motion is one setpoint, servoed with the online P-law; reach/motion time out after 40 steps,
the whole primitive after 120).

Randomisation follows the reference (no injected noise): motion steps randint(10, 25) x speed U(0.075, 0.15)
m/s, retreat steps randint(5, 12), push axis random (biased on platforms) with the side biased 0.75/0.25
toward the table centre, standoff 1.3 x the object extent, top-rotation at 7.5 x speed rad/s (resampled
until >= 15 deg and bounded by the wrist's yaw range), lift targets sampled with a softmax over the platform
distances (from a platform: the table centre +- 30 % of the half extent), lift height platform + h/2 +
U(0.05, 0.1) + 0.1 m. Deviations (all for reliability in this simulator): push distances are clipped so
the object stays on its support surface and the free travel to first contact is found by ray casts, pushes
are made low on the object (fingertips ~6 mm above its support) so tall blocks slide instead of tipping,
approaches go through a waypoint above the target, a reach that cannot get to its pre-contact pose ends the
primitive (`Stage.required`), grasps close until the fingers stand at the object's width and releases open
until they no longer touch it, lift targets are placed so the object's footprint fits its platform, and
pushes back off 3 cm before retreating. Mug pushes (the reference mug world had none; it pulled the mug by
its handle) go through the cup's axis with the handle ahead, fully closed fingers, at the sampled speed (a
moving setpoint) and only on the floor - otherwise the light cup spins off the fingers or hooks its handle.

Direction names follow the reference's world axes: right = +x, left = -x, forward = +y, backward = -y.
Rotation names: `*_rotate_left` = counter-clockwise seen from above (+yaw), `*_rotate_right` = clockwise.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable

import numpy as np
import pybullet as p

from eval_envs.base import Primitive
from eval_envs.block3d import scene
from eval_envs.block3d.controller import MAX_GRIPPER_SETPOINT
from eval_envs.block3d.robot import NEUTRAL_YAW, ROBOT_BASE_POSITION, wrap_angle

if TYPE_CHECKING:
    from eval_envs.block3d.env import Bullet3DPlayEnv

PRIMITIVE_TIMEOUT = 120  # steps (12 s), reference
REACH_TIMEOUT = PRIMITIVE_TIMEOUT // 3
MOTION_TIMEOUT = 40  # uniform-velocity setpoint servo
ROTATION_TIMEOUT = 25
GRASP_STEPS = 20
RELEASE_STEPS = 5
WAIT_STEPS = 5
REACH_TOLERANCE = 0.005  # m
YAW_TOLERANCE = 0.05  # rad
WAYPOINT_TOLERANCE = 0.01
PUSH_GRIPPER = 210.0 / 255.0  # mostly closed
MAX_GRASP_WIDTH = 0.072  # m, the fingers open to 0.08
FINGER_HALF_THICKNESS = 0.01
SAFE_CLEARANCE = 0.05  # above the object's top when travelling
#: The fingertips reach 11.3 mm below the end-effector point; keep them ~6 mm above the surface below.
MIN_TIP_HEIGHT = 0.017
#: Reachable top-down yaw range around the wrist's neutral yaw (joint 7 spans +-2.97 rad).
MAX_YAW_FROM_NEUTRAL = 2.5

DIRECTIONS: dict[str, np.ndarray] = {
    "right": np.array([1.0, 0.0]),
    "left": np.array([-1.0, 0.0]),
    "forward": np.array([0.0, 1.0]),
    "backward": np.array([0.0, -1.0]),
}


def direction_name(vector: np.ndarray) -> str:
    """Quantise a planar motion to the reference's four names (`motion_dir_suffix`)."""
    theta = np.arctan2(vector[1], vector[0])
    if np.pi / 4 >= theta > -np.pi / 4:
        return "right"
    if 3 * np.pi / 4 >= theta > np.pi / 4:
        return "forward"
    if theta > 3 * np.pi / 4 or theta <= -3 * np.pi / 4:
        return "left"
    return "backward"


# ---------------------------------------------------------------------------------------------------------
# generic staged primitive
@dataclass
class Target:
    """One env action: end-effector target position, yaw and gripper command."""

    position: np.ndarray
    yaw: float
    gripper: float

    def action(self) -> np.ndarray:
        return np.array([*self.position, wrap_angle(self.yaw), self.gripper], dtype=np.float32)


@dataclass
class Stage:
    """A target computed when the stage starts (`target(env)`), held until `done_when` or `max_steps`."""

    name: str
    target: Callable[["Bullet3DPlayEnv"], Target]
    max_steps: int
    done_when: Callable[["Bullet3DPlayEnv", Target], bool] | None = None
    #: Wait and retreat stages; the evaluation variant (`retreat=False`) drops them.
    after_motion: bool = False
    #: `done_when` is only consulted from this many steps on.
    min_steps: int = 0
    #: When a required stage times out before `done_when` holds, the primitive stops there (e.g. a reach that
    #: cannot get to its pre-contact pose, so the motion would hit things at the wrong place).
    required: bool = False
    #: Moving setpoint: called with (env, the stage's final target, step index) for the action of every step
    #: (the reference's constant-velocity motion, instead of one far setpoint).
    moving: Callable[["Bullet3DPlayEnv", Target, int], Target] | None = None


class StagedPrimitive(Primitive):
    """Runs its stages in order; `done` once the last stage completes or the primitive times out."""

    def __init__(self, name: str, stages: list[Stage], retreat: bool = True, timeout: int = PRIMITIVE_TIMEOUT):
        self.name = name
        self.stages = [s for s in stages if retreat or not s.after_motion]
        self.timeout = timeout
        self.steps = 0
        self._index = 0
        self._stage_steps = 0
        self._current: Target | None = None
        self._env: Bullet3DPlayEnv | None = None
        #: Name of the required stage that could not complete, if the primitive stopped early.
        self.aborted_in: str | None = None

    @property
    def stage_name(self) -> str | None:
        return self.stages[self._index].name if self._index < len(self.stages) else None

    def _advance(self) -> None:
        """Complete finished stages (tests run on the env's current state)."""
        env = self._env
        while self._index < len(self.stages):
            stage = self.stages[self._index]
            if self._current is None:
                self._current = stage.target(env)
                self._stage_steps = 0
            condition = (
                stage.done_when is not None
                and self._stage_steps >= stage.min_steps
                and stage.done_when(env, self._current)
            )
            timed_out = self._stage_steps >= stage.max_steps
            if not (condition or timed_out):
                return
            if timed_out and not condition and stage.required:
                self.aborted_in = stage.name
                self._index = len(self.stages)
                self._current = None
                return
            self._index += 1
            self._current = None

    @property
    def done(self) -> bool:
        if self._env is None:
            return False
        if self.steps >= self.timeout:
            return True
        self._advance()
        return self._index >= len(self.stages)

    def act(self, env: "Bullet3DPlayEnv") -> np.ndarray:
        self._env = env
        self._advance()
        if self._current is None:  # finished: hold still
            ee = env.robot.end_effector_state()
            return Target(ee.position, ee.yaw, ee.gripper).action()
        stage = self.stages[self._index]
        # `_current` stays the stage's final target (what its completion test checks)
        command = self._current if stage.moving is None else stage.moving(env, self._current, self._stage_steps)
        self._stage_steps += 1
        self.steps += 1
        return command.action()


# ---------------------------------------------------------------------------------------------------------
# completion tests and small helpers
def reached(tolerance: float = REACH_TOLERANCE, yaw_tolerance: float = YAW_TOLERANCE, gripper_tolerance: float = 0.04):
    """The end effector is at the target pose and the gripper at its command (pass np.inf to ignore one)."""

    def test(env: "Bullet3DPlayEnv", target: Target) -> bool:
        ee = env.robot.end_effector_state()
        gripper_goal = min(target.gripper, MAX_GRIPPER_SETPOINT)
        return bool(
            np.linalg.norm(ee.position - target.position) < tolerance
            and abs(wrap_angle(ee.yaw - target.yaw)) < yaw_tolerance
            and abs(ee.gripper - gripper_goal) < gripper_tolerance
        )

    return test


def blocked_toward(obstacles: list[int], direction: np.ndarray):
    """The object presses on one of `obstacles` lying ahead in the planar `direction` (a wall stops a push)."""

    def test(env: "Bullet3DPlayEnv", target: Target) -> bool:
        for body in obstacles:
            for contact in p.getContactPoints(bodyA=env.object_id, bodyB=body, physicsClientId=env.client):
                normal_on_obstacle = np.array(contact[7][:2])  # points from the obstacle toward the object
                if float(np.dot(normal_on_obstacle, direction)) < -0.7:
                    return True
        return False

    return test


def any_of(*tests):
    def test(env, target):
        return any(t(env, target) for t in tests)

    return test


def constant_velocity(start: np.ndarray, end: np.ndarray, speed: float):
    """Moving setpoint from `start` to `end` at `speed` m/s (one control step = 0.1 s)."""
    distance = float(np.linalg.norm(end - start))

    def moving(env: "Bullet3DPlayEnv", first: Target, step: int) -> Target:
        fraction = min(1.0, (step + 1) * speed * 0.1 / max(distance, 1e-9))
        return Target(start + fraction * (end - start), first.yaw, first.gripper)

    return moving


def hold_here(gripper: float | None = None, yaw: float | None = None):
    """Target: stay where the end effector is now."""

    def target(env: "Bullet3DPlayEnv") -> Target:
        ee = env.robot.end_effector_state()
        return Target(ee.position.copy(), ee.yaw if yaw is None else yaw, ee.gripper if gripper is None else gripper)

    return target


def fixed(position: np.ndarray, yaw: float, gripper: float):
    def target(env: "Bullet3DPlayEnv") -> Target:
        return Target(np.asarray(position, dtype=float).copy(), float(yaw), float(gripper))

    return target


def relative_move(offset: np.ndarray, gripper: float | None = None, yaw: float | None = None):
    """Target: the current end-effector position plus `offset`."""

    def target(env: "Bullet3DPlayEnv") -> Target:
        ee = env.robot.end_effector_state()
        return Target(
            ee.position + np.asarray(offset), ee.yaw if yaw is None else yaw, ee.gripper if gripper is None else gripper
        )

    return target


def wrist_neutral_yaw(xy: np.ndarray) -> float:
    """Top-down yaw with the wrist joint mid-range when the arm reaches over `xy`."""
    azimuth = np.arctan2(xy[1] - ROBOT_BASE_POSITION[1], xy[0] - ROBOT_BASE_POSITION[0])
    return float(wrap_angle(NEUTRAL_YAW + azimuth + np.pi / 2))


def yaw_for_closing_direction(angle: float, xy: np.ndarray) -> float:
    """Gripper yaw whose fingers close along world direction `angle`, the (mod pi) choice nearest the neutral.

    For top-down (pi, 0, yaw) the finger axis (hand y) points along world angle yaw - pi/2.
    """
    neutral = wrist_neutral_yaw(xy)
    yaw = angle + np.pi / 2
    return float(neutral + (yaw - neutral + np.pi / 2) % np.pi - np.pi / 2)


def rise_stage(safe_z: float, gripper: float | None = None) -> Stage:
    """Go straight up to `safe_z` if lower (finishes at once otherwise)."""

    def target(env: "Bullet3DPlayEnv") -> Target:
        ee = env.robot.end_effector_state()
        return Target(
            np.array([ee.position[0], ee.position[1], max(ee.position[2], safe_z)]),
            ee.yaw,
            ee.gripper if gripper is None else gripper,
        )

    return Stage("rise", target, REACH_TIMEOUT // 2, reached(WAYPOINT_TOLERANCE, np.inf, np.inf))


# ---------------------------------------------------------------------------------------------------------
# object geometry queries
@dataclass
class ObjectGeometry:
    """Where the object is and what supports it, read from the env at primitive construction."""

    position: np.ndarray  # base frame origin
    center: np.ndarray  # AABB centre (the block's centre; for the mug it includes the handle)
    aabb_low: np.ndarray
    aabb_high: np.ndarray
    yaw: float
    rotation: np.ndarray  # 3x3
    support_z: float  # height of the surface it rests on
    support: scene.Platform | None  # None = the floor

    @property
    def height(self) -> float:
        return float(self.aabb_high[2] - self.aabb_low[2])

    @property
    def top_z(self) -> float:
        return float(self.aabb_high[2])


def object_geometry(env: "Bullet3DPlayEnv") -> ObjectGeometry:
    pos, quat = env.object_pose()
    low, high = (np.array(v) for v in p.getAABB(env.object_id, physicsClientId=env.client))
    rot = np.array(p.getMatrixFromQuaternion(quat)).reshape(3, 3)
    yaw = float(np.arctan2(rot[1, 0], rot[0, 0]))
    support = None
    support_z = scene.TABLE_TOP_Z
    for platform in env.platforms:
        if platform.rect.contains(pos) and low[2] > platform.top_z - 0.01:
            support, support_z = platform, platform.top_z
    return ObjectGeometry(pos, (low + high) / 2, low, high, yaw, rot, support_z, support)


def footprint_radius(env: "Bullet3DPlayEnv", geometry: ObjectGeometry) -> float:
    """Radius of the table-plane circle the object covers while turning about its centre (cup axis for the mug)."""
    if env.layout.obj.kind == "mug":
        scale = scene.mug_global_scaling(env.layout.obj.mug_scale)
        return float((scene.MUG_UNIT_EXTENTS[1] - scene.MUG_UNIT_RADIUS) * scale)
    size = np.array(env.layout.obj.size)
    horizontal = np.argsort(np.abs(geometry.rotation[2, :]))[:2]
    return float(np.hypot(*size[horizontal]) / 2)


def support_region(env: "Bullet3DPlayEnv", geometry: ObjectGeometry) -> scene.Rect | None:
    """The rectangle the object may slide on (its platform, or the env's floor region under it)."""
    if geometry.support is not None:
        return geometry.support.rect
    return env.floor_region_at(geometry.position)


def object_ready(env: "Bullet3DPlayEnv") -> bool:
    """Upright, at rest and on the play surface: primitives are only sampled from such states."""
    pos, _ = env.object_pose()
    lin, ang = p.getBaseVelocity(env.object_id, physicsClientId=env.client)
    return (
        env.is_object_upright()
        and np.linalg.norm(lin) < 0.05
        and np.linalg.norm(ang) < 0.5
        and scene.SURFACE.contains(pos)
        and pos[2] > scene.TABLE_TOP_Z - 0.01
    )


def horizontal_grasp_axes(env: "Bullet3DPlayEnv", geometry: ObjectGeometry) -> list[tuple[float, float]]:
    """(closing angle, width) for each way the fingers can squeeze the object from the top."""
    if env.layout.obj.kind == "mug":
        scale = scene.mug_global_scaling(env.layout.obj.mug_scale)
        diameter = 2 * scene.MUG_UNIT_RADIUS * scale
        handle_angle = float(np.arctan2(geometry.rotation[1, 1], geometry.rotation[0, 1]))  # mug +y axis
        # close across the cup, perpendicular to the handle (either side of it is the same grasp)
        return [(handle_angle + np.pi / 2, diameter)]
    size = np.array(env.layout.obj.size)
    axes = []
    for i in np.argsort(np.abs(geometry.rotation[2, :]))[:2]:  # the two most horizontal body axes
        axis = geometry.rotation[:, i]
        axes.append((float(np.arctan2(axis[1], axis[0])), float(size[i])))
    return axes


def grasp_point(env: "Bullet3DPlayEnv", geometry: ObjectGeometry) -> np.ndarray:
    """Fingertip-centre target for a top grasp: over the cup / block centre, low on the object."""
    if env.layout.obj.kind == "mug":
        xy = geometry.position[:2]
        z = geometry.aabb_low[2] + float(np.clip(0.45 * geometry.height, MIN_TIP_HEIGHT + 0.003, geometry.height - 0.015))
    else:
        xy = geometry.center[:2]
        z = geometry.aabb_low[2] + float(np.clip(0.5 * geometry.height, MIN_TIP_HEIGHT, max(geometry.height - 0.008, MIN_TIP_HEIGHT)))
    return np.array([xy[0], xy[1], z])


def motion_distance(rng: np.random.Generator) -> float:
    """Reference `--random_motion` with uniform velocity: steps randint(10, 25) x speed U(0.075, 0.15) x dt."""
    steps = int(rng.integers(10, 25))
    speed = float(rng.uniform(0.075, 0.15))
    return steps * speed * 0.1


def retreat_distance(rng: np.random.Generator) -> float:
    """Reference retreat: 0.2 m/s for randint(5, 12) steps."""
    return 0.2 * int(rng.integers(5, 12)) * 0.1


# ---------------------------------------------------------------------------------------------------------
# families: each lists the primitives it could run from the current state, with sampling weights
@dataclass
class PrimitiveOption:
    name: str
    weight: float
    build: Callable[[np.random.Generator, bool], StagedPrimitive | None]


class PrimitiveFamily:
    weight: float = 1.0

    def options(self, env: "Bullet3DPlayEnv") -> list[PrimitiveOption]:
        raise NotImplementedError


def sample_from_families(
    env: "Bullet3DPlayEnv",
    families: list[PrimitiveFamily],
    rng: np.random.Generator,
    name: str | None = None,
    retreat: bool = True,
) -> StagedPrimitive | None:
    """Pick a family by weight, then one of its options; with `name`, only options of that name count."""
    options_by_family = []
    for family in families:
        options = [o for o in family.options(env) if name is None or o.name == name]
        if options:
            options_by_family.append((family.weight, options))
    if not options_by_family:
        return None
    while options_by_family:
        weights = np.array([w for w, _ in options_by_family], dtype=float)
        family_index = int(rng.choice(len(options_by_family), p=weights / weights.sum()))
        options = options_by_family[family_index][1]
        option_weights = np.array([o.weight for o in options], dtype=float)
        option = options.pop(int(rng.choice(len(options), p=option_weights / option_weights.sum())))
        primitive = option.build(rng, retreat)
        if primitive is not None:
            return primitive
        if not options:  # every option of that family turned out infeasible once parameterised
            options_by_family.pop(family_index)
    return None


@dataclass
class PushFamily(PrimitiveFamily):
    """`push_<dir>`: fingers (mostly closed) behind the object, then one straight push along a table axis."""

    weight: float = 1.0
    min_object_travel: float = 0.03
    #: Table axes pushes may follow (the playroom pushes along x only, as the reference).
    axes: tuple[int, ...] = (0, 1)

    def options(self, env: "Bullet3DPlayEnv") -> list[PrimitiveOption]:
        if not object_ready(env):
            return []
        geometry = object_geometry(env)
        region = support_region(env, geometry)
        if region is None or (geometry.support is not None and env.layout.obj.kind == "mug"):
            return []  # a mug on a platform strip catches its handle on the wall: it is only lifted down
        center_ray = geometry.center[:2] - env.floor.center
        options = []
        for dir_name, direction in DIRECTIONS.items():
            axis = 0 if direction[0] != 0 else 1
            if axis not in self.axes:
                continue
            plan = self._plan(env, geometry, region, direction, axis)
            if plan is None:
                continue
            if geometry.support is not None:  # on a platform: mostly along the strip, sometimes off it inward
                if axis == geometry.support.along_axis:
                    axis_weight = 0.9
                elif np.dot(direction, geometry.support.inward) > 0:
                    axis_weight = 0.1
                else:
                    continue
                side_weight = 0.5
            else:
                axis_weight = 0.5
                toward_center = np.sign(-center_ray[axis]) == np.sign(direction[axis])
                side_weight = 0.75 if toward_center else 0.25
            options.append(
                PrimitiveOption(
                    f"push_{dir_name}",
                    axis_weight * side_weight,
                    lambda rng, retreat, d=direction, pl=plan, n=dir_name: self._build(env, geometry, d, pl, n, rng, retreat),
                )
            )
        return options

    def _plan(self, env, geometry: ObjectGeometry, region: scene.Rect, direction: np.ndarray, axis: int):
        """(standoff xy, push z, max ee travel) or None when there is no room for a push this way."""
        extent = float(geometry.aabb_high[axis] - geometry.aabb_low[axis])
        if env.layout.obj.kind == "mug":
            # push through the cup's axis with the handle ahead: a handle beside or behind the cup swings
            # into the fingers as the cup turns and can hook onto them
            handle = geometry.rotation[:2, 1]
            if float(np.dot(handle, direction)) < np.cos(np.deg2rad(75.0)):
                return None
            line_point = geometry.position[:2]
        else:
            line_point = geometry.center[:2]
        standoff = line_point - direction * 1.3 * extent
        standoff[1 - axis] = line_point[1 - axis]
        push_z = geometry.support_z + MIN_TIP_HEIGHT
        # walls and platforms do not collide with the robot: the standoff only has to be a valid action
        if not scene.SURFACE.contains(standoff, margin=-0.045):
            return None
        # how far the object can travel and stay on its support (or, leaving a platform, on the floor); pushed
        # objects may turn, so their footprint is taken as the circle they sweep around the push line
        target_region = region
        if geometry.support is not None and np.dot(direction, geometry.support.inward) > 0:
            target_region = env.floor
        radius = footprint_radius(env, geometry)
        c = line_point[axis]
        if direction[axis] > 0:
            room = target_region.high[axis] - radius - 0.005 - c
        else:
            room = c - (target_region.low[axis] + radius + 0.005)
        if room < self.min_object_travel:
            return None
        gap = self._gap_to_object(env, geometry, standoff, push_z, direction, self._finger_lanes(env))
        if gap is None:
            gap = 1.3 * extent - extent / 2 - FINGER_HALF_THICKNESS
        return standoff, push_z, room + gap, gap

    @staticmethod
    def push_gripper(env) -> float:
        """Block: the reference's mostly-closed 210/255. Mug: fully closed (the handle bar could slip into the
        reference's 1.4 cm finger gap and hook the mug)."""
        return PUSH_GRIPPER if env.layout.obj.kind != "mug" else 1.0

    def _finger_lanes(self, env) -> tuple[float, ...]:
        """Lateral offsets (from the push line) covered by the finger fronts."""
        half_gap = (1.0 - self.push_gripper(env)) * 0.04
        if half_gap < 0.01:
            return (-0.018, -0.009, 0.0, 0.009, 0.018)
        return tuple(side * (half_gap + d) for side in (-1.0, 1.0) for d in (0.001, 0.006, 0.011))

    @staticmethod
    def _gap_to_object(env, geometry: ObjectGeometry, standoff: np.ndarray, push_z: float, direction: np.ndarray,
                       lanes: tuple[float, ...]):
        """Free travel of the finger front from the standoff to the object, by rays over the finger area."""
        side = np.array([-direction[1], direction[0]])
        starts, ends = [], []
        for dz in (-0.004, 0.008, 0.02, 0.035):
            z = push_z + dz
            if z > geometry.top_z - 0.002:
                continue
            for lateral in lanes:
                xy = standoff + side * lateral
                starts.append([xy[0], xy[1], z])
                end = xy + direction * 0.25
                ends.append([end[0], end[1], z])
        if not starts:
            return None
        hits = p.rayTestBatch(starts, ends, physicsClientId=env.client)
        fractions = [h[2] for h in hits if h[0] == env.object_id]
        if not fractions:
            return None
        return max(min(fractions) * 0.25 - FINGER_HALF_THICKNESS, 0.0)

    def _build(self, env, geometry: ObjectGeometry, direction, plan, dir_name: str, rng, retreat: bool):
        standoff, push_z, max_travel, gap = plan
        steps, speed = int(rng.integers(10, 25)), float(rng.uniform(0.075, 0.15))
        travel = min(steps * speed * 0.1, max_travel)
        travel = max(travel, gap + self.min_object_travel)
        yaw = yaw_for_closing_direction(float(np.arctan2(direction[1], direction[0]) + np.pi / 2), standoff)
        safe_z = max(geometry.top_z, push_z) + SAFE_CLEARANCE
        start = np.array([standoff[0], standoff[1], push_z])
        end = start + np.append(direction * travel, 0.0)
        retreat_dir = np.append(-direction * 1.3 * (geometry.aabb_high - geometry.aabb_low)[0 if direction[0] else 1],
                                rng.uniform(0.06, 0.1))
        retreat_dir /= np.linalg.norm(retreat_dir)
        retreat_offset = retreat_dir * retreat_distance(rng)
        obstacles = env.static_obstacle_ids(exclude_platform=geometry.support)
        gripper = self.push_gripper(env)
        stages = [
            rise_stage(safe_z, gripper),
            Stage("reach_above", fixed([standoff[0], standoff[1], safe_z], yaw, gripper), REACH_TIMEOUT,
                  reached(WAYPOINT_TOLERANCE)),
            Stage("reach", fixed(start, yaw, gripper), REACH_TIMEOUT, reached(), required=True),
            Stage("push", fixed(end, yaw, gripper), MOTION_TIMEOUT,
                  any_of(reached(), blocked_toward(obstacles, direction)),
                  # the light mug spins off a fast push; it is pushed at the sampled speed instead
                  moving=constant_velocity(start, end, speed) if env.layout.obj.kind == "mug" else None),
            Stage("wait", hold_here(gripper, yaw), WAIT_STEPS, after_motion=True),
            # straight back first, so an object the hand leans on (tall mugs) is not dragged up
            Stage("back_off", relative_move(np.append(-direction * 0.03, 0.0), gripper, yaw), 8,
                  reached(WAYPOINT_TOLERANCE), after_motion=True),
            Stage("retreat", relative_move(retreat_offset, gripper, yaw), MOTION_TIMEOUT,
                  reached(WAYPOINT_TOLERANCE), after_motion=True),
        ]
        return StagedPrimitive(f"push_{dir_name}", stages, retreat=retreat)


def grasped(width: float):
    """Both fingers touch the object and have closed onto it (gripper state at the object's width)."""
    closed_on_it = 1.0 - (width + 0.004) / (2 * 0.04)

    def test(env: "Bullet3DPlayEnv", target: Target) -> bool:
        left, right = env.finger_contacts()
        return left and right and env.robot.gripper_state() >= closed_on_it

    return test


def released(env: "Bullet3DPlayEnv", target: Target) -> bool:
    left, right = env.finger_contacts()
    return not (left or right) and env.robot.gripper_state() < 0.9


def release_stage(target: Callable[["Bullet3DPlayEnv"], Target]) -> Stage:
    """Open until neither finger touches the object (at least `RELEASE_STEPS`, at most 3x that)."""
    return Stage("release", target, 3 * RELEASE_STEPS, released, min_steps=RELEASE_STEPS)


def grasp_stages(env: "Bullet3DPlayEnv", geometry: ObjectGeometry, grasp: np.ndarray, yaw: float,
                 approach_height: float, width: float, open_gripper: float = 0.0) -> list[Stage]:
    """rise -> above the grasp point -> descend (open to `open_gripper`) -> close until both fingers hold it
    (<= 20 steps)."""
    safe_z = geometry.top_z + SAFE_CLEARANCE
    above = np.array([grasp[0], grasp[1], max(grasp[2] + approach_height, safe_z)])
    return [
        rise_stage(safe_z, open_gripper),
        Stage("reach_above", fixed(above, yaw, open_gripper), REACH_TIMEOUT, reached(WAYPOINT_TOLERANCE)),
        Stage("reach", fixed(grasp, yaw, open_gripper), REACH_TIMEOUT, reached(0.003), required=True),
        Stage("grasp", fixed(grasp, yaw, 1.0), GRASP_STEPS, grasped(width)),
        Stage("squeeze", hold_here(1.0, yaw), 2),
    ]


@dataclass
class TopRotateFamily(PrimitiveFamily):
    """`top_rotate_<dir>` / `mug_rotate_<dir>`: grasp from the top, turn the wrist, release, retreat up."""

    weight: float = 1.0
    prefix: str = "top_rotate"
    min_angle: float = np.deg2rad(15.0)

    def options(self, env: "Bullet3DPlayEnv") -> list[PrimitiveOption]:
        if not object_ready(env):
            return []
        geometry = object_geometry(env)
        if geometry.support is not None or env.object_touches(env.static_obstacle_ids()):
            return []
        grasp = grasp_point(env, geometry)
        axes = [a for a in horizontal_grasp_axes(env, geometry) if a[1] <= MAX_GRASP_WIDTH]
        if not axes:
            return []
        options = []
        for dir_name, sign in (("left", 1.0), ("right", -1.0)):
            room = [self._room(grasp, yaw_for_closing_direction(angle, grasp[:2]), sign) for angle, _ in axes]
            if max(room) < self.min_angle:
                continue
            options.append(
                PrimitiveOption(
                    f"{self.prefix}_{dir_name}",
                    0.5,
                    lambda rng, retreat, s=sign, n=dir_name: self._build(env, geometry, grasp, axes, s, n, rng, retreat),
                )
            )
        return options

    @staticmethod
    def _room(grasp: np.ndarray, yaw: float, sign: float) -> float:
        """How far the wrist can still turn in direction `sign` from grasp yaw `yaw`."""
        offset = wrap_angle(yaw - wrist_neutral_yaw(grasp[:2]))
        return float(MAX_YAW_FROM_NEUTRAL - sign * offset)

    def _build(self, env, geometry, grasp, axes, sign: float, dir_name: str, rng, retreat: bool):
        feasible = [a for a in axes if self._room(grasp, yaw_for_closing_direction(a[0], grasp[:2]), sign) >= self.min_angle]
        angle_axis, width = feasible[int(rng.integers(len(feasible)))]
        if self.prefix == "mug_rotate":  # diverse cup grasps, still clear of the handle
            angle_axis += float(rng.uniform(-np.pi / 6, np.pi / 6))
        yaw = yaw_for_closing_direction(angle_axis, grasp[:2])
        room = self._room(grasp, yaw, sign)
        angle = 0.0
        for _ in range(6):  # reference: resample until >= 15 deg (5 retries)
            angle = min(7.5 * motion_distance(rng), room)
            if angle >= self.min_angle:
                break
        if angle < self.min_angle:
            return None
        approach = float(rng.uniform(0.10, 0.15))
        final_yaw = yaw + sign * angle
        lift_z = grasp[2] + float(rng.uniform(0.06, 0.1))
        stages = grasp_stages(env, geometry, grasp, yaw, approach, width) + [
            Stage("rotate", fixed(grasp, final_yaw, 1.0), ROTATION_TIMEOUT, reached(REACH_TOLERANCE, 0.03, np.inf)),
            release_stage(fixed(grasp, final_yaw, 0.0)),
            Stage("retreat", fixed([grasp[0], grasp[1], lift_z], final_yaw, 0.0), MOTION_TIMEOUT,
                  reached(WAYPOINT_TOLERANCE), after_motion=True),
        ]
        return StagedPrimitive(f"{self.prefix}_{dir_name}", stages, retreat=retreat)


@dataclass
class LiftPlaceFamily(PrimitiveFamily):
    """`lift_<dir>`: grasp, lift toward a platform (or from one back to the floor), set down, release, retreat."""

    weight: float = 0.5

    def options(self, env: "Bullet3DPlayEnv") -> list[PrimitiveOption]:
        if not env.platforms or not object_ready(env):
            return []
        geometry = object_geometry(env)
        grasp = grasp_point(env, geometry)
        axes = [a for a in horizontal_grasp_axes(env, geometry) if a[1] <= MAX_GRASP_WIDTH]
        if not axes:
            return []
        targets: list[tuple[np.ndarray | None, float, scene.Platform | None]] = []  # (xy, weight, platform)
        if geometry.support is None:
            for platform in env.platforms:
                xy = self._platform_spot(env, geometry, grasp[:2], platform)
                if xy is None:
                    continue
                distance = float(np.linalg.norm(xy - grasp[:2]))
                length = scene.SURFACE_SIZE[1 - platform.along_axis]
                targets.append((xy, float(np.exp(-distance / length)), platform))
        else:
            targets.append((None, 1.0, None))  # back to the floor, around the table centre
        options = []
        for xy, weight, platform in targets:
            if xy is None:
                # the name is decided when the floor spot is drawn; offer every direction it can take
                floor_spots = self._floor_spot_directions(env, geometry)
                for dir_name in floor_spots:
                    options.append(PrimitiveOption(
                        f"lift_{dir_name}", 1.0,
                        lambda rng, retreat, n=dir_name: self._build(env, geometry, grasp, axes, None, n, rng, retreat)))
                continue
            dir_name = direction_name(xy - grasp[:2])
            options.append(PrimitiveOption(
                f"lift_{dir_name}", weight,
                lambda rng, retreat, t=xy, n=dir_name: self._build(env, geometry, grasp, axes, t, n, rng, retreat)))
        return options

    @staticmethod
    def _platform_spot(env, geometry: ObjectGeometry, anchor: np.ndarray, platform: scene.Platform):
        """Where to put `anchor` (the grasped point: block centre / cup axis) on `platform`, or None if the
        object's footprint does not fit between the wall and the platform's inner edge."""
        inward = np.array(platform.inward)
        normal_axis = 1 - platform.along_axis
        along = platform.along_axis
        reach_high = geometry.aabb_high[:2] - anchor  # footprint extent from the anchor, per axis and side
        reach_low = anchor - geometry.aabb_low[:2]
        toward_wall = reach_high[normal_axis] if inward[normal_axis] < 0 else reach_low[normal_axis]
        if env.layout.obj.kind == "mug":
            stability = 0.5 * scene.MUG_UNIT_RADIUS * scene.mug_global_scaling(env.layout.obj.mug_scale)
        else:
            stability = 0.012
        low_d = toward_wall + 0.004
        high_d = scene.PLATFORM_DEPTH - stability
        if low_d > high_d:
            return None
        distance_from_wall = float(np.clip(scene.PLATFORM_DEPTH / 2, low_d, high_d))
        rect = platform.rect
        wall_coord = rect.low[normal_axis] if inward[normal_axis] > 0 else rect.high[normal_axis]
        spot = np.zeros(2)
        spot[normal_axis] = wall_coord + inward[normal_axis] * distance_from_wall
        lo = rect.low[along] + reach_low[along] + 0.01
        hi = rect.high[along] - reach_high[along] - 0.01
        if lo > hi:
            return None
        spot[along] = float(np.clip(anchor[along], lo, hi))
        return spot

    @staticmethod
    def _floor_spot_directions(env, geometry) -> list[str]:
        center = env.floor.center
        half = scene.SURFACE_SIZE / 2 * 0.3
        corners = [center + np.array([sx, sy]) * half for sx in (-1, 1) for sy in (-1, 1)] + [center]
        anchor = grasp_point(env, geometry)[:2]
        return sorted({direction_name(c - anchor) for c in corners})

    def _build(self, env, geometry, grasp, axes, target_xy, dir_name: str, rng, retreat: bool):
        if target_xy is None:  # from a platform to the floor: table centre +- 30 % of the half extent
            floor = env.floor
            lo = np.array(floor.low) + (grasp[:2] - geometry.aabb_low[:2]) + 0.01
            hi = np.array(floor.high) - (geometry.aabb_high[:2] - grasp[:2]) - 0.01
            for _ in range(20):
                xy = np.clip(floor.center + rng.uniform(-0.3, 0.3, 2) * scene.SURFACE_SIZE / 2, lo, hi)
                if direction_name(xy - grasp[:2]) == dir_name:
                    target_xy = xy
                    break
            if target_xy is None:
                return None
            place_surface = scene.TABLE_TOP_Z
        else:
            place_surface = scene.TABLE_TOP_Z + scene.PLATFORM_HEIGHT
        angle_axis, width = axes[int(rng.integers(len(axes)))]
        yaw = yaw_for_closing_direction(angle_axis, grasp[:2])
        approach = float(rng.uniform(0.10, 0.15))
        lift_height = scene.TABLE_TOP_Z + scene.PLATFORM_HEIGHT + geometry.height / 2 + float(rng.uniform(0.05, 0.1)) + 0.1
        margin = float(rng.uniform(0.005, 0.015)) + 0.005
        # where the fingertips go so the held object's bottom ends `margin` above the place surface
        grasp_above_bottom = grasp[2] - geometry.aabb_low[2]
        target_offset = target_xy - grasp[:2]
        place = np.array([grasp[0] + target_offset[0], grasp[1] + target_offset[1],
                          place_surface + grasp_above_bottom + margin])
        mid = np.array([(grasp[0] + place[0]) / 2, (grasp[1] + place[1]) / 2, lift_height])
        inward = grasp[:2] - target_xy
        inward = inward / (np.linalg.norm(inward) + 1e-9)
        retreat_dir = np.append(inward, 2.0)
        retreat_offset = retreat_dir / np.linalg.norm(retreat_dir) * retreat_distance(rng)
        stages = grasp_stages(env, geometry, grasp, yaw, approach, width) + [
            Stage("lift", fixed(mid, yaw, 1.0), MOTION_TIMEOUT, reached(WAYPOINT_TOLERANCE, YAW_TOLERANCE, np.inf)),
            Stage("place", fixed(place, yaw, 1.0), MOTION_TIMEOUT, reached(REACH_TOLERANCE, YAW_TOLERANCE, np.inf)),
            release_stage(hold_here(0.0, yaw)),
            Stage("clear", relative_move(np.array([0.0, 0.0, 0.03]), 0.0, yaw), 10, reached(WAYPOINT_TOLERANCE)),
            Stage("retreat", relative_move(retreat_offset, 0.0, yaw), MOTION_TIMEOUT, reached(WAYPOINT_TOLERANCE),
                  after_motion=True),
        ]
        return StagedPrimitive(f"lift_{dir_name}", stages, retreat=retreat)


# ---------------------------------------------------------------------------------------------------------
# effect tests: did the primitive do what its name says? (used by the tests and bench/measure scripts)
def effect_achieved(name: str, start_state: np.ndarray, end_state: np.ndarray) -> bool:
    """The object-level effect of a finished primitive, from two `environment_state` vectors."""
    from eval_envs.block3d.success import quaternion_angle

    start_pos, end_pos = start_state[0:3], end_state[0:3]
    delta = end_pos - start_pos
    if name.startswith("push_") or name.startswith("lift_"):
        dir_name = name.split("_", 1)[1]
        ok = np.linalg.norm(delta[:2]) >= 0.025 and direction_name(delta[:2]) == dir_name
        if name.startswith("lift_"):  # onto a platform or down from one
            ok = ok and abs(delta[2]) > 0.035
        return bool(ok)
    if "_rotate_" in name:
        sign = 1.0 if name.endswith("left") else -1.0
        turned = wrap_angle(end_state[8] - start_state[8]) * sign
        return bool(turned >= np.deg2rad(12.0) and quaternion_angle(start_state[6:9], end_state[6:9]) >= np.deg2rad(15.0))
    raise KeyError(name)
