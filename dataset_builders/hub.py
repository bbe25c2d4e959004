"""`lerobot-plato push`: make a local play dataset reusable by repo id (local hub cache), or push it to the Hub."""

from __future__ import annotations

import shutil
from pathlib import Path


def local_cache_path(repo_id: str) -> Path:
    """Where `LeRobotDataset(repo_id)` (no root) looks first: `$HF_LEROBOT_HOME/<repo_id>`."""
    from lerobot.utils.constants import HF_LEROBOT_HOME

    return Path(HF_LEROBOT_HOME) / repo_id


def push(root: Path | str, repo_id: str, to_hub: bool = False, private: bool = False, overwrite: bool = False) -> Path:
    """Copy the dataset at `root` into the local hub cache under `repo_id` (and push it to the Hub if `to_hub`).

    After this, `LeRobotDataset(repo_id)` loads it offline with no `root`, and `lerobot-train
    --dataset.repo_id=<repo_id>` finds it. Returns the cache directory.
    """
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    root = Path(root).resolve()
    if "/" not in repo_id or repo_id.count("/") != 1:
        raise ValueError(f"--repo-id must look like 'owner/name', got {repo_id!r}")
    LeRobotDataset(repo_id, root=root)  # refuse anything that does not load
    target = local_cache_path(repo_id).resolve()
    if target != root:
        if target.exists():
            if not overwrite:
                raise FileExistsError(f"{target} already exists; pass --overwrite to replace it")
            shutil.rmtree(target)
        target.parent.mkdir(parents=True, exist_ok=True)
        tmp = target.parent / f".{target.name}.tmp"
        shutil.rmtree(tmp, ignore_errors=True)
        shutil.copytree(root, tmp, ignore=shutil.ignore_patterns("images"))
        tmp.rename(target)
    if to_hub:
        LeRobotDataset(repo_id, root=target).push_to_hub(private=private)
    return target
