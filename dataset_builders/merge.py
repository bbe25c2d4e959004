"""Merging play datasets into a new one (`lerobot-plato merge`), e.g. scripted + human play of the same world.

The merge itself is LeRobot's `lerobot.datasets.aggregate.aggregate_datasets` (episodes in the order of the
sources, indices renumbered, statistics aggregated). Before it runs, the sources are checked here so that a
mismatch is reported in terms of the play datasets: which two datasets, which column, what differs (LeRobot's
own check prints both whole feature dicts).
"""

from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path

from dataset_builders.schema import CONTACT, DatasetError, dataset_env_name


@dataclass
class MergeResult:
    root: Path
    sources: list[Path]
    episodes: int
    frames: int


def _column_equal(a: dict | None, b: dict | None) -> bool:
    """LeRobot's aggregation rule for one column (video encoder details aside, specs must be equal)."""
    from lerobot.datasets.feature_utils import features_equal_for_merge

    if a is None or b is None:
        return a is b
    return features_equal_for_merge({"c": a}, {"c": b})


def check_mergeable(roots: list[Path], metas: list) -> None:
    """Refuse sources with different fps, robot type or features, naming the two datasets and the column."""
    first, ref = roots[0], metas[0]
    for root, meta in zip(roots[1:], metas[1:], strict=True):
        where = f"cannot merge {first} and {root}"
        if meta.fps != ref.fps:
            raise DatasetError(f"{where}: fps {ref.fps} vs {meta.fps}")
        if meta.robot_type != ref.robot_type:
            raise DatasetError(f"{where}: robot_type {ref.robot_type!r} vs {meta.robot_type!r}")
        env_a, env_b = dataset_env_name(ref.features), dataset_env_name(meta.features)
        if env_a != env_b:
            raise DatasetError(
                f"{where}: recorded in different envs ({env_a!r} vs {env_b!r}; column {CONTACT!r} differs)"
            )
        for key in list(ref.features) + [k for k in meta.features if k not in ref.features]:
            a, b = ref.features.get(key), meta.features.get(key)
            if a is None or b is None:
                has, lacks = (first, root) if b is None else (root, first)
                raise DatasetError(f"{where}: column {key!r} is in {has} but not in {lacks}")
            if not _column_equal(a, b):
                diff = {k: (a.get(k), b.get(k)) for k in sorted(set(a) | set(b)) if a.get(k) != b.get(k)}
                detail = ", ".join(f"{k}: {va!r} vs {vb!r}" for k, (va, vb) in diff.items())
                raise DatasetError(f"{where}: column {key!r} differs ({detail})")


def merge_play_datasets(roots: list[Path | str], repo_id: str, root: Path | str) -> MergeResult:
    """Merge the datasets at `roots` (same env and features), in order, into a new dataset at `root`."""
    from lerobot.datasets.aggregate import aggregate_datasets
    from lerobot.datasets.lerobot_dataset import LeRobotDatasetMetadata

    sources = [Path(r) for r in roots]
    out = Path(root)
    if not sources:
        raise ValueError("--roots: give at least one dataset to merge")
    if out.exists():
        raise FileExistsError(f"--root {out} already exists; choose a new directory for the merged dataset")
    for source in sources:
        if not (source / "meta" / "info.json").exists():
            raise FileNotFoundError(f"{source}: not a LeRobotDataset (meta/info.json is missing)")
    repo_ids = [f"{repo_id}_source{i}" for i in range(len(sources))]
    metas = [LeRobotDatasetMetadata(rid, root=src) for rid, src in zip(repo_ids, sources, strict=True)]
    for source, meta in zip(sources, metas, strict=True):
        if meta.total_episodes == 0:
            raise DatasetError(f"{source}: the dataset has no episode")
    check_mergeable(sources, metas)
    try:
        aggregate_datasets(repo_ids=repo_ids, aggr_repo_id=repo_id, roots=sources, aggr_root=out)
    except BaseException:
        shutil.rmtree(out, ignore_errors=True)  # nothing half-written
        raise
    meta = LeRobotDatasetMetadata(repo_id, root=out)
    return MergeResult(root=out, sources=sources, episodes=meta.total_episodes, frames=meta.total_frames)
