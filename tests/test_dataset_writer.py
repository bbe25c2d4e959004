"""The play-dataset writer and loader against real LeRobotDataset files (no env needed)."""

from types import SimpleNamespace

import numpy as np
import pytest
from lerobot.datasets.lerobot_dataset import LeRobotDataset

from dataset_builders.schema import CONTACT, SEGMENT_INDEX, DatasetError, play_features
from dataset_builders.writer import PlayDatasetWriter, PlayEpisode
from lerobot_plato.data import load_play_table

ENV = SimpleNamespace(
    agent_pos_names=("x", "y", "vx", "vy", "grab"),
    environment_state_names=tuple(f"o{i}" for i in range(8)),
    action_names=("target_x", "target_y", "grab"),
    max_contact_len=80,
)


def episode(length, contact_frames, rng, nan_at=None):
    contact = np.zeros(length, bool)
    contact[list(contact_frames)] = True
    state = rng.normal(size=(length, 5)).astype(np.float32)
    if nan_at is not None:
        state[nan_at, 1] = np.nan
    return PlayEpisode(
        state=state,
        environment_state=rng.normal(size=(length, 8)).astype(np.float32),
        action=rng.normal(size=(length, 3)).astype(np.float32),
        contact=contact,
        primitive=["push_left"] * (length // 2) + ["tip"] * (length - length // 2),
    )


def test_written_dataset_reloads_offline_with_contact_and_segment_index(tmp_path):
    rng = np.random.default_rng(0)
    root = tmp_path / "ds"
    with PlayDatasetWriter("local/test", root, play_features(ENV, "block2d")) as w:
        w.add_episode(episode(40, [10, 11], rng))
        w.add_episode(episode(30, [], rng))
    ds = LeRobotDataset("local/test", root=root)
    assert ds.meta.total_episodes == 2 and len(ds) == 70
    item = ds[11]
    assert item[CONTACT].item() == 1.0 and item[SEGMENT_INDEX].item() == 0
    assert ds[20][SEGMENT_INDEX].item() == -1  # after the only interaction [8, 15)
    assert ds[50][SEGMENT_INDEX].item() == -1  # episode without contact
    assert ds.meta.features["observation.state"]["names"] == list(ENV.agent_pos_names)
    assert ds[0]["primitive"] == "push_left"

    table = load_play_table(root)
    assert table.num_frames == 70 and table.episode_from.tolist() == [0, 40]
    assert table.state.shape == (70, 5) and table.contact[10] == 1.0
    assert table.max_contact_len == 80


def test_nan_episode_is_refused_naming_the_column(tmp_path):
    rng = np.random.default_rng(0)
    with PlayDatasetWriter("local/test", tmp_path / "ds", play_features(ENV, "block2d")) as w:
        w.add_episode(episode(20, [3], rng))
        with pytest.raises(DatasetError, match=r"'observation.state' has NaN.*frame 7"):
            w.add_episode(episode(20, [3], rng, nan_at=7))
    assert load_play_table(tmp_path / "ds").num_episodes == 1  # the good episode is kept


def test_mismatched_shape_is_refused(tmp_path):
    rng = np.random.default_rng(0)
    bad = episode(20, [], rng)
    bad.action = bad.action[:, :2]
    with PlayDatasetWriter("local/test", tmp_path / "ds", play_features(ENV, "block2d")) as w:
        with pytest.raises(DatasetError, match=r"'action' has per-frame shape \(2,\).*\(3,\)"):
            w.add_episode(bad)


def test_dataset_without_contact_is_refused_naming_the_column(tmp_path):
    features = play_features(ENV, "block2d")
    del features[CONTACT]
    root = tmp_path / "nocontact"
    ds = LeRobotDataset.create("local/nocontact", fps=10, features=features, root=root, use_videos=False)
    for _ in range(5):
        ds.add_frame(
            {
                "observation.state": np.zeros(5, np.float32),
                "observation.environment_state": np.zeros(8, np.float32),
                "action": np.zeros(3, np.float32),
                "segment_index": np.zeros(1, np.int64),
                "primitive": "x",
                "task": "play",
            }
        )
    ds.save_episode()
    ds.finalize()
    with pytest.raises(DatasetError, match=r"missing column 'observation.contact'"):
        load_play_table(root)


def test_existing_root_is_refused(tmp_path):
    (tmp_path / "ds").mkdir()
    with pytest.raises(FileExistsError, match="already exists"):
        PlayDatasetWriter("local/test", tmp_path / "ds", play_features(ENV, "block2d"))


@pytest.mark.parametrize("signum, stops_with", [("SIGINT", KeyboardInterrupt), ("SIGTERM", SystemExit)])
def test_a_stop_signal_during_a_write_lands_after_the_episode_is_complete(tmp_path, signum, stops_with):
    """Ctrl-C inside LeRobot's save_episode once left a part whose `index` column had a gap (CI, stop 7)."""
    import os
    import signal

    rng = np.random.default_rng(0)
    root = tmp_path / "ds"
    number = getattr(signal, signum)
    previous = signal.signal(signal.SIGTERM, lambda *_: (_ for _ in ()).throw(SystemExit("stopped")))
    previous_int = signal.signal(signal.SIGINT, signal.default_int_handler)  # also when the runner ignores Ctrl-C
    try:
        with pytest.raises(stops_with):
            with PlayDatasetWriter("local/test", root, play_features(ENV, "block2d")) as w:
                w.add_episode(episode(30, [5], rng))
                save_episode = w.dataset.save_episode

                def interrupted_save(**kwargs):
                    os.kill(os.getpid(), number)  # the signal arrives in the middle of the write
                    return save_episode(**kwargs)

                w.dataset.save_episode = interrupted_save
                w.add_episode(episode(25, [7], rng))
                pytest.fail("the held signal was not delivered after the write")
    finally:
        signal.signal(signal.SIGTERM, previous)
        signal.signal(signal.SIGINT, previous_int)
    table = load_play_table(root)
    assert table.episode_to.tolist() == [30, 55] and table.num_frames == 55
