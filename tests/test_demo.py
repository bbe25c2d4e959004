"""The main job (`lerobot-plato demo`) end to end, shrunk: play data -> two trainings -> lerobot-eval -> report."""

from lerobot_plato.demo import DemoConfig, run_demo


def test_the_demo_writes_a_report_with_results_curves_and_latents(tmp_path):
    report = run_demo(DemoConfig(output_dir=tmp_path / "demo", episodes=12, steps=10, batch_size=16, eval_episodes=1,
                                 workers=1))
    text = report.read_text()
    assert "| PLATO |" in text and "| Play-LMP |" in text and "side_rotate" in text
    for image in ("training_curves.png", "latent_tsne.png"):
        assert f"({image})" in text and (report.parent / image).stat().st_size > 10_000
