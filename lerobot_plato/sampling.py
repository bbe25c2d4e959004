"""Training windows: interaction / pre-interaction windows and goals for PLATO, fixed windows for Play-LMP/GCBC.

One implementation, used by both trainers:

* the fast trainer (`lerobot_plato.train`) samples interactions uniformly over the whole dataset
  (`InteractionSampler`, §4.2 of the reference) or fixed windows uniformly over all window starts
  (`FixedWindowSampler`), and gathers the frames from in-memory tensors;
* PLATO's `forward` under stock `lerobot-train` receives one long window around an anchor frame, finds the anchor's
  interaction with `lerobot_plato.segmentation` (`interactions_from_windows`) and draws tau(i), tau(-) and the goal
  inside it with the same `sample_interaction_windows`.

Notation (all integer frame positions, half-open periods), for one interaction with bounds
(begin, contact_start, contact_end, end) from `segmentation.find_interactions`, horizon H and soft boundary S:

    soft bounds      cs' = max(contact_start - S, begin),   ce' = min(contact_end + S, end)
    interaction      tau(i) starts uniformly in [cs', max(ce' + 1 - H, cs')], H consecutive frames
    pre-interaction  pre_end = min(max(contact_start - 1 + S, begin), ce');
                     tau(-) starts uniformly in [begin, max(pre_end + 1 - H, begin)], H consecutive frames
    goal             the last frame of tau(i)

Frames past the episode's last frame are clipped to it (the frame repeats) and flagged in the window's pad mask;
the action loss ignores them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from lerobot_plato.segmentation import (
    BEGIN,
    CONTACT_END,
    CONTACT_START,
    END,
    SegmentationConfig,
    find_interactions,
)


@dataclass
class Windows:
    """Frame positions of a batch of windows: `index` (B, H) int64 and `is_pad` (B, H) bool."""

    index: torch.Tensor
    is_pad: torch.Tensor


@dataclass
class InteractionWindows:
    """What PLATO trains on for a batch of interactions (positions in the caller's frame table)."""

    interaction: Windows  # tau(i)
    pre_interaction: Windows  # tau(-)
    goal_index: torch.Tensor  # (B,) the goal frame for tau(i) (its last frame)
    pre_interaction_goal_index: torch.Tensor  # (B,) the goal frame used for tau(-)
    interaction_id: torch.Tensor | None = None  # (B,) which interaction of the sampler (InteractionSampler only)


def _uniform_int(low: torch.Tensor, high: torch.Tensor, generator: torch.Generator | None) -> torch.Tensor:
    """Uniform integers in [low, high] (inclusive, elementwise; high >= low)."""
    u = torch.rand(low.shape, generator=generator, device=low.device)
    return low + torch.floor(u * (high - low + 1).to(u.dtype)).to(torch.int64).clamp_max(high - low)


def window_at(start: torch.Tensor, horizon: int, last_index: torch.Tensor) -> Windows:
    """H consecutive positions from `start`, clipped to `last_index` (the episode's last frame)."""
    positions = start[:, None] + torch.arange(horizon, device=start.device)[None, :]
    is_pad = positions > last_index[:, None]
    return Windows(index=torch.minimum(positions, last_index[:, None]), is_pad=is_pad)


def sample_interaction_windows(
    bounds: torch.Tensor,
    last_index: torch.Tensor,
    horizon: int,
    soft_boundary: int,
    generator: torch.Generator | None = None,
    pre_interaction_goal_from_own_window: bool = False,
) -> InteractionWindows:
    """Draw tau(i), tau(-) and the goal for each interaction (see the module docstring for the rules).

    Args:
        bounds: (B, 4) int64 (begin, contact_start, contact_end, end) in the caller's frame positions.
        last_index: (B,) int64 position of the last frame of each interaction's episode (windows are clipped to it).
        horizon: H, the length of both windows.
        soft_boundary: S (the reference uses S for both windows; `init_soft_boundary_length` defaults to it).
        generator: torch RNG.
        pre_interaction_goal_from_own_window: False (default, the paper's Algorithm 2): tau(-) is conditioned on
            the same goal as tau(i). True reproduces the authors' code (surprise S1), where the goal selector gives
            tau(-) the last frame of tau(-) itself.
    """
    begin, contact_start = bounds[:, BEGIN], bounds[:, CONTACT_START]
    contact_end, end = bounds[:, CONTACT_END], bounds[:, END]
    soft_start = torch.maximum(contact_start - soft_boundary, begin)
    soft_end = torch.minimum(contact_end + soft_boundary, end)

    interaction_start = _uniform_int(
        soft_start, torch.maximum(soft_end + 1 - horizon, soft_start), generator
    )
    interaction = window_at(interaction_start, horizon, last_index)

    pre_end = torch.minimum(torch.maximum(contact_start - 1 + soft_boundary, begin), soft_end)
    pre_start = _uniform_int(begin, torch.maximum(pre_end + 1 - horizon, begin), generator)
    pre_interaction = window_at(pre_start, horizon, last_index)

    goal_index = interaction.index[:, -1]
    pre_goal_index = pre_interaction.index[:, -1] if pre_interaction_goal_from_own_window else goal_index
    return InteractionWindows(interaction, pre_interaction, goal_index, pre_goal_index)


class InteractionSampler:
    """Uniform over all interactions of a dataset (§4.2): one batch element = one interaction.

    Args:
        contact: (N,) per-frame raw contact of the whole dataset (frames of episode e are contiguous).
        episode_from, episode_to: (E,) first frame and one-past-last frame of every episode.
        segmentation: contact-cleaning parameters.
    """

    def __init__(
        self,
        contact: np.ndarray,
        episode_from: np.ndarray,
        episode_to: np.ndarray,
        segmentation: SegmentationConfig,
        device: torch.device | str = "cpu",
    ) -> None:
        rows, last = [], []
        for start, stop in zip(np.asarray(episode_from), np.asarray(episode_to), strict=True):
            inter = find_interactions(contact[start:stop], segmentation)
            rows.append(inter + start)
            last.append(np.full(len(inter), stop - 1, dtype=np.int64))
        self.bounds = torch.as_tensor(np.concatenate(rows) if rows else np.zeros((0, 4)), dtype=torch.int64)
        self.last_index = torch.as_tensor(np.concatenate(last) if last else np.zeros(0), dtype=torch.int64)
        if len(self.bounds) == 0:
            raise ValueError(
                "the dataset has no interactions: `observation.contact` is never on (or every contact segment is "
                f"longer than max_contact_len={segmentation.max_contact_len}); PLATO needs contact to segment play"
            )
        self.bounds = self.bounds.to(device)
        self.last_index = self.last_index.to(device)

    def __len__(self) -> int:
        return len(self.bounds)

    def sample(
        self,
        batch_size: int,
        horizon: int,
        soft_boundary: int,
        generator: torch.Generator | None = None,
        pre_interaction_goal_from_own_window: bool = False,
    ) -> InteractionWindows:
        which = torch.randint(len(self.bounds), (batch_size,), generator=generator, device=self.bounds.device)
        windows = sample_interaction_windows(
            self.bounds[which],
            self.last_index[which],
            horizon,
            soft_boundary,
            generator,
            pre_interaction_goal_from_own_window,
        )
        windows.interaction_id = which
        return windows


class FixedWindowSampler:
    """Uniform over every H-frame window that lies inside one episode (Play-LMP / Play-GCBC).

    The paper samples "uniformly 1-2 second chunks from play". (The authors' code draws the episode with probability
    inversely proportional to its length, surprise S4, against its own comment; we sample windows uniformly.)
    """

    def __init__(
        self, episode_from: np.ndarray, episode_to: np.ndarray, horizon: int, device: torch.device | str = "cpu"
    ) -> None:
        starts = [np.arange(a, b - horizon + 1) for a, b in zip(episode_from, episode_to, strict=True) if b - a >= horizon]
        if not starts:
            raise ValueError(f"no episode has at least horizon={horizon} frames")
        self.starts = torch.as_tensor(np.concatenate(starts), dtype=torch.int64, device=device)
        self.horizon = horizon

    def __len__(self) -> int:
        return len(self.starts)

    def sample(self, batch_size: int, generator: torch.Generator | None = None) -> Windows:
        which = torch.randint(len(self.starts), (batch_size,), generator=generator, device=self.starts.device)
        start = self.starts[which]
        index = start[:, None] + torch.arange(self.horizon, device=start.device)[None, :]
        return Windows(index=index, is_pad=torch.zeros_like(index, dtype=torch.bool))


@dataclass
class WindowInteractions:
    """The anchor frame's interaction inside a long training window (stock `lerobot-train` path).

    bounds: (B, 4) in window positions; last_index: (B,) last valid window position; weight: (B,) importance weight
    1 / (contact_end - contact_start) for anchors inside a contact period, 0 for anchors outside any interaction;
    truncated: (B,) bool, the pre-interaction period was cut by the window start.
    """

    bounds: torch.Tensor
    last_index: torch.Tensor
    weight: torch.Tensor
    truncated: torch.Tensor


def interactions_from_windows(
    contact: torch.Tensor, is_pad: torch.Tensor, anchor: int, segmentation: SegmentationConfig
) -> WindowInteractions:
    """Find, in each window, the interaction whose contact period holds the anchor position.

    Anchors are frames drawn uniformly by LeRobot's sampler; weighting each by 1 / (its contact period's length)
    makes every interaction count equally in expectation, i.e. the same distribution as `InteractionSampler`.

    Args:
        contact: (B, W) raw contact of each window (a float observation; > 0.5 is contact).
        is_pad: (B, W) True where the window runs outside its episode.
        anchor: window position of the sampled frame.
    """
    contact_np = contact.detach().cpu().numpy()
    valid_np = ~is_pad.detach().cpu().numpy()
    batch, width = contact_np.shape
    bounds = np.zeros((batch, 4), dtype=np.int64)
    last = np.zeros(batch, dtype=np.int64)
    weight = np.zeros(batch, dtype=np.float32)
    truncated = np.zeros(batch, dtype=bool)
    for b in range(batch):
        valid = np.flatnonzero(valid_np[b])
        lo, hi = int(valid[0]), int(valid[-1]) + 1
        last[b] = hi - 1
        bounds[b] = (lo, lo, lo + 1, hi)  # placeholder for anchors without an interaction (weight 0)
        inter = find_interactions(contact_np[b, lo:hi], segmentation) + lo
        holds = (inter[:, CONTACT_START] <= anchor) & (anchor < inter[:, CONTACT_END])
        if not holds.any():
            continue
        begin, contact_start, contact_end, end = inter[np.flatnonzero(holds)[0]]
        cut_at_start, cut_at_end = lo == 0, hi == width
        if (cut_at_start and contact_start == lo) or (cut_at_end and contact_end == hi):
            continue  # the anchor's contact segment runs past the window: its length is unknown
        bounds[b] = (begin, contact_start, contact_end, end)
        weight[b] = 1.0 / (contact_end - contact_start)
        truncated[b] = cut_at_start and begin == lo
    device = contact.device
    return WindowInteractions(
        bounds=torch.as_tensor(bounds, device=device),
        last_index=torch.as_tensor(last, device=device),
        weight=torch.as_tensor(weight, device=device),
        truncated=torch.as_tensor(truncated, device=device),
    )
