"""The Block2D play world of PLATO (CoRL 2022), re-implemented on pymunk 7.4.

Faithful to `plato_reference.md` §1 (StackBlockEnv2D of `Stanford-ILIAD/plato_sandbox`):

* a 400 x 400 world, y up, gravity (0, -100), damping 0.75, four boundary segments and three static ledges
  (radius 3, friction 0.4, elasticity 1);
* one dynamic block (random size, mass 10, corner radius 3, friction 0.2, speed capped at 100 units/s);
* a kinematic 40 x 40 ego whose velocity is set every physics sub-step, kept inside [1, 399], cut back when the
  contact impulse on it exceeds 50 000 (the recoil rule), and that can tether the block with a SlideJoint;
* 10 Hz control, 25 physics sub-steps of 1/250 s per control step.

The action is what every policy outputs and the datasets store, `[target_x, target_y, target_grab]`: the env
turns it into the reference's raw action with the online post-processing of the reference
(velocity = clip(Kp * (target - ego), +-150), Kp = (1.5, 5); grab = target_grab > 0.25).

Snapshots (`get_state` / `set_state`) are replay recipes: the reset layout, the RNG state, and the actions applied
since the reset. `pymunk.Space.copy()` is not exact mid-contact (cached arbiter impulses are lost), while replaying
the same actions on a freshly built world is bit-exact; `set_state` costs one step (~0.1 ms) per replayed action.

Speed notes (the datasets have ~540k frames):

* the block's velocity cap is a Python velocity callback in the reference; it can only act when the block's
  speed is near the cap, so the env installs it only for the sub-steps that start with the block at >= 99.5
  units/s (below that, gravity and damping over one sub-step cannot exceed 100, and pymunk's default C
  integrator gives bit-identical results);
* ego/block contact comes from begin/separate collision callbacks (they run only when contact starts or ends);
  the recoil rule reads the impulse of the live ego/block arbiter directly;
* the sub-step loop calls pymunk's own cffi binding (`pymunk._chipmunk_cffi.lib`, the C functions behind
  `Space.step`, `Body.velocity`, ...) to avoid the wrappers' per-call overhead; keep_in_bounds is only evaluated
  in steps that start within reach of the bounds.

`tests/test_block2d_env.py` checks this loop bit for bit against a literal public-API version of the reference's
sub-step loop (`each_arbiter`, speed cap always installed, bounds every sub-step, `shape_query` contact).
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
import pymunk
from pymunk._chipmunk_cffi import lib as _cp  # pymunk's own cffi binding (hot loop only)

from eval_envs.base import PlayEnv, Primitive

# ------------------------------------------------------------------------------------------------------------------
# World constants (plato_reference.md §1)
# ------------------------------------------------------------------------------------------------------------------
GRID_SIZE = 400.0
GRAVITY = (0.0, -100.0)
DAMPING = 0.75
WALL_RADIUS = 3.0
STATIC_FRICTION = 0.4
STATIC_ELASTICITY = 1.0
#: The three static ledges: left (y=250), right (lowest, y=150), middle (highest, y=300), each 100 units wide.
LEDGES: tuple[tuple[tuple[float, float], tuple[float, float]], ...] = (
    ((0.0, 250.0), (100.0, 250.0)),
    ((300.0, 150.0), (400.0, 150.0)),
    ((200.0, 300.0), (300.0, 300.0)),
)

BLOCK_MASS = 10.0
BLOCK_CORNER_RADIUS = 3.0
BLOCK_FRICTION = 0.2
BLOCK_MAX_SPEED = 100.0
BLOCK_SIZE_LOW = (30.0, 30.0)
BLOCK_SIZE_HIGH = (60.0, 80.0)
#: The reference's nominal block size; it sets the start slots and the primitives' reach tolerance unit.
NOMINAL_BLOCK_SIZE = (40.0, 80.0)

EGO_SIZE = 40.0
EGO_FRICTION = 0.2
#: keep_in_bounds: the ego's centre is kept within [BOUNDS_MARGIN, GRID_SIZE - BOUNDS_MARGIN].
BOUNDS_MARGIN = 1.0
#: Recoil rule: above this total contact impulse on the ego, its commanded velocity is cut back.
RECOIL_IMPULSE = 50000.0
RECOIL_REVERSE = 1.5
RECOIL_KEEP = 0.3

#: Tether (grab): attach within GRAB_RANGE_FACTOR * max(ego size, largest block side) of the ego centre.
GRAB_RANGE_FACTOR = 1.5
TETHER_MIN_FRACTION = 0.5
TETHER_MAX_FORCE = 10000.0
TETHER_BREAK_IMPULSE = 50000.0

CONTROL_DT = 0.1
SUB_DT = 1.0 / 250.0


def _count_substeps(dt: float, sub_dt: float) -> int:
    """Number of sub-steps of the reference's `while x < dt: x += sub_dt` loop (25 for 0.1 and 1/250)."""
    elapsed, count = 0.0, 0
    while elapsed < dt:
        elapsed += sub_dt
        count += 1
    return count


N_SUBSTEPS = _count_substeps(CONTROL_DT, SUB_DT)
#: A slide joint's impulse is clamped to max_force * dt, so with these constants the break rule can never fire;
#: the check is kept (and skipped when impossible) so that changing the constants keeps the reference's rule.
TETHER_CAN_BREAK = TETHER_MAX_FORCE * SUB_DT > TETHER_BREAK_IMPULSE

INIT_STEPS = 30
INIT_DT = 0.1
MAX_INIT_ANGLE = math.pi / 10

#: Start slots: x index 0..floor(400 / 60) - 1, y index 0..1, pitch 50, plus half the nominal block size.
SLOT_PITCH = 50.0
SLOT_COLUMNS = int(GRID_SIZE // BLOCK_SIZE_HIGH[0])
SLOT_ROWS = 2
START_SLOTS: tuple[tuple[float, float], ...] = tuple(
    (col * SLOT_PITCH + 0.5 * NOMINAL_BLOCK_SIZE[0], row * SLOT_PITCH + 0.5 * NOMINAL_BLOCK_SIZE[1])
    for row in range(SLOT_ROWS)
    for col in range(SLOT_COLUMNS)
)

#: Online action post-processing of the reference (posact mode).
KP = (1.5, 5.0)
MAX_EGO_SPEED = 150.0
GRAB_THRESHOLD = 0.25

#: The ego can move at most this far in one control step (|v| <= 150 * sqrt(2)); keep_in_bounds is only checked
#: in the steps that start closer than this to the bounds.
_MAX_TRAVEL_PER_STEP = MAX_EGO_SPEED * math.sqrt(2.0) * CONTROL_DT + 1.0
#: Below this speed one sub-step of gravity + damping cannot exceed BLOCK_MAX_SPEED (|v'| <= |v| + 100 / 250).
_CAP_SPEED_SQ = (BLOCK_MAX_SPEED - abs(GRAVITY[1]) * SUB_DT - 0.1) ** 2

_EGO_COLLISION_TYPE = 1
_BLOCK_COLLISION_TYPE = 2


def limit_block_velocity(body: pymunk.Body, gravity: tuple[float, float], damping: float, dt: float) -> None:
    """The reference's velocity callback: integrate as usual, then cap the speed at BLOCK_MAX_SPEED."""
    pymunk.Body.update_velocity(body, gravity, damping, dt)
    speed = body.velocity.length
    if speed > BLOCK_MAX_SPEED:
        body.velocity = body.velocity * (BLOCK_MAX_SPEED / speed)


@dataclass(frozen=True)
class Block2DLayout:
    """What a reset samples: start positions (before settling) and the block's size."""

    block_start: tuple[float, float]
    ego_start: tuple[float, float]
    block_size: tuple[float, float]


@dataclass(frozen=True)
class Block2DSnapshot:
    """Replay recipe of a Block2D state: rebuild `layout`, restore the RNG, replay `actions` (bit-exact)."""

    layout: Block2DLayout
    rng_state: dict[str, Any]
    actions: tuple[tuple[float, float, float], ...]


class _EgoBlockContact:
    """Ego/block contact from collision-handler callbacks, which run only when the two start or stop touching.

    While they touch, `arbiter` is the C pointer of their arbiter (Chipmunk keeps it alive while the shapes
    collide); its total impulse after a physics step is what `ego_body.each_arbiter` reports in the reference.
    """

    __slots__ = ("arbiter",)

    def __init__(self) -> None:
        self.arbiter: Any = None

    @property
    def touching(self) -> bool:
        return self.arbiter is not None

    def begin(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
        self.arbiter = arbiter._arbiter

    def separate(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
        self.arbiter = None


class _World:
    """One pymunk space of the Block2D world, built from a layout (before settling)."""

    def __init__(self, layout: Block2DLayout) -> None:
        self.layout = layout
        self.space = space = pymunk.Space()
        space.gravity = GRAVITY
        space.damping = DAMPING

        static_lines = [
            pymunk.Segment(space.static_body, (0.0, 0.0), (0.0, GRID_SIZE), WALL_RADIUS),
            pymunk.Segment(space.static_body, (0.0, GRID_SIZE), (GRID_SIZE, GRID_SIZE), WALL_RADIUS),
            pymunk.Segment(space.static_body, (GRID_SIZE, GRID_SIZE), (GRID_SIZE, 0.0), WALL_RADIUS),
            pymunk.Segment(space.static_body, (GRID_SIZE, 0.0), (0.0, 0.0), WALL_RADIUS),
        ] + [pymunk.Segment(space.static_body, a, b, WALL_RADIUS) for a, b in LEDGES]
        for line in static_lines:
            line.friction = STATIC_FRICTION
            line.elasticity = STATIC_ELASTICITY
        space.add(*static_lines)

        width, height = layout.block_size
        self.block = pymunk.Body(BLOCK_MASS, pymunk.moment_for_box(BLOCK_MASS, (width, height)))
        self.block.position = layout.block_start
        self.block.velocity_func = limit_block_velocity
        self.block_capped = True  # whether the Python speed-cap callback is installed
        self.block_shape = pymunk.Poly.create_box(self.block, (width, height), radius=BLOCK_CORNER_RADIUS)
        self.block_shape.friction = BLOCK_FRICTION
        self.block_shape.collision_type = _BLOCK_COLLISION_TYPE
        space.add(self.block, self.block_shape)

        self.ego = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        self.ego.position = layout.ego_start
        self.ego_shape = pymunk.Poly.create_box(self.ego, (EGO_SIZE, EGO_SIZE))
        self.ego_shape.friction = EGO_FRICTION
        self.ego_shape.collision_type = _EGO_COLLISION_TYPE
        space.add(self.ego, self.ego_shape)

        self.contact = _EgoBlockContact()
        space.on_collision(
            _EGO_COLLISION_TYPE,
            _BLOCK_COLLISION_TYPE,
            begin=self.contact.begin,
            separate=self.contact.separate,
        )
        self.tether: pymunk.SlideJoint | None = None
        self.grab_range = GRAB_RANGE_FACTOR * max(EGO_SIZE, width, height)

    def settle(self) -> None:
        """The reference's 30 initialization steps of dt 0.1 (speed cap always on)."""
        for _ in range(INIT_STEPS):
            self.space.step(INIT_DT)

    def is_valid_start(self) -> bool:
        """The reference redoes a reset whose block tilted by more than pi/10 or whose bodies left the grid."""
        if abs(self.block.angle) > MAX_INIT_ANGLE:
            return False
        for body in (self.block, self.ego):
            x, y = body.position
            if x < 0.0 or x > GRID_SIZE or y < 0.0 or y > GRID_SIZE:
                return False
        return True

    def set_grab(self, grab: bool) -> None:
        """Grab on: tether the block if in range and not yet tethered. Grab off: release."""
        if grab:
            if self.tether is None:
                ex, ey = self.ego.position
                bx, by = self.block.position
                distance = math.sqrt((bx - ex) ** 2 + (by - ey) ** 2)
                if distance <= self.grab_range:
                    tether = pymunk.SlideJoint(
                        self.ego, self.block, (0.0, 0.0), (0.0, 0.0), TETHER_MIN_FRACTION * distance, distance
                    )
                    tether.max_force = TETHER_MAX_FORCE
                    self.space.add(tether)
                    self.tether = tether
        elif self.tether is not None:
            self.space.remove(self.tether)
            self.tether = None

    def advance(self, target_x: float, target_y: float, target_grab: float) -> bool:
        """One control step from a (clipped) action; returns whether ego and block touched at any sub-step.

        Per sub-step, in the reference's order: recoil (from the previous sub-step's contact impulse), tether
        break, keep_in_bounds, set the ego velocity, step the physics. The hot loop calls pymunk's cffi binding
        directly (same C functions as the public wrappers, without their per-call Python overhead); the test
        suite checks it bit for bit against a literal public-API version of the reference loop.
        """
        space_ptr, ego_ptr, block_ptr = self.space._space, self.ego._body, self.block._body
        contact = self.contact
        ego_position = _cp.cpBodyGetPosition(ego_ptr)
        ex, ey = ego_position.x, ego_position.y
        vx = min(max(KP[0] * (target_x - ex), -MAX_EGO_SPEED), MAX_EGO_SPEED)
        vy = min(max(KP[1] * (target_y - ey), -MAX_EGO_SPEED), MAX_EGO_SPEED)
        self.set_grab(target_grab > GRAB_THRESHOLD)

        low, high = BOUNDS_MARGIN + _MAX_TRAVEL_PER_STEP, GRID_SIZE - BOUNDS_MARGIN - _MAX_TRAVEL_PER_STEP
        near_bounds = not (low < ex < high and low < ey < high)
        touched = False
        _cp.cpBodySetVelocity(ego_ptr, (vx, vy))
        for _ in range(N_SUBSTEPS):
            velocity_changed = False
            arbiter = contact.arbiter
            if arbiter is not None:
                # The ego/block arbiter of the previous physics step (the ego touches nothing else). Chipmunk
                # reports its impulse on body a, or on body b when `swapped`; `ego_body.each_arbiter` in the
                # reference presents the ego as a: flip the sign where the two orders differ.
                impulse = _cp.cpArbiterTotalImpulse(arbiter)
                ix, iy = impulse.x, impulse.y
                if (arbiter.body_b == ego_ptr) != bool(arbiter.swapped):
                    ix, iy = -ix, -iy
                impulse_norm = math.sqrt(ix * ix + iy * iy)
                if impulse_norm > RECOIL_IMPULSE:
                    # Recoil: reverse the velocity along the impulse the ego applies (1.5x), blended 0.3 / 0.7.
                    ux, uy = -ix / impulse_norm, -iy / impulse_norm
                    along = ux * vx + uy * vy
                    recoil_x, recoil_y = vx, vy
                    if along > 0:
                        recoil_x -= RECOIL_REVERSE * along * ux
                        recoil_y -= RECOIL_REVERSE * along * uy
                    vx = vx * RECOIL_KEEP + recoil_x * (1 - RECOIL_KEEP)
                    vy = vy * RECOIL_KEEP + recoil_y * (1 - RECOIL_KEEP)
                    velocity_changed = True
            if TETHER_CAN_BREAK and self.tether is not None and self.tether.impulse > TETHER_BREAK_IMPULSE:
                self.space.remove(self.tether)
                self.tether = None
            if near_bounds:
                # keep_in_bounds: project out the velocity component that points further outside [1, 399].
                ego_position = _cp.cpBodyGetPosition(ego_ptr)
                px, py = ego_position.x, ego_position.y
                out_x = max(px - GRID_SIZE + BOUNDS_MARGIN, 0.0) + min(px - BOUNDS_MARGIN, 0.0)
                out_y = max(py - GRID_SIZE + BOUNDS_MARGIN, 0.0) + min(py - BOUNDS_MARGIN, 0.0)
                out_norm = math.sqrt(out_x * out_x + out_y * out_y)
                if out_norm > 0:
                    nx, ny = out_x / out_norm, out_y / out_norm
                    outward = max(vx * nx + vy * ny, 0.0)
                    vx -= outward * nx
                    vy -= outward * ny
                    velocity_changed = True
            if velocity_changed:
                _cp.cpBodySetVelocity(ego_ptr, (vx, vy))
            block_velocity = _cp.cpBodyGetVelocity(block_ptr)
            needs_cap = block_velocity.x * block_velocity.x + block_velocity.y * block_velocity.y >= _CAP_SPEED_SQ
            if needs_cap is not self.block_capped:
                self.block.velocity_func = limit_block_velocity if needs_cap else pymunk.Body.update_velocity
                self.block_capped = needs_cap
            _cp.cpSpaceStep(space_ptr, SUB_DT)
            touched = touched or contact.arbiter is not None
        return touched


class Block2DEnv(PlayEnv):
    """PLATO's Block2D play world: a kinematic ego pushes, pulls, lifts, tips and rotates one block.

    Observation (Dict): `agent_pos` = ego x, y, vx, vy, grab (0/1); `environment_state` = block x, y, vx, vy,
    angle (rad, unwrapped), angular velocity, width, height. Action: `[target_x, target_y, target_grab]` in
    [0, 400]^2 x [0, 1] (clipped). `info["contact"]`: ego touched the block during the step (at any sub-step;
    for reset, in the returned state) or the tether is active in the returned state.
    """

    agent_pos_names = ("ego_x", "ego_y", "ego_vx", "ego_vy", "grab")
    environment_state_names = (
        "block_x",
        "block_y",
        "block_vx",
        "block_vy",
        "block_angle",
        "block_angular_velocity",
        "block_width",
        "block_height",
    )
    action_names = ("target_x", "target_y", "target_grab")
    primitive_names = ("push_left", "push_right", "pull_left", "pull_right", "lift", "tip", "side_rotate")
    max_contact_len = 80
    fps = 10

    grid_size = GRID_SIZE
    ego_size = EGO_SIZE
    kp = KP

    def __init__(self, render_mode: str | None = None) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            supported = self.metadata["render_modes"]
            raise ValueError(f"unsupported render_mode {render_mode!r}; expected one of {supported}")
        self.render_mode = render_mode
        self.action_space = gym.spaces.Box(
            low=np.array([0.0, 0.0, 0.0], dtype=np.float32),
            high=np.array([GRID_SIZE, GRID_SIZE, 1.0], dtype=np.float32),
            dtype=np.float32,
        )
        self.observation_space = gym.spaces.Dict(
            {
                "agent_pos": gym.spaces.Box(-np.inf, np.inf, shape=(len(self.agent_pos_names),), dtype=np.float32),
                "environment_state": gym.spaces.Box(
                    -np.inf, np.inf, shape=(len(self.environment_state_names),), dtype=np.float32
                ),
            }
        )
        self._world: _World | None = None
        self._actions: list[tuple[float, float, float]] = []
        self._rng_state_at_reset: dict[str, Any] | None = None
        self._renderer: Any = None

    # -------------------------------------------------------------------------------------------------------------
    # gymnasium API
    # -------------------------------------------------------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Sample a start layout (redone until valid), settle it, and return the observation. `options` is ignored."""
        super().reset(seed=seed)
        while True:
            world = _World(self._sample_layout())
            world.settle()
            if world.is_valid_start():
                break
        self._world = world
        self._actions = []
        self._rng_state_at_reset = copy.deepcopy(self.np_random.bit_generator.state)
        return self._observation(), {"contact": world.contact.touching}

    def step(self, action: np.ndarray) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        world = self._require_world()
        target = np.asarray(action, dtype=np.float32).reshape(3).tolist()
        target_x = min(max(target[0], 0.0), GRID_SIZE)
        target_y = min(max(target[1], 0.0), GRID_SIZE)
        target_grab = min(max(target[2], 0.0), 1.0)
        self._actions.append((target_x, target_y, target_grab))
        touched = world.advance(target_x, target_y, target_grab)
        contact = touched or world.tether is not None
        return self._observation(), 0.0, False, False, {"contact": contact}

    def render(self) -> np.ndarray | None:
        if self.render_mode != "rgb_array":
            gym.logger.warn("Block2DEnv.render() needs render_mode='rgb_array'")
            return None
        from eval_envs.block2d.render import Block2DRenderer

        if self._renderer is None:
            self._renderer = Block2DRenderer()
        return self._renderer.draw(self, self.goal_environment_state)

    # -------------------------------------------------------------------------------------------------------------
    # PlayEnv API
    # -------------------------------------------------------------------------------------------------------------
    def get_state(self) -> Block2DSnapshot:
        """A replay recipe of the current state (layout, RNG state at reset, actions since reset)."""
        world = self._require_world()
        assert self._rng_state_at_reset is not None
        return Block2DSnapshot(
            layout=world.layout, rng_state=copy.deepcopy(self._rng_state_at_reset), actions=tuple(self._actions)
        )

    def set_state(self, state: Block2DSnapshot) -> dict[str, np.ndarray]:
        """Rebuild the world of `state.layout`, restore the RNG and replay the actions: bit-exact."""
        if not isinstance(state, Block2DSnapshot):
            raise TypeError(f"expected a Block2DSnapshot from Block2DEnv.get_state(), got {type(state).__name__}")
        world = _World(state.layout)
        world.settle()
        for target_x, target_y, target_grab in state.actions:
            world.advance(target_x, target_y, target_grab)
        self._world = world
        self._actions = list(state.actions)
        self.np_random.bit_generator.state = copy.deepcopy(state.rng_state)
        self._rng_state_at_reset = copy.deepcopy(state.rng_state)
        return self._observation()

    def sample_primitive(
        self, rng: np.random.Generator, name: str | None = None, retreat: bool = True
    ) -> Primitive | None:
        from eval_envs.block2d.primitives import sample_primitive

        return sample_primitive(self, rng, name=name, retreat=retreat)

    def success_score(self, primitive_name: str, environment_state: np.ndarray, goal: np.ndarray) -> float:
        from eval_envs.block2d.success import success_score

        return success_score(primitive_name, environment_state, goal)

    # -------------------------------------------------------------------------------------------------------------
    # Privileged state for the scripted primitives (plain floats, world units)
    # -------------------------------------------------------------------------------------------------------------
    @property
    def ego_position(self) -> tuple[float, float]:
        x, y = self._require_world().ego.position
        return x, y

    @property
    def ego_velocity(self) -> tuple[float, float]:
        vx, vy = self._require_world().ego.velocity
        return vx, vy

    @property
    def block_position(self) -> tuple[float, float]:
        x, y = self._require_world().block.position
        return x, y

    @property
    def block_angle(self) -> float:
        return self._require_world().block.angle

    @property
    def block_size(self) -> tuple[float, float]:
        """The block's nominal (sampled) width and height, without the corner radius."""
        return self._require_world().layout.block_size

    @property
    def block_bbox(self) -> tuple[float, float, float, float]:
        """Axis-aligned bounding box of the block shape (corner radius included): left, right, top, bottom."""
        bb = self._require_world().block_shape.bb
        return bb.left, bb.right, bb.top, bb.bottom

    @property
    def ego_bbox(self) -> tuple[float, float, float, float]:
        """Axis-aligned bounding box of the ego: left, right, top, bottom."""
        bb = self._require_world().ego_shape.bb
        return bb.left, bb.right, bb.top, bb.bottom

    @property
    def is_grabbing(self) -> bool:
        return self._require_world().tether is not None

    @property
    def ego_in_grid(self) -> bool:
        """The reference's `is_in_bounds`: the ego centre lies within [0, 400]^2."""
        x, y = self.ego_position
        return 0.0 <= x <= GRID_SIZE and 0.0 <= y <= GRID_SIZE

    @property
    def world(self) -> _World:
        """The live simulation (for rendering and tests; do not mutate)."""
        return self._require_world()

    # -------------------------------------------------------------------------------------------------------------
    # internals
    # -------------------------------------------------------------------------------------------------------------
    def _sample_layout(self) -> Block2DLayout:
        """Two distinct start slots (the higher one is the ego's; first drawn wins a tie), then the block size."""
        first, second = self.np_random.choice(len(START_SLOTS), 2, replace=False)
        slot_a, slot_b = START_SLOTS[int(first)], START_SLOTS[int(second)]
        ego_slot, block_slot = (slot_b, slot_a) if slot_b[1] > slot_a[1] else (slot_a, slot_b)
        width, height = self.np_random.uniform(BLOCK_SIZE_LOW, BLOCK_SIZE_HIGH).tolist()
        return Block2DLayout(block_start=block_slot, ego_start=ego_slot, block_size=(width, height))

    def _observation(self) -> dict[str, np.ndarray]:
        world = self._require_world()
        ex, ey = world.ego.position
        evx, evy = world.ego.velocity
        bx, by = world.block.position
        bvx, bvy = world.block.velocity
        width, height = world.layout.block_size
        return {
            "agent_pos": np.array([ex, ey, evx, evy, float(world.tether is not None)], dtype=np.float32),
            "environment_state": np.array(
                [bx, by, bvx, bvy, world.block.angle, world.block.angular_velocity, width, height], dtype=np.float32
            ),
        }

    def _require_world(self) -> _World:
        if self._world is None:
            raise RuntimeError("Block2DEnv: call reset() first")
        return self._world
