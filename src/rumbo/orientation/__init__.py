"""Orientation: quaternions, the level frame, tilt-compensated heading, attitude, and the
per-sample orientation of a whole log."""
