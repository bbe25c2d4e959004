"""Scripted play: randomised primitives chained without task boundaries, recorded in parallel workers.

One episode (§2.4 of the reference): reset the world, then chain 3-5 primitives, each parameterised at random from
the state the previous one left (each ends with its retreat); the episode ends early when no primitive is allowed.
Every frame stores the observation, the action the env consumed, the raw contact and the acting primitive's name.
Learners never see where one primitive ends and the next begins.

`record_scripted` runs K worker processes. Worker k writes episodes [k*N/K, (k+1)*N/K) into its own part dataset;
the parts are merged in order with LeRobot's `aggregate_datasets`. Episode i is generated from seed `seed + i`
whatever K is, so the dataset does not depend on the number of workers. On Ctrl-C or an exception in a worker, each
worker finalizes its part with the episodes it finished, the parts are merged, and the error is reported after the
dataset has been written; nothing half-written is left at `root`.
"""

from __future__ import annotations

import logging
import multiprocessing as mp
import queue
import shutil
import signal
import time
import traceback
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from dataset_builders.schema import play_features
from dataset_builders.writer import PlayDatasetWriter, PlayEpisode, stop_signals_deferred

logger = logging.getLogger(__name__)

MIN_PRIMITIVES, MAX_PRIMITIVES = 3, 5
#: episodes of at most this many frames are dropped (reference `min_ep_length`)
MIN_EPISODE_LENGTH = 2
#: safety cap on the steps of one primitive (each primitive has its own, shorter timeout)
MAX_PRIMITIVE_STEPS = 1000


def next_primitive(env, rng: np.random.Generator, balanced: bool):
    """The next primitive of the chain, or None when no primitive is allowed from the current state.

    balanced=False is the reference's sampler (`env.sample_primitive`: an approach side first, then a primitive
    allowed from it; in Block2D a third of all primitives are then lifts). balanced=True (default; the reference's
    dataset is named "..._balanced") draws uniformly among the primitive *names* allowed from the current state:
    the names are tried in a random order and the first allowed one is taken.
    """
    if not balanced:
        return env.sample_primitive(rng, retreat=True)
    for name in rng.permutation(np.array(env.primitive_names)):
        primitive = env.sample_primitive(rng, name=str(name), retreat=True)
        if primitive is not None:
            return primitive
    return None


def play_episode(env, seed: int, balanced: bool = True) -> PlayEpisode | None:
    """Generate one scripted-play episode from `seed` (None if too short to keep)."""
    rng = np.random.default_rng(seed)
    obs, info = env.reset(seed=seed)
    states, env_states, actions, contacts, names = [], [], [], [], []
    for _ in range(int(rng.integers(MIN_PRIMITIVES, MAX_PRIMITIVES + 1))):
        primitive = next_primitive(env, rng, balanced)
        if primitive is None:
            break
        for _ in range(MAX_PRIMITIVE_STEPS):
            if primitive.done:
                break
            action = primitive.act(env)
            states.append(obs["agent_pos"])
            env_states.append(obs["environment_state"])
            actions.append(action)
            contacts.append(info["contact"])
            names.append(primitive.name)
            obs, _, _, _, info = env.step(action)
    if len(actions) <= MIN_EPISODE_LENGTH:
        return None
    return PlayEpisode(
        state=np.stack(states),
        environment_state=np.stack(env_states),
        action=np.stack(actions).astype(np.float32),
        contact=np.asarray(contacts, dtype=bool),
        primitive=names,
    )


@dataclass
class RecordingResult:
    root: Path
    episodes: int
    frames: int
    seconds: float
    error: str | None = None


def _worker(
    env_name: str, repo_id: str, part_root: str, seeds: list[int], balanced: bool, progress: mp.Queue
) -> None:
    """Record `seeds` into the part dataset `part_root`; report every episode (or the failure) on `progress`.

    Ctrl-C (SIGINT) and SIGTERM stop the worker, which then finalizes its part; the writer holds either signal while
    an episode or the finalization is being written, so a part never ends in a half-written episode.
    """
    from eval_envs import make_play_env

    signal.signal(signal.SIGTERM, _exit_on_sigterm)
    env = make_play_env(env_name)
    try:
        with PlayDatasetWriter(repo_id, part_root, play_features(env, env_name), fps=env.fps) as writer:
            for seed in seeds:
                episode = play_episode(env, seed, balanced)
                if episode is not None:
                    writer.add_episode(episode)
                progress.put(("episode", 0 if episode is None else len(episode)))
    except KeyboardInterrupt:
        progress.put(("interrupted", None))
    except BaseException:  # report, the part written so far is finalized by the writer's __exit__
        progress.put(("error", traceback.format_exc()))
    finally:
        env.close()
        progress.put(("done", None))


def _exit_on_sigterm(signum, frame) -> None:
    raise SystemExit(f"worker stopped by signal {signum}")


def _merge_parts(repo_id: str, part_roots: list[Path], root: Path) -> None:
    """Merge finalized part datasets (in order) into `root` with LeRobot's aggregation."""
    from lerobot.datasets.aggregate import aggregate_datasets

    usable = [p for p in part_roots if (p / "meta" / "info.json").exists() and (p / "data").exists()]
    if not usable:
        raise RuntimeError("no episode was recorded; nothing to write")
    if len(usable) == 1:
        shutil.move(str(usable[0]), str(root))
        return
    aggregate_datasets(
        repo_ids=[f"{repo_id}_part{i}" for i in range(len(usable))], aggr_repo_id=repo_id, roots=usable, aggr_root=root
    )


def record_scripted(
    env_name: str,
    episodes: int,
    repo_id: str,
    root: Path | str,
    seed: int = 0,
    workers: int = 1,
    balanced: bool = True,
    show_progress: bool = True,
    stop_timeout_s: float = 120.0,
) -> RecordingResult:
    """Record `episodes` scripted-play episodes of `env_name` into a new LeRobotDataset at `root`.

    `workers` processes record consecutive seed ranges into part datasets that are merged at the end. After the
    recording ends or stops (Ctrl-C, a failing worker), each worker gets `stop_timeout_s` seconds to finalize its
    part; one that is still running then is killed and its part dropped, and the others are merged.
    """
    root = Path(root)
    if root.exists():
        raise FileExistsError(f"--root {root} already exists; choose a new directory")
    if episodes < 1:
        raise ValueError(f"--episodes must be >= 1, got {episodes}")
    if workers < 1:
        raise ValueError(f"--workers must be >= 1, got {workers}")
    workers = min(workers, episodes)
    parts_dir = root.parent / f".{root.name}.parts"
    shutil.rmtree(parts_dir, ignore_errors=True)
    parts_dir.mkdir(parents=True)
    bounds = np.linspace(0, episodes, workers + 1).round().astype(int)
    part_roots = [parts_dir / f"part-{k:03d}" for k in range(workers)]

    start = time.perf_counter()
    ctx = mp.get_context("spawn")
    progress: mp.Queue = ctx.Queue()
    procs = [
        ctx.Process(
            target=_worker,
            args=(env_name, f"{repo_id}_part{k}", str(part_roots[k]), list(range(seed + a, seed + b)), balanced, progress),
            daemon=True,
        )
        for k, (a, b) in enumerate(zip(bounds[:-1], bounds[1:], strict=True))
    ]
    errors: list[str] = []
    frames = 0
    try:
        for p in procs:
            p.start()
        running = len(procs)
        with tqdm(total=episodes, desc=f"record {env_name}", unit="ep", disable=not show_progress) as bar:
            while running:
                try:
                    kind, payload = progress.get(timeout=1.0)
                except queue.Empty:
                    if not any(p.is_alive() for p in procs):
                        break  # a worker died without reporting (killed)
                    continue
                if kind == "episode":
                    frames += payload
                    bar.update(1)
                    bar.set_postfix(frames=frames)
                elif kind == "error":
                    errors.append(payload)
                elif kind == "interrupted":
                    errors.append("interrupted (Ctrl-C)")
                elif kind == "done":
                    running -= 1
    except KeyboardInterrupt:
        errors.append("interrupted (Ctrl-C)")
    finally:
        # the workers finalize their parts (they received the Ctrl-C too), then the parts are merged; a Ctrl-C or
        # SIGTERM from now on cannot cut this short: the dataset is completed first and the signal is reported
        with stop_signals_deferred(deliver=False) as held:
            for k, p in enumerate(procs):
                p.join(timeout=stop_timeout_s)
                if p.is_alive():  # stuck: its part cannot be trusted, keep the others
                    p.kill()
                    p.join()
                    errors.append(f"worker {k} did not finish in {stop_timeout_s:g} s and was killed; its episodes "
                                  "are dropped")
                    shutil.rmtree(part_roots[k], ignore_errors=True)
            try:
                _merge_parts(repo_id, part_roots, root)
            except BaseException:
                shutil.rmtree(root, ignore_errors=True)
                raise
            finally:
                shutil.rmtree(parts_dir, ignore_errors=True)
        if held and not errors:
            errors.append("interrupted (Ctrl-C) while the dataset was being completed")

    from lerobot.datasets.lerobot_dataset import LeRobotDatasetMetadata

    meta = LeRobotDatasetMetadata(repo_id, root=root)
    result = RecordingResult(
        root=root,
        episodes=meta.total_episodes,
        frames=meta.total_frames,
        seconds=time.perf_counter() - start,
        error="\n".join(errors) or None,
    )
    return result
