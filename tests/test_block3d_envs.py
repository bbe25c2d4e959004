"""Block3D-Flat, Block3D-Platforms and Mug3D-Platforms: contract, determinism, snapshots, contact, rendering,
success scores and the effect of every primitive on a few seeds (rates over many tries: `eval_envs.block3d.measure`)."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import eval_envs  # noqa: F401
from eval_envs import PLAY_ENVS, make_play_env
from eval_envs.block3d.env import OBJECT_EULER, OBJECT_POSITION, Bullet3DPlayEnv
from eval_envs.block3d.primitives import StagedPrimitive

ONE_OBJECT_ENVS = ["block3d_flat", "block3d_platforms", "mug3d_platforms"]


def run(env: Bullet3DPlayEnv, primitive) -> tuple[np.ndarray, list[bool]]:
    contacts = []
    while not primitive.done:
        _, _, _, _, info = env.step(primitive.act(env))
        contacts.append(info["contact"])
    return env.environment_state(), contacts


@pytest.fixture(scope="module", params=ONE_OBJECT_ENVS)
def env_name(request) -> str:
    return request.param


@pytest.fixture(scope="module")
def env(env_name):
    env = make_play_env(env_name, render_mode="rgb_array", render_width=96, render_height=72)
    yield env
    env.close()


def test_check_env(env_name):
    env = gym.make(PLAY_ENVS[env_name][0], render_mode="rgb_array", render_width=48, render_height=48)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(env.unwrapped)
    env.close()


def test_contract_attributes(env):
    assert len(env.agent_pos_names) == 15 and len(env.environment_state_names) == 15
    assert len(env.action_names) == 5 and env.action_space.shape == (5,)
    assert env.action_space.dtype == np.float32
    for names in (env.agent_pos_names, env.environment_state_names, env.action_names, env.primitive_names):
        assert all("/" not in n for n in names) and len(set(names)) == len(names)
    assert env.fps == 10 and env.max_contact_len == 100
    obs, info = env.reset(seed=0, options={"not_a_key": 1})
    assert obs["agent_pos"].dtype == np.float32 and obs["agent_pos"].shape == (15,)
    assert obs["environment_state"].dtype == np.float32 and obs["environment_state"].shape == (15,)
    assert type(info["contact"]) is bool
    _, _, terminated, truncated, info = env.step(env.action_space.sample())
    assert type(info["contact"]) is bool and not terminated and not truncated


def test_reset_samples_reference_ranges(env):
    for seed in range(3):
        env.reset(seed=seed)
        obj = env.layout.obj
        if obj.kind == "block":
            assert all(0.025 <= s <= 0.055 for s in obj.size) and 0.05 <= obj.mass <= 0.15
        else:
            assert 0.05 <= obj.mug_scale <= 0.09 and 0.01 <= obj.mass <= 0.05
        assert env.is_object_upright()
        ee = env.robot.end_effector_state()
        assert abs(ee.position[2] - 0.35) < 0.01 and abs(ee.euler[0] - np.pi) < 0.02


def test_same_seed_and_actions_same_trajectory_across_instances(env_name):
    rng = np.random.default_rng(0)
    trajectories = []
    for _ in range(2):
        env = make_play_env(env_name)
        obs, _ = env.reset(seed=7)
        low, high = env.action_space.low, env.action_space.high
        actions = [rng.uniform(low, high).astype(np.float32) for _ in range(6)] if not trajectories else actions
        traj = [np.concatenate([obs["agent_pos"], obs["environment_state"]])]
        primitive = env.sample_primitive(np.random.default_rng(1))
        for _ in range(20):  # scripted steps (contact-rich), then random targets
            if primitive.done:
                break
            obs, _, _, _, info = env.step(primitive.act(env))
            traj.append(np.concatenate([obs["agent_pos"], obs["environment_state"], [info["contact"]]]))
        for a in actions:
            obs, _, _, _, _ = env.step(a)
            traj.append(np.concatenate([obs["agent_pos"], obs["environment_state"]]))
        trajectories.append(traj)
        env.close()
    assert len(trajectories[0]) == len(trajectories[1])
    for a, b in zip(*trajectories):
        assert np.array_equal(a, b)


def test_render_mode_does_not_change_dynamics(env_name):
    """Without a render mode the scene skips visual meshes; the physics must not notice."""
    finals = []
    for mode in (None, "rgb_array"):
        env = make_play_env(env_name, render_mode=mode)
        env.reset(seed=9)
        primitive = env.sample_primitive(np.random.default_rng(9))
        end, _ = run(env, primitive)
        finals.append(np.concatenate([end, env.agent_state()]))
        env.close()
    assert np.array_equal(finals[0], finals[1])


def test_set_state_is_exact(env):
    env.reset(seed=3)
    primitive = env.sample_primitive(np.random.default_rng(3))
    actions, later = [], []
    while not primitive.done and len(actions) < 40:
        actions.append(primitive.act(env))
        obs = env.step(actions[-1])[0]
        if len(actions) == 15:
            snapshot = env.get_state()
            at_snapshot = obs
        elif len(actions) > 15:
            later.append(obs)
    restored = env.set_state(snapshot)
    for key in restored:
        assert np.array_equal(restored[key], at_snapshot[key])
    # replaying from the restored state reproduces the original continuation bit for bit ...
    for a, expected in zip(actions[15:], later):
        obs = env.step(a)[0]
        for key in obs:
            assert np.array_equal(obs[key], expected[key])
    # ... and so does restoring into a fresh instance
    other = make_play_env(_name_of(env))
    other.reset(seed=99)
    restored = other.set_state(snapshot)
    for key in restored:
        assert np.array_equal(restored[key], at_snapshot[key])
    assert other.get_state() == snapshot
    other.close()


def _name_of(env) -> str:
    return next(name for name, (gym_id, _) in PLAY_ENVS.items() if gym_id == env.spec.id)


def test_rendering_with_goal_ghost_does_not_change_dynamics(env):
    obs, _ = env.reset(seed=5)
    primitive = env.sample_primitive(np.random.default_rng(5))
    actions = []
    for _ in range(25):
        if primitive.done:
            break
        actions.append(primitive.act(env))
        env.step(actions[-1])
    plain = env.render()
    assert plain.shape == (72, 96, 3) and plain.dtype == np.uint8
    reference = env.environment_state()
    goal = reference.copy()
    goal[OBJECT_POSITION] += np.array([0.08, 0.0, 0.0])
    env.goal_environment_state = goal
    with_goal = env.render()
    env.goal_environment_state = None
    assert np.abs(with_goal.astype(int) - plain.astype(int)).sum() > 0
    # the ghost never touches the physics: the same actions give the same states after rendering a goal
    env.reset(seed=5)
    for a in actions:
        env.step(a)
    assert np.array_equal(env.environment_state(), reference)


def test_contact_detection(env):
    obs, info = env.reset(seed=2)
    assert info["contact"] is False  # the arm starts 0.35 m above the table
    primitive = env.sample_primitive(np.random.default_rng(2), name=_first_push(env))
    _, contacts = run(env, primitive)
    assert any(contacts) and not contacts[0]


def _first_push(env) -> str:
    for name in ("push_left", "push_right", "push_forward", "push_backward"):
        if env.sample_primitive(np.random.default_rng(0), name=name) is not None:
            return name
    raise AssertionError("no push allowed")


def test_eval_variant_has_no_retreat(env):
    env.reset(seed=4)
    with_retreat = env.sample_primitive(np.random.default_rng(4))
    without = env.sample_primitive(np.random.default_rng(4), retreat=False)
    assert isinstance(without, StagedPrimitive) and without.name == with_retreat.name
    assert [s.name for s in without.stages] == [s.name for s in with_retreat.stages if not s.after_motion]
    assert "retreat" not in [s.name for s in without.stages]


def test_success_score(env):
    obs, _ = env.reset(seed=0)
    state = obs["environment_state"]
    for name in env.primitive_names:
        assert env.success_score(name, state, state) == 1.0
    moved = state.copy()
    moved[OBJECT_POSITION] += np.array([0.03, 0.0, 0.0], np.float32)
    turned = state.copy()
    turned[OBJECT_EULER.start + 2] += np.float32(np.deg2rad(20.0))
    push = next(n for n in env.primitive_names if n.startswith("push_"))
    assert env.success_score(push, moved, state) == pytest.approx(0.25)
    assert env.success_score(push, turned, state) == pytest.approx(0.75)
    rotations = [n for n in env.primitive_names if "_rotate_" in n]
    for rot in rotations:
        assert env.success_score(rot, turned, state) == pytest.approx(0.25)  # the angle decides
        assert env.success_score(rot, moved, state) == pytest.approx(0.75)


def _allowed_seeds(env, name: str, count: int, max_seed: int = 40):
    found = []
    for seed in range(max_seed):
        env.reset(seed=seed)
        if env.sample_primitive(np.random.default_rng(seed), name=name) is not None:
            found.append(seed)
            if len(found) == count:
                break
    return found


def test_primitive_effects(env):
    """Every primitive of the world does what its name says from two allowed reset states."""
    failures = []
    for name in env.primitive_names:
        seeds = _allowed_seeds(env, name, 2)
        assert seeds, f"{name} never allowed"
        for seed in seeds:
            env.reset(seed=seed)
            primitive = env.sample_primitive(np.random.default_rng(seed), name=name)
            start = env.environment_state()
            end, contacts = run(env, primitive)
            if not (env.primitive_effect_achieved(name, start, end) and any(contacts)):
                failures.append((name, seed))
    assert not failures


def test_lift_from_platform_back_to_floor():
    env = make_play_env("block3d_platforms")
    env.reset(seed=1)
    lifts = [n for n in env.primitive_names if n.startswith("lift_")]
    up = next(p for p in (env.sample_primitive(np.random.default_rng(0), name=n) for n in lifts) if p is not None)
    start = env.environment_state()
    end, _ = run(env, up)
    assert end[2] - start[2] > 0.035  # now on a platform
    rng = np.random.default_rng(1)
    down = next(p for p in (env.sample_primitive(rng, name=n) for n in lifts) if p is not None)
    start = env.environment_state()
    end, _ = run(env, down)
    assert env.primitive_effect_achieved(down.name, start, end) and start[2] - end[2] > 0.035
    env.close()
