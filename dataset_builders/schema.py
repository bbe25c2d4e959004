"""The play-dataset schema: the contract between the data builders and the learners.

Every play dataset (scripted or teleoperated, any env) is a LeRobotDataset v3.0 with these columns per frame:

    observation.state              float32 (P,)  robot proprioception (env `agent_pos`), names from the env
    observation.environment_state  float32 (O,)  object state (env `environment_state`), names from the env
    action                         float32 (A,)  exactly what the env consumed at this frame, names from the env
    observation.contact            float32 (1,)  raw contact of this frame's state (1 = touching or holding);
                                                 a float observation so it survives LeRobot's batch filter
    segment_index                  int64   (1,)  the interaction whose pre-interaction or interaction period
                                                 holds the frame, -1 after the last one (analysis only)
    primitive                      string  (1,)  name of the scripted primitive acting, "human" for teleop

plus LeRobot's automatic `timestamp`, `frame_index`, `episode_index`, `index`, `task_index`. The env's name and
segmentation parameters are recorded in `meta/info.json` under the features' `info` so learners need nothing
passed out of band.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from lerobot_plato.columns import ACTION, CONTACT, ENV_STATE, PRIMITIVE, SEGMENT_INDEX, STATE  # noqa: F401

#: primitive column value of teleoperated frames
HUMAN = "human"
#: LeRobot's task string for every frame of play (play has no task boundaries)
PLAY_TASK = "play"

NUMERIC_COLUMNS = (STATE, ENV_STATE, ACTION, CONTACT)


def play_features(env: Any, env_name: str) -> dict[str, dict]:
    """LeRobot `features` for a play dataset of `env` (a `PlayEnv` registered as `env_name` in `eval_envs.PLAY_ENVS`)."""
    return {
        STATE: {"dtype": "float32", "shape": (len(env.agent_pos_names),), "names": list(env.agent_pos_names)},
        ENV_STATE: {
            "dtype": "float32",
            "shape": (len(env.environment_state_names),),
            "names": list(env.environment_state_names),
        },
        ACTION: {"dtype": "float32", "shape": (len(env.action_names),), "names": list(env.action_names)},
        CONTACT: {
            "dtype": "float32",
            "shape": (1,),
            "names": ["contact"],
            "info": {"env": env_name, "max_contact_len": int(env.max_contact_len)},
        },
        SEGMENT_INDEX: {"dtype": "int64", "shape": (1,), "names": None},
        PRIMITIVE: {"dtype": "string", "shape": (1,), "names": None},
    }


class DatasetError(ValueError):
    """A dataset that does not follow the play schema; the message names the file and the column."""


def check_columns(columns: dict[str, np.ndarray], features: dict[str, dict], where: str) -> None:
    """Refuse missing columns, wrong shapes and non-finite values, naming `where` (a file or dataset) and the column."""
    for key in NUMERIC_COLUMNS:
        if key not in features:
            expected = {
                CONTACT: "a float32 (1,) per-frame contact column (record it with `lerobot-plato record-scripted`)"
            }.get(key, f"the column {key!r}")
            raise DatasetError(f"{where}: missing column {key!r}; expected {expected}")
    length = None
    for key in NUMERIC_COLUMNS:
        if key not in columns:
            raise DatasetError(f"{where}: column {key!r} is declared in the features but has no data")
        values = np.asarray(columns[key])
        shape = tuple(features[key]["shape"])
        if values.ndim == 1 and shape == (1,):
            values = values[:, None]
        if values.shape[1:] != shape:
            raise DatasetError(
                f"{where}: column {key!r} has per-frame shape {values.shape[1:]}, the features declare {shape}"
            )
        if length is None:
            length = len(values)
        elif len(values) != length:
            raise DatasetError(f"{where}: column {key!r} has {len(values)} frames, {STATE!r} has {length}")
        bad = ~np.isfinite(values)
        if bad.any():
            frame = int(np.flatnonzero(bad.any(axis=tuple(range(1, values.ndim))))[0])
            raise DatasetError(f"{where}: column {key!r} has NaN/inf values (first at frame {frame})")


def dataset_env_name(features: dict[str, dict]) -> str | None:
    """The env a play dataset was recorded in (from its contact column's metadata), if recorded."""
    info = features.get(CONTACT, {}).get("info") or {}
    return info.get("env")
