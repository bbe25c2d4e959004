"""LeRobot `EnvConfig`s of the play worlds, for goal-conditioned evaluation with `lerobot-eval`.

    lerobot-eval --policy.path=<pretrained_model> --env.type=plato_block2d --env.task=all --eval.n_episodes=100

`--env.task` is one primitive (e.g. `push_left`) or `all`, which builds one vector env per primitive. Each
primitive is its own task group (suite) named after it, so `eval_info.json` reports `per_group[<primitive>]`
next to `overall`. Observations reach the policy as `observation.state` (agent_pos), `observation.environment_state`
and `observation.goal`.
"""

from __future__ import annotations

import importlib
from functools import partial
from dataclasses import dataclass, field

import gymnasium as gym
from lerobot.configs import FeatureType, PolicyFeature
from lerobot.envs.configs import EnvConfig
from lerobot.envs.utils import _LazyAsyncVectorEnv, freeze_after_episode_end

from eval_envs import PLAY_ENVS
from eval_envs.goal_eval import EXTRA_STEPS, GoalConditionedEnv

ALL_TASKS = "all"


def play_env_class(env_name: str) -> type:
    module, cls = PLAY_ENVS[env_name][1].split(":")
    return getattr(importlib.import_module(module), cls)


@dataclass
class PlatoEnvConfig(EnvConfig):
    """Goal-conditioned evaluation of one play world (subclasses set `env_name`).

    Args:
        task: the evaluated primitive, or "all" for one vector env per primitive.
        fps: control rate (10 Hz in every world).
        extra_steps: steps allowed beyond the length of the scripted goal rollout (50 in the paper).
        render_mode: "rgb_array" so that lerobot-eval can write videos (the goal is drawn).
        async_envs: run the sub-envs in worker processes when lerobot-eval asks for async envs
            (`--eval.use_async_envs`, LeRobot's default). Off for Block2D, whose physics is cheaper than the
            inter-process round trip; on for the pybullet worlds. Only one primitive's workers live at a time.
    """

    env_name = "block2d"  # class attribute, not a CLI field
    task: str | None = ALL_TASKS
    fps: int = 10
    extra_steps: int = EXTRA_STEPS
    render_mode: str = "rgb_array"
    async_envs: bool = False
    features: dict[str, PolicyFeature] = field(default_factory=dict)
    features_map: dict[str, str] = field(
        default_factory=lambda: {
            "action": "action",
            "agent_pos": "observation.state",
            "environment_state": "observation.environment_state",
            "goal": "observation.goal",
        }
    )

    def __post_init__(self) -> None:
        cls = play_env_class(self.env_name)
        if self.task != ALL_TASKS and self.task not in cls.primitive_names:
            raise ValueError(
                f"--env.task={self.task!r} is not a primitive of {self.env_name}; expected one of "
                f"{list(cls.primitive_names)} or {ALL_TASKS!r}"
            )
        objects = (len(cls.environment_state_names),)
        self.features = {
            "action": PolicyFeature(type=FeatureType.ACTION, shape=(len(cls.action_names),)),
            "agent_pos": PolicyFeature(type=FeatureType.STATE, shape=(len(cls.agent_pos_names),)),
            "environment_state": PolicyFeature(type=FeatureType.ENV, shape=objects),
            "goal": PolicyFeature(type=FeatureType.ENV, shape=objects),
        }

    @property
    def tasks(self) -> list[str]:
        return list(play_env_class(self.env_name).primitive_names) if self.task == ALL_TASKS else [self.task]

    @property
    def gym_kwargs(self) -> dict:
        return {"env_name": self.env_name, "render_mode": self.render_mode, "extra_steps": self.extra_steps}

    def create_envs(self, n_envs: int, use_async_envs: bool = False) -> dict[str, dict[int, gym.vector.VectorEnv]]:
        """{primitive: {0: VectorEnv of n_envs goal-conditioned envs}}; finished sub-envs stop stepping."""
        use_async = use_async_envs and self.async_envs and n_envs > 1
        envs = {}
        for task in self.tasks:
            factory = partial(GoalConditionedEnv, task=task, **self.gym_kwargs)
            if use_async:  # LeRobot's lazy wrapper: workers are started when the primitive's turn comes
                vec = _LazyAsyncVectorEnv([factory] * n_envs)
            else:
                vec = gym.vector.SyncVectorEnv(
                    [freeze_after_episode_end(factory)] * n_envs, autoreset_mode=gym.vector.AutoresetMode.NEXT_STEP
                )
            envs[task] = {0: vec}
        return envs


@EnvConfig.register_subclass("plato_block2d")
@dataclass
class PlatoBlock2DEnvConfig(PlatoEnvConfig):
    """Block2D (pymunk): push_left, push_right, pull_left, pull_right, lift, tip, side_rotate."""

    env_name = "block2d"


@EnvConfig.register_subclass("plato_block3d_flat")
@dataclass
class PlatoBlock3DFlatEnvConfig(PlatoEnvConfig):
    """Block3D-Flat (pybullet, Franka Panda): pushes in four directions and top rotations."""

    env_name = "block3d_flat"
    async_envs: bool = True


@EnvConfig.register_subclass("plato_block3d_platforms")
@dataclass
class PlatoBlock3DPlatformsEnvConfig(PlatoEnvConfig):
    """Block3D-Platforms: pushes and lift-and-place onto the edge platforms."""

    env_name = "block3d_platforms"
    async_envs: bool = True


@EnvConfig.register_subclass("plato_mug3d_platforms")
@dataclass
class PlatoMug3DPlatformsEnvConfig(PlatoEnvConfig):
    """Mug3D-Platforms: pushes, mug rotations and lift-and-place of a mug."""

    env_name = "mug3d_platforms"
    async_envs: bool = True


@EnvConfig.register_subclass("plato_playroom3d")
@dataclass
class PlatoPlayroom3DEnvConfig(PlatoEnvConfig):
    """Playroom3D: block, drawer, cabinet door and buttons."""

    env_name = "playroom3d"
    async_envs: bool = True


__all__ = [
    "PlatoBlock2DEnvConfig",
    "PlatoBlock3DFlatEnvConfig",
    "PlatoBlock3DPlatformsEnvConfig",
    "PlatoEnvConfig",
    "PlatoMug3DPlatformsEnvConfig",
    "PlatoPlayroom3DEnvConfig",
]
