"""The simulator: tracks, sensors, physics, lap judging, runs, studies and pictures."""
