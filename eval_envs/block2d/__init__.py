"""Block2D play world of PLATO: the env, its scripted primitives and success metrics."""

from eval_envs.block2d.env import Block2DEnv

__all__ = ["Block2DEnv"]
