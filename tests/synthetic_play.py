"""A small synthetic play dataset with the real schema, for policy and trainer tests that need no simulator.

Each episode has contact periods at random places; the action is a fixed linear function of the state and the
object state (so a policy can fit it), and the object state drifts only while in contact.
"""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np

from dataset_builders.schema import play_features
from dataset_builders.writer import PlayDatasetWriter, PlayEpisode

ENV = SimpleNamespace(
    agent_pos_names=("x", "y", "vx", "vy", "grab"),
    environment_state_names=("bx", "by", "bvx", "bvy", "angle", "omega", "w", "h"),
    action_names=("target_x", "target_y", "grab"),
    max_contact_len=80,
)


def synthetic_episode(rng: np.random.Generator, length: int) -> PlayEpisode:
    contact = np.zeros(length, bool)
    t = int(rng.integers(10, 30))
    while t < length - 5:
        n = int(rng.integers(5, 25))
        contact[t : t + n] = True
        t += n + int(rng.integers(15, 40))
    state = np.cumsum(rng.normal(size=(length, 5)), axis=0).astype(np.float32)
    objects = np.zeros((length, 8), np.float32)
    objects[0] = rng.normal(size=8)
    for i in range(1, length):
        objects[i] = objects[i - 1] + (0.5 * rng.normal(size=8) if contact[i] else 0.0)
    weights = np.linspace(-1, 1, 13 * 3).reshape(13, 3).astype(np.float32)
    action = np.concatenate([state, objects], axis=1) @ weights
    return PlayEpisode(state, objects, action.astype(np.float32), contact, ["synthetic"] * length)


def write_synthetic_play(root: Path, episodes: int = 12, length: int = 150, seed: int = 0) -> Path:
    rng = np.random.default_rng(seed)
    with PlayDatasetWriter("local/synthetic", root, play_features(ENV, "block2d"), fps=10) as writer:
        for _ in range(episodes):
            writer.add_episode(synthetic_episode(rng, length))
    return root
