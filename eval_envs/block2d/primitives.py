"""Scripted play primitives of Block2D and their meta-parameter sampler (plato_reference.md §2).

The set is the reference's push / pull (incl. lift) / tip / side-rotate set
(`get_push_pull_lift_tip_srot_rot_memory_meta_policy_params_fn` with `--use_rotate --no_lift_rot`, random side,
randomised offsets, no over- or under-sampling, `vel_noise = 0`). Every primitive is a small state machine:

    reach -> motion -> wait -> retreat

* **reach**: servo to `block + offset` with v = clip(Kp (block + offset - ego), +-60), smoothed as
  0.8 v + 0.2 (ego velocity); ends (after emitting that step's action) once within 40 * tolerance.
* **motion**: the primitive's own move (push, pull, tip, side-rotate), for a randomised number of steps.
* **wait**: a few steps of zero velocity.
* **retreat**: move away (along `retreat_direction`) with the grab released.

Each primitive also stops at its timeout (80 steps in all). The primitive names are the env's
`primitive_names`: push_left / push_right, pull_left / pull_right, lift (the reference's pull_back_move_up: grab
from the top and pull up), tip and side_rotate (either direction).

DELIBERATE DESIGN DECISION (velocity -> target). The env consumes target positions (the learned policies'
action space), while the reference primitives compute a raw ego velocity. A primitive that wants the ego
velocity v (computed exactly as the reference computes its raw velocity) therefore emits the target
`ego_pos + v / Kp` per axis (Kp = (1.5, 5.0)); the env's P-law clip(Kp (target - ego), +-150) then reproduces
v (up to the float32 rounding of the stored action, ~1e-4 units/s) unless it is clipped at +-150 or the target
is clipped to the [0, 400] action range near the walls. Thus the dataset's `action` column is exactly what the
env consumed. For pulls, the wait stage KEEPS the grab on (velocity 0, grab 1): the reference's label says
grab = 1 there while its executed raw action released (surprise S3); we make label and execution agree by holding.
The retreat releases.

`retreat=False` (evaluation goals, the reference's `--single_policy`) drops the retreat stage and, for pulls,
the wait stage; everything else is identical. The final state of such a run is the evaluation goal.

Deviations from the reference sampler, all forced by the primitive set being named by what the block does:

* pull_down (a pull from below a block on a ledge) is not in the set, and neither is a push from below (the
  reference names it push_left / push_right by the sign of a ~0 x offset, though it pushes the block up):
  pushes are named by the quantised motion direction, like pulls, and only left / right pushes are kept;
* play sampling draws the approach point uniformly among the points that allow at least one primitive of the
  set (the reference draws among all points and ends the chain if the drawn one allows nothing);
* with retreat=False the reference still runs a pull's wait stage once (wait_steps = 0 gives one zero-velocity
  step, which releases the block); here the pull ends with its motion, so a lift goal has the block held;
* the reference's unused draws (grab force, action noise) are not made.

Deviations that make tip and side-rotate do what their names say (the project requires each primitive to have its
named effect in >= 90 % of the tries from random starts where it is allowed; effect = |delta angle| > 45 degrees,
retreat=False, fresh resets; the reference's mechanics reach only tip ~76 %, side-rotate ~90 %):

* tip is allowed only where the free floor ahead of the block, in the push direction (where it falls) up to the
  wall's surface, is at least the block's bbox height (`TIP_MIN_ROOM_HEIGHTS`): a block tipped towards a nearer
  wall leans on it and cannot complete the fall. Together with the next item;
* the tip offset scale (which sets the contact height (bbox height / 2) x scale above the centre, and the x
  offset) is U(1.2, 1.3) instead of U(1.05, 1.3): with the floor friction of 0.2 x 0.4 = 0.08, pushes lower on the
  side slide the block instead of tipping it. Both tip changes: 78.7 % -> 92.7 % (150 resets, previous
  measurement); 76.2 % -> 92.2 % (1000 tries from seed 500001); 92.6 % over 6000 tries from other seeds. The
  remaining failures are mostly blocks barely taller than the 1.3 aspect limit, which slide rather than fall;
* side-rotate draws |x offset| from the lower half [x_min, (x_min + x_max) / 2] of the reference's range
  (`SIDE_ROTATE_OFFSET_FRACTION`), still re-clipped to [x_min, x_max] at reach time: a wide block grabbed from the
  far end of the range is dragged along instead of pivoting on its bottom corner. 88 % -> 94.7 % (150 resets,
  previous measurement); 91.2 % -> 97.9 % (1000 tries from seed 500001).

Known behaviour of the reference mechanics (kept): a reach can bump the block on its way (the approach ray is
checked for the ego centre only), which makes 1-2 % of pull_left / pull_right tries fail (pulls ~98-99 %, pushes
and lift ~100 % effective from fresh resets).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pymunk

from eval_envs.base import Primitive
from eval_envs.block2d.env import CONTROL_DT, EGO_SIZE, GRID_SIZE, KP, NOMINAL_BLOCK_SIZE, WALL_RADIUS

if TYPE_CHECKING:
    from eval_envs.block2d.env import Block2DEnv

# ------------------------------------------------------------------------------------------------------------------
# Meta-parameters (plato_reference.md §2.1-2.2)
# ------------------------------------------------------------------------------------------------------------------
REACH_GAIN = (1.5, 5.0)  # kp_vel
REACH_MAX_SPEED = 60.0
REACH_SMOOTHING = 0.8  # v = 0.8 v + 0.2 (ego velocity)
#: The reach tolerance is this length (min of the nominal block size) times the primitive's tolerance.
REACH_TOLERANCE_UNIT = min(NOMINAL_BLOCK_SIZE)
DEFAULT_TOLERANCE = 0.1
TIMEOUT_STEPS = 80
WAIT_STEPS = 5  # the wait stage runs WAIT_STEPS + 1 steps
#: Velocity components below this magnitude are zeroed (the reference replaces them by noise scaled by 0).
SMALL_VELOCITY = 0.1

OFFSET_SCALE = (1.2, 1.3)
SPEED_SCALE = (1.0, 1.5)
RETREAT_STEPS = (5, 12)  # randint: high exclusive
PUSH_STEPS = (5, 15)
PULL_STEPS = (5, 15)
PULL_TOLERANCE = (0.03, 0.1)
LIFT_RETREAT_MIN_OFFSET_Y = 5.0  # pulls with offset_y above this get a random retreat x perturbation
TIP_OFFSET_SCALE = (1.2, 1.3)  # deviation: the reference draws U(1.05, 1.3) (see the module docstring)
TIP_PUSH_STEPS = (10, 15)
SIDE_ROTATE_TOLERANCE = 0.04
SIDE_ROTATE_UP_MARGIN = (40.0, 60.0)
SIDE_ROTATE_UP_SPEED_UNIT = 75.0  # sets the number of lift steps (the actual up speed is speed_scale * |offset_x|)
SIDE_ROTATE_DOWN_SPEED = 80.0  # down_speed_scale is not sampled for side-rotate in the reference (default 1)
SIDE_ROTATE_DOWN_FRACTION = 0.5
SIDE_ROTATE_SETTLE_STEPS = 5
#: Deviation: |x offset| is drawn from this fraction of [x_min, x_max] nearest the block (the reference: all of it).
SIDE_ROTATE_OFFSET_FRACTION = 0.5

# Flags and wall filter (plato_reference.md §2.1)
ON_GROUND_HEIGHT = 20.0
TIPPABLE_ASPECT = 1.3
WALL_MARGIN = 5.0
WEDGE_MARGIN = 15.0
#: Deviation: a tip needs at least this many block heights of free floor ahead of the block, up to the wall.
TIP_MIN_ROOM_HEIGHTS = 1.0

# Stages
REACH, MOTION, WAIT, DOWN, RETREAT, DONE = "reach", "motion", "wait", "down", "retreat", "done"


def velocity_to_action(env: Block2DEnv, vx: float, vy: float, grab: bool) -> np.ndarray:
    """The target action whose P-law gives ego velocity (vx, vy): target = ego + v / Kp, clipped to the grid."""
    ex, ey = env.ego_position
    target_x = min(max(ex + vx / KP[0], 0.0), GRID_SIZE)
    target_y = min(max(ey + vy / KP[1], 0.0), GRID_SIZE)
    return np.array([target_x, target_y, 1.0 if grab else 0.0], dtype=np.float32)


def _zero_small(vx: float, vy: float) -> tuple[float, float]:
    return (0.0 if abs(vx) < SMALL_VELOCITY else vx), (0.0 if abs(vy) < SMALL_VELOCITY else vy)


def quantised_direction(dx: float, dy: float) -> str:
    """The reference's 4-way quantisation of a motion direction: right, up, left or down."""
    angle = (math.atan2(dy, dx) + math.pi / 4) % (2 * math.pi) - math.pi / 4
    if angle < math.pi / 4:
        return "right"
    if angle < 3 * math.pi / 4:
        return "up"
    if angle < 5 * math.pi / 4:
        return "left"
    return "down"


# ------------------------------------------------------------------------------------------------------------------
# Primitives
# ------------------------------------------------------------------------------------------------------------------
class Block2DPrimitive(Primitive):
    """Common machinery: step/timeout bookkeeping, the reach stage, the retreat velocity, stage counting."""

    def __init__(
        self,
        name: str,
        offset: tuple[float, float],
        speed_scale: float,
        retreat_steps: int,
        retreat_direction: tuple[float, float],
        tolerance: float = DEFAULT_TOLERANCE,
        timeout: int = TIMEOUT_STEPS,
    ) -> None:
        self.name = name
        self.offset = [float(offset[0]), float(offset[1])]
        self.speed_scale = float(speed_scale)
        self.retreat_steps = int(retreat_steps)
        self.retreat_direction = (float(retreat_direction[0]), float(retreat_direction[1]))
        self.tolerance = float(tolerance)
        self.timeout = int(timeout)
        self.stage = REACH
        self.num_steps = 0
        self._stage_step = 0

    @property
    def done(self) -> bool:
        return self.num_steps >= self.timeout or self.stage == DONE

    def act(self, env: Block2DEnv) -> np.ndarray:
        if self.done:
            raise RuntimeError(f"{self.name}: act() called on a finished primitive")
        env = env.unwrapped  # the privileged accessors live on the Block2DEnv itself
        self.num_steps += 1
        vx, vy, grab = self._command(env)
        return velocity_to_action(env, vx, vy, grab)

    def _command(self, env: Block2DEnv) -> tuple[float, float, bool]:
        """(vx, vy, grab) for the current stage; advances the stage machine."""
        raise NotImplementedError

    def _reach(self, env: Block2DEnv) -> tuple[float, float]:
        """Reach velocity towards block + offset; moves on to MOTION once within tolerance (checked on this state)."""
        ex, ey = env.ego_position
        evx, evy = env.ego_velocity
        bx, by = env.block_position
        dx, dy = bx + self.offset[0] - ex, by + self.offset[1] - ey
        vx = min(max(REACH_GAIN[0] * dx, -REACH_MAX_SPEED), REACH_MAX_SPEED)
        vy = min(max(REACH_GAIN[1] * dy, -REACH_MAX_SPEED), REACH_MAX_SPEED)
        vx = REACH_SMOOTHING * vx + (1 - REACH_SMOOTHING) * evx
        vy = REACH_SMOOTHING * vy + (1 - REACH_SMOOTHING) * evy
        if math.hypot(dx, dy) < REACH_TOLERANCE_UNIT * self.tolerance:
            self._enter(MOTION)
        return vx, vy

    def _retreat_velocity(self, env: Block2DEnv, flip_each_axis: bool) -> tuple[float, float]:
        """speed_scale * retreat_direction, turned back where the ego has left the grid.

        Pushes turn back both axes, pulls only the axes that left (as in the reference)."""
        vx, vy = self.speed_scale * self.retreat_direction[0], self.speed_scale * self.retreat_direction[1]
        if not env.ego_in_grid:
            if flip_each_axis:
                ex, ey = env.ego_position
                vx = -vx if not 0.0 <= ex <= GRID_SIZE else vx
                vy = -vy if not 0.0 <= ey <= GRID_SIZE else vy
            else:
                vx, vy = -vx, -vy
        return _zero_small(vx, vy)

    def _enter(self, stage: str) -> None:
        self.stage = stage
        self._stage_step = 0

    def _count_step(self, stage_length: int, next_stage: str) -> None:
        """Count one step of a fixed-length stage; move to `next_stage` after `stage_length` steps."""
        self._stage_step += 1
        if self._stage_step >= stage_length:
            self._enter(next_stage)

    def _after_wait(self) -> str:
        return RETREAT if self.retreat_steps > 0 else DONE


class PushPrimitive(Block2DPrimitive):
    """push_left / push_right: reach the side of the block, push through it, wait, retreat.

    reach   -> to block + offset (offset = 1.2-1.3 x (approach point - block)), no grab;
    motion  -> v = -speed_scale * offset for push_steps + 1 steps, no grab;
    wait    -> v = 0 for WAIT_STEPS + 1 steps (kept with retreat=False);
    retreat -> v = speed_scale * retreat_direction for retreat_steps + 1 steps (only if retreat_steps > 0).
    """

    def __init__(self, *, push_steps: int, **kwargs) -> None:
        super().__init__(**kwargs)
        self.push_steps = int(push_steps)
        self.push_direction = (self.offset[0], self.offset[1])

    def _command(self, env: Block2DEnv) -> tuple[float, float, bool]:
        if self.stage == REACH:
            vx, vy = self._reach(env)
            return vx, vy, False
        if self.stage == MOTION:
            vx, vy = _zero_small(-self.speed_scale * self.push_direction[0], -self.speed_scale * self.push_direction[1])
            self._count_step(self.push_steps + 1, WAIT)
            return vx, vy, False
        if self.stage == WAIT:
            self._count_step(WAIT_STEPS + 1, self._after_wait())
            return 0.0, 0.0, False
        # RETREAT
        vx, vy = self._retreat_velocity(env, flip_each_axis=False)
        self._count_step(self.retreat_steps + 1, DONE)
        return vx, vy, False


class TipPrimitive(PushPrimitive):
    """tip: a push high on the side of a tall grounded block, horizontally, so that it falls over.

    The offset is (approach x offset, bbox height / 2) x U(1.2, 1.3) (the reference: U(1.05, 1.3); see the module
    docstring), the push has its y motion zeroed and lasts randint(10, 15) + 1 steps; otherwise as PushPrimitive.
    """

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.push_direction = (self.offset[0], 0.0)


class PullPrimitive(Block2DPrimitive):
    """pull_left / pull_right / lift: reach, grab, move away from the block along the approach ray, retreat.

    reach   -> to block + offset, no grab (tolerance U(0.03, 0.1));
    motion  -> v = speed_scale * offset with the grab on, for pull_steps + 1 steps (from the top: lift);
    wait    -> v = 0 with the grab still on, WAIT_STEPS + 1 steps (only with a retreat; see the module docstring);
    retreat -> grab off, v = speed_scale * retreat_direction for retreat_steps + 1 steps (axes that left the grid
               are turned back).
    """

    def __init__(self, *, pull_steps: int, **kwargs) -> None:
        super().__init__(**kwargs)
        self.pull_steps = int(pull_steps)

    def _command(self, env: Block2DEnv) -> tuple[float, float, bool]:
        if self.stage == REACH:
            vx, vy = self._reach(env)
            return vx, vy, False
        if self.stage == MOTION:
            vx, vy = _zero_small(self.speed_scale * self.offset[0], self.speed_scale * self.offset[1])
            self._count_step(self.pull_steps + 1, WAIT if self.retreat_steps > 0 else DONE)
            return vx, vy, True
        if self.stage == WAIT:
            self._count_step(WAIT_STEPS + 1, RETREAT)
            return 0.0, 0.0, True
        # RETREAT
        vx, vy = self._retreat_velocity(env, flip_each_axis=True)
        self._count_step(self.retreat_steps + 1, DONE)
        return vx, vy, False


def side_rotate_offset_bounds(width: float, height: float) -> tuple[float, float]:
    """Range of |x offset| for side-rotate: close enough to touch, far enough for a ~45 degree tether (+-2 buffer)."""
    x_min = (width + math.sqrt(2) * EGO_SIZE) / 2
    x_max = math.hypot(0.5 * (width + EGO_SIZE), 0.5 * (height + EGO_SIZE))
    if x_min < x_max - 4:
        x_min += 2
        x_max -= 2
    return x_min, x_max


class SideRotatePrimitive(Block2DPrimitive):
    """side_rotate: grab a grounded block from the side and move straight up, so it pivots on its bottom corner.

    reach   -> to block + (+-|x offset|, 0) (tolerance 0.04), |x offset| ~ U(x_min, (x_min + x_max) / 2) (the
               reference: U(x_min, x_max); see the module docstring), re-clipped each step to the live bbox's range;
    motion  -> grab on, v = (0, speed_scale * |x offset|) for pull_steps + 1 steps, where
               pull_steps = int(up_distance / (speed_scale * 75) / dt), up_distance = max(w, h) + U(40, 60);
    down    -> grab off, v = (0, -80) for int(0.5 * up_distance / 80 / dt) steps, then SIDE_ROTATE_SETTLE_STEPS + 1
               idle steps (kept with retreat=False);
    retreat -> as PullPrimitive (only if retreat_steps > 0).
    """

    def __init__(self, *, pull_steps: int, down_steps: int, **kwargs) -> None:
        super().__init__(**kwargs)
        self.pull_steps = int(pull_steps)
        self.down_steps = int(down_steps)

    def _command(self, env: Block2DEnv) -> tuple[float, float, bool]:
        if self.stage == REACH:
            left, right, top, bottom = env.block_bbox
            x_min, x_max = side_rotate_offset_bounds(right - left, top - bottom)
            self.offset[0] = math.copysign(min(max(abs(self.offset[0]), x_min), x_max), self.offset[0])
            vx, vy = self._reach(env)
            return vx, vy, False
        if self.stage == MOTION:
            # The reference's tangent pull: sign(offset_x) * flip(offset) = (0, |offset_x|).
            vx, vy = _zero_small(0.0, self.speed_scale * abs(self.offset[0]))
            self._count_step(self.pull_steps + 1, DOWN)
            return vx, vy, True
        if self.stage == DOWN:
            vy = -SIDE_ROTATE_DOWN_SPEED if self._stage_step < self.down_steps else 0.0
            self._count_step(self.down_steps + SIDE_ROTATE_SETTLE_STEPS + 1, self._after_wait())
            return 0.0, vy, False
        # RETREAT
        vx, vy = self._retreat_velocity(env, flip_each_axis=True)
        self._count_step(self.retreat_steps + 1, DONE)
        return vx, vy, False


# ------------------------------------------------------------------------------------------------------------------
# Sampler
# ------------------------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ApproachPoint:
    """A candidate approach point next to the block, with the primitives allowed from it."""

    point: tuple[float, float]
    base_offset: tuple[float, float]  # point - block position
    allowed: tuple[str, ...]


def _bb(bbox: tuple[float, float, float, float]) -> pymunk.BB:
    left, right, top, bottom = bbox
    return pymunk.BB(left=left, bottom=bottom, right=right, top=top)


def approach_points(env: Block2DEnv) -> list[ApproachPoint]:
    """The reference's candidate points (right, left, top, bottom of the block bbox, offset by half the ego and
    half the bbox), kept if the straight segment from the ego centre misses the bbox and the point is in the grid;
    each with its allowed primitives (flags, wall filter, the tip's room rule, and only names of the set)."""
    block_bb, ego_bb = _bb(env.block_bbox), _bb(env.ego_bbox)
    bx, by = env.block_position
    ego_half_w = 0.5 * abs(ego_bb.left - ego_bb.right)
    ego_half_h = 0.5 * abs(ego_bb.top - ego_bb.bottom)
    width, height = abs(block_bb.left - block_bb.right), abs(block_bb.top - block_bb.bottom)
    cx, cy = block_bb.center()
    ego_centre = ego_bb.center()
    candidates = [
        (cx + (ego_half_w + width / 2), cy),
        (cx - (ego_half_w + width / 2), cy),
        (cx, cy + (ego_half_h + height / 2)),
        (cx, cy - (ego_half_h + height / 2)),
    ]
    points = []
    for px, py in candidates:
        if block_bb.intersects_segment(ego_centre, (px, py)):
            continue
        if not (0.0 <= px <= GRID_SIZE and 0.0 <= py <= GRID_SIZE):
            continue
        base_offset = (px - bx, py - by)
        allowed = _allowed_primitives(block_bb, ego_bb, (px, py), base_offset)
        points.append(ApproachPoint((px, py), base_offset, allowed))
    return points


def _allowed_primitives(
    block_bb: pymunk.BB, ego_bb: pymunk.BB, point: tuple[float, float], base_offset: tuple[float, float]
) -> tuple[str, ...]:
    above_top = point[1] > block_bb.top
    on_ground = block_bb.bottom < ON_GROUND_HEIGHT
    tippable = TIPPABLE_ASPECT * (block_bb.right - block_bb.left) < block_bb.top - block_bb.bottom
    ox, oy = base_offset  # the sampled scale (> 0) does not change any sign used below

    # (name, x component of the movement direction used by the wall filter)
    candidates: list[tuple[str, float]] = []
    if not above_top:
        push_direction = quantised_direction(-ox, -oy)
        if push_direction in ("left", "right"):  # pushes up from below are not in the set (see report)
            candidates.append((f"push_{push_direction}", -ox))
    pull_direction = quantised_direction(ox, oy)
    if pull_direction != "down":  # pull_down is not in the set
        candidates.append(("lift" if pull_direction == "up" else f"pull_{pull_direction}", ox))
    if on_ground and not above_top and tippable and _tip_room(block_bb, -ox) >= TIP_MIN_ROOM_HEIGHTS * (
        block_bb.top - block_bb.bottom
    ):
        candidates.append(("tip", -ox))
    if on_ground and not above_top:
        candidates.append(("side_rotate", 0.0))

    grounded = ego_bb.bottom <= block_bb.top and block_bb.bottom <= ON_GROUND_HEIGHT
    left_blocked = block_bb.left <= WALL_MARGIN or (
        ego_bb.left <= WALL_MARGIN and block_bb.right <= WEDGE_MARGIN and grounded
    )
    right_blocked = GRID_SIZE - block_bb.right <= WALL_MARGIN or (
        GRID_SIZE - WALL_MARGIN <= ego_bb.right and GRID_SIZE - WEDGE_MARGIN <= block_bb.left and grounded
    )
    return tuple(
        name
        for name, direction_x in candidates
        if not (left_blocked and direction_x < 0) and not (right_blocked and direction_x > 0)
    )


def _tip_room(block_bb: pymunk.BB, direction_x: float) -> float:
    """Free floor ahead of the block in the tip's push direction (where it falls), up to the wall's surface."""
    if direction_x < 0:
        return block_bb.left - WALL_RADIUS
    return GRID_SIZE - WALL_RADIUS - block_bb.right


def sample_primitive(
    env: Block2DEnv, rng: np.random.Generator, name: str | None = None, retreat: bool = True
) -> Block2DPrimitive | None:
    """A randomly parameterised primitive from the current state, or None when none (or not `name`) is allowed.

    Play (`name=None`): one approach point uniformly among those allowing at least one primitive of the set,
    then one of its allowed primitives uniformly. With `name`: a point uniformly among those allowing `name`.
    """
    if name is not None and name not in env.primitive_names:
        raise ValueError(f"unknown Block2D primitive {name!r}; known: {env.primitive_names}")
    points = [p for p in approach_points(env) if (name in p.allowed if name is not None else p.allowed)]
    if not points:
        return None
    point = points[int(rng.integers(len(points)))]
    offset_scale = rng.uniform(*OFFSET_SCALE)
    chosen = name if name is not None else point.allowed[int(rng.integers(len(point.allowed)))]
    return _build_primitive(env, rng, chosen, point, offset_scale, retreat)


def _build_primitive(
    env: Block2DEnv,
    rng: np.random.Generator,
    name: str,
    point: ApproachPoint,
    offset_scale: float,
    retreat: bool,
) -> Block2DPrimitive:
    """Draw the remaining meta-parameters of `name` (in the reference's order) and build it."""
    base_x, base_y = point.base_offset
    offset = (offset_scale * base_x, offset_scale * base_y)
    retreat_direction = [offset[0], offset[1] + rng.uniform(0.0, abs(offset[0]))]
    speed_scale = rng.uniform(*SPEED_SCALE)
    retreat_steps = int(rng.integers(*RETREAT_STEPS)) if retreat else 0
    common = dict(name=name, speed_scale=speed_scale, retreat_steps=retreat_steps)

    if name in ("push_left", "push_right"):
        push_steps = int(rng.integers(*PUSH_STEPS))
        return PushPrimitive(
            offset=offset, retreat_direction=tuple(retreat_direction), push_steps=push_steps, **common
        )
    if name in ("pull_left", "pull_right", "lift"):
        pull_steps = int(rng.integers(*PULL_STEPS))
        tolerance = rng.uniform(*PULL_TOLERANCE)
        if offset[1] > LIFT_RETREAT_MIN_OFFSET_Y:
            largest = max(abs(retreat_direction[0]), abs(retreat_direction[1]))
            retreat_direction[0] += 2 * rng.uniform(-largest, largest)
        return PullPrimitive(
            offset=offset,
            retreat_direction=tuple(retreat_direction),
            tolerance=tolerance,
            pull_steps=pull_steps,
            **common,
        )
    left, right, top, bottom = env.block_bbox
    if name == "tip":
        tip_offset_scale = rng.uniform(*TIP_OFFSET_SCALE)
        tip_offset = (base_x * tip_offset_scale, (top - bottom) / 2 * tip_offset_scale)
        retreat_direction[1] -= offset[1]
        push_steps = int(rng.integers(*TIP_PUSH_STEPS))
        return TipPrimitive(
            offset=tip_offset, retreat_direction=tuple(retreat_direction), push_steps=push_steps, **common
        )
    if name == "side_rotate":
        width, height = abs(right - left), abs(top - bottom)
        up_distance = max(width, height) + rng.uniform(*SIDE_ROTATE_UP_MARGIN)
        pull_steps = int((up_distance / (speed_scale * SIDE_ROTATE_UP_SPEED_UNIT)) / CONTROL_DT)
        down_steps = int((SIDE_ROTATE_DOWN_FRACTION * up_distance / SIDE_ROTATE_DOWN_SPEED) / CONTROL_DT)
        x_min, x_max = side_rotate_offset_bounds(width, height)
        x_high = x_min + SIDE_ROTATE_OFFSET_FRACTION * (x_max - x_min)
        side_offset = (math.copysign(rng.uniform(x_min, x_high), offset[0]), 0.0)
        return SideRotatePrimitive(
            offset=side_offset,
            retreat_direction=tuple(retreat_direction),
            tolerance=SIDE_ROTATE_TOLERANCE,
            pull_steps=pull_steps,
            down_steps=down_steps,
            **common,
        )
    raise ValueError(f"unknown Block2D primitive {name!r}")
