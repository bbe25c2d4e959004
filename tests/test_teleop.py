"""Keyboard teleoperation (`dataset_builders.teleop`), headless: synthetic pygame key events, real Block2D, real
LeRobotDataset files. Events go through pygame's own queue (`pygame.event.post` -> `pygame.event.get()`), as in the
window loop."""

import os

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")

from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest
from lerobot.datasets.lerobot_dataset import LeRobotDataset

from dataset_builders.schema import CONTACT, HUMAN, SEGMENT_INDEX, DatasetError, play_features
from dataset_builders.teleop import (
    BULLET3D_ACTIONS,
    BoundKeyMap,
    TeleopSession,
    TeleopWindow,
    key_map_for,
    pygame,
)
from dataset_builders.writer import PlayDatasetWriter, PlayEpisode
from eval_envs import make_play_env
from lerobot_plato.data import load_play_table

K = pygame


@pytest.fixture(autouse=True)
def display():
    pygame.display.init()
    yield
    pygame.display.quit()


@pytest.fixture
def env():
    env = make_play_env("block2d")
    yield env
    env.close()


def post(*events):
    pygame.event.clear()
    for kind, key in events:
        pygame.event.post(pygame.event.Event(kind, key=key))


def down(key):
    return (pygame.KEYDOWN, key)


def up(key):
    return (pygame.KEYUP, key)


def pump(session):
    """What the window loop does with the queue."""
    for event in pygame.event.get():
        session.handle_event(event)


def run(session, ticks, *events):
    """Post `events`, then run `ticks` loop iterations (events, tick); returns the actions applied."""
    post(*events)
    actions = []
    for _ in range(ticks):
        pump(session)
        action = session.tick()
        if action is not None:
            actions.append(action)
    return actions


def drive_into_block(session, contact_frames=4, max_ticks=200):
    """A simulated user: arrow keys toward the block until it has been touched for `contact_frames` frames."""
    held: set[int] = set()
    touched = 0
    for _ in range(max_ticks):
        ex, ey = session.observation["agent_pos"][:2]
        bx, by = session.observation["environment_state"][:2]
        want = set()
        if abs(bx - ex) > 4:
            want.add(K.K_RIGHT if bx > ex else K.K_LEFT)
        if ey > by + 4:
            want.add(K.K_DOWN)
        post(*[up(k) for k in held - want], *[down(k) for k in want - held])
        held = want
        pump(session)
        session.tick()
        touched += session.contact
        if touched >= contact_frames:
            break
    assert touched >= contact_frames, "the simulated user never reached the block"
    post(*[up(k) for k in held])
    pump(session)


def new_session(env, root, **kwargs):
    kwargs.setdefault("seed", 0)
    return TeleopSession(env, "block2d", "local/human", root, **kwargs)


def test_key_map_table_binds_block2d_and_the_3d_layout_without_new_code():
    env2d = make_play_env("block2d")
    keys = BoundKeyMap(key_map_for(env2d), env2d)
    state = np.array([100.0, 200.0, 0.0, 0.0, 0.0], np.float32)
    assert keys.action(state, {K.K_RIGHT, K.K_UP}, np.array([1.0])).tolist() == [140.0, 212.0, 1.0]
    # Shift: x2.5 (100 - 100), clipped to the action space
    assert keys.action(state, {K.K_LEFT, K.K_LSHIFT}, np.array([0.0])).tolist() == [0.0, 200.0, 0.0]
    assert keys.action(state, set(), np.array([0.0])).tolist() == [100.0, 200.0, 0.0]  # no key: stop
    assert K.K_s in keys.save_keys and K.K_d in keys.discard_keys

    # a 3D world only needs its KEY_MAPS entry (bounds from its action_space)
    names = [f"ee_{i}" for i in range(15)]
    names[0:3] = ["ee_position_x", "ee_position_y", "ee_position_z"]
    names[8], names[12] = "ee_orientation_yaw", "gripper_state"
    low, high = np.array([-1, -1, 0, -np.pi, 0], np.float32), np.array([1, 1, 0.45, np.pi, 1], np.float32)
    env3d = SimpleNamespace(action_names=BULLET3D_ACTIONS, agent_pos_names=tuple(names),
                            action_space=gym.spaces.Box(low, high, dtype=np.float32))
    keys3d = BoundKeyMap(key_map_for(env3d), env3d)
    state = np.zeros(15, np.float32)
    state[:3], state[8] = (0.1, 0.2, 0.3), 3.1
    action = keys3d.action(state, {K.K_w, K.K_e, K.K_LEFT}, np.array([1.0]))
    np.testing.assert_allclose(action, [0.08, 0.2, 0.32, 3.25 - 2 * np.pi, 1.0], atol=1e-6)  # yaw wraps
    assert K.K_s not in keys3d.save_keys  # 's' moves the hand down there; Enter saves
    with pytest.raises(ValueError, match="no teleop key map for the action layout"):
        key_map_for(SimpleNamespace(action_names=("a", "b")))


def test_arrow_keys_set_targets_relative_to_the_ego_and_g_toggles_grab(env, tmp_path):
    root = tmp_path / "human"
    with new_session(env, root) as session:
        assert run(session, 3) == [] and session.frames == 0  # idle until the first key
        right = run(session, 3, down(K.K_RIGHT))
        grab_on = run(session, 2, up(K.K_RIGHT), down(K.K_g))
        grab_off = run(session, 2, down(K.K_g))
        lift = run(session, 2, up(K.K_g), down(K.K_UP))
        run(session, 1, up(K.K_UP), down(K.K_RETURN))
        assert session.saved_episodes == 1 and session.frames == 0
    ds = LeRobotDataset("local/human", root=root)
    assert ds.meta.total_episodes == 1 and len(ds) == 9
    state, action = (np.stack([ds[i][k].numpy() for i in range(9)]) for k in ("observation.state", "action"))
    np.testing.assert_array_equal(action, np.stack(right + grab_on + grab_off + lift))
    np.testing.assert_allclose(action[:3, 0], state[:3, 0] + 40.0)  # Right held: target 40 right of the ego
    assert np.all(np.diff(state[:4, 0]) > 0)  # ... and the ego moves right
    np.testing.assert_allclose(action[3:, 0], state[3:, 0])  # released: the target is the ego (it stops)
    assert action[:, 2].tolist() == [0, 0, 0, 1, 1, 0, 0, 0, 0]  # g on, g off
    np.testing.assert_allclose(action[7:, 1], state[7:, 1] + 12.0)  # Up held
    assert ds[0]["primitive"] == HUMAN and CONTACT in ds[0] and SEGMENT_INDEX in ds[0]
    assert ds.meta.features["observation.contact"]["info"]["env"] == "block2d"
    table = load_play_table(root)
    assert table.num_frames == 9 and set(table.primitive) == {HUMAN}


def test_tether_attaches_and_releases(env, tmp_path):
    with new_session(env, tmp_path / "human") as session:
        drive_into_block(session)
        assert env.is_grabbing is False
        run(session, 2, down(K.K_g))
        assert env.is_grabbing and session.observation["agent_pos"][4] == 1.0
        assert "tether ON (attached)" in [" ".join(line.split()) for line in session.status_lines()]
        run(session, 1, down(K.K_g))
        assert not env.is_grabbing and session.observation["agent_pos"][4] == 0.0
        assert session.save_episode()
    table = load_play_table(tmp_path / "human")
    assert table.contact.sum() > 0


def test_discard_drops_exactly_that_episode(env, tmp_path):
    root = tmp_path / "human"
    with new_session(env, root) as session:
        run(session, 4, down(K.K_RIGHT))
        run(session, 1, up(K.K_RIGHT), down(K.K_RETURN))
        run(session, 6, down(K.K_LEFT))
        run(session, 1, up(K.K_LEFT), down(K.K_BACKSPACE))
        assert session.frames == 0 and session.discarded_episodes == 1
        run(session, 5, down(K.K_UP))
        run(session, 1, up(K.K_UP), down(K.K_s))
    table = load_play_table(root)
    assert table.num_episodes == 2 and (table.episode_to - table.episode_from).tolist() == [4, 5]
    np.testing.assert_allclose(table.action[4:, 1], table.state[4:, 1] + 12.0)  # the kept 2nd episode is "Up"
    assert np.all(table.action[:, 0] >= table.state[:, 0])  # nothing of the discarded "Left" episode


@pytest.mark.parametrize("quit_event", [down(K.K_ESCAPE), (pygame.QUIT, 0)], ids=["escape", "window-closed"])
def test_quit_keeps_exactly_the_saved_episodes(env, tmp_path, quit_event):
    root = tmp_path / "human"
    with new_session(env, root) as session:
        run(session, 3, down(K.K_RIGHT))
        run(session, 1, up(K.K_RIGHT), down(K.K_RETURN))
        run(session, 4, down(K.K_LEFT))  # the second episode, in progress
        assert session.frames == 4
        post(quit_event)
        pump(session)
        assert session.quit_requested and session.tick() is None
    assert load_play_table(root).num_episodes == 1 and len(LeRobotDataset("local/human", root=root)) == 3


def test_quitting_without_an_episode_writes_nothing(env, tmp_path):
    root = tmp_path / "human"
    with new_session(env, root) as session:
        run(session, 2, down(K.K_RIGHT))
        run(session, 1, up(K.K_RIGHT), down(K.K_RETURN))  # 2 frames: too short, not saved
        assert session.saved_episodes == 0 and "too short" in session.message
        run(session, 1, down(K.K_ESCAPE))
    assert not root.exists()


def test_resume_appends_and_bad_roots_are_refused(env, tmp_path):
    root = tmp_path / "human"
    with new_session(env, root) as session:
        run(session, 3, down(K.K_RIGHT))
        run(session, 1, down(K.K_RETURN))
    with pytest.raises(FileExistsError, match="already exists; pass --resume"):
        new_session(env, root)
    with pytest.raises(FileNotFoundError, match="--resume: there is no dataset at .*missing"):
        new_session(env, tmp_path / "missing", resume=True)
    with new_session(env, root, resume=True, seed=1) as session:
        assert session.episodes_before == 1
        run(session, 4, down(K.K_LEFT))
        run(session, 1, down(K.K_RETURN))
        assert session.dataset_episodes == 2
    ds = LeRobotDataset("local/human", root=root)
    assert ds.meta.total_episodes == 2 and len(ds) == 7 and ds[6]["episode_index"].item() == 1

    other = tmp_path / "other"  # a play dataset of another schema
    names = SimpleNamespace(agent_pos_names=("a",) * 5, environment_state_names=("o",) * 8,
                            action_names=("x", "y", "g"), max_contact_len=80)
    with PlayDatasetWriter("local/other", other, play_features(names, "block2d")) as w:
        w.add_episode(PlayEpisode(np.zeros((3, 5)), np.zeros((3, 8)), np.zeros((3, 3)), np.zeros(3), ["x"] * 3))
    with pytest.raises(DatasetError, match="column 'observation.state' differs"):
        new_session(env, other, resume=True)


@pytest.mark.parametrize("error", [RuntimeError, KeyboardInterrupt])
def test_a_crash_mid_episode_keeps_the_finished_episodes(env, tmp_path, error):
    root = tmp_path / "human"
    real_step = env.step
    with pytest.raises(error):
        with new_session(env, root) as session:
            run(session, 5, down(K.K_RIGHT))
            run(session, 1, down(K.K_RETURN))
            calls = iter(range(100))

            def failing_step(action):
                if next(calls) == 2:
                    raise error("boom")
                return real_step(action)

            env.step = failing_step
            run(session, 10)
    ds = LeRobotDataset("local/human", root=root)
    assert ds.meta.total_episodes == 1 and len(ds) == 5
    # a crash before any saved episode leaves no directory
    env.step = real_step
    with pytest.raises(RuntimeError):
        with new_session(env, tmp_path / "empty") as session:
            run(session, 2, down(K.K_RIGHT))
            raise RuntimeError("boom")
    assert not (tmp_path / "empty").exists()


def test_window_loop_reads_posted_events_renders_and_auto_saves(tmp_path):
    env = make_play_env("block2d", render_mode="rgb_array")
    root = tmp_path / "human"
    with new_session(env, root, max_episode_seconds=0.5) as session:
        window = TeleopWindow(session)
        post(down(K.K_RIGHT))
        assert window.run(max_ticks=12, realtime=False) == 12
        assert session.saved_episodes == 2 and session.frames == 2  # saved at 5 frames, twice
        window.save_screenshot(tmp_path / "shot.png")
        post(down(K.K_ESCAPE))
        assert window.run(realtime=False) == 1 and session.quit_requested
        window.close()
    env.close()
    assert (tmp_path / "shot.png").stat().st_size > 1000
    table = load_play_table(root)
    assert (table.episode_to - table.episode_from).tolist() == [5, 5]


def test_cli_refuses_bad_roots_with_a_message(tmp_path, capsys):
    from lerobot_plato.cli import main

    (tmp_path / "exists").mkdir()
    base = ["teleop", "--env", "block2d", "--repo-id", "local/human"]
    assert main([*base, "--root", str(tmp_path / "exists")]) == 2
    assert "already exists; pass --resume" in capsys.readouterr().err
    assert main([*base, "--root", str(tmp_path / "missing"), "--resume"]) == 2
    assert "--resume: there is no dataset" in capsys.readouterr().err
    assert main([*base, "--root", str(tmp_path / "new"), "--fps", "20"]) == 2
    assert "recorded at 10 fps" in capsys.readouterr().err and not (tmp_path / "new").exists()


def test_recorded_human_play_trains_with_both_trainers(env, tmp_path):
    from lerobot_plato.train import TrainConfig, train

    root = tmp_path / "human"
    with new_session(env, root) as session:
        for _ in range(2):
            drive_into_block(session)
            run(session, 6, down(K.K_UP))  # back off: the interaction ends
            run(session, 1, up(K.K_UP), down(K.K_RETURN))
        assert session.saved_episodes == 2
    cfg = TrainConfig(policy="plato", dataset=root, output_dir=tmp_path / "run", steps=5, batch_size=8,
                      log_freq=5, save_freq=5, device="cpu")
    checkpoint = train(cfg, show_progress=False)
    assert (checkpoint / "model.safetensors").exists()
    # and with LeRobot's own lerobot-train
    import subprocess
    import sys

    stock = tmp_path / "stock"
    result = subprocess.run(
        [sys.executable, "-m", "lerobot.scripts.lerobot_train", "--policy.type=plato", "--dataset.repo_id=local/human",
         f"--dataset.root={root}", "--policy.device=cpu", "--policy.push_to_hub=false", "--steps=2",
         "--batch_size=4", "--num_workers=0", "--save_freq=2", f"--output_dir={stock}"],
        capture_output=True, text=True, timeout=300,
    )
    assert result.returncode == 0, result.stderr[-3000:]
    assert (stock / "checkpoints" / "000002" / "pretrained_model" / "model.safetensors").exists()


def test_a_3d_world_records_with_its_keys_in_the_window(tmp_path):
    """Block3D-Flat, real pybullet: arrows / w / e move the hand's target from its current pose, g closes the
    gripper, and the window loop renders the scene and saves a reloadable episode."""
    env = make_play_env("block3d_flat", render_mode="rgb_array")
    names = env.agent_pos_names
    x, z, yaw, grip = (names.index(n) for n in ("ee_position_x", "ee_position_z", "ee_orientation_yaw",
                                                  "gripper_state"))
    root = tmp_path / "human3d"
    with TeleopSession(env, "block3d_flat", "local/human3d", root, seed=0) as session:
        window = TeleopWindow(session)
        assert window.scene_size == (400, 400)  # the 256 px camera image, scaled to the window's height
        post(down(K.K_RIGHT))
        assert window.run(max_ticks=4, realtime=False) == 4
        post(up(K.K_RIGHT), down(K.K_w), down(K.K_e))
        window.run(max_ticks=4, realtime=False)
        post(up(K.K_w), up(K.K_e), down(K.K_g))
        window.run(max_ticks=6, realtime=False)
        assert "gripper   ON" in session.status_lines()
        window.save_screenshot(tmp_path / "shot.png")
        post(down(K.K_s))  # 's' moves the hand down in 3D, it does not save
        window.run(max_ticks=1, realtime=False)
        assert session.saved_episodes == 0
        post(up(K.K_s), down(K.K_RETURN))
        window.run(max_ticks=1, realtime=False)
        assert session.saved_episodes == 1
        window.close()
    env.close()
    assert (tmp_path / "shot.png").stat().st_size > 1000
    ds = LeRobotDataset("local/human3d", root=root)
    assert ds.meta.total_episodes == 1 and len(ds) == 15 and ds[0]["primitive"] == HUMAN
    state, action = (np.stack([ds[i][k].numpy() for i in range(15)]) for k in ("observation.state", "action"))
    np.testing.assert_allclose(action[:4, 0], state[:4, x] + 0.02, atol=1e-6)  # Right: target 2 cm along +x
    assert state[4, x] - state[0, x] > 0.05  # ... and the hand moved
    np.testing.assert_allclose(action[4:8, 2], state[4:8, z] + 0.02, atol=1e-6)  # w: up
    assert state[8, z] - state[4, z] > 0.05
    np.testing.assert_allclose(action[4:8, 3], state[4:8, yaw] + 0.15, atol=1e-5)  # e: yaw +
    assert action[:8, 4].tolist() == [0] * 8 and action[8:, 4].tolist() == [1] * 7  # g closes the gripper
    assert state[-1, grip] > state[8, grip] + 0.3
    np.testing.assert_allclose(action[14, 2], state[14, z] - 0.02, atol=1e-6)  # s: down
    assert ds.meta.features["observation.contact"]["info"]["env"] == "block3d_flat"
