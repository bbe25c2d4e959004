"""Static scene pieces shared by the 3D worlds: physics settings, table, border walls, platforms, objects,
goal ghosts and the TinyRenderer camera.

World frame: z up, the table top is z = 0. The robot stands at (0.4, 0.5) and faces -y. The play surface is
the 0.6 m (x) x 0.44 m (y) rectangle centred at (0.4, -0.01) (what the arm reaches top-down), enclosed by border walls (0.16 m high, 0.02 m
thick) that do not collide with the robot (as in the reference). Direction names follow the reference's
world-axis convention: right = +x, left = -x, forward = +y, backward = -y.

Physics settings (deviation from the reference's 0.02 s x 40 sub-steps x 40 iterations, far too slow here):
1/240 s time step (24 physics steps per 0.1 s control step), 20 sequential-impulse iterations, deterministic
overlapping pairs, default contact breaking threshold. With the position-driven arm and 40 N fingers, grasps
of the 0.05-0.15 kg blocks and 0.01-0.05 kg mugs hold through lifts and fast yaw turns at this setting.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as p

PHYSICS_DT = 1.0 / 240.0
SOLVER_ITERATIONS = 20
GRAVITY = -9.81

TABLE_TOP_Z = 0.0
SURFACE_CENTER = np.array([0.4, -0.01])
SURFACE_SIZE = np.array([0.6, 0.44])
TABLE_FRICTION = 0.4
WALL_HEIGHT = 0.16
WALL_THICKNESS = 0.02
PLATFORM_HEIGHT = 0.16 / 3.0
PLATFORM_DEPTH = 0.08

OBJECT_FRICTION = 2.0
#: The mug keeps its URDF friction: at 2.0 the light cup rolls around the fingers that push it.
MUG_FRICTION = 1.0
OBJECT_LINEAR_DAMPING = 1.0
OBJECT_ANGULAR_DAMPING = 1.0

#: `pybullet_data` mug: the reference's base scaling times the sampled scale is the URDF global scaling.
MUG_BASE_SCALING = 10.0 * 0.7 / 0.76
#: Extents of `objects/mug.urdf` at global scaling 1 in its own frame (x, y incl. handle, z).
MUG_UNIT_EXTENTS = np.array([0.088, 0.12763, 0.106])
#: Offset of the mug's AABB centre from its base frame at global scaling 1.
MUG_UNIT_CENTER_OFFSET = np.array([0.0, 0.019816, 0.05])
#: Radius of the mug's cup at global scaling 1 (the handle points to +y in the mug frame).
MUG_UNIT_RADIUS = 0.044
MUG_UNIT_HEIGHT = 0.103
MUG_UNIT_BOTTOM = -0.003


def configure_physics(client: int) -> None:
    p.setGravity(0.0, 0.0, GRAVITY, physicsClientId=client)
    p.setPhysicsEngineParameter(
        fixedTimeStep=PHYSICS_DT,
        numSolverIterations=SOLVER_ITERATIONS,
        numSubSteps=0,
        deterministicOverlappingPairs=1,
        enableFileCaching=1,
        physicsClientId=client,
    )


@dataclass(frozen=True)
class Rect:
    """Axis-aligned rectangle in the table plane."""

    low: tuple[float, float]
    high: tuple[float, float]

    @property
    def center(self) -> np.ndarray:
        return (np.array(self.low) + np.array(self.high)) / 2

    @property
    def size(self) -> np.ndarray:
        return np.array(self.high) - np.array(self.low)

    def contains(self, xy: np.ndarray, margin: float = 0.0) -> bool:
        xy = np.asarray(xy)[:2]
        return bool(np.all(xy >= np.array(self.low) + margin) and np.all(xy <= np.array(self.high) - margin))

    def clip(self, xy: np.ndarray, margin: float = 0.0) -> np.ndarray:
        return np.clip(np.asarray(xy)[:2], np.array(self.low) + margin, np.array(self.high) - margin)


SURFACE = Rect(tuple(SURFACE_CENTER - SURFACE_SIZE / 2), tuple(SURFACE_CENTER + SURFACE_SIZE / 2))


@dataclass(frozen=True)
class Platform:
    """One edge platform: a raised strip along a wall; `inward` points from its wall toward the table centre."""

    name: str  # which wall: "left" (-x), "right" (+x), "backward" (-y), "forward" (+y)
    rect: Rect
    inward: tuple[float, float]

    @property
    def top_z(self) -> float:
        return TABLE_TOP_Z + PLATFORM_HEIGHT

    @property
    def along_axis(self) -> int:
        """The table axis the strip runs along."""
        return 1 if self.inward[0] != 0 else 0


def edge_platforms() -> tuple[Platform, ...]:
    """The four edge platforms. The +-y strips span the full x length, the +-x strips fill in between."""
    (x0, y0), (x1, y1) = SURFACE.low, SURFACE.high
    d = PLATFORM_DEPTH
    return (
        Platform("backward", Rect((x0, y0), (x1, y0 + d)), (0.0, 1.0)),
        Platform("forward", Rect((x0, y1 - d), (x1, y1)), (0.0, -1.0)),
        Platform("left", Rect((x0, y0 + d), (x0 + d, y1 - d)), (1.0, 0.0)),
        Platform("right", Rect((x1 - d, y0 + d), (x1, y1 - d)), (-1.0, 0.0)),
    )


def floor_rect(with_platforms: bool) -> Rect:
    """The part of the play surface at table height."""
    if not with_platforms:
        return SURFACE
    d = PLATFORM_DEPTH
    return Rect((SURFACE.low[0] + d, SURFACE.low[1] + d), (SURFACE.high[0] - d, SURFACE.high[1] - d))


def _static_box(client: int, half_extents, position, rgba, collide: bool = True) -> int:
    col = p.createCollisionShape(p.GEOM_BOX, halfExtents=list(half_extents), physicsClientId=client) if collide else -1
    vis = p.createVisualShape(p.GEOM_BOX, halfExtents=list(half_extents), rgbaColor=list(rgba), physicsClientId=client)
    return p.createMultiBody(0.0, col, vis, list(position), physicsClientId=client)


def disable_robot_collisions(client: int, robot_body: int, body: int) -> None:
    """The robot passes through `body` (the reference does this for its walls and platforms: the scripted
    approaches never have to route around them, while objects still collide with them)."""
    for robot_link in range(-1, p.getNumJoints(robot_body, physicsClientId=client)):
        for link in range(-1, p.getNumJoints(body, physicsClientId=client)):
            p.setCollisionFilterPair(robot_body, body, robot_link, link, 0, physicsClientId=client)


def build_table(client: int, robot_body: int) -> tuple[int, list[int]]:
    """Table slab (top at z=0) and the four border walls. Returns (table id, wall ids)."""
    table = _static_box(client, (0.55, 0.55, 0.025), (0.4, 0.1, TABLE_TOP_Z - 0.025), (0.75, 0.6, 0.45, 1.0))
    p.changeDynamics(table, -1, lateralFriction=TABLE_FRICTION, physicsClientId=client)
    for link in range(-1, 7):  # the arm links never need the table; the hand and fingers do
        p.setCollisionFilterPair(robot_body, table, link, -1, 0, physicsClientId=client)
    (x0, y0), (x1, y1) = SURFACE.low, SURFACE.high
    t, h = WALL_THICKNESS / 2, WALL_HEIGHT / 2
    cx, cy = SURFACE.center
    hx, hy = SURFACE.size / 2
    wall_specs = [
        ((hx + 2 * t, t, h), (cx, y0 - t, h)),
        ((hx + 2 * t, t, h), (cx, y1 + t, h)),
        ((t, hy, h), (x0 - t, cy, h)),
        ((t, hy, h), (x1 + t, cy, h)),
    ]
    walls = []
    for half, pos in wall_specs:
        wall = _static_box(client, half, pos, (0.55, 0.4, 0.3, 1.0))
        p.changeDynamics(wall, -1, lateralFriction=TABLE_FRICTION, physicsClientId=client)
        disable_robot_collisions(client, robot_body, wall)
        walls.append(wall)
    return table, walls


def build_platforms(client: int, robot_body: int) -> list[int]:
    ids = []
    for platform in edge_platforms():
        half = (platform.rect.size[0] / 2, platform.rect.size[1] / 2, PLATFORM_HEIGHT / 2)
        pos = (*platform.rect.center, TABLE_TOP_Z + PLATFORM_HEIGHT / 2)
        body = _static_box(client, half, pos, (0.5, 0.55, 0.7, 1.0))
        p.changeDynamics(body, -1, lateralFriction=TABLE_FRICTION, physicsClientId=client)
        disable_robot_collisions(client, robot_body, body)
        ids.append(body)
    return ids


def _dynamic_object_settings(client: int, body: int, friction: float = OBJECT_FRICTION) -> None:
    p.changeDynamics(
        body,
        -1,
        lateralFriction=friction,
        linearDamping=OBJECT_LINEAR_DAMPING,
        angularDamping=OBJECT_ANGULAR_DAMPING,
        physicsClientId=client,
    )


def create_block(client: int, size: np.ndarray, mass: float, position, quaternion, rgba=(0.1, 0.7, 0.2, 1.0)) -> int:
    half = (np.asarray(size) / 2).tolist()
    col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=client)
    vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=list(rgba), physicsClientId=client)
    body = p.createMultiBody(float(mass), col, vis, list(position), list(quaternion), physicsClientId=client)
    _dynamic_object_settings(client, body)
    return body


def mug_global_scaling(scale: float) -> float:
    return float(scale) * MUG_BASE_SCALING


def create_mug(client: int, scale: float, mass: float, position, quaternion, visuals: bool = True) -> int:
    body = p.loadURDF(
        "objects/mug.urdf",
        list(position),
        list(quaternion),
        globalScaling=mug_global_scaling(scale),
        flags=0 if visuals else p.URDF_IGNORE_VISUAL_SHAPES,
        physicsClientId=client,
    )
    p.changeDynamics(body, -1, mass=float(mass), physicsClientId=client)
    _dynamic_object_settings(client, body, MUG_FRICTION)
    return body


def create_ghost(client: int, kind: str, size: np.ndarray, mug_scale: float | None) -> int:
    """A collision-free, massless translucent copy of the object, parked out of view; `render` moves it to the goal."""
    rgba = [1.0, 0.85, 0.1, 0.45]
    if kind == "mug":
        s = mug_global_scaling(mug_scale)
        vis = p.createVisualShape(
            p.GEOM_MESH, fileName="objects/mug.obj", meshScale=[s, s, s], rgbaColor=rgba, physicsClientId=client
        )
    else:
        vis = p.createVisualShape(
            p.GEOM_BOX, halfExtents=(np.asarray(size) / 2).tolist(), rgbaColor=rgba, physicsClientId=client
        )
    return p.createMultiBody(0.0, -1, vis, [0.0, 0.0, -5.0], physicsClientId=client)


GHOST_PARKING = (0.0, 0.0, -5.0)


@dataclass(frozen=True)
class Camera:
    """A fixed third-person view of the play surface for TinyRenderer."""

    target: tuple[float, float, float] = (0.4, -0.01, 0.0)
    distance: float = 0.8
    yaw: float = 0.0
    pitch: float = -55.0
    fov: float = 50.0

    def render(self, client: int, width: int, height: int) -> np.ndarray:
        view = p.computeViewMatrixFromYawPitchRoll(
            list(self.target), self.distance, self.yaw, self.pitch, 0.0, 2, physicsClientId=client
        )
        proj = p.computeProjectionMatrixFOV(self.fov, width / height, 0.05, 5.0, physicsClientId=client)
        _, _, rgba, _, _ = p.getCameraImage(
            width, height, view, proj, renderer=p.ER_TINY_RENDERER, flags=p.ER_NO_SEGMENTATION_MASK,
            physicsClientId=client,
        )
        image = np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)
        return np.ascontiguousarray(image[:, :, :3])
