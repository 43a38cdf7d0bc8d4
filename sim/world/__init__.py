"""What the robot drives on and what it is: tracks (their kinds, rasters, centre-lines, photo mats),
robot profiles, and the simulator's own YAML files.
"""
__all__: list[str] = []
