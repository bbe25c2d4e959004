"""The results-table pipeline (tiny): false-contact datasets, a benchmark run end to end, the shipped checkpoint."""

import json

import numpy as np
import pytest

from dataset_builders.false_contact import add_false_contacts
from lerobot_plato.benchmark import PAPER, PAPER_TABLES, TABLE1, BenchmarkConfig, run_benchmark
from lerobot_plato.data import load_play_table
from lerobot_plato.segmentation import find_interactions


def test_false_contacts_make_the_requested_share_of_interactions(block2d_dataset, tmp_path):
    stats = add_false_contacts(block2d_dataset, tmp_path / "fc", 0.12, seed=0)
    assert stats["false_fraction"] == pytest.approx(0.12, abs=0.02)
    before, after = load_play_table(block2d_dataset), load_play_table(tmp_path / "fc")
    added = np.flatnonzero((after.contact > 0.5) & (before.contact < 0.5))
    assert len(added) == stats["false_interactions"]
    assert np.array_equal(before.state, after.state) and np.array_equal(before.action, after.action)
    a, b = after.episode_from[0], after.episode_to[0]
    fake = [t - a for t in added if a <= t < b]
    for inter in find_interactions(after.contact[a:b]):
        inside = [t for t in fake if inter[1] <= t < inter[2]]
        assert len(inside) in (0, 1) and (not inside or inter[2] - inter[1] == 6)  # one blip = one 6-frame period
    with pytest.raises(ValueError, match=r"\[0, 1\)"):
        add_false_contacts(block2d_dataset, tmp_path / "bad", 1.0)


def test_paper_tables_cover_every_env_and_primitive():
    from eval_envs.lerobot_configs import play_env_class

    for env, table in PAPER.items():
        primitives = set(play_env_class(env).primitive_names)
        for method, row in table.items():
            assert set(row) <= primitives, (env, method, set(row) - primitives)
        assert env in TABLE1 and env in PAPER_TABLES


def test_benchmark_end_to_end_writes_the_report_and_ships_the_checkpoint(block2d_dataset, tmp_path):
    cfg = BenchmarkConfig(
        env="block2d", run_dir=tmp_path / "runs", report_dir=tmp_path / "report", checkpoints_dir=tmp_path / "ckpt",
        dataset=block2d_dataset, methods=["plato"], seeds=[0], steps=4, batch_size=8, eval_episodes=1,
        eval_batch_size=1, jobs=1,
    )
    report = run_benchmark(cfg)
    text = report.read_text()
    assert "PLATO (ours, 1 seed)" in text and "PLATO (paper)" in text and "99.1(0.5)" in text
    assert "goals already satisfied at the start" in text
    assert "Tables 2-3" in text and "squared-error action loss" in text  # read from the trained run's config
    assert (tmp_path / "report" / "training_curves.png").stat().st_size > 1000
    results = json.loads((tmp_path / "report" / "results.json").read_text())
    assert set(results["results"]["plato"][0]["success"]) == set(PAPER["block2d"]["plato"])
    shipped = tmp_path / "ckpt" / "plato"
    assert (shipped / "model.safetensors").exists() and (shipped / "policy_preprocessor.json").exists()
    card = (shipped / "README.md").read_text()
    assert "| push_left |" in card and "lerobot-eval" in card
    # resumable: a second call reuses the finished run and evaluation
    assert run_benchmark(cfg).read_text().count("PLATO (ours") == 1
