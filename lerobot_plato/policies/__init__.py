"""The three LeRobot policy types of the project."""
