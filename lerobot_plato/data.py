"""Loading a whole play dataset into memory, validated (fast trainer, dataset summary, analysis).

The LeRobotDataset on disk is read once with pyarrow (all data parquet files), checked against the play schema
(`dataset_builders.schema`) and returned as contiguous numpy arrays with the episode bounds.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dataset_builders.schema import (
    ACTION,
    CONTACT,
    ENV_STATE,
    NUMERIC_COLUMNS,
    PRIMITIVE,
    STATE,
    DatasetError,
    check_columns,
)


@dataclass
class PlayTable:
    """All frames of a play dataset, in `index` order."""

    root: Path
    fps: int
    features: dict[str, dict]
    state: np.ndarray  # (N, P) float32
    environment_state: np.ndarray  # (N, O) float32
    action: np.ndarray  # (N, A) float32
    contact: np.ndarray  # (N,) float32
    primitive: np.ndarray | None  # (N,) object (str), if recorded
    episode_from: np.ndarray  # (E,) int64
    episode_to: np.ndarray  # (E,) int64

    @property
    def num_frames(self) -> int:
        return len(self.action)

    @property
    def num_episodes(self) -> int:
        return len(self.episode_from)

    @property
    def max_contact_len(self) -> int:
        return int((self.features[CONTACT].get("info") or {}).get("max_contact_len", 80))


def load_play_table(root: Path | str, repo_id: str = "local/play") -> PlayTable:
    """Read and validate the play dataset at `root` (a LeRobotDataset v3.0 directory)."""
    import pyarrow.parquet as pq
    from lerobot.datasets.lerobot_dataset import LeRobotDatasetMetadata

    root = Path(root)
    if not (root / "meta" / "info.json").exists():
        raise DatasetError(f"{root}: not a LeRobotDataset (meta/info.json is missing)")
    meta = LeRobotDatasetMetadata(repo_id, root=root)
    features = meta.features
    files = sorted((root / "data").glob("*/*.parquet"))
    if not files:
        raise DatasetError(f"{root}: no data files under data/")
    wanted = [*NUMERIC_COLUMNS, "index"] + ([PRIMITIVE] if PRIMITIVE in features else [])
    parts: dict[str, list[np.ndarray]] = {k: [] for k in wanted}
    for path in files:
        present = set(pq.read_schema(path).names)
        for key in NUMERIC_COLUMNS:
            if key in features and key not in present:
                raise DatasetError(f"{path}: missing column {key!r}")
        table = pq.read_table(path, columns=[k for k in wanted if k in present])
        file_columns = {key: _column_to_numpy(table.column(key)) for key in table.column_names}
        check_columns({k: v for k, v in file_columns.items() if k in NUMERIC_COLUMNS}, features, where=str(path))
        for key, values in file_columns.items():
            parts[key].append(values)
    order = np.argsort(np.concatenate(parts["index"]), kind="stable")
    data = {k: np.concatenate(v)[order] for k, v in parts.items() if v}
    if not np.array_equal(data["index"], np.arange(len(data["index"]))):
        raise DatasetError(f"{root}: the frames' `index` column is not 0..N-1 (missing or duplicated frames)")
    episodes = meta.episodes
    return PlayTable(
        root=root,
        fps=int(meta.fps),
        features=features,
        state=data[STATE].astype(np.float32),
        environment_state=data[ENV_STATE].astype(np.float32),
        action=data[ACTION].astype(np.float32),
        contact=data[CONTACT].reshape(-1).astype(np.float32),
        primitive=data.get(PRIMITIVE),
        episode_from=np.asarray(episodes["dataset_from_index"], dtype=np.int64),
        episode_to=np.asarray(episodes["dataset_to_index"], dtype=np.int64),
    )


def _column_to_numpy(column) -> np.ndarray:
    """A parquet column as numpy: fixed-size lists become (N, D), strings an object array, scalars (N,)."""
    import pyarrow as pa

    array = column.combine_chunks()
    if pa.types.is_fixed_size_list(array.type) or pa.types.is_list(array.type):
        return array.flatten().to_numpy(zero_copy_only=False).reshape(len(array), -1)
    if pa.types.is_string(array.type) or pa.types.is_large_string(array.type):
        return np.asarray(array.to_pylist(), dtype=object)
    return array.to_numpy(zero_copy_only=False)
