"""Interaction segmentation: raw contact signal -> interactions with (begin, contact start, contact end, end) bounds.

The one implementation used by everything (dataset export, the fast trainer, PLATO's `forward` under stock
`lerobot-train`, the dataset summary), following §4.1 of the reference description of the authors' code:

1. `dilate_contact`: m_t = max(c_{t-3}, ..., c_{t+2}). A contact at step s therefore marks [s-2, s+3], and gaps of up
   to 5 non-contact steps between two contacts are closed. (The reference's prose says "3 before and 2 after"; the
   window t-3..t+2 it specifies gives 2 before and 3 after, and that window is what we implement.)
2. `contact_segments`: maximal runs of m = 1 as half-open [start, end); a run reaching the last step ends at the length.
3. `find_interactions`: segments with min_contact_len <= length <= max_contact_len are kept; interaction k gets
   `begin` = end of the previous segment (0 for the first), `end` = start of the next segment (the length for the
   last), both taken from the *unfiltered* list. So, per interaction,

        pre-interaction = [begin, contact_start)   interaction = [contact_start, contact_end)
        post-interaction = [contact_end, end)

4. `segment_index_per_frame`: the interaction k whose pre-interaction or interaction period holds frame t, else -1.

Arrays are numpy; everything is vectorised per episode.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: columns of the (K, 4) interaction arrays
BEGIN, CONTACT_START, CONTACT_END, END = 0, 1, 2, 3

DILATE_BEFORE = 3
DILATE_AFTER = 2


@dataclass(frozen=True)
class SegmentationConfig:
    """Parameters of the contact cleaning.

    Attributes:
        max_contact_len: longest (dilated) contact segment kept as an interaction; 80 in 2D, 100 in 3D.
        min_contact_len: shortest kept segment (1 in the reference).
        dilate_before: how many past steps the dilation window looks at (m_t uses c_{t-dilate_before}).
        dilate_after: how many future steps it looks at (m_t uses c_{t+dilate_after}).
    """

    max_contact_len: int = 80
    min_contact_len: int = 1
    dilate_before: int = DILATE_BEFORE
    dilate_after: int = DILATE_AFTER

    def __post_init__(self) -> None:
        if not 1 <= self.min_contact_len <= self.max_contact_len:
            raise ValueError(
                f"segmentation needs 1 <= min_contact_len <= max_contact_len, got "
                f"min_contact_len={self.min_contact_len}, max_contact_len={self.max_contact_len}"
            )
        if self.dilate_before < 0 or self.dilate_after < 0:
            raise ValueError(
                f"dilation widths must be >= 0, got dilate_before={self.dilate_before}, "
                f"dilate_after={self.dilate_after}"
            )


def _as_contact(contact: np.ndarray) -> np.ndarray:
    c = np.asarray(contact)
    if c.ndim == 2 and c.shape[1] == 1:
        c = c[:, 0]
    if c.ndim != 1:
        raise ValueError(f"contact must be a 1-D per-frame signal, got shape {c.shape}")
    return c > 0.5 if c.dtype.kind == "f" else c.astype(bool)


def dilate_contact(
    contact: np.ndarray, before: int = DILATE_BEFORE, after: int = DILATE_AFTER
) -> np.ndarray:
    """m_t = max(c_{t-before}, ..., c_{t+after}), with the window cut at the episode edges."""
    c = _as_contact(contact)
    n = len(c)
    if n == 0:
        return c.copy()
    # prefix sums of contact counts; window [t-before, t+after] clipped to [0, n-1]
    csum = np.concatenate([[0], np.cumsum(c, dtype=np.int64)])
    t = np.arange(n)
    lo = np.clip(t - before, 0, n)
    hi = np.clip(t + after + 1, 0, n)
    return (csum[hi] - csum[lo]) > 0


def contact_segments(mask: np.ndarray) -> np.ndarray:
    """Maximal runs of True as a (S, 2) int64 array of half-open [start, end)."""
    m = np.asarray(mask, dtype=bool)
    if m.size == 0:
        return np.zeros((0, 2), dtype=np.int64)
    edges = np.diff(np.concatenate([[False], m, [False]]).astype(np.int8))
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1)
    return np.stack([starts, ends], axis=1).astype(np.int64)


def find_interactions(contact: np.ndarray, config: SegmentationConfig | None = None) -> np.ndarray:
    """Interactions of one episode as a (K, 4) int64 array of (begin, contact_start, contact_end, end).

    `contact` is the raw per-frame contact signal (bool, or float where > 0.5 means contact).
    """
    cfg = config or SegmentationConfig()
    c = _as_contact(contact)
    segments = contact_segments(dilate_contact(c, cfg.dilate_before, cfg.dilate_after))
    if len(segments) == 0:
        return np.zeros((0, 4), dtype=np.int64)
    lengths = segments[:, 1] - segments[:, 0]
    prev_end = np.concatenate([[0], segments[:-1, 1]])
    next_start = np.concatenate([segments[1:, 0], [len(c)]])
    keep = (lengths >= cfg.min_contact_len) & (lengths <= cfg.max_contact_len)
    out = np.stack([prev_end, segments[:, 0], segments[:, 1], next_start], axis=1)[keep]
    return out.astype(np.int64)


def segment_index_per_frame(length: int, interactions: np.ndarray) -> np.ndarray:
    """Per frame: the interaction k with begin_k <= t < contact_end_k, else -1 (e.g. after the last one)."""
    seg = np.full(length, -1, dtype=np.int64)
    for k, (begin, _, contact_end, _) in enumerate(np.asarray(interactions)):
        seg[begin:contact_end] = k
    return seg
