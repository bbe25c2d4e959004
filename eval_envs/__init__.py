"""Simulated play worlds of the PLATO paper, their scripted primitives and success metrics.

Importing this package registers every world with gymnasium under the `plato/` namespace:

    gymnasium.make("plato/Block2D-v0", render_mode="rgb_array")            # play world (no goal)
    gymnasium.make("plato/Block2DGoal-v0", task="push_left")               # goal-conditioned evaluation env

`PLAY_ENVS` maps the short names used by the CLI (`--env block2d`) to the gym ids.
"""

import gymnasium as gym

#: CLI name -> (gym id, entry point)
PLAY_ENVS: dict[str, tuple[str, str]] = {
    "block2d": ("plato/Block2D-v0", "eval_envs.block2d.env:Block2DEnv"),
    "block3d_flat": ("plato/Block3DFlat-v0", "eval_envs.block3d.env:Block3DFlatEnv"),
    "block3d_platforms": ("plato/Block3DPlatforms-v0", "eval_envs.block3d.env:Block3DPlatformsEnv"),
    "mug3d_platforms": ("plato/Mug3DPlatforms-v0", "eval_envs.block3d.env:Mug3DPlatformsEnv"),
    "playroom3d": ("plato/Playroom3D-v0", "eval_envs.block3d.playroom:Playroom3DEnv"),
}


def goal_env_id(name: str) -> str:
    """Gym id of the goal-conditioned evaluation env of play world `name` (e.g. plato/Block2DGoal-v0)."""
    return PLAY_ENVS[name][0].replace("-v0", "Goal-v0")


def _register() -> None:
    for name, (gym_id, entry_point) in PLAY_ENVS.items():
        if gym_id not in gym.registry:
            gym.register(id=gym_id, entry_point=entry_point, disable_env_checker=True)
        if goal_env_id(name) not in gym.registry:
            gym.register(
                id=goal_env_id(name),
                entry_point="eval_envs.goal_eval:GoalConditionedEnv",
                kwargs={"env_name": name},
                disable_env_checker=True,
            )


_register()


def make_play_env(name: str, **kwargs) -> "PlayEnv":  # noqa: F821
    """Build the play world `name` (a key of PLAY_ENVS) unwrapped, e.g. `make_play_env("block2d")`."""
    if name not in PLAY_ENVS:
        raise ValueError(f"unknown env {name!r}; expected one of {sorted(PLAY_ENVS)}")
    return gym.make(PLAY_ENVS[name][0], **kwargs).unwrapped
