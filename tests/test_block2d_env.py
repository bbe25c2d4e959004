"""Tests of the Block2D world (eval_envs.block2d.env): API, physics rules, determinism, exact restore, rendering."""

from __future__ import annotations

import math
import warnings

import gymnasium as gym
import numpy as np
import pymunk
import pytest
from gymnasium.utils.env_checker import check_env

import eval_envs  # noqa: F401  (registers plato/Block2D-v0)
from eval_envs.block2d import env as block2d
from eval_envs.block2d.env import Block2DEnv, Block2DSnapshot


def _assert_obs_equal(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> None:
    assert a.keys() == b.keys()
    for key in a:
        assert a[key].dtype == b[key].dtype
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)


def _random_play_actions(env: Block2DEnv, rng: np.random.Generator, steps: int) -> list[np.ndarray]:
    """Actions that roam around the block: pushes, grabs, presses from above, trips to the walls."""
    actions = []
    for t in range(steps):
        bx, by = env.block_position
        phase = (t // 15) % 4
        if phase == 0:  # push from a side
            target = (bx + rng.choice([-1, 1]) * rng.uniform(0, 40), by + rng.uniform(-10, 10), 0.0)
        elif phase == 1:  # grab and drag
            target = (bx + rng.uniform(-80, 80), by + rng.uniform(20, 80), 1.0)
        elif phase == 2:  # press down from above
            target = (bx + rng.uniform(-5, 5), by - 30.0, 0.0)
        else:  # anywhere, including outside the action range (clipped)
            target = (rng.uniform(-50, 450), rng.uniform(-50, 450), float(rng.random() < 0.5))
        action = np.array(target, dtype=np.float32)
        env.step(action)
        actions.append(action)
    return actions


# ------------------------------------------------------------------------------------------------------------------
# API
# ------------------------------------------------------------------------------------------------------------------
def test_check_env_passes() -> None:
    env = gym.make("plato/Block2D-v0", render_mode="rgb_array").unwrapped
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(env)
    env.close()


def test_spaces_names_and_constants() -> None:
    env = Block2DEnv()
    obs, info = env.reset(seed=0)
    assert obs["agent_pos"].shape == (len(env.agent_pos_names),) == (5,)
    assert obs["environment_state"].shape == (len(env.environment_state_names),) == (8,)
    assert env.action_space.shape == (len(env.action_names),) == (3,)
    for name in env.agent_pos_names + env.environment_state_names + env.action_names:
        assert "/" not in name
    assert env.primitive_names == ("push_left", "push_right", "pull_left", "pull_right", "lift", "tip", "side_rotate")
    assert env.max_contact_len == 80 and env.fps == 10
    assert block2d.N_SUBSTEPS == 25
    assert isinstance(info["contact"], bool)
    np.testing.assert_array_equal(env.action_space.low, [0, 0, 0])
    np.testing.assert_array_equal(env.action_space.high, [400, 400, 1])
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    assert reward == 0.0 and terminated is False and truncated is False and isinstance(info["contact"], bool)


def test_reset_layout_follows_the_reference() -> None:
    env = Block2DEnv()
    slot_xs = {20.0 + 50.0 * i for i in range(6)}
    for seed in range(30):
        obs, _ = env.reset(seed=seed)
        layout = env.world.layout
        assert layout.block_start != layout.ego_start
        assert {layout.block_start[0], layout.ego_start[0]} <= slot_xs
        assert {layout.block_start[1], layout.ego_start[1]} <= {40.0, 90.0}
        assert layout.ego_start[1] >= layout.block_start[1]  # the higher slot is the ego's
        width, height = layout.block_size
        assert 30 <= width <= 60 and 30 <= height <= 80
        np.testing.assert_array_equal(obs["environment_state"][6:], np.float32([width, height]))
        assert abs(env.block_angle) <= math.pi / 10  # settled, valid start
        np.testing.assert_array_equal(obs["agent_pos"], np.float32([*layout.ego_start, 0, 0, 0]))


def test_reset_ignores_unknown_options_and_seeds_differ() -> None:
    env = Block2DEnv()
    a, _ = env.reset(seed=3, options={"no_such_option": 1})
    b, _ = env.reset(seed=3)
    _assert_obs_equal(a, b)
    c, _ = env.reset(seed=4)
    assert not np.array_equal(a["environment_state"], c["environment_state"])


# ------------------------------------------------------------------------------------------------------------------
# Determinism and exact restore
# ------------------------------------------------------------------------------------------------------------------
def test_deterministic_across_instances() -> None:
    env_a, env_b = Block2DEnv(), Block2DEnv()
    for seed in (0, 1):
        obs_a, info_a = env_a.reset(seed=seed)
        obs_b, info_b = env_b.reset(seed=seed)
        _assert_obs_equal(obs_a, obs_b)
        actions = _random_play_actions(env_a, np.random.default_rng(seed), 120)
        env_a.reset(seed=seed)
        for action in actions:
            step_a, step_b = env_a.step(action), env_b.step(action)
            _assert_obs_equal(step_a[0], step_b[0])
            assert step_a[4] == step_b[4]


def _drive_into_contact(env: Block2DEnv, max_steps: int = 80) -> None:
    """Push the block sideways until the ego touches it."""
    for _ in range(max_steps):
        bx, by = env.block_position
        ex, _ = env.ego_position
        side = 1.0 if ex >= bx else -1.0
        _, _, _, _, info = env.step(np.array([bx + side * 10.0, by, 0.0], dtype=np.float32))
        if info["contact"] and env.world.contact.touching:
            return
    raise AssertionError("never reached contact")


def test_exact_restore_mid_contact() -> None:
    env = Block2DEnv()
    env.reset(seed=5)
    _random_play_actions(env, np.random.default_rng(5), 20)
    _drive_into_contact(env)
    snapshot = env.get_state()
    assert isinstance(snapshot, Block2DSnapshot)
    continuation = [np.array([env.block_position[0] - 30.0, env.block_position[1], 0.0], dtype=np.float32)] * 10
    rng = np.random.default_rng(1)
    continuation += [np.array([rng.uniform(0, 400), rng.uniform(0, 400), rng.random()], np.float32) for _ in range(30)]
    expected = [env.step(a) for a in continuation]
    assert any(step[4]["contact"] for step in expected[:5])

    for target in (env, Block2DEnv()):  # the same instance and a fresh one
        target.reset(seed=99)  # some other state first
        target.set_state(snapshot)
        for action, (obs, _, _, _, info) in zip(continuation, expected):
            got = target.step(action)
            _assert_obs_equal(got[0], obs)
            assert got[4] == info


def test_exact_restore_right_after_reset() -> None:
    env = Block2DEnv()
    reset_obs, _ = env.reset(seed=11)
    snapshot = env.get_state()
    assert snapshot.actions == ()
    first_steps = [env.step(np.float32([100, 200, 1]))[0] for _ in range(5)]
    restored = env.set_state(snapshot)
    _assert_obs_equal(restored, reset_obs)
    for obs in first_steps:
        _assert_obs_equal(env.step(np.float32([100, 200, 1]))[0], obs)


def test_restore_also_restores_the_rng() -> None:
    env = Block2DEnv()
    env.reset(seed=21)
    snapshot = env.get_state()
    expected_next, _ = env.reset()  # unseeded: continues the RNG
    env.reset(seed=0)
    env.set_state(snapshot)
    got_next, _ = env.reset()
    _assert_obs_equal(got_next, expected_next)


def test_set_state_rejects_foreign_objects() -> None:
    env = Block2DEnv()
    env.reset(seed=0)
    with pytest.raises(TypeError):
        env.set_state({"not": "a snapshot"})


# ------------------------------------------------------------------------------------------------------------------
# Physics rules: contact, grab, bounds, clipping
# ------------------------------------------------------------------------------------------------------------------
def test_contact_true_while_pushing_false_when_apart() -> None:
    env = Block2DEnv()
    env.reset(seed=2)
    for _ in range(30):  # go straight up, away from the block
        _, _, _, _, info = env.step(np.float32([env.ego_position[0], 380, 0]))
    assert info["contact"] is False
    _drive_into_contact(env)
    bx, by = env.block_position
    ex, _ = env.ego_position
    side = 1.0 if ex >= bx else -1.0
    contacts = [env.step(np.float32([env.block_position[0] + side * 5, by, 0]))[4]["contact"] for _ in range(5)]
    assert all(contacts)
    contacts = [env.step(np.float32([env.ego_position[0], 390, 0]))[4]["contact"] for _ in range(15)]
    assert contacts[-1] is False


def test_contact_true_while_tethered_and_grab_only_within_range() -> None:
    env = Block2DEnv()
    env.reset(seed=2)
    bx, by = env.block_position
    # Far away (more than 1.5 * max(40, largest side) from the block): grab does not attach.
    for _ in range(40):
        env.step(np.float32([bx, 390, 0]))
    obs, _, _, _, info = env.step(np.float32([bx, 390, 1]))
    assert obs["agent_pos"][4] == 0 and not env.is_grabbing
    assert info["contact"] is False
    grab_range = 1.5 * max(40.0, *env.block_size)
    # Come right above the block, not touching it: the tether attaches, contact is reported.
    for _ in range(40):
        obs, _, _, _, info = env.step(np.float32([env.block_position[0], env.block_position[1] + 60, 0]))
    distance = math.dist(env.ego_position, env.block_position)
    assert distance <= grab_range and not env.world.contact.touching
    obs, _, _, _, info = env.step(np.float32([env.ego_position[0], env.ego_position[1], 1]))
    assert obs["agent_pos"][4] == 1 and env.is_grabbing and info["contact"] is True
    # Lifting with the tether: the block follows, the tether's impulse stays far below the break threshold.
    y0 = env.block_position[1]
    for _ in range(10):
        obs, _, _, _, info = env.step(np.float32([env.ego_position[0], env.ego_position[1] + 10, 1]))
        assert info["contact"] is True
        assert env.world.tether.impulse <= block2d.TETHER_MAX_FORCE * block2d.SUB_DT + 1e-9
    assert env.block_position[1] > y0 + 20
    assert not block2d.TETHER_CAN_BREAK
    # Grab off releases at once.
    obs, _, _, _, info = env.step(np.float32([env.ego_position[0], env.ego_position[1], 0]))
    assert obs["agent_pos"][4] == 0 and not env.is_grabbing


def test_grab_threshold_is_0_25() -> None:
    env = Block2DEnv()
    env.reset(seed=2)
    for _ in range(40):
        env.step(np.float32([env.block_position[0], env.block_position[1] + 60, 0]))
    obs, *_ = env.step(np.float32([*env.ego_position, 0.25]))
    assert obs["agent_pos"][4] == 0
    obs, *_ = env.step(np.float32([*env.ego_position, 0.26]))
    assert obs["agent_pos"][4] == 1


def test_keep_in_bounds() -> None:
    env = Block2DEnv()
    env.reset(seed=0)
    max_overshoot = block2d.MAX_EGO_SPEED * block2d.SUB_DT
    for corner in ((0, 0), (400, 400), (0, 400), (400, 0)):
        for _ in range(60):
            env.step(np.float32([*corner, 0]))
            x, y = env.ego_position
            assert 1 - max_overshoot <= x <= 399 + max_overshoot
            assert 1 - max_overshoot <= y <= 399 + max_overshoot
        assert math.dist(env.ego_position, (min(max(corner[0], 1), 399), min(max(corner[1], 1), 399))) < 2.0


def test_action_is_clipped_inside_the_env() -> None:
    env_a, env_b = Block2DEnv(), Block2DEnv()
    env_a.reset(seed=7)
    env_b.reset(seed=7)
    for raw, clipped in (([-100, 1000, 5], [0, 400, 1]), ([500, -3, -2], [400, 0, 0])):
        obs_a = env_a.step(np.float32(raw))[0]
        obs_b = env_b.step(np.float32(clipped))[0]
        _assert_obs_equal(obs_a, obs_b)
    assert env_a.get_state().actions == env_b.get_state().actions


def test_ego_velocity_follows_the_p_law() -> None:
    env = Block2DEnv()
    env.reset(seed=0)
    obs, *_ = env.step(np.float32([env.ego_position[0] + 20, env.ego_position[1] + 10, 0]))
    # x: 1.5 * 20 = 30; y: 5 * 10 = 50 (no clipping, no contact, away from the walls)
    np.testing.assert_allclose(obs["agent_pos"][2:4], [30, 50], atol=1e-3)
    obs, *_ = env.step(np.float32([env.ego_position[0] - 200, env.ego_position[1] + 100, 0]))
    np.testing.assert_allclose(obs["agent_pos"][2:4], [-150, 150], atol=1e-3)


def test_block_speed_cap_callback() -> None:
    body = pymunk.Body(10, 100)
    body.velocity = (300, 400)
    block2d.limit_block_velocity(body, (0.0, -100.0), 1.0, 0.004)
    assert body.velocity.length == pytest.approx(100.0)
    body.velocity = (30, 40)
    block2d.limit_block_velocity(body, (0.0, 0.0), 1.0, 0.004)
    assert body.velocity == (30, 40)


# ------------------------------------------------------------------------------------------------------------------
# The optimised step loop against a literal, public-API version of the reference's loop
# ------------------------------------------------------------------------------------------------------------------
def _reference_advance(
    world: block2d._World, target_x: float, target_y: float, target_grab: float, stats: dict[str, int]
) -> bool:
    """BlockEnv2D.step's sub-step loop, literally: `each_arbiter` recoil check, keep_in_bounds every sub-step, the
    Python speed cap always installed, velocity set every sub-step, `Space.step`, contact by `shape_query`."""
    ego = world.ego
    ex, ey = ego.position
    vx = min(max(1.5 * (target_x - ex), -150.0), 150.0)
    vy = min(max(5.0 * (target_y - ey), -150.0), 150.0)
    world.set_grab(target_grab > 0.25)
    touched = False
    elapsed = 0.0
    while elapsed < 0.1:
        impulses: list[pymunk.Vec2d] = []
        ego.each_arbiter(lambda arbiter: impulses.append(arbiter.total_impulse))
        too_much_force, dir_x, dir_y = False, 0.0, 0.0
        for impulse in impulses:
            if math.sqrt(impulse.x * impulse.x + impulse.y * impulse.y) > 50000:
                too_much_force = True
                dir_x -= impulse.x
                dir_y -= impulse.y
        if too_much_force:
            stats["recoil"] += 1
            norm = math.sqrt(dir_x * dir_x + dir_y * dir_y)
            ux, uy = dir_x / norm, dir_y / norm
            along = ux * vx + uy * vy
            recoil_x, recoil_y = vx, vy
            if along > 0:
                recoil_x -= 1.5 * along * ux
                recoil_y -= 1.5 * along * uy
            vx, vy = vx * 0.3 + recoil_x * (1 - 0.3), vy * 0.3 + recoil_y * (1 - 0.3)
        px, py = ego.position
        out_x = max(px - 400.0 + 1.0, 0.0) + min(px - 1.0, 0.0)
        out_y = max(py - 400.0 + 1.0, 0.0) + min(py - 1.0, 0.0)
        out_norm = math.sqrt(out_x * out_x + out_y * out_y)
        if out_norm > 0:
            stats["bounds"] += 1
            nx, ny = out_x / out_norm, out_y / out_norm
            outward = max(vx * nx + vy * ny, 0.0)
            vx, vy = vx - outward * nx, vy - outward * ny
        ego.velocity = (vx, vy)
        elapsed += 1 / 250.0
        world.space.step(1 / 250.0)
        hits = world.space.shape_query(world.ego_shape)
        touched = touched or any(hit.shape is world.block_shape for hit in hits)
        stats["capped"] += world.block.velocity.length > 99.5
    return touched


def test_fast_step_loop_matches_the_literal_reference_loop() -> None:
    env = Block2DEnv()
    stats = {"recoil": 0, "bounds": 0, "capped": 0}
    for seed in range(6):
        env.reset(seed=seed)
        fast = block2d._World(env.world.layout)
        fast.settle()
        literal = block2d._World(env.world.layout)
        literal.settle()
        rng = np.random.default_rng(seed)
        for t in range(150):
            bx, by = fast.block.position
            phase = (t // 20) % 4
            if phase == 0:  # press down on the block (squeezes it into the floor: recoil)
                action = (bx, by - 40.0, 0.0)
            elif phase == 1:  # grab and fling (fast block: speed cap)
                action = (bx + rng.uniform(-200, 200), 400.0 * rng.random(), 1.0)
            elif phase == 2:  # push sideways
                action = (bx + rng.choice([-1.0, 1.0]) * 60.0, by, 0.0)
            else:  # corners (keep_in_bounds)
                action = (float(rng.choice([0.0, 400.0])), float(rng.choice([0.0, 400.0])), 0.0)
            touched_fast = fast.advance(*action)
            touched_literal = _reference_advance(literal, *action, stats)
            assert touched_fast == touched_literal
            for body_fast, body_literal in ((fast.ego, literal.ego), (fast.block, literal.block)):
                assert tuple(body_fast.position) == tuple(body_literal.position)
                assert tuple(body_fast.velocity) == tuple(body_literal.velocity)
                assert body_fast.angle == body_literal.angle
                assert body_fast.angular_velocity == body_literal.angular_velocity
    assert stats["recoil"] > 0 and stats["bounds"] > 0 and stats["capped"] > 0, stats


# ------------------------------------------------------------------------------------------------------------------
# Rendering
# ------------------------------------------------------------------------------------------------------------------
def test_render_rgb_array() -> None:
    env = Block2DEnv(render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (400, 400, 3) and frame.dtype == np.uint8
    goal = np.float32([300, 200, 0, 0, 0.5, 0, 40, 60])
    env.goal_environment_state = goal
    with_goal = env.render()
    assert not np.array_equal(frame, with_goal)
    assert Block2DEnv().render() is None  # no render_mode
