"""`lerobot-plato info`: what a play dataset contains (episodes, hours, contact, interactions, primitives)."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from lerobot_plato.data import load_play_table
from lerobot_plato.segmentation import SegmentationConfig, find_interactions


@dataclass
class DatasetSummary:
    root: Path
    episodes: int
    frames: int
    fps: int
    contact_fraction: float
    interactions: int
    interaction_length_mean: float  # dilated contact period, frames
    pre_interaction_length_mean: float  # frames
    primitive_runs: dict[str, int] = field(default_factory=dict)  # how many times each primitive was executed
    primitive_frames: dict[str, int] = field(default_factory=dict)

    @property
    def hours(self) -> float:
        return self.frames / self.fps / 3600.0

    def format(self) -> str:
        lines = [
            f"dataset            {self.root}",
            f"episodes           {self.episodes}",
            f"frames             {self.frames}  ({self.hours:.2f} h at {self.fps} fps, "
            f"{self.frames / max(self.episodes, 1):.1f} frames/episode)",
            f"contact fraction   {self.contact_fraction:.3f}",
            f"interactions       {self.interactions}  ({self.interactions / max(self.episodes, 1):.2f}/episode; "
            f"mean contact period {self.interaction_length_mean:.1f} frames, "
            f"mean pre-interaction {self.pre_interaction_length_mean:.1f} frames)",
        ]
        if self.primitive_runs:
            lines.append("primitives         runs    frames")
            for name in sorted(self.primitive_runs):
                lines.append(f"  {name:<16} {self.primitive_runs[name]:>6} {self.primitive_frames[name]:>9}")
        return "\n".join(lines)


def summarize(root: Path | str) -> DatasetSummary:
    table = load_play_table(root)
    segmentation = SegmentationConfig(max_contact_len=table.max_contact_len)
    contact_len, pre_len = [], []
    runs: Counter[str] = Counter()
    for a, b in zip(table.episode_from, table.episode_to, strict=True):
        inter = find_interactions(table.contact[a:b], segmentation)
        contact_len.extend(inter[:, 2] - inter[:, 1])
        pre_len.extend(inter[:, 1] - inter[:, 0])
        if table.primitive is not None:
            names = table.primitive[a:b]
            starts = np.flatnonzero(np.concatenate([[True], names[1:] != names[:-1]]))
            runs.update(names[starts].tolist())
    frames_per = Counter(table.primitive.tolist()) if table.primitive is not None else Counter()
    return DatasetSummary(
        root=Path(root),
        episodes=table.num_episodes,
        frames=table.num_frames,
        fps=table.fps,
        contact_fraction=float((table.contact > 0.5).mean()) if table.num_frames else 0.0,
        interactions=len(contact_len),
        interaction_length_mean=float(np.mean(contact_len)) if contact_len else 0.0,
        pre_interaction_length_mean=float(np.mean(pre_len)) if pre_len else 0.0,
        primitive_runs=dict(runs),
        primitive_frames=dict(frames_per),
    )
