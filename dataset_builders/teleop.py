"""Keyboard teleoperation: record human play into a play dataset (`lerobot-plato teleop`).

Human play for Block2D was collected with a keyboard in the paper (appendix C.4): the arrow keys move the ego and
'g' toggles the grabbing tether. This module records such play into the same LeRobotDataset schema as scripted
play (`dataset_builders.schema`), with `primitive = "human"` on every frame, so the two can be trained on alone or
merged (`dataset_builders.merge`).

Three layers, so tests can drive the recorder without a display:

* `KeyMap` (per env, looked up in `KEY_MAPS` by the env's `action_names`): which keys move which action dimension
  and which key toggles which binary one. An arrow key does not set a velocity: the action is a *target*, and
  while a key is held its dimension's target is the current state plus a fixed step (e.g. Block2D: target_x =
  ego_x + 40 with Right held, = ego_x with no key, so the ego stops). Adding an env with a new action layout is
  one more `KEY_MAPS` entry, no new code.
* `TeleopSession`: the env, the episode being recorded and the dataset. `handle_event(event)` takes pygame
  events (keys, window close), `tick()` applies one control step. Every finished episode is written at once with
  `PlayDatasetWriter.add_episode`; the writer is finalized whatever ends the session (Esc, window closed, Ctrl-C,
  an exception), and a new dataset that ends with zero episodes is removed, so nothing half-written remains.
* `TeleopWindow`: the pygame window; its loop feeds `pygame.event.get()` into the session, ticks it at the dataset
  fps with a clock, and draws `env.render()` with the status and key help.

Recording of an episode starts with the first move or toggle key after the reset (idle frames while reading the
help are not recorded); the timer shows the recorded time.
"""

from __future__ import annotations

import contextlib
import math
import os
import shutil
import signal
import threading
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
with warnings.catch_warnings():
    warnings.simplefilter("ignore", UserWarning)  # pygame 2.6 imports the deprecated pkg_resources
    import pygame  # noqa: E402

from dataset_builders.schema import HUMAN, DatasetError, dataset_env_name, play_features  # noqa: E402
from dataset_builders.writer import PlayDatasetWriter, PlayEpisode  # noqa: E402

#: Episodes of at most this many frames are not saved (as in scripted play).
MIN_EPISODE_LENGTH = 2
WAITING_HINT = "press a move key to start recording"
#: Holding Shift multiplies every move step by this factor.
BOOST_FACTOR = 2.5


# ----------------------------------------------------------------------------------------------------------------
# Key maps, one per action layout
# ----------------------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class MoveAxis:
    """A continuous action dimension moved by two keys: target = state[`state`] + step * (plus held - minus held)."""

    action: str  # name of the action dimension (env.action_names)
    state: str  # name of the agent_pos dimension the target is relative to (env.agent_pos_names)
    step: float  # target offset while a key is held, in action units
    minus: int  # pygame key code
    plus: int
    label: str
    wrap: bool = False  # an angle: wrap the target into [-pi, pi)


@dataclass(frozen=True)
class Toggle:
    """A binary action dimension (0/1) flipped by one key; `state` is the agent_pos dimension showing its effect."""

    action: str
    key: int
    label: str
    state: str | None = None


@dataclass(frozen=True)
class KeyMap:
    axes: tuple[MoveAxis, ...]
    toggles: tuple[Toggle, ...]
    note: str = ""  # one help line on the speeds

    @property
    def keys(self) -> set[int]:
        return {k for a in self.axes for k in (a.minus, a.plus)} | {t.key for t in self.toggles}


BLOCK2D_ACTIONS = ("target_x", "target_y", "target_grab")
BULLET3D_ACTIONS = (
    "target_ee_position_x",
    "target_ee_position_y",
    "target_ee_position_z",
    "target_ee_yaw",
    "gripper_command",
)

#: Key map per action layout (the env's `action_names`).
#:
#: Block2D: the env drives the ego with v = clip(Kp * (target - ego), +-150), Kp = (1.5, 5). Steps of 40 (x) and
#: 12 (y) give 60 units/s on both axes (the scripted reach speed cap), i.e. ~6 units per 10 Hz step; Shift (x2.5)
#: gives 150 units/s, the env's speed limit.
#: 3D worlds: per-axis P-step toward the target capped at the remaining error, so a 2 cm step moves the hand
#: ~2 cm per 10 Hz step (0.2 m/s; Shift 0.4 m/s, the speed limit); yaw 0.15 rad per step.
KEY_MAPS: dict[tuple[str, ...], KeyMap] = {
    BLOCK2D_ACTIONS: KeyMap(
        axes=(
            MoveAxis("target_x", "ego_x", 40.0, pygame.K_LEFT, pygame.K_RIGHT, "move left / right"),
            MoveAxis("target_y", "ego_y", 12.0, pygame.K_DOWN, pygame.K_UP, "move down / up"),
        ),
        toggles=(Toggle("target_grab", pygame.K_g, "tether", state="grab"),),
        note="60 units/s (Shift: 150)",
    ),
    BULLET3D_ACTIONS: KeyMap(
        axes=(
            MoveAxis("target_ee_position_x", "ee_position_x", 0.02, pygame.K_LEFT, pygame.K_RIGHT, "hand -x / +x"),
            MoveAxis("target_ee_position_y", "ee_position_y", 0.02, pygame.K_DOWN, pygame.K_UP, "hand -y / +y"),
            MoveAxis("target_ee_position_z", "ee_position_z", 0.02, pygame.K_s, pygame.K_w, "hand down / up"),
            MoveAxis("target_ee_yaw", "ee_orientation_yaw", 0.15, pygame.K_q, pygame.K_e, "yaw - / +", wrap=True),
        ),
        # no agent_pos dimension shown beside ON: the 'contact' line says whether the fingers touch the object
        toggles=(Toggle("gripper_command", pygame.K_g, "gripper"),),
        note="0.2 m/s, 1.5 rad/s (Shift: x2.5)",
    ),
}

SAVE_KEYS = (pygame.K_RETURN, pygame.K_KP_ENTER, pygame.K_s)
DISCARD_KEYS = (pygame.K_BACKSPACE, pygame.K_d)
QUIT_KEYS = (pygame.K_ESCAPE,)
BOOST_KEYS = (pygame.K_LSHIFT, pygame.K_RSHIFT)

_KEY_LABELS = {
    pygame.K_LEFT: "Left",
    pygame.K_RIGHT: "Right",
    pygame.K_UP: "Up",
    pygame.K_DOWN: "Down",
    pygame.K_RETURN: "Enter",
    pygame.K_KP_ENTER: "KP-Enter",
    pygame.K_BACKSPACE: "Backspace",
    pygame.K_ESCAPE: "Esc",
    pygame.K_LSHIFT: "Shift",
    pygame.K_RSHIFT: "Shift",
}


def key_label(key: int) -> str:
    return _KEY_LABELS.get(key) or (chr(key) if 32 < key < 127 else f"key {key}")


def key_map_for(env: Any) -> KeyMap:
    """The key map of `env`'s action layout (`KEY_MAPS[tuple(env.action_names)]`)."""
    layout = tuple(env.action_names)
    if layout not in KEY_MAPS:
        known = "\n  ".join(str(k) for k in KEY_MAPS)
        raise ValueError(f"no teleop key map for the action layout {layout}; known layouts:\n  {known}")
    return KEY_MAPS[layout]


class BoundKeyMap:
    """A `KeyMap` resolved against an env's names and action bounds: computes the action from the pressed keys."""

    def __init__(self, key_map: KeyMap, env: Any) -> None:
        self.key_map = key_map
        action_names, state_names = list(env.action_names), list(env.agent_pos_names)
        covered = [a.action for a in key_map.axes] + [t.action for t in key_map.toggles]
        missing = [n for n in action_names if n not in covered]
        unknown = [n for n in covered if n not in action_names]
        if missing or unknown or len(set(covered)) != len(covered):
            raise ValueError(
                f"key map does not cover the action {action_names} exactly once (missing {missing}, unknown {unknown})"
            )
        for name in [a.state for a in key_map.axes] + [t.state for t in key_map.toggles if t.state]:
            if name not in state_names:
                raise ValueError(f"key map refers to the state {name!r}, not in agent_pos {state_names}")
        self.action_dim = len(action_names)
        self.axis_index = [(action_names.index(a.action), state_names.index(a.state)) for a in key_map.axes]
        self.toggle_index = [action_names.index(t.action) for t in key_map.toggles]
        self.toggle_state_index = [state_names.index(t.state) if t.state else None for t in key_map.toggles]
        space = getattr(env, "action_space", None)
        self.low = None if space is None else np.asarray(space.low, dtype=np.float32)
        self.high = None if space is None else np.asarray(space.high, dtype=np.float32)
        self.axis_keys = {k for a in key_map.axes for k in (a.minus, a.plus)}
        self.toggle_keys = {t.key: i for i, t in enumerate(key_map.toggles)}
        # session keys: the env's own keys win (e.g. 's' moves down in 3D, so only Enter saves there)
        self.save_keys = tuple(k for k in SAVE_KEYS if k not in key_map.keys)
        self.discard_keys = tuple(k for k in DISCARD_KEYS if k not in key_map.keys)
        self.quit_keys = tuple(k for k in QUIT_KEYS if k not in key_map.keys)

    def action(self, agent_pos: np.ndarray, active_keys: set[int], toggles: np.ndarray) -> np.ndarray:
        """The env action for the keys in `active_keys` (held or tapped since the last step) and toggle values."""
        action = np.zeros(self.action_dim, dtype=np.float64)
        scale = BOOST_FACTOR if active_keys.intersection(BOOST_KEYS) else 1.0
        for axis, (ai, si) in zip(self.key_map.axes, self.axis_index, strict=True):
            direction = float(axis.plus in active_keys) - float(axis.minus in active_keys)
            value = float(agent_pos[si]) + direction * axis.step * scale
            if axis.wrap:
                value = (value + math.pi) % (2.0 * math.pi) - math.pi
            action[ai] = value
        for ai, value in zip(self.toggle_index, toggles, strict=True):
            action[ai] = value
        if self.low is not None:
            action = np.clip(action, self.low, self.high)
        return action.astype(np.float32)

    def help_lines(self) -> list[tuple[str, str]]:
        lines = [(f"{key_label(a.minus)} / {key_label(a.plus)}", a.label) for a in self.key_map.axes]
        lines += [(key_label(t.key), f"{t.label} on / off") for t in self.key_map.toggles]
        lines.append(("Shift (hold)", f"x{BOOST_FACTOR:g} faster"))
        shown = [k for k in self.save_keys if k != pygame.K_KP_ENTER]  # keypad Enter works too
        lines.append((" / ".join(key_label(k) for k in shown), "save episode, start next"))
        lines.append((" / ".join(key_label(k) for k in self.discard_keys), "discard episode, restart"))
        lines.append((" / ".join(key_label(k) for k in self.quit_keys), "quit: saved episodes are kept,"))
        lines.append(("", "the one in progress is discarded"))
        return lines


# ----------------------------------------------------------------------------------------------------------------
# The recording session
# ----------------------------------------------------------------------------------------------------------------
def feature_differences(expected: dict[str, dict], actual: dict[str, dict]) -> list[str]:
    """Columns of `expected` that `actual` lacks or declares differently."""
    return [key for key, spec in expected.items() if _normalise(actual.get(key)) != _normalise(spec)]


def _normalise(spec: dict | None) -> dict | None:
    if spec is None:
        return None
    return {k: (list(v) if isinstance(v, tuple) else v) for k, v in spec.items()}


def check_target(
    root: Path | str, repo_id: str, features: dict[str, dict], fps: int, resume: bool, env_name: str
) -> int:
    """Refuse a bad --root / --resume combination before any window opens; returns the episodes already there."""
    root = Path(root)
    if not resume:
        if root.exists():
            raise FileExistsError(
                f"{root} already exists; pass --resume to append to that dataset, or choose a new --root"
            )
        return 0
    if not (root / "meta" / "info.json").exists():
        raise FileNotFoundError(
            f"--resume: there is no dataset at {root} (meta/info.json is missing); drop --resume to create one"
        )
    from lerobot.datasets.lerobot_dataset import LeRobotDatasetMetadata

    meta = LeRobotDatasetMetadata(repo_id, root=root)
    recorded_env = dataset_env_name(meta.features)
    if recorded_env is not None and recorded_env != env_name:
        raise DatasetError(f"--resume: {root} was recorded in env {recorded_env!r}, not --env {env_name!r}")
    diffs = feature_differences(features, meta.features)
    if diffs:
        raise DatasetError(
            f"--resume: {root} does not have the play schema of --env {env_name}: column {diffs[0]!r} differs "
            f"({meta.features.get(diffs[0])} vs {features[diffs[0]]})"
        )
    if int(meta.fps) != int(fps):
        raise DatasetError(f"--resume: {root} was recorded at {meta.fps} fps, not {fps}")
    return int(meta.total_episodes)


@dataclass
class _Episode:
    state: list[np.ndarray] = field(default_factory=list)
    environment_state: list[np.ndarray] = field(default_factory=list)
    action: list[np.ndarray] = field(default_factory=list)
    contact: list[bool] = field(default_factory=list)

    def __len__(self) -> int:
        return len(self.action)

    def to_play_episode(self) -> PlayEpisode:
        return PlayEpisode(
            state=np.stack(self.state).astype(np.float32),
            environment_state=np.stack(self.environment_state).astype(np.float32),
            action=np.stack(self.action).astype(np.float32),
            contact=np.asarray(self.contact, dtype=bool),
            primitive=[HUMAN] * len(self),
        )


class TeleopSession:
    """Keyboard teleoperation of one play env into a play dataset at `root` (new, or appended to with `resume`).

    Feed it pygame events with `handle_event` and call `tick()` once per control step (at `fps`). Use it as a
    context manager (or call `close()`): the dataset is finalized on any exit, finished episodes are never lost,
    and a new dataset with no episode is removed.

    Args:
        env: the play env (a `PlayEnv`; `render_mode="rgb_array"` only if a window draws it).
        env_name: its name in `eval_envs.PLAY_ENVS` (recorded in the dataset's metadata).
        repo_id, root: the dataset.
        resume: append to the existing dataset at `root` (which must have this env's play schema).
        fps: dataset fps = control rate; must be the env's (its physics advances 1/env.fps s per step).
        max_episode_seconds: an episode is saved automatically once it holds this much recorded time.
        seed: seed of the first reset (the following resets continue the env's RNG); None: random.
        key_map: override the env's entry of `KEY_MAPS`.
    """

    def __init__(
        self,
        env: Any,
        env_name: str,
        repo_id: str,
        root: Path | str,
        *,
        resume: bool = False,
        fps: int | None = None,
        max_episode_seconds: float | None = None,
        seed: int | None = None,
        key_map: KeyMap | None = None,
    ) -> None:
        self.env, self.env_name, self.repo_id, self.root, self.resume = env, env_name, repo_id, Path(root), resume
        self.fps = int(fps or env.fps)
        if self.fps != int(env.fps):
            raise ValueError(
                f"--fps {self.fps}: {env_name} advances its physics 1/{env.fps} s per action, so its datasets are "
                f"recorded at {env.fps} fps (scripted play too; merging needs equal fps)"
            )
        if max_episode_seconds is not None and max_episode_seconds <= 0:
            raise ValueError(f"--max-episode-seconds must be > 0, got {max_episode_seconds}")
        self.max_episode_frames = None if max_episode_seconds is None else max(1, round(max_episode_seconds * self.fps))
        self.keys = BoundKeyMap(key_map or key_map_for(env), env)
        self.features = play_features(env, env_name)
        self.episodes_before = check_target(self.root, repo_id, self.features, self.fps, resume, env_name)
        # Import LeRobot (and torch) now: done lazily at the first save it would freeze the window for seconds.
        import lerobot.datasets.lerobot_dataset  # noqa: F401

        self._stack = contextlib.ExitStack()
        self._writer: PlayDatasetWriter | None = None
        self._closed = False
        self.saved_episodes = 0
        self.saved_frames = 0
        self.discarded_episodes = 0
        self.quit_requested = False
        self.message = WAITING_HINT
        self._held: set[int] = set()
        self._tapped: set[int] = set()
        self.last_action: np.ndarray | None = None
        self._new_episode(seed)

    # -- state -----------------------------------------------------------------------------------------------------
    @property
    def frames(self) -> int:
        """Frames recorded in the episode in progress."""
        return len(self._episode)

    @property
    def elapsed_seconds(self) -> float:
        return self.frames / self.fps

    @property
    def dataset_episodes(self) -> int:
        return self.episodes_before + self.saved_episodes

    @property
    def observation(self) -> dict[str, np.ndarray]:
        return self._obs

    @property
    def contact(self) -> bool:
        return bool(self._info.get("contact", False))

    def current_action(self) -> np.ndarray:
        """The action the next `tick()` applies (from the keys held now or tapped since the last tick)."""
        return self.keys.action(self._obs["agent_pos"], self._held | self._tapped, self.toggles)

    # -- input -----------------------------------------------------------------------------------------------------
    def handle_event(self, event: Any) -> None:
        """Apply one pygame event (KEYDOWN / KEYUP / QUIT / focus lost; others are ignored)."""
        if event.type == pygame.QUIT:
            self.request_quit()
            return
        if event.type == getattr(pygame, "WINDOWFOCUSLOST", None):
            self._held.clear()  # the key-ups will go to another window
            return
        if event.type == pygame.KEYUP:
            self._held.discard(event.key)
            return
        if event.type != pygame.KEYDOWN or self.quit_requested:
            return
        key = event.key
        if key in self.keys.axis_keys:
            self._held.add(key)
            self._tapped.add(key)
            self._start_recording()
        elif key in self.keys.toggle_keys:
            i = self.keys.toggle_keys[key]
            self.toggles[i] = 1.0 - self.toggles[i]
            self._start_recording()
        elif key in BOOST_KEYS:
            self._held.add(key)
        elif key in self.keys.save_keys:
            self.save_episode()
        elif key in self.keys.discard_keys:
            self.discard_episode()
        elif key in self.keys.quit_keys:
            self.request_quit()

    def _start_recording(self) -> None:
        if not self.recording:
            self.recording = True
            if self.message == WAITING_HINT:
                self.message = ""

    # -- control step ----------------------------------------------------------------------------------------------
    def tick(self) -> np.ndarray | None:
        """One control step: record the current frame and step the env. Returns the action (None when idle)."""
        if self.quit_requested or self._closed:
            return None
        if not self.recording:
            if not self._held & self.keys.axis_keys:
                return None
            self._start_recording()
        action = self.current_action()
        self._episode.state.append(np.asarray(self._obs["agent_pos"], dtype=np.float32).copy())
        self._episode.environment_state.append(np.asarray(self._obs["environment_state"], dtype=np.float32).copy())
        self._episode.action.append(action)
        self._episode.contact.append(self.contact)
        self._obs, _, terminated, truncated, self._info = self.env.step(action)
        self._tapped.clear()
        self.last_action = action
        if terminated or truncated:
            self.save_episode(reason="env episode ended")
        elif self.max_episode_frames is not None and self.frames >= self.max_episode_frames:
            self.save_episode(reason="time limit")
        return action

    # -- episode control -------------------------------------------------------------------------------------------
    def save_episode(self, reason: str | None = None) -> bool:
        """Write the episode in progress to the dataset and start a new one; False if it was too short to keep."""
        length = self.frames
        if length == 0:
            self.message = "nothing recorded yet"
            return False
        if length <= MIN_EPISODE_LENGTH:
            self._new_episode()
            self.message = f"episode of {length} frames is too short; not saved"
            return False
        writer = self._ensure_writer()
        writer.add_episode(self._episode.to_play_episode())
        self.saved_episodes += 1
        self.saved_frames += length
        self._new_episode()
        self.message = f"saved episode {self.dataset_episodes - 1} ({length} frames)" + (
            f" [{reason}]" if reason else ""
        )
        return True

    def discard_episode(self) -> None:
        """Drop the episode in progress and reset the env."""
        length = self.frames
        if length:
            self.discarded_episodes += 1
        self._new_episode()
        self.message = f"discarded {length} frames" if length else "reset"

    def request_quit(self) -> None:
        """Stop: the saved episodes stay, the episode in progress is discarded."""
        if self.frames:
            self.discarded_episodes += 1
            self.message = f"quit: discarded the episode in progress ({self.frames} frames)"
        self.quit_requested = True

    def _new_episode(self, seed: int | None = None) -> None:
        self._obs, self._info = self.env.reset(seed=seed)
        self._episode = _Episode()
        self.toggles = np.zeros(len(self.keys.key_map.toggles), dtype=np.float32)
        self._tapped.clear()
        self.recording = False

    def _ensure_writer(self) -> PlayDatasetWriter:
        if self._writer is None:
            self._writer = self._stack.enter_context(
                PlayDatasetWriter(self.repo_id, self.root, self.features, fps=self.fps, resume=self.resume)
            )
        return self._writer

    # -- lifetime --------------------------------------------------------------------------------------------------
    def close(self) -> None:
        """Finalize the dataset (idempotent); remove a new dataset that holds no episode."""
        if self._closed:
            return
        self._closed = True
        created = self._writer is not None and not self.resume
        try:
            self._stack.close()
        finally:
            if created and self._writer.num_episodes == 0:
                shutil.rmtree(self.root, ignore_errors=True)

    def __enter__(self) -> TeleopSession:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    # -- display text ----------------------------------------------------------------------------------------------
    def status_lines(self) -> list[str]:
        t = self.elapsed_seconds
        clock = f"{int(t // 60):02d}:{t % 60:04.1f}"
        if self.max_episode_frames is not None:
            limit = self.max_episode_frames / self.fps
            clock += f" / {int(limit // 60):02d}:{limit % 60:04.1f}"
        lines = [
            ("REC  " if self.recording else "WAIT ") + clock,
            f"frames    {self.frames}",
        ]
        agent_pos = self._obs["agent_pos"]
        for toggle, value, si in zip(
            self.keys.key_map.toggles, self.toggles, self.keys.toggle_state_index, strict=True
        ):
            if value < 0.5:
                text = "off"
            elif si is None:
                text = "ON"
            else:
                text = "ON (attached)" if agent_pos[si] > 0.5 else "ON (not attached)"
            lines.append(f"{toggle.label:<9} {text}")
        lines.append(f"contact   {'yes' if self.contact else 'no'}")
        lines.append(f"saved     {self.saved_episodes} episodes this session")
        lines.append(f"dataset   {self.dataset_episodes} episodes")
        return lines


# ----------------------------------------------------------------------------------------------------------------
# The window
# ----------------------------------------------------------------------------------------------------------------
PANEL_WIDTH = 400
MIN_HEIGHT = 400
PANEL_BACKGROUND = (32, 34, 40)
TEXT_COLOR = (230, 230, 230)
DIM_COLOR = (150, 155, 165)
REC_COLOR = (235, 80, 70)
WAIT_COLOR = (240, 190, 60)


class TeleopWindow:
    """The pygame window of a `TeleopSession`: the rendered scene on the left, status and key help on the right."""

    def __init__(self, session: TeleopSession, title: str | None = None) -> None:
        self.session = session
        pygame.display.init()
        pygame.font.init()
        self.font = pygame.font.Font(None, 24)
        self.small = pygame.font.Font(None, 20)
        frame = self._frame()
        # a small render (the 3D worlds' 256 px camera) is scaled up to the window's height
        scale = max(1.0, MIN_HEIGHT / frame.shape[0])
        self.scene_size = (round(frame.shape[1] * scale), round(frame.shape[0] * scale))
        size = (self.scene_size[0] + PANEL_WIDTH, max(self.scene_size[1], MIN_HEIGHT))
        self.screen = pygame.display.set_mode(size)
        pygame.display.set_caption(title or f"lerobot-plato teleop: {session.env_name} -> {session.root}")
        self.clock = pygame.time.Clock()
        self._last_frame = frame

    def _frame(self) -> np.ndarray:
        frame = self.session.env.render()
        if frame is None:
            raise RuntimeError("the env renders nothing: build it with render_mode='rgb_array'")
        return np.ascontiguousarray(frame[..., :3], dtype=np.uint8)

    def draw(self) -> None:
        self.screen.fill(PANEL_BACKGROUND)
        frame = self._frame()
        height, width = frame.shape[:2]
        scene = pygame.image.frombuffer(frame.tobytes(), (width, height), "RGB")
        if (width, height) != self.scene_size:
            scene = pygame.transform.smoothscale(scene, self.scene_size)
        self.screen.blit(scene, (0, 0))
        x, y = self.scene_size[0] + 16, 12
        lines = self.session.status_lines()
        color = REC_COLOR if self.session.recording else WAIT_COLOR
        self.screen.blit(self.font.render(lines[0], True, color), (x, y))
        y += 26
        for line in lines[1:]:
            label, _, value = line.partition(" ")
            self.screen.blit(self.small.render(label, True, DIM_COLOR), (x, y))
            self.screen.blit(self.small.render(value.strip(), True, TEXT_COLOR), (x + 80, y))
            y += 19
        y += 4
        for line in _wrap(self.session.message, 42):
            self.screen.blit(self.small.render(line, True, WAIT_COLOR), (x, y))
            y += 19
        y += 10
        self.screen.blit(self.small.render("keys", True, DIM_COLOR), (x, y))
        y += 19
        for keys, text in self.session.keys.help_lines():
            self.screen.blit(self.small.render(keys, True, TEXT_COLOR), (x, y))
            self.screen.blit(self.small.render(text, True, DIM_COLOR), (x + 130, y))
            y += 19
        note = self.session.keys.key_map.note
        if note:
            self.screen.blit(self.small.render(f"speed: {note}", True, DIM_COLOR), (x, y + 4))

    def step(self) -> None:
        """One loop iteration: feed the pending events, tick the session, redraw."""
        for event in pygame.event.get():
            self.session.handle_event(event)
        self.session.tick()
        self.draw()
        pygame.display.flip()

    def run(self, max_ticks: int | None = None, realtime: bool = True) -> int:
        """Loop until the session quits (or `max_ticks`); `realtime` paces it at the session's fps."""
        ticks = 0
        while not self.session.quit_requested and (max_ticks is None or ticks < max_ticks):
            self.step()
            ticks += 1
            if realtime:
                self.clock.tick(self.session.fps)
        return ticks

    def save_screenshot(self, path: Path | str) -> None:
        pygame.image.save(self.screen, str(path))

    def close(self) -> None:
        pygame.display.quit()


def _wrap(text: str, width: int) -> list[str]:
    words, lines, line = text.split(), [], ""
    for word in words:
        if line and len(line) + 1 + len(word) > width:
            lines.append(line)
            line = word
        else:
            line = f"{line} {word}".strip()
    return lines + ([line] if line else [])


# ----------------------------------------------------------------------------------------------------------------
# Entry point of `lerobot-plato teleop`
# ----------------------------------------------------------------------------------------------------------------
@dataclass
class TeleopResult:
    root: Path
    episodes: int  # saved in this session
    frames: int
    dataset_episodes: int  # in the dataset now (resumed ones included)
    discarded: int
    interrupted: bool = False


@contextlib.contextmanager
def _sigterm_as_interrupt():
    """Let `kill <pid>` end the session like Ctrl-C (the dataset is finalized)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def run_teleop(
    env_name: str,
    repo_id: str,
    root: Path | str,
    resume: bool = False,
    fps: int | None = None,
    max_episode_seconds: float | None = None,
    seed: int | None = None,
) -> TeleopResult:
    """Open the teleop window on `env_name` and record until Esc / window closed / Ctrl-C."""
    from eval_envs import make_play_env

    env = make_play_env(env_name, render_mode="rgb_array")
    interrupted = False
    try:
        with TeleopSession(
            env, env_name, repo_id, root, resume=resume, fps=fps, max_episode_seconds=max_episode_seconds, seed=seed
        ) as session:
            window = TeleopWindow(session)
            try:
                with _sigterm_as_interrupt():
                    window.run()
            except KeyboardInterrupt:  # Ctrl-C / kill: the finished episodes are kept, the one in progress is not
                interrupted = True
                if session.frames:
                    session.discarded_episodes += 1
            finally:
                window.close()
    finally:
        env.close()
    return TeleopResult(
        root=Path(root),
        episodes=session.saved_episodes,
        frames=session.saved_frames,
        dataset_episodes=session.dataset_episodes,
        discarded=session.discarded_episodes,
        interrupted=interrupted,
    )
