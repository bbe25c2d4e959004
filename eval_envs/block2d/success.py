"""Block2D success metrics (plato_reference.md §2.5, `stack_block2d_success_metrics.py`).

Per step, against the goal block state: r = w [|delta position| < 15] + (1 - w) [|circular delta angle| < 15 deg].
w = 0.75 (position decides) for the pushes, pulls and lift; w = 0.25 (angle decides) for tip and side-rotate.
An episode succeeds when the best r over its steps is >= 0.5.
"""

from __future__ import annotations

import math

import numpy as np

from eval_envs.base import SuccessCriterion

POSITION_TOLERANCE = 15.0
ANGLE_TOLERANCE_DEG = 15.0
_POSITION_DECIDES = SuccessCriterion(position_weight=0.75, position_tolerance=POSITION_TOLERANCE,
                                     angle_tolerance_deg=ANGLE_TOLERANCE_DEG)
_ANGLE_DECIDES = SuccessCriterion(position_weight=0.25, position_tolerance=POSITION_TOLERANCE,
                                  angle_tolerance_deg=ANGLE_TOLERANCE_DEG)

#: Success criterion of each Block2D primitive (keys: `Block2DEnv.primitive_names`).
SUCCESS_CRITERIA: dict[str, SuccessCriterion] = {
    "push_left": _POSITION_DECIDES,
    "push_right": _POSITION_DECIDES,
    "pull_left": _POSITION_DECIDES,
    "pull_right": _POSITION_DECIDES,
    "lift": _POSITION_DECIDES,
    "tip": _ANGLE_DECIDES,
    "side_rotate": _ANGLE_DECIDES,
}

# environment_state layout: x, y, vx, vy, angle, angular velocity, width, height
_X, _Y, _ANGLE = 0, 1, 4


def circular_difference(a: float, b: float) -> float:
    """a - b wrapped to [-pi, pi), as the reference's `circular_difference_fn`."""
    return (a - b + math.pi) % (2 * math.pi) - math.pi


def success_score(primitive_name: str, environment_state: np.ndarray, goal: np.ndarray) -> float:
    """Per-step reward in {0, 1 - w, w, 1} of `primitive_name` for the block state against the goal block state."""
    criterion = SUCCESS_CRITERIA.get(primitive_name)
    if criterion is None:
        raise ValueError(f"no Block2D success criterion for {primitive_name!r}; known: {sorted(SUCCESS_CRITERIA)}")
    state = np.asarray(environment_state, dtype=np.float64)
    goal = np.asarray(goal, dtype=np.float64)
    distance = math.hypot(float(state[_X] - goal[_X]), float(state[_Y] - goal[_Y]))
    angle_error = abs(circular_difference(float(state[_ANGLE]), float(goal[_ANGLE])))
    position_close = distance < criterion.position_tolerance
    angle_close = angle_error < math.radians(criterion.angle_tolerance_deg)
    weight = criterion.position_weight
    return weight * float(position_close) + (1.0 - weight) * float(angle_close)
