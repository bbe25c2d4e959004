"""The shared window sampler: episode edges, soft interaction bounds, and the stock-lerobot-train window path."""

import numpy as np
import pytest
import torch

from lerobot_plato.data import load_play_table
from lerobot_plato.segmentation import SegmentationConfig, find_interactions
from lerobot_plato.sampling import (
    FixedWindowSampler,
    InteractionSampler,
    interactions_from_windows,
    sample_interaction_windows,
)

H, S = 20, 10


@pytest.fixture(scope="module")
def table(synthetic_dataset):
    return load_play_table(synthetic_dataset)


def episode_of(table, index):
    return np.searchsorted(table.episode_to, index, side="right")


def test_interaction_sampler_never_crosses_episode_edges_and_respects_soft_bounds(table):
    sampler = InteractionSampler(table.contact, table.episode_from, table.episode_to, SegmentationConfig())
    torch.manual_seed(0)
    which = torch.randint(len(sampler), (4000,))
    bounds, last = sampler.bounds[which], sampler.last_index[which]
    w = sample_interaction_windows(bounds, last, H, S)
    ep = episode_of(table, bounds[:, 1].numpy())
    for windows in (w.interaction, w.pre_interaction):
        idx = windows.index.numpy()
        assert (episode_of(table, idx) == ep[:, None]).all(), "a window crossed an episode edge"
        # positions past the episode end are clipped to the last frame and flagged as padding
        assert ((idx == last.numpy()[:, None]) | ~windows.is_pad.numpy()).all()
    begin, cs, ce, end = (bounds[:, k].numpy() for k in range(4))
    soft_start, soft_end = np.maximum(cs - S, begin), np.minimum(ce + S, end)
    start = w.interaction.index[:, 0].numpy()
    assert (start >= soft_start).all()
    # tau(i) lies inside [cs', ce'] whenever the soft contact region holds H frames
    fits = soft_end - soft_start + 1 >= H
    assert fits.any() and (w.interaction.index[fits, -1].numpy() <= soft_end[fits]).all()
    pre_start = w.pre_interaction.index[:, 0].numpy()
    assert (pre_start >= begin).all() and (pre_start <= np.maximum(cs - 1 + S - H + 1, begin)).all()
    assert torch.equal(w.goal_index, w.interaction.index[:, -1])
    assert torch.equal(w.pre_interaction_goal_index, w.goal_index)


def test_interactions_are_drawn_uniformly(table):
    sampler = InteractionSampler(table.contact, table.episode_from, table.episode_to, SegmentationConfig())
    n = 40000
    w = sampler.sample(n, H, S, generator=torch.Generator().manual_seed(0))
    freq = np.bincount(w.interaction_id.numpy(), minlength=len(sampler)) / n
    p = 1 / len(sampler)
    assert np.abs(freq - p).max() < 5 * np.sqrt(p / n)
    # and the windows belong to the drawn interaction
    bounds = sampler.bounds[w.interaction_id]
    assert (w.interaction.index[:, 0] >= torch.maximum(bounds[:, 1] - S, bounds[:, 0])).all()


def test_fixed_windows_stay_inside_episodes(table):
    sampler = FixedWindowSampler(table.episode_from, table.episode_to, H)
    w = sampler.sample(5000, torch.Generator().manual_seed(0))
    idx = w.index.numpy()
    assert (episode_of(table, idx[:, 0]) == episode_of(table, idx[:, -1])).all()
    assert len(sampler) == sum(b - a - H + 1 for a, b in zip(table.episode_from, table.episode_to))


def test_window_segmentation_matches_the_whole_episode(table):
    """The stock path (segmenting a window around a frame) finds the same interaction as the episode-level code."""
    lookback, lookahead = 160, 90
    seg = SegmentationConfig()
    rng = np.random.default_rng(0)
    checked = 0
    for _ in range(300):
        e = rng.integers(table.num_episodes)
        a, b = table.episode_from[e], table.episode_to[e]
        t = rng.integers(a, b)
        positions = np.arange(t - lookback, t + lookahead + 1)
        is_pad = (positions < a) | (positions >= b)
        contact = table.contact[np.clip(positions, a, b - 1)]
        found = interactions_from_windows(
            torch.from_numpy(contact)[None], torch.from_numpy(is_pad)[None], lookback, seg
        )
        episode_inter = find_interactions(table.contact[a:b], seg) + a
        holds = (episode_inter[:, 1] <= t) & (t < episode_inter[:, 2])
        if not holds.any():
            assert found.weight[0] == 0
            continue
        expected = episode_inter[holds][0]
        got = found.bounds[0].numpy() + (t - lookback)
        assert found.weight[0] == pytest.approx(1 / (expected[2] - expected[1]))
        if not found.truncated[0]:
            assert got.tolist() == [expected[0], expected[1], expected[2], min(expected[3], t + lookahead + 1)]
        checked += 1
    assert checked > 50
