"""The false-contact ablation of the paper's Table 3: fake contact signals outside of interactions.

`add_false_contacts` copies a play dataset and switches on the contact signal for one frame at random places
inside pre-interaction periods, far enough from real contact that the dilation does not merge it with a real
interaction. Each blip becomes one false interaction after segmentation; enough blips are added that false
interactions make up `fraction` of all interactions (PLATO-FC(4/8/12%)).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from tqdm import tqdm

from dataset_builders.writer import PlayDatasetWriter, PlayEpisode
from lerobot_plato.data import load_play_table
from lerobot_plato.segmentation import DILATE_AFTER, DILATE_BEFORE, SegmentationConfig, find_interactions

#: a fake contact keeps this many frames (beyond the dilation reach) away from any real contact
MARGIN = DILATE_BEFORE + DILATE_AFTER + 2


def _candidate_frames(contact: np.ndarray, segmentation: SegmentationConfig) -> np.ndarray:
    """Frames of an episode where a one-frame fake contact becomes an interaction of its own."""
    far = np.ones(len(contact), dtype=bool)
    for _, start, end, _ in find_interactions(contact, segmentation):
        far[max(0, start - MARGIN) : end + MARGIN] = False
    raw = np.flatnonzero(contact > 0.5)
    for t in raw:  # also stay away from dropped (too long) contact segments
        far[max(0, t - MARGIN) : t + MARGIN + 1] = False
    return np.flatnonzero(far)


def add_false_contacts(root: Path | str, out_root: Path | str, fraction: float, seed: int = 0,
                       repo_id: str = "local/false_contact") -> dict:
    """Write a copy of the dataset at `root` to `out_root` where `fraction` of the interactions are fake."""
    if not 0 <= fraction < 1:
        raise ValueError(f"false-contact fraction must be in [0, 1), got {fraction}")
    table = load_play_table(root)
    segmentation = SegmentationConfig(max_contact_len=table.max_contact_len)
    rng = np.random.default_rng(seed)
    episodes = list(zip(table.episode_from, table.episode_to, strict=True))
    real = sum(len(find_interactions(table.contact[a:b], segmentation)) for a, b in episodes)
    wanted = int(round(fraction * real / (1 - fraction)))
    contact = table.contact.copy()
    added = 0
    order = rng.permutation(len(episodes))
    # spread the blips over episodes, one pass after another, each blip keeping the margin to earlier ones
    while added < wanted:
        progress = added
        for e in order:
            if added >= wanted:
                break
            a, b = episodes[e]
            candidates = _candidate_frames(contact[a:b], segmentation)
            if len(candidates):
                contact[a + rng.choice(candidates)] = 1.0
                added += 1
        if added == progress:
            raise ValueError(f"{root}: no room left for fake contacts after {added} (wanted {wanted})")
    with PlayDatasetWriter(repo_id, out_root, table.features, fps=table.fps) as writer:
        for a, b in tqdm(episodes, desc=f"false contacts {fraction:.0%}", unit="ep"):
            writer.add_episode(
                PlayEpisode(
                    state=table.state[a:b],
                    environment_state=table.environment_state[a:b],
                    action=table.action[a:b],
                    contact=contact[a:b],
                    primitive=list(table.primitive[a:b]) if table.primitive is not None else ["unknown"] * (b - a),
                )
            )
    total = sum(len(find_interactions(contact[a:b], segmentation)) for a, b in episodes)
    return {"real_interactions": real, "false_interactions": total - real, "false_fraction": (total - real) / total}
