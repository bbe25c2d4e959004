"""Turning behaviour into LeRobotDatasets: scripted play, teleoperation, writer, hub, summary."""
