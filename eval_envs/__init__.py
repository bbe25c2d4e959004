"""Simulated play worlds of the PLATO paper, their scripted primitives and success metrics.

Importing this package registers every world with gymnasium under the `plato/` namespace:

    gymnasium.make("plato/Block2D-v0", render_mode="rgb_array")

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


def _register() -> None:
    for gym_id, entry_point in PLAY_ENVS.values():
        if gym_id not in gym.registry:
            gym.register(id=gym_id, entry_point=entry_point, disable_env_checker=True)


_register()


def make_play_env(name: str, **kwargs) -> "PlayEnv":  # noqa: F821
    """Build the play world `name` (a key of PLAY_ENVS) unwrapped, e.g. `make_play_env("block2d")`."""
    if name not in PLAY_ENVS:
        raise ValueError(f"unknown env {name!r}; expected one of {sorted(PLAY_ENVS)}")
    return gym.make(PLAY_ENVS[name][0], **kwargs).unwrapped
