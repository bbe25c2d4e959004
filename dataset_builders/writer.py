"""Writing whole play episodes into a LeRobotDataset v3.0, fast.

`PlayDatasetWriter` wraps `LeRobotDataset.create` / `LeRobotDataset.resume` and appends one finished episode at a time
through LeRobot's own `save_episode(episode_data=...)`, so files, statistics and metadata are exactly LeRobot's.
Two things make it several times faster than `add_frame` per frame:

* the episode buffer is built from whole numpy arrays instead of per-frame dict validation;
* for datasets without image/video features, LeRobot 0.6.1's `embed_images` (a per-row `datasets.map` that does
  nothing when there are no images, ~80% of `save_episode`'s time) is skipped while the episode is written.

The per-frame `segment_index` column is computed here from the episode's contact with the shared segmentation.
Ctrl-C or SIGTERM while an episode (or the finalization) is being written is held until the files are complete,
then delivered: an interrupted recording never leaves a half-written episode.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dataset_builders.schema import (
    ACTION,
    CONTACT,
    ENV_STATE,
    PLAY_TASK,
    PRIMITIVE,
    SEGMENT_INDEX,
    STATE,
    check_columns,
)
from lerobot_plato.segmentation import SegmentationConfig, find_interactions, segment_index_per_frame


@dataclass
class PlayEpisode:
    """One recorded episode as whole arrays (L frames)."""

    state: np.ndarray  # (L, P) float32
    environment_state: np.ndarray  # (L, O) float32
    action: np.ndarray  # (L, A) float32
    contact: np.ndarray  # (L,) bool or float
    primitive: list[str]  # (L,)

    def __len__(self) -> int:
        return len(self.action)


@contextlib.contextmanager
def _skip_image_embedding(features: dict[str, dict]) -> Iterator[None]:
    """Bypass LeRobot's no-op per-row image embedding when the dataset has no images or videos."""
    import lerobot.datasets.dataset_writer as dataset_writer

    if any(ft["dtype"] in ("image", "video") for ft in features.values()):
        yield
        return
    original = dataset_writer.embed_images
    dataset_writer.embed_images = lambda dataset: dataset
    try:
        yield
    finally:
        dataset_writer.embed_images = original


@contextlib.contextmanager
def stop_signals_deferred(deliver: bool = True) -> Iterator[list[int]]:
    """Hold SIGINT and SIGTERM inside the block; when it has completed, deliver them (once each) or, with
    `deliver=False`, only report them in the yielded list.

    Only the main thread receives signals; elsewhere this does nothing.
    """
    held: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield held
        return
    previous = {s: signal.signal(s, lambda signum, frame: held.append(signum)) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield held
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler if handler is not None else signal.SIG_DFL)
    if deliver:
        for signum in dict.fromkeys(held):
            signal.raise_signal(signum)


class PlayDatasetWriter:
    """Create (or, with `resume=True`, append to) a play dataset at `root` and write whole episodes.

    Use as a context manager: the dataset is finalized (parquet footers written, metadata flushed) on exit, also on
    an exception or Ctrl-C, so every episode written before is kept and the dataset stays loadable.
    """

    def __init__(
        self,
        repo_id: str,
        root: Path | str,
        features: dict[str, dict] | None = None,
        fps: int = 10,
        resume: bool = False,
    ) -> None:
        from lerobot.datasets.lerobot_dataset import LeRobotDataset

        self.root = Path(root)
        if resume:
            if not (self.root / "meta" / "info.json").exists():
                raise FileNotFoundError(f"--resume: no LeRobotDataset at {self.root} (meta/info.json is missing)")
            self.dataset = LeRobotDataset.resume(repo_id, root=self.root)
        else:
            if features is None:
                raise ValueError("features are required to create a new dataset")
            if self.root.exists():
                raise FileExistsError(f"{self.root} already exists; choose a new --root (or --resume to append)")
            self.dataset = LeRobotDataset.create(repo_id, fps=fps, features=features, root=self.root, use_videos=False)
        self.features = self.dataset.meta.features
        contact_info = self.features.get(CONTACT, {}).get("info") or {}
        self.segmentation = SegmentationConfig(max_contact_len=int(contact_info.get("max_contact_len", 80)))
        self._closed = False

    @property
    def num_episodes(self) -> int:
        return self.dataset.meta.total_episodes

    @property
    def num_frames(self) -> int:
        return self.dataset.meta.total_frames

    def add_episode(self, episode: PlayEpisode) -> None:
        """Validate and write one finished episode."""
        length = len(episode)
        contact = np.asarray(episode.contact, dtype=np.float32).reshape(length, 1)
        columns = {
            STATE: np.asarray(episode.state, dtype=np.float32),
            ENV_STATE: np.asarray(episode.environment_state, dtype=np.float32),
            ACTION: np.asarray(episode.action, dtype=np.float32),
            CONTACT: contact,
        }
        check_columns(columns, self.features, where=f"episode {self.num_episodes} for {self.root}")
        if len(episode.primitive) != length:
            raise ValueError(f"column {PRIMITIVE!r} has {len(episode.primitive)} frames, {ACTION!r} has {length}")
        interactions = find_interactions(contact[:, 0], self.segmentation)
        buffer = {
            "size": length,
            "task": [PLAY_TASK] * length,
            "episode_index": self.num_episodes,
            "frame_index": np.arange(length, dtype=np.int64),
            "timestamp": (np.arange(length) / self.dataset.meta.fps).astype(np.float32),
            "index": None,  # filled by save_episode
            "task_index": None,  # filled by save_episode
            **columns,
            SEGMENT_INDEX: segment_index_per_frame(length, interactions)[:, None],
            PRIMITIVE: np.asarray(episode.primitive, dtype=object),
        }
        with stop_signals_deferred(), _skip_image_embedding(self.features):
            self.dataset.save_episode(episode_data=buffer)

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            with stop_signals_deferred():
                self.dataset.finalize()

    def __enter__(self) -> PlayDatasetWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
