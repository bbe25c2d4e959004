"""Scripted play recording: the real CLI, parallel workers, determinism, interruptions, hub cache, summary."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import psutil
import pytest
from lerobot.datasets.lerobot_dataset import LeRobotDataset

from dataset_builders.hub import push
from dataset_builders.scripted_play import play_episode, record_scripted
from eval_envs import make_play_env
from dataset_builders.summary import summarize
from lerobot_plato.data import load_play_table
from lerobot_plato.segmentation import find_interactions, segment_index_per_frame

CLI = [sys.executable, "-m", "lerobot_plato.cli"]


def test_cli_recording_reloads_offline_with_both_columns(tmp_path):
    root = tmp_path / "play"
    result = subprocess.run([*CLI, "record-scripted", "--env", "block2d", "--episodes", "6", "--repo-id",
                             "local/cli_test", "--root", str(root), "--workers", "2", "--seed", "3"],
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-2000:]
    assert "wrote 6 episodes" in result.stdout and "interactions" in result.stdout
    ds = LeRobotDataset("local/cli_test", root=root)
    assert ds.meta.total_episodes == 6 and ds.fps == 10
    assert {"observation.contact", "segment_index", "primitive"} <= set(ds.meta.features)
    item = ds[5]
    assert item["observation.contact"].dtype.is_floating_point and item["segment_index"].dtype == __import__("torch").int64
    table = load_play_table(root)
    # the stored segment index is the shared segmentation of the stored contact
    a, b = table.episode_from[0], table.episode_to[0]
    seg = np.asarray(ds.hf_dataset["segment_index"][a:b]).reshape(-1)
    assert np.array_equal(seg, segment_index_per_frame(b - a, find_interactions(table.contact[a:b])))
    assert set(np.unique(table.primitive)) <= {"push_left", "push_right", "pull_left", "pull_right", "lift", "tip",
                                               "side_rotate"}


def test_dataset_does_not_depend_on_the_number_of_workers(tmp_path, block2d_dataset):
    two = record_scripted("block2d", 20, "local/two", tmp_path / "two", seed=0, workers=2, show_progress=False)
    a, b = load_play_table(block2d_dataset), load_play_table(two.root)
    assert np.array_equal(a.episode_to, b.episode_to)
    for key in ("state", "environment_state", "action", "contact"):
        assert np.array_equal(getattr(a, key), getattr(b, key)), key


def _wait_for_parts(root: Path, n: int, timeout: float = 120.0) -> None:
    parts = root.parent / f".{root.name}.parts"
    deadline = time.time() + timeout
    while time.time() < deadline:
        if len(list(parts.glob("part-*/data/*/*.parquet"))) >= n:
            time.sleep(2.0)
            return
        time.sleep(0.2)
    raise TimeoutError("the workers did not start writing")


def _as_in_a_terminal() -> None:
    """Ctrl-C enabled in the recorder, as in a terminal: a test runner started in the background by a
    non-interactive shell ignores SIGINT, and its children would inherit that."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@pytest.mark.parametrize("presses", [1, 2], ids=["ctrl-c", "ctrl-c-twice"])
def test_ctrl_c_keeps_every_finished_episode(tmp_path, presses):
    root = tmp_path / "play"
    proc = subprocess.Popen([*CLI, "record-scripted", "--env", "block2d", "--episodes", "100000", "--repo-id",
                             "local/ctrlc", "--root", str(root), "--workers", "2"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
                            preexec_fn=_as_in_a_terminal)
    _wait_for_parts(root, 2)
    for press in range(presses):  # what Ctrl-C in a terminal does: SIGINT to the whole process group
        if press:
            time.sleep(0.3)  # the second press lands while the workers finalize and the parent waits to merge
        os.killpg(proc.pid, signal.SIGINT)
    out, err = proc.communicate(timeout=180)
    assert proc.returncode == 1, err[-2000:]
    assert "interrupted" in err
    ds = LeRobotDataset("local/ctrlc", root=root)
    assert 0 < ds.meta.total_episodes < 100000
    assert f"wrote {ds.meta.total_episodes} episodes" in out
    assert not (tmp_path / ".play.parts").exists()


def test_a_failing_worker_keeps_every_finished_episode(tmp_path):
    root = tmp_path / "play"
    proc = subprocess.Popen([*CLI, "record-scripted", "--env", "block2d", "--episodes", "400", "--repo-id",
                             "local/crash", "--root", str(root), "--workers", "2"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    _wait_for_parts(root, 2, timeout=60)
    workers = psutil.Process(proc.pid).children(recursive=True)
    victim = [w for w in workers if "spawn_main" in " ".join(w.cmdline())][0]
    victim.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == 1 and "worker stopped by signal" in err
    ds = LeRobotDataset("local/crash", root=root)
    assert 200 < ds.meta.total_episodes < 400  # the other worker finished its 200, the stopped one kept its own
    assert len(ds) == ds.meta.total_frames


def test_push_places_the_dataset_in_the_local_hub_cache(block2d_dataset, tmp_path, monkeypatch):
    import lerobot.utils.constants as constants

    monkeypatch.setattr(constants, "HF_LEROBOT_HOME", tmp_path / "cache")
    target = push(block2d_dataset, "local/cached_play")
    assert target == (tmp_path / "cache" / "local" / "cached_play").resolve()
    ds = LeRobotDataset("local/cached_play", root=target)
    assert ds.meta.total_episodes == 20
    with pytest.raises(FileExistsError, match="--overwrite"):
        push(block2d_dataset, "local/cached_play")
    with pytest.raises(ValueError, match="owner/name"):
        push(block2d_dataset, "no_owner")


def test_cli_push_then_load_by_repo_id_only(block2d_dataset, tmp_path):
    env = {**os.environ, "HF_LEROBOT_HOME": str(tmp_path / "cache"), "HF_HUB_OFFLINE": "1"}
    result = subprocess.run([*CLI, "push", "--root", str(block2d_dataset), "--repo-id", "local/by_id"], env=env,
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr[-2000:]
    load = "from lerobot.datasets.lerobot_dataset import LeRobotDataset; print(LeRobotDataset('local/by_id').meta.total_episodes)"
    loaded = subprocess.run([sys.executable, "-c", load], env=env, capture_output=True, text=True, timeout=120)
    assert loaded.returncode == 0, loaded.stderr[-2000:]
    assert loaded.stdout.strip().endswith("20")


def test_info_summarises_the_dataset(block2d_dataset):
    summary = summarize(block2d_dataset)
    assert summary.episodes == 20 and summary.frames > 20 * 100
    assert 0.1 < summary.contact_fraction < 0.6
    assert summary.interactions >= 3 * 20 * 0.8  # 3-5 primitives per episode, almost all with contact
    assert sum(summary.primitive_runs.values()) >= 60
    text = summary.format()
    assert "interactions" in text and "side_rotate" in text or "lift" in text


def test_cli_help_for_every_command():
    from lerobot_plato.cli import COMMANDS

    for name in COMMANDS:
        result = subprocess.run([*CLI, name, "--help"], capture_output=True, text=True, timeout=120)
        assert result.returncode == 0 and "usage: lerobot-plato" in result.stdout, name


def test_a_hung_worker_is_killed_and_the_others_are_kept(tmp_path):
    """One worker stops responding (SIGSTOP), then Ctrl-C: the recorder waits `stop_timeout_s` for it, kills it,
    drops its part and still writes the other worker's episodes as a loadable dataset."""
    root = tmp_path / "play"
    script = ("import sys\nfrom dataset_builders.scripted_play import record_scripted\n"
              "r = record_scripted('block2d', 100000, 'local/hang', sys.argv[1], workers=2, show_progress=False, "
              "stop_timeout_s=3)\nprint('episodes', r.episodes)\nprint('error', r.error)\n")
    proc = subprocess.Popen([sys.executable, "-c", script, str(root)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True, preexec_fn=_as_in_a_terminal)
    _wait_for_parts(root, 2)
    workers = [w for w in psutil.Process(proc.pid).children(recursive=True) if "spawn_main" in " ".join(w.cmdline())]
    assert len(workers) == 2
    hung, alive = workers
    hung.suspend()
    os.killpg(proc.pid, signal.SIGINT)
    out, err = proc.communicate(timeout=180)
    assert proc.returncode == 0, err[-2000:]
    assert "did not finish in 3 s and was killed; its episodes are dropped" in out
    assert not hung.is_running() and not alive.is_running()
    ds = LeRobotDataset("local/hang", root=root)
    assert f"episodes {ds.meta.total_episodes}\n" in out and ds.meta.total_episodes > 0
    assert len(ds) == ds.meta.total_frames
    # only the responsive worker's part survived: the dataset starts with its first seed (0 or 50000), unmixed
    env = make_play_env("block2d")
    starts = [play_episode(env, seed).action for seed in (0, 50_000)]
    env.close()
    table = load_play_table(root)
    first = table.action[: table.episode_to[0]]
    assert sum(len(s) == len(first) and np.array_equal(s, first) for s in starts) == 1
    assert not (tmp_path / ".play.parts").exists()
