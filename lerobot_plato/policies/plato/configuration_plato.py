"""PLATO configuration: Predicting Latent Affordances Through Object-centric play (Belkhale et al., CoRL 2022)."""

from __future__ import annotations

import logging
from dataclasses import dataclass

from lerobot.configs import PreTrainedConfig

from lerobot_plato.policies.common.config import CONTACT, LatentPlanConfig
from lerobot_plato.segmentation import SegmentationConfig


@PreTrainedConfig.register_subclass("plato")
@dataclass
class PlatoConfig(LatentPlanConfig):
    """PLATO: the Play-LMP networks, trained on interactions segmented from play by contact.

    The posterior encodes only the interaction window tau(i); the prior sees only object state (the first object
    state of tau(i) and the goal); one policy is trained on tau(i) and on the pre-interaction window tau(-), both
    conditioned on the z inferred from tau(i); the goal is the last frame of tau(i). At evaluation PLATO runs
    exactly like Play-LMP (z = prior mean from the current object state and the goal).

    Args (besides the `LatentPlanConfig` / `PlayPolicyConfig` fields; defaults Table 1, Block2D):
        soft_boundary: S, frames by which the contact period is widened on both sides when drawing tau(i), and by
            which tau(-) may reach into the contact. None means H/2, the paper's choice.
        pre_interaction_weight: alpha, weight of the pre-interaction action loss (1 in the paper).
        posterior_includes_pre_interaction: PLATO-PRE: the posterior also encodes tau(-) (tau(-) then tau(i)).
        prior_includes_proprio: PLATO-R: the prior also sees the robot state (the non object-centric ablation).
        pre_interaction_goal_from_own_window: False (the paper's Algorithm 2): tau(-) is conditioned on the goal of
            tau(i). True reproduces the authors' code (surprise S1), whose goal selector gives tau(-) its own last
            frame as goal.
        max_contact_len: longest dilated contact segment kept as an interaction (80 in 2D, 100 in 3D).
        window_lookback, window_lookahead: under stock `lerobot-train`, each sample is a window of frames
            [t - lookback, t + lookahead] around the sampled frame t, inside which `forward` finds t's interaction
            and draws tau(i), tau(-) and the goal. lookahead must cover the longest contact period plus S (None
            picks max_contact_len + S); lookback bounds how much of a pre-interaction period is visible (longer
            ones are truncated, logged as `truncated_frac`). The fast trainer (`lerobot-plato train`) samples from
            whole episodes and does not use them.
    """

    soft_boundary: int | None = None
    pre_interaction_weight: float = 1.0
    posterior_includes_pre_interaction: bool = False
    prior_includes_proprio: bool = False
    pre_interaction_goal_from_own_window: bool = False
    max_contact_len: int = 80
    window_lookback: int = 160
    window_lookahead: int | None = None

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.soft_boundary is None:
            self.soft_boundary = self.horizon // 2
        if self.soft_boundary < 0:
            raise ValueError(f"--policy.soft_boundary must be >= 0, got {self.soft_boundary}")
        if self.pre_interaction_weight < 0:
            raise ValueError(f"--policy.pre_interaction_weight must be >= 0, got {self.pre_interaction_weight}")
        _ = self.segmentation  # raises on an invalid max_contact_len
        if self.window_lookahead is None:
            self.window_lookahead = self.max_contact_len + self.soft_boundary
        needed = max(self.max_contact_len + self.soft_boundary, self.horizon - 1)
        if self.window_lookahead < needed:
            raise ValueError(
                f"--policy.window_lookahead={self.window_lookahead} is too short: the interaction window may end "
                f"max(max_contact_len + soft_boundary, horizon - 1) = {needed} frames after the sampled frame"
            )
        if self.window_lookback < self.horizon:
            raise ValueError(
                f"--policy.window_lookback={self.window_lookback} must be >= --policy.horizon={self.horizon} so that a "
                "pre-interaction window fits before the contact"
            )

    @property
    def segmentation(self) -> SegmentationConfig:
        return SegmentationConfig(max_contact_len=self.max_contact_len)

    @property
    def observation_delta_indices(self) -> list[int]:
        return list(range(-self.window_lookback, self.window_lookahead + 1))

    @property
    def action_delta_indices(self) -> list[int]:
        return self.observation_delta_indices

    def set_dataset_feature_metadata(self, features: dict[str, dict]) -> None:
        """Called by LeRobot's `make_policy` with the dataset's features: PLATO needs the contact column."""
        super().set_dataset_feature_metadata(features)
        if CONTACT not in features:
            raise ValueError(
                f"PLATO segments play into interactions from the per-frame contact column {CONTACT!r}, which this "
                f"dataset does not have (its columns: {sorted(features)}). Record play with "
                "`lerobot-plato record-scripted` or `lerobot-plato teleop`."
            )
        recorded = (features[CONTACT].get("info") or {}).get("max_contact_len")
        if recorded is not None and int(recorded) != self.max_contact_len:
            logging.warning(
                "the dataset was recorded for max_contact_len=%s but --policy.max_contact_len=%s",
                recorded,
                self.max_contact_len,
            )
