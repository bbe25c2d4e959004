"""The paper's goal-conditioned evaluation protocol (appendix C.3, reference §6), for any play world and primitive.

At every reset, `GoalConditionedEnv`:

1. samples a start state of the play world (from the reset seed, so goals are reproducible);
2. asks the world for the evaluated primitive, parameterised at random from this start, in its evaluation variant
   (no retreat). A start where the primitive is not allowed, or where it ends at its first step, is re-sampled and
   never counted;
3. runs the primitive to its end; the final object state is the goal;
4. restores the start exactly (`PlayEnv.set_state`) and returns the observation with `goal` added.

Each step then scores the object state against the goal with the primitive's success metric (from the third step
on, as the reference does); `info["is_success"]` is "best score so far >= 0.5". The episode is truncated after the
goal rollout's length + 50 steps, and terminated 5 steps after the first success (the reference's evaluation loop).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from eval_envs import make_play_env

EXTRA_STEPS = 50  # the rollout may take this many steps more than the scripted goal rollout
STEPS_AFTER_SUCCESS = 5  # the rollout continues this many steps after the first success, then stops
FIRST_SCORED_STEP = 3  # success is checked from the third step on
MAX_GOAL_STEPS = 1000  # cap on the scripted goal rollout
MAX_START_ATTEMPTS = 200


class GoalConditionedEnv(gym.Env):
    """A play world evaluated on one primitive: reset makes a goal with the scripted primitive, then restores.

    Args:
        env_name: play world (a key of `eval_envs.PLAY_ENVS`, e.g. "block2d").
        task: the evaluated primitive, one of the world's `primitive_names`.
        render_mode: "rgb_array" draws the scene with the goal.
        extra_steps: steps allowed beyond the scripted goal rollout's length.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, env_name: str, task: str, render_mode: str | None = "rgb_array", extra_steps: int = EXTRA_STEPS):
        self.play = make_play_env(env_name, render_mode=render_mode)
        if task not in self.play.primitive_names:
            raise ValueError(
                f"unknown task {task!r} for {env_name}; expected one of {list(self.play.primitive_names)} (or 'all' "
                "in the LeRobot env config)"
            )
        self.env_name, self.task, self.render_mode, self.extra_steps = env_name, task, render_mode, extra_steps
        self.metadata = {**self.metadata, "render_fps": self.play.fps}
        play_space = self.play.observation_space
        self.observation_space = gym.spaces.Dict({**play_space.spaces, "goal": play_space["environment_state"]})
        self.action_space = self.play.action_space
        self._max_episode_steps = MAX_GOAL_STEPS + extra_steps  # an upper bound; each episode has its own limit
        self.goal: np.ndarray | None = None
        #: the scripted primitive's actions that produced the goal from the start (an oracle for sanity checks)
        self.goal_actions: list[np.ndarray] = []
        self.goal_steps = 0
        self.goal_satisfied_at_start = False

    @property
    def task_description(self) -> str:
        return f"{self.env_name}: {self.task.replace('_', ' ')} (reach the goal object state)"

    def _make_goal(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        for _ in range(MAX_START_ATTEMPTS):
            start_seed = int(self.np_random.integers(2**31 - 1))
            obs, info = self.play.reset(seed=start_seed)
            rng = np.random.default_rng(start_seed)
            primitive = self.play.sample_primitive(rng, name=self.task, retreat=False)
            if primitive is None and self.task in self.play.eval_setup_primitives:
                # no reset state allows this task (e.g. take the block out of the cabinet): the start is made by
                # play, the setup primitive (with its retreat) run from the reset
                setup = self.play.eval_setup_primitives[self.task]
                before = self.play.sample_primitive(rng, name=setup, retreat=True)
                if before is None:
                    continue
                while not before.done:
                    obs, _, _, _, info = self.play.step(before.act(self.play))
                primitive = self.play.sample_primitive(rng, name=self.task, retreat=False)
            if primitive is None:
                continue
            start = self.play.get_state()
            start_objects = obs["environment_state"]
            actions = []
            while not primitive.done and len(actions) < MAX_GOAL_STEPS:
                actions.append(primitive.act(self.play))
                obs, _, _, _, _ = self.play.step(actions[-1])
            if len(actions) <= 1:
                continue
            self.goal = obs["environment_state"].copy()
            self.goal_actions = actions
            self.goal_steps = len(actions)
            self.goal_satisfied_at_start = self.play.success_score(self.task, start_objects, self.goal) >= 0.5
            obs = self.play.set_state(start)
            return obs, info
        raise RuntimeError(
            f"{self.env_name}: no start out of {MAX_START_ATTEMPTS} allows the primitive {self.task!r}"
        )

    def _observation(self, obs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        return {**obs, "goal": self.goal.copy()}

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        obs, info = self._make_goal()
        self.play.goal_environment_state = self.goal
        self._t, self._best, self._success_step = 0, 0.0, None
        return self._observation(obs), {**info, "is_success": False, "goal_steps": self.goal_steps}

    def step(self, action):
        obs, _, _, _, info = self.play.step(action)
        self._t += 1
        score = 0.0
        if self._t >= FIRST_SCORED_STEP:
            score = float(self.play.success_score(self.task, obs["environment_state"], self.goal))
            self._best = max(self._best, score)
        success = self._best >= 0.5
        if success and self._success_step is None:
            self._success_step = self._t
        terminated = self._success_step is not None and self._t >= self._success_step + STEPS_AFTER_SUCCESS
        truncated = self._t >= self.goal_steps + self.extra_steps
        info = {**info, "is_success": success, "score": score, "goal_satisfied_at_start": self.goal_satisfied_at_start}
        return self._observation(obs), score, terminated, truncated, info

    def render(self):
        return self.play.render()

    def close(self):
        self.play.close()
