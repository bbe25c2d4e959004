"""Scripted play primitives of Block2D and their meta-parameter sampler (plato_reference.md §2).

The set is the reference's push / pull (incl. lift) / tip / side-rotate set
(`get_push_pull_lift_tip_srot_rot_memory_meta_policy_params_fn` with `--use_rotate --no_lift_rot`, random side,
randomised offsets, no over- or under-sampling, `vel_noise = 0`). Every primitive is a small state machine whose
every step emits a setpoint `[target_x, target_y, grab]` (see the design decision below):

    reach -> motion -> wait -> retreat

* **reach**: setpoint `block + offset` (the current block position, every step: the reference's reach label);
  ends (after emitting that step's action) once the ego is within 40 * tolerance of it.
* **motion**: the primitive's own move (push, pull, tip, side-rotate up and down), for a randomised number of
  steps N: one FIXED setpoint, computed on the stage's first step (`motion_setpoint`).
* **wait**: a few steps with the setpoint at the ego's current position (velocity 0).
* **retreat**: a fixed setpoint away from the block (along `retreat_direction`), with the grab released.

Each primitive also stops at its timeout (80 steps in all). The primitive names are the env's
`primitive_names`: push_left / push_right, pull_left / pull_right, lift (the reference's pull_back_move_up: grab
from the top and pull up), tip and side_rotate (either direction).

DELIBERATE DESIGN DECISION (actions are setpoints). The env consumes `[target_x, target_y, grab]` and turns it
into the ego velocity with the learned policies' online P-law v = clip(Kp (target - ego), +-150), Kp = (1.5, 5.0).
The primitives emit setpoints, the reference's own `target/position` labels ("where to go", plato_reference.md
§1.4 and §2.2), and let that P-law do the motion: the reference's 3D "uniform velocity" scheme (§3.3), which turns
each motion into a single setpoint and servos to it with the online P-law, applied to 2D. Thus the dataset's
`action` column is exactly what the env consumed AND what a learned policy's output does online. The reference's
raw velocity v_ref of each motion (with its randomised speed and its number of steps N, drawn exactly as
before) only fixes WHERE the setpoint is: the reference moves D = v_ref dt N, and under the P-law the distance to
a fixed setpoint shrinks by (1 - Kp dt) per step, so the setpoint is start + D_eff with
D_eff = D / (1 - (1 - Kp dt)^N) per axis, which the ego covers D of in the stage's N steps (less where the +-150
clip or the [0, 400] action range bites; the velocity profile is the P-law's geometric decay, fast first, instead
of the reference's constant v_ref). Why not emit the reference's velocity as a rate target (ego + v_ref / Kp, what
this module did before): such labels say "move this far from where you are", and which rate applies (reach,
wait, retreat) cannot be told from the state, so a learned policy predicts the median rate and crawls or freezes
in closed loop (measured: PLATO pushes 3-83 % and pulls ~3 % successful). Setpoint labels are a function of the
state and the goal.

For pulls, the wait stage KEEPS the grab on (setpoint = ego, grab 1): the reference's label says grab = 1 there
while its executed raw action released (surprise S3); we make label and execution agree by holding. The retreat
releases.

`retreat=False` (evaluation goals, the reference's `--single_policy`) drops the retreat stage and, for pulls,
the wait stage; everything else is identical. The final state of such a run is the evaluation goal.

Deviations from the reference's execution, forced by the setpoint actions:

* the reach is the env's P-law towards block + offset, up to 150 units/s per axis, instead of the reference's
  clip(Kp (block + offset - ego), +-60) smoothed as 0.8 v + 0.2 (ego velocity); the end rule (within
  40 * tolerance, on the current state) and the timeout are the reference's;
* a motion's (and the retreat's) setpoint is fixed at the stage start: start + D_eff. The reference labels a
  push with pos + v dt (steps left), which is the fixed point start + D as long as its raw velocity v is executed
  exactly; here the P-law executes the label, hence D_eff instead of D;
* the retreat's "turn the velocity back once the ego leaves the grid" becomes its setpoint clipped into the grid
  (the env's keep_in_bounds holds the ego centre within [1, 399], so the turn-back practically never fired);
* side-rotate's final 5 + 1 zero-velocity steps after the down move are a wait stage (`stage == "wait"`).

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
retreat=False, fresh resets). They were introduced with the former rate actions, under which the reference's
mechanics reach only tip ~76 %, side-rotate ~90 %; with setpoint actions, the reference's mechanics give tip
93.7 % and side-rotate 85.8 % (2000 tries from seed 300001 each), so side-rotate still needs its deviation:

* tip is allowed only where the free floor ahead of the block, in the push direction (where it falls) up to the
  wall's surface, is at least the block's bbox height (`TIP_MIN_ROOM_HEIGHTS`): a block tipped towards a nearer
  wall leans on it and cannot complete the fall. Together with the next item;
* the tip offset scale (which sets the contact height (bbox height / 2) x scale above the centre, and the x
  offset) is U(1.2, 1.3) instead of U(1.05, 1.3): with the floor friction of 0.2 x 0.4 = 0.08, pushes lower on the
  side slide the block instead of tipping it. Both tip changes, with rate actions: 76.2 % -> 92.2 % (1000 tries
  from seed 500001); 92.6 % over 6000 tries from other seeds. With setpoint actions (the faster start of the
  P-law's push tips more blocks): 93.7 % -> 99.9 % (2000 tries from seed 300001);
* side-rotate draws |x offset| from the lower half [x_min, (x_min + x_max) / 2] of the reference's range
  (`SIDE_ROTATE_OFFSET_FRACTION`), still re-clipped to [x_min, x_max] at reach time: a wide block grabbed from the
  far end of the range is dragged along instead of pivoting on its bottom corner. With rate actions:
  91.2 % -> 97.9 % (1000 tries from seed 500001); with setpoint actions: 85.8 % -> 96.5 % (2000 tries from seed
  300001). The remaining failures are mostly wide, low blocks (about w > 45, h < 35) that the up move lifts and
  swings instead of pivoting.

Measured with setpoint actions (retreat=False, 2000 tries from fresh resets from seed 300001 per primitive; the
former rate actions in brackets): push_left 99.95 % (99.95), push_right 99.85 % (100), pull_left 99.1 % (98.45),
pull_right 99.65 % (98.9), lift 100 % (100), tip 99.9 % (93.45), side_rotate 96.5 % (98.05).

Known behaviour of the reference mechanics (kept): a reach can bump the block on its way (the approach ray is
checked for the ego centre only), which makes ~1 % of pull_left / pull_right tries fail; a pull whose ego is
already at the wall cannot move the block far enough (rare).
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


def setpoint_action(target_x: float, target_y: float, grab: bool) -> np.ndarray:
    """The env action of a setpoint: the target clipped to the grid (the action range [0, 400]), grab 0 / 1."""
    target_x = min(max(target_x, 0.0), GRID_SIZE)
    target_y = min(max(target_y, 0.0), GRID_SIZE)
    return np.array([target_x, target_y, 1.0 if grab else 0.0], dtype=np.float32)


def motion_setpoint(start: tuple[float, float], velocity: tuple[float, float], steps: int) -> tuple[float, float]:
    """The fixed setpoint of a motion of `steps` control steps at the reference's raw velocity, from `start`.

    The reference moves D = v dt N in N steps. Under the env's P-law (v = Kp (target - ego), no clip) the distance
    to a fixed setpoint shrinks by the factor (1 - Kp dt) every step, so after N steps the ego has covered the
    fraction 1 - (1 - Kp dt)^N of it: the setpoint is start + D_eff with D_eff = D / (1 - (1 - Kp dt)^N) per axis
    (x: Kp dt = 0.15, D_eff = 1.08-1.6 D for N = 6-16; y: Kp dt = 0.5, D_eff ~ D). Where the +-150 speed clip or
    the [0, 400] action range bites, the ego covers less than D.
    """
    if steps <= 0:
        return float(start[0]), float(start[1])
    setpoint = []
    for axis in range(2):
        displacement = velocity[axis] * CONTROL_DT * steps
        covered = 1.0 - (1.0 - KP[axis] * CONTROL_DT) ** steps
        setpoint.append(float(start[axis]) + displacement / covered)
    return setpoint[0], setpoint[1]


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
    """Common machinery: step/timeout bookkeeping and the stages' setpoints (reach, motion, wait, retreat)."""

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
        #: the fixed setpoint of the current motion / retreat stage (set on the stage's first step)
        self.setpoint: tuple[float, float] | None = None

    @property
    def done(self) -> bool:
        return self.num_steps >= self.timeout or self.stage == DONE

    def act(self, env: Block2DEnv) -> np.ndarray:
        if self.done:
            raise RuntimeError(f"{self.name}: act() called on a finished primitive")
        env = env.unwrapped  # the privileged accessors live on the Block2DEnv itself
        self.num_steps += 1
        target_x, target_y, grab = self._command(env)
        return setpoint_action(target_x, target_y, grab)

    def _command(self, env: Block2DEnv) -> tuple[float, float, bool]:
        """(target_x, target_y, grab) for the current stage; advances the stage machine."""
        raise NotImplementedError

    def _reach(self, env: Block2DEnv) -> tuple[float, float]:
        """The reach setpoint block + offset (current block); moves on to MOTION once within tolerance (checked on
        this state, after this step's setpoint)."""
        ex, ey = env.ego_position
        bx, by = env.block_position
        target_x, target_y = bx + self.offset[0], by + self.offset[1]
        if math.hypot(target_x - ex, target_y - ey) < REACH_TOLERANCE_UNIT * self.tolerance:
            self._enter(MOTION)
        return target_x, target_y

    def _motion(
        self, env: Block2DEnv, velocity: tuple[float, float], steps: int, next_stage: str
    ) -> tuple[float, float]:
        """One step of a `steps`-step motion at the reference's raw `velocity`: the fixed setpoint start + D_eff
        (`motion_setpoint`, from the ego position on the stage's first step)."""
        if self._stage_step == 0:
            self.setpoint = motion_setpoint(env.ego_position, _zero_small(*velocity), steps)
        setpoint = self.setpoint
        self._count_step(steps, next_stage)
        return setpoint

    def _hold(self, env: Block2DEnv, steps: int, next_stage: str) -> tuple[float, float]:
        """One step of a `steps`-step wait: the setpoint is the ego's current position (velocity 0)."""
        self._count_step(steps, next_stage)
        return env.ego_position

    def _retreat(self, env: Block2DEnv) -> tuple[float, float]:
        """One retreat step: a motion at speed_scale * retreat_direction for retreat_steps + 1 steps (its setpoint
        is clipped into the grid by `setpoint_action`, like every setpoint; the reference turns the velocity back
        once the ego has left the grid)."""
        velocity = (self.speed_scale * self.retreat_direction[0], self.speed_scale * self.retreat_direction[1])
        return self._motion(env, velocity, self.retreat_steps + 1, DONE)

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

    reach   -> setpoint block + offset (offset = 1.2-1.3 x (approach point - block)), no grab;
    motion  -> the fixed setpoint of a push at v = -speed_scale * offset for push_steps + 1 steps, no grab;
    wait    -> setpoint = ego position (velocity 0) for WAIT_STEPS + 1 steps (kept with retreat=False);
    retreat -> the fixed setpoint of a move at v = speed_scale * retreat_direction for retreat_steps + 1 steps
               (only if retreat_steps > 0).
    """

    def __init__(self, *, push_steps: int, **kwargs) -> None:
        super().__init__(**kwargs)
        self.push_steps = int(push_steps)
        self.push_direction = (self.offset[0], self.offset[1])

    @property
    def push_velocity(self) -> tuple[float, float]:
        """The reference's raw push velocity."""
        return -self.speed_scale * self.push_direction[0], -self.speed_scale * self.push_direction[1]

    def _command(self, env: Block2DEnv) -> tuple[float, float, bool]:
        if self.stage == REACH:
            return (*self._reach(env), False)
        if self.stage == MOTION:
            return (*self._motion(env, self.push_velocity, self.push_steps + 1, WAIT), False)
        if self.stage == WAIT:
            return (*self._hold(env, WAIT_STEPS + 1, self._after_wait()), False)
        return (*self._retreat(env), False)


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

    reach   -> setpoint block + offset, no grab (tolerance U(0.03, 0.1));
    motion  -> grab on, the fixed setpoint of a pull at v = speed_scale * offset for pull_steps + 1 steps (from the
               top: lift);
    wait    -> setpoint = ego position with the grab still on, WAIT_STEPS + 1 steps (only with a retreat; see the
               module docstring);
    retreat -> grab off, the fixed setpoint of a move at v = speed_scale * retreat_direction for retreat_steps + 1
               steps, clipped into the grid.
    """

    def __init__(self, *, pull_steps: int, **kwargs) -> None:
        super().__init__(**kwargs)
        self.pull_steps = int(pull_steps)

    @property
    def pull_velocity(self) -> tuple[float, float]:
        """The reference's raw pull velocity."""
        return self.speed_scale * self.offset[0], self.speed_scale * self.offset[1]

    def _command(self, env: Block2DEnv) -> tuple[float, float, bool]:
        if self.stage == REACH:
            return (*self._reach(env), False)
        if self.stage == MOTION:
            next_stage = WAIT if self.retreat_steps > 0 else DONE
            return (*self._motion(env, self.pull_velocity, self.pull_steps + 1, next_stage), True)
        if self.stage == WAIT:
            return (*self._hold(env, WAIT_STEPS + 1, RETREAT), True)
        return (*self._retreat(env), False)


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

    reach   -> setpoint block + (+-|x offset|, 0) (tolerance 0.04), |x offset| ~ U(x_min, (x_min + x_max) / 2) (the
               reference: U(x_min, x_max); see the module docstring), re-clipped each step to the live bbox's range;
    motion  -> grab on, the fixed setpoint of a move at v = (0, speed_scale * |x offset|) for pull_steps + 1 steps,
               where pull_steps = int(up_distance / (speed_scale * 75) / dt), up_distance = max(w, h) + U(40, 60);
    down    -> grab off, the fixed setpoint of a move at v = (0, -80) for int(0.5 * up_distance / 80 / dt) steps;
    wait    -> setpoint = ego position, SIDE_ROTATE_SETTLE_STEPS + 1 steps (down and wait kept with retreat=False);
    retreat -> as PullPrimitive (only if retreat_steps > 0).
    """

    def __init__(self, *, pull_steps: int, down_steps: int, **kwargs) -> None:
        super().__init__(**kwargs)
        self.pull_steps = int(pull_steps)
        self.down_steps = int(down_steps)

    @property
    def up_velocity(self) -> tuple[float, float]:
        """The reference's tangent pull: sign(offset_x) * flip(offset) = (0, |offset_x|), times speed_scale."""
        return 0.0, self.speed_scale * abs(self.offset[0])

    def _command(self, env: Block2DEnv) -> tuple[float, float, bool]:
        if self.stage == REACH:
            left, right, top, bottom = env.block_bbox
            x_min, x_max = side_rotate_offset_bounds(right - left, top - bottom)
            self.offset[0] = math.copysign(min(max(abs(self.offset[0]), x_min), x_max), self.offset[0])
            return (*self._reach(env), False)
        if self.stage == MOTION:
            next_stage = DOWN if self.down_steps > 0 else WAIT
            return (*self._motion(env, self.up_velocity, self.pull_steps + 1, next_stage), True)
        if self.stage == DOWN:
            return (*self._motion(env, (0.0, -SIDE_ROTATE_DOWN_SPEED), self.down_steps, WAIT), False)
        if self.stage == WAIT:
            return (*self._hold(env, SIDE_ROTATE_SETTLE_STEPS + 1, self._after_wait()), False)
        return (*self._retreat(env), False)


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
