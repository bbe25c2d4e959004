"""LeRobot EnvConfig registrations (filled by the evaluation module)."""
