"""Merging play datasets (`dataset_builders.merge`, `lerobot-plato merge`): scripted + human play of Block2D."""

from types import SimpleNamespace

import numpy as np
import pytest
from lerobot.datasets.lerobot_dataset import LeRobotDataset

from dataset_builders.merge import merge_play_datasets
from dataset_builders.schema import HUMAN, DatasetError, play_features
from dataset_builders.scripted_play import play_episode
from dataset_builders.writer import PlayDatasetWriter, PlayEpisode
from eval_envs import make_play_env
from lerobot_plato.data import load_play_table


def human_episode(env, seed, length=30):
    """A short 'human' episode: the ego target steps right of the ego (as the Right key does)."""
    obs, info = env.reset(seed=seed)
    frames = {"state": [], "environment_state": [], "action": [], "contact": []}
    for _ in range(length):
        action = np.array([obs["agent_pos"][0] + 40.0, obs["agent_pos"][1], 0.0], np.float32)
        frames["state"].append(obs["agent_pos"])
        frames["environment_state"].append(obs["environment_state"])
        frames["action"].append(action)
        frames["contact"].append(info["contact"])
        obs, _, _, _, info = env.step(action)
    return PlayEpisode(**{k: np.stack(v) for k, v in frames.items()}, primitive=[HUMAN] * length)


@pytest.fixture(scope="module")
def sources(tmp_path_factory):
    """A scripted-play dataset (2 episodes) and a human-play dataset (1 episode) of Block2D."""
    base = tmp_path_factory.mktemp("merge")
    env = make_play_env("block2d")
    features = play_features(env, "block2d")
    scripted, human = base / "scripted", base / "human"
    with PlayDatasetWriter("local/scripted", scripted, features) as w:
        for seed in (0, 1):
            w.add_episode(play_episode(env, seed))
    with PlayDatasetWriter("local/human", human, features) as w:
        w.add_episode(human_episode(env, seed=5))
    env.close()
    return scripted, human


def other_schema_dataset(root, action_names=("target_x", "target_y", "target_grab"), env_name="block2d"):
    names = SimpleNamespace(
        agent_pos_names=("ego_x", "ego_y", "ego_vx", "ego_vy", "grab"),
        environment_state_names=("block_x", "block_y", "block_vx", "block_vy", "block_angle",
                                 "block_angular_velocity", "block_width", "block_height"),
        action_names=action_names,
        max_contact_len=80,
    )
    with PlayDatasetWriter("local/other", root, play_features(names, env_name)) as w:
        w.add_episode(PlayEpisode(np.zeros((4, 5)), np.zeros((4, 8)), np.zeros((4, 3)), np.zeros(4), ["x"] * 4))
    return root


def test_merge_sums_episodes_and_frames_and_reloads(sources, tmp_path):
    scripted, human = sources
    out = tmp_path / "mixed"
    result = merge_play_datasets([scripted, human], "local/mixed", out)
    a, b = load_play_table(scripted), load_play_table(human)
    assert result.episodes == 3 == a.num_episodes + b.num_episodes
    assert result.frames == a.num_frames + b.num_frames
    ds = LeRobotDataset("local/mixed", root=out)
    assert ds.meta.total_episodes == 3 and len(ds) == result.frames
    assert ds[len(ds) - 1]["episode_index"].item() == 2 and ds[len(ds) - 1]["primitive"] == HUMAN
    merged = load_play_table(out)
    np.testing.assert_array_equal(merged.action, np.concatenate([a.action, b.action]))
    np.testing.assert_array_equal(merged.contact, np.concatenate([a.contact, b.contact]))
    assert list(merged.primitive[: a.num_frames]) == list(a.primitive)
    assert set(merged.primitive[a.num_frames :]) == {HUMAN}
    assert "segment_index" in ds[0] and merged.max_contact_len == 80
    assert ds.meta.features["observation.contact"]["info"]["env"] == "block2d"


def test_mismatched_features_are_refused_naming_the_datasets_and_the_column(sources, tmp_path):
    scripted, _ = sources
    renamed = other_schema_dataset(tmp_path / "renamed", action_names=("vx", "vy", "grab"))
    with pytest.raises(DatasetError, match=rf"cannot merge {scripted} and {renamed}: column 'action' differs \(names"):
        merge_play_datasets([scripted, renamed], "local/mixed", tmp_path / "out")
    other_env = other_schema_dataset(tmp_path / "other_env", env_name="block3d_flat")
    with pytest.raises(DatasetError, match=r"recorded in different envs \('block2d' vs 'block3d_flat'"):
        merge_play_datasets([scripted, other_env], "local/mixed", tmp_path / "out")
    assert not (tmp_path / "out").exists()


def test_missing_sources_and_existing_output_are_refused(sources, tmp_path):
    scripted, human = sources
    with pytest.raises(FileNotFoundError, match="not a LeRobotDataset"):
        merge_play_datasets([scripted, tmp_path / "nope"], "local/mixed", tmp_path / "out")
    with pytest.raises(FileExistsError, match="already exists"):
        merge_play_datasets([scripted, human], "local/mixed", human)


def test_cli_merge(sources, tmp_path, capsys):
    from lerobot_plato.cli import main

    scripted, human = sources
    out = tmp_path / "mixed"
    assert main(["merge", "--roots", str(scripted), str(human), "--repo-id", "local/mixed", "--root", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "merged 2 datasets: 3 episodes" in printed and "human" in printed
    renamed = other_schema_dataset(tmp_path / "renamed", action_names=("vx", "vy", "grab"))
    args = ["merge", "--roots", str(scripted), str(renamed), "--repo-id", "x/y", "--root", str(tmp_path / "o")]
    assert main(args) == 2
    assert "column 'action' differs" in capsys.readouterr().err
