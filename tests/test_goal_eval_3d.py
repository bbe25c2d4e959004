"""The goal-conditioned protocol on the pybullet worlds, and a real lerobot-eval run on Block3D-Flat."""

import json
import subprocess
import sys

import numpy as np
import pytest

from eval_envs.goal_eval import GoalConditionedEnv
from eval_envs.lerobot_configs import play_env_class

#: one primitive per world (the protocol is shared; the primitives' own effects are tested in test_block3d_*)
CASES = [("block3d_flat", "top_rotate_left"), ("block3d_platforms", "lift_left"),
         ("mug3d_platforms", "push_forward"), ("playroom3d", "drawer_open"),
         ("playroom3d", "from_cabinet")]  # no reset puts the block in the cabinet: the start is made by to_cabinet


@pytest.mark.parametrize(("env_name", "task"), CASES)
def test_3d_goal_generation_is_reproducible_and_the_start_is_restored_exactly(env_name, task):
    env = GoalConditionedEnv(env_name, task, render_mode=None)
    obs_a, _ = env.reset(seed=5)
    made_by_setup = task in env.play.eval_setup_primitives
    start_actions = len(env.play.get_state().actions)  # back at the start: only the setup's actions since the reset
    assert start_actions > 0 if made_by_setup else start_actions == 0
    obs_b, _ = GoalConditionedEnv(env_name, task, render_mode=None).reset(seed=5)
    assert all(np.array_equal(obs_a[k], obs_b[k]) for k in obs_a)  # same seed: same start, same goal
    assert not np.array_equal(obs_a["goal"], obs_a["environment_state"])  # the primitive moved something
    for action in env.goal_actions:  # replaying the goal rollout from the restored start reproduces the goal
        obs, *_ = env.play.step(action)
    assert np.array_equal(obs["environment_state"], obs_a["goal"])
    assert env.goal_steps == len(env.goal_actions) > 1


def test_lerobot_eval_scores_a_tiny_policy_on_block3d_flat(tmp_path):
    from dataset_builders.scripted_play import record_scripted
    from lerobot_plato.train import TrainConfig, train

    dataset = tmp_path / "play"
    record_scripted("block3d_flat", 6, "local/block3d_flat_test", dataset, seed=0, workers=1, show_progress=False)
    checkpoint = train(TrainConfig(policy="plato", dataset=dataset, output_dir=tmp_path / "run", steps=10,
                                   batch_size=8, log_freq=5, save_freq=10), show_progress=False)
    out = tmp_path / "eval"
    cmd = [sys.executable, "-m", "lerobot.scripts.lerobot_eval", f"--policy.path={checkpoint}", "--policy.device=cpu",
           "--env.type=plato_block3d_flat", "--env.task=all", "--eval.n_episodes=2", "--eval.batch_size=2",
           "--eval.use_async_envs=false", f"--output_dir={out}"]
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    assert result.returncode == 0, result.stderr[-3000:]
    info = json.loads((out / "eval_info.json").read_text())
    tasks = list(play_env_class("block3d_flat").primitive_names)
    assert sorted(info["per_group"]) == sorted(tasks)
    assert all(info["per_group"][t]["n_episodes"] == 2 for t in tasks)
    assert info["overall"]["n_episodes"] == 2 * len(tasks)
