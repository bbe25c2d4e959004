"""The contract every play world of this project implements.

A play world is a plain gymnasium env (no goal, no reward) plus its scripted experts:

* observations are a Dict with `agent_pos` (robot proprioception) and `environment_state` (object state);
  LeRobot maps them to `observation.state` and `observation.environment_state`;
* `info["contact"]` says whether the robot touches an object (or holds it) in the returned state; it is the
  raw interaction signal the datasets store and PLATO's segmentation reads;
* `get_state()` / `set_state()` snapshot and restore the simulation exactly (bit for bit);
* `sample_primitive()` returns one of the world's scripted primitives (the "experts" that play chains together
  and that evaluation uses to make goals), parameterised at random from the current state;
* `success_score()` is the per-primitive success metric of the paper (best over steps >= 0.5 means success).

The goal-conditioned evaluation protocol (`eval_envs.goal_eval`) and the scripted-play builder
(`dataset_builders.scripted_play`) are written once against this contract.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np


class Primitive(abc.ABC):
    """One scripted primitive, parameterised at construction, executed step by step.

    `act(env)` returns the env action for the current state (the exact array the env consumes, hence the
    dataset's `action` label). Primitives may read privileged simulator state through the env they act in.
    `done` turns True once the primitive has finished (or timed out); `act` is not called after that.
    """

    #: Evaluation/analysis name, e.g. "push_left"; one of the env's `primitive_names`.
    name: str

    @property
    @abc.abstractmethod
    def done(self) -> bool: ...

    @abc.abstractmethod
    def act(self, env: PlayEnv) -> np.ndarray: ...


@dataclass(frozen=True)
class SuccessCriterion:
    """Per-primitive success metric: r = w * [position close] + (1 - w) * [angle close]; success = max_t r >= 0.5.

    `position_weight` 0.75 makes the position decisive, 0.25 the angle. Tolerances are in the env's units
    (pixels-like units in 2D, metres in 3D) and degrees. Envs with extra state (drawer, cabinet, buttons) define
    their own criteria through `PlayEnv.success_score`.
    """

    position_weight: float
    position_tolerance: float
    angle_tolerance_deg: float = 15.0


class PlayEnv(gym.Env, abc.ABC):
    """Base class of the play worlds (Block2D, the 3D pybullet worlds)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    #: Names of the dimensions of `agent_pos`, `environment_state` and the action, in order. The dataset
    #: builders copy them into the LeRobotDataset features.
    agent_pos_names: tuple[str, ...]
    environment_state_names: tuple[str, ...]
    action_names: tuple[str, ...]
    #: Names of the primitives `sample_primitive` can return (the evaluation tasks).
    primitive_names: tuple[str, ...]
    #: Longest contact segment (in steps, after dilation) PLATO's segmentation keeps for this world.
    max_contact_len: int
    #: Control frequency in Hz (= dataset fps).
    fps: int = 10
    #: Evaluation tasks that no reset state allows, mapped to the primitive that the goal-conditioned evaluation runs
    #: from the reset first to make their start (e.g. Playroom3D: put the block in the cabinet to take it out).
    eval_setup_primitives: ClassVar[dict[str, str]] = {}

    #: When set (by the goal-conditioned evaluation), `render()` draws this object state as the goal.
    goal_environment_state: np.ndarray | None = None

    @abc.abstractmethod
    def get_state(self) -> Any:
        """An opaque snapshot from which `set_state` restores the simulation exactly."""

    @abc.abstractmethod
    def set_state(self, state: Any) -> dict[str, np.ndarray]:
        """Restore a snapshot taken by `get_state` (bit for bit) and return the observation there."""

    @abc.abstractmethod
    def sample_primitive(
        self, rng: np.random.Generator, name: str | None = None, retreat: bool = True
    ) -> Primitive | None:
        """A primitive parameterised from the current state, or None when none (or not `name`) is allowed here.

        With `name`, only that primitive is considered. `retreat=False` gives the evaluation variant (the
        primitive stops right after its motion, without retreat), whose final state is the goal.
        """

    @abc.abstractmethod
    def success_score(self, primitive_name: str, environment_state: np.ndarray, goal: np.ndarray) -> float:
        """Per-step reward in [0, 1] of the paper's success table for `primitive_name`."""

    @property
    def task_description(self) -> str:
        """Language description LeRobot attaches to observations (unused by the policies)."""
        return f"{type(self).__name__} play"
