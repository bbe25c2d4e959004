"""Playroom3D: contract, determinism, exact snapshots (button latches included), contact with the articulated
bodies, success scores and the effect of every primitive on a few seeds."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import eval_envs  # noqa: F401
from eval_envs import PLAY_ENVS, make_play_env
from eval_envs.block3d.playroom import BUTTONS_INDEX, CABINET_INDEX, DRAWER_INDEX, Playroom3DEnv


def run(env, primitive):
    contacts = []
    while not primitive.done:
        contacts.append(env.step(primitive.act(env))[4]["contact"])
    return env.environment_state(), contacts


@pytest.fixture(scope="module")
def env():
    env = make_play_env("playroom3d", render_mode="rgb_array", render_width=64, render_height=48)
    yield env
    env.close()


def test_check_env():
    env = gym.make(PLAY_ENVS["playroom3d"][0], render_mode="rgb_array", render_width=48, render_height=48)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(env.unwrapped)
    env.close()


def test_contract(env):
    assert isinstance(env, Playroom3DEnv)
    obs, info = env.reset(seed=0, options={"unknown": True})
    assert obs["agent_pos"].shape == (15,) and obs["environment_state"].shape == (22,)
    assert obs["environment_state"].dtype == np.float32 and type(info["contact"]) is bool
    assert len(env.environment_state_names) == 22 and all("/" not in n for n in env.environment_state_names)
    assert env.action_space.shape == (5,) and env.max_contact_len == 100 and env.fps == 10
    state = obs["environment_state"]
    assert state[DRAWER_INDEX] in (0.0, 1.0) and 0.0 <= state[CABINET_INDEX] <= 1.0
    assert not state[BUTTONS_INDEX:].any()
    assert env.render().shape == (48, 64, 3)


def _scripted(env, seed: int, name: str | None = None, retreat: bool = True):
    return env.sample_primitive(np.random.default_rng(seed), name=name, retreat=retreat)


def test_determinism_and_exact_restore():
    trajectories = []
    for _ in range(2):
        env = make_play_env("playroom3d")
        env.reset(seed=11)
        primitive = _scripted(env, 11, "drawer_open") or _scripted(env, 11, "drawer_close")
        states = []
        while not primitive.done:
            states.append(env.step(primitive.act(env))[0]["environment_state"])
            if len(states) == 12:
                snapshot, at_snapshot = env.get_state(), states[-1]
        trajectories.append(np.array(states))
        restored = env.set_state(snapshot)["environment_state"]
        assert np.array_equal(restored, at_snapshot)
        env.close()
    assert np.array_equal(trajectories[0], trajectories[1])


def _prepare(env, seed: int, name: str, setup: str | None):
    """Reset to `seed` (running `setup` first if given) and sample `name` there; None if not allowed."""
    env.reset(seed=seed)
    if setup is not None:
        first = _scripted(env, seed, setup)
        if first is None:
            return None
        run(env, first)
    return _scripted(env, seed + 1000, name)


def _find(env, name: str, seeds=range(30), setup: str | None = None) -> list[int]:
    """The first two seeds where `name` is allowed (after running `setup` if given)."""
    found = []
    for seed in seeds:
        if _prepare(env, seed, name, setup) is not None:
            found.append(seed)
            if len(found) == 2:
                break
    return found


SETUPS = {"from_drawer": "to_drawer", "from_cabinet": "to_cabinet"}


@pytest.mark.parametrize("name", Playroom3DEnv.primitive_names)
def test_primitive_effect(env, name):
    setup = SETUPS.get(name)
    seeds = _find(env, name, setup=setup)
    assert seeds, f"{name} never allowed"
    for seed in seeds:
        primitive = _prepare(env, seed, name, setup)
        start = env.environment_state()
        end, contacts = run(env, primitive)
        assert any(contacts), (name, seed)
        assert env.primitive_effect_achieved(name, start, end), (name, seed)
        assert env.success_score(name, end, end) == 1.0


def test_button_latch_survives_set_state(env):
    seed = _find(env, "button_press_2")[0]
    run(env, _prepare(env, seed, "button_press_2", None))
    pressed = env.environment_state()
    assert pressed[BUTTONS_INDEX + 1] == 1.0
    snapshot = env.get_state()
    env.reset(seed=0)
    restored = env.set_state(snapshot)["environment_state"]
    assert restored[BUTTONS_INDEX + 1] == 1.0 and env.buttons_latched[1]
    assert env.success_score("button_press_2", restored, restored) == 1.0
    assert env.success_score("button_press_1", restored, restored) == (1.0 if restored[BUTTONS_INDEX] else 0.0)


def test_articulation_success_scores(env):
    obs, _ = env.reset(seed=3)
    goal = obs["environment_state"].copy()
    state = goal.copy()
    state[DRAWER_INDEX] += 0.015
    assert env.success_score("drawer_open", state, goal) == 1.0
    state[DRAWER_INDEX] += 0.01
    assert env.success_score("drawer_close", state, goal) == 0.0
    state = goal.copy()
    state[CABINET_INDEX] += np.deg2rad(9.0) / (np.pi / 2)
    assert env.success_score("cabinet_open", state, goal) == 1.0
    state[CABINET_INDEX] += np.deg2rad(2.0) / (np.pi / 2)
    assert env.success_score("cabinet_close", state, goal) == 0.0
    moved = goal.copy()
    moved[0] += 0.04  # to/from drawer allow 5 cm, to_cabinet 2.5 cm
    assert env.success_score("to_drawer", moved, goal) == 1.0
    assert env.success_score("to_cabinet", moved, goal) == pytest.approx(0.25)
