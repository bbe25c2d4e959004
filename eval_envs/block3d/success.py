"""Per-primitive success metrics of the 3D worlds (reference `block3d_success_metrics.py`, §3.4).

Per step, r = w * [|object position - goal| < tol] + (1 - w) * [quaternion angle(object, goal) < 15 deg];
an evaluation episode succeeds when max_t r >= 0.5. w = 0.75 (position decides) for push / lift / pull and
the to/from drawer/cabinet moves (tol 2.5 cm; 5 cm for to/from drawer and from cabinet, as the reference),
w = 0.25 (angle decides) for the rotations. Drawer: |normalised joint position - goal| < 0.02; cabinet:
|joint angle - goal| < 10 deg; button i: pressed.
"""

from __future__ import annotations

import numpy as np
import pybullet as p

from eval_envs.base import SuccessCriterion

POSITION_TOLERANCE = 0.025
WIDE_POSITION_TOLERANCE = 0.05
ANGLE_TOLERANCE_DEG = 15.0
DRAWER_TOLERANCE = 0.02  # normalised joint position
CABINET_TOLERANCE_DEG = 10.0

POSITION_DOMINATED = SuccessCriterion(position_weight=0.75, position_tolerance=POSITION_TOLERANCE)
WIDE_POSITION_DOMINATED = SuccessCriterion(position_weight=0.75, position_tolerance=WIDE_POSITION_TOLERANCE)
ANGLE_DOMINATED = SuccessCriterion(position_weight=0.25, position_tolerance=POSITION_TOLERANCE)

_DIRECTIONS = ("forward", "backward", "left", "right")

#: Object-pose criteria by primitive name.
OBJECT_CRITERIA: dict[str, SuccessCriterion] = {
    **{f"push_{d}": POSITION_DOMINATED for d in _DIRECTIONS},
    **{f"pull_{d}": POSITION_DOMINATED for d in _DIRECTIONS},
    **{f"lift_{d}": POSITION_DOMINATED for d in _DIRECTIONS},
    "top_rotate_left": ANGLE_DOMINATED,
    "top_rotate_right": ANGLE_DOMINATED,
    "mug_rotate_left": ANGLE_DOMINATED,
    "mug_rotate_right": ANGLE_DOMINATED,
    "to_cabinet": POSITION_DOMINATED,
    "from_cabinet": WIDE_POSITION_DOMINATED,
    "to_drawer": WIDE_POSITION_DOMINATED,
    "from_drawer": WIDE_POSITION_DOMINATED,
}


def quaternion_angle(euler_a: np.ndarray, euler_b: np.ndarray) -> float:
    """Angle (rad) of the rotation between two xyz-Euler orientations."""
    qa = np.array(p.getQuaternionFromEuler(np.asarray(euler_a, dtype=float).tolist()))
    qb = np.array(p.getQuaternionFromEuler(np.asarray(euler_b, dtype=float).tolist()))
    dot = min(1.0, abs(float(np.dot(qa, qb))))
    return float(2.0 * np.arccos(dot))


def object_pose_score(criterion: SuccessCriterion, state: np.ndarray, goal: np.ndarray) -> float:
    """w * [position close] + (1 - w) * [angle close] on the object part (first 9 dims) of the states."""
    state = np.asarray(state, dtype=np.float64)
    goal = np.asarray(goal, dtype=np.float64)
    close = float(np.linalg.norm(state[0:3] - goal[0:3]) < criterion.position_tolerance)
    aligned = float(quaternion_angle(state[6:9], goal[6:9]) < np.deg2rad(criterion.angle_tolerance_deg))
    w = criterion.position_weight
    return w * close + (1.0 - w) * aligned


def success_score(primitive_name: str, environment_state: np.ndarray, goal: np.ndarray) -> float:
    """Per-step score in [0, 1] of the one-object worlds (raises KeyError for unknown names)."""
    return object_pose_score(OBJECT_CRITERIA[primitive_name], environment_state, goal)
