"""Tests of the Block2D scripted primitives (eval_envs.block2d.primitives) and success table (success.py)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest

from eval_envs.base import SuccessCriterion
from eval_envs.block2d import primitives as prims
from eval_envs.block2d.env import Block2DEnv
from eval_envs.block2d.success import SUCCESS_CRITERIA, circular_difference, success_score

#: Tries per primitive in the effect-rate test (seeds 1, 2, ... where the primitive is allowed: deterministic).
#: Side-rotate's true rate (~96.5 %) is the closest to the 90 % bar: 300 tries give it a standard error of ~1.1 %;
#: the others (pulls ~99 %, pushes, lift and tip ~100 %) need fewer to stay clear of it.
TRIES = {"side_rotate": 300}
DEFAULT_TRIES = 150


@dataclass
class Rollout:
    seed: int
    start: np.ndarray  # environment_state at the start
    final: np.ndarray  # environment_state at the end (the evaluation goal)
    final_agent: np.ndarray
    steps: int


def _run_goal_rollouts(name: str) -> list[Rollout]:
    """retreat=False rollouts of `name` from fresh resets where it is allowed (deterministic seeds)."""
    env = Block2DEnv()
    rollouts: list[Rollout] = []
    seed = 0
    while len(rollouts) < TRIES.get(name, DEFAULT_TRIES):
        seed += 1
        obs, _ = env.reset(seed=seed)
        primitive = env.sample_primitive(np.random.default_rng(seed), name=name, retreat=False)
        if primitive is None:
            continue
        assert primitive.name == name
        start = obs["environment_state"].copy()
        steps = 0
        while not primitive.done:
            obs, *_ = env.step(primitive.act(env))
            steps += 1
        rollouts.append(Rollout(seed, start, obs["environment_state"].copy(), obs["agent_pos"].copy(), steps))
    return rollouts


def _did_what_its_name_says(name: str, rollout: Rollout) -> bool:
    dx, dy = rollout.final[0] - rollout.start[0], rollout.final[1] - rollout.start[1]
    dangle = abs(rollout.final[4] - rollout.start[4])
    return {
        "push_left": dx < -5,
        "push_right": dx > 5,
        "pull_left": dx < -5,
        "pull_right": dx > 5,
        "lift": dy > 10 and rollout.final_agent[4] == 1,  # raised, and still held
        "tip": dangle > math.radians(45),
        "side_rotate": dangle > math.radians(45),
    }[name]


#: The project's requirement: every primitive has its named effect in >= 90 % of the tries. Measured on these
#: seeds (setpoint actions): pushes, lift 150/150, pull_left 147/150, pull_right 149/150, tip 149/150, side_rotate
#: 286/300 (with the primitives module's deviations; with the reference's side-rotate offset range, 255/300 here,
#: which fails this test).
MIN_EFFECT_RATE = 0.9


@pytest.mark.parametrize("name", Block2DEnv.primitive_names)
def test_each_primitive_does_what_its_name_says(name: str) -> None:
    rollouts = _run_goal_rollouts(name)
    successes = [_did_what_its_name_says(name, r) for r in rollouts]
    rate = float(np.mean(successes))
    failed_seeds = [r.seed for r, ok in zip(rollouts, successes) if not ok]
    assert rate >= MIN_EFFECT_RATE, f"{name}: {rate:.1%} (failed seeds {failed_seeds})"
    assert all(r.steps <= prims.TIMEOUT_STEPS for r in rollouts)


def test_play_sampling_returns_only_names_of_the_set() -> None:
    env = Block2DEnv()
    rng = np.random.default_rng(0)
    seen: set[str] = set()
    for seed in range(40):
        env.reset(seed=seed)
        for _ in range(4):  # chain a few primitives, as play does, to visit varied states
            primitive = env.sample_primitive(rng)
            if primitive is None:
                break
            assert primitive.name in env.primitive_names
            seen.add(primitive.name)
            while not primitive.done:
                env.step(primitive.act(env))
    assert seen == set(env.primitive_names)


def test_named_sampling() -> None:
    env = Block2DEnv()
    env.reset(seed=1)
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="pull_down"):
        env.sample_primitive(rng, name="pull_down")
    points = prims.approach_points(env)
    for name in env.primitive_names:
        primitive = env.sample_primitive(rng, name=name)
        allowed_somewhere = any(name in p.allowed for p in points)
        assert (primitive is not None) == allowed_somewhere
        if primitive is not None:
            assert primitive.name == name


def test_approach_points_and_flags() -> None:
    env = Block2DEnv()
    env.reset(seed=1)
    left, right, top, bottom = env.block_bbox
    points = prims.approach_points(env)
    assert 1 <= len(points) <= 4
    for point in points:
        px, py = point.point
        assert 0 <= px <= 400 and 0 <= py <= 400
        if py > top:  # from above: no push, tip or side-rotate
            assert not {"push_left", "push_right", "tip", "side_rotate"} & set(point.allowed)
            assert "lift" in point.allowed
        assert "pull_down" not in point.allowed


def _reset_where(env: Block2DEnv, condition) -> int:
    for seed in range(1, 500):
        env.reset(seed=seed)
        if condition(env, seed):
            return seed
    raise AssertionError("no such start")


def _reset_allowing(env: Block2DEnv, name: str, retreat: bool = True) -> prims.Block2DPrimitive:
    """Reset until `name` is allowed; return it (sampled with the seed's own rng)."""
    found: list[prims.Block2DPrimitive] = []

    def allowed(env: Block2DEnv, seed: int) -> bool:
        primitive = env.sample_primitive(np.random.default_rng(seed), name=name, retreat=retreat)
        found[:] = [primitive] if primitive is not None else []
        return primitive is not None

    _reset_where(env, allowed)
    return found[0]


def test_tip_needs_room_to_fall() -> None:
    """Tip is allowed only where the floor ahead of the block (towards the fall, up to the wall) is >= its height."""
    env = Block2DEnv()
    allowed = dropped = 0
    for seed in range(1, 200):
        env.reset(seed=seed)
        left, right, top, bottom = env.block_bbox
        height = top - bottom
        if not (bottom < prims.ON_GROUND_HEIGHT and prims.TIPPABLE_ASPECT * (right - left) < height):
            continue
        for point in prims.approach_points(env):
            if point.point[1] > top:
                continue
            falls_left = point.base_offset[0] > 0  # pushed from the right
            room = left - prims.WALL_RADIUS if falls_left else prims.GRID_SIZE - prims.WALL_RADIUS - right
            if room >= height:
                allowed += "tip" in point.allowed
            else:
                assert "tip" not in point.allowed, (seed, point)
                dropped += 1
    assert allowed > 0 and dropped > 0  # both cases occur among these starts


def test_side_rotate_grabs_from_the_near_half_of_the_range() -> None:
    env = Block2DEnv()
    offsets = []
    for seed in range(1, 60):
        env.reset(seed=seed)
        primitive = env.sample_primitive(np.random.default_rng(seed), name="side_rotate")
        if primitive is None:
            continue
        left, right, top, bottom = env.block_bbox
        x_min, x_max = prims.side_rotate_offset_bounds(right - left, top - bottom)
        assert primitive.offset[1] == 0.0
        fraction = (abs(primitive.offset[0]) - x_min) / (x_max - x_min)
        assert 0.0 <= fraction <= 0.5
        offsets.append(fraction)
    assert len(offsets) >= 20 and max(offsets) > 0.4  # the whole near half is drawn


def test_wall_filter_drops_motions_into_a_wall() -> None:
    env = Block2DEnv()
    _reset_where(env, lambda env, seed: env.world.layout.block_start[0] == 20.0)  # block in the first slot
    assert env.block_bbox[0] <= prims.WALL_MARGIN
    points = prims.approach_points(env)
    assert points
    for point in points:
        assert "push_left" not in point.allowed and "pull_left" not in point.allowed
        if point.base_offset[0] > 0:
            assert "tip" not in point.allowed  # a tip from the right moves left
    assert any("push_right" in p.allowed or "pull_right" in p.allowed for p in points)


def test_retreat_variants_and_pull_wait_holds_the_grab() -> None:
    env = Block2DEnv()
    for retreat in (True, False):
        primitive = _reset_allowing(env, "pull_right", retreat=retreat)
        stages, grabs = [], []
        while not primitive.done:
            stage = primitive.stage
            action = primitive.act(env)
            stages.append(stage)
            grabs.append(action[2])
            env.step(action)
        reached = [s for i, s in enumerate(stages) if i == 0 or s != stages[i - 1]]
        if retreat:
            assert reached == ["reach", "motion", "wait", "retreat"]
            assert stages.count("wait") == prims.WAIT_STEPS + 1
            assert all(g == 1 for s, g in zip(stages, grabs) if s in ("motion", "wait"))
            assert all(g == 0 for s, g in zip(stages, grabs) if s in ("reach", "retreat"))
            assert stages.count("retreat") == primitive.retreat_steps + 1
        else:
            assert reached == ["reach", "motion"]
            assert primitive.retreat_steps == 0 and env.is_grabbing
        assert stages.count("motion") == primitive.pull_steps + 1


def test_push_without_retreat_keeps_its_wait() -> None:
    env = Block2DEnv()
    primitive = _reset_allowing(env, "push_right", retreat=False)
    stages = []
    while not primitive.done:
        stages.append(primitive.stage)
        env.step(primitive.act(env))
    assert stages.count("motion") == primitive.push_steps + 1
    assert stages.count("wait") == prims.WAIT_STEPS + 1
    assert "retreat" not in stages


def test_motion_setpoint_covers_the_reference_displacement_in_n_steps() -> None:
    """The design decision: a motion's fixed setpoint start + D / (1 - (1 - Kp dt)^N) makes the env's P-law cover
    the reference's displacement D = v dt N in exactly N steps (in free space, below the speed clip)."""
    env = Block2DEnv()
    env.reset(seed=0)
    for _ in range(30):  # into free space, above the floor blocks and below the ledges
        env.step(np.float32([150, 200, 0]))
    for velocity, steps in (((20.0, 10.0), 8), ((-30.0, -5.0), 12), ((15.0, 0.0), 6)):
        start = env.ego_position
        setpoint = prims.motion_setpoint(start, velocity, steps)
        action = prims.setpoint_action(*setpoint, False)
        for _ in range(steps):
            env.step(action)
        moved = np.subtract(env.ego_position, start)
        np.testing.assert_allclose(moved, np.multiply(velocity, 0.1 * steps), atol=1e-3)
    assert prims.motion_setpoint((100.0, 100.0), (20.0, 10.0), 0) == (100.0, 100.0)


def _stage_velocity(primitive: prims.Block2DPrimitive, stage: str) -> tuple[float, float]:
    """The reference's raw velocity of a motion stage (the one its fixed setpoint stands for)."""
    if stage == "retreat":
        return (primitive.speed_scale * primitive.retreat_direction[0],
                primitive.speed_scale * primitive.retreat_direction[1])
    if isinstance(primitive, prims.PushPrimitive):
        return primitive.push_velocity
    if isinstance(primitive, prims.PullPrimitive):
        return primitive.pull_velocity
    assert isinstance(primitive, prims.SideRotatePrimitive)
    return primitive.up_velocity if stage == "motion" else (0.0, -prims.SIDE_ROTATE_DOWN_SPEED)


@pytest.mark.parametrize("name", Block2DEnv.primitive_names)
def test_actions_are_setpoints(name: str) -> None:
    """reach: block + offset (current block); motion, down, retreat: one fixed setpoint start + D_eff from the
    stage's start, for its N steps; wait: the ego's current position. Grab as the stage says."""
    env = Block2DEnv()
    primitive = _reset_allowing(env, name, retreat=True)
    pulls = isinstance(primitive, (prims.PullPrimitive, prims.SideRotatePrimitive))
    steps: list[tuple[str, np.ndarray, tuple[float, float]]] = []
    while not primitive.done:
        stage, ego, block = primitive.stage, env.ego_position, env.block_position
        action = primitive.act(env)
        assert action.dtype == np.float32 and action.shape == (3,)
        assert 0 <= action[0] <= 400 and 0 <= action[1] <= 400
        if stage == "reach":
            expected = np.clip([block[0] + primitive.offset[0], block[1] + primitive.offset[1]], 0, 400)
            np.testing.assert_array_equal(action[:2], np.float32(expected))
            assert action[2] == 0
        elif stage == "wait":
            np.testing.assert_array_equal(action[:2], np.float32(ego))
            assert action[2] == (1 if isinstance(primitive, prims.PullPrimitive) else 0)
        else:
            assert action[2] == (1 if pulls and stage == "motion" else 0)
        steps.append((stage, action, ego))
        env.step(action)
    assert steps[-1][0] == "retreat"  # ran to its end, not to the timeout
    lengths = {"retreat": primitive.retreat_steps + 1}
    if isinstance(primitive, prims.PushPrimitive):
        lengths["motion"] = primitive.push_steps + 1
    else:
        lengths["motion"] = primitive.pull_steps + 1
    if isinstance(primitive, prims.SideRotatePrimitive):
        lengths["down"] = primitive.down_steps
    for stage, length in lengths.items():
        run = [(action, ego) for s, action, ego in steps if s == stage]
        assert len(run) == length, stage
        velocity = prims._zero_small(*_stage_velocity(primitive, stage))
        expected = np.clip(prims.motion_setpoint(run[0][1], velocity, length), 0, 400)
        for action, _ in run:
            np.testing.assert_array_equal(action[:2], np.float32(expected), err_msg=stage)


def test_side_rotate_stages() -> None:
    env = Block2DEnv()
    for retreat in (True, False):
        primitive = _reset_allowing(env, "side_rotate", retreat=retreat)
        stages = []
        while not primitive.done:
            stages.append(primitive.stage)
            env.step(primitive.act(env))
        reached = [s for i, s in enumerate(stages) if i == 0 or s != stages[i - 1]]
        assert reached == ["reach", "motion", "down", "wait"] + (["retreat"] if retreat else [])
        assert stages.count("down") == primitive.down_steps > 0
        assert stages.count("wait") == prims.SIDE_ROTATE_SETTLE_STEPS + 1


def test_primitive_times_out() -> None:
    env = Block2DEnv()
    primitive = _reset_allowing(env, "push_right")
    primitive.tolerance = 0.0  # can never reach: only the timeout ends it
    steps = 0
    while not primitive.done:
        env.step(primitive.act(env))
        steps += 1
    assert steps == prims.TIMEOUT_STEPS
    with pytest.raises(RuntimeError):
        primitive.act(env)


def test_sampling_is_deterministic_given_the_rng() -> None:
    env = Block2DEnv()
    actions = []
    for _ in range(2):
        env.reset(seed=8)
        primitive = env.sample_primitive(np.random.default_rng(123))
        run = []
        while not primitive.done:
            action = primitive.act(env)
            run.append(action)
            env.step(action)
        actions.append(np.stack(run))
    np.testing.assert_array_equal(actions[0], actions[1])


# ------------------------------------------------------------------------------------------------------------------
# Success metric table
# ------------------------------------------------------------------------------------------------------------------
def _state(x: float, y: float, angle: float) -> np.ndarray:
    return np.float32([x, y, 0, 0, angle, 0, 40, 60])


def test_success_table() -> None:
    assert set(SUCCESS_CRITERIA) == set(Block2DEnv.primitive_names)
    for name in ("push_left", "push_right", "pull_left", "pull_right", "lift"):
        assert SUCCESS_CRITERIA[name] == SuccessCriterion(0.75, 15.0, 15.0)
    for name in ("tip", "side_rotate"):
        assert SUCCESS_CRITERIA[name] == SuccessCriterion(0.25, 15.0, 15.0)


@pytest.mark.parametrize("name", ["push_left", "push_right", "pull_left", "pull_right", "lift"])
def test_position_decides_for_pushes_pulls_and_lift(name: str) -> None:
    env = Block2DEnv()
    goal = _state(100, 100, 0.0)
    assert env.success_score(name, _state(100, 100, 0.0), goal) == 1.0
    assert env.success_score(name, _state(110, 110, 1.0), goal) == 0.75  # 14.1 < 15: position close, angle far
    assert env.success_score(name, _state(111, 111, 0.0), goal) == 0.25  # 15.6 > 15: angle alone is not enough
    assert env.success_score(name, _state(300, 100, 3.0), goal) == 0.0


@pytest.mark.parametrize("name", ["tip", "side_rotate"])
def test_angle_decides_for_tip_and_side_rotate(name: str) -> None:
    env = Block2DEnv()
    goal = _state(100, 100, math.pi / 2)
    assert env.success_score(name, _state(100, 100, math.pi / 2), goal) == 1.0
    assert env.success_score(name, _state(200, 100, math.pi / 2 + math.radians(14)), goal) == 0.75
    assert env.success_score(name, _state(200, 100, math.pi / 2 - math.radians(16)), goal) == 0.0
    assert env.success_score(name, _state(105, 100, 0.0), goal) == 0.25  # position alone is not enough
    # Circular difference: 2 pi apart is the same angle.
    assert env.success_score(name, _state(200, 100, math.pi / 2 + 2 * math.pi), goal) == 0.75


def test_unknown_primitive_name_raises() -> None:
    with pytest.raises(ValueError, match=r"pull_down.*lift"):
        success_score("pull_down", _state(0, 0, 0), _state(0, 0, 0))


def test_circular_difference() -> None:
    assert circular_difference(0.1, -0.1) == pytest.approx(0.2)
    assert circular_difference(math.pi - 0.1, -math.pi + 0.1) == pytest.approx(-0.2)
    assert abs(circular_difference(5 * math.pi, math.pi)) == pytest.approx(0.0, abs=1e-9)
