"""Interaction segmentation on hand-made contact sequences."""

import numpy as np
import pytest

from lerobot_plato.segmentation import (
    SegmentationConfig,
    contact_segments,
    dilate_contact,
    find_interactions,
    segment_index_per_frame,
)


def contact_at(length, *frames):
    c = np.zeros(length, dtype=bool)
    for f in frames:
        c[f] = True
    return c


def test_dilation_window_is_t_minus_3_to_t_plus_2():
    m = dilate_contact(contact_at(20, 10))
    # c_10 is inside [t-3, t+2] for t in 8..13
    assert np.flatnonzero(m).tolist() == [8, 9, 10, 11, 12, 13]


def test_dilation_is_cut_at_episode_edges():
    assert np.flatnonzero(dilate_contact(contact_at(6, 0))).tolist() == [0, 1, 2, 3]
    assert np.flatnonzero(dilate_contact(contact_at(6, 5))).tolist() == [3, 4, 5]


def test_gaps_up_to_five_steps_are_closed():
    closed = find_interactions(contact_at(40, 10, 16))  # 5 free steps between
    assert closed.tolist() == [[0, 8, 20, 40]]
    open_ = find_interactions(contact_at(40, 10, 17))  # 6 free steps: two interactions
    assert open_.tolist() == [[0, 8, 14, 15], [14, 15, 21, 40]]


def test_float_contact_column_is_accepted():
    c = contact_at(40, 10, 11).astype(np.float32)[:, None]  # (L, 1) as stored in the dataset
    assert find_interactions(c).tolist() == [[0, 8, 15, 40]]


def test_no_contact_gives_no_interaction():
    assert find_interactions(np.zeros(50)).shape == (0, 4)
    assert find_interactions(np.zeros(0)).shape == (0, 4)
    assert (segment_index_per_frame(50, np.zeros((0, 4), dtype=np.int64)) == -1).all()


def test_too_long_segments_are_dropped_but_bound_their_neighbours():
    c = np.zeros(300, dtype=bool)
    c[20:25] = True  # interaction 0
    c[50:150] = True  # 100 steps of contact: longer than 80 -> dropped
    c[200:210] = True  # interaction 1
    inter = find_interactions(c, SegmentationConfig(max_contact_len=80))
    assert inter.tolist() == [[0, 18, 28, 48], [153, 198, 213, 300]]
    # with a 3D-sized limit the long one is kept
    assert len(find_interactions(c, SegmentationConfig(max_contact_len=110))) == 3


def test_first_and_last_interaction_and_contact_until_the_end():
    c = contact_at(30, 0, 1, 29)
    inter = find_interactions(c)
    assert inter.tolist() == [[0, 0, 5, 27], [5, 27, 30, 30]]


def test_segment_index_covers_pre_interaction_and_interaction():
    c = np.zeros(60, dtype=bool)
    c[10:12] = True
    c[40:42] = True
    inter = find_interactions(c)
    assert inter.tolist() == [[0, 8, 15, 38], [15, 38, 45, 60]]
    seg = segment_index_per_frame(60, inter)
    assert (seg[0:15] == 0).all() and (seg[15:45] == 1).all() and (seg[45:] == -1).all()


def test_segments_of_a_mask():
    assert contact_segments(np.array([1, 1, 0, 1, 0, 0, 1], bool)).tolist() == [[0, 2], [3, 4], [6, 7]]


@pytest.mark.parametrize("bad", [dict(min_contact_len=0), dict(min_contact_len=5, max_contact_len=4)])
def test_bad_config_is_refused(bad):
    with pytest.raises(ValueError, match="min_contact_len"):
        SegmentationConfig(**bad)


def test_two_dimensional_contact_is_refused():
    with pytest.raises(ValueError, match="1-D"):
        find_interactions(np.zeros((10, 2)))
