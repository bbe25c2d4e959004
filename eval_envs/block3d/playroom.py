"""Playroom3D: the block world plus a drawer, a cabinet with a hinged door, and three buttons (built here
with `createMultiBody`; the reference used its own playroom URDF assets, which `pybullet_data` does not have).

Layout on the 0.6 x 0.44 m play surface (robot at +y, looking toward -y; all of it reachable top-down, so the
5-D action of the other worlds is kept):

* drawer (far left): a fixed housing (x 0.12-0.30, y -0.23..-0.08, roofed at 8.5 cm) and a 14 x 14 cm tray on
  a prismatic joint along +y (0 = closed, 0.14 m = open), with a fin handle on its front wall; when open, the
  tray's inside is exposed in front of the housing;
* cabinet (far right): an open-topped pen (x 0.48-0.68, y -0.23..-0.09, 5 cm walls) whose front has a 12 cm
  doorway closed by a door on a vertical hinge at (0.52, -0.085) (0 = closed, pi/2 = swung out toward +y);
* three latching push buttons on the pen floor along its back wall (the reference's buttons sit inside the
  cabinet and latch once pressed);
* free space: the rest of the table, x >= 0.31 (rect A: y 0.05..0.21, rect B: x 0.31..0.46, y -0.22..0.05).

Walls, housing and pen walls do not collide with the robot (as the reference's walls); drawer tray, door,
buttons and block do. `environment_state` (22) = the block's 15 + drawer joint position normalised (0 closed
.. 1 open) and velocity (m/s), cabinet joint position normalised (0 closed .. 1 open) and velocity (rad/s),
buttons pressed (3 x 0/1). Contact = the robot touches the block, the tray, the door or a button.

Primitives (reference "sequential" playroom meta-policy, weights in brackets): block in free space:
`push_left/right` (0.5, along x only), `to_drawer` (2, drawer open), `to_cabinet` (2, cabinet open); block
in the open drawer: `from_drawer` (2); block in the cabinet, door open: `from_cabinet` (2); always:
`drawer_open`/`drawer_close` (1, whichever changes the drawer), `cabinet_open`/`cabinet_close` (1);
door open and the block not in the cabinet: `button_press_1/2/3` (1.25, unpressed buttons). The cabinet is
moved by grasping the door's edge and swinging it along its arc; to/from cabinet carry the block low through
the doorway; to/from drawer lift it over the tray wall.

Deviations: the geometry is ours (top-down reachable; the pen is open-topped, so the button precondition
"door open" is the reference's rule rather than a physical necessity); the block weighs 0.05-0.15 kg like in
the other worlds (the reference playroom's 5-15 g blocks slip out of pybullet's fingers); the reference's
"less likely right after the same move" re-weighting of drawer/cabinet moves is not applied (the sampler is
stateless); buttons are numbered 1-3 (reference 0-2).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as p

from eval_envs.block3d import scene
from eval_envs.block3d.controller import PLAYROOM_MAX_YAW_SPEED
from eval_envs.block3d.env import OBJECT_STATE_NAMES, Bullet3DPlayEnv, ObjectLayout, SceneLayout
from eval_envs.block3d.primitives import (
    MOTION_TIMEOUT,
    PRIMITIVE_TIMEOUT,
    REACH_TIMEOUT,
    WAYPOINT_TOLERANCE,
    YAW_TOLERANCE,
    PrimitiveFamily,
    PrimitiveOption,
    PushFamily,
    Stage,
    StagedPrimitive,
    effect_achieved,
    fixed,
    grasp_point,
    grasp_stages,
    grasped,
    hold_here,
    horizontal_grasp_axes,
    object_geometry,
    object_ready,
    reached,
    release_stage,
    relative_move,
    rise_stage,
    wrist_neutral_yaw,
    yaw_for_closing_direction,
    MAX_GRASP_WIDTH,
)
from eval_envs.block3d.robot import wrap_angle
from eval_envs.block3d.success import (
    CABINET_TOLERANCE_DEG,
    DRAWER_TOLERANCE,
    OBJECT_CRITERIA,
    object_pose_score,
)

Rect = scene.Rect

# --- drawer -----------------------------------------------------------------------------------------------
HOUSING = Rect((0.12, -0.23), (0.30, -0.08))
HOUSING_ROOF_Z = (0.085, 0.095)
TRAY_INNER_X = (0.14, 0.28)
TRAY_CLOSED_INNER_Y = (-0.215, -0.075)
TRAY_WALL = 0.01
TRAY_FLOOR_Z = (0.004, 0.012)
TRAY_WALL_TOP_Z = 0.052
FIN_HALF = (0.03, 0.004, 0.014)  # fin handle on top of the tray's front wall
FIN_TOP_Z = TRAY_WALL_TOP_Z + 2 * FIN_HALF[2]
DRAWER_TRAVEL = 0.14
DRAWER_FRICTION = 3.0  # N, joint motor force holding the tray where it is left
# --- cabinet ----------------------------------------------------------------------------------------------
PEN_INNER = Rect((0.48, -0.23), (0.68, -0.09))
PEN_WALL_HEIGHT = 0.05  # low enough for the hand (it reaches 3.5 cm above the fingertip point) to pass over
DOORWAY_X = (0.52, 0.64)
HINGE = np.array([0.52, -0.085])
DOOR_LENGTH = 0.12
DOOR_THICKNESS = 0.008
DOOR_Z = (0.003, 0.05)
DOOR_OPEN = np.pi / 2
DOOR_FRICTION = 0.3  # N m
DOOR_GRASP_RADIUS = 0.10
# --- buttons ----------------------------------------------------------------------------------------------
BUTTON_XY = ((0.52, -0.205), (0.58, -0.205), (0.64, -0.205))
BUTTON_RADIUS = 0.016
BUTTON_BASE_TOP_Z = 0.006
BUTTON_CAP_HEIGHT = 0.015
BUTTON_TRAVEL = 0.012
BUTTON_PRESSED_BELOW = -0.008
BUTTON_SPRING_FORCE = 3.0  # N
# --- free space -------------------------------------------------------------------------------------------
FREE_SPACE = (Rect((0.31, 0.05), (0.70, 0.21)), Rect((0.31, -0.22), (0.46, 0.05)))
BLOCK_START = Rect((0.33, 0.07), (0.68, 0.19))
#: Low carries between the free space and the cabinet go through this y in front of the doorway.
STAGING_Y = 0.085

PLAYROOM_EXTRA_NAMES = (
    "drawer_position", "drawer_velocity", "cabinet_position", "cabinet_velocity",
    "button_1_pressed", "button_2_pressed", "button_3_pressed",
)  # fmt: skip
DRAWER_INDEX, CABINET_INDEX, BUTTONS_INDEX = 15, 17, 19


def tray_inner(drawer_q: float) -> Rect:
    return Rect((TRAY_INNER_X[0], TRAY_CLOSED_INNER_Y[0] + drawer_q), (TRAY_INNER_X[1], TRAY_CLOSED_INNER_Y[1] + drawer_q))


def in_free_space(position: np.ndarray) -> bool:
    return position[2] < 0.04 and any(r.contains(position) for r in FREE_SPACE)


def in_drawer(position: np.ndarray, drawer_q: float) -> bool:
    return tray_inner(drawer_q).contains(position, margin=-0.005) and position[2] > TRAY_FLOOR_Z[1] - 0.005


def in_cabinet(position: np.ndarray) -> bool:
    return PEN_INNER.contains(position, margin=-0.005) and position[2] < 0.06


def door_grasp_point(angle: float) -> np.ndarray:
    xy = HINGE + DOOR_GRASP_RADIUS * np.array([np.cos(angle), np.sin(angle)])
    return np.array([xy[0], xy[1], DOOR_Z[1] - 0.016])


def _compound(client: int, boxes: list[tuple[tuple, tuple]], rgba) -> tuple[int, int]:
    """(collision, visual) shape arrays from (half extents, centre) boxes."""
    halves = [list(h) for h, _ in boxes]
    centers = [list(c) for _, c in boxes]
    col = p.createCollisionShapeArray([p.GEOM_BOX] * len(boxes), halfExtents=halves, collisionFramePositions=centers,
                                      physicsClientId=client)
    vis = p.createVisualShapeArray([p.GEOM_BOX] * len(boxes), halfExtents=halves, visualFramePositions=centers,
                                   rgbaColors=[list(rgba)] * len(boxes), physicsClientId=client)
    return col, vis


@dataclass
class PlayroomBodies:
    housing: int
    drawer: int
    pen: int
    door: int
    buttons: int


def build_playroom(client: int, robot_body: int, table: int, drawer_q: float, door_q: float) -> PlayroomBodies:
    wood = (0.62, 0.45, 0.3, 1.0)
    # drawer housing: roof and two side walls
    (x0, y0), (x1, y1) = HOUSING.low, HOUSING.high
    roof_half = ((x1 - x0) / 2, (y1 - y0) / 2, (HOUSING_ROOF_Z[1] - HOUSING_ROOF_Z[0]) / 2)
    side_half = (0.005, (y1 - y0) / 2, HOUSING_ROOF_Z[0] / 2)
    cx, cy = HOUSING.center
    col, vis = _compound(client, [
        (roof_half, (cx, cy, sum(HOUSING_ROOF_Z) / 2)),
        (side_half, (x0 + 0.005, cy, HOUSING_ROOF_Z[0] / 2)),
        (side_half, (x1 - 0.005, cy, HOUSING_ROOF_Z[0] / 2)),
    ], wood)
    housing = p.createMultiBody(0.0, col, vis, [0, 0, 0], physicsClientId=client)
    # drawer tray on a prismatic joint (link frame = tray floor centre when closed)
    tx = sum(TRAY_INNER_X) / 2
    ty = sum(TRAY_CLOSED_INNER_Y) / 2
    inner_x = (TRAY_INNER_X[1] - TRAY_INNER_X[0]) / 2
    inner_y = (TRAY_CLOSED_INNER_Y[1] - TRAY_CLOSED_INNER_Y[0]) / 2
    wall_h = (TRAY_WALL_TOP_Z - TRAY_FLOOR_Z[0]) / 2
    wall_zc = (TRAY_WALL_TOP_Z + TRAY_FLOOR_Z[0]) / 2 - TRAY_FLOOR_Z[0]
    floor_h = (TRAY_FLOOR_Z[1] - TRAY_FLOOR_Z[0]) / 2
    t = TRAY_WALL / 2
    col, vis = _compound(client, [
        ((inner_x + TRAY_WALL, inner_y + TRAY_WALL, floor_h), (0, 0, floor_h)),
        ((t, inner_y + TRAY_WALL, wall_h), (-inner_x - t, 0, wall_zc)),
        ((t, inner_y + TRAY_WALL, wall_h), (inner_x + t, 0, wall_zc)),
        ((inner_x, t, wall_h), (0, -inner_y - t, wall_zc)),
        ((inner_x, t, wall_h), (0, inner_y + t, wall_zc)),
        (FIN_HALF, (0, inner_y + t, TRAY_WALL_TOP_Z - TRAY_FLOOR_Z[0] + FIN_HALF[2])),
    ], (0.8, 0.62, 0.4, 1.0))
    drawer = p.createMultiBody(
        0.0, -1, -1, [tx, ty, TRAY_FLOOR_Z[0]],
        linkMasses=[0.3], linkCollisionShapeIndices=[col], linkVisualShapeIndices=[vis],
        linkPositions=[[0, 0, 0]], linkOrientations=[[0, 0, 0, 1]], linkInertialFramePositions=[[0, 0, 0]],
        linkInertialFrameOrientations=[[0, 0, 0, 1]], linkParentIndices=[0], linkJointTypes=[p.JOINT_PRISMATIC],
        linkJointAxis=[[0, 1, 0]], physicsClientId=client,
    )
    p.changeDynamics(drawer, 0, jointLowerLimit=0.0, jointUpperLimit=DRAWER_TRAVEL, lateralFriction=1.0,
                     physicsClientId=client)
    p.resetJointState(drawer, 0, float(drawer_q), 0.0, physicsClientId=client)
    p.setJointMotorControl2(drawer, 0, p.VELOCITY_CONTROL, targetVelocity=0.0, force=DRAWER_FRICTION,
                            physicsClientId=client)
    # cabinet pen: two side walls and the two front pieces beside the doorway
    (px0, py0), (px1, py1) = PEN_INNER.low, PEN_INNER.high
    h = PEN_WALL_HEIGHT / 2
    side = (0.005, (py1 - py0 + 0.01) / 2, h)
    left_piece = ((DOORWAY_X[0] - (px0 - 0.01)) / 2, 0.005, h)
    right_piece = (((px1 + 0.01) - DOORWAY_X[1]) / 2, 0.005, h)
    col, vis = _compound(client, [
        (side, (px0 - 0.005, (py0 + py1 + 0.01) / 2, h)),
        (side, (px1 + 0.005, (py0 + py1 + 0.01) / 2, h)),
        (left_piece, ((px0 - 0.01 + DOORWAY_X[0]) / 2, py1 + 0.005, h)),
        (right_piece, ((DOORWAY_X[1] + px1 + 0.01) / 2, py1 + 0.005, h)),
    ], wood)
    pen = p.createMultiBody(0.0, col, vis, [0, 0, 0], physicsClientId=client)
    # door on a vertical hinge; link frame at the hinge, plate along +x when closed
    door_half = (DOOR_LENGTH / 2, DOOR_THICKNESS / 2, (DOOR_Z[1] - DOOR_Z[0]) / 2)
    door_center = (DOOR_LENGTH / 2, 0.0, (DOOR_Z[0] + DOOR_Z[1]) / 2)
    col, vis = _compound(client, [(door_half, door_center)], (0.35, 0.5, 0.75, 1.0))
    door = p.createMultiBody(
        0.0, -1, -1, [HINGE[0], HINGE[1], 0.0],
        linkMasses=[0.15], linkCollisionShapeIndices=[col], linkVisualShapeIndices=[vis],
        linkPositions=[[0, 0, 0]], linkOrientations=[[0, 0, 0, 1]], linkInertialFramePositions=[list(door_center)],
        linkInertialFrameOrientations=[[0, 0, 0, 1]], linkParentIndices=[0], linkJointTypes=[p.JOINT_REVOLUTE],
        linkJointAxis=[[0, 0, 1]], physicsClientId=client,
    )
    p.changeDynamics(door, 0, jointLowerLimit=0.0, jointUpperLimit=DOOR_OPEN, lateralFriction=1.0,
                     physicsClientId=client)
    p.resetJointState(door, 0, float(door_q), 0.0, physicsClientId=client)
    p.setJointMotorControl2(door, 0, p.VELOCITY_CONTROL, targetVelocity=0.0, force=DOOR_FRICTION,
                            physicsClientId=client)
    # buttons: a base plate with three spring-loaded caps on prismatic joints
    bx = [xy[0] for xy in BUTTON_XY]
    plate_half = ((max(bx) - min(bx)) / 2 + 0.025, 0.022, BUTTON_BASE_TOP_Z / 2)
    plate_center = np.array([(max(bx) + min(bx)) / 2, BUTTON_XY[0][1], BUTTON_BASE_TOP_Z / 2])
    base_col = p.createCollisionShape(p.GEOM_BOX, halfExtents=plate_half, physicsClientId=client)
    base_vis = p.createVisualShape(p.GEOM_BOX, halfExtents=plate_half, rgbaColor=(0.3, 0.3, 0.3, 1),
                                   physicsClientId=client)
    caps_col, caps_vis, caps_pos = [], [], []
    for i, (x, y) in enumerate(BUTTON_XY):
        caps_col.append(p.createCollisionShape(p.GEOM_CYLINDER, radius=BUTTON_RADIUS, height=BUTTON_CAP_HEIGHT,
                                               physicsClientId=client))
        caps_vis.append(p.createVisualShape(p.GEOM_CYLINDER, radius=BUTTON_RADIUS, length=BUTTON_CAP_HEIGHT,
                                            rgbaColor=((0.2, 0.3, 0.9, 1), (0.2, 0.8, 0.3, 1), (0.9, 0.8, 0.1, 1))[i],
                                            physicsClientId=client))
        caps_pos.append([x - plate_center[0], y - plate_center[1], plate_half[2] + BUTTON_CAP_HEIGHT / 2])
    buttons = p.createMultiBody(
        0.0, base_col, base_vis, plate_center.tolist(),
        linkMasses=[0.02] * 3, linkCollisionShapeIndices=caps_col, linkVisualShapeIndices=caps_vis,
        linkPositions=caps_pos, linkOrientations=[[0, 0, 0, 1]] * 3, linkInertialFramePositions=[[0, 0, 0]] * 3,
        linkInertialFrameOrientations=[[0, 0, 0, 1]] * 3, linkParentIndices=[0] * 3,
        linkJointTypes=[p.JOINT_PRISMATIC] * 3, linkJointAxis=[[0, 0, 1]] * 3, physicsClientId=client,
    )
    for i in range(3):
        p.changeDynamics(buttons, i, jointLowerLimit=-BUTTON_TRAVEL, jointUpperLimit=0.0, physicsClientId=client)
    # collision bookkeeping
    for fixed_body in (housing, pen):
        scene.disable_robot_collisions(client, robot_body, fixed_body)
        p.changeDynamics(fixed_body, -1, lateralFriction=scene.TABLE_FRICTION, physicsClientId=client)
    pairs = [(drawer, 0, housing, -1), (drawer, 0, table, -1), (door, 0, pen, -1), (door, 0, table, -1)]
    pairs += [(buttons, link, other, -1) for link in (-1, 0, 1, 2) for other in (pen, table)]
    for a, la, b, lb in pairs:
        p.setCollisionFilterPair(a, b, la, lb, 0, physicsClientId=client)
    return PlayroomBodies(housing, drawer, pen, door, buttons)


class Playroom3DEnv(Bullet3DPlayEnv):
    """Playroom3D: block, drawer, cabinet door and buttons (see the module docstring)."""

    object_kind = "block"
    with_platforms = False
    max_yaw_speed = PLAYROOM_MAX_YAW_SPEED
    environment_state_names = OBJECT_STATE_NAMES + PLAYROOM_EXTRA_NAMES
    primitive_names = (
        "push_left", "push_right", "drawer_open", "drawer_close", "cabinet_open", "cabinet_close",
        "to_drawer", "from_drawer", "to_cabinet", "from_cabinet", "button_press_1", "button_press_2",
        "button_press_3",
    )  # fmt: skip

    eval_setup_primitives = {"from_drawer": "to_drawer", "from_cabinet": "to_cabinet"}

    def __init__(self, render_mode: str | None = None, render_width: int = 256, render_height: int = 256):
        super().__init__(render_mode=render_mode, render_width=render_width, render_height=render_height)
        self.bodies: PlayroomBodies | None = None
        self.buttons_latched = [False, False, False]

    # ------------------------------------------------------------------ layout and build
    def _sample_object(self, rng: np.random.Generator) -> ObjectLayout:
        size = tuple(float(v) for v in rng.uniform(0.025, 0.055, 3))
        # the reference playroom uses 0.005-0.015 kg; blocks that light slip out of the fingers in pybullet
        mass = float(rng.uniform(0.05, 0.15))
        yaw = float(rng.uniform(-np.pi / 4, np.pi / 4))
        margin = float(np.hypot(size[0], size[1]) / 2 + 0.005)
        xy = rng.uniform(np.array(BLOCK_START.low) + margin, np.array(BLOCK_START.high) - margin)
        quat = tuple(float(v) for v in p.getQuaternionFromEuler((0.0, 0.0, yaw)))
        return ObjectLayout("block", size, mass, (float(xy[0]), float(xy[1]), size[2] / 2), quat)

    def object_start_region(self) -> scene.Rect:
        return BLOCK_START

    def _sample_layout(self, rng: np.random.Generator) -> SceneLayout:
        layout = super()._sample_layout(rng)
        drawer_q = DRAWER_TRAVEL if rng.random() < 0.5 else 0.0  # reference: drawer and cabinet snap open/closed
        door_q = DOOR_OPEN - 0.1 if rng.random() < 0.5 else 0.0
        return SceneLayout(layout.arm_q, layout.gripper, layout.obj, (float(drawer_q), float(door_q)))

    def _build_extras(self, layout: SceneLayout) -> None:
        drawer_q, door_q = layout.articulation_q
        self.bodies = build_playroom(self.client, self.robot.body, self.table_id, drawer_q, door_q)
        self.buttons_latched = [False, False, False]
        for i in range(3):
            self._drive_button(i)

    def _drive_button(self, index: int) -> None:
        """Spring back to the top, or (once pressed) latch at the bottom."""
        latched = self.buttons_latched[index]
        p.setJointMotorControl2(
            self.bodies.buttons, index, p.POSITION_CONTROL,
            targetPosition=-BUTTON_TRAVEL if latched else 0.0,
            force=2 * BUTTON_SPRING_FORCE if latched else BUTTON_SPRING_FORCE,
            physicsClientId=self.client,
        )

    def _before_physics_step(self) -> None:
        if self.bodies is None:
            return
        for i in range(3):
            if not self.buttons_latched[i] and self.button_joint(i) < BUTTON_PRESSED_BELOW:
                self.buttons_latched[i] = True
                self._drive_button(i)

    # ------------------------------------------------------------------ state
    def button_joint(self, index: int) -> float:
        return float(p.getJointState(self.bodies.buttons, index, physicsClientId=self.client)[0])

    def drawer_q(self) -> float:
        return float(p.getJointState(self.bodies.drawer, 0, physicsClientId=self.client)[0])

    def door_q(self) -> float:
        return float(p.getJointState(self.bodies.door, 0, physicsClientId=self.client)[0])

    def environment_state(self) -> np.ndarray:
        drawer = p.getJointState(self.bodies.drawer, 0, physicsClientId=self.client)
        door = p.getJointState(self.bodies.door, 0, physicsClientId=self.client)
        extras = [
            drawer[0] / DRAWER_TRAVEL, drawer[1], door[0] / DOOR_OPEN, door[1],
            *[1.0 if latched else 0.0 for latched in self.buttons_latched],
        ]
        return np.concatenate([self.object_state(), extras])

    def interactive_body_ids(self) -> list[int]:
        if self.bodies is None:
            return [self.object_id]
        return [self.object_id, self.bodies.drawer, self.bodies.door, self.bodies.buttons]

    def floor_region_at(self, position: np.ndarray) -> scene.Rect | None:
        for region in FREE_SPACE:
            if region.contains(position) and position[2] < 0.04:
                return region
        return None

    def static_obstacle_ids(self, exclude_platform=None) -> list[int]:
        return self.wall_ids + [self.bodies.housing, self.bodies.pen, self.bodies.drawer, self.bodies.door]

    @property
    def floor(self) -> scene.Rect:
        return FREE_SPACE[0]

    # ------------------------------------------------------------------ primitives and success
    def primitive_families(self) -> list:
        return [
            PushFamily(weight=0.5, axes=(0,)),
            ToDrawerFamily(weight=2.0),
            FromDrawerFamily(weight=2.0),
            ToCabinetFamily(weight=2.0),
            FromCabinetFamily(weight=2.0),
            DrawerMoveFamily(weight=1.0),
            CabinetMoveFamily(weight=1.0),
            ButtonPressFamily(weight=1.25),
        ]

    def primitive_effect_achieved(self, name: str, start_state: np.ndarray, end_state: np.ndarray) -> bool:
        return playroom_effect_achieved(name, start_state, end_state)

    def success_score(self, primitive_name: str, environment_state: np.ndarray, goal: np.ndarray) -> float:
        return playroom_success_score(primitive_name, environment_state, goal)


# ----------------------------------------------------------------------------------------------------------
# success and effects
def playroom_success_score(name: str, state: np.ndarray, goal: np.ndarray) -> float:
    state = np.asarray(state, dtype=np.float64)
    goal = np.asarray(goal, dtype=np.float64)
    if name.startswith("drawer_"):
        return float(abs(state[DRAWER_INDEX] - goal[DRAWER_INDEX]) < DRAWER_TOLERANCE)
    if name.startswith("cabinet_"):
        angle = abs(state[CABINET_INDEX] - goal[CABINET_INDEX]) * DOOR_OPEN
        return float(angle < np.deg2rad(CABINET_TOLERANCE_DEG))
    if name.startswith("button_press_"):
        index = int(name.rsplit("_", 1)[1]) - 1
        return float(state[BUTTONS_INDEX + index] > 0.5)
    return object_pose_score(OBJECT_CRITERIA[name], state, goal)


def playroom_effect_achieved(name: str, start: np.ndarray, end: np.ndarray) -> bool:
    drawer0, drawer1 = start[DRAWER_INDEX], end[DRAWER_INDEX]
    door0, door1 = start[CABINET_INDEX], end[CABINET_INDEX]
    position = end[0:3]
    if name == "drawer_open":
        return bool(drawer1 >= 0.85 and drawer1 - drawer0 >= 0.3)
    if name == "drawer_close":
        return bool(drawer1 <= 0.15 and drawer0 - drawer1 >= 0.3)
    if name == "cabinet_open":
        return bool(door1 >= 0.8 and door1 - door0 >= 0.3)
    if name == "cabinet_close":
        return bool(door1 <= 0.15 and door0 - door1 >= 0.3)
    if name.startswith("button_press_"):
        index = int(name.rsplit("_", 1)[1]) - 1
        return bool(end[BUTTONS_INDEX + index] > 0.5 and start[BUTTONS_INDEX + index] < 0.5)
    if name == "to_drawer":
        return in_drawer(position, drawer1 * DRAWER_TRAVEL)
    if name == "to_cabinet":
        return in_cabinet(position)
    if name in ("from_drawer", "from_cabinet"):
        return in_free_space(position)
    return effect_achieved(name, start, end)


# ----------------------------------------------------------------------------------------------------------
# primitive families
def _block_state(env: Playroom3DEnv):
    geometry = object_geometry(env)
    return geometry, env.drawer_q(), env.door_q()


def _arc_yaws(start_yaw: float, angles: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """Yaws following the door (start_yaw + angle change), shifted by pi if that keeps the wrist in range."""
    best, best_dev = None, np.inf
    for shift in (0.0, np.pi, -np.pi):
        yaws = start_yaw + shift + (angles - angles[0])
        dev = max(abs(wrap_angle(y - wrist_neutral_yaw(xy))) for y in yaws)
        if dev < best_dev:
            best, best_dev = yaws, dev
    return best


def finger_flare(height_above_tip: float) -> float:
    """Thickness of a Panda finger along the closing axis at a height above the end-effector point (its outer
    face flares from 1.5 cm at the fingertip to 2.6 cm at the finger root, measured by ray casts)."""
    t = np.clip((height_above_tip + 0.008) / 0.038, 0.0, 1.0)
    return float(0.0151 + t * (0.0264 - 0.0151))


def fingers_fit(grasp: np.ndarray, closing_angle: float, opening_per_finger: float, region: Rect,
                wall_top_z: float) -> bool:
    """The fingers (opened `opening_per_finger` each side) clear the walls of `region` (up to `wall_top_z`)."""
    u = np.array([np.cos(closing_angle), np.sin(closing_angle)])
    v = np.array([-u[1], u[0]])
    reach = opening_per_finger + finger_flare(wall_top_z - grasp[2])
    corners = [grasp[:2] + a * reach * u + b * 0.015 * v for a in (-1, 1) for b in (-1, 1)]
    return all(region.contains(c, margin=0.002) for c in corners)


def hand_clears_fin(grasp: np.ndarray, closing_angle: float, drawer_q: float) -> bool:
    """The hand (20 cm wide along the finger axis, its underside 3.5 cm above the end-effector point) does
    not come down on the drawer's fin handle."""
    if grasp[2] + 0.035 > FIN_TOP_Z:
        return True
    u = np.array([np.cos(closing_angle), np.sin(closing_angle)])
    v = np.array([-u[1], u[0]])
    fin = np.array([sum(TRAY_INNER_X) / 2, TRAY_CLOSED_INNER_Y[1] + TRAY_WALL / 2 + drawer_q])
    corners = [fin + np.array([a * FIN_HALF[0], b * FIN_HALF[1]]) for a in (-1, 1) for b in (-1, 1)]
    for corner in corners:
        rel = corner - grasp[:2]
        if abs(float(rel @ u)) < 0.105 + 0.005 and abs(float(rel @ v)) < 0.02 + 0.005:
            return False
    return True


def _grasp_choice(env, geometry, rng, prefer_closing_along_y: bool = False, inside: Rect | None = None):
    axes = [a for a in horizontal_grasp_axes(env, geometry) if a[1] <= MAX_GRASP_WIDTH]
    if inside is not None:
        grasp = grasp_point(env, geometry)
        drawer_q = env.drawer_q()
        axes = [a for a in axes
                if fingers_fit(grasp, a[0], (1 - _tight_open_command(a[1])) * 0.04, inside, TRAY_WALL_TOP_Z)
                and hand_clears_fin(grasp, a[0], drawer_q)]
    if not axes:
        return None
    if prefer_closing_along_y:  # fingers in front of / behind the block along a +-y path
        axes.sort(key=lambda a: abs(np.cos(a[0])))
        return axes[0]
    return axes[int(rng.integers(len(axes)))]


def _carry_primitive(
    name: str, env: Playroom3DEnv, geometry, rng, retreat: bool, waypoints_xy: list[np.ndarray],
    place_xy: np.ndarray, place_support_z: float, carry_clearance: float, tight: bool,
    prefer_closing_along_y: bool, inside: Rect | None = None,
) -> StagedPrimitive | None:
    """Grasp the block (fingers opened just wider than it when `tight`, and fitting `inside`), lift it
    `carry_clearance` above its bottom, follow the waypoints, set it down at `place_xy` on `place_support_z`,
    release, retreat up."""
    choice = _grasp_choice(env, geometry, rng, prefer_closing_along_y, inside)
    if choice is None:
        return None
    closing_angle, width = choice
    open_gripper = _tight_open_command(width) if tight else 0.0
    grasp = grasp_point(env, geometry)
    yaw = yaw_for_closing_direction(closing_angle, grasp[:2])
    above_bottom = grasp[2] - geometry.aabb_low[2]
    carry_z = geometry.aabb_low[2] + above_bottom + carry_clearance
    carry_z = max(carry_z, place_support_z + above_bottom + 0.01)
    place = np.array([place_xy[0], place_xy[1], place_support_z + above_bottom + float(rng.uniform(0.004, 0.01))])
    stages = grasp_stages(env, geometry, grasp, yaw, float(rng.uniform(0.08, 0.12)), width, open_gripper)
    stages.append(Stage("lift", fixed([grasp[0], grasp[1], carry_z], yaw, 1.0), MOTION_TIMEOUT,
                        reached(WAYPOINT_TOLERANCE, YAW_TOLERANCE, np.inf)))
    for i, xy in enumerate(waypoints_xy + [place_xy]):
        stages.append(Stage(f"carry_{i}", fixed([xy[0], xy[1], carry_z], yaw, 1.0), MOTION_TIMEOUT,
                            reached(WAYPOINT_TOLERANCE, YAW_TOLERANCE, np.inf)))
    stages += [
        Stage("place", fixed(place, yaw, 1.0), MOTION_TIMEOUT, reached(0.006, YAW_TOLERANCE, np.inf)),
        release_stage(hold_here(0.0, yaw)),
        Stage("retreat", relative_move(np.array([0.0, 0.0, float(rng.uniform(0.08, 0.12))]), 0.0, yaw),
              MOTION_TIMEOUT, reached(WAYPOINT_TOLERANCE), after_motion=True),
    ]
    return StagedPrimitive(name, stages, retreat=retreat, timeout=int(1.5 * PRIMITIVE_TIMEOUT))


def _free_space_target(rng, half: float) -> np.ndarray:
    region = FREE_SPACE[0]
    low = np.array(region.low) + half + 0.02
    high = np.array(region.high) - half - 0.02
    return rng.uniform(low, high)


def _tight_open_command(width: float) -> float:
    """Open the fingers only a little wider than the object (for grasps inside the tray or the pen)."""
    return float(np.clip(1.0 - (width + 0.02) / 0.08, 0.0, 0.6))


@dataclass
class ToDrawerFamily(PrimitiveFamily):
    weight: float = 2.0

    def options(self, env: Playroom3DEnv) -> list[PrimitiveOption]:
        geometry, drawer_q, _ = _block_state(env)
        if not object_ready(env) or not in_free_space(geometry.position) or drawer_q / DRAWER_TRAVEL < 0.5:
            return []
        half = float(np.max(np.abs(geometry.aabb_high[:2] - geometry.center[:2])))
        inner = tray_inner(drawer_q)
        y_low = max(inner.low[1], HOUSING.high[1]) + half + 0.006
        y_high = inner.high[1] - half - 0.004
        x_low, x_high = inner.low[0] + half + 0.004, inner.high[0] - half - 0.004
        if y_low > y_high or x_low > x_high:
            return []

        def build(rng, retreat):  # near the middle of the exposed part, so it can be grasped out again
            x_mid, y_mid = (x_low + x_high) / 2, (y_low + y_high) / 2
            target = np.array([
                rng.uniform(max(x_low, x_mid - 0.01), min(x_high, x_mid + 0.01)),
                rng.uniform(max(y_low, y_mid - 0.01), min(y_high, y_mid + 0.01)),
            ])
            clearance = TRAY_WALL_TOP_Z + 0.03 - geometry.aabb_low[2]
            return _carry_primitive("to_drawer", env, geometry, rng, retreat, [], target, TRAY_FLOOR_Z[1],
                                    clearance, False, False)

        return [PrimitiveOption("to_drawer", 1.0, build)]


@dataclass
class FromDrawerFamily(PrimitiveFamily):
    weight: float = 2.0

    def options(self, env: Playroom3DEnv) -> list[PrimitiveOption]:
        geometry, drawer_q, _ = _block_state(env)
        if drawer_q / DRAWER_TRAVEL < 0.5 or not env.is_object_upright() or not in_drawer(geometry.position, drawer_q):
            return []
        if geometry.aabb_low[1] < HOUSING.high[1] + 0.003:  # partly under the housing roof: stuck
            return []
        inner = tray_inner(drawer_q)
        if _grasp_choice(env, geometry, np.random.default_rng(0), inside=inner) is None:
            return []

        def build(rng, retreat):
            half = float(np.max(np.abs(geometry.aabb_high[:2] - geometry.center[:2])))
            target = _free_space_target(rng, half)
            clearance = TRAY_WALL_TOP_Z + 0.03 - geometry.aabb_low[2]
            return _carry_primitive("from_drawer", env, geometry, rng, retreat, [], target, scene.TABLE_TOP_Z,
                                    clearance, True, False, inside=inner)

        return [PrimitiveOption("from_drawer", 1.0, build)]


@dataclass
class ToCabinetFamily(PrimitiveFamily):
    weight: float = 2.0

    def options(self, env: Playroom3DEnv) -> list[PrimitiveOption]:
        geometry, _, door_q = _block_state(env)
        if not object_ready(env) or not in_free_space(geometry.position) or door_q / DOOR_OPEN < 0.75:
            return []
        half = float(np.max(np.abs(geometry.aabb_high[:2] - geometry.center[:2])))
        door_center = sum(DOORWAY_X) / 2
        if half > (DOORWAY_X[1] - DOORWAY_X[0]) / 2 - 0.015:
            return []

        def build(rng, retreat):
            x = door_center + rng.uniform(-0.01, 0.01)
            waypoints = []
            if geometry.position[1] < STAGING_Y - 0.01:  # leave rect B toward +y before turning to the doorway
                waypoints.append(np.array([geometry.position[0], STAGING_Y]))
            waypoints.append(np.array([x, STAGING_Y]))
            target = np.array([door_center + rng.uniform(-0.02, 0.02), rng.uniform(-0.15, -0.13)])
            return _carry_primitive("to_cabinet", env, geometry, rng, retreat, waypoints, target, scene.TABLE_TOP_Z,
                                    0.012, False, True)

        return [PrimitiveOption("to_cabinet", 1.0, build)]


@dataclass
class FromCabinetFamily(PrimitiveFamily):
    weight: float = 2.0

    def options(self, env: Playroom3DEnv) -> list[PrimitiveOption]:
        geometry, _, door_q = _block_state(env)
        if door_q / DOOR_OPEN < 0.75 or not env.is_object_upright() or not in_cabinet(geometry.position):
            return []
        half = float(np.max(np.abs(geometry.aabb_high[:2] - geometry.center[:2])))
        if half > (DOORWAY_X[1] - DOORWAY_X[0]) / 2 - 0.015:
            return []
        if _grasp_choice(env, geometry, np.random.default_rng(0)) is None:
            return []

        def build(rng, retreat):
            door_center = sum(DOORWAY_X) / 2
            waypoints = [np.array([door_center, geometry.position[1]]), np.array([door_center, STAGING_Y])]
            target = _free_space_target(rng, half)
            return _carry_primitive("from_cabinet", env, geometry, rng, retreat, waypoints, target,
                                    scene.TABLE_TOP_Z, 0.012, True, True)

        return [PrimitiveOption("from_cabinet", 1.0, build)]


@dataclass
class DrawerMoveFamily(PrimitiveFamily):
    """`drawer_open` / `drawer_close`: grasp the fin handle, pull or push the tray all the way."""

    weight: float = 1.0

    def options(self, env: Playroom3DEnv) -> list[PrimitiveOption]:
        drawer_q = env.drawer_q()
        opening = drawer_q / DRAWER_TRAVEL < 0.5
        name = "drawer_open" if opening else "drawer_close"
        return [PrimitiveOption(name, 1.0, lambda rng, retreat: self._build(env, drawer_q, opening, name, rng, retreat))]

    @staticmethod
    def _build(env, drawer_q: float, opening: bool, name: str, rng, retreat: bool) -> StagedPrimitive:
        fin = np.array([sum(TRAY_INNER_X) / 2 + rng.uniform(-0.01, 0.01),
                        TRAY_CLOSED_INNER_Y[1] + TRAY_WALL / 2 + drawer_q, FIN_TOP_Z - 0.014])
        yaw = yaw_for_closing_direction(np.pi / 2, fin[:2])
        target_q = DRAWER_TRAVEL - 0.004 if opening else 0.002
        end = fin + np.array([0.0, target_q - drawer_q, 0.0])
        safe_z = HOUSING_ROOF_Z[1] + 0.04
        stages = [
            rise_stage(safe_z, 0.0),
            Stage("reach_above", fixed(fin + [0, 0, 0.06], yaw, 0.0), REACH_TIMEOUT, reached(WAYPOINT_TOLERANCE)),
            Stage("reach", fixed(fin, yaw, 0.0), REACH_TIMEOUT, reached(0.004), required=True),
            Stage("grasp", fixed(fin, yaw, 1.0), 20, grasped(2 * FIN_HALF[1])),
            Stage("squeeze", hold_here(1.0, yaw), 2),
            Stage("pull" if opening else "push", fixed(end, yaw, 1.0), MOTION_TIMEOUT,
                  reached(0.005, YAW_TOLERANCE, np.inf)),
            release_stage(hold_here(0.0, yaw)),
            Stage("retreat", relative_move(np.array([0.0, 0.0, float(rng.uniform(0.06, 0.1))]), 0.0, yaw),
                  MOTION_TIMEOUT, reached(WAYPOINT_TOLERANCE), after_motion=True),
        ]
        return StagedPrimitive(name, stages, retreat=retreat)


def _block_in_door_sweep(env: Playroom3DEnv) -> bool:
    geometry = object_geometry(env)
    radius = float(np.max(np.abs(geometry.aabb_high[:2] - geometry.center[:2])))
    rel = geometry.center[:2] - HINGE
    return rel[1] > -radius - 0.01 and np.linalg.norm(rel) < DOOR_LENGTH + radius + 0.01 and rel[0] > -radius - 0.01


@dataclass
class CabinetMoveFamily(PrimitiveFamily):
    """`cabinet_open` / `cabinet_close`: grasp the door's top edge near its free end and swing it on its arc."""

    weight: float = 1.0

    def options(self, env: Playroom3DEnv) -> list[PrimitiveOption]:
        door_q = env.door_q()
        opening = door_q / DOOR_OPEN < 0.5
        if _block_in_door_sweep(env):
            return []
        name = "cabinet_open" if opening else "cabinet_close"
        return [PrimitiveOption(name, 1.0, lambda rng, retreat: self._build(env, door_q, opening, name, rng, retreat))]

    @staticmethod
    def _build(env, door_q: float, opening: bool, name: str, rng, retreat: bool) -> StagedPrimitive:
        target_q = DOOR_OPEN - 0.06 if opening else 0.0
        n = int(np.ceil(abs(target_q - door_q) / np.deg2rad(12.0)))
        angles = np.linspace(door_q, target_q, n + 1)
        start = door_grasp_point(door_q)
        yaws = _arc_yaws(yaw_for_closing_direction(door_q + np.pi / 2, start[:2]), angles, start[:2])
        safe_z = DOOR_Z[1] + 0.05
        stages = [
            rise_stage(safe_z, 0.0),
            Stage("reach_above", fixed(start + [0, 0, 0.06], yaws[0], 0.0), REACH_TIMEOUT, reached(WAYPOINT_TOLERANCE)),
            Stage("reach", fixed(start, yaws[0], 0.0), REACH_TIMEOUT, reached(0.004), required=True),
            Stage("grasp", fixed(start, yaws[0], 1.0), 20, grasped(DOOR_THICKNESS)),
            Stage("squeeze", hold_here(1.0, yaws[0]), 2),
        ]
        for k in range(1, n + 1):
            last = k == n
            stages.append(Stage(
                f"swing_{k}", fixed(door_grasp_point(angles[k]), yaws[k], 1.0), 25 if last else 12,
                reached(0.006 if last else 0.015, 0.05 if last else 0.15, np.inf),
            ))
        stages += [
            release_stage(hold_here(0.0, yaws[-1])),
            Stage("retreat", relative_move(np.array([0.0, 0.0, float(rng.uniform(0.06, 0.1))]), 0.0, yaws[-1]),
                  MOTION_TIMEOUT, reached(WAYPOINT_TOLERANCE), after_motion=True),
        ]
        return StagedPrimitive(name, stages, retreat=retreat, timeout=int(1.5 * PRIMITIVE_TIMEOUT))


@dataclass
class ButtonPressFamily(PrimitiveFamily):
    """`button_press_<i>`: closed fingers over the button, press it down until it latches, retreat up."""

    weight: float = 1.25

    def options(self, env: Playroom3DEnv) -> list[PrimitiveOption]:
        geometry = object_geometry(env)
        if env.door_q() / DOOR_OPEN < 0.75 or in_cabinet(geometry.position):
            return []
        return [
            PrimitiveOption(f"button_press_{i + 1}", 1.0, lambda rng, retreat, i=i: self._build(env, i, rng, retreat))
            for i in range(3)
            if not env.buttons_latched[i]
        ]

    @staticmethod
    def _build(env, index: int, rng, retreat: bool) -> StagedPrimitive:
        x, y = BUTTON_XY[index]
        yaw = wrist_neutral_yaw(np.array([x, y])) + float(rng.uniform(-0.5, 0.5))
        cap_top = BUTTON_BASE_TOP_Z + BUTTON_CAP_HEIGHT
        press_z = cap_top - BUTTON_TRAVEL + 0.0113 - 0.002  # fingertips a little past the cap's full travel
        above = np.array([x, y, PEN_WALL_HEIGHT + 0.04])
        stages = [
            rise_stage(PEN_WALL_HEIGHT + 0.04, 1.0),
            Stage("reach_above", fixed(above, yaw, 1.0), REACH_TIMEOUT, reached(WAYPOINT_TOLERANCE)),
            Stage("press", fixed([x, y, press_z], yaw, 1.0), 20, lambda e, t: e.buttons_latched[index]),
            Stage("hold", hold_here(1.0, yaw), 2),
            Stage("retreat", fixed(above + [0, 0, float(rng.uniform(0.0, 0.04))], yaw, 1.0), MOTION_TIMEOUT,
                  reached(WAYPOINT_TOLERANCE), after_motion=True),
        ]
        return StagedPrimitive(f"button_press_{index + 1}", stages, retreat=retreat)
