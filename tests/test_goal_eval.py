"""The goal-conditioned evaluation protocol and its LeRobot EnvConfig, and a real lerobot-eval run."""

import json
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import eval_envs  # noqa: F401  (registers the gym ids)
from eval_envs.goal_eval import GoalConditionedEnv
from eval_envs.lerobot_configs import PlatoBlock2DEnvConfig

TASKS = ["push_left", "push_right", "pull_left", "pull_right", "lift", "tip", "side_rotate"]


@pytest.mark.parametrize("task", TASKS)
def test_goal_generation_is_reproducible_and_the_start_is_restored_exactly(task):
    env = GoalConditionedEnv("block2d", task)
    obs_a, _ = env.reset(seed=11)
    start = env.play.get_state()
    assert start.actions == ()  # the world is back at its start: no action since the reset
    obs_b, _ = GoalConditionedEnv("block2d", task).reset(seed=11)
    assert all(np.array_equal(obs_a[k], obs_b[k]) for k in obs_a)  # same seed: same start, same goal
    # replaying the goal rollout from the restored start reproduces the goal bit for bit
    for action in env.goal_actions:
        obs, *_ = env.play.step(action)
    assert np.array_equal(obs["environment_state"], obs_a["goal"])
    assert env.goal_steps == len(env.goal_actions) > 1


@pytest.mark.parametrize("task", TASKS)
def test_the_scripted_goal_rollout_succeeds_and_standing_still_fails(task):
    for seed in range(30):
        env = GoalConditionedEnv("block2d", task)
        obs, info = env.reset(seed=seed)
        if not env.goal_satisfied_at_start:
            break
    assert info["is_success"] is False
    for action in env.goal_actions:
        _, reward, terminated, truncated, info = env.step(action)
        assert 0.0 <= reward <= 1.0
    assert info["is_success"], f"{task}: replaying the scripted goal rollout must reach the goal"
    # the episode ends 5 steps after the first success
    steps_left = 0
    while not terminated:
        _, _, terminated, truncated, info = env.step(env.goal_actions[-1])
        steps_left += 1
        assert steps_left <= 5
    idle = GoalConditionedEnv("block2d", task)
    obs, _ = idle.reset(seed=seed)
    ego = obs["agent_pos"]
    steps, terminated, truncated = 0, False, False
    while not (terminated or truncated):
        _, _, terminated, truncated, info = idle.step(np.array([ego[0], ego[1], 0.0], np.float32))
        steps += 1
    assert not info["is_success"] and truncated and steps == idle.goal_steps + 50


def test_goal_env_passes_check_env_and_is_registered():
    env = gym.make("plato/Block2DGoal-v0", task="push_left")
    check_env(env.unwrapped, skip_render_check=False)
    frame = env.unwrapped.render()
    assert frame.shape == (400, 400, 3) and frame.dtype == np.uint8
    with pytest.raises(ValueError, match="unknown task 'fly'"):
        GoalConditionedEnv("block2d", "fly")


def test_env_config_all_gives_one_vector_env_per_primitive():
    cfg = PlatoBlock2DEnvConfig(task="all")
    envs = cfg.create_envs(n_envs=2)
    assert list(envs) == TASKS and all(list(v) == [0] for v in envs.values())
    obs, _ = envs["tip"][0].reset(seed=[0, 1])
    assert obs["goal"].shape == (2, 8) and obs["agent_pos"].shape == (2, 5)
    for group in envs.values():
        group[0].close()
    assert cfg.features["goal"].shape == (8,) and cfg.features_map["goal"] == "observation.goal"
    with pytest.raises(ValueError, match="--env.task='spin'"):
        PlatoBlock2DEnvConfig(task="spin")


def lerobot_eval(checkpoint, task: str, n_episodes: int, out) -> dict:
    """LeRobot's own `lerobot-eval` on Block2D, in a subprocess; returns its eval_info.json."""
    cmd = [sys.executable, "-m", "lerobot.scripts.lerobot_eval", f"--policy.path={checkpoint}", "--policy.device=cpu",
           "--env.type=plato_block2d", f"--env.task={task}", f"--eval.n_episodes={n_episodes}",
           f"--eval.batch_size={n_episodes}", f"--output_dir={out}"]
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr[-3000:]
    return json.loads((out / "eval_info.json").read_text())


def test_lerobot_eval_scores_a_freshly_trained_policy_per_primitive(block2d_dataset, tmp_path):
    from lerobot_plato.train import TrainConfig, train

    checkpoint = train(TrainConfig(policy="plato", dataset=block2d_dataset, output_dir=tmp_path / "run", steps=20,
                                   batch_size=16, log_freq=10, save_freq=20), show_progress=False)
    out = tmp_path / "eval"
    info = lerobot_eval(checkpoint, "all", 2, out)
    assert sorted(info["per_group"]) == sorted(TASKS)
    assert all(info["per_group"][t]["n_episodes"] == 2 for t in TASKS)
    assert info["overall"]["n_episodes"] == 14
    assert (out / "videos" / "push_left_0" / "eval_episode_0.mp4").stat().st_size > 1000


@pytest.mark.parametrize("method", ["plato", "play_lmp", "play_gcbc"])
def test_shipped_checkpoints_run_in_lerobot_eval_and_their_cards_hold_their_results(method, tmp_path):
    from pathlib import Path

    checkpoint = Path(__file__).resolve().parents[1] / "bench" / "checkpoints" / "block2d" / method
    config = json.loads((checkpoint / "config.json").read_text())
    assert config["type"] == method
    results = json.loads((checkpoint / "eval_results.json").read_text())
    assert sorted(results["success"]) == sorted(TASKS)
    card = (checkpoint / "README.md").read_text()
    for task, value in results["success"].items():
        assert f"| {task} | {value:.1f} |" in card
    assert lerobot_eval(checkpoint, "push_right", 1, tmp_path / "eval")["overall"]["n_episodes"] == 1
