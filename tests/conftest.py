import os

# Everything in the suite runs offline; a stray Hub call must fail fast.
os.environ.setdefault("HF_HUB_OFFLINE", "1")
os.environ.setdefault("HF_DATASETS_OFFLINE", "1")
os.environ.setdefault("WANDB_MODE", "disabled")
os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")

import pytest


@pytest.fixture(scope="session")
def synthetic_dataset(tmp_path_factory):
    """A 12-episode synthetic play dataset (1800 frames) with the real schema."""
    from tests.synthetic_play import write_synthetic_play

    return write_synthetic_play(tmp_path_factory.mktemp("synthetic") / "play")


@pytest.fixture(scope="session")
def block2d_dataset(tmp_path_factory):
    """20 episodes of real scripted Block2D play (recorded with one worker)."""
    from dataset_builders.scripted_play import record_scripted

    root = tmp_path_factory.mktemp("block2d") / "play"
    record_scripted("block2d", 20, "local/block2d_test", root, seed=0, workers=1, show_progress=False)
    return root
