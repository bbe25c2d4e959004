"""PLATO, Play-LMP and Play-GCBC for LeRobot: segmentation, sampling, policies, fast trainer, CLI."""
