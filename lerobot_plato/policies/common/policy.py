"""The thin LeRobot policy layer shared by the three play policies.

`PlayPolicy` implements what LeRobot calls on a policy (`select_action`, `forward`, `reset`, ...) on top of a plain
`nn.Module` (`self.model`) that holds the networks and exposes

    model.loss(sample) -> (loss, logs)       training, on normalised `WindowSample` / `InteractionSample`
    model.plan(proprio, objects, goal)        a latent plan (prior mean) or None (GCBC)
    model.act(proprio, objects, goal, plan, hidden) -> (action, hidden)   one policy step

Both trainers build the same samples: the fast trainer gathers them from in-memory tensors, stock `lerobot-train`
passes LeRobot windows that each policy's `sample_from_batch` turns into samples.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass, field

import torch
from lerobot.policies.pretrained import PreTrainedPolicy
from torch import Tensor

from lerobot_plato.model_card import write_model_card
from lerobot_plato.policies.common.config import ACTION, ENV_STATE, GOAL, STATE, PlayPolicyConfig


@dataclass
class Trajectory:
    """A batch of windows of normalised frames."""

    state: Tensor  # (B, T, P) proprioception
    environment_state: Tensor  # (B, T, O) object state
    action: Tensor  # (B, T, A) action targets
    valid: Tensor  # (B, T) bool, False where the window ran past the episode end (frame repeated)


@dataclass
class WindowSample:
    """Play-LMP / Play-GCBC: a fixed window and its hindsight goal (the window's last object state)."""

    window: Trajectory
    goal: Tensor  # (B, O)
    weight: Tensor | None = None  # (B,) per-sample weight, None = uniform
    diagnostics: dict[str, float] = field(default_factory=dict)  # logged next to the loss terms


@dataclass
class InteractionSample:
    """PLATO: interaction window tau(i), pre-interaction window tau(-) and their goals."""

    interaction: Trajectory
    pre_interaction: Trajectory
    goal: Tensor  # (B, O) goal for tau(i): its last object state
    pre_interaction_goal: Tensor  # (B, O) goal for tau(-) (the same goal unless configured otherwise)
    weight: Tensor | None = None
    diagnostics: dict[str, float] = field(default_factory=dict)


def take(values: Tensor, index: Tensor) -> Tensor:
    """Frames at `index` (B, H) or (B,) from a frame table (N, D) or from per-sample windows (B, W, D)."""
    if values.dim() == 2:
        return values[index]
    rows = torch.arange(values.shape[0], device=values.device)
    return values[rows[:, None], index] if index.dim() == 2 else values[rows, index]


def trajectory(frames: dict[str, Tensor], index: Tensor, is_pad: Tensor) -> Trajectory:
    """Gather a `Trajectory` at window positions `index` (B, H) from `frames` (tables or windows, see `take`)."""
    return Trajectory(
        state=take(frames[STATE], index),
        environment_state=take(frames[ENV_STATE], index),
        action=take(frames[ACTION], index),
        valid=~is_pad,
    )


def window_sample_from_batch(batch: dict[str, Tensor]) -> WindowSample:
    """LeRobot's H-frame windows (anchor = first frame) -> a window sample with the last object state as goal."""
    window = Trajectory(
        state=batch[STATE],
        environment_state=batch[ENV_STATE],
        action=batch[ACTION],
        valid=~batch[f"{ACTION}_is_pad"],
    )
    return WindowSample(window=window, goal=batch[ENV_STATE][:, -1])


def dataset_summary(meta) -> dict:
    """Facts about the training dataset for the model card, from LeRobot's dataset metadata."""
    from dataset_builders.schema import dataset_env_name

    return {
        "env": dataset_env_name(meta.features) or "unknown",
        "repo_id": meta.repo_id,
        "episodes": meta.total_episodes,
        "frames": meta.total_frames,
        "hours": round(meta.total_frames / meta.fps / 3600.0, 2),
        "fps": meta.fps,
    }


class PlayPolicy(PreTrainedPolicy):
    """`select_action` holds the latent plan for T = `replan_horizon` steps and resets the GRU at the same moments."""

    config: PlayPolicyConfig
    config_class = PlayPolicyConfig  # overridden by each policy (LeRobot requires the attributes on every subclass)
    name = "play_policy"

    def __init__(self, config: PlayPolicyConfig, dataset_stats=None, dataset_meta=None, **kwargs):
        super().__init__(config)
        config.validate_features()
        self.config = config
        self.model = self.build_model(config)
        #: what the model card says about the training data (a plain attribute: never saved in the weights)
        self.dataset_summary: dict | None = dataset_summary(dataset_meta) if dataset_meta is not None else None
        self.reset()

    def _save_pretrained(self, save_directory, state_dict=None) -> None:
        """LeRobot's config + weights, plus a filled model card (README.md)."""
        super()._save_pretrained(save_directory, state_dict=state_dict)
        write_model_card(save_directory, self.config, self.dataset_summary)

    @abc.abstractmethod
    def build_model(self, config: PlayPolicyConfig) -> torch.nn.Module:
        """The policy's networks (a plain nn.Module with `loss`, `plan` and `act`)."""

    def get_optim_params(self):
        return self.parameters()

    def reset(self) -> None:
        """Forget the plan and the recurrent state (called by lerobot-eval at the start of every rollout)."""
        self._steps = 0
        self._plan: Tensor | None = None
        self._hidden: Tensor | None = None
        self.plans_computed = 0  # how many times the prior was queried since the last reset

    @torch.no_grad()
    def select_action(self, batch: dict[str, Tensor], **kwargs) -> Tensor:
        """One normalised action (B, A) for the current observation (B, D) and goal `observation.goal` (B, O)."""
        if GOAL not in batch:
            raise KeyError(
                f"{self.name} is goal-conditioned: the observation needs {GOAL!r} (the goal object state). "
                "Evaluate it on a plato_* env (lerobot-eval --env.type=plato_block2d), which provides it."
            )
        proprio, objects, goal = batch[STATE], batch[ENV_STATE], batch[GOAL]
        if self._steps % self.config.replan_horizon == 0:
            self._plan = self.model.plan(proprio, objects, goal)
            self._hidden = None
            self.plans_computed += 1
        action, self._hidden = self.model.act(proprio, objects, goal, self._plan, self._hidden)
        self._steps += 1
        return action

    def predict_action_chunk(self, batch: dict[str, Tensor], **kwargs) -> Tensor:
        """The next action as a chunk of one, (B, 1, A); advances the policy like `select_action`."""
        return self.select_action(batch)[:, None]

    @abc.abstractmethod
    def sample_from_batch(self, batch: dict[str, Tensor]) -> WindowSample | InteractionSample:
        """Turn a preprocessed LeRobot training batch (windows of frames) into this policy's training sample."""

    def forward(self, batch: dict[str, Tensor] | WindowSample | InteractionSample) -> tuple[Tensor, dict]:
        """Training loss, on a (preprocessed) LeRobot batch as `lerobot-train` calls it, or on a ready sample
        (what the fast trainer passes, through the same call so that Accelerate's DDP wrapper syncs gradients)."""
        if isinstance(batch, (WindowSample, InteractionSample)):
            return self.model.loss(batch)
        return self.model.loss(self.sample_from_batch(batch))
